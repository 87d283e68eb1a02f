//! Emitters: a jet of fluid of given radius, speed and rate, like the pours of
//! the thesis' scenes (Fig 3.2, 6.6).
//!
//! A jet emits disc-shaped layers of particles on a square lattice of the
//! particle spacing. A new layer leaves the nozzle each time the previous one
//! has travelled one spacing (the continuous jet, rate π r² v), or less often when
//! a lower particle rate is asked for. Each layer is placed where it would be had it
//! left exactly on time, so the spacing along the jet is exact whatever the step.
//!
//! A blocked nozzle skips its layer: where some particle is already less than
//! [`BLOCKED_SHARE`] of a spacing from the new layer's plane inside the
//! nozzle, the layer is not emitted (it is counted, [`Jet::blocked_layers`]).
//! Measured: a cohesive sand stream that had come to rest on its pile held
//! its top layer 0.7 spacings from the nozzle, and the next layer, emitted
//! into it at 28 % compression, burst upward at 4 m/s out of the open box.

use crate::params::ranges::{Finite3, NonNegative, Positive, Ranged};
use crate::particles::{NewParticle, Particles, Phase};
use crate::{Real, Vec3};
use serde::{Deserialize, Serialize};

/// Scene description of a jet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JetSpec {
    /// Centre of the nozzle (m).
    pub origin: Finite3,
    /// Direction of the jet (normalised on use; must not be zero).
    pub direction: Finite3,
    /// Nozzle radius (m), > 0.
    pub radius_m: Ranged<Positive>,
    /// Exit speed (m/s), > 0.
    pub speed_m_s: Ranged<Positive>,
    /// Particles per second; default: the continuous jet's π r² v / dx³.
    #[serde(default)]
    pub rate_particles_s: Option<Ranged<Positive>>,
    /// Emission starts at this time (s), ≥ 0. Default 0.
    #[serde(default = "zero")]
    pub start_s: Ranged<NonNegative>,
    /// Emission stops at this time (s). Default: never.
    #[serde(default)]
    pub stop_s: Option<Ranged<NonNegative>>,
}

fn zero() -> Ranged<NonNegative> {
    Ranged::new(0.0)
}

/// A jet emitter bound to one material.
#[derive(Clone, Debug)]
pub struct Jet {
    spec: JetSpec,
    layer: Vec<Vec3>,
    direction: Vec3,
    layer_interval_s: Real,
    layers_emitted: u64,
    blocked_layers: u64,
    spacing_m: Real,
    template: NewParticle,
}

/// A layer is blocked by a particle nearer than this share of a spacing to its plane.
const BLOCKED_SHARE: Real = 0.8;

impl Jet {
    /// Centre of the nozzle (m).
    pub fn origin(&self) -> Vec3 {
        self.spec.origin.vec()
    }

    /// `template` holds mass, h, material and rest density of the emitted particles.
    pub fn new(spec: JetSpec, dx: Real, template: NewParticle) -> Self {
        let direction = spec.direction.vec().normalize();
        // Orthonormal frame of the nozzle plane.
        let helper = if direction.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        let u = direction.cross(&helper).normalize();
        let w = direction.cross(&u);
        let radius = spec.radius_m.get();
        let n = (radius / dx).ceil() as i32;
        let mut layer = Vec::new();
        for i in -n..=n {
            for j in -n..=n {
                let offset = u * (i as Real * dx) + w * (j as Real * dx);
                if offset.norm() <= radius {
                    layer.push(offset);
                }
            }
        }
        if layer.is_empty() {
            layer.push(Vec3::zeros());
        }
        let continuous = dx / spec.speed_m_s.get();
        let layer_interval_s = match spec.rate_particles_s {
            Some(rate) => (layer.len() as Real / rate.get()).max(continuous),
            None => continuous,
        };
        Self { spec, layer, direction, layer_interval_s, layers_emitted: 0, blocked_layers: 0, spacing_m: dx, template }
    }

    /// Particles in one layer.
    pub fn layer_size(&self) -> usize {
        self.layer.len()
    }

    /// Layers skipped so far because the nozzle was blocked.
    pub fn blocked_layers(&self) -> u64 {
        self.blocked_layers
    }

