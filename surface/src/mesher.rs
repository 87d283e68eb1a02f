//! The mesher: one surface per material from a frame's particles, by
//! splashsurf's own pipeline (its `reconstruct` command): the colour field of
//! Eq 2.8 on a sparse marching-cubes grid (`reconstruct_surface_inplace`,
//! whose workspace each material keeps between frames), marching-cubes
//! cleanup, Laplacian smoothing with feature weights from the particles'
//! weighted neighbour counts, area-weighted vertex normals smoothed over the
//! mesh, and vertex colours by Eq 6.14 with Shepard normalisation.
//!
//! Multi-resolution particles (thesis ch. 3) enter with one common radius,
//! that of the scene's particle spacing: splashsurf takes one particle volume,
//! so a merged particle counts as one base particle in the colour field. The
//! volume this loses is measured by `surface_volume` on the heterogeneous tank.

use crate::mesh::SurfaceMesh;
use crate::particles::{SurfaceMaterial, SurfaceParticles};
use anyhow::{anyhow, Result};
use nalgebra::{SVector, Vector3};
use rayon::prelude::*;
use soak_core::scene::SurfaceSpec;
use splashsurf_lib::mesh::Mesh3d;
use splashsurf_lib::sph_interpolation::SphInterpolator;
use splashsurf_lib::{postprocessing, Parameters, SurfaceReconstruction};

/// splashsurf's default normalisation of the weighted neighbour count into
/// smoothing weights (its `--mesh-smoothing-weights-normalization`).
const SMOOTHING_WEIGHT_NORMALISATION: f32 = 13.0;
/// The cleanup's vertex-snapping passes (splashsurf's pipeline uses 5).
const CLEANUP_PASSES: usize = 5;
/// The colour field's rest density: any value, the iso threshold is relative to it.
const REST_DENSITY: f32 = 1000.0;

/// Meshes frames, keeping one reconstruction workspace per material.
pub struct Mesher {
    spec: SurfaceSpec,
    spacing_m: f32,
    materials: Vec<SurfaceMaterial>,
    workspaces: Vec<SurfaceReconstruction<i64, f32>>,
}

impl Mesher {
    /// A mesher for `materials` of a scene whose particle spacing is `spacing_m`.
    pub fn new(spec: SurfaceSpec, spacing_m: f64, materials: Vec<SurfaceMaterial>) -> Self {
        let workspaces = materials.iter().map(|_| SurfaceReconstruction::default()).collect();
        Self { spec, spacing_m: spacing_m as f32, materials, workspaces }
    }

    /// The mesher of a simulation: its surface materials at its particle spacing.
    pub fn of_simulation(spec: &SurfaceSpec, sim: &soak_core::Simulation) -> Self {
        let spacing = soak_core::real_to_f64(sim.settings.particle_spacing_m);
        Self::new(spec.clone(), spacing, crate::particles::surface_materials(&sim.materials, spec))
    }

    pub fn materials(&self) -> &[SurfaceMaterial] {
        &self.materials
    }

    pub fn spec(&self) -> &SurfaceSpec {
        &self.spec
    }

    /// One mesh per surface material of the frame (empty where the material
    /// has no particle to wrap), in the order of [`Self::materials`].
    pub fn mesh(&mut self, particles: &SurfaceParticles) -> Result<Vec<SurfaceMesh>> {
        let params = self.parameters();
        let mut out = Vec::with_capacity(self.materials.len());
        for (material, workspace) in self.materials.iter().zip(&mut self.workspaces) {
            let covered = material.covered(particles);
            let mut mesh = SurfaceMesh { material: material.name.clone(), ..Default::default() };
            if !covered.is_empty() {
                let wrapped = Wrapped::of(particles, &covered);
                reconstruct(&wrapped, &params, &self.spec, material.alpha_by_saturation, workspace, &mut mesh)
                    .map_err(|e| anyhow!("meshing \"{}\": {e:#}", material.name))?;
            }
            out.push(mesh);
        }
        Ok(out)
    }

