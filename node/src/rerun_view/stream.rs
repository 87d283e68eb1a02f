//! The Rerun stream itself (the `rerun` feature). Entities: `world/particles/<material>` Points3D (positions, the cloud's
//! `colors` — wetness darkening of Eq 6.13 is already in them — and `radii`),
//! `world/control_particles`, `world/colliders` (the analytic colliders, static,
//! and the boundary particles under `world/colliders/boundary_particles`), and every
//! numeric value of `/soak/stats` as a `stats/<name>` scalar; with `--grains N`,
//! the grains of the granular particles as `world/grains/<material>`; the
//! surface meshes as `world/surface/<material>` Mesh3D (from the mesher's
//! thread, [`RerunSurfaces`]). Timelines `sim_time` (seconds) and `step`.
//! The default blueprint has two tabs on the left: "surface" (the meshes, with
//! the particles they wrap hidden) and "particles" (every particle, no mesh).
//!
//! A frame is logged from the same PointCloud2 and DiagnosticArray that go to
//! ROS and the recording, so `soak run` and `soak play` show the same thing.

use super::{RerunTargets, DEFAULT_URL};
use crate::grains::Grains;
use anyhow::{anyhow, Context, Result};
use rerun::blueprint::components::PlayState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial3DView, Tabs, TimePanel, TimeSeriesView, Vertical,
};
use rerun::sink::{FileSink, GrpcSink};
use rerun::{RecordingStream, RecordingStreamBuilder};
use soak_core::geometry::colliders::Collider;
use soak_core::{real_to_f64, Simulation};
use soak_msgs::diagnostic_msgs::DiagnosticArray;
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::CloudReader;
use std::path::Path;

/// Largest cloud the view reads (a corrupt recording must not allocate without bound).
const MAX_POINTS: usize = 50_000_000;

pub struct RerunView {
    stream: RecordingStream,
    /// Entity path of each material, by material index.
    material_paths: Vec<String>,
    /// The float field the particles are coloured by, if asked (`--colour-by`).
    colour_by: Option<String>,
    /// Grains per granular particle (`--grains`), 0: none.
    grains: u32,
}

