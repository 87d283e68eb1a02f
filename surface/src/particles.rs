//! What the mesher reads of a frame: the particles' positions, shown colours
//! (Eq 6.13 already applied), saturations and materials, from the frame's
//! `/soak/particles` cloud (a run and its replay mesh the same thing) or from
//! a simulation directly (the validation cases), and which particles of which
//! material make a surface.

use anyhow::{Context, Result};
use soak_core::behaviours::porous_lenaerts2009::{self as porous, PorousParams};
use soak_core::materials::{Material, MaterialKind};
use soak_core::scene::SurfaceSpec;
use soak_core::{real_to_f64, Simulation};
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::CloudReader;

/// Largest cloud the mesher reads (a corrupt recording must not allocate without bound).
const MAX_POINTS: usize = 50_000_000;

/// One frame's particles, as columns.
#[derive(Clone, Debug, Default)]
pub struct SurfaceParticles {
    pub positions: Vec<[f32; 3]>,
    /// 0xRRGGBBAA, darkened where wet (Eq 6.13).
    pub colours: Vec<u32>,
    /// S of Eq 6.1 (0 for particles that hold no water).
    pub saturation: Vec<f32>,
    /// Index into the scene's materials.
    pub material: Vec<u16>,
}

impl SurfaceParticles {
    /// The particles of a `/soak/particles` cloud (`x y z` required;
    /// `colors`, `saturation`, `material` read when present).
    pub fn of_cloud(cloud: &PointCloud2) -> Result<Self> {
        let c = CloudReader::new(cloud, MAX_POINTS).context("reading the particle cloud")?;
        let (x, y, z) = (c.required_f32("x")?, c.required_f32("y")?, c.required_f32("z")?);
        let n = x.len();
        Ok(Self {
            positions: (0..n).map(|i| [x[i], y[i], z[i]]).collect(),
            colours: c.u32_column("colors")?.unwrap_or_else(|| vec![0x4080c0ff; n]),
            saturation: c.f32_column("saturation")?.unwrap_or_else(|| vec![0.0; n]),
            material: c.u16_column("material")?.unwrap_or_else(|| vec![0; n]),
        })
    }

    /// The particles of a simulation, shown as `/soak/particles` shows them.
    pub fn of_simulation(sim: &Simulation) -> Self {
        let p = &sim.particles;
        let f = |v: soak_core::Real| real_to_f64(v) as f32;
        let mut out = Self::default();
        for i in 0..p.len() {
            let material = &sim.materials[p.material[i] as usize];
            let (saturation, wetness) = porous::saturation_and_wetness(p, &sim.materials, i);
            let [r, g, b] = porous::shown_colour(material, wetness);
            out.positions.push([f(p.x[i].x), f(p.x[i].y), f(p.x[i].z)]);
            out.colours.push(u32::from_be_bytes([r, g, b, 0xff]));
            out.saturation.push(f(saturation));
            out.material.push(p.material[i]);
        }
        out
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// Which of a material's particles its surface wraps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Covers {
    /// Every particle: fluids and porous bodies.
    All,
    /// Particles wetter than this saturation: wet and moist sand (dry sand is grains, Fig 6.5).
    WetterThan(f32),
}

/// A material that gets a surface.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceMaterial {
    pub name: String,
    /// Its index in the scene's materials (the clouds' `material` field).
    pub index: u16,
    pub covers: Covers,
    /// Whether the vertex alpha carries the interpolated saturation, so the
    /// mesh fades in as sand gets wet (thesis 6.7); otherwise opaque.
    pub alpha_by_saturation: bool,
}

/// The materials that get a surface: every fluid, granular and porous one.
/// Rigid, elastic and cloth bodies that hold no water have their own shapes.
pub fn surface_materials(materials: &[Material], spec: &SurfaceSpec) -> Vec<SurfaceMaterial> {
    let wet_sand = spec.wet_sand_saturation.get() as f32;
    materials
        .iter()
        .enumerate()
        .filter_map(|(index, m)| {
            let porous = m.params::<PorousParams>().is_some();
            let (covers, alpha_by_saturation) = match m.kind {
                MaterialKind::Granular => (Covers::WetterThan(wet_sand), true),
                MaterialKind::Fluid => (Covers::All, false),
                _ if porous => (Covers::All, false),
                _ => return None,
            };
            Some(SurfaceMaterial { name: m.name.clone(), index: index as u16, covers, alpha_by_saturation })
        })
        .collect()
}

impl SurfaceMaterial {
    /// The indices of the frame's particles this surface wraps (those at a
    /// finite position: a damaged recording's NaN is left out, not meshed).
    pub fn covered(&self, particles: &SurfaceParticles) -> Vec<usize> {
        (0..particles.len())
            .filter(|&i| particles.material[i] == self.index)
            .filter(|&i| particles.positions[i].iter().all(|c| c.is_finite()))
            .filter(|&i| match self.covers {
                Covers::All => true,
                Covers::WetterThan(s) => particles.saturation[i] > s,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fluids_sand_and_porous_bodies_get_surfaces_and_other_solids_do_not() {
        let scene = soak_core::Scene::parse(
            r#"
name = "kinds"
[solver]
particle_spacing_m = 0.05
[materials.water]
kind = "fluid"
[materials.sand]
kind = "granular"
[materials.sand.sand_zhu2005]
friction_angle_deg = 30.0
[materials.sponge]
kind = "rigid"
rest_density_kg_m3 = 400.0
[materials.sponge.porous_lenaerts2009]
porosity = 0.7
[materials.brick]
kind = "rigid"
rest_density_kg_m3 = 2000.0
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] } }
"#,
            "kinds",
        )
        .unwrap();
        let sim = scene.instantiate().unwrap();
        let spec = SurfaceSpec::default();
        let surfaced = surface_materials(&sim.materials, &spec);
        let named = |n: &str| surfaced.iter().find(|m| m.name == n);
        assert_eq!(named("water").map(|m| (m.covers, m.alpha_by_saturation)), Some((Covers::All, false)));
        assert_eq!(named("sponge").map(|m| (m.covers, m.alpha_by_saturation)), Some((Covers::All, false)));
        assert_eq!(named("sand").map(|m| (m.covers, m.alpha_by_saturation)), Some((Covers::WetterThan(0.05), true)));
        assert!(named("brick").is_none());
        for m in &surfaced {
            assert_eq!(sim.materials[m.index as usize].name, m.name, "the index is the cloud's material field");
        }
    }
}
