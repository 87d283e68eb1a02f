//! Merging of small free fluid particles, after the merge step of Winchenbach,
//! Hochstetter & Kolb ("Infinite continuous adaptivity for incompressible SPH",
//! SIGGRAPH 2017), beyond the thesis.
//!
//! Porous bodies make small fluid particles: drops they emit (thesis 6.5.2,
//! at least a tenth of a particle) and absorbed particles that shrank (6.5.1,
//! h = h0 (m/m0)^(1/3), Eq 3.19) and then left the body. Away from a porous
//! body nothing makes them grow again, and their h sets the time step of the
//! whole scene. A fluid particle below [`MERGE_BELOW_SHARE`] of its material's
//! sampled mass with no porous neighbour is merged into its lightest neighbour
//! of the same material: the receiver takes the sum of both masses, the
//! mass-weighted mean of both velocities (momentum exact) and of both
//! positions (the centre of mass stays), and h from its new mass (Eq 3.19);
//! the small particle is removed, every other id stays. Of neighbouring small
//! particles the lightest gives and the others wait for a later step, and a
//! receiver takes one per step (`merge` says how, without an order, so that
//! a split run merges as one rank does). Winchenbach et al.
//! also split large particles and blend the change over several steps; soak
//! merges at once (a merged pair is at most 1.3 particles) and does not split.
//! Particles beside a porous body are left to it: it absorbs them whole at
//! their floor.
//!
//! Runs in the last hook of the step, on the steps no other behaviour changed
//! the particles (the neighbour lists are then still this step's).

use crate::behaviours::porous_lenaerts2009::PorousFields;
use super::porous_lenaerts2009::PorousLenaerts2009;
use super::{BuildContext, Method, NoTable, Use};
use crate::materials::Material;
use crate::particles::{Particles, PermuteScratch, Phase};
use crate::pipeline::{Behaviour, Stage, StepContext};
use crate::{Real, Vec3};

/// Fluid particles below this share of a sampled particle's mass merge; h is
/// then at least 0.67 h0, so the step stays within 1.5× of a full particle's.
pub const MERGE_BELOW_SHARE: Real = 0.3;

#[derive(Default)]
pub struct MergingWinchenbach2017 {
    doomed: Vec<bool>,
    scratch: PermuteScratch,
}

impl MergingWinchenbach2017 {
    /// Marks donors and merges each into its receiver; returns whether any
    /// merged. A donor is a small particle with no porous neighbour that is
    /// lighter than every other such neighbour (mass, then id); it gives to
    /// its lightest fluid neighbour of the same material, which is never a
    /// donor, and a receiver asked by several takes the lightest. Every choice
    /// reads only its neighbourhood (no order), so a run split over ranks
    /// merges the same pairs as one rank; the others wait for a later step.
    fn merge(&mut self, ctx: &mut StepContext) -> bool {
        let lists = ctx.neighbours;
        let materials = ctx.materials;
        let p: &mut Particles = ctx.particles;
        let n = p.len();
        let porosity: Option<&[Real]> = p.optional.block::<PorousFields>().map(|q| &q.porosity[..]);
        let lighter = |p: &Particles, a: usize, b: usize| (p.mass[a], p.id[a]) < (p.mass[b], p.id[b]);
        let mut eligible: Vec<bool> = (0..n)
            .map(|i| {
                p.phase[i] == Phase::Fluid
                    && p.mass[i] < MERGE_BELOW_SHARE * materials[p.material[i] as usize].particle_mass_kg
                    && !porosity.is_some_and(|phi| lists.of(i).0.iter().any(|&j| phi[j as usize] > 0.0))
            })
            .collect();
        // A donor reads its neighbours' eligibility, which reads theirs: the ghosts take their owners'.
        if let Some(d) = ctx.decomposition.as_deref_mut() {
            d.refresh_fields(&mut [], &mut [], &mut [&mut eligible]);
        }
        let same_fluid = |p: &Particles, i: usize, j: usize| p.phase[j] == Phase::Fluid && p.material[j] == p.material[i];
        // Each donor's receiver.
        let asks: Vec<Option<usize>> = (0..n)
            .map(|i| {
                let js = lists.of(i).0.iter().map(|&j| j as usize).filter(|&j| j != i && same_fluid(p, i, j));
                if !eligible[i] || js.clone().any(|j| eligible[j] && lighter(p, j, i)) {
                    return None;
                }
                js.min_by(|&a, &b| p.mass[a].total_cmp(&p.mass[b]).then(p.id[a].cmp(&p.id[b])))
            })
            .collect();
        // Each receiver's donor: the lightest that asked it.
        let mut donor: Vec<Option<usize>> = vec![None; n];
        for (i, r) in asks.iter().enumerate() {
            if let Some(r) = *r {
                if donor[r].is_none_or(|d| lighter(p, i, d)) {
                    donor[r] = Some(i);
                }
            }
        }
        self.doomed.clear();
        self.doomed.resize(n, false);
        for (r, d) in donor.iter().enumerate() {
            let Some(i) = *d else { continue };
            let (mi, mr) = (p.mass[i], p.mass[r]);
            let m = mi + mr;
            let momentum: Vec3 = p.v[i] * mi + p.v[r] * mr;
            p.x[r] = (p.x[i] * mi + p.x[r] * mr) / m;
            p.v[r] = momentum / m;
            p.mass[r] = m;
            let material = &materials[p.material[r] as usize];
            p.h[r] = material.smoothing_length_m * (m / material.particle_mass_kg).cbrt();
            self.doomed[i] = true;
        }
        let any = self.doomed.iter().any(|&d| d);
        let Some(d) = ctx.decomposition.as_deref_mut() else { return any };
        if !d.any(any) {
            return false;
        }
        d.refresh_fields(&mut [&mut p.x, &mut p.v], &mut [&mut p.mass, &mut p.h], &mut [&mut self.doomed]);
        true
    }
}

