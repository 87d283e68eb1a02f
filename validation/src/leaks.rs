//! `leaks` case (issue 4, VALIDATION.md "No leaks"): fluid against two cloths
//! (thesis 4.4.1) and an elastic bowl (Fig 4.5), counting the fluid particles
//! that go through:
//! - a trampoline: a 0.3 m block of water dropped from 0.2 m onto a cloth pinned
//!   along its four edges, which sags under it;
//! - the same water on a thin elastic membrane (two particle layers, E = 3e5 Pa,
//!   pinned along its edges) with the thin boundary of Eq 4.11–4.14;
//! - the jet-struck cloth of Fig 4.7 (built-in scene `jet_on_cloth`): a jet at
//!   2 m/s against a cloth hanging from its top edge.
//!
//! A fluid particle seen on the fluid's side of the cloth inside its frame and
//! later more than a spacing on the other side (the cloth's position under a
//! particle is that of the nearest cloth particle along the sheet) has gone
//! through it; water that spills around the frame and comes back from the other
//! side does not count, because it left the frame in between. Without the
//! explicit collision handling of Eq 4.13–4.14 the trampoline leaks (48
//! particles measured, 2026-12-13). Since collisions conserve momentum (the
//! sheet takes what the water loses, 2026-12-16) the membrane feels the water's
//! impact: at E = 1e5 Pa it stretched open and leaked 326, so the membrane is
//! E = 3e5 Pa (still soft, rubber is 1e6–1e7): 0 with the thin boundary, 96
//! without it. At E = 1e6 Pa it would hold even without the thin boundary, and
//! the case would test nothing.

use super::{CaseReport, Check};
use soak_core::particles::Phase;
use soak_core::scene::builtin_text;
use soak_core::{Real, Simulation};
use std::collections::{BTreeSet, HashMap};
use std::time::Instant;

/// A sheet pinned along its four edges over a floor, a 0.3 m block of water
/// dropped on it from 0.2 m: `sheet` holds the sheet's material tables and its
/// `[[bodies]]` entry up to its shape.
fn trampoline(name: &str, sheet: &str) -> String {
    format!(
        r#"
name = "{name}"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 30.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
{sheet}
pinned = [
    {{ box = {{ min = [-1.0, 0.0, -1.0], max = [0.01, 1.0, 1.0] }} }},
    {{ box = {{ min = [0.39, 0.0, -1.0], max = [1.0, 1.0, 1.0] }} }},
    {{ box = {{ min = [-1.0, 0.0, -1.0], max = [1.0, 1.0, 0.01] }} }},
    {{ box = {{ min = [-1.0, 0.0, 0.39], max = [1.0, 1.0, 1.0] }} }},
]
[[bodies]]
material = "water"
shape = {{ box = {{ min = [0.06, 0.5, 0.06], max = [0.34, 0.8, 0.34] }} }}
[[colliders]]
plane = {{ point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }}
"#
    )
}

/// The trampoline of cloth.
const CLOTH_SHEET: &str = r#"[materials.linen]
kind = "cloth"
rest_density_kg_m3 = 300.0
[materials.linen.cloth_lenaerts2009]
stretch_stiffness_n_m = 3000.0
damping_ratio = 0.5
[[bodies]]
material = "linen"
shape = { sheet = { corner = [0.0, 0.3, 0.0], edge_u = [0.4, 0.0, 0.0], edge_v = [0.0, 0.0, 0.4] } }"#;

/// A thin elastic membrane (two particle layers, soft) with the thin boundary of Eq 4.11–4.14.
const MEMBRANE_SHEET: &str = r#"[materials.membrane]
kind = "elastic"
rest_density_kg_m3 = 1000.0
[materials.membrane.elastic_becker2009]
youngs_modulus_pa = 3e5
poisson_ratio = 0.3
[materials.membrane.thin_boundary_lenaerts2009]
boundary_stiffness_n_m = 1.3e-2
friction = 0.1
[[bodies]]
material = "membrane"
shape = { box = { min = [0.0, 0.26, 0.0], max = [0.4, 0.3, 0.4] } }"#;

/// The fluid inside a sheet's frame at one moment.
struct SheetSample {
    /// Per fluid particle: `Some(true)` on the fluid's side of the sheet,
    /// `Some(false)` more than a spacing beyond it, `None` between.
    sides: HashMap<u32, Option<bool>>,
    /// How many are within a spacing of the sheet.
    touching: usize,
}

/// What one sheet's run measured.
struct SheetRun {
    /// Fluid particles that went through it.
    leaked: usize,
    /// The most fluid particles within a spacing of it at once: water that never
    /// reaches the sheet cannot leak through it.
    most_touching: usize,
    particles: usize,
    steps: u64,
}

