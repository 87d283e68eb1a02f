//! `granular_collapse` case (issue 15, thesis ch. 5): the planar column of
//! the `sand_collapse` scene (L0 = 0.1 m, friction angle 30°, rough floor,
//! smooth walls) released at aspect ratios a = H0/L0 of 0.5, 1, 2, 4 and 8, run
//! until it stops. Its normalised runout (L∞ − L0)/L0 is compared with the fit
//! of Lube et al. 2005 for planar collapses, 1.2 a for a ≲ 2.3 and 1.9 a^(2/3)
//! above; the final height H∞/L0 is reported beside theirs (a below a ≈ 1.15,
//! a^(2/5) above), and so is the exponent of the runout fitted over the
//! power-law branch (a > 2.3: 4 and 8; Lube 2/3).
//! The final heights must be within [`MAX_HEIGHT_REL_ERROR`] of Lube's.
//! The same column at a = 2 without friction (µ_f = 0, smooth floor) spreads
//! like water and must run out at least twice as far: its front is taken at
//! the time the frictional column stopped, in a channel 3 m long (in the
//! scene's 1 m channel it reached the end wall, 9 L0, and the ratio measured
//! the wall); a front within two spacings of the end wall scores NaN, a fail.
//!
//! The front is the farthest particle with at least [`FRONT_CROWD`] others
//! within 2 dx behind it along the channel (a grain thrown ahead is not the
//! deposit); the height is the highest particle's top. A column is at rest
//! when neither moved by half a spacing over [`REST_WINDOW_S`] (after half the
//! stopping time 3 √(H0/g) of Lube et al.), or at [`MAX_TIME_FACTOR`] times it.

use super::{CaseReport, Check};
use soak_core::scene::{builtin_text, Scene};
use soak_core::simulation::Simulation;
use soak_core::Real;
use std::time::Instant;

pub const MAX_RUNOUT_REL_ERROR: Real = 0.3;
pub const MIN_FRICTIONLESS_RATIO: Real = 2.0;
/// Largest accepted |H∞ − Lube's|/Lube's.
pub const MAX_HEIGHT_REL_ERROR: Real = 0.1;
const ASPECT_RATIOS: [Real; 5] = [0.5, 1.0, 2.0, 4.0, 8.0];
/// Where Lube et al.'s power-law branch begins.
const LARGE_A: Real = 2.3;
const L0_M: Real = 0.1;
const REST_WINDOW_S: Real = 0.1;
const REST_SHARE: Real = 0.5;
const MAX_TIME_FACTOR: Real = 4.0;
const FRONT_CROWD: usize = 5;
/// The body line of the scene file whose max y sets H0.
const BODY_MAX: &str = "max = [0.1, 0.2, 0.05]";
/// The floor's friction in the scene file.
const FLOOR_FRICTION: &str = "floor_friction = 0.58";
/// The channel's far corner in the scene file, and the frictionless run's longer channel.
const CHANNEL_MAX: &str = "max = [1.0, 1.0, 0.05]";
const LONG_CHANNEL_M: Real = 3.0;

/// Lube et al. 2005, planar: (L∞ − L0)/L0.
pub fn lube_runout(a: Real) -> Real {
    if a < 2.3 {
        1.2 * a
    } else {
        1.9 * a.powf(2.0 / 3.0)
    }
}

/// Lube et al. 2005, planar: H∞/L0.
pub fn lube_height(a: Real) -> Real {
    if a < 1.15 {
        a
    } else {
        a.powf(0.4)
    }
}

/// One collapse, as measured.
pub struct Collapse {
    pub runout: Real,
    pub height: Real,
    pub stopped_s: Real,
    /// Simulated time of the run (s): to rest, or to its time limit.
    pub simulated_s: Real,
    pub particles: usize,
    pub steps: u64,
}

/// The sand_collapse scene at aspect ratio `a` and spacing `dx`; `frictionless`:
/// µ_f = 0 and a smooth floor.
pub fn collapse_scene(a: Real, dx: Real, frictionless: bool) -> Result<Scene, String> {
    let text = builtin_text("sand_collapse").ok_or("no built-in scene sand_collapse")?;
    for line in [BODY_MAX, FLOOR_FRICTION, CHANNEL_MAX] {
        if !text.contains(line) {
            return Err(format!("sand_collapse no longer has {line}"));
        }
    }
    let mut text = text.replace(BODY_MAX, &format!("max = [0.1, {:.6}, 0.05]", a * L0_M));
    let mut overrides = vec![super::spacing_override(dx)];
    if frictionless {
        text = text
            .replace(FLOOR_FRICTION, "floor_friction = 0.0")
            .replace(CHANNEL_MAX, &format!("max = [{LONG_CHANNEL_M:?}, 1.0, 0.05]"));
        overrides.push("materials.sand.sand_zhu2005.friction_angle_deg=0.0".into());
    }
    super::parse_scene_with(&text, "sand_collapse", &overrides).map_err(|e| e.to_string())
}

