//! `surface_*` cases (thesis 2.4.1, 6.7; issue 29): the meshes soak-surface
//! makes from the frames of real runs, checked against what the particles
//! are, never against an earlier mesh.
//!
//! - `surface_manifold`: every edge in exactly two triangles, every vertex
//!   one fan, on frames of the resting column, the dam break after impact and
//!   a falling drop (the counting is soak-surface's own [`Topology`], not
//!   splashsurf's; its unit tests are the broken meshes it must catch).
//! - `surface_volume`: the enclosed volume (divergence theorem) against
//!   Σ m/ρ0 of the fluid: within 2 % in the resting column, 5 % in the dam break.
//! - `surface_placement`: the mean distance from a vertex to the nearest
//!   particle between 0.5 and 0.8 spacings, the largest below 1.5.
//! - `surface_colour`: a column of one colour comes back within 1/255 at every
//!   vertex, and a saturated porous block at δ × its dry colour (Eq 6.13–6.14).
//! - `surface_steadiness`: in the resting column, the mean distance from a
//!   vertex to the nearest vertex of the frame before stays below 0.05 spacings.

use super::{parse_scene, parse_scene_with, CaseReport, Check};
use soak_core::behaviours::porous_lenaerts2009::{pore_capacity_kg, PorousFields, PorousParams};
use soak_core::{real_to_f64, Real, Simulation};
use soak_surface::{Mesher, SurfaceMesh, SurfaceParticles, Topology};
use std::time::Instant;

/// The resting column's frames: after `COLUMN_SETTLE_S`, every `COLUMN_FRAME_S`.
const COLUMN_FRAMES: usize = 4;
const COLUMN_SETTLE_S: Real = 0.5;
const COLUMN_FRAME_S: Real = 0.1;
/// The dam break's frames, after the front hits the far wall (about 0.4 s).
const DAM_BREAK_TIMES_S: [Real; 3] = [0.45, 0.6, 0.75];
/// When the porous drop's water is meshed: the block has been absorbing for 0.7 s.
const MULTIRES_TIME_S: Real = 1.0;
/// The falling drop's frames.
const DROP_TIMES_S: [Real; 3] = [0.0, 0.15, 0.3];

/// A sphere of water falling in an empty tank.
/// How many of one kind of flaw a mesh's topology has.
type FlawCount = fn(&Topology) -> usize;

const DROP_SCENE: &str = r#"
name = "falling_drop"
[solver]
pressure = "dfsph_bender2017"
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 30.0
[materials.water.viscosity_monaghan1992]
alpha = 0.1
[[bodies]]
material = "water"
shape = { sphere = { centre = [0.3, 0.8, 0.3], radius_m = 0.12 } }
[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.6, 1.2, 0.6], open_top = true }
"#;

/// A saturated porous block, floating without gravity: its colour is Eq 6.13's at S φ ≈ 1.
const WET_BLOCK_SCENE: &str = r#"
name = "wet_block"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.sponge]
kind = "rigid"
rest_density_kg_m3 = 400.0
colour_rgb = [240, 200, 60]
[materials.sponge.porous_lenaerts2009]
porosity = 0.999
wet_darkening = 0.5
[[bodies]]
material = "sponge"
shape = { box = { min = [0.1, 0.1, 0.1], max = [0.3, 0.26, 0.26] } }
[[walls]]
container = { min = [0.0, 0.0, 0.0], max = [0.4, 0.4, 0.4], open_top = true }
"#;

/// One meshed frame: its meshes and the particles they wrap.
struct Meshed {
    meshes: Vec<SurfaceMesh>,
    particles: SurfaceParticles,
    /// Σ m/ρ0 of the fluid (m³).
    fluid_volume_m3: f64,
    spacing_m: f64,
}