/// The fewest fluid particles that must touch each sheet at once: the jet's
/// section, π (0.04/0.02)² ≈ 12 particles at `jet_on_cloth`'s spacing (the
/// trampolines' water lands with a 14 × 14 footprint).
const MIN_TOUCHING: usize = 12;

/// One sheet to leak through: its normal axis, which way the fluid comes
/// from along it, and the inside of its frame in the two other axes.
struct Sheet {
    name: &'static str,
    normal_axis: usize,
    /// +1: the fluid starts at larger coordinates along the normal; −1: smaller.
    fluid_side: Real,
    frame: [(Real, Real); 2],
    duration_s: Real,
}

const SHEETS: [Sheet; 3] = [
    Sheet { name: "trampoline", normal_axis: 1, fluid_side: 1.0, frame: [(0.02, 0.38), (0.02, 0.38)], duration_s: 1.0 },
    Sheet {
        name: "elastic_trampoline",
        normal_axis: 1,
        fluid_side: 1.0,
        frame: [(0.02, 0.38), (0.02, 0.38)],
        duration_s: 1.0,
    },
    Sheet {
        name: "jet_on_cloth",
        normal_axis: 0,
        fluid_side: -1.0,
        frame: [(0.12, 0.48), (0.12, 0.48)],
        duration_s: 1.2,
    },
];

impl Sheet {
    fn tangent_axes(&self) -> [usize; 2] {
        match self.normal_axis {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        }
    }

    /// Where the fluid inside the frame is against the sheet now ([`SheetSample`]).
    fn sample(&self, sim: &Simulation, dx: Real) -> SheetSample {
        let p = &sim.particles;
        self.sample_of(&p.x, &p.phase, &p.id, dx)
    }

    /// [`Sheet::sample`] on particle arrays. The sheet's depth under a particle
    /// is that of the sheet particles in its cell (spacing `dx`, across the
    /// normal), or, where the cell has none (a hole, or a sheet sampled coarser
    /// than `dx`), that of the nearest cell that has some: a particle that goes
    /// through a hole counts like any other.
    fn sample_of(&self, x: &[soak_core::Vec3], phase: &[Phase], id: &[u32], dx: Real) -> SheetSample {
        let mut sample = SheetSample { sides: HashMap::new(), touching: 0 };
        let Some(sheet) = self.sheet_depths(x, phase, dx) else { return sample };
        for (i, depth, cell) in self.fluid_in_frame(x, phase, dx) {
            let (far, near) = nearest_cell_value(&sheet, cell);
            let side = if depth > far {
                Some(true)
            } else if depth < far - dx {
                Some(false)
            } else {
                None
            };
            sample.sides.insert(id[i], side);
            // Within a spacing (and a half, the slack of a resting contact) of
            // the sheet's near side, or in the sheet.
            sample.touching += (depth <= near + 1.5 * dx && depth >= far - dx) as usize;
        }
        sample
    }

    /// The sheet's extent per cell across the normal (spacing `dx`): its far
    /// and near sides, as depths along the normal toward the fluid
    /// (coordinate × `fluid_side`); `None` without sheet particles.
    fn sheet_depths(
        &self,
        x: &[soak_core::Vec3],
        phase: &[Phase],
        dx: Real,
    ) -> Option<HashMap<(i64, i64), (Real, Real)>> {
        let mut cells: HashMap<(i64, i64), (Real, Real)> = HashMap::new();
        for i in (0..x.len()).filter(|&i| matches!(phase[i], Phase::Cloth | Phase::Elastic)) {
            let depth = x[i][self.normal_axis] * self.fluid_side;
            let (far, near) = cells.entry(self.cell(&x[i], dx)).or_insert((Real::MAX, Real::MIN));
            (*far, *near) = (far.min(depth), near.max(depth));
        }
        (!cells.is_empty()).then_some(cells)
    }

