//! The dam break race: soak's solvers at several resolutions and about a
//! million particles, SPlisHSPlasH on the same particles in the same run, and
//! the checks between them (per simulated second, at equal or lower error).

use super::{dam_break_sim, BenchArgs};
use crate::report::CaseJson;
use anyhow::{anyhow, Context, Result};
use serde::Deserialize;
use soak_core::pipeline::Stage;
use soak_core::{real_to_f64, Real};
use soak_validation::dam_break::{self, DamBreakRun, FRONT_RMS_BOUND, FRONT_RMS_BOUND_KO, KOSHIZUKA_OKA, MARTIN_MOYCE};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::process::Command;

/// soak against SPlisHSPlasH's DFSPH, per simulated second, at most this ratio.
const RACE_BOUND: f64 = 0.5;
/// Time per particle-step at about a million particles against 16k, at most.
const MILLION_SCALING_BOUND: f64 = 1.3;
/// Peak memory per particle at about a million particles, at most (bytes).
const MILLION_BYTES_PER_PARTICLE_BOUND: f64 = 1024.0;

/// Short names for tables and plots.
pub(super) fn solver_label(solver: &str) -> &str {
    soak_core::registry::pressure_solver(solver).map_or(solver, |s| s.label())
}

/// The dam break at spacing `dx` with `solver`, until `until_s`.
pub(super) fn soak_run(dx: f64, solver: &str, until_s: f64) -> Result<DamBreakRun> {
    eprintln!("soak bench: dam break with {solver} at spacing {dx} m …");
    let sim = dam_break_sim(dx, &[format!("solver.pressure=\"{solver}\"")])?;
    let run = dam_break::run(sim, until_s as Real).map_err(|e| anyhow!("dam break at {dx} m: {e}"))?;
    eprintln!(
        "  {} particles, {} steps, {:.1} s wall ({:.1} s per simulated s), front RMS {:.3} (MM) {:.3} (KO)",
        run.particles,
        run.steps,
        run.wall_s,
        run.wall_s_per_simulated_s(),
        run.rms_martin_moyce,
        run.rms_koshizuka_oka
    );
    Ok(run)
}

pub(super) fn dam_break_case(run: &DamBreakRun) -> CaseJson {
    let mut metrics = BTreeMap::new();
    metrics.insert("spacing_m".into(), real_to_f64(run.spacing_m));
    metrics.insert("mean_dt_s".into(), real_to_f64(run.mean_dt_s()));
    metrics.insert("wall_s_per_simulated_s".into(), run.wall_s_per_simulated_s());
    metrics.insert("particle_steps_per_s".into(), run.particle_steps_per_s());
    metrics.insert("front_rms_rel_error_mm".into(), real_to_f64(run.rms_martin_moyce));
    metrics.insert("front_rms_rel_error_ko".into(), real_to_f64(run.rms_koshizuka_oka));
    metrics.insert("escaped_particles".into(), run.escaped as f64);
    let steps = run.steps.max(1) as f64;
    if run.density_iterations > 0 {
        metrics.insert("density_iterations_per_step".into(), run.density_iterations as f64 / steps);
        metrics.insert("divergence_iterations_per_step".into(), run.divergence_iterations as f64 / steps);
    }
    let simulated = real_to_f64(run.simulated_s);
    for (stage, seconds) in Stage::ALL.iter().zip(run.stage_seconds) {
        metrics.insert(format!("stage_s_per_simulated_s.{}", stage.name()), seconds / simulated);
    }
    CaseJson {
        name: format!("dam_break_{}_dx{}", run.solver, run.spacing_m),
        particles: run.particles,
        steps: run.steps,
        wall_s: run.wall_s,
        metrics,
        reference: format!(
            "Martin & Moyce 1952, Koshizuka & Oka 1996; pass: no particle leaves the tank, MM RMS ≤ {FRONT_RMS_BOUND}, \
             KO RMS ≤ {FRONT_RMS_BOUND_KO}"
        ),
        passed: run.passed(),
        controls: Vec::new(),
    }
}