impl Method for MergingWinchenbach2017 {
    const NAME: &'static str = "merging_winchenbach2017";
    const SUMMARY: &'static str = "Merges small free fluid particles into a neighbour, keeping mass and momentum (after Winchenbach et al. 2017).";
    /// No table: it comes with what makes particles small.
    type Params = NoTable;
    const USE: Use = Use { has_table: false, ..Use::ANY };

    /// Present in scenes where something makes particles small (porous materials).
    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        let needed = ctx.materials.iter().any(|m| m.uses(<PorousLenaerts2009 as Method>::NAME));
        needed.then(|| Box::new(Self::default()) as Box<dyn Behaviour>)
    }
}

impl Behaviour for MergingWinchenbach2017 {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// No parameters (the particle mass it compares with is the material's, read each step).
    fn update_parameters(&mut self, _materials: &[Material]) {}

    fn stages(&self) -> &'static [Stage] {
        &[Stage::MassExchange]
    }

    fn run(&mut self, _stage: Stage, _ctx: &mut StepContext) {}

    /// Split over ranks, the ranks skip the same steps and refresh the
    /// ghosts of what merged before they remove the donors together.
    fn decomposes(&self) -> bool {
        true
    }

    fn change_particles(&mut self, _dt: Real, ctx: &mut StepContext) {
        let changed = ctx.particles.version() != ctx.particles_version_at_lists;
        if ctx.on_any_rank(changed) {
            return;
        }
        if self.merge(ctx) {
            let doomed = std::mem::take(&mut self.doomed);
            ctx.remove_particles(&doomed, &mut self.scratch);
            self.doomed = doomed;
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;
    use crate::{Real, Vec3};

    /// Two fluid particles and a porous body far away: the small one merges
    /// into the other with mass, momentum and centre of mass kept.
    #[test]
    fn a_small_free_particle_merges_keeping_mass_and_momentum() {
        let text = r#"
name = "merge"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.water]
kind = "fluid"
[materials.sponge]
kind = "rigid"
[materials.sponge.porous_lenaerts2009]
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.04, 0.02, 0.02] } }
[[bodies]]
material = "sponge"
motion = "static"
shape = { box = { min = [1.0, 1.0, 1.0], max = [1.02, 1.02, 1.02] } }
"#;
        let mut sim = Scene::parse(text, "merge.toml").unwrap().instantiate().unwrap();
        let water = |s: &crate::Simulation| {
            (0..s.particles.len()).filter(|&i| s.particles.phase[i] == crate::Phase::Fluid).collect::<Vec<_>>()
        };
        let w = water(&sim);
        assert_eq!(w.len(), 2);
        let (a, b) = (w[0], w[1]);
        let full = sim.particles.mass[a];
        sim.particles.mass[b] = 0.1 * full;
        sim.particles.v[a] = Vec3::new(1.0, 0.0, 0.0);
        sim.particles.v[b] = Vec3::new(0.0, 2.0, 0.0);
        let keep = sim.particles.id[a];
        let (mass0, momentum0): (Real, Vec3) = (1.1 * full, Vec3::new(full, 0.2 * full, 0.0));
        let centre0 = (sim.particles.x[a] * full + sim.particles.x[b] * 0.1 * full) / (1.1 * full);
        sim.step().unwrap();
        let w = water(&sim);
        assert_eq!(w.len(), 1, "the small particle merged");
        let r = w[0];
        assert_eq!(sim.particles.id[r], keep, "the receiver keeps its id");
        assert!((sim.particles.mass[r] - mass0).abs() < 1e-15 * mass0);
        let momentum = sim.particles.v[r] * sim.particles.mass[r];
        let dt = sim.diagnostics().dt_s;
        assert!((momentum - momentum0).norm() < 1e-12 * momentum0.norm(), "{momentum:?} vs {momentum0:?}");
        // The centre of mass moved with the momentum over the step.
        let centre = sim.particles.x[r];
        assert!((centre - (centre0 + momentum0 / mass0 * dt)).norm() < 1e-6, "{centre:?}");
    }
}
