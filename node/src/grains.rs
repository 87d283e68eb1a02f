//! The look of sand (thesis 5.3.2): pseudo-random grains drawn for every
//! granular particle, fixed per particle id so that they do not flicker
//! (`--grains N`, off by default). Each grain sits at a hash of (id, k) in the
//! particle's sphere, N^(−1/3) of its radius large, in the particle's colour
//! (already darkened where wet, Eq 6.13) with ±15 % brightness per grain.
//! Made from a frame's `/soak/particles` cloud; logged to Rerun as
//! `world/grains/<material>` and published on `/soak/grains` ([`grains_cloud`]).

use anyhow::{Context, Result};
use clap::Args;
use soak_core::Phase;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::{CloudReader, CloudWriter, FieldType};

/// `--grains N` of `soak run` and `soak play`: for Rerun and for `/soak/grains` alike.
#[derive(Args, Clone, Copy, Debug, Default)]
pub struct GrainArgs {
    /// Draw N pseudo-random grains in every granular particle (thesis 5.3.2;
    /// fixed per particle id) as `world/grains/<material>` in Rerun, and
    /// publish them on /soak/grains while some node subscribes; 0: off.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=1000))]
    pub grains: u32,
}

/// Fields of `/soak/grains`, in order: those of `/soak/particles/live`, one point per grain.
pub const GRAIN_FIELDS: &[(&str, FieldType)] = crate::cloud::LIVE_FIELDS;

/// Grain positions, colours (RGBA) and radii, with the material of the particle each is in.
#[derive(Default)]
pub struct Grains {
    pub positions: Vec<[f32; 3]>,
    pub colours: Vec<u32>,
    pub radii: Vec<f32>,
    pub material: Vec<u16>,
}

/// Largest particle cloud the grains are made from (a corrupt recording must not allocate without bound).
const MAX_POINTS: usize = 50_000_000;

impl Grains {
    /// `per_particle` grains in every granular particle of a `/soak/particles`
    /// cloud (none if it has no `phase` or `id` field).
    pub fn of_cloud(particles: &PointCloud2, per_particle: u32) -> Result<Self> {
        let cloud = CloudReader::new(particles, MAX_POINTS).context("reading the particle cloud")?;
        let (x, y, z) = (cloud.required_f32("x")?, cloud.required_f32("y")?, cloud.required_f32("z")?);
        let (Some(phase), Some(id)) = (cloud.u8_column("phase")?, cloud.u32_column("id")?) else {
            return Ok(Self::default());
        };
        let colours = cloud.u32_column("colors")?.unwrap_or_else(|| vec![0xc8aa73ff; x.len()]);
        let radius = cloud.f32_column("radius")?.unwrap_or_else(|| vec![0.005; x.len()]);
        let material = cloud.u16_column("material")?.unwrap_or_else(|| vec![0; x.len()]);
        let mut grains = Self::default();
        for i in (0..phase.len()).filter(|&i| is_granular(phase[i])) {
            add_grains(&mut grains, id[i], [x[i], y[i], z[i]], radius[i], colours[i], per_particle);
            grains.material.resize(grains.positions.len(), material[i]);
        }
        Ok(grains)
    }

    /// The grains as a cloud of [`GRAIN_FIELDS`] with the particles' header.
    pub fn to_cloud(&self, header: soak_msgs::std_msgs::Header) -> PointCloud2 {
        let mut w = CloudWriter::new(GRAIN_FIELDS, self.positions.len());
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            w.column_f32(axis, self.positions.iter().map(|p| p[k]));
        }
        w.column_u32("colors", self.colours.iter().copied());
        w.column_f32("radii", self.radii.iter().copied());
        w.column_u16("material", self.material.iter().copied());
        w.finish(header)
    }
}

/// The `/soak/grains` cloud of a frame's particle cloud.
pub fn grains_cloud(particles: &PointCloud2, per_particle: u32) -> Result<PointCloud2> {
    Ok(Grains::of_cloud(particles, per_particle)?.to_cloud(particles.header.clone()))
}

/// SplitMix64: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A number in [−1, 1) from a hash.
fn unit(h: u64) -> f32 {
    (h >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

/// One particle's grains: `count` of them in its sphere of `radius` around `centre`.
pub fn add_grains(out: &mut Grains, id: u32, centre: [f32; 3], radius: f32, rgba: u32, count: u32) {
    let grain_radius = radius / (count as f32).cbrt();
    for k in 0..count {
        let seed = mix((id as u64) << 32 | k as u64);
        // A point in the unit ball by rejection over a hash sequence (a few draws at most).
        let mut offset = [0.0f32; 3];
        let mut h = seed;
        for _ in 0..8 {
            let p = [unit(mix(h)), unit(mix(h ^ 1)), unit(mix(h ^ 2))];
            h = mix(h ^ 3);
            if p.iter().map(|c| c * c).sum::<f32>() <= 1.0 {
                offset = p;
                break;
            }
        }
        let reach = radius - grain_radius;
        out.positions.push([0, 1, 2].map(|a| centre[a] + offset[a] * reach));
        let shade = 1.0 + 0.15 * unit(mix(seed ^ 4));
        let [r, g, b, a] = rgba.to_be_bytes();
        let tint = |c: u8| (c as f32 * shade).round().clamp(0.0, 255.0) as u8;
        out.colours.push(u32::from_be_bytes([tint(r), tint(g), tint(b), a]));
        out.radii.push(grain_radius);
    }
}

/// Whether a cloud's phase code is granular matter.
pub fn is_granular(phase: u8) -> bool {
    phase == Phase::Granular as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grains_are_fixed_per_id_and_stay_inside_the_particle() {
        let (mut a, mut b, mut c) = (Grains::default(), Grains::default(), Grains::default());
        add_grains(&mut a, 7, [1.0, 2.0, 3.0], 0.01, 0xc8aa73ff, 20);
        add_grains(&mut b, 7, [1.0, 2.0, 3.0], 0.01, 0xc8aa73ff, 20);
        add_grains(&mut c, 8, [1.0, 2.0, 3.0], 0.01, 0xc8aa73ff, 20);
        assert_eq!(a.positions, b.positions);
        assert_ne!(a.positions, c.positions);
        for p in &a.positions {
            let d = ((p[0] - 1.0).powi(2) + (p[1] - 2.0).powi(2) + (p[2] - 3.0).powi(2)).sqrt();
            assert!(d <= 0.01 + 1e-6, "grain {d} m from the centre");
        }
        let spread = a.positions.iter().map(|p| p[0]).fold(f32::NEG_INFINITY, f32::max)
            - a.positions.iter().map(|p| p[0]).fold(f32::INFINITY, f32::min);
        assert!(spread > 0.005, "the grains cluster: spread {spread}");
    }
}