/// What the peer script prints.
#[derive(Deserialize, Debug, Clone)]
pub(super) struct PeerRun {
    pub method: String,
    #[serde(default)]
    pub spacing_m: f64,
    pub particles: usize,
    pub steps: Option<u64>,
    pub wall_s: f64,
    pub mean_dt_s: Option<f64>,
    pub simulated_s: f64,
    pub front: Vec<(f64, f64)>,
    pub escaped: usize,
    pub neighbour_search_ms: Option<f64>,
    pub step_ms: Option<f64>,
}

impl PeerRun {
    fn particle_steps_per_s(&self) -> Option<f64> {
        self.steps.map(|s| self.particles as f64 * s as f64 / self.wall_s)
    }

    pub(super) fn rms(&self) -> f64 {
        real_to_f64(dam_break::rms_relative_error(
            &self.front.iter().map(|&(t, z)| (t as Real, z as Real)).collect::<Vec<_>>(),
            MARTIN_MOYCE,
        ))
    }
}

/// SPlisHSPlasH's DFSPH at every peer spacing, its WCSPH at the first.
pub(super) fn peer_runs(args: &BenchArgs) -> Vec<PeerRun> {
    let mut plan: Vec<(&str, f64)> = args.peer_spacings.iter().map(|&dx| ("dfsph", dx)).collect();
    if let Some(&first) = args.peer_spacings.first() {
        plan.insert(0, ("wcsph", first));
    }
    let mut runs = Vec::new();
    for (method, dx) in plan {
        eprintln!("soak bench: SPlisHSPlasH {method} at spacing {dx} m …");
        match run_peer(args, method, dx) {
            Ok(p) => {
                eprintln!(
                    "  {} particles, {:?} steps, {:.1} s of its steps ({:.1} s per simulated s)",
                    p.particles,
                    p.steps,
                    p.wall_s,
                    p.wall_s / p.simulated_s
                );
                runs.push(p)
            }
            Err(e) => eprintln!("  peer {method} failed: {e:#}"),
        }
    }
    runs
}

fn run_peer(args: &BenchArgs, method: &str, dx: f64) -> Result<PeerRun> {
    let output = Command::new("python3")
        .arg(&args.peer_script)
        .args(["--method", method, "--spacing", &dx.to_string(), "--until", &args.until.to_string()])
        .output()
        .with_context(|| format!("starting python3 {}", args.peer_script.display()))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    if !output.status.success() {
        return Err(anyhow!("peer exited {}: {}", output.status, line.chars().take(600).collect::<String>()));
    }
    let mut run: PeerRun =
        serde_json::from_str(line).with_context(|| format!("reading the peer's output: {line:.300}"))?;
    run.spacing_m = dx;
    Ok(run)
}

pub(super) fn peer_case(p: &PeerRun) -> CaseJson {
    let mut metrics = BTreeMap::new();
    if let Some(dt) = p.mean_dt_s {
        metrics.insert("mean_dt_s".into(), dt);
    }
    metrics.insert("spacing_m".into(), p.spacing_m);
    metrics.insert("wall_s_per_simulated_s".into(), p.wall_s / p.simulated_s);
    if let Some(t) = p.particle_steps_per_s() {
        metrics.insert("particle_steps_per_s".into(), t);
    }
    if let Some(ms) = p.step_ms {
        metrics.insert("step_ms".into(), ms);
    }
    if let Some(ms) = p.neighbour_search_ms {
        metrics.insert("neighbour_search_ms".into(), ms);
    }
    metrics.insert("front_rms_rel_error_mm".into(), p.rms());
    let ko: Vec<(Real, Real)> = p.front.iter().map(|&(t, z)| (t as Real, z as Real)).collect();
    metrics.insert("front_rms_rel_error_ko".into(), real_to_f64(dam_break::rms_relative_error(&ko, KOSHIZUKA_OKA)));
    metrics.insert("escaped_particles".into(), p.escaped as f64);
    CaseJson {
        name: format!("peer_splishsplash_{}_dx{}", p.method, p.spacing_m),
        particles: p.particles,
        steps: p.steps.unwrap_or(0),
        wall_s: p.wall_s,
        metrics,
        reference: "SPlisHSPlasH 2.19 (pysplishsplash) on soak's dam break, timed by its own log".into(),
        passed: true,
        controls: Vec::new(),
    }
}