    /// (index, depth along the normal toward the fluid, cell) of every fluid particle inside the frame.
    fn fluid_in_frame<'a>(
        &'a self,
        x: &'a [soak_core::Vec3],
        phase: &'a [Phase],
        dx: Real,
    ) -> impl Iterator<Item = (usize, Real, (i64, i64))> + 'a {
        let [a, b] = self.tangent_axes();
        let inside = move |x: &soak_core::Vec3| {
            (self.frame[0].0..self.frame[0].1).contains(&x[a]) && (self.frame[1].0..self.frame[1].1).contains(&x[b])
        };
        (0..x.len())
            .filter(move |&i| phase[i] == Phase::Fluid && inside(&x[i]))
            .map(move |i| (i, x[i][self.normal_axis] * self.fluid_side, self.cell(&x[i], dx)))
    }

    /// Runs the sheet's scene and returns what crossed and touched it.
    fn leaked(&self) -> Result<SheetRun, String> {
        let scene = match self.name {
            "trampoline" => super::parse_scene(&trampoline("leaks_trampoline", CLOTH_SHEET), "validation:leaks"),
            "elastic_trampoline" => {
                super::parse_scene(&trampoline("leaks_elastic_trampoline", MEMBRANE_SHEET), "validation:leaks")
            }
            name => super::parse_scene(builtin_text(name).ok_or("missing built-in scene")?, name),
        }
        .map_err(|e| e.to_string())?;
        let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
        let dx = sim.settings.particle_spacing_m;
        let mut leaked = BTreeSet::new();
        let mut last_side: HashMap<u32, bool> = HashMap::new();
        let mut most_touching = 0;
        while sim.time_s() < self.duration_s {
            sim.step().map_err(|e| e.to_string())?;
            if sim.step_count() % 10 != 0 {
                continue;
            }
            // The last side each particle was seen on while it stayed inside the
            // frame; on the fluid's side then and beyond the cloth now: through it.
            let SheetSample { sides: now, touching } = self.sample(&sim, dx);
            most_touching = most_touching.max(touching);
            last_side.retain(|id, _| now.contains_key(id));
            for (id, side) in now {
                match (side, last_side.get(&id)) {
                    (Some(false), Some(true)) => {
                        leaked.insert(id);
                    }
                    (Some(s), _) => {
                        last_side.insert(id, s);
                    }
                    (None, _) => {}
                }
            }
        }
        Ok(SheetRun { leaked: leaked.len(), most_touching, particles: sim.particles.len(), steps: sim.step_count() })
    }

    fn cell(&self, x: &soak_core::Vec3, dx: Real) -> (i64, i64) {
        let [a, b] = self.tangent_axes();
        ((x[a] / dx).round() as i64, (x[b] / dx).round() as i64)
    }
}

/// The value of `cells` at `cell`, or at the nearest cell that has one
/// (the closest cell of the first square ring around it that has any).
/// `cells` must not be empty.
fn nearest_cell_value<T: Copy>(cells: &HashMap<(i64, i64), T>, cell: (i64, i64)) -> T {
    if let Some(&v) = cells.get(&cell) {
        return v;
    }
    for ring in 1i64.. {
        let mut best: Option<(i64, T)> = None;
        for da in -ring..=ring {
            for db in -ring..=ring {
                if da.abs() != ring && db.abs() != ring {
                    continue;
                }
                if let Some(&v) = cells.get(&(cell.0 + da, cell.1 + db)) {
                    let d2 = da * da + db * db;
                    if best.is_none_or(|(bd, _)| d2 < bd) {
                        best = Some((d2, v));
                    }
                }
            }
        }
        if let Some((_, v)) = best {
            return v;
        }
    }
    unreachable!("the rings grow until they meet a cell of a non-empty map")
}

/// How far below the rim (in spacings) a particle must stay to count for the bowl.
/// The rim dips when the bowl lands, and water sloshing over it 2 spacings
/// below the undeformed rim was once counted as a leak (measured: a particle at
/// 0.03 m below the rim height on its way over, 2026-12-13).
const RIM_BAND_SPACINGS: Real = 3.0;

