//! `sponge_ordering` case (VALIDATION.md "Thesis behaviours", Fig 6.6): the
//! built-in `four_sponges`, four porous elastic sponges drawing water from a
//! shallow pool for 2 s. Three orderings against the green sponge:
//! - orange (K/10) absorbs less: a slower front (margin: green's absorbed
//!   mass minus orange's, over green's);
//! - blue (2 k_c) draws the water higher (margin: the mean height of blue's
//!   absorbed water above its lowest particle minus green's, m, when green
//!   first holds [`RISE_AT_FILL`] of its pores: both are full within 0.3 s,
//!   and full sponges hold their water alike (at 2 s the margin was 1e-4 m
//!   of 0.0165). The height of the highest particle at S ≥ 0.5 is reported
//!   beside it; it moves in whole layers);
//! - red (k_p 7.5e4 Pa against 5e4) swells more (margin: red's mean gain of
//!   specific volume ρ^s_0/ρ^s − 1, from the SPH density of its solid matrix
//!   as Eq 6.4 measures it, minus green's; a bounding box would also count the
//!   wet sponges slumping sideways on the frictionless floor).
//!
//! `orderings_held` counts the positive margins, out of 3; each margin is in
//! the report.

use super::{CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::PorousFields;
use soak_core::behaviours::porous_lenaerts2009::{pore_capacity_kg, saturation_and_wetness};
use soak_core::kernels::{Kernel, Poly6};
use soak_core::scene::builtin_text;
use soak_core::{Real, Simulation};
use std::time::Instant;

const DURATION_S: Real = 2.0;
const WET: Real = 0.5;
/// The share of green's pore capacity at which the rises are compared.
const RISE_AT_FILL: Real = 0.4;

/// Absorbed mass and pore capacity (kg), mean height of the absorbed water above the sponge's
/// lowest particle (m), height of the highest wet particle (m) and mean
/// specific volume gain of one sponge.
#[derive(Clone, Copy, Debug, Default)]
struct Sponge {
    absorbed: Real,
    /// What its pores hold when full (kg).
    capacity: Real,
    water_height: Real,
    rise: Real,
    swelling: Real,
}

fn sponge(sim: &Simulation, name: &str) -> Result<Sponge, String> {
    let p = &sim.particles;
    let material = sim.materials.iter().position(|m| m.name == name).ok_or(format!("no material {name}"))? as u16;
    let porous = p.optional.block::<PorousFields>().ok_or("no porous particles")?;
    let members: Vec<usize> = (0..p.len()).filter(|&i| p.material[i] == material).collect();
    let mut s = Sponge::default();
    let bottom = members.iter().map(|&i| p.x[i].y).fold(Real::INFINITY, Real::min);
    for &i in &members {
        s.absorbed += porous.absorbed_mass_kg[i];
        s.capacity += pore_capacity_kg(p, &sim.materials, i);
        s.water_height += porous.absorbed_mass_kg[i] * (p.x[i].y - bottom);
        if saturation_and_wetness(p, &sim.materials, i).0 >= WET {
            s.rise = s.rise.max(p.x[i].y);
        }
        // ρ^s_i over the sponge's own particles (a sponge has about a hundred).
        let kernel = Poly6::new(p.h[i]);
        let density: Real = members.iter().map(|&j| porous.solid_mass_kg[j] * kernel.w((p.x[j] - p.x[i]).norm())).sum();
        if porous.rest_solid_density[i] > 0.0 && density > 0.0 {
            s.swelling += porous.rest_solid_density[i] / density - 1.0;
        }
    }
    s.swelling /= members.len().max(1) as Real;
    s.water_height /= s.absorbed.max(Real::MIN_POSITIVE);
    Ok(s)
}

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("four_sponges").ok_or("missing built-in scene four_sponges")?;
    let mut sim = super::parse_scene(text, "four_sponges")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    let start = Instant::now();
    // Green and blue are both full within 0.3 s: the rise is compared while
    // the fronts move, the first time green holds RISE_AT_FILL of its pores.
    let mut rise_at: Option<(Real, Sponge, Sponge)> = None;
    while sim.time_s() < DURATION_S {
        sim.step().map_err(|e| e.to_string())?;
        if rise_at.is_none() {
            let green = sponge(&sim, "green")?;
            if green.absorbed >= RISE_AT_FILL * green.capacity {
                rise_at = Some((sim.time_s(), green, sponge(&sim, "blue")?));
            }
        }
    }
    let [green, red, orange] = ["green", "red", "orange"].map(|n| sponge(&sim, n));
    let (green, red, orange) = (green?, red?, orange?);
    let slower = (green.absorbed - orange.absorbed) / green.absorbed.max(Real::MIN_POSITIVE);
    let (rise_s, green_early, blue_early) = rise_at.ok_or(format!("green never held {RISE_AT_FILL} of its pores"))?;
    let higher = blue_early.water_height - green_early.water_height;
    let swells = red.swelling - green.swelling;
    let held = [slower, higher, swells].iter().filter(|&&m| m > 0.0).count();
    Ok(CaseReport::from_checks(
        "sponge_ordering",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "after {DURATION_S} s in a pool: K/10 absorbs less, 2 k_c draws the water higher (while green fills), 1.5 k_p swells more than the green sponge (Fig 6.6)"
        ),
        vec![
            Check::reported("orderings_held", held as Real),
            Check::bounded("orderings_missed", (3 - held) as Real, 0.0),
            Check::reported("slower_front_margin", slower),
            Check::reported("higher_water_margin_m", higher),
            Check::reported("higher_wet_particle_margin_m", blue_early.rise - green_early.rise),
            Check::reported("rise_compared_at_s", rise_s),
            Check::reported("more_swelling_margin", swells),
            Check::reported("green_absorbed_kg", green.absorbed),
            Check::reported("green_water_height_m", green_early.water_height),
            Check::reported("green_swelling", green.swelling),
            Check::reported("red_swelling", red.swelling),
        ],
    ))
}
