//! Emission into empty space (thesis 6.5.2): a porous particle whose expulsion
//! velocity (pore pressure and gravity, without capillarity) points into space
//! no particle occupies exchanges with a virtual empty neighbour one spacing
//! downstream by Eq 6.7. That neighbour is air: it neither sucks nor presses
//! (P^c = P^p = 0), so in the difference form of the gradients water leaves at
//! K/(φµ) ((P^p − P^c)/dx + ρ g·d̂) when that is positive — a saturated body
//! drips, a squeezed one is pressed out, and capillarity holds the water of a
//! damp one. What that flow owes
//! accumulates per particle (`PorousFields::emission_due_kg`, a count, not
//! mass); once it reaches [`NEW_PARTICLE_SHARE`] of a full fluid particle and
//! the particle holds at least that much, a new fluid particle of that mass is
//! made from the absorbed water, so mass moves exactly from m_p to the new
//! particle and no new particle is below that share. Its place is one spacing along that
//! velocity; if a particle is closer than half a spacing there, up to
//! [`PLACEMENT_TRIES`] places are drawn in a sphere of half a particle radius
//! around it (Adams et al. 2007 as the thesis uses it), and with none free the
//! particle waits. Where two particles want places closer than that to each
//! other, the one of lower id makes its particle and the other waits: each
//! is judged by its neighbourhood, not in an order, and new ids follow their
//! emitters' ids, so a run split over ranks makes the same particles with the
//! same ids as one rank. The draws are a hash of the particle's id and the
//! step, so runs replay bitwise. New particles are small and grow by taking water back
//! (the exchange of the main module). The first fluid material of the scene is
//! the one emitted.

use super::{Flow, Participant, PorousFields};
use crate::behaviours::thin_boundary_lenaerts2009::ThinBoundaryParams;
use crate::neighbours::for_each_neighbour;
use crate::particles::{NewParticle, Phase};
use crate::pipeline::StepContext;
use crate::{Real, Vec3};

/// A new particle is made once this share of a full fluid particle is due.
pub const NEW_PARTICLE_SHARE: Real = 0.1;
/// Places tried around the target before a particle waits for a later step.
pub const PLACEMENT_TRIES: u32 = 8;
/// No particle may be closer than this share of a spacing to a new one.
const MIN_DISTANCE_SHARE: Real = 0.5;
/// Thin-boundary particles keep this many times that distance from a new one: just
/// under a spacing, so that the place one spacing from the emitting particle
/// counts as free despite round-off.
const SOLID_DISTANCE_SHARE: Real = 1.9;

