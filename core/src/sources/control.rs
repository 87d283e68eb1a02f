//! Control particles (thesis 7.2.3, Thürey et al. 2006): points that attract
//! nearby fluid and carry it along. They take up no volume. They come from the
//! scene (keyframed paths, or animations: a point set per keyframe, each point
//! moving linearly to its namesake in the next set, as samples of an animated
//! shape) or from outside (the node's `/soak/control_particles`), and are
//! gathered anew at the start of every step. A scene's control particles may
//! fade in and out with a keyframed weight that scales their pull.

use crate::params::ranges::{Finite3, NonNegative, Positive, Ranged};
use crate::sources::timeline::Track;
use crate::{Real, Vec3};
use serde::{Deserialize, Serialize};

/// The control particles of one step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControlParticles {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    /// Attraction (m/s² at the centre); `None` takes the material's value.
    pub strength_m_s2: Vec<Option<Real>>,
    /// Radius of influence (m); `None` takes the material's value.
    pub radius_m: Vec<Option<Real>>,
    /// Weight in [0, 1] scaling the particle's pull (1 from outside).
    pub weight: Vec<Real>,
}

impl ControlParticles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn clear(&mut self) {
        self.x.clear();
        self.v.clear();
        self.strength_m_s2.clear();
        self.radius_m.clear();
        self.weight.clear();
    }

    pub fn push(&mut self, x: Vec3, v: Vec3, strength_m_s2: Option<Real>, radius_m: Option<Real>) {
        self.push_weighted(x, v, strength_m_s2, radius_m, 1.0);
    }

    pub fn push_weighted(
        &mut self,
        x: Vec3,
        v: Vec3,
        strength_m_s2: Option<Real>,
        radius_m: Option<Real>,
        weight: Real,
    ) {
        self.x.push(x);
        self.v.push(v);
        self.strength_m_s2.push(strength_m_s2);
        self.radius_m.push(radius_m);
        self.weight.push(weight);
    }

    pub fn extend_from(&mut self, other: &ControlParticles) {
        self.x.extend_from_slice(&other.x);
        self.v.extend_from_slice(&other.v);
        self.strength_m_s2.extend_from_slice(&other.strength_m_s2);
        self.radius_m.extend_from_slice(&other.radius_m);
        self.weight.extend_from_slice(&other.weight);
    }
}

/// `[[control_particles]]`: a control particle moving along keyframes
/// (linear between them, at rest before the first and after the last).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlPath {
    pub keyframes: Vec<Keyframe>,
    /// Overrides the material's attraction (m/s²), ≥ 0.
    #[serde(default)]
    pub strength_m_s2: Option<Ranged<NonNegative>>,
    /// Overrides the material's radius of influence (m), > 0.
    #[serde(default)]
    pub radius_m: Option<Ranged<Positive>>,
    /// Keyframed weight in [0, 1] on the time line: the particle fades in and out. Default 1.
    #[serde(default)]
    pub weight: Option<Track>,
}

/// `[[control_animations]]`: control particles sampled from an animation, a
/// point set per keyframe (every set with the same number of points); point k
/// moves linearly from its place in one set to its place in the next.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlAnimation {
    pub keyframes: Vec<PointSet>,
    #[serde(default)]
    pub strength_m_s2: Option<Ranged<NonNegative>>,
    #[serde(default)]
    pub radius_m: Option<Ranged<Positive>>,
    #[serde(default)]
    pub weight: Option<Track>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSet {
    pub time_s: Ranged<NonNegative>,
    pub points: Vec<Finite3>,
}

impl ControlAnimation {
    /// Why the animation cannot run, if it cannot.
    pub fn problem(&self) -> Option<String> {
        let count = self.keyframes.first().map_or(0, |k| k.points.len());
        if count == 0 {
            return Some("a control animation needs keyframes with at least one point".into());
        }
        if self.keyframes.iter().any(|k| k.points.len() != count) {
            return Some(format!(
                "every keyframe of a control animation needs the same number of points ({count} in the first)"
            ));
        }
        if self.keyframes.windows(2).any(|w| w[0].time_s.get() >= w[1].time_s.get()) {
            return Some("control animation keyframes need strictly increasing time_s".into());
        }
        None
    }

    /// One path per point.
    pub fn paths(&self) -> Vec<ControlPath> {
        let count = self.keyframes.first().map_or(0, |k| k.points.len());
        (0..count)
            .map(|k| ControlPath {
                keyframes: self
                    .keyframes
                    .iter()
                    .map(|f| Keyframe { time_s: f.time_s, position: f.points[k] })
                    .collect(),
                strength_m_s2: self.strength_m_s2,
                radius_m: self.radius_m,
                weight: self.weight.clone(),
            })
            .collect()
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    pub time_s: Ranged<NonNegative>,
    pub position: Finite3,
}

impl ControlPath {
    /// Position and velocity at time `t_s`.
    pub fn at(&self, t_s: Real) -> (Vec3, Vec3) {
        let k = &self.keyframes;
        match k.iter().position(|f| f.time_s.get() > t_s) {
            None => (k.last().map(|f| f.position.vec()).unwrap_or_default(), Vec3::zeros()),
            Some(0) => (k[0].position.vec(), Vec3::zeros()),
            Some(n) => {
                let (a, b) = (&k[n - 1], &k[n]);
                let span = b.time_s.get() - a.time_s.get();
                let s = (t_s - a.time_s.get()) / span;
                let (pa, pb) = (a.position.vec(), b.position.vec());
                (pa + (pb - pa) * s, (pb - pa) / span)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_interpolates_and_rests_at_its_ends() {
        let path: ControlPath = toml::from_str(
            "keyframes = [{ time_s = 1.0, position = [0.0, 0.0, 0.0] }, { time_s = 3.0, position = [2.0, 0.0, 0.0] }]",
        )
        .unwrap();
        assert_eq!(path.at(0.0), (Vec3::zeros(), Vec3::zeros()));
        let (x, v) = path.at(2.0);
        assert_eq!((x.x, v.x), (1.0, 1.0));
        assert_eq!(path.at(5.0), (Vec3::new(2.0, 0.0, 0.0), Vec3::zeros()));
    }
}
