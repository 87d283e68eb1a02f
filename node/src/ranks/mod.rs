//! `mpirun -n N soak run SCENE --mpi`: one simulation split over N MPI ranks
//! ([`soak_core::decomposition`]), on one machine or many (a hostfile).
//!
//! Rank 0 is the ROS 2 node and the recorder: at every output frame every
//! rank sends it its own particles, and it publishes, records and streams
//! the whole set (in id order). At every step boundary it tells the others
//! whether to go on and which inputs it applied (control particles,
//! parameter changes), so every rank applies them at the same step; a
//! recording made on N ranks replays on one (`soak replay`). The light
//! `/soak/particles/live` cloud is not published from a split run: between
//! frames no rank holds the whole set.

mod exchange;
mod inputs;

use crate::outputs::Outputs;
use crate::run::{self, RunArgs, RunSummary};
use crate::{cdr, control_input, scene_arg};
use anyhow::{anyhow, Result};
use exchange::MpiExchange;
use inputs::StepInputs;
use soak_core::pipeline::Stage;
use soak_core::Simulation;
use soak_msgs::sensor_msgs::PointCloud2;
use std::time::{Duration, Instant};

pub fn run_split(args: RunArgs) -> Result<RunSummary> {
    let universe = mpi::initialize().ok_or_else(|| anyhow!("--mpi: MPI was initialised already"))?;
    let world = universe.world();
    let (rank, ranks) = (mpi::traits::Communicator::rank(&world) as usize, mpi::traits::Communicator::size(&world));
    let name = args.scene.as_deref().unwrap_or(scene_arg::DEFAULT_SCENE);
    let scene = scene_arg::load(name, &args.set)?;
    let until = run::end_time(&args, &scene)?;
    let whole = scene.instantiate().map_err(|e| anyhow!("invalid scene: {e}"))?;
    let particles = whole.particles.len();
    let mut sim = whole.decompose(Box::new(MpiExchange::new(world))).map_err(|e| anyhow!("--mpi: {e}"))?;
    // Between frames no rank holds the whole set: no live clouds.
    let args = RunArgs { publish_hz: 0.0, ..args };
    let mut outputs = match on_whole(&mut sim, |whole| run::open_outputs(&args, &scene, whole))? {
        Some(outputs) => Some(outputs?),
        None => None,
    };
    if rank == 0 {
        run::watch_for_interrupts();
        eprintln!(
            "soak: scene {} ({particles} particles) split over {ranks} MPI ranks along axis {}, pipeline: {}",
            scene.name,
            ["x", "y", "z"][sim.decomposition().map_or(0, |d| d.slabs.axis)],
            sim.pipeline().join(" → ")
        );
    }
    let start = Instant::now();
    let stepped = simulate(&mut sim, outputs.as_mut(), until);
    let frames_written = outputs.as_ref().map_or(0, Outputs::exported_frames);
    let recording = match outputs {
        Some(outputs) => outputs.close()?,
        None => None,
    };
    let (stage_seconds, interrupted) = stepped?;
    let summary = RunSummary {
        steps: sim.step_count(),
        particles: sim.diagnostics().particles,
        simulated_s: soak_core::real_to_f64(sim.time_s()),
        wall_s: start.elapsed().as_secs_f64(),
        frames_written,
        recording,
        interrupted,
    };
    let traffic = sim.decomposition().map(|d| d.traffic()).unwrap_or_default();
    let sent = sim
        .decomposition_mut()
        .map_or(0.0, |d| d.reduce(traffic.bytes_sent as f64, soak_core::decomposition::Reduce::Sum));
    let ghosts =
        sim.decomposition_mut().map_or(0.0, |d| d.reduce(traffic.ghosts as f64, soak_core::decomposition::Reduce::Sum));
    if rank == 0 {
        run::print_summary(&summary, &sim, &stage_seconds);
        eprintln!(
            "soak: {ranks} ranks exchanged {:.1} MB ({:.0} bytes per step and particle), {} redistributions, {:.1} % of particles held as ghosts; the cuts moved {} times to balance the load (busiest over mean busy time at the last rebuild {:.2})",
            sent / 1e6,
            sent / (summary.steps.max(1) as f64 * summary.particles.max(1) as f64),
            traffic.redistributions,
            100.0 * ghosts / summary.particles.max(1) as f64,
            traffic.rebalances,
            traffic.imbalance
        );
    }
    drop(sim);
    drop(universe);
    Ok(summary)
}

