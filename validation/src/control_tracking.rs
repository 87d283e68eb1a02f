//! `control_tracking` case (issue 14, thesis 7.2.3): a blob of water in zero
//! gravity follows a control animation (a point set per keyframe, here the
//! blob's centre and four points around it) that fades in over 0.2 s and then
//! moves the blob 0.4 m along x at 0.2 m/s. Measured from the start of the
//! motion: the distance between the blob's centre of mass and the
//! animation's centre, as RMS in particle spacings, bounded at 0.1, and the
//! blob's radius of gyration about its centre, whose largest change from the
//! start is bounded at [`MAX_SPREAD`].
//!
//! Velocity matching alone drags a blob at the animation's speed, so its
//! centre lags by about v/rate (1 spacing here) and the lag bound catches
//! it (control `velocity_matching_only`); a pull that pushed outward would
//! blow the blob apart while its centre still followed, which the radius of
//! gyration catches.

use super::{CaseReport, Check};
use soak_core::{Real, Vec3};
use std::time::Instant;

pub const MAX_LAG_SPACINGS: Real = 0.1;
/// Largest |R_g(t)/R_g(0) − 1| of the blob.
pub const MAX_SPREAD: Real = 0.2;
const DX: Real = 0.02;
const START_S: Real = 0.2;
const END_S: Real = 2.2;
const SPEED: Real = 0.2;

const SCENE: &str = r#"
name = "control_tracking"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
pressure = "dfsph_bender2017"

[materials.water]
kind = "fluid"
viscosity_monaghan1992 = { alpha = 0.05 }
control_thuerey2006 = { strength_m_s2 = 20.0, velocity_rate_1_s = 10.0, radius_m = 0.12 }

[[bodies]]
material = "water"
shape = { box = { min = [0.14, 0.44, 0.44], max = [0.26, 0.56, 0.56] } }

# The centre and four points 4 cm around it, from x = 0.2 to 0.6 m.
[[control_animations]]
weight = { keys = [[0.0, 0.0], [0.2, 1.0]] }
keyframes = [
  { time_s = 0.2, points = [[0.2, 0.5, 0.5], [0.2, 0.54, 0.5], [0.2, 0.46, 0.5], [0.2, 0.5, 0.54], [0.2, 0.5, 0.46]] },
  { time_s = 2.2, points = [[0.6, 0.5, 0.5], [0.6, 0.54, 0.5], [0.6, 0.46, 0.5], [0.6, 0.5, 0.54], [0.6, 0.5, 0.46]] },
]
"#;

/// Where the animation's centre is at `t`.
fn centre_at(t: Real) -> Vec3 {
    let s = ((t - START_S) / (END_S - START_S)).clamp(0.0, 1.0);
    Vec3::new(0.2 + SPEED * (END_S - START_S) * s, 0.5, 0.5)
}

pub fn run() -> Result<CaseReport, String> {
    let start = Instant::now();
    let mut sim = super::parse_scene(SCENE, "control_tracking")
        .map_err(|e| e.to_string())?
        .instantiate()
        .map_err(|e| e.to_string())?;
    let (mut sum2, mut samples, mut worst): (Real, usize, Real) = (0.0, 0, 0.0);
    let gyration_start = centre_and_gyration(&sim).1;
    let mut spread: Real = 0.0;
    while sim.time_s() < END_S {
        sim.step().map_err(|e| e.to_string())?;
        let t = sim.time_s();
        let (centre, gyration) = centre_and_gyration(&sim);
        spread = spread.max((gyration / gyration_start - 1.0).abs());
        if t < START_S {
            continue;
        }
        let lag = (centre - centre_at(t)).norm();
        sum2 += lag * lag;
        samples += 1;
        worst = worst.max(lag);
    }
    let rms = (sum2 / samples.max(1) as Real).sqrt() / DX;
    Ok(CaseReport::from_checks(
        "control_tracking",
        sim.particles.len(),
        sim.step_count(),
        start.elapsed().as_secs_f64(),
        format!(
            "a water blob following a control animation at {SPEED} m/s: RMS lag of its centre of mass from the start \
             of the motion ≤ {MAX_LAG_SPACINGS} spacings, its radius of gyration within {MAX_SPREAD} of its start"
        ),
        vec![
            Check::bounded("rms_lag_spacings", rms, MAX_LAG_SPACINGS),
            Check::reported("max_lag_spacings", worst / DX),
            Check::bounded("gyration_change_rel", spread, MAX_SPREAD),
        ],
    ))
}

/// The blob's centre of mass and its radius of gyration about it.
fn centre_and_gyration(sim: &soak_core::Simulation) -> (Vec3, Real) {
    let p = &sim.particles;
    let mass: Real = p.mass.iter().sum();
    let centre = p.x.iter().zip(&p.mass).map(|(x, m)| x * *m).sum::<Vec3>() / mass;
    let second: Real = p.x.iter().zip(&p.mass).map(|(x, m)| m * (x - centre).norm_squared()).sum();
    (centre, (second / mass).sqrt())
}