/// Creates the new fluid particles that porous particles owe to empty space;
/// returns how many this rank made. `spacing` is dx; `expulsion` the
/// expulsion velocities (a split run refreshes its ghosts' first).
pub(super) fn emit_into_void(
    parts: &[Participant],
    expulsion: &mut [Vec3],
    dt: Real,
    spacing: Real,
    ctx: &mut StepContext,
) -> usize {
    let Some(fluid_material) = ctx.materials.iter().position(|m| m.phase == Phase::Fluid) else { return 0 };
    ctx.refresh_ghosts(&mut [expulsion], &mut [], &mut []);
    let fluid = &ctx.materials[fluid_material];
    let (full_mass, full_h, rest_density) =
        (fluid.particle_mass_kg, fluid.smoothing_length_m, fluid.rest_density_kg_m3);
    let min_distance = MIN_DISTANCE_SHARE * spacing;
    // Every emitter this rank sees, ghosts too: one across a cut may take the place an own one wants.
    let candidates: Vec<Candidate> = (0..ctx.particles.len())
        .filter_map(|i| candidate(parts[i], expulsion[i], i, dt, (spacing, full_mass), ctx))
        .collect();
    let owned = ctx.decomposition.as_deref().map(|d| d.owned());
    let mut made: Vec<Candidate> = uncontested(&candidates, min_distance)
        .into_iter()
        .filter(|c| owned.is_none_or(|o| o[c.emitter]))
        .collect();
    made.sort_unstable_by_key(|c| c.id);
    // The new particles' ids follow their emitters' ids over all ranks.
    let mine: Vec<u32> = made.iter().map(|c| c.id).collect();
    let all = match ctx.decomposition.as_deref_mut() {
        Some(d) => {
            let mut all = d.share(&mine).concat();
            all.sort_unstable();
            all
        }
        None => mine,
    };
    let porous = ctx.particles.optional.block_mut::<PorousFields>().expect("porous particles");
    let masses: Vec<Real> = made
        .iter()
        .map(|c| {
            let i = c.emitter;
            let mass = porous.emission_due_kg[i].min(porous.absorbed_mass_kg[i]).min(full_mass);
            porous.absorbed_mass_kg[i] -= mass;
            porous.emission_due_kg[i] -= mass;
            mass
        })
        .collect();
    if let Some(d) = ctx.decomposition.as_deref_mut() {
        d.refresh_columns(&mut [&mut porous.absorbed_mass_kg, &mut porous.emission_due_kg]);
    }
    let first_id = ctx.particles.next_id();
    for (c, mass) in made.iter().zip(masses) {
        let k = all.binary_search(&c.id).expect("every rank shares what it makes");
        let v = ctx.particles.v[c.emitter];
        ctx.particles.push_as(
            first_id + k as u32,
            NewParticle {
                x: c.at,
                // The body's velocity: the pore velocity moved the mass, not the particle.
                v,
                mass,
                h: full_h * (mass / full_mass).cbrt(),
                rest_density,
                material: fluid_material as u16,
                phase: Phase::Fluid,
            },
        );
    }
    ctx.particles.reserve_ids_below(first_id + all.len() as u32);
    made.len()
}

/// A place a porous particle wants to make a new particle at this step.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    /// The emitting particle's index and id.
    emitter: usize,
    id: u32,
    at: Vec3,
}

/// What particle `i` owes to empty space over `dt` (added to its
/// `emission_due_kg`), and the free place where it makes a new particle now
/// if it owes and holds enough (a share of `full_mass`, dx `spacing` away).
fn candidate(
    part: Participant,
    expulsion: Vec3,
    i: usize,
    dt: Real,
    (spacing, full_mass): (Real, Real),
    ctx: &mut StepContext,
) -> Option<Candidate> {
    let speed = expulsion.norm();
    if !part.porous || part.source_weight <= 0.0 || speed == 0.0 {
        return None;
    }
    let min_distance = MIN_DISTANCE_SHARE * spacing;
    let direction = expulsion / speed;
    let target = ctx.particles.x[i] + direction * spacing;
    if !is_free(ctx, i, &target, min_distance) {
        // Space is occupied downstream: the exchange with neighbours handles it.
        return None;
    }
    // The pore velocity towards a virtual empty neighbour at `target`, in the
    // difference form of the gradients: air neither sucks (P^c = 0) nor
    // presses (P^p = 0), so water leaves where P^p − P^c over a spacing and
    // gravity push it out, and capillarity holds it back otherwise.
    let drive = (part.pore_pressure - part.capillary) / spacing + ctx.gravity_m_s2.dot(&direction) * part.fluid_density;
    if drive <= 0.0 {
        return None;
    }
    let rate = Flow::void_rate(part, direction * (drive * part.mobility), spacing, ctx.particles.h[i]);
    let (id, step) = (ctx.particles.id[i], ctx.step);
    let porous = ctx.particles.optional.block_mut::<PorousFields>().expect("porous particles");
    porous.emission_due_kg[i] += rate * dt;
    let smallest = NEW_PARTICLE_SHARE * full_mass;
    if porous.emission_due_kg[i] < smallest || porous.absorbed_mass_kg[i] < smallest {
        return None;
    }
    let at = (0..=PLACEMENT_TRIES)
        .map(|k| jittered(target, spacing, id, step, k))
        .find(|x| is_free(ctx, i, x, min_distance))?;
    Some(Candidate { emitter: i, id, at })
}