    /// Whether some particle lies within [`BLOCKED_SHARE`] of a spacing of
    /// the plane of a layer centred at `centre`, inside the nozzle's radius
    /// plus half a spacing.
    fn blocked(&self, centre: Vec3, particles: &Particles) -> bool {
        let reach = self.spec.radius_m.get() + 0.5 * self.spacing_m;
        let depth = BLOCKED_SHARE * self.spacing_m;
        particles.x.iter().any(|x| {
            let r = x - centre;
            let along = r.dot(&self.direction);
            along.abs() < depth && (r - self.direction * along).norm_squared() < reach * reach
        })
    }

    /// Emits every layer due by time `t_s`; returns how many particles were added.
    pub fn emit(&mut self, t_s: Real, particles: &mut Particles) -> usize {
        let mut added = 0;
        loop {
            let due = self.spec.start_s.get() + self.layers_emitted as Real * self.layer_interval_s;
            let stopped = self.spec.stop_s.is_some_and(|stop| due >= stop.get());
            if due > t_s || stopped {
                return added;
            }
            let speed = self.spec.speed_m_s.get();
            let centre = self.spec.origin.vec() + self.direction * ((t_s - due) * speed);
            let velocity = self.direction * speed;
            self.layers_emitted += 1;
            if self.blocked(centre, particles) {
                self.blocked_layers += 1;
                continue;
            }
            for offset in &self.layer {
                particles.push(NewParticle { x: centre + offset, v: velocity, ..self.template });
            }
            added += self.layer.len();
        }
    }
}

/// A template for the emitted particles of one flowing material (fluid or granular).
pub fn flow_template(mass: Real, h: Real, rest_density: Real, material: u16, phase: Phase) -> NewParticle {
    NewParticle { x: Vec3::zeros(), v: Vec3::zeros(), mass, h, rest_density, material, phase }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jet(rate: Option<Real>) -> Jet {
        let spec = JetSpec {
            origin: Finite3([0.0, 1.0, 0.0]),
            direction: Finite3([0.0, -1.0, 0.0]),
            radius_m: Ranged::new(0.05),
            speed_m_s: Ranged::new(2.0),
            rate_particles_s: rate.map(Ranged::new),
            start_s: Ranged::new(0.0),
            stop_s: Some(Ranged::new(0.1)),
        };
        Jet::new(spec, 0.01, flow_template(1e-3, 0.0155, 1000.0, 0, Phase::Fluid))
    }

    #[test]
    fn continuous_jet_matches_its_flow_rate() {
        let mut j = jet(None);
        let mut p = Particles::default();
        let (mut t, dt) = (0.0, 1.3e-3);
        while t < 0.2 {
            j.emit(t, &mut p);
            // The emitted particles fly on (the nozzle would block otherwise).
            for (x, v) in p.x.iter_mut().zip(&p.v) {
                *x += v * dt;
            }
            t += dt;
        }
        // 0.1 s at 2 m/s through the disc: 20 layers of spacing 0.01 m.
        assert_eq!(p.len(), 20 * j.layer_size());
    }

    #[test]
    fn layers_leave_one_spacing_apart_whatever_the_step() {
        let mut j = jet(None);
        let mut p = Particles::default();
        j.emit(0.0999, &mut p);
        let mut ys: Vec<Real> = p.x.iter().map(|x| x.y).collect();
        ys.sort_by(Real::total_cmp);
        ys.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        assert_eq!(ys.len(), 20);
        for pair in ys.windows(2) {
            assert!((pair[1] - pair[0] - 0.01).abs() < 1e-9);
        }
    }

    #[test]
    fn a_blocked_nozzle_skips_its_layers() {
        let mut j = jet(None);
        let mut p = Particles::default();
        j.emit(0.0, &mut p);
        let first = p.len();
        // The first layer has not moved: the next one would land 0.01 m
        // ahead of the nozzle, but the first still sits at its plane's side.
        for x in p.x.iter_mut() {
            x.y -= 0.002;
        }
        j.emit(0.0051, &mut p);
        assert_eq!((p.len(), j.blocked_layers()), (first, 1), "a layer was emitted into the first");
        // Cleared, the nozzle emits again.
        for x in p.x.iter_mut() {
            x.y -= 0.02;
        }
        j.emit(0.0101, &mut p);
        assert_eq!((p.len(), j.blocked_layers()), (2 * first, 1));
    }

    #[test]
    fn rate_limits_emission() {
        let mut j = jet(Some(1000.0));
        let mut p = Particles::default();
        j.emit(0.099, &mut p);
        assert!((p.len() as Real - 100.0).abs() <= j.layer_size() as Real, "{}", p.len());
    }
}
