//! The look of sand (thesis 5.3.2): pseudo-random grains drawn for every
//! granular particle, fixed per particle id so that they do not flicker
//! (`--grains N`, off by default). Each grain sits at a hash of (id, k) in the
//! particle's sphere, N^(−1/3) of its radius large, in the particle's colour
//! (already darkened where wet, Eq 6.13) with ±15 % brightness per grain.
//! Logged as `world/grains/<material>`.

use soak_core::Phase;

/// Grain positions, colours and radii of one material.
#[derive(Default)]
pub struct Grains {
    pub positions: Vec<[f32; 3]>,
    pub colours: Vec<rerun::Color>,
    pub radii: Vec<f32>,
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
        out.colours.push(rerun::Color::from_unmultiplied_rgba(tint(r), tint(g), tint(b), a));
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
