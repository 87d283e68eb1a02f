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

/// Writes one material's surface of frame `index` into `dir` as
/// `<material>_<index:06>.ply`: binary little-endian, vertex `x y z` float and
/// `red green blue` uchar, face `list uchar int vertex_indices`.
pub fn write_mesh(dir: &Path, index: usize, mesh: &soak_surface::SurfaceMesh) -> Result<std::path::PathBuf> {
    let path = dir.join(format!("{}_{index:06}.ply", file_part(&mesh.material)));
    let file = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    let mut out = BufWriter::new(file);
    write_mesh_ply(&mut out, mesh).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

pub fn write_mesh_ply(out: &mut impl Write, mesh: &soak_surface::SurfaceMesh) -> std::io::Result<()> {
    writeln!(out, "ply\nformat binary_little_endian 1.0")?;
    writeln!(out, "comment material {}", mesh.material)?;
    writeln!(out, "comment generator soak {}", env!("CARGO_PKG_VERSION"))?;
    writeln!(out, "element vertex {}", mesh.vertices.len())?;
    for axis in ["x", "y", "z"] {
        writeln!(out, "property float {axis}")?;
    }
    for channel in ["red", "green", "blue"] {
        writeln!(out, "property uchar {channel}")?;
    }
    writeln!(out, "element face {}", mesh.triangles.len())?;
    writeln!(out, "property list uchar int vertex_indices\nend_header")?;
    for (v, c) in mesh.vertices.iter().zip(&mesh.colours) {
        for x in v {
            out.write_all(&x.to_le_bytes())?;
        }
        out.write_all(&c[..3])?;
    }
    for t in &mesh.triangles {
        out.write_all(&[3])?;
        for &i in t {
            out.write_all(&(i as i32).to_le_bytes())?;
        }
    }
    out.flush()
}

/// A material name as part of a file name: path separators and spaces become `_`.
fn file_part(name: &str) -> String {
    name.chars().map(|c| if c.is_alphanumeric() || c == '-' || c == '_' || c == '.' { c } else { '_' }).collect()
}
