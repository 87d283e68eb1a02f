//! A run split over MPI ranks (`mpirun -n N soak run … --mpi`) moves every
//! particle to the bits of a run on one: the dam break, with its own solver
//! (DFSPH) on 2 and 4 ranks and with WCSPH on 4, rigid boxes in water on 3,
//! the porous box that soaks and sinks on 2 and 4, and a scene where porous
//! bodies absorb and drip across the cuts on 4: each, recorded split, replays on one
//! rank (`soak replay`, which steps the recorded scene unsplit) with a largest
//! position difference of 0 m. Needs `mpirun`
//! (scripts/install-mpi.sh); where it is missing the test says so and skips.

mod common;

use std::path::PathBuf;
use std::process::Command;

/// `soak` built with the cargo feature `mpi` (the test build has no MPI, so
/// that a machine without it still builds and tests), or `None` without `mpirun`.
fn mpi_soak() -> Option<PathBuf> {
    if Command::new("mpirun").arg("--version").output().is_err() {
        eprintln!(
            "SKIPPED: mpirun is not installed (scripts/install-mpi.sh installs OpenMPI); no split run was tested"
        );
        return None;
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["build", "--release", "-p", "soak-node", "--features", "zenoh,mpi", "--bin", "soak"])
        .arg("--message-format=json-render-diagnostics")
        .current_dir(common::in_package(".."))
        .output()
        .expect("running cargo");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "building soak with MPI failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let executable = stdout
        .lines()
        .filter(|l| l.contains("\"executable\":\"") && l.contains("\"name\":\"soak\""))
        .find_map(|l| l.split("\"executable\":\"").nth(1)?.split('"').next().map(PathBuf::from));
    Some(executable.expect("cargo named no soak executable"))
}

fn mpirun(soak: &PathBuf, ranks: usize, args: &[&str]) -> std::process::Output {
    Command::new("mpirun")
        .args(["--oversubscribe", "-n", &ranks.to_string()])
        .arg(soak)
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .output()
        .expect("running mpirun")
}

/// Porous flow both ways across the cuts (slabs along x): a dry porous box
/// floats, absorbs water (fluid particles go) and sinks; a soaked static one
/// hangs above the water and drips into it (new particles, new ids).
const SOAKING_AND_DRIPPING: &str = include_str!("../../core/src/decomposition/soaking_and_dripping.toml");

#[test]
fn split_runs_replay_bitwise_on_one_rank() {
    let Some(soak) = mpi_soak() else { return };
    let dir = common::temp_dir("mpi");
    let dripping = dir.join("soaking_and_dripping.toml");
    std::fs::write(&dripping, SOAKING_AND_DRIPPING).unwrap();
    let dripping = dripping.to_str().unwrap();
    // Ranks, scene, spacing, solver (the scene's own without), simulated s, what the replay counts.
    let runs = [
        (2, "dam_break", "0.05", None, "0.3", "2000 particles"),
        (4, "dam_break", "0.05", None, "0.3", "2000 particles"),
        (4, "dam_break", "0.05", Some("wcsph_becker2007"), "0.3", "2000 particles"),
        (3, "boxes_in_tank", "0.04", None, "0.3", " particles"),
        (2, "porous_box_sinks", "0.04", None, "0.3", " particles"),
        (4, "porous_box_sinks", "0.04", None, "0.3", " particles"),
        (4, dripping, "0.04", None, "0.5", " particles"),
    ];
    for (ranks, scene, spacing, solver, until, particles) in runs {
        let name = std::path::Path::new(scene).file_stem().unwrap().to_string_lossy();
        let recording = dir.join(format!("{name}-{ranks}-{}.mcap", solver.unwrap_or("own")));
        let spacing = format!("solver.particle_spacing_m={spacing}");
        let pressure = solver.map(|s| format!("solver.pressure=\"{s}\""));
        let run = mpirun(
            &soak,
            ranks,
            &["run", scene, "--mpi", "--until", until, "--no-ros", "--record", recording.to_str().unwrap()]
                .into_iter()
                .chain(["--set", spacing.as_str()])
                .chain(pressure.iter().flat_map(|p| ["--set", p.as_str()]))
                .collect::<Vec<_>>(),
        );
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(run.status.success(), "{ranks} ranks: {stderr}");
        assert!(stderr.contains(&format!("split over {ranks} MPI ranks")), "{stderr}");
        assert!(stderr.contains("redistributions"), "{stderr}");
        let replay = common::soak(&["replay", recording.to_str().unwrap()]);
        let replayed = String::from_utf8_lossy(&replay.stdout);
        eprintln!("{name} on {ranks} ranks, {solver:?}: {replayed}");
        assert!(replay.status.success(), "{replayed}{}", String::from_utf8_lossy(&replay.stderr));
        assert!(replayed.contains(particles) && replayed.contains("difference 0e0 m"), "{ranks} ranks: {replayed}");
    }
}

#[test]
fn what_does_not_split_yet_is_refused_on_every_rank() {
    let Some(soak) = mpi_soak() else { return };
    let run = mpirun(&soak, 2, &["run", "sand_collapse", "--mpi", "--until", "0.01", "--no-ros", "--no-record"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{stderr}");
    assert!(stderr.contains("--mpi: ") && stderr.contains("do not run split over ranks yet"), "{stderr}");
}