/// Runs `sim` to each of `times_s` and meshes it there with the scene's `[output.surface]`.
fn meshed_frames(scene: &soak_core::Scene, times_s: &[Real]) -> Result<(Vec<Meshed>, u64, usize), String> {
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    let spacing_m = real_to_f64(sim.settings.particle_spacing_m);
    let mut mesher = Mesher::of_simulation(&scene.output.surface, &sim);
    let mut frames = Vec::new();
    for &t in times_s {
        while sim.time_s() < t {
            sim.step().map_err(|e| e.to_string())?;
        }
        let particles = SurfaceParticles::of_simulation(&sim);
        let meshes = mesher.mesh(&particles).map_err(|e| format!("{e:#}"))?;
        frames.push(Meshed { meshes, particles, fluid_volume_m3: fluid_volume(&sim), spacing_m });
    }
    Ok((frames, sim.step_count(), sim.particles.len()))
}

/// Σ m/ρ0 over the fluid particles (m³).
fn fluid_volume(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] == soak_core::particles::Phase::Fluid)
        .map(|i| real_to_f64(p.mass[i] / sim.materials[p.material[i] as usize].rest_density_kg_m3))
        .sum()
}

fn column(overrides: &[String]) -> Result<soak_core::Scene, String> {
    let text = soak_core::scene::builtin_text("hydrostatic").ok_or("no built-in hydrostatic scene")?;
    parse_scene_with(text, "builtin:hydrostatic", overrides).map_err(|e| e.to_string())
}

fn dam_break() -> Result<soak_core::Scene, String> {
    let text = soak_core::scene::builtin_text("dam_break").ok_or("no built-in dam_break scene")?;
    parse_scene(text, "builtin:dam_break").map_err(|e| e.to_string())
}

fn column_times() -> Vec<Real> {
    (0..COLUMN_FRAMES).map(|k| COLUMN_SETTLE_S + k as Real * COLUMN_FRAME_S).collect()
}

/// The meshes of every frame, each once.
fn all_meshes(frames: &[Meshed]) -> impl Iterator<Item = &SurfaceMesh> {
    frames.iter().flat_map(|f| f.meshes.iter())
}

pub fn run_manifold() -> Result<CaseReport, String> {
    let start = Instant::now();
    let (column, steps_a, n_a) = meshed_frames(&column(&[])?, &column_times())?;
    let (dam, steps_b, n_b) = meshed_frames(&dam_break()?, &DAM_BREAK_TIMES_S)?;
    let drop_scene = parse_scene(DROP_SCENE, "falling_drop").map_err(|e| e.to_string())?;
    let (drop, steps_c, n_c) = meshed_frames(&drop_scene, &DROP_TIMES_S)?;
    let mut checks = Vec::new();
    let mut triangles = 0;
    for (name, frames) in [("column", &column), ("dam_break", &dam), ("drop", &drop)] {
        let topologies: Vec<Topology> = all_meshes(frames).map(Topology::of).collect();
        let sum = |f: fn(&Topology) -> usize| topologies.iter().map(f).sum::<usize>() as Real;
        triangles += all_meshes(frames).map(|m| m.triangles.len()).sum::<usize>();
        let empty = all_meshes(frames).filter(|m| m.is_empty()).count() as Real;
        let flaws: [(&str, FlawCount); 4] = [
            ("boundary_edges", |t| t.boundary_edges),
            ("non_manifold_edges", |t| t.non_manifold_edges),
            ("non_manifold_vertices", |t| t.non_manifold_vertices),
            ("degenerate_triangles", |t| t.degenerate_triangles),
        ];
        for (flaw, count) in flaws {
            checks.push(Check { name: format!("{name}_{flaw}"), value: sum(count), max: Some(0.0), min: None });
        }
        // An empty mesh is trivially manifold: every frame must have a surface.
        checks.push(Check { name: format!("{name}_empty_meshes"), value: empty, max: Some(0.0), min: None });
    }
    checks.push(Check { name: "triangles".into(), value: triangles as Real, max: None, min: None });
    let reference = "closed 2-manifold: every edge in exactly two triangles, one fan per vertex, no empty mesh \
                     (column at 0.5–0.8 s, dam break at 0.45–0.75 s, drop at 0–0.3 s)"
        .to_string();
    let steps = steps_a + steps_b + steps_c;
    Ok(CaseReport::from_checks(
        "surface_manifold",
        n_a + n_b + n_c,
        steps,
        start.elapsed().as_secs_f64(),
        reference,
        checks,
    ))
}