/// Runs a column to rest and measures its deposit.
pub fn run_collapse(scene: &Scene, a: Real) -> Result<Collapse, String> {
    let dx = scene.spacing_m();
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let h0 = a * L0_M;
    let stop_time = 3.0 * (h0 / 9.81).sqrt();
    let mut stopped_s = Real::NAN;
    // The deposit sampled every REST_WINDOW_S: at rest when neither front nor top moved by REST_SHARE dx.
    let mut last = deposit(&sim, dx);
    let mut next_sample = REST_WINDOW_S;
    while sim.time_s() < MAX_TIME_FACTOR * stop_time {
        sim.step().map_err(|e| e.to_string())?;
        if sim.time_s() >= next_sample {
            next_sample += REST_WINDOW_S;
            let now = deposit(&sim, dx);
            let still = (now.0 - last.0).abs() < REST_SHARE * dx && (now.1 - last.1).abs() < REST_SHARE * dx;
            last = now;
            if still && sim.time_s() > 0.5 * stop_time {
                stopped_s = sim.time_s();
                break;
            }
        }
    }
    let (front, top) = deposit(&sim, dx);
    Ok(Collapse {
        runout: (front - L0_M) / L0_M,
        height: top / L0_M,
        stopped_s,
        simulated_s: sim.time_s(),
        particles: sim.particles.len(),
        steps: sim.step_count(),
    })
}

/// (L(t) − L0)/L0 at `t_s` of the frictionless column (its longer channel);
/// NaN if its front is within two spacings of the channel's end.
fn frictionless_front(a: Real, dx: Real, t_s: Real) -> Result<(Real, u64), String> {
    let mut sim = collapse_scene(a, dx, true)?.instantiate().map_err(|e| e.to_string())?;
    while sim.time_s() < t_s {
        sim.step().map_err(|e| e.to_string())?;
    }
    let (front, _) = deposit(&sim, dx);
    let runout = if front < LONG_CHANNEL_M - 2.0 * dx { (front - L0_M) / L0_M } else { Real::NAN };
    Ok((runout, sim.step_count()))
}

/// The deposit's front and top (m), each to the particle's outer edge.
fn deposit(sim: &Simulation, dx: Real) -> (Real, Real) {
    let front = super::fronts::crowd_edge(sim.particles.x.iter().map(|x| x.x), FRONT_CROWD, 2.0 * dx);
    let top = sim.particles.x.iter().map(|x| x.y).fold(Real::NEG_INFINITY, Real::max);
    (front + 0.5 * dx, top + 0.5 * dx)
}

pub fn run() -> Result<CaseReport, String> {
    run_at(0.005)
}

pub fn run_at(dx: Real) -> Result<CaseReport, String> {
    let start = Instant::now();
    let mut checks = Vec::new();
    let (mut worst, mut particles, mut steps) = (0.0 as Real, 0, 0);
    let mut large = Vec::new();
    let (mut at_two, mut ended_at_two) = (Real::NAN, Real::NAN);
    let mut worst_height: Real = 0.0;
    for a in ASPECT_RATIOS {
        let c = run_collapse(&collapse_scene(a, dx, false)?, a)?;
        let error = (c.runout - lube_runout(a)).abs() / lube_runout(a);
        worst = worst.max(error);
        particles = particles.max(c.particles);
        steps += c.steps;
        if a > LARGE_A {
            large.push((a, c.runout));
        }
        if a == 2.0 {
            (at_two, ended_at_two) = (c.runout, c.simulated_s);
        }
        worst_height = worst_height.max((c.height - lube_height(a)).abs() / lube_height(a));
        let tag = format!("a{a}");
        checks.push(Check::reported(format!("runout_{tag}"), c.runout));
        checks.push(Check::reported(format!("runout_rel_error_{tag}"), error));
        checks.push(Check::reported(format!("height_{tag}"), c.height));
        checks.push(Check::reported(format!("height_lube_{tag}"), lube_height(a)));
        checks.push(Check::reported(format!("stopped_s_{tag}"), c.stopped_s));
    }
    // When the frictional column stopped (or its run ended).
    let (smooth, smooth_steps) = frictionless_front(2.0, dx, ended_at_two)?;
    steps += smooth_steps;
    let exponent = fitted_exponent(&large);
    checks.insert(0, Check::bounded("max_runout_rel_error", worst, MAX_RUNOUT_REL_ERROR));
    checks.insert(1, Check::at_least("frictionless_runout_ratio", smooth / at_two, MIN_FRICTIONLESS_RATIO));
    checks.insert(2, Check::bounded("max_height_rel_error", worst_height, MAX_HEIGHT_REL_ERROR));
    checks.push(Check::reported("large_a_exponent", exponent));
    checks.push(Check::reported("frictionless_runout_a2", smooth));
    Ok(CaseReport::from_checks(
        "granular_collapse",
        particles,
        steps,
        start.elapsed().as_secs_f64(),
        format!(
            "planar column collapse at a = 0.5, 1, 2, 4, 8, friction angle 30°: runout (L∞ − L0)/L0 within {MAX_RUNOUT_REL_ERROR} of Lube et al. 2005 (1.2 a below 2.3, 1.9 a^(2/3) above); final heights H∞/L0 within {MAX_HEIGHT_REL_ERROR} of Lube's (a below 1.15, a^(2/5) above); µ_f = 0 runs out ≥ {MIN_FRICTIONLESS_RATIO}× as far at a = 2 by the time the frictional column stopped"
        ),
        checks,
    ))
}

/// The exponent b of runout ∝ a^b through the points (least squares in log–log).
fn fitted_exponent(points: &[(Real, Real)]) -> Real {
    let logs: Vec<(Real, Real)> = points.iter().filter(|(_, r)| *r > 0.0).map(|(a, r)| (a.ln(), r.ln())).collect();
    let n = logs.len() as Real;
    if n < 2.0 {
        return Real::NAN;
    }
    let (sx, sy) = logs.iter().fold((0.0, 0.0), |(sx, sy), (x, y)| (sx + x, sy + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) =
        logs.iter().fold((0.0, 0.0), |(sxy, sxx), (x, y)| (sxy + (x - mx) * (y - my), sxx + (x - mx).powi(2)));
    sxy / sxx
}
