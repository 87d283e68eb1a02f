//! Keyframed tracks (thesis 7.2.1–7.2.3): a value given at keys along a
//! dimension — the time line, or a particle's temperature — and interpolated
//! between them, linearly (the thesis' scheme) or with a smoothstep. Before the
//! first key a track keeps the first value, after the last the last one.
//!
//! Tracks drive a material's behaviour weights (`[materials.NAME.weights]`,
//! one per method, values in [0, 1]) and its properties
//! (`[materials.NAME.properties]`, any live parameter of the material, on the
//! time line): `keys = [[x, value], …]` with x strictly increasing.

use crate::Real;
use serde::{Deserialize, Serialize};

/// What a track's keys are placed along.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dimension {
    /// Simulated time (s): one value for the whole material.
    #[default]
    TimeS,
    /// The particle's temperature (K): one value per particle, for materials
    /// with a method that evolves it ([`crate::behaviours::Method::EVOLVES`]).
    TemperatureK,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    #[default]
    Linear,
    /// s² (3 − 2s) between keys: no jump in the rate of change at a key.
    Smoothstep,
}

/// A keyframed value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "TrackSpec", into = "TrackSpec")]
pub struct Track {
    pub on: Dimension,
    pub interpolation: Interpolation,
    /// (x, value), x strictly increasing, at least one key.
    pub keys: Vec<(Real, Real)>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackSpec {
    #[serde(default)]
    on: Dimension,
    #[serde(default)]
    interpolation: Interpolation,
    keys: Vec<[Real; 2]>,
}

impl TryFrom<TrackSpec> for Track {
    type Error = String;

    fn try_from(s: TrackSpec) -> Result<Self, String> {
        if s.keys.is_empty() {
            return Err("a track needs at least one key [x, value]".into());
        }
        if s.keys.iter().flatten().any(|v| !v.is_finite()) {
            return Err("track keys must be finite numbers".into());
        }
        if s.keys.windows(2).any(|w| w[0][0] >= w[1][0]) {
            return Err("track keys need strictly increasing x".into());
        }
        Ok(Track { on: s.on, interpolation: s.interpolation, keys: s.keys.iter().map(|k| (k[0], k[1])).collect() })
    }
}

impl From<Track> for TrackSpec {
    fn from(t: Track) -> Self {
        TrackSpec { on: t.on, interpolation: t.interpolation, keys: t.keys.iter().map(|&(x, v)| [x, v]).collect() }
    }
}

impl Track {
    /// A track with one value everywhere.
    pub fn constant(value: Real) -> Self {
        Track { on: Dimension::TimeS, interpolation: Interpolation::Linear, keys: vec![(0.0, value)] }
    }

    /// The value at `x` (a NaN x takes the first key's value).
    pub fn at(&self, x: Real) -> Real {
        let keys = &self.keys;
        let next = keys.partition_point(|&(kx, _)| kx <= x);
        match next {
            0 => keys[0].1,
            n if n == keys.len() => keys[n - 1].1,
            n => {
                let ((x0, v0), (x1, v1)) = (keys[n - 1], keys[n]);
                let s = (x - x0) / (x1 - x0);
                let s = match self.interpolation {
                    Interpolation::Linear => s,
                    Interpolation::Smoothstep => s * s * (3.0 - 2.0 * s),
                };
                v0 + (v1 - v0) * s
            }
        }
    }

    /// The smallest and largest value the track takes.
    pub fn range(&self) -> (Real, Real) {
        self.keys.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &(_, v)| (lo.min(v), hi.max(v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(interpolation: Interpolation) -> Track {
        Track { on: Dimension::TimeS, interpolation, keys: vec![(1.0, 0.0), (2.0, 1.0), (4.0, 0.0)] }
    }

    #[test]
    fn values_hold_outside_the_keys_and_interpolate_between() {
        let t = track(Interpolation::Linear);
        assert_eq!(t.at(0.0), 0.0);
        assert_eq!(t.at(1.5), 0.5);
        assert_eq!(t.at(2.0), 1.0);
        assert_eq!(t.at(3.0), 0.5);
        assert_eq!(t.at(9.0), 0.0);
        assert_eq!(t.at(Real::NAN), 0.0);
        let s = track(Interpolation::Smoothstep);
        assert_eq!(s.at(1.5), 0.5);
        assert!((s.at(1.25) - 0.15625).abs() < 1e-15);
        assert_eq!(s.range(), (0.0, 1.0));
    }

    #[test]
    fn bad_keys_are_refused() {
        let parse = |text: &str| toml::from_str::<Track>(text).map_err(|e| e.to_string());
        assert!(parse("keys = []").unwrap_err().contains("at least one key"));
        assert!(parse("keys = [[1.0, 0.0], [1.0, 1.0]]").unwrap_err().contains("strictly increasing"));
        assert!(parse("keys = [[0.0, 0.0]]\non = \"pressure\"").is_err());
        assert_eq!(parse("keys = [[0.0, 0.5]]").unwrap(), Track::constant(0.5));
    }
}