/// Relative volume error of the water's mesh in each frame.
fn volume_errors(frames: &[Meshed]) -> Vec<f64> {
    frames.iter().map(|f| all_volume(&f.meshes) / f.fluid_volume_m3 - 1.0).collect()
}

fn all_volume(meshes: &[SurfaceMesh]) -> f64 {
    meshes.iter().map(SurfaceMesh::enclosed_volume).sum()
}

fn largest_abs(values: &[f64]) -> Real {
    values.iter().fold(0.0f64, |m, v| m.max(v.abs())) as Real
}

pub fn run_volume() -> Result<CaseReport, String> {
    let start = Instant::now();
    let (column, steps_a, n_a) = meshed_frames(&column(&[])?, &column_times())?;
    let (dam, steps_b, n_b) = meshed_frames(&dam_break()?, &DAM_BREAK_TIMES_S)?;
    let (column_errors, dam_errors) = (volume_errors(&column), volume_errors(&dam));
    // Multi-resolution: water that a porous block absorbed from leaves lighter particles,
    // which the common radius counts as whole ones (reported, not bounded).
    let drop_text = soak_core::scene::builtin_text("porous_drop").ok_or("no built-in porous_drop scene")?;
    let porous_drop = parse_scene(drop_text, "builtin:porous_drop").map_err(|e| e.to_string())?;
    let (soaked, steps_c, n_c) = meshed_frames(&porous_drop, &[MULTIRES_TIME_S])?;
    let water_volume =
        soaked[0].meshes.iter().find(|m| m.material == "water").map_or(0.0, SurfaceMesh::enclosed_volume);
    let multires_error = water_volume / soaked[0].fluid_volume_m3 - 1.0;
    let checks = vec![
        Check { name: "column_volume_error".into(), value: largest_abs(&column_errors), max: Some(0.02), min: None },
        Check { name: "column_volume_signed".into(), value: column_errors[0] as Real, max: None, min: None },
        Check { name: "dam_break_volume_error".into(), value: largest_abs(&dam_errors), max: Some(0.05), min: None },
        Check { name: "dam_break_volume_signed".into(), value: dam_errors[0] as Real, max: None, min: None },
        Check { name: "multires_volume_signed".into(), value: multires_error as Real, max: None, min: None },
    ];
    let reference = "enclosed volume (divergence theorem) against Σ m/ρ0 of the water: \
                     within 2 % in the resting column, 5 % in the dam break after impact; reported: the \
                     porous drop's water at 1 s, with the lighter particles absorption leaves (one common radius)"
        .to_string();
    let (particles, steps) = (n_a + n_b + n_c, steps_a + steps_b + steps_c);
    Ok(CaseReport::from_checks("surface_volume", particles, steps, start.elapsed().as_secs_f64(), reference, checks))
}

