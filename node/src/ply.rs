//! Binary little-endian PLY frames for Blender and ParaView (DESIGN.md):
//! `frame_000042.ply`, header comment `sim_time_s <t>`, one vertex per particle.

use anyhow::{Context, Result};
use soak_core::Simulation;
use std::io::{BufWriter, Write};
use std::path::Path;

const PROPERTIES: &[(&str, &str)] = &[
    ("float", "x"),
    ("float", "y"),
    ("float", "z"),
    ("float", "vx"),
    ("float", "vy"),
    ("float", "vz"),
    ("float", "density"),
    ("float", "pressure"),
    ("float", "mass"),
    ("float", "radius"),
    ("uchar", "phase"),
    ("uint", "id"),
];

/// Writes frame `index` of `sim` into `dir`.
pub fn write_frame(dir: &Path, index: usize, sim: &Simulation) -> Result<std::path::PathBuf> {
    let path = dir.join(format!("frame_{index:06}.ply"));
    let file = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    let mut out = BufWriter::new(file);
    write_ply(&mut out, sim).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

pub fn write_ply(out: &mut impl Write, sim: &Simulation) -> std::io::Result<()> {
    let p = &sim.particles;
    writeln!(out, "ply\nformat binary_little_endian 1.0")?;
    writeln!(out, "comment sim_time_s {}", sim.time_s())?;
    writeln!(out, "comment generator soak {}", env!("CARGO_PKG_VERSION"))?;
    writeln!(out, "element vertex {}", p.len())?;
    for (ty, name) in PROPERTIES {
        writeln!(out, "property {ty} {name}")?;
    }
    writeln!(out, "end_header")?;
    for i in 0..p.len() {
        let rest = sim.materials[p.material[i] as usize].rest_density_kg_m3;
        let radius = (3.0 * p.mass[i] / (rest * 4.0 * std::f64::consts::PI as soak_core::Real)).cbrt();
        let floats = [
            p.x[i].x,
            p.x[i].y,
            p.x[i].z,
            p.v[i].x,
            p.v[i].y,
            p.v[i].z,
            p.density[i],
            p.pressure[i],
            p.mass[i],
            radius,
        ];
        for f in floats {
            out.write_all(&(f as f32).to_le_bytes())?;
        }
        out.write_all(&[p.phase[i] as u8])?;
        out.write_all(&p.id[i].to_le_bytes())?;
    }
    out.flush()
}