impl RerunView {
    /// Opens the stream; `material_names` in the scene's material order (the
    /// cloud's `material` field indexes it).
    /// `grains`: grains drawn per granular particle ([`crate::grains`]), 0: none.
    /// `surfaced`: the materials whose particles a surface wraps whole, hidden
    /// in the blueprint's surface tab (none when no surface is made).
    pub fn open(
        targets: &RerunTargets,
        grains: u32,
        recording_name: &str,
        material_names: &[String],
        surfaced: &[String],
    ) -> Result<Self> {
        let builder = RecordingStreamBuilder::new("soak").recording_name(recording_name);
        let stream = match (&targets.url, &targets.rrd) {
            (Some(url), Some(rrd)) => builder.set_sinks((grpc_sink(url)?, file_sink(rrd)?)),
            (Some(url), None) => builder.set_sinks((grpc_sink(url)?,)),
            (None, Some(rrd)) => builder.save(rrd),
            (None, None) => return Err(anyhow!("no Rerun target: give --rerun [URL] or --rrd FILE")),
        }
        .context("opening the Rerun stream")?;
        if let Some(url) = &targets.url {
            eprintln!("soak: streaming to Rerun at {url}");
        }
        if let Some(rrd) = &targets.rrd {
            eprintln!("soak: saving Rerun data to {}", rrd.display());
        }
        default_blueprint(surfaced)
            .send(&stream, BlueprintActivation { make_active: true, make_default: true })
            .context("sending the Rerun blueprint")?;
        // soak's y is up (gravity along −y): the viewer's camera and grid follow.
        stream.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP()).context("logging the axes")?;
        let material_paths = material_names.iter().map(|m| format!("world/particles/{}", entity_part(m))).collect();
        Ok(Self { stream, material_paths, colour_by: targets.colour_by.clone(), grains })
    }

    /// The colliders and the boundary particles, logged once as static data.
    pub fn log_scene(&self, sim: &Simulation) -> Result<()> {
        let grey = rerun::Color::from_rgb(150, 150, 150);
        for (k, collider) in sim.colliders.iter().enumerate() {
            let path = format!("world/colliders/{k}");
            match *collider {
                Collider::Container { min, max, .. } => {
                    let min = min.map(|v| real_to_f64(v) as f32);
                    let size = [0, 1, 2].map(|a| real_to_f64(max[a]) as f32 - min[a]);
                    self.stream
                        .log_static(path, &rerun::Boxes3D::from_mins_and_sizes([min], [size]).with_colors([grey]))?
                }
                Collider::Sphere { centre, radius_m } => self.stream.log_static(
                    path,
                    &rerun::Ellipsoids3D::from_centers_and_radii(
                        [centre.map(|v| real_to_f64(v) as f32)],
                        [real_to_f64(radius_m) as f32],
                    )
                    .with_colors([grey]),
                )?,
                Collider::Plane { point, normal } => self
                    .stream
                    .log_static(path, &rerun::LineStrips3D::new([plane_square(point, normal)]).with_colors([grey]))?,
                Collider::Funnel { outlet, outlet_radius_m, rim_radius_m, height_m, .. } => self.stream.log_static(
                    path,
                    &rerun::LineStrips3D::new(funnel_lines(outlet, outlet_radius_m, rim_radius_m, height_m))
                        .with_colors([grey]),
                )?,
            }
        }
        let walls = &sim.boundary;
        if !walls.is_empty() {
            let radius = 0.25 * real_to_f64(sim.settings.particle_spacing_m) as f32;
            let positions: Vec<[f32; 3]> =
                walls.x.iter().map(|x| [x.x, x.y, x.z].map(|v| real_to_f64(v) as f32)).collect();
            self.stream.log_static(
                "world/colliders/boundary_particles",
                &rerun::Points3D::new(positions)
                    .with_radii([radius])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(120, 120, 120, 60)]),
            )?;
        }
        Ok(())
    }

    /// One frame: the particles by material, the stats as scalars.
    pub fn log_frame(&self, particles: &PointCloud2, stats: &DiagnosticArray) -> Result<()> {
        let stamp = particles.header.stamp;
        self.stream.set_duration_secs("sim_time", stamp.sec as f64 + 1e-9 * stamp.nanosec as f64);
        if let Some(step) = crate::stats::value(stats, "step") {
            self.stream.set_time_sequence("step", step as i64);
        }
        let cloud = CloudReader::new(particles, MAX_POINTS).context("reading the particle cloud")?;
        let (x, y, z) = (cloud.required_f32("x")?, cloud.required_f32("y")?, cloud.required_f32("z")?);
        let colours = match self.coloured_by(&cloud)? {
            Some(colours) => colours,
            None => cloud.u32_column("colors")?.unwrap_or_else(|| vec![0x4080ffff; x.len()]),
        };
        let radii = cloud.f32_column("radii")?.unwrap_or_else(|| vec![0.01; x.len()]);
        let material = cloud.u16_column("material")?.unwrap_or_else(|| vec![0; x.len()]);
        let mut by_material: Vec<Points> = vec![Points::default(); self.material_paths.len().max(1)];
        for i in 0..x.len() {
            let m = (material[i] as usize).min(by_material.len() - 1);
            by_material[m].push([x[i], y[i], z[i]], colours[i], radii[i]);
        }
        for (path, points) in self.material_paths.iter().zip(by_material) {
            self.stream.log(path.as_str(), &points.into_archetype())?;
        }
        if self.grains > 0 {
            self.log_grains(particles)?;
        }
        for status in &stats.status {
            for kv in &status.values {
                if let Ok(v) = kv.value.parse::<f64>() {
                    self.stream.log(stats_path(&kv.key), &rerun::Scalars::single(v))?;
                }
            }
        }
        Ok(())
    }

    /// The grains of every granular particle, by material (`world/grains/<material>`).
    fn log_grains(&self, particles: &PointCloud2) -> Result<()> {
        let grains = Grains::of_cloud(particles, self.grains)?;
        let materials = self.material_paths.len().max(1);
        let mut by_material: Vec<Points> = vec![Points::default(); materials];
        for k in 0..grains.positions.len() {
            let m = (grains.material[k] as usize).min(materials - 1);
            by_material[m].push(grains.positions[k], grains.colours[k], grains.radii[k]);
        }
        for (path, points) in self.material_paths.iter().zip(by_material).filter(|(_, p)| !p.is_empty()) {
            self.stream.log(path.replacen("world/particles/", "world/grains/", 1), &points.into_archetype())?;
        }
        Ok(())
    }

    /// Colours from the `--colour-by` field, blue at its lowest finite value in
    /// the frame to red at its highest (grey where it is not finite); `None`
    /// when not asked for or when this cloud has no such field.
    fn coloured_by(&self, cloud: &CloudReader) -> Result<Option<Vec<u32>>> {
        let Some(name) = &self.colour_by else { return Ok(None) };
        let Some(values) = cloud.f32_column(name)? else { return Ok(None) };
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        Ok(Some(
            values.iter().map(|&v| if v.is_finite() { blue_to_red((v - lo) / span) } else { 0x808080ff }).collect(),
        ))
    }

    /// The control particles now acting (an empty set clears them), drawn `radius` large.
    pub fn log_control(&self, positions: &[[f32; 3]], radius: f32) -> Result<()> {
        let points = rerun::Points3D::new(positions.iter().copied())
            .with_radii([radius])
            .with_colors([rerun::Color::from_rgb(255, 60, 200)]);
        self.stream.log("world/control_particles", &points)?;
        Ok(())
    }

    /// A handle for the mesher's thread to log the surfaces with.
    pub fn surfaces(&self) -> RerunSurfaces {
        RerunSurfaces { stream: self.stream.clone() }
    }

    /// Sends everything still buffered (the file sink finishes its file on drop).
    pub fn finish(self) {
        if let Err(e) = self.stream.flush_blocking() {
            eprintln!("soak: the Rerun stream did not flush: {e}");
        }
    }
}