/// `wcsph_against_peer` (the thesis' solver's throughput against the peer's
/// WCSPH) and `race_dx*`: at every spacing both ran, soak's faster solver that
/// meets the front bound against SPlisHSPlasH's DFSPH, per simulated second.
pub(super) fn against_peer(runs: &[DamBreakRun], peers: &[PeerRun]) -> Vec<CaseJson> {
    let mut cases = Vec::new();
    let at = |dx: f64| move |r: &&DamBreakRun| (real_to_f64(r.spacing_m) - dx).abs() < 1e-12;
    if let Some(peer) = peers.iter().find(|p| p.method == "wcsph") {
        if let Some(run) = runs.iter().filter(at(peer.spacing_m)).find(|r| r.solver == "wcsph_becker2007") {
            let mut metrics = BTreeMap::new();
            metrics.insert("soak_particle_steps_per_s".into(), run.particle_steps_per_s());
            let ratio = peer.particle_steps_per_s().map(|p| run.particle_steps_per_s() / p);
            if let (Some(r), Some(p)) = (ratio, peer.particle_steps_per_s()) {
                metrics.insert("peer_wcsph_particle_steps_per_s".into(), p);
                metrics.insert("throughput_ratio".into(), r);
            }
            cases.push(CaseJson {
                name: "wcsph_against_peer".into(),
                particles: run.particles,
                steps: run.steps,
                wall_s: run.wall_s,
                metrics,
                reference: "soak WCSPH's particle-steps per second ≥ 3× SPlisHSPlasH WCSPH's (same particles, run)"
                    .into(),
                passed: ratio.is_some_and(|r| r >= 3.0),
                controls: Vec::new(),
            });
        }
    }
    for peer in peers.iter().filter(|p| p.method == "dfsph") {
        let fastest = runs
            .iter()
            .filter(at(peer.spacing_m))
            .filter(|r| r.passed())
            .min_by(|a, b| a.wall_s_per_simulated_s().total_cmp(&b.wall_s_per_simulated_s()));
        let Some(run) = fastest else { continue };
        let peer_rate = peer.wall_s / peer.simulated_s;
        let ratio = run.wall_s_per_simulated_s() / peer_rate;
        let mut metrics = BTreeMap::new();
        metrics.insert("soak_wall_s_per_simulated_s".into(), run.wall_s_per_simulated_s());
        metrics.insert("peer_dfsph_wall_s_per_simulated_s".into(), peer_rate);
        metrics.insert("ratio".into(), ratio);
        metrics.insert("soak_front_rms_rel_error_mm".into(), real_to_f64(run.rms_martin_moyce));
        metrics.insert("peer_front_rms_rel_error_mm".into(), peer.rms());
        cases.push(CaseJson {
            name: format!("race_dx{}", peer.spacing_m),
            particles: run.particles,
            steps: run.steps,
            wall_s: run.wall_s,
            metrics,
            reference: format!(
                "soak's faster solver ({}) with MM RMS ≤ {FRONT_RMS_BOUND}: ≤ {RACE_BOUND}× SPlisHSPlasH DFSPH's wall \
                 time per simulated second (same particles, same run)",
                run.solver
            ),
            passed: ratio <= RACE_BOUND,
            controls: Vec::new(),
        });
    }
    cases
}

