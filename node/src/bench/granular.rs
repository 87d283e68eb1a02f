//! `soak bench --only granular`: the planar column collapse (`granular_collapse`)
//! at several spacings, its runout error against Lube et al. 2005 with the
//! wall time, and what a resting pile costs per step against the same pile
//! while it flows.

use crate::report::CaseJson;
use anyhow::{anyhow, Result};
use soak_core::behaviours::sand_zhu2005::SandZhu2005;
use soak_core::pipeline::Stage;
use soak_core::{real_to_f64, Real};
use soak_validation::granular_collapse::{self, collapse_scene};
use std::collections::BTreeMap;
use std::time::Instant;

/// The pile is flowing before this time (s) and at rest after [`REST_FROM_S`].
const FLOWING_UNTIL_S: Real = 0.3;
const REST_FROM_S: Real = 1.2;
const REST_UNTIL_S: Real = 1.4;

pub fn cases(spacings: &[f64]) -> Result<Vec<CaseJson>> {
    let mut out = Vec::new();
    for &dx in spacings {
        eprintln!("soak bench: granular_collapse at dx = {dx} m …");
        let report = granular_collapse::run_at(dx as Real).map_err(|e| anyhow!("granular_collapse: {e}"))?;
        eprintln!(
            "  {:.1} s wall, max runout error {:.3}",
            report.wall_s,
            report.metric("max_runout_rel_error").map_or(f64::NAN, real_to_f64)
        );
        let mut case = CaseJson::from(&report);
        case.name = format!("granular_collapse_dx{dx}");
        case.metrics.insert("spacing_m".into(), dx);
        out.push(case);
    }
    out.push(resting_against_flowing(spacings.first().copied().unwrap_or(0.0075))?);
    Ok(out)
}

/// Wall time per step of the a = 2 column while it flows (0 – 0.3 s) and once
/// at rest, with the sand method's share (its cluster stage: velocity
/// gradients, the Mohr–Coulomb test, the friction sub-steps, the clusters),
/// and the share of particles asleep at the end.
fn resting_against_flowing(dx: f64) -> Result<CaseJson> {
    eprintln!("soak bench: resting against flowing sand at dx = {dx} m …");
    let scene = collapse_scene(2.0, dx as Real, false).map_err(|e| anyhow!(e))?;
    let mut sim = scene.instantiate().map_err(|e| anyhow!("{e}"))?;
    // Wall time per step, and the sand method's own (the cluster stage) per step.
    let window = |sim: &mut soak_core::Simulation, from: Real, until: Real| -> Result<(f64, f64, u64)> {
        while sim.time_s() < from {
            sim.step().map_err(|e| anyhow!("{e}"))?;
        }
        let (start, first, mut clusters) = (Instant::now(), sim.step_count(), 0.0);
        while sim.time_s() < until {
            sim.step().map_err(|e| anyhow!("{e}"))?;
            clusters += sim.diagnostics().stage_time(Stage::Clusters);
        }
        let steps = sim.step_count() - first;
        Ok((start.elapsed().as_secs_f64() / steps.max(1) as f64, clusters / steps.max(1) as f64, steps))
    };
    let started = Instant::now();
    let (flowing, flowing_sand, flowing_steps) = window(&mut sim, 0.0, FLOWING_UNTIL_S)?;
    let (resting, resting_sand, resting_steps) = window(&mut sim, REST_FROM_S, REST_UNTIL_S)?;
    let max_speed = real_to_f64(sim.diagnostics().max_speed_m_s);
    let asleep = sim.behaviour::<SandZhu2005>().map_or(0, SandZhu2005::asleep_particles);
    let asleep_share = asleep as f64 / sim.particles.len().max(1) as f64;
    eprintln!(
        "  {:.2} ms/step flowing ({:.2} in the sand method), {:.2} ms/step at rest ({:.2}; {:.0} % asleep)",
        1e3 * flowing,
        1e3 * flowing_sand,
        1e3 * resting,
        1e3 * resting_sand,
        1e2 * asleep_share
    );
    let metrics = BTreeMap::from([
        ("flowing_ms_per_step".to_string(), 1e3 * flowing),
        ("resting_ms_per_step".to_string(), 1e3 * resting),
        ("resting_over_flowing".to_string(), resting / flowing),
        ("flowing_sand_method_ms_per_step".to_string(), 1e3 * flowing_sand),
        ("resting_sand_method_ms_per_step".to_string(), 1e3 * resting_sand),
        ("resting_max_speed_m_s".to_string(), max_speed),
        ("resting_asleep_share".to_string(), asleep_share),
    ]);
    Ok(CaseJson {
        name: "granular_resting_cost".into(),
        particles: sim.particles.len(),
        steps: flowing_steps + resting_steps,
        wall_s: started.elapsed().as_secs_f64(),
        metrics,
        reference: format!(
            "the a = 2 column at dx = {dx} m: wall time per step while it flows (0 – {FLOWING_UNTIL_S} s) and at rest ({REST_FROM_S} – {REST_UNTIL_S} s)"
        ),
        passed: true,
        controls: Vec::new(),
    })
}