/// The elastic bowl of Fig 4.5 (built-in `bowl_of_water`), dropped with its
/// water: a fluid particle seen inside the bowl's inner sphere and later more
/// than a spacing outside its outer sphere, well below the rim both times
/// ([`RIM_BAND_SPACINGS`]), went through the wall. The bowl's centre follows its
/// centre of mass.
fn bowl_leaks(duration_s: Real) -> Result<(usize, usize, u64), String> {
    let scene = super::parse_scene(builtin_text("bowl_of_water").ok_or("missing built-in scene")?, "bowl_of_water")
        .map_err(|e| e.to_string())?;
    let Some(soak_core::scene::Shape::Bowl { centre, radius_m, thickness_m }) = scene
        .bodies
        .iter()
        .map(|b| b.get_ref().base.shape.clone())
        .find(|s| matches!(s, soak_core::scene::Shape::Bowl { .. }))
    else {
        return Err("bowl_of_water has no bowl".into());
    };
    let (outer, inner) = (radius_m.get(), radius_m.get() - thickness_m.get());
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let dx = sim.settings.particle_spacing_m;
    let bowl_centre_of_mass = |sim: &Simulation| {
        let p = &sim.particles;
        let (mut sum, mut mass) = (soak_core::Vec3::zeros(), 0.0);
        for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Elastic) {
            sum += p.x[i] * p.mass[i];
            mass += p.mass[i];
        }
        sum / mass
    };
    let offset = centre.vec() - bowl_centre_of_mass(&sim);
    let mut leaked = BTreeSet::new();
    let mut was_inside: HashMap<u32, bool> = HashMap::new();
    while sim.time_s() < duration_s {
        sim.step().map_err(|e| e.to_string())?;
        if sim.step_count() % 10 != 0 {
            continue;
        }
        let c = bowl_centre_of_mass(&sim) + offset;
        let p = &sim.particles;
        let below_rim: HashMap<u32, Real> = (0..p.len())
            .filter(|&i| p.phase[i] == Phase::Fluid && p.x[i].y < c.y - RIM_BAND_SPACINGS * dx)
            .map(|i| (p.id[i], (p.x[i] - c).norm()))
            .collect();
        was_inside.retain(|id, _| below_rim.contains_key(id));
        for (id, d) in below_rim {
            if d < inner {
                was_inside.insert(id, true);
            } else if d > outer + dx && was_inside.get(&id) == Some(&true) {
                leaked.insert(id);
            }
        }
    }
    Ok((leaked.len(), sim.particles.len(), sim.step_count()))
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let mut checks = Vec::new();
    let (mut total, mut particles, mut steps) = (0, 0, 0);
    for sheet in &SHEETS {
        let run = sheet.leaked()?;
        total += run.leaked;
        particles = particles.max(run.particles);
        steps += run.steps;
        checks.push(Check::reported(format!("leaked_{}", sheet.name), run.leaked as Real));
        checks.push(Check::at_least(
            format!("touching_{}", sheet.name),
            run.most_touching as Real,
            MIN_TOUCHING as Real,
        ));
    }
    let (leaked, n, s) = bowl_leaks(1.0)?;
    total += leaked;
    particles = particles.max(n);
    steps += s;
    checks.push(Check::reported("leaked_bowl", leaked as Real));
    checks.insert(0, Check::bounded("leaked_particles", total as Real, 0.0));
    Ok(CaseReport::from_checks(
        "leaks",
        particles,
        steps,
        start.elapsed().as_secs_f64(),
        "fluid particles that go through a cloth (trampoline under dropped water; jet on a hanging cloth), a thin elastic membrane under the same water, or an elastic bowl (dropped with its water): 0".into(),
        checks,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use soak_core::Vec3;

    /// A horizontal sheet at y = 0.3 (spacing 0.02) over the trampoline's
    /// frame with a hole three cells wide, and two fluid particles in the hole:
    /// one above the sheet, one well below it.
    fn holed_sheet() -> (Vec<Vec3>, Vec<Phase>, Vec<u32>) {
        let dx = 0.02;
        let (mut x, mut phase) = (Vec::new(), Vec::new());
        for i in 0..=20 {
            for k in 0..=20 {
                if (9..=11).contains(&i) && (9..=11).contains(&k) {
                    continue;
                }
                x.push(Vec3::new(i as Real * dx, 0.3, k as Real * dx));
                phase.push(Phase::Cloth);
            }
        }
        x.push(Vec3::new(0.2, 0.33, 0.2));
        x.push(Vec3::new(0.2, 0.25, 0.2));
        phase.extend([Phase::Fluid, Phase::Fluid]);
        let id = (0..x.len() as u32).collect();
        (x, phase, id)
    }

    #[test]
    fn particles_in_a_hole_of_the_sheet_are_counted() {
        let (x, phase, id) = holed_sheet();
        let sides = SHEETS[0].sample_of(&x, &phase, &id, 0.02).sides;
        let (above, below) = (id[id.len() - 2], id[id.len() - 1]);
        assert_eq!(sides.get(&above), Some(&Some(true)));
        assert_eq!(sides.get(&below), Some(&Some(false)));
    }

    #[test]
    fn nearest_cell_value_takes_the_closest_ring_cell() {
        let cells: HashMap<(i64, i64), Real> = [((3, 0), 1.0), ((0, 2), 2.0), ((5, 5), 3.0)].into_iter().collect();
        assert_eq!(nearest_cell_value(&cells, (0, 0)), 2.0);
        assert_eq!(nearest_cell_value(&cells, (3, 0)), 1.0);
        assert_eq!(nearest_cell_value(&cells, (6, 6)), 3.0);
    }
}
