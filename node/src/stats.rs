//! `/soak/stats`: the per-step diagnostics as a diagnostic_msgs/DiagnosticArray.

use crate::refusal::{Input, Kind, RefusalCounts};
use soak_core::pipeline::Stage;
use soak_core::{real_to_f64, Simulation};
use soak_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};

/// Counters the node keeps beside the simulation's own diagnostics.
#[derive(Clone, Debug, Default)]
pub struct NodeCounters {
    /// Inputs refused, by input and kind.
    pub refused: RefusalCounts,
    pub recorded_messages: u64,
    /// Output frames the ROS publisher had no time for (the recording has them all).
    pub dropped_frames: u64,
    /// Live clouds due while the ROS publisher was still busy.
    pub dropped_live_clouds: u64,
    /// ROS messages whose publish failed.
    pub failed_publishes: u64,
    /// Live clouds published.
    pub live_clouds: u64,
    /// What the mesher's thread has done (zeros when no surface is made).
    pub surface: crate::surface::worker::SurfaceCounters,
}

pub fn diagnostics(sim: &Simulation, counters: &NodeCounters) -> DiagnosticArray {
    let d = sim.diagnostics();
    let mut values = vec![
        kv("step", d.step),
        kv("time_s", real_to_f64(d.time_s)),
        kv("dt_s", real_to_f64(d.dt_s)),
        kv("particles", d.particles),
        kv("boundary_particles", d.boundary_particles),
        kv("fluid_mass_kg", real_to_f64(d.fluid_mass_kg)),
        kv("absorbed_mass_kg", real_to_f64(d.absorbed_mass_kg)),
        kv("kinetic_energy_j", real_to_f64(d.kinetic_energy_j)),
        kv("potential_energy_j", real_to_f64(d.potential_energy_j)),
        kv("mean_density_error", real_to_f64(d.mean_density_error)),
        kv("max_density_error", real_to_f64(d.max_density_error)),
        kv("max_speed_m_s", real_to_f64(d.max_speed_m_s)),
        kv("neighbour_pairs", d.neighbour_pairs),
        kv("control_particles", sim.control.len()),
        kv("collider_corrections", d.collider_corrections),
        kv("rejected_inputs", Input::ALL.iter().map(|&i| counters.refused.total(i)).sum::<u64>()),
        kv("recorded_messages", counters.recorded_messages),
        kv("ros.dropped_frames", counters.dropped_frames),
        kv("ros.dropped_live_clouds", counters.dropped_live_clouds),
        kv("ros.failed_publishes", counters.failed_publishes),
        kv("ros.live_clouds", counters.live_clouds),
        kv("surface.meshed_frames", counters.surface.meshed_frames),
        kv("surface.dropped_frames", counters.surface.dropped_frames),
        kv("surface.ms", counters.surface.last_ms),
        kv("surface.failures", counters.surface.failures),
    ];
    for input in Input::ALL {
        values.push(kv(&format!("rejected_inputs.{}", input.name()), counters.refused.total(input)));
        for kind in Kind::ALL {
            values.push(kv(
                &format!("rejected_inputs.{}.{}", input.name(), kind.name()),
                counters.refused.of(input, kind),
            ));
        }
    }
    if let Some(r) = d.solver {
        for (solve, report) in [("density", r.density), ("divergence", r.divergence)] {
            values.push(kv(&format!("solver.{solve}_iterations"), report.iterations));
            values.push(kv(&format!("solver.{solve}_error"), real_to_f64(report.error)));
            values.push(kv(&format!("solver.{solve}_over_pressure"), real_to_f64(report.over_pressure)));
            values.push(kv(&format!("solver.{solve}_largest_residual"), real_to_f64(report.largest_residual)));
        }
    }
    for (material, count) in sim.materials.iter().zip(&d.particles_per_material) {
        values.push(kv(&format!("particles.{}", material.name), count));
    }
    for (stage, seconds) in Stage::ALL.iter().zip(d.stage_seconds) {
        values.push(kv(&format!("stage_s.{}", stage.name()), seconds));
    }
    DiagnosticArray {
        header: crate::cloud::header(sim),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::OK,
            name: "soak".into(),
            message: format!("step {} at t = {:.4} s", d.step, real_to_f64(d.time_s)),
            hardware_id: "soak".into(),
            values,
        }],
    }
}

/// The number a stats message carries under `key` (its values are text), if any.
pub fn value(stats: &DiagnosticArray, key: &str) -> Option<f64> {
    stats.status.iter().flat_map(|s| &s.values).find(|kv| kv.key == key)?.value.parse().ok()
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue { key: key.into(), value: value.to_string() }
}