/// The candidates no candidate of an emitter with a lower id is closer than
/// `min_distance` to. Each is judged by its neighbourhood alone, not in an
/// order, so a split run keeps the same ones as one rank does; the others wait.
fn uncontested(candidates: &[Candidate], min_distance: Real) -> Vec<Candidate> {
    let cell = |x: &Vec3| x.map(|c| (c / min_distance).floor() as i64);
    let mut grid: std::collections::HashMap<nalgebra::Vector3<i64>, Vec<usize>> = Default::default();
    for (k, c) in candidates.iter().enumerate() {
        grid.entry(cell(&c.at)).or_default().push(k);
    }
    let offsets = (-1..=1).flat_map(|a| (-1..=1).flat_map(move |b| (-1..=1).map(move |c| nalgebra::Vector3::new(a, b, c))));
    candidates
        .iter()
        .filter(|c| {
            let home = cell(&c.at);
            !offsets.clone().any(|o| {
                grid.get(&(home + o)).is_some_and(|ks| {
                    ks.iter().any(|&k| candidates[k].id < c.id && (candidates[k].at - c.at).norm() < min_distance)
                })
            })
        })
        .copied()
        .collect()
}

/// Whether no particle (among `i`'s neighbours) is
/// closer than `min_distance` to `at`, and no particle of a thin boundary
/// (cloth, shells) closer than about a spacing, where its collision handling
/// would push the new particle away at once (measured in `wet_cloth_on_sphere`
/// over 0.6 s: new drops reached 21.6 m/s without this rule, 2.7 m/s with it,
/// against 2.4 m/s of free fall from the cloth).
///
/// Nor may it be inside a wall or a collider (a place the collider would push
/// a particle out of), or closer than `min_distance` to a boundary particle: a
/// saturated body resting on the floor made its drops inside the floor.
fn is_free(ctx: &StepContext, i: usize, at: &Vec3, min_distance: Real) -> bool {
    let (x, material) = (&ctx.particles.x, &ctx.particles.material);
    let thin = |j: usize| ctx.materials[material[j] as usize].params::<ThinBoundaryParams>().is_some();
    let keep = |j: usize| if thin(j) { SOLID_DISTANCE_SHARE * min_distance } else { min_distance };
    let inside_a_collider = ctx.colliders.iter().any(|c| c.enforce(&mut at.clone(), &mut Vec3::zeros()));
    let (walls, _) = ctx.boundary_neighbours.of(i);
    let near_a_wall = walls.iter().any(|&b| (ctx.boundary.x[b as usize] - at).norm() < min_distance);
    if inside_a_collider || near_a_wall {
        return false;
    }
    let mut clear = true;
    for_each_neighbour(ctx.neighbours, i, &x[i], x, |j, _, _| clear &= (x[j] - at).norm() >= keep(j));
    clear && (x[i] - at).norm() >= keep(i)
}

/// Try `k` of the places around `target`: the target itself first, then points
/// drawn uniformly in a sphere of half a particle radius (dx/4).
fn jittered(target: Vec3, spacing: Real, id: u32, step: u64, k: u32) -> Vec3 {
    if k == 0 {
        return target;
    }
    let radius = 0.25 * spacing;
    let mut state = (id as u64) << 32 ^ step.rotate_left(17) ^ (k as u64) << 56;
    loop {
        let mut unit = || {
            state = splitmix64(state);
            (state >> 11) as Real / (1u64 << 53) as Real * 2.0 - 1.0
        };
        let offset = Vec3::new(unit(), unit(), unit());
        if offset.norm_squared() <= 1.0 {
            return target + offset * radius;
        }
    }
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jittered_places_stay_within_half_a_radius_and_repeat() {
        let target = Vec3::new(1.0, 2.0, 3.0);
        for k in 1..20 {
            let a = jittered(target, 0.02, 7, 100, k);
            assert!((a - target).norm() <= 0.005 + 1e-12);
            assert_eq!(a, jittered(target, 0.02, 7, 100, k), "deterministic");
        }
        assert_ne!(jittered(target, 0.02, 7, 100, 1), jittered(target, 0.02, 7, 101, 1));
    }
}