pub fn run_placement() -> Result<CaseReport, String> {
    let start = Instant::now();
    let (column, steps_a, n_a) = meshed_frames(&column(&[])?, &column_times())?;
    let (dam, steps_b, n_b) = meshed_frames(&dam_break()?, &DAM_BREAK_TIMES_S)?;
    let (mut sum, mut count, mut largest) = (0.0f64, 0usize, 0.0f64);
    for f in column.iter().chain(&dam) {
        let grid = Nearest::new(&f.particles.positions, f.spacing_m);
        for mesh in &f.meshes {
            for v in &mesh.vertices {
                let d = grid.distance(*v) / f.spacing_m;
                (sum, count, largest) = (sum + d, count + 1, largest.max(d));
            }
        }
    }
    let mean = if count > 0 { sum / count as f64 } else { f64::NAN };
    let checks = vec![
        Check { name: "mean_vertex_distance_dx".into(), value: mean as Real, max: Some(0.8), min: Some(0.5) },
        Check { name: "largest_vertex_distance_dx".into(), value: largest as Real, max: Some(1.5), min: None },
        Check { name: "vertices".into(), value: count as Real, max: None, min: None },
    ];
    let reference =
        "distance from each vertex to the nearest particle, in spacings: mean in [0.5, 0.8], largest < 1.5 \
                     (column and dam break frames)"
            .to_string();
    Ok(CaseReport::from_checks(
        "surface_placement",
        n_a + n_b,
        steps_a + steps_b,
        start.elapsed().as_secs_f64(),
        reference,
        checks,
    ))
}

/// Largest difference, in 1/255, between a vertex colour and `expected`.
fn colour_error(meshes: &[SurfaceMesh], expected: [u8; 3]) -> Real {
    let vertices = meshes.iter().flat_map(|m| m.colours.iter());
    vertices.map(|c| (0..3).map(|k| c[k].abs_diff(expected[k])).max().unwrap_or(0)).max().unwrap_or(u8::MAX) as Real
}

pub fn run_colour() -> Result<CaseReport, String> {
    let start = Instant::now();
    let (column, steps_a, n_a) = meshed_frames(&column(&[])?, &column_times())?;
    let water = column[0].particles.colours.first().map(|c| c.to_be_bytes()).ok_or("the column has no particle")?;
    let column_error =
        column.iter().map(|f| colour_error(&f.meshes, [water[0], water[1], water[2]])).fold(0.0, Real::max);

    let scene = parse_scene(WET_BLOCK_SCENE, "wet_block").map_err(|e| e.to_string())?;
    let mut sim = scene.instantiate().map_err(|e| e.to_string())?;
    saturate(&mut sim)?;
    let sponge = &sim.materials[0];
    let delta = sponge.params::<PorousParams>().map(|p| p.wet_darkening.get()).ok_or("the block is not porous")?;
    let wet = sponge.colour_rgb.map(|c| (c as Real * delta).round() as u8);
    let particles = SurfaceParticles::of_simulation(&sim);
    let mut mesher = Mesher::of_simulation(&scene.output.surface, &sim);
    let block = mesher.mesh(&particles).map_err(|e| format!("{e:#}"))?;
    let block_error = colour_error(&block, wet);
    let checks = vec![
        Check { name: "uniform_colour_error_255".into(), value: column_error, max: Some(1.0), min: None },
        Check { name: "saturated_block_error_255".into(), value: block_error, max: Some(1.0), min: None },
        Check {
            name: "block_vertices".into(),
            value: block.iter().map(|m| m.vertices.len()).sum::<usize>() as Real,
            max: None,
            min: Some(1.0),
        },
    ];
    let reference = format!(
        "vertex colours (Eq 6.14): the column's water colour {water:?} within 1/255; the saturated block \
         (S = 1, φ = 0.999, one dry particle deep inside) at δ × dry = {wet:?} within 1/255"
    );
    Ok(CaseReport::from_checks(
        "surface_colour",
        n_a + sim.particles.len(),
        steps_a,
        start.elapsed().as_secs_f64(),
        reference,
        checks,
    ))
}

