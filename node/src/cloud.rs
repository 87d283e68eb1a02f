//! The particle cloud of `/soak/particles` (DESIGN.md): one point per particle,
//! little-endian and dense, with `colors` and `radii` for Rerun's MCAP importer
//! and a packed `rgb` for RViz.

use rayon::prelude::*;
use soak_core::behaviours::porous_lenaerts2009 as porous;
use soak_core::{real_to_f64, Simulation};
use soak_msgs::builtin_interfaces::Time;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::std_msgs::Header;
use soak_msgs::{CloudWriter, FieldType};

/// Fields of `/soak/particles`, in order.
pub const PARTICLE_FIELDS: &[(&str, FieldType)] = &[
    ("x", FieldType::F32),
    ("y", FieldType::F32),
    ("z", FieldType::F32),
    ("vx", FieldType::F32),
    ("vy", FieldType::F32),
    ("vz", FieldType::F32),
    ("density", FieldType::F32),
    ("pressure", FieldType::F32),
    ("mass", FieldType::F32),
    ("radius", FieldType::F32),
    ("saturation", FieldType::F32),
    ("wetness", FieldType::F32),
    ("phase", FieldType::U8),
    // Index into the scene's materials (in name order), so readers can split by material.
    ("material", FieldType::U16),
    ("id", FieldType::U32),
    ("colors", FieldType::U32),
    ("radii", FieldType::F32),
    ("rgb", FieldType::F32),
];

/// Fields of `/soak/particles/live`, in order: what a viewer draws, 22 bytes a point.
pub const LIVE_FIELDS: &[(&str, FieldType)] = &[
    ("x", FieldType::F32),
    ("y", FieldType::F32),
    ("z", FieldType::F32),
    ("colors", FieldType::U32),
    ("radii", FieldType::F32),
    ("material", FieldType::U16),
];

/// Fields of `/soak/wetness`, in order.
pub const WETNESS_FIELDS: &[(&str, FieldType)] = &[
    ("x", FieldType::F32),
    ("y", FieldType::F32),
    ("z", FieldType::F32),
    ("saturation", FieldType::F32),
    ("wetness", FieldType::F32),
    ("absorbed_mass", FieldType::F32),
    ("colors", FieldType::U32),
    ("radii", FieldType::F32),
];

pub const FRAME_ID: &str = "world";

/// Header of every message of one step: frame `world`, stamped in simulation time.
pub fn header(sim: &Simulation) -> Header {
    Header { stamp: Time::from_secs_f64(real_to_f64(sim.time_s())), frame_id: FRAME_ID.into() }
}

/// Radius of the sphere with the particle's rest volume (thesis 2.3, R = ∛(3V/4π)).
pub fn particle_radius(mass: f64, rest_density: f64) -> f64 {
    (3.0 * mass / (4.0 * std::f64::consts::PI * rest_density)).cbrt()
}

/// 0xRRGGBBAA of a colour (a particle's material colour, darkened by its wetness).
pub fn colour_rgba(rgb: [u8; 3]) -> u32 {
    (rgb[0] as u32) << 24 | (rgb[1] as u32) << 16 | (rgb[2] as u32) << 8 | 0xff
}

/// The PCL/RViz convention: 0x00RRGGBB reinterpreted as a float32.
pub fn packed_rgb(rgb: [u8; 3]) -> f32 {
    f32::from_bits((rgb[0] as u32) << 16 | (rgb[1] as u32) << 8 | rgb[2] as u32)
}

/// Byte offsets of the packed, dense layout of `fields` (as CloudWriter lays it out).
const fn offsets<const N: usize>(fields: &[(&str, FieldType)]) -> [usize; N] {
    let mut at = [0; N];
    let mut k = 0;
    while k + 1 < N {
        at[k + 1] = at[k] + fields[k].1.size();
        k += 1;
    }
    at
}

const PARTICLE_OFFSETS: [usize; PARTICLE_FIELDS.len() + 1] = offsets(PARTICLE_FIELDS);
const PARTICLE_STEP: usize = PARTICLE_OFFSETS[PARTICLE_FIELDS.len()];
const LIVE_OFFSETS: [usize; LIVE_FIELDS.len() + 1] = offsets(LIVE_FIELDS);
const LIVE_STEP: usize = LIVE_OFFSETS[LIVE_FIELDS.len()];

