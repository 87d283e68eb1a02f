//! The particle cloud of `/soak/particles` (DESIGN.md): one point per particle,
//! little-endian and dense, with `colors` and `radii` for Rerun's MCAP importer
//! and a packed `rgb` for RViz.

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
    ("id", FieldType::U32),
    ("colors", FieldType::U32),
    ("radii", FieldType::F32),
    ("rgb", FieldType::F32),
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

/// 0xRRGGBBAA of a particle: its material's colour (wetness darkening, Eq 6.13,
/// joins with porous materials).
pub fn colour_rgba(rgb: [u8; 3]) -> u32 {
    (rgb[0] as u32) << 24 | (rgb[1] as u32) << 16 | (rgb[2] as u32) << 8 | 0xff
}

/// The PCL/RViz convention: 0x00RRGGBB reinterpreted as a float32.
pub fn packed_rgb(rgb: [u8; 3]) -> f32 {
    f32::from_bits((rgb[0] as u32) << 16 | (rgb[1] as u32) << 8 | rgb[2] as u32)
}

pub fn particle_cloud(sim: &Simulation) -> PointCloud2 {
    let p = &sim.particles;
    let f = |v: soak_core::Real| real_to_f64(v) as f32;
    let mut w = CloudWriter::new(PARTICLE_FIELDS, p.len());
    w.column_f32("x", p.x.iter().map(|x| f(x.x)));
    w.column_f32("y", p.x.iter().map(|x| f(x.y)));
    w.column_f32("z", p.x.iter().map(|x| f(x.z)));
    w.column_f32("vx", p.v.iter().map(|v| f(v.x)));
    w.column_f32("vy", p.v.iter().map(|v| f(v.y)));
    w.column_f32("vz", p.v.iter().map(|v| f(v.z)));
    w.column_f32("density", p.density.iter().map(|&d| f(d)));
    w.column_f32("pressure", p.pressure.iter().map(|&d| f(d)));
    w.column_f32("mass", p.mass.iter().map(|&d| f(d)));
    let radii: Vec<f32> = (0..p.len())
        .map(|i| {
            let rest = sim.materials[p.material[i] as usize].rest_density_kg_m3;
            particle_radius(real_to_f64(p.mass[i]), real_to_f64(rest)) as f32
        })
        .collect();
    w.column_f32("radius", radii.iter().copied());
    w.column_f32("saturation", std::iter::repeat_n(0.0, p.len()));
    w.column_f32("wetness", std::iter::repeat_n(0.0, p.len()));
    w.column_u8("phase", p.phase.iter().map(|&ph| ph as u8));
    w.column_u32("id", p.id.iter().copied());
    let rgb = |i: usize| sim.materials[p.material[i] as usize].colour_rgb;
    w.column_u32("colors", (0..p.len()).map(|i| colour_rgba(rgb(i))));
    w.column_f32("radii", radii.iter().copied());
    w.column_f32("rgb", (0..p.len()).map(|i| packed_rgb(rgb(i))));
    w.finish(header(sim))
}

/// The wetness cloud of `/soak/wetness`: the porous particles. There are none
/// until porous materials exist, so the cloud is empty (with its fields) for now.
pub fn wetness_cloud(sim: &Simulation) -> PointCloud2 {
    CloudWriter::new(WETNESS_FIELDS, 0).finish(header(sim))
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
    }
}