/// Fills every pore of the scene's porous particles (S = 1) but the one
/// nearest their centre, which stays dry: it lies farther than a kernel
/// support inside, so no vertex sees it, but the colours are then not all
/// one and the mesher really interpolates them (Eq 6.14) rather than copy one.
fn saturate(sim: &mut Simulation) -> Result<(), String> {
    let p = &sim.particles;
    let capacities: Vec<Real> = (0..p.len()).map(|i| pore_capacity_kg(p, &sim.materials, i)).collect();
    let centre = (0..p.len()).fold(soak_core::Vec3::zeros(), |c, i| c + p.x[i]) / p.len().max(1) as Real;
    let dry = (0..p.len()).min_by(|&a, &b| (p.x[a] - centre).norm().total_cmp(&(p.x[b] - centre).norm()));
    let fields = sim.particles.optional.block_mut::<PorousFields>().ok_or("no porous particles")?;
    fields.absorbed_mass_kg.copy_from_slice(&capacities);
    if let Some(i) = dry {
        fields.absorbed_mass_kg[i] = 0.0;
    }
    Ok(())
}

pub fn run_steadiness() -> Result<CaseReport, String> {
    let start = Instant::now();
    let (column, steps, n) = meshed_frames(&column(&[])?, &column_times())?;
    let mut worst = 0.0f64;
    for pair in column.windows(2) {
        let before = Triangles::of(&pair[0].meshes, pair[0].spacing_m);
        let after = pair[1].meshes.iter().flat_map(|m| m.vertices.iter());
        let (sum, count) = after.fold((0.0, 0usize), |(s, c), v| (s + before.distance(*v), c + 1));
        worst = worst.max(sum / count.max(1) as f64 / pair[0].spacing_m);
    }
    let checks = vec![Check { name: "mean_vertex_motion_dx".into(), value: worst as Real, max: Some(0.05), min: None }];
    let reference = format!(
        "mean distance from each vertex to the surface {COLUMN_FRAME_S} s before, in spacings, in the resting column: < 0.05"
    );
    Ok(CaseReport::from_checks("surface_steadiness", n, steps, start.elapsed().as_secs_f64(), reference, checks))
}

/// A frame's triangles, for the distance from a point to the surface they make.
struct Triangles {
    corners: Vec<[[f64; 3]; 3]>,
    /// Triangles by their centroids' cells.
    cells: Nearest<'static>,
}

impl Triangles {
    fn of(meshes: &[SurfaceMesh], cell: f64) -> Self {
        let mut corners = Vec::new();
        for m in meshes {
            corners.extend(m.triangles.iter().map(|t| t.map(|i| m.vertices[i as usize].map(f64::from))));
        }
        let centroids: Vec<[f32; 3]> =
            corners.iter().map(|c| [0, 1, 2].map(|a| ((c[0][a] + c[1][a] + c[2][a]) / 3.0) as f32)).collect();
        Self { corners, cells: Nearest::owning(centroids, cell) }
    }

    /// Distance from `q` to the nearest of the triangles whose centroid lies
    /// within two cells (the triangles are far smaller than a cell).
    fn distance(&self, q: [f32; 3]) -> f64 {
        let q = q.map(f64::from);
        let mut best = f64::INFINITY;
        self.cells
            .for_each_within(q.map(|c| c as f32), 2, |t| best = best.min(point_triangle_distance(q, &self.corners[t])));
        best
    }
}

/// Distance from point `p` to the triangle `t` (the closest-point regions of Ericson's
/// Real-Time Collision Detection, 5.1.5).
fn point_triangle_distance(p: [f64; 3], t: &[[f64; 3]; 3]) -> f64 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let along = |a: [f64; 3], d: [f64; 3], s: f64| [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]];
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let closest = if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = sub(p, b);
        let (d3, d4) = (dot(ab, bp), dot(ac, bp));
        let cp = sub(p, c);
        let (d5, d6) = (dot(ab, cp), dot(ac, cp));
        let (vc, vb, va) = (d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4);
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else if d6 >= 0.0 && d5 <= d6 {
            c
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            along(a, ab, d1 / (d1 - d3))
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            along(a, ac, d2 / (d2 - d6))
        } else if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
            along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)))
        } else {
            let denom = 1.0 / (va + vb + vc);
            let (v, w) = (vb * denom, vc * denom);
            along(along(a, ab, v), ac, w)
        }
    };
    let d = sub(p, closest);
    dot(d, d).sqrt()
}