/// How a particle is shown: its colour (darkened when wet) and radius, with S and S·φ.
struct Look {
    colour: [u8; 3],
    radius: f32,
    saturation: soak_core::Real,
    wetness: soak_core::Real,
}

/// Fills a dense cloud of `STEP` bytes a point, one row per particle, in
/// parallel blocks: one pass over the cloud's memory, each row assembled at
/// fixed offsets and copied whole. Neighbouring particles mostly share mass and
/// material, so each block remembers its last radius rather than taking a cube
/// root per particle.
fn fill_rows<const STEP: usize>(
    sim: &Simulation,
    fields: &[(&str, FieldType)],
    row: impl Fn(usize, &Look, &mut [u8; STEP]) + Sync,
) -> PointCloud2 {
    let p = &sim.particles;
    let own_mass = porous::own_masses(p);
    let mut w = CloudWriter::new(fields, p.len());
    debug_assert_eq!(w.point_step(), STEP);
    const ROWS: usize = 512;
    w.data_mut().par_chunks_mut(STEP * ROWS).enumerate().for_each(|(block, rows)| {
        let mut last: Option<((soak_core::Real, u16), f32)> = None;
        for (k, out) in rows.chunks_exact_mut(STEP).enumerate() {
            let i = block * ROWS + k;
            let material = &sim.materials[p.material[i] as usize];
            // Porous particles keep their size as they get heavier.
            let key = (own_mass[i], p.material[i]);
            let (saturation, wetness) = porous::saturation_and_wetness(p, &sim.materials, i);
            let radius = match last {
                Some((seen, r)) if seen == key => r,
                _ => {
                    let r = particle_radius(real_to_f64(own_mass[i]), real_to_f64(material.rest_density_kg_m3)) as f32;
                    last = Some((key, r));
                    r
                }
            };
            let look = Look { colour: porous::shown_colour(material, wetness), radius, saturation, wetness };
            let mut bytes = [0u8; STEP];
            row(i, &look, &mut bytes);
            out.copy_from_slice(&bytes);
        }
    });
    w.finish(header(sim))
}

/// The full cloud of `/soak/particles` and the recording: [`PARTICLE_FIELDS`],
/// then a float32 field for each per-particle value the scene's methods
/// publish ([`Simulation::published_fields`], e.g. `temperature`).
pub fn particle_cloud(sim: &Simulation) -> PointCloud2 {
    let cloud = standard_particle_cloud(sim);
    let published = sim.published_fields();
    if published.is_empty() {
        cloud
    } else {
        with_published_fields(cloud, &published, sim)
    }
}