/// 0xRRGGBBAA along blue → white → red for s in [0, 1].
fn blue_to_red(s: f32) -> u32 {
    let s = s.clamp(0.0, 1.0);
    let (r, g, b) = if s < 0.5 { (2.0 * s, 2.0 * s, 1.0) } else { (1.0, 2.0 * (1.0 - s), 2.0 * (1.0 - s)) };
    let byte = |c: f32| (c * 255.0).round() as u32;
    byte(r) << 24 | byte(g) << 16 | byte(b) << 8 | 0xff
}

/// The positions of a simulation's control particles, as `log_control` takes them.
pub fn control_positions(sim: &Simulation) -> Vec<[f32; 3]> {
    sim.control.x.iter().map(|x| [x.x, x.y, x.z].map(|v| real_to_f64(v) as f32)).collect()
}

#[derive(Clone, Default)]
struct Points {
    positions: Vec<[f32; 3]>,
    colours: Vec<rerun::Color>,
    radii: Vec<f32>,
}

impl Points {
    fn push(&mut self, position: [f32; 3], rgba: u32, radius: f32) {
        self.positions.push(position);
        self.colours.push(rerun::Color::from_u32(rgba));
        self.radii.push(radius);
    }

    fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    fn into_archetype(self) -> rerun::Points3D {
        rerun::Points3D::new(self.positions).with_colors(self.colours).with_radii(self.radii)
    }
}

/// The surfaces' way into the stream, from the mesher's thread (Rerun's times
/// are per thread: each batch of meshes sets its frame's own).
pub struct RerunSurfaces {
    stream: RecordingStream,
}

impl RerunSurfaces {
    /// The meshes of the frame stamped `sim_time_s` (and `step`), each at
    /// `world/surface/<material>`; an empty one clears its entity.
    pub fn log(&self, meshes: &[soak_surface::SurfaceMesh], sim_time_s: f64, step: Option<i64>) -> Result<()> {
        self.stream.set_duration_secs("sim_time", sim_time_s);
        if let Some(step) = step {
            self.stream.set_time_sequence("step", step);
        }
        for mesh in meshes {
            let path = format!("world/surface/{}", entity_part(&mesh.material));
            if mesh.is_empty() {
                self.stream.log(path, &rerun::Clear::flat())?;
                continue;
            }
            let colours = mesh.colours.iter().map(|&[r, g, b, a]| rerun::Color::from_unmultiplied_rgba(r, g, b, a));
            let archetype = rerun::Mesh3D::new(mesh.vertices.iter().copied())
                .with_triangle_indices(mesh.triangles.iter().copied())
                .with_vertex_normals(mesh.normals.iter().copied())
                .with_vertex_colors(colours);
            self.stream.log(path, &archetype)?;
        }
        Ok(())
    }
}

fn grpc_sink(url: &str) -> Result<GrpcSink> {
    match url.parse::<rerun::external::re_uri::RedapUri>() {
        Ok(rerun::external::re_uri::RedapUri::Proxy(uri)) => Ok(GrpcSink::new(uri)),
        Ok(_) => Err(anyhow!("--rerun {url}: not a proxy URL (like {DEFAULT_URL})")),
        Err(e) => Err(anyhow!("--rerun {url}: {e} (expected a URL like {DEFAULT_URL})")),
    }
}

fn file_sink(path: &Path) -> Result<FileSink> {
    FileSink::new(path).with_context(|| format!("creating {}", path.display()))
}

/// A name as one entity-path part: Rerun separates parts with `/`.
fn entity_part(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect()
}