    /// splashsurf's parameters, in metres, from the spec's multiples of the spacing.
    fn parameters(&self) -> Parameters<f32> {
        let dx = self.spacing_m;
        // The radius of the sphere with a particle's rest volume dx³.
        let radius = dx * (3.0 / (4.0 * std::f32::consts::PI)).cbrt();
        let mut params =
            Parameters::new(radius, self.spec.kernel_radius.get() as f32 * dx, self.spec.cube_size.get() as f32 * dx);
        params.rest_density = REST_DENSITY;
        params.iso_surface_threshold = self.spec.iso_threshold.get() as f32;
        params.global_neighborhood_list = true;
        params
    }
}

/// The particles one surface wraps, as splashsurf takes them.
struct Wrapped {
    positions: Vec<Vector3<f32>>,
    /// sRGB and alpha as numbers 0–255, for interpolation.
    colours: Vec<SVector<f32, 4>>,
    saturation: Vec<f32>,
}

impl Wrapped {
    fn of(particles: &SurfaceParticles, covered: &[usize]) -> Self {
        Self {
            positions: covered.iter().map(|&i| Vector3::from(particles.positions[i])).collect(),
            colours: covered
                .iter()
                .map(|&i| SVector::<f32, 4>::from(particles.colours[i].to_be_bytes().map(f32::from)))
                .collect(),
            saturation: covered.iter().map(|&i| particles.saturation[i]).collect(),
        }
    }
}

/// splashsurf's pipeline on one material's particles, into `out`.
fn reconstruct(
    wrapped: &Wrapped,
    params: &Parameters<f32>,
    spec: &SurfaceSpec,
    alpha_by_saturation: bool,
    workspace: &mut SurfaceReconstruction<i64, f32>,
    out: &mut SurfaceMesh,
) -> Result<()> {
    splashsurf_lib::reconstruct_surface_inplace(&wrapped.positions, params, workspace)?;
    if workspace.mesh.triangles.is_empty() {
        return Ok(());
    }
    let connectivity =
        postprocessing::marching_cubes_cleanup(&mut workspace.mesh, &workspace.grid, None, CLEANUP_PASSES, false);
    let densities = workspace.particle_densities.as_deref().ok_or_else(|| anyhow!("splashsurf gave no densities"))?;
    let rest_mass = REST_DENSITY * 4.0 / 3.0 * std::f32::consts::PI * params.particle_radius.powi(3);
    let interpolator = SphInterpolator::new(&wrapped.positions, densities, rest_mass, params.compact_support_radius);

    let iterations = spec.smoothing_iterations.get() as usize;
    if iterations > 0 {
        let neighbours =
            workspace.particle_neighbors.as_deref().ok_or_else(|| anyhow!("splashsurf gave no neighbours"))?;
        let weights = smoothing_weights(
            &wrapped.positions,
            neighbours,
            params.compact_support_radius,
            &interpolator,
            &workspace.mesh.vertices,
        );
        postprocessing::par_laplacian_smoothing_inplace(&mut workspace.mesh, &connectivity, iterations, 1.0, &weights);
    }

    let mut normals: Vec<Vector3<f32>> =
        workspace.mesh.par_vertex_normals().into_iter().map(|n| n.into_inner()).collect();
    let normal_iterations = spec.normal_smoothing_iterations.get() as usize;
    if normal_iterations > 0 {
        postprocessing::par_laplacian_smoothing_normals_inplace(&mut normals, &connectivity, normal_iterations);
    }

    let vertices = workspace.mesh.vertices();
    // Shepard's interpolation of one colour is that colour: a material shown in
    // one colour (dry, or evenly wet) skips the kernel sums (a quarter of the
    // time of a 16k frame).
    let uniform = wrapped.colours.first().filter(|&&c| spec.shepard && wrapped.colours.iter().all(|&d| d == c));
    let colours = match uniform {
        Some(&c) => vec![c; vertices.len()],
        None => interpolator.interpolate_vector_quantity(&wrapped.colours, vertices, spec.shepard),
    };
    let alpha = alpha_by_saturation
        .then(|| interpolator.interpolate_scalar_quantity(&wrapped.saturation, vertices, spec.shepard));
    let byte = |c: f32| c.round().clamp(0.0, 255.0) as u8;
    out.vertices = vertices.iter().map(|v| [v.x, v.y, v.z]).collect();
    out.normals = normals.iter().map(|n| n.try_normalize(0.0).unwrap_or(Vector3::y()).into()).collect();
    out.colours = colours
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let a = alpha.as_ref().map_or(c[3], |s| 255.0 * s[k]);
            [byte(c[0]), byte(c[1]), byte(c[2]), byte(a)]
        })
        .collect();
    out.triangles = workspace.mesh.triangles.iter().map(|t| t.map(|i| i as u32)).collect();
    Ok(())
}