/// Steps every rank until rank 0 says stop: the wall time per stage, and whether an interrupt ended it.
fn simulate(
    sim: &mut Simulation,
    mut outputs: Option<&mut Outputs>,
    until: f64,
) -> Result<([f64; Stage::COUNT], bool)> {
    let mut stage_seconds = [0.0; Stage::COUNT];
    let interval = outputs.as_ref().map(|o| o.frame_interval_s()).unwrap_or(0.0);
    let interval = broadcast_f64(sim, interval)?;
    let mut next_frame_s = 0.0;
    let mut interrupted = false;
    loop {
        let mut said = StepInputs::default();
        if let Some(out) = outputs.as_deref_mut() {
            interrupted = run::interrupted();
            said.stop = interrupted || soak_core::real_to_f64(sim.time_s()) >= until;
            if !said.stop {
                said.applied = out.apply_inputs(sim)?;
                said.paused = out.paused();
            }
        }
        let heard = StepInputs::decode(&exchange(sim)?.broadcast(said.encode()?))?;
        if outputs.is_none() {
            apply(sim, &heard)?;
        }
        if heard.stop {
            break;
        }
        if heard.paused {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        }
        if soak_core::real_to_f64(sim.time_s()) >= next_frame_s {
            next_frame_s += interval;
            frame(sim, outputs.as_deref_mut())?;
        }
        let d = sim.step().map_err(|e| anyhow!("simulation stopped: {e}"))?;
        for (total, s) in stage_seconds.iter_mut().zip(d.stage_seconds) {
            *total += s;
        }
    }
    frame(sim, outputs)?;
    Ok((stage_seconds, interrupted))
}

fn exchange(sim: &mut Simulation) -> Result<&mut dyn soak_core::decomposition::Exchange> {
    Ok(sim.decomposition_mut().ok_or_else(|| anyhow!("the simulation is not split"))?.exchange())
}

fn broadcast_f64(sim: &mut Simulation, value: f64) -> Result<f64> {
    let bytes = exchange(sim)?.broadcast(value.to_le_bytes().to_vec());
    Ok(f64::from_le_bytes(bytes.try_into().map_err(|_| anyhow!("a broadcast number of the wrong size"))?))
}

/// What rank 0 applied, applied here too.
fn apply(sim: &mut Simulation, heard: &StepInputs) -> Result<()> {
    for (name, value) in &heard.applied.parameters {
        sim.set_parameter(name, *value).map_err(|e| anyhow!("rank 0 applied {name}, this rank cannot: {e}"))?;
    }
    if let Some(bytes) = &heard.applied.control {
        let cloud: PointCloud2 = cdr::decode(bytes)?;
        let domain = sim.domain();
        let control = control_input::parse(&cloud, control_input::DEFAULT_MAX_CONTROL_PARTICLES, Some(&domain))
            .map_err(|e| anyhow!("rank 0 took a control cloud this rank refuses: {e}"))?;
        sim.set_external_control(control);
    }
    Ok(())
}

/// One output frame: every rank's particles to rank 0, which sends them out.
fn frame(sim: &mut Simulation, outputs: Option<&mut Outputs>) -> Result<()> {
    let sent = on_whole(sim, |whole| outputs.map(|o| o.frame(whole)))?;
    sent.flatten().transpose()?;
    Ok(())
}

/// Runs `f` on rank 0 with the simulation holding every rank's particles
/// (its own put back afterwards); `None` on the other ranks.
fn on_whole<T>(sim: &mut Simulation, f: impl FnOnce(&Simulation) -> T) -> Result<Option<T>> {
    let Some(mut all) = sim.gather_particles().map_err(|e| anyhow!(e))? else { return Ok(None) };
    std::mem::swap(&mut sim.particles, &mut all);
    let result = f(sim);
    std::mem::swap(&mut sim.particles, &mut all);
    Ok(Some(result))
}