/// The first view of a soak stream: the 3D views of `world/` on the left (a
/// "surface" tab, where the particles of the `surfaced` materials are hidden
/// behind their meshes, and a "particles" tab without meshes), and the
/// statistics grouped in four time-series panels on the right.
fn default_blueprint(surfaced: &[String]) -> Blueprint {
    let series = |name: &str, contents: &[&str]| TimeSeriesView::new(name).with_contents(contents.iter().copied());
    let panels = Vertical::new([
        series(
            "counts",
            &[
                "/stats/particles/**",
                "/stats/boundary_particles",
                "/stats/control_particles",
                "/stats/neighbour_pairs",
                "/stats/rejected_inputs/**",
                "/stats/ros/**",
            ],
        )
        .into(),
        series(
            "energies and mass",
            &[
                "/stats/kinetic_energy_j",
                "/stats/potential_energy_j",
                "/stats/fluid_mass_kg",
                "/stats/absorbed_mass_kg",
            ],
        )
        .into(),
        series(
            "step and accuracy",
            &[
                "/stats/dt_s",
                "/stats/max_speed_m_s",
                "/stats/mean_density_error",
                "/stats/max_density_error",
                "/stats/solver/**",
            ],
        )
        .into(),
        series("stage times", &["/stats/stage_s/**"]).into(),
    ]);
    // The boundary particles stay in the recording but out of the first view: drawn,
    // they hide what is inside the container (its outline shows where the walls are).
    let view = |name: &str, hidden: Vec<String>| {
        let contents = ["+ /world/**".to_string(), "- /world/colliders/boundary_particles".to_string()];
        Spatial3DView::new(name).with_origin("/world").with_contents(
            contents.into_iter().chain(hidden.into_iter().map(|path| format!("- /{path}"))).collect::<Vec<_>>(),
        )
    };
    let world = if surfaced.is_empty() {
        view("world", Vec::new()).into()
    } else {
        let wrapped = surfaced.iter().map(|m| format!("world/particles/{}", entity_part(m))).collect();
        Tabs::new([view("surface", wrapped).into(), view("particles", vec!["world/surface/**".into()]).into()]).into()
    };
    // On the simulation's time, following the newest frame: a live viewer shows
    // the run as it goes, a file opens at its last frame.
    let time = TimePanel::new().with_timeline("sim_time").with_play_state(PlayState::Following);
    Blueprint::new(Horizontal::new([world, panels.into()]).with_column_shares([3.0, 2.0])).with_time_panel(time)
}

/// `stats/<name>`, a dotted name as a hierarchy (`stage_s.density` → `stats/stage_s/density`).
fn stats_path(key: &str) -> String {
    std::iter::once("stats".to_string()).chain(key.split('.').map(entity_part)).collect::<Vec<_>>().join("/")
}

/// A 2 m square in the plane, to draw it.
/// The outlet and rim circles of a funnel and eight lines between them.
fn funnel_lines(
    outlet: [soak_core::Real; 3],
    outlet_radius: soak_core::Real,
    rim_radius: soak_core::Real,
    height: soak_core::Real,
) -> Vec<Vec<[f32; 3]>> {
    let [cx, cy, cz] = outlet.map(|v| real_to_f64(v) as f32);
    let (r0, r1, h) = (real_to_f64(outlet_radius) as f32, real_to_f64(rim_radius) as f32, real_to_f64(height) as f32);
    let at = |r: f32, y: f32, angle: f32| [cx + r * angle.cos(), cy + y, cz + r * angle.sin()];
    let circle = |r: f32, y: f32| (0..=48).map(|k| at(r, y, k as f32 / 48.0 * std::f32::consts::TAU)).collect();
    let mut lines: Vec<Vec<[f32; 3]>> = vec![circle(r0, 0.0), circle(r1, h)];
    lines.extend((0..8).map(|k| {
        let angle = k as f32 / 8.0 * std::f32::consts::TAU;
        vec![at(r0, 0.0, angle), at(r1, h, angle)]
    }));
    lines
}

fn plane_square(point: [soak_core::Real; 3], normal: [soak_core::Real; 3]) -> Vec<[f32; 3]> {
    let p = nalgebra::Vector3::from(point.map(real_to_f64));
    let n = nalgebra::Vector3::from(normal.map(real_to_f64)).normalize();
    let helper = if n.x.abs() < 0.9 { nalgebra::Vector3::x() } else { nalgebra::Vector3::y() };
    let u = n.cross(&helper).normalize();
    let v = n.cross(&u);
    [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (1.0, 1.0)]
        .iter()
        .map(|(a, b)| {
            let q = p + u * *a + v * *b;
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_single_entity_parts() {
        assert_eq!(entity_part("water"), "water");
        assert_eq!(entity_part("stage_s.density"), "stage_s_density");
        assert_eq!(stats_path("stage_s.density"), "stats/stage_s/density");
        assert_eq!(entity_part("a/b c"), "a_b_c");
    }

    #[test]
    fn bad_urls_are_refused_with_the_expected_form() {
        let e = grpc_sink("http://nowhere").err().unwrap().to_string();
        assert!(e.contains(DEFAULT_URL), "{e}");
        assert!(grpc_sink(DEFAULT_URL).is_ok());
    }

    #[test]
    fn a_plane_is_drawn_in_the_plane() {
        let square = plane_square([0.0, 1.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(square.iter().all(|p| (p[1] - 1.0).abs() < 1e-6));
        assert_eq!(square.len(), 5);
    }
}
