//! `sponge_ordering` case (VALIDATION.md "Thesis behaviours", Fig 6.6): the
//! built-in `four_sponges`, four porous elastic sponges drawing water from a
//! shallow pool for 2 s. Three orderings against the green sponge:
//! - orange (K/10) absorbs less: a slower front (margin: green's absorbed
//!   mass minus orange's, over green's);
//! - blue (2 k_c) draws the water higher (margin: the height of blue's highest
//!   particle at S ≥ 0.5 minus green's, m);
//! - red (k_p 7.5e4 Pa against 5e4) swells more (margin: red's mean gain of
//!   specific volume ρ^s_0/ρ^s − 1, from the SPH density of its solid matrix
//!   as Eq 6.4 measures it, minus green's; a bounding box would also count the
//!   wet sponges slumping sideways on the frictionless floor).
//!
//! `orderings_held` counts the positive margins, out of 3; each margin is in
//! the report.

use super::{CaseReport, Check};
use crate::behaviours::porous_lenaerts2009::saturation_and_wetness;
use crate::kernels::{Kernel, Poly6};
use crate::scene::{builtin_text, Scene};
use crate::{Real, Simulation};
use std::time::Instant;

const DURATION_S: Real = 2.0;
const WET: Real = 0.5;

/// Absorbed mass (kg), height of the highest wet particle (m) and mean
/// specific volume gain of one sponge.
#[derive(Clone, Copy, Debug, Default)]
struct Sponge {
    absorbed: Real,
    rise: Real,
    swelling: Real,
}

fn sponge(sim: &Simulation, name: &str) -> Result<Sponge, String> {
    let p = &sim.particles;
    let material = sim.materials.iter().position(|m| m.name == name).ok_or(format!("no material {name}"))? as u16;
    let porous = p.optional.porous.as_ref().ok_or("no porous particles")?;
    let members: Vec<usize> = (0..p.len()).filter(|&i| p.material[i] == material).collect();
    let mut s = Sponge::default();
    for &i in &members {
        s.absorbed += porous.absorbed_mass_kg[i];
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
    Ok(s)
}

pub fn run() -> Result<CaseReport, String> {
    let text = builtin_text("four_sponges").ok_or("missing built-in scene four_sponges")?;
    let mut sim =
        Scene::parse(text, "four_sponges").map_err(|e| e.to_string())?.instantiate().map_err(|e| e.to_string())?;
    let start = Instant::now();
    while sim.time_s() < DURATION_S {
        sim.step().map_err(|e| e.to_string())?;
    }
    let [green, red, orange, blue] = ["green", "red", "orange", "blue"].map(|n| sponge(&sim, n));
    let (green, red, orange, blue) = (green?, red?, orange?, blue?);
    let slower = (green.absorbed - orange.absorbed) / green.absorbed.max(Real::MIN_POSITIVE);
    let higher = blue.rise - green.rise;
    let swells = red.swelling - green.swelling;
    let held = [slower, higher, swells].iter().filter(|&&m| m > 0.0).count();
    Ok(CaseReport::from_checks(
        "sponge_ordering",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "after {DURATION_S} s in a pool: K/10 absorbs less, 2 k_c rises higher, 1.5 k_p swells more than the green sponge (Fig 6.6)"
        ),
        vec![
            Check::reported("orderings_held", held as Real),
            Check::bounded("orderings_missed", (3 - held) as Real, 0.0),
            Check::reported("slower_front_margin", slower),
            Check::reported("higher_rise_margin_m", higher),
            Check::reported("more_swelling_margin", swells),
            Check::reported("green_absorbed_kg", green.absorbed),
            Check::reported("green_rise_m", green.rise),
            Check::reported("green_swelling", green.swelling),
            Check::reported("red_swelling", red.swelling),
        ],
    ))
}
