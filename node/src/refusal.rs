//! Why an input from another node was refused, by kind, so that `/soak/stats`
//! can count each kind (`rejected_inputs.control_particles.non_finite`, …) and
//! the log can say what was wrong, where, and what is allowed.

use soak_core::params::{check_parameter, ParameterError, ParameterSpec, ParameterValue};
use soak_msgs::CloudError;

/// The inputs the node takes from the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Input {
    ControlParticles,
    Parameters,
}

impl Input {
    pub const ALL: [Input; 2] = [Input::ControlParticles, Input::Parameters];

    /// As in `/soak/stats` keys.
    pub fn name(self) -> &'static str {
        match self {
            Input::ControlParticles => "control_particles",
            Input::Parameters => "parameters",
        }
    }
}

/// What was wrong with a refused input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// The message does not decode as its type at all.
    Undecodable,
    /// A cloud whose sizes, offsets or fields do not add up.
    Layout,
    /// More points than the node takes in one cloud.
    TooManyPoints,
    /// NaN or infinity where a number is needed.
    NonFinite,
    /// A number outside its allowed range.
    OutOfRange,
    /// A control point outside the scene's domain.
    OutsideDomain,
    /// A parameter name this simulation does not have.
    UnknownName,
    /// A parameter value of the wrong type (a string for a double, an unset type).
    WrongType,
}

impl Kind {
    pub const ALL: [Kind; 8] = [
        Kind::Undecodable,
        Kind::Layout,
        Kind::TooManyPoints,
        Kind::NonFinite,
        Kind::OutOfRange,
        Kind::OutsideDomain,
        Kind::UnknownName,
        Kind::WrongType,
    ];

    /// As in `/soak/stats` keys.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Undecodable => "undecodable",
            Kind::Layout => "layout",
            Kind::TooManyPoints => "too_many_points",
            Kind::NonFinite => "non_finite",
            Kind::OutOfRange => "out_of_range",
            Kind::OutsideDomain => "outside_domain",
            Kind::UnknownName => "unknown_name",
            Kind::WrongType => "wrong_type",
        }
    }
}

/// A refused input: its kind and the reason, for the log.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    pub kind: Kind,
    pub reason: String,
}

impl Refusal {
    pub fn new(kind: Kind, reason: impl Into<String>) -> Self {
        Self { kind, reason: reason.into() }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.reason, self.kind.name())
    }
}

impl From<CloudError> for Refusal {
    fn from(e: CloudError) -> Self {
        let kind = match e {
            CloudError::TooManyPoints { .. } | CloudError::SizeOverflow { .. } => Kind::TooManyPoints,
            _ => Kind::Layout,
        };
        Refusal::new(kind, e.to_string())
    }
}

/// Refusals counted by input and kind.
#[derive(Clone, Debug, Default)]
pub struct RefusalCounts {
    counts: [[u64; Kind::ALL.len()]; Input::ALL.len()],
}

impl RefusalCounts {
    pub fn count(&mut self, input: Input, kind: Kind) {
        self.counts[input as usize][kind as usize] += 1;
    }

    pub fn of(&self, input: Input, kind: Kind) -> u64 {
        self.counts[input as usize][kind as usize]
    }

    pub fn total(&self, input: Input) -> u64 {
        self.counts[input as usize].iter().sum()
    }
}

/// Whether `name = value` would be accepted, and if not, of which kind the refusal is.
pub fn check_parameter_change(specs: &[ParameterSpec], name: &str, value: ParameterValue) -> Result<(), Refusal> {
    if let ParameterValue::Double(v) = value {
        if !v.is_finite() && specs.iter().any(|s| s.name == name) {
            return Err(Refusal::new(Kind::NonFinite, format!("{name}: {v} is not a finite number")));
        }
    }
    check_parameter(specs, name, value).map_err(Refusal::from)
}

impl From<ParameterError> for Refusal {
    fn from(e: ParameterError) -> Self {
        let kind = match &e {
            ParameterError::Unknown { .. } => Kind::UnknownName,
            ParameterError::WrongType { .. } => Kind::WrongType,
            _ => Kind::OutOfRange,
        };
        Refusal::new(kind, e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_refusals_have_their_kind() {
        let scene = soak_core::Scene::parse_with_overrides(
            crate::scene_arg::builtin_text("dam_break").unwrap(),
            "t",
            &["solver.particle_spacing_m=0.1".into()],
        )
        .unwrap();
        let specs = scene.instantiate().unwrap().parameters();
        let kind = |name: &str, v: ParameterValue| check_parameter_change(&specs, name, v).map_err(|r| r.kind);
        assert_eq!(kind("solver.cfl_factor", ParameterValue::Double(0.5)), Ok(()));
        assert_eq!(kind("solver.cfl", ParameterValue::Double(0.5)), Err(Kind::UnknownName));
        assert_eq!(kind("", ParameterValue::Double(0.5)), Err(Kind::UnknownName));
        assert_eq!(kind("solver.cfl_factor", ParameterValue::Double(soak_core::Real::NAN)), Err(Kind::NonFinite));
        assert_eq!(kind("solver.cfl_factor", ParameterValue::Double(soak_core::Real::INFINITY)), Err(Kind::NonFinite));
        assert_eq!(kind("solver.cfl_factor", ParameterValue::Double(1.5)), Err(Kind::OutOfRange));
        assert_eq!(kind("solver.cfl_factor", ParameterValue::Bool(true)), Err(Kind::WrongType));
        let unknown = check_parameter_change(&specs, "solver.cfl", ParameterValue::Double(0.5)).unwrap_err();
        assert!(unknown.reason.contains("solver.cfl_factor"), "lists the names: {unknown}");
    }
}