/// splashsurf's feature weights: each particle's neighbour count weighted by
/// 1 − r²/h², interpolated to the vertices, normalised and passed through a
/// smooth step, so that isolated particles and thin sheets smooth less.
fn smoothing_weights(
    positions: &[Vector3<f32>],
    neighbours: &[Vec<usize>],
    support: f32,
    interpolator: &SphInterpolator<f32>,
    vertices: &[Vector3<f32>],
) -> Vec<f32> {
    let h2 = support * support;
    let counts: Vec<f32> = neighbours
        .par_iter()
        .enumerate()
        .map(|(i, nl)| {
            nl.iter().map(|&j| 1.0 - ((positions[i] - positions[j]).norm_squared() / h2).clamp(0.0, 1.0)).sum()
        })
        .collect();
    interpolator
        .interpolate_scalar_quantity(&counts, vertices, true)
        .into_par_iter()
        .map(|n| {
            let x = (n.max(0.0) / SMOOTHING_WEIGHT_NORMALISATION).min(1.0);
            x * x * x * (x * (6.0 * x - 15.0) + 10.0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::Covers;
    use crate::topology::Topology;

    /// A cube of `n`³ particles on a lattice of spacing `dx`, in one colour.
    fn lattice_cube(n: usize, dx: f32, rgba: u32) -> SurfaceParticles {
        let mut p = SurfaceParticles::default();
        for i in 0..n * n * n {
            let (x, y, z) = (i % n, i / n % n, i / (n * n));
            p.positions.push([(x as f32 + 0.5) * dx, (y as f32 + 0.5) * dx, (z as f32 + 0.5) * dx]);
            p.colours.push(rgba);
            p.saturation.push(0.0);
            p.material.push(0);
        }
        p
    }

    fn water() -> SurfaceMaterial {
        SurfaceMaterial { name: "water".into(), index: 0, covers: Covers::All, alpha_by_saturation: false }
    }

    /// Fig 6.5: sand's mesh covers its wet part only, fading in with saturation.
    #[test]
    fn sand_is_meshed_where_wet_with_its_saturation_as_alpha() {
        let (n, dx) = (8, 0.02);
        let mut particles = lattice_cube(n, dx, 0xc8aa73ff);
        // The upper half at S = 0.5, the lower half dry.
        for (p, s) in particles.positions.iter().zip(&mut particles.saturation) {
            *s = if p[1] > 0.5 * n as f32 * dx { 0.5 } else { 0.0 };
        }
        let sand = SurfaceMaterial {
            name: "sand".into(),
            index: 0,
            covers: Covers::WetterThan(0.05),
            alpha_by_saturation: true,
        };
        let mesh = Mesher::new(SurfaceSpec::default(), dx as f64, vec![sand]).mesh(&particles).unwrap().remove(0);
        assert!(Topology::of(&mesh).is_closed_manifold());
        let lowest = mesh.vertices.iter().map(|v| v[1]).fold(f32::INFINITY, f32::min);
        assert!(lowest > 0.5 * n as f32 * dx - dx, "the mesh reaches down to {lowest} m, into the dry half");
        for c in &mesh.colours {
            assert!(c[3].abs_diff(128) <= 1, "alpha {} for S = 0.5", c[3]);
            assert!(c[0].abs_diff(0xc8) <= 1, "colour {c:?}");
        }
    }

    /// A damaged recording may put a particle anywhere: far-flung ones give
    /// an error or a small mesh, never a panic or a grid the size of the span.
    #[test]
    fn far_flung_particles_mesh_or_fail_without_panicking() {
        let (n, dx) = (4, 0.02);
        for far in [1.0e4f32, 1.0e30] {
            let mut particles = lattice_cube(n, dx, 0x3366ccff);
            particles.positions.push([far, 0.0, 0.0]);
            particles.colours.push(0x3366ccff);
            particles.saturation.push(0.0);
            particles.material.push(0);
            let mut mesher = Mesher::new(SurfaceSpec::default(), dx as f64, vec![water()]);
            let started = std::time::Instant::now();
            match mesher.mesh(&particles) {
                Ok(meshes) => assert!(meshes[0].vertices.len() < 100_000, "{} vertices", meshes[0].vertices.len()),
                Err(e) => eprintln!("a particle at {far} m: {e:#}"),
            }
            assert!(started.elapsed().as_secs_f64() < 10.0, "a particle at {far} m took {:?}", started.elapsed());
        }
    }

    #[test]
    fn particles_at_no_finite_place_are_left_out() {
        let (n, dx) = (6, 0.02);
        let mut particles = lattice_cube(n, dx, 0x3366ccff);
        let whole = Mesher::new(SurfaceSpec::default(), dx as f64, vec![water()]).mesh(&particles).unwrap().remove(0);
        for bad in [[f32::NAN, 0.0, 0.0], [0.0, f32::INFINITY, 0.0]] {
            particles.positions.push(bad);
            particles.colours.push(0x3366ccff);
            particles.saturation.push(0.0);
            particles.material.push(0);
        }
        let mut mesher = Mesher::new(SurfaceSpec::default(), dx as f64, vec![water()]);
        let mesh = mesher.mesh(&particles).unwrap().remove(0);
        assert!(
            (mesh.enclosed_volume() - whole.enclosed_volume()).abs() < 1e-9,
            "the non-finite particles changed the mesh"
        );
        assert!(mesh.vertices.iter().flatten().all(|c| c.is_finite()));
    }

    #[test]
    fn a_lattice_cube_meshes_closed_with_its_volume_and_colour() {
        let (n, dx) = (12, 0.02);
        let particles = lattice_cube(n, dx, 0x3366ccff);
        let mut mesher = Mesher::new(SurfaceSpec::default(), dx as f64, vec![water()]);
        let mesh = mesher.mesh(&particles).unwrap().remove(0);
        let topology = Topology::of(&mesh);
        assert!(topology.is_closed_manifold(), "{topology:?}");
        let volume = mesh.enclosed_volume();
        let expected = (n as f64 * dx as f64).powi(3);
        eprintln!("volume {volume:.6e} of {expected:.6e}: {:+.2} %", 100.0 * (volume / expected - 1.0));
        assert!((volume / expected - 1.0).abs() < 0.1, "volume {volume} of {expected}");
        for c in &mesh.colours {
            assert!(c.iter().zip([0x33, 0x66, 0xcc, 0xff]).all(|(&a, b)| a.abs_diff(b) <= 1), "colour {c:?}");
        }
        // The workspace is reused: a second frame gives the same surface
        // (its vertices may come in another order: the grid is meshed in parallel).
        let again = mesher.mesh(&particles).unwrap().remove(0);
        assert_eq!((again.vertices.len(), again.triangles.len()), (mesh.vertices.len(), mesh.triangles.len()));
        assert!((again.enclosed_volume() - volume).abs() < 1e-9 * volume.abs().max(1.0));
    }
}
