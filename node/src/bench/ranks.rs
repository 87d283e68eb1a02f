//! `soak bench --only mpi`: the dam break (its own solver, DFSPH) split over MPI ranks
//! against the same run on one rank, in the same bench run: time per step on
//! 1 rank × 2 threads against 2 ranks × 1 thread at 16k particles and at
//! about a million, with the communication the split costs (bytes per step
//! and per particle, the share of particles held as ghosts). Each side runs
//! as its own `soak run` process (the ranks under `mpirun`), rounds
//! interleaved; the soak running the bench must be built with `--features mpi`.

use crate::report::CaseJson;
use anyhow::{anyhow, Context, Result};
use std::collections::BTreeMap;
use std::process::Command;

/// Spacing, simulated seconds, rounds: 16 000 and 1 024 000 particles.
const RUNS: [(f64, f64, usize); 2] = [(0.025, 0.1, 3), (0.00625, 0.004, 1)];

pub fn cases() -> Result<Vec<CaseJson>> {
    let soak = std::env::current_exe().context("finding the soak binary")?;
    if Command::new("mpirun").arg("--version").output().is_err() {
        return Err(anyhow!("--only mpi needs mpirun (scripts/install-mpi.sh installs OpenMPI)"));
    }
    RUNS.iter().map(|&(dx, until, rounds)| case(&soak, dx, until, rounds)).collect()
}

/// What one `soak run` printed.
#[derive(Clone, Copy, Debug, Default)]
struct Timed {
    particles: f64,
    steps: f64,
    wall_per_simulated_s: f64,
    bytes_per_step_particle: f64,
    ghost_share: f64,
    megabytes: f64,
}

fn case(soak: &std::path::Path, dx: f64, until: f64, rounds: usize) -> Result<CaseJson> {
    eprintln!("soak bench: the dam break at {dx} m on 1 rank × 2 threads and 2 ranks × 1 thread …");
    let args: Vec<String> = ["run", "dam_break", "--no-ros", "--no-record", "--until", &until.to_string()]
        .into_iter()
        .map(String::from)
        .chain(["--set".into(), format!("solver.particle_spacing_m={dx}")])
        .collect();
    let (mut threaded, mut split) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let mut one = Command::new(soak);
        one.args(&args).env("RAYON_NUM_THREADS", "2");
        threaded.push(timed(one)?);
        let mut two = Command::new("mpirun");
        two.args(["--oversubscribe", "-n", "2", "-x", "RAYON_NUM_THREADS=1"])
            .arg(soak)
            .args(&args)
            .arg("--mpi")
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        split.push(timed(two)?);
    }
    let median = |runs: &[Timed], f: fn(&Timed) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (one, two) = (median(&threaded, |t| t.wall_per_simulated_s), median(&split, |t| t.wall_per_simulated_s));
    let last = split.last().copied().unwrap_or_default();
    let ratio = one / two;
    eprintln!(
        "  {:.0} particles: {one:.2} s per simulated s on 1 rank × 2 threads, {two:.2} on 2 ranks × 1 thread: {ratio:.2} of the threaded speed; {:.0} bytes per step and particle, {:.1} % ghosts",
        last.particles,
        last.bytes_per_step_particle,
        100.0 * last.ghost_share
    );
    let mut metrics = BTreeMap::new();
    metrics.insert("wall_per_simulated_s_1_rank_2_threads".into(), one);
    metrics.insert("wall_per_simulated_s_2_ranks_1_thread".into(), two);
    metrics.insert("split_over_threaded_speed".into(), ratio);
    metrics.insert("bytes_per_step_and_particle".into(), last.bytes_per_step_particle);
    metrics.insert("bytes_per_step".into(), last.bytes_per_step_particle * last.particles);
    metrics.insert("megabytes_exchanged".into(), last.megabytes);
    metrics.insert("ghost_share".into(), last.ghost_share);
    metrics.insert("steps".into(), last.steps);
    Ok(CaseJson {
        name: format!("mpi_two_ranks_{}", last.particles as u64),
        particles: last.particles as usize,
        steps: last.steps as u64,
        wall_s: (one + two) * until * rounds as f64,
        metrics,
        reference: "2 MPI ranks × 1 thread against 1 rank × 2 threads on this machine (medians of interleaved runs): ≥ 0.8 of the threaded speed".into(),
        passed: ratio >= 0.8,
        controls: Vec::new(),
    })
}

/// Runs `command` and reads its closing lines.
fn timed(mut command: Command) -> Result<Timed> {
    let out = command.output().context("running soak")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(anyhow!("{command:?} failed:\n{stderr}"));
    }
    let number_before = |text: &str, marker: &str| -> Option<f64> {
        let head = &text[..text.find(marker)?];
        head.split_whitespace().last()?.trim_start_matches('(').parse().ok()
    };
    let summary =
        stderr.lines().find(|l| l.contains(" s per simulated s")).ok_or_else(|| anyhow!("no summary in:\n{stderr}"))?;
    let mut t = Timed {
        steps: number_before(summary, " steps").unwrap_or(0.0),
        wall_per_simulated_s: number_before(summary, " s per simulated s").ok_or_else(|| anyhow!("{summary}"))?,
        ..Timed::default()
    };
    let scene =
        stderr.lines().find(|l| l.starts_with("soak: scene ")).ok_or_else(|| anyhow!("no scene line in:\n{stderr}"))?;
    t.particles = scene.split('(').nth(1).and_then(|s| s.split(' ').next()).and_then(|n| n.parse().ok()).unwrap_or(0.0);
    if let Some(line) = stderr.lines().find(|l| l.contains("ranks exchanged")) {
        t.megabytes = number_before(line, " MB").unwrap_or(0.0);
        t.bytes_per_step_particle = number_before(line, " bytes per step and particle").unwrap_or(0.0);
        t.ghost_share = number_before(line, " % of particles held as ghosts").unwrap_or(0.0) / 100.0;
    }
    Ok(t)
}