/// The nearest of a set of points, by a hash grid of cells one spacing wide.
struct Nearest<'a> {
    points: std::borrow::Cow<'a, [[f32; 3]]>,
    cell: f64,
    cells: std::collections::HashMap<[i64; 3], Vec<u32>>,
}

impl<'a> Nearest<'a> {
    fn new(points: &'a [[f32; 3]], cell: f64) -> Self {
        Self::from_cow(std::borrow::Cow::Borrowed(points), cell)
    }

    fn owning(points: Vec<[f32; 3]>, cell: f64) -> Nearest<'static> {
        Nearest::from_cow(std::borrow::Cow::Owned(points), cell)
    }

    fn from_cow(points: std::borrow::Cow<'a, [[f32; 3]]>, cell: f64) -> Self {
        let mut cells: std::collections::HashMap<[i64; 3], Vec<u32>> = std::collections::HashMap::new();
        for (i, p) in points.iter().enumerate() {
            cells.entry(Self::key(p, cell)).or_default().push(i as u32);
        }
        Self { points, cell, cells }
    }

    /// Visits every point in the cells up to `rings` cells from `q`'s.
    fn for_each_within(&self, q: [f32; 3], rings: i64, mut visit: impl FnMut(usize)) {
        let k = Self::key(&q, self.cell);
        for dx in -rings..=rings {
            for dy in -rings..=rings {
                for dz in -rings..=rings {
                    for &i in self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]).into_iter().flatten() {
                        visit(i as usize);
                    }
                }
            }
        }
    }

    fn key(p: &[f32; 3], cell: f64) -> [i64; 3] {
        p.map(|c| (c as f64 / cell).floor() as i64)
    }

    /// Distance to the nearest point (searching up to 4 cells out; farther counts as 4 cells).
    fn distance(&self, q: [f32; 3]) -> f64 {
        let k = Self::key(&q, self.cell);
        let mut best = f64::INFINITY;
        for ring in 0..=4i64 {
            for dx in -ring..=ring {
                for dy in -ring..=ring {
                    for dz in -ring..=ring {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != ring {
                            continue;
                        }
                        let Some(ids) = self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else { continue };
                        for &i in ids {
                            let p = self.points[i as usize];
                            let d2: f64 = (0..3).map(|a| (p[a] as f64 - q[a] as f64).powi(2)).sum();
                            best = best.min(d2.sqrt());
                        }
                    }
                }
            }
            // Every point of a farther ring is at least `ring` cells away.
            if best <= ring as f64 * self.cell {
                return best;
            }
        }
        best.min(4.0 * self.cell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_as_far_from_a_triangle_as_its_closest_point() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let close = |p, d: f64| assert!((point_triangle_distance(p, &t) - d).abs() < 1e-12, "{p:?}");
        close([0.2, 0.2, 0.5], 0.5);
        close([-1.0, -1.0, 0.0], 2f64.sqrt());
        close([0.5, -2.0, 0.0], 2.0);
        close([1.0, 1.0, 0.0], 0.5f64.sqrt());
        close([3.0, 0.0, 4.0], 20f64.sqrt());
    }

    #[test]
    fn the_nearest_point_is_found_across_cells() {
        let points = [[0.0, 0.0, 0.0], [0.35, 0.0, 0.0], [2.0, 2.0, 2.0]];
        let grid = Nearest::new(&points, 0.1);
        assert!((grid.distance([0.3, 0.0, 0.0]) - 0.05).abs() < 1e-6);
        assert!((grid.distance([0.0, 0.15, 0.0]) - 0.15).abs() < 1e-6);
        assert!((grid.distance([1.0, 1.0, 1.0]) - 0.4).abs() < 1e-9, "farther than 4 cells counts as 4");
    }
}