/// The cloud with the published fields appended to every row.
fn with_published_fields(
    cloud: PointCloud2,
    published: &[(&'static str, &[soak_core::Real])],
    sim: &Simulation,
) -> PointCloud2 {
    let mut fields: Vec<(&str, FieldType)> = PARTICLE_FIELDS.to_vec();
    fields.extend(published.iter().map(|(name, _)| (*name, FieldType::F32)));
    let mut w = CloudWriter::new(&fields, sim.particles.len());
    let step = w.point_step();
    w.data_mut().par_chunks_mut(step).zip(cloud.data.par_chunks(PARTICLE_STEP)).enumerate().for_each(
        |(i, (out, standard))| {
            out[..PARTICLE_STEP].copy_from_slice(standard);
            for (k, (_, values)) in published.iter().enumerate() {
                let v = real_to_f64(values[i]) as f32;
                out[PARTICLE_STEP + 4 * k..PARTICLE_STEP + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
            }
        },
    );
    w.finish(cloud.header)
}

/// The cloud of [`PARTICLE_FIELDS`].
fn standard_particle_cloud(sim: &Simulation) -> PointCloud2 {
    let p = &sim.particles;
    let f = |v: soak_core::Real| real_to_f64(v) as f32;
    fill_rows::<PARTICLE_STEP>(sim, PARTICLE_FIELDS, |i, look, row| {
        let floats = [
            f(p.x[i].x),
            f(p.x[i].y),
            f(p.x[i].z),
            f(p.v[i].x),
            f(p.v[i].y),
            f(p.v[i].z),
            f(p.density[i]),
            f(p.pressure[i]),
            f(p.mass[i]),
            look.radius,
            f(look.saturation),
            f(look.wetness),
        ];
        for (k, v) in floats.iter().enumerate() {
            row[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
        let at = PARTICLE_OFFSETS;
        row[at[12]] = p.phase[i] as u8;
        row[at[13]..at[14]].copy_from_slice(&p.material[i].to_le_bytes());
        row[at[14]..at[15]].copy_from_slice(&p.id[i].to_le_bytes());
        row[at[15]..at[16]].copy_from_slice(&colour_rgba(look.colour).to_le_bytes());
        row[at[16]..at[17]].copy_from_slice(&look.radius.to_le_bytes());
        row[at[17]..at[18]].copy_from_slice(&packed_rgb(look.colour).to_le_bytes());
    })
}

/// The light cloud of `/soak/particles/live` ([`LIVE_FIELDS`]).
pub fn live_cloud(sim: &Simulation) -> PointCloud2 {
    let p = &sim.particles;
    let f = |v: soak_core::Real| real_to_f64(v) as f32;
    fill_rows::<LIVE_STEP>(sim, LIVE_FIELDS, |i, look, row| {
        let at = LIVE_OFFSETS;
        for (k, v) in [f(p.x[i].x), f(p.x[i].y), f(p.x[i].z)].iter().enumerate() {
            row[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
        row[at[3]..at[4]].copy_from_slice(&colour_rgba(look.colour).to_le_bytes());
        row[at[4]..at[5]].copy_from_slice(&look.radius.to_le_bytes());
        row[at[5]..at[6]].copy_from_slice(&p.material[i].to_le_bytes());
    })
}

/// A material's colour as shown: darkened by the particle's wetness (Eq 6.13).
/// The wetness cloud of `/soak/wetness`: the wetness field of Eq 6.14 sampled
/// half a spacing outside the surface particles of every porous body, with S,
/// S·φ, the absorbed mass per particle there, and the darkened colour.
pub fn wetness_cloud(sim: &Simulation) -> PointCloud2 {
    let p = &sim.particles;
    let samples = porous::wetness::surface_wetness(p, &sim.materials);
    let own_mass = porous::own_masses(p);
    let f = |v: soak_core::Real| real_to_f64(v) as f32;
    let material = |i: usize| &sim.materials[p.material[i] as usize];
    let mut w = CloudWriter::new(WETNESS_FIELDS, samples.len());
    w.column_f32("x", samples.iter().map(|s| f(s.x.x)));
    w.column_f32("y", samples.iter().map(|s| f(s.x.y)));
    w.column_f32("z", samples.iter().map(|s| f(s.x.z)));
    w.column_f32("saturation", samples.iter().map(|s| f(s.saturation)));
    w.column_f32("wetness", samples.iter().map(|s| f(s.wetness)));
    w.column_f32("absorbed_mass", samples.iter().map(|s| f(s.absorbed_mass_kg)));
    w.column_u32("colors", samples.iter().map(|s| colour_rgba(porous::shown_colour(material(s.particle), s.wetness))));
    w.column_f32(
        "radii",
        samples.iter().map(|s| {
            let i = s.particle;
            particle_radius(real_to_f64(own_mass[i]), real_to_f64(material(i).rest_density_kg_m3)) as f32
        }),
    );
    w.finish(header(sim))
}

#[cfg(test)]
mod tests {
    use super::*;
    use soak_msgs::CloudReader;

    #[test]
    fn cloud_has_one_point_per_particle_with_every_field() {
        let scene = soak_core::Scene::parse_with_overrides(
            crate::scene_arg::builtin_text("dam_break").unwrap(),
            "t",
            &["solver.particle_spacing_m=0.1".into()],
        )
        .unwrap();
        let sim = scene.instantiate().unwrap();
        let cloud = particle_cloud(&sim);
        let r = CloudReader::new(&cloud, 1 << 20).unwrap();
        assert_eq!(r.len(), sim.particles.len());
        let x = r.required_f32("x").unwrap();
        assert_eq!(x[3], sim.particles.x[3].x as f32);
        assert_eq!(r.u32_column("id").unwrap().unwrap()[5], sim.particles.id[5]);
        let colours = r.u32_column("colors").unwrap().unwrap();
        assert_eq!(colours[0] & 0xff, 0xff, "opaque");
        let radii = r.required_f32("radii").unwrap();
        assert!((radii[0] - 0.5 * 0.1).abs() < 0.02, "radius {} for spacing 0.1", radii[0]);
        assert_eq!(cloud.header.frame_id, "world");
        let live = particle_cloud_and_live_agree(&sim, &cloud);
        assert_eq!(live.point_step, 22, "about 20 bytes a point");
    }

    /// A scene with heat conduction publishes its temperatures after the standard fields.
    #[test]
    fn published_method_fields_follow_the_standard_ones() {
        let scene = soak_core::Scene::parse_with_overrides(
            crate::scene_arg::builtin_text("heat_slab").unwrap(),
            "t",
            &["solver.particle_spacing_m=0.02".into()],
        )
        .unwrap();
        let mut sim = scene.instantiate().unwrap();
        sim.step().unwrap();
        let cloud = particle_cloud(&sim);
        assert_eq!(cloud.fields.last().map(|f| f.name.as_str()), Some("temperature"));
        assert_eq!(cloud.point_step as usize, PARTICLE_STEP + 4);
        let r = CloudReader::new(&cloud, 1 << 20).unwrap();
        let t = r.required_f32("temperature").unwrap();
        let (_, values) = sim.published_fields()[0];
        assert!(t.iter().zip(values).all(|(a, b)| *a == *b as f32));
        let (lo, hi) = t.iter().fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        assert!(lo == 300.0 && hi == 400.0, "held face and cold body: {lo} to {hi} K");
        assert_eq!(r.required_f32("x").unwrap()[2], sim.particles.x[2].x as f32, "standard fields unchanged");
    }

    /// The live cloud carries the same positions, colours, radii and materials as the full one.
    fn particle_cloud_and_live_agree(sim: &Simulation, full: &PointCloud2) -> PointCloud2 {
        let live = live_cloud(sim);
        let (a, b) = (CloudReader::new(full, 1 << 20).unwrap(), CloudReader::new(&live, 1 << 20).unwrap());
        assert_eq!(a.len(), b.len());
        for name in ["x", "y", "z", "radii"] {
            assert_eq!(a.required_f32(name).unwrap(), b.required_f32(name).unwrap(), "{name}");
        }
        assert_eq!(a.u32_column("colors").unwrap(), b.u32_column("colors").unwrap());
        assert_eq!(
            live.fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(),
            ["x", "y", "z", "colors", "radii", "material"]
        );
        live
    }

    #[test]
    fn wetness_cloud_samples_porous_surfaces_and_wet_ones_look_darker() {
        let scene = soak_core::Scene::parse(crate::scene_arg::builtin_text("sponges_wicking").unwrap(), "t").unwrap();
        let sim = scene.instantiate().unwrap();
        let cloud = wetness_cloud(&sim);
        let r = CloudReader::new(&cloud, 1 << 20).unwrap();
        assert!(!r.is_empty() && r.len() < sim.particles.len(), "surface samples only: {}", r.len());
        let saturation = r.required_f32("saturation").unwrap();
        let colours = r.u32_column("colors").unwrap().unwrap();
        let (wet, dry) =
            (saturation.iter().position(|&s| s == 1.0).unwrap(), saturation.iter().position(|&s| s == 0.0).unwrap());
        let red = |c: u32| c >> 24;
        assert!(red(colours[wet]) < red(colours[dry]), "{:#x} vs {:#x}", colours[wet], colours[dry]);
        let particles = particle_cloud(&sim);
        let wetness = CloudReader::new(&particles, 1 << 20).unwrap().required_f32("wetness").unwrap();
        assert!(wetness.iter().any(|&w| (w - 0.7).abs() < 1e-6), "S·φ = 0.7 for the soaked sponge");
        assert_eq!(cloud.header.stamp, particles.header.stamp);
    }
}