/// The dam break at `args.million_spacing` for `args.million_until`: time per
/// particle-step against `reference` (the same solver at 16k) and peak memory
/// per particle (the process's peak resident set over its particles).
pub(super) fn million(args: &BenchArgs, reference: Option<&DamBreakRun>) -> Result<CaseJson> {
    let solver = "dfsph_bender2017";
    let run = soak_run(args.million_spacing, solver, args.million_until)?;
    let per_step = |r: &DamBreakRun| 1.0 / r.particle_steps_per_s();
    let mut metrics = BTreeMap::new();
    metrics.insert("seconds_per_particle_step".into(), per_step(&run));
    metrics.insert("wall_s_per_simulated_s".into(), run.wall_s_per_simulated_s());
    let scaling = reference.map(|r| per_step(&run) / per_step(r));
    if let Some(s) = scaling {
        metrics.insert("particle_step_time_against_16k".into(), s);
    }
    let bytes = peak_resident_bytes().map(|b| b as f64 / run.particles as f64);
    if let Some(b) = bytes {
        metrics.insert("peak_bytes_per_particle".into(), b);
    }
    eprintln!(
        "  time per particle-step against 16k: {}, peak memory per particle: {} bytes",
        scaling.map_or("?".into(), |s| format!("{s:.3}")),
        bytes.map_or("?".into(), |b| format!("{b:.0}"))
    );
    Ok(CaseJson {
        name: "million_particles".into(),
        particles: run.particles,
        steps: run.steps,
        wall_s: run.wall_s,
        metrics,
        reference: format!(
            "{solver}: time per particle-step ≤ {MILLION_SCALING_BOUND}× that at 16k, peak resident memory ≤ \
             {MILLION_BYTES_PER_PARTICLE_BOUND} bytes per particle"
        ),
        passed: scaling.is_some_and(|s| s <= MILLION_SCALING_BOUND)
            && bytes.is_some_and(|b| b <= MILLION_BYTES_PER_PARTICLE_BOUND),
        controls: Vec::new(),
    })
}

/// VmHWM of /proc/self/status (Linux), in bytes.
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

pub(super) fn write_markdown(md: &mut String, runs: &[DamBreakRun], peers: &[PeerRun]) {
    let _ = writeln!(
        md,
        "Dam break (VALIDATION.md), {} s simulated; front error = RMS relative error of the surge front.\n",
        runs.first().map(|r| real_to_f64(r.simulated_s)).unwrap_or(0.0)
    );
    let _ = writeln!(md, "| solver | spacing m | particles | steps | mean dt s | wall s / sim s | M particle-steps/s | front RMS (M&M) | front RMS (K&O) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for r in runs {
        let _ = writeln!(
            md,
            "| soak {} | {} | {} | {} | {:.2e} | {:.1} | {:.2} | {:.3} | {:.3} |",
            solver_label(r.solver),
            r.spacing_m,
            r.particles,
            r.steps,
            r.mean_dt_s(),
            r.wall_s_per_simulated_s(),
            r.particle_steps_per_s() / 1e6,
            r.rms_martin_moyce,
            r.rms_koshizuka_oka
        );
    }
    for p in peers {
        let ko: Vec<(Real, Real)> = p.front.iter().map(|&(t, z)| (t as Real, z as Real)).collect();
        let _ = writeln!(
            md,
            "| SPlisHSPlasH {} | {} | {} | {} | {} | {:.1} | {} | {:.3} | {:.3} |",
            p.method.to_uppercase(),
            p.spacing_m,
            p.particles,
            p.steps.map(|s| s.to_string()).unwrap_or("?".into()),
            p.mean_dt_s.map(|d| format!("{d:.2e}")).unwrap_or("?".into()),
            p.wall_s / p.simulated_s,
            p.particle_steps_per_s().map(|t| format!("{:.2}", t / 1e6)).unwrap_or("?".into()),
            p.rms(),
            dam_break::rms_relative_error(&ko, KOSHIZUKA_OKA)
        );
    }
    // Where the time goes, per stage, as wall seconds per simulated second.
    let _ = write!(md, "\nPer-stage profile (wall seconds per simulated second; iterations per step of the implicit solves)\n\n| solver | spacing m |");
    for stage in Stage::ALL {
        let _ = write!(md, " {} |", stage.name());
    }
    let _ = writeln!(md, " density it. | divergence it. |");
    let _ = writeln!(md, "|---|---|{}---|---|", "---|".repeat(Stage::COUNT));
    for r in runs {
        let simulated = real_to_f64(r.simulated_s);
        let _ = write!(md, "| {} | {} |", solver_label(r.solver), r.spacing_m);
        for seconds in r.stage_seconds {
            let _ = write!(md, " {:.2} |", seconds / simulated);
        }
        let steps = r.steps.max(1) as f64;
        let _ = writeln!(
            md,
            " {:.1} | {:.1} |",
            r.density_iterations as f64 / steps,
            r.divergence_iterations as f64 / steps
        );
    }
}
