//! From a checked scene to a running [`Simulation`].
//!
//! Choices the thesis leaves open, written down here:
//! - h = ε dx with ε = `smoothing_ratio` (Eq 3.19 with the nominal volume dx³).
//! - Particle mass m = ρ0 / Σ_lattice W(h): the mass for which the raw density
//!   (Eq 3.4) of a particle inside the sampling lattice is exactly ρ0, so a
//!   freshly sampled body starts at rest density instead of a few % off.
//! - Walls are one layer of boundary particles dx/2 outside the wall surface
//!   (see [`crate::geometry::boundary`]), and their box also becomes an analytic last guard.

use super::{InitialState, MaterialKind, Scene, SceneError, Shape, WallSpec};
use crate::behaviours::{BuildContext, SceneBody};
use crate::geometry::boundary::BoundaryParticles;
use crate::geometry::boundary::WallVolumes;
use crate::geometry::colliders::Collider;
use crate::geometry::lattice::{box_shell, fill_box, LatticeCalibration};
use crate::materials::{Material, MethodTable};
use crate::neighbours::{GridSearch, NeighbourLists, PointSet};
use crate::particles::{NewParticle, Particles, Phase};
use crate::registry::{self, MATERIAL_METHODS};
use crate::simulation::{Simulation, SolverSettings};
use crate::solvers::SolverBuild;
use crate::sources::emitters::{flow_template, Jet};
use crate::{Real, Vec3};

/// Scenes larger than this are refused rather than exhausting memory.
pub const MAX_PARTICLES: usize = 20_000_000;

/// Elastic bodies are numbered after this in `SolidFields::body`, apart from the
/// rigid bodies' indices (contacts tell bodies apart by it).
const ELASTIC_BODY_BASE: u32 = 1 << 30;

pub(super) fn check(scene: &Scene) -> Result<(), SceneError> {
    let dx = scene.spacing_m();
    if scene.materials.is_empty() {
        return Err(SceneError::at(&scene.source.file, &scene.source.text, 0, "the scene has no [materials]".into()));
    }
    for (name, m) in &scene.materials {
        check_methods(scene, name, m)?;
    }
    let mut estimate: Real = 0.0;
    for body in &scene.bodies {
        estimate += check_body(scene, body, dx)?;
    }
    estimate += check_walls(scene, dx)?;
    check_emitters(scene)?;
    check_control(scene)?;
    check_colliders(scene)?;
    if estimate > MAX_PARTICLES as Real {
        return Err(SceneError::at(
            &scene.source.file,
            &scene.source.text,
            0,
            format!(
                "the scene would create about {estimate:.0} particles at spacing {dx} m; the limit is {MAX_PARTICLES}: raise solver.particle_spacing_m"
            ),
        ));
    }
    Ok(())
}

/// One body against its material and its shape; the particles it will make, about.
fn check_body(scene: &Scene, body: &toml::Spanned<super::BodySpec>, dx: Real) -> Result<Real, SceneError> {
    let span = body.span();
    let b = &body.get_ref().base;
    check_material(scene, &b.material, span.clone())?;
    let kind = scene.materials[&b.material].kind();
    check_body_keys(scene, body)?;
    if b.initial_state == InitialState::Hydrostatic && !kind.phase().flows() {
        return Err(
            scene.error_at(span.clone(), "initial_state = \"hydrostatic\" applies to fluid and granular bodies".into())
        );
    }
    if b.initial_state == InitialState::Hydrostatic {
        let g = scene.solver.base.gravity_m_s2.0;
        if !matches!(b.shape, Shape::Box { .. }) || g[0] != 0.0 || g[2] != 0.0 || g[1] >= 0.0 {
            return Err(scene.error_at(
                span.clone(),
                "initial_state = \"hydrostatic\" needs a box body and gravity along -y".into(),
            ));
        }
    }
    let estimate = check_shape(scene, span.clone(), &b.shape, dx)?;
    let sheet = matches!(b.shape, Shape::Sheet { .. });
    if sheet != (kind == MaterialKind::Cloth) {
        return Err(scene.error_at(
            span.clone(),
            format!("cloth bodies are sheets and sheets are cloth; \"{}\" is {kind:?}", b.material),
        ));
    }
    Ok(estimate)
}

/// The methods' keys a body gives: each must belong to a method its material uses.
fn check_body_keys(scene: &Scene, body: &toml::Spanned<super::BodySpec>) -> Result<(), SceneError> {
    let name = &body.get_ref().base.material;
    let material = material(name, &scene.materials[name], 1.0);
    for table in &body.get_ref().tables {
        let readers: Vec<&dyn registry::RegisteredMethod> =
            table.read_by.iter().filter_map(|m| registry::material_method(m)).collect();
        if readers.iter().any(|m| registry::applies(*m, &material)) {
            continue;
        }
        // A method without a table is used by every material of its kinds.
        let methods: Vec<String> = readers
            .iter()
            .map(|m| match m.usage().has_table {
                true => m.name().to_string(),
                false => format!("{} (every {} material)", m.name(), kind_list(m.usage().kinds)),
            })
            .collect();
        let uses: Vec<&str> = material.methods.iter().map(|t| t.method).collect();
        return Err(scene.error_at(
            body.span(),
            format!(
                "{} on a body apply to materials that use {}; \"{name}\" is {} and uses {}",
                table.keys.join(", "),
                methods.join(" or "),
                material.kind.name(),
                if uses.is_empty() { "no method with a table".to_string() } else { uses.join(", ") }
            ),
        ));
    }
    Ok(())
}

/// A value's name in scene files (`temperature_k`).
fn serde_name<T: serde::Serialize>(value: &T) -> String {
    toml::Value::try_from(value).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

/// "rigid, elastic and cloth".
fn kind_list(kinds: &[MaterialKind]) -> String {
    let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// A body's shape against the spacing; the particles it will make, about.
fn check_shape(scene: &Scene, span: std::ops::Range<usize>, shape: &Shape, dx: Real) -> Result<Real, SceneError> {
    match shape {
        Shape::Box { min, max } => {
            check_box(scene, span.clone(), min.vec(), max.vec(), dx, "body box")?;
            Ok((max.vec() - min.vec()).product() / dx.powi(3))
        }
        Shape::Sphere { radius_m, .. } => {
            if radius_m.get() < 0.5 * dx {
                return Err(scene.error_at(
                    span,
                    format!("sphere radius {} m is below half the particle spacing ({} m)", radius_m.get(), 0.5 * dx),
                ));
            }
            Ok(4.19 * radius_m.get().powi(3) / dx.powi(3))
        }
        Shape::Bowl { radius_m, thickness_m, .. } => {
            if thickness_m.get() < dx || thickness_m.get() >= radius_m.get() {
                return Err(scene.error_at(
                    span,
                    format!(
                        "bowl wall thickness {} m must be at least one spacing ({dx} m) and below the radius {} m",
                        thickness_m.get(),
                        radius_m.get()
                    ),
                ));
            }
            Ok(2.1 * radius_m.get().powi(2) * thickness_m.get() / dx.powi(3))
        }
        Shape::Funnel { outlet_radius_m, rim_radius_m, height_m, thickness_m, .. } => {
            let (r0, r1, t) = (outlet_radius_m.get(), rim_radius_m.get(), thickness_m.get());
            if t < dx || t > 2.0 * r0.min(r1) {
                return Err(scene.error_at(
                    span,
                    format!(
                        "funnel wall thickness {t} m must be at least one spacing ({dx} m) and at most the smaller diameter ({} m)",
                        2.0 * r0.min(r1)
                    ),
                ));
            }
            let slant = (r1 - r0).hypot(height_m.get());
            Ok(std::f64::consts::PI as Real * (r0 + r1) * slant * t / dx.powi(3))
        }
        Shape::Sheet { edge_u, edge_v, .. } => {
            let (u, v) = (edge_u.vec(), edge_v.vec());
            if u.norm() < dx || v.norm() < dx || u.cross(&v).norm() < 0.5 * u.norm() * v.norm() {
                return Err(scene.error_at(
                    span,
                    format!("a sheet needs two edges at least one spacing ({dx} m) long and not near parallel"),
                ));
            }
            Ok(u.norm() * v.norm() / (dx * dx))
        }
    }
}

/// The wall containers; the boundary particles they will make, about.
fn check_walls(scene: &Scene, dx: Real) -> Result<Real, SceneError> {
    let mut estimate = 0.0;
    for wall in &scene.walls {
        let WallSpec::Container { min, max, .. } = wall.get_ref();
        check_box(scene, wall.span(), min.vec(), max.vec(), dx, "wall container")?;
        let s = max.vec() - min.vec();
        estimate += 2.0 * (s.x * s.y + s.y * s.z + s.x * s.z) / (dx * dx);
    }
    Ok(estimate)
}

fn check_emitters(scene: &Scene) -> Result<(), SceneError> {
    for emitter in &scene.emitters {
        let e = emitter.get_ref();
        check_material(scene, &e.material, emitter.span())?;
        if !scene.materials[&e.material].kind().phase().flows() {
            return Err(scene.error_at(
                emitter.span(),
                format!("emitters emit fluid or granular matter; \"{}\" is neither", e.material),
            ));
        }
        if e.jet.direction.vec().norm() == 0.0 {
            return Err(scene.error_at(emitter.span(), "jet direction is zero; give a non-zero vector".into()));
        }
    }
    Ok(())
}

/// Control animations, their weights and the keyframes of control particles.
fn check_control(scene: &Scene) -> Result<(), SceneError> {
    for animation in &scene.control_animations {
        if let Some(problem) = animation.get_ref().problem() {
            return Err(scene.error_at(animation.span(), problem));
        }
    }
    let weights = scene.control_animations.iter().map(|a| (a.span(), &a.get_ref().weight));
    let weights = weights.chain(scene.control_particles.iter().map(|c| (c.span(), &c.get_ref().weight)));
    for (span, weight) in weights {
        if let Some((lo, hi)) = weight.as_ref().map(|t| t.range()).filter(|&(lo, hi)| lo < 0.0 || hi > 1.0) {
            return Err(scene.error_at(span, format!("a control weight is in [0, 1]; the keys reach [{lo}, {hi}]")));
        }
    }
    for control in &scene.control_particles {
        let keys = &control.get_ref().keyframes;
        let increasing = keys.windows(2).all(|w| w[0].time_s.get() < w[1].time_s.get());
        if keys.is_empty() || !increasing {
            return Err(scene.error_at(
                control.span(),
                "a control particle needs at least one keyframe, with strictly increasing time_s".into(),
            ));
        }
    }
    Ok(())
}

fn check_colliders(scene: &Scene) -> Result<(), SceneError> {
    for collider in &scene.colliders {
        let finite = |v: &[Real]| v.iter().all(|c| c.is_finite());
        let bad = match collider.get_ref() {
            Collider::Container { min, max, .. } => {
                let ordered = finite(min) && finite(max) && (0..3).all(|a| min[a] < max[a]);
                (!ordered).then_some("container needs finite min and max with min below max on every axis")
            }
            Collider::Sphere { centre, radius_m } => {
                let valid = radius_m.is_finite() && *radius_m > 0.0 && finite(centre);
                (!valid).then_some("sphere needs a finite centre and a radius in (0, inf)")
            }
            Collider::Plane { point, normal } => {
                let valid = finite(point) && finite(normal) && Vec3::from(*normal).norm() > 0.0;
                (!valid).then_some("plane needs a finite point and a finite, non-zero normal")
            }
            Collider::Funnel { outlet, outlet_radius_m, rim_radius_m, height_m, thickness_m } => {
                let positive = [*outlet_radius_m, *rim_radius_m, *height_m, *thickness_m]
                    .iter()
                    .all(|v| v.is_finite() && *v > 0.0);
                (!(positive && finite(outlet))).then_some(
                    "funnel needs a finite outlet and outlet_radius_m, rim_radius_m, height_m, thickness_m in (0, inf)",
                )
            }
        };
        if let Some(message) = bad {
            return Err(scene.error_at(collider.span(), message.into()));
        }
    }
    Ok(())
}

/// The material's method tables against what each method says it applies to.
fn check_methods(scene: &Scene, name: &str, m: &super::MaterialSpec) -> Result<(), SceneError> {
    let kind = m.kind();
    let at_material = |message: String| {
        let at = scene.source.text.find(&format!("materials.{name}")).unwrap_or(0);
        SceneError::at(&scene.source.file, &scene.source.text, at, message)
    };
    let material = material(name, m, 1.0);
    for (method, track) in &m.base.weights {
        if !material.uses(method) {
            let used: Vec<&str> = material.methods.iter().map(|t| t.method).collect();
            return Err(at_material(format!(
                "weights.{method}: \"{name}\" does not use {method}; it uses: {}",
                used.join(", ")
            )));
        }
        let (lo, hi) = track.range();
        if lo < 0.0 || hi > 1.0 {
            return Err(at_material(format!("weights.{method}: weights are in [0, 1], the keys reach [{lo}, {hi}]")));
        }
        let evolves = |m: &&&dyn registry::RegisteredMethod| m.evolves().contains(&track.on);
        if track.on != crate::sources::timeline::Dimension::TimeS
            && !MATERIAL_METHODS.iter().filter(evolves).any(|m| registry::applies(*m, &material))
        {
            let methods: Vec<&str> = MATERIAL_METHODS.iter().filter(evolves).map(|m| m.name()).collect();
            return Err(at_material(format!(
                "weights.{method} is keyed on {}, which none of \"{name}\"'s methods evolves; give it a table of {}",
                serde_name(&track.on),
                methods.join(" or ")
            )));
        }
    }
    let live: Vec<String> = material.parameters().into_iter().map(|p| p.name).collect();
    for (property, track) in &m.base.properties {
        let full = format!("materials.{name}.{property}");
        if !live.contains(&full) || property.starts_with("weights.") {
            return Err(at_material(format!(
                "properties.{property} is not a live parameter of \"{name}\"; it has: {}",
                live.iter()
                    .filter(|p| !p.contains(".weights."))
                    .map(|p| &p[format!("materials.{name}.").len()..])
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        if track.on != crate::sources::timeline::Dimension::TimeS {
            return Err(at_material(format!(
                "properties.{property}: properties are keyed on the time line (on = \"time_s\")"
            )));
        }
        // Every key must be a value the parameter accepts.
        let mut probe = material.clone();
        for &(_, v) in &track.keys {
            probe.set_parameter(property, v).map_err(|e| at_material(e.to_string()))?;
        }
    }
    for method in MATERIAL_METHODS {
        let usage = method.usage();
        let table = format!("materials.{name}.{}", method.name());
        let error = |message: String| {
            let at = scene.source.text.find(&table).or_else(|| scene.source.text.find(&format!("materials.{name}")));
            SceneError::at(&scene.source.file, &scene.source.text, at.unwrap_or(0), message)
        };
        let given = m.has(method.name());
        if given && !usage.kinds.contains(&kind) {
            return Err(error(format!(
                "[{table}] applies to {} materials; \"{name}\" is {} {} material",
                kind_list(usage.kinds),
                if kind == MaterialKind::Elastic { "an" } else { "a" },
                kind.name()
            )));
        }
        if !given && usage.required_for.contains(&kind) {
            return Err(error(format!("\"{name}\" is {} and needs its [{table}] table", kind.name())));
        }
    }
    Ok(())
}

fn check_material(scene: &Scene, name: &str, span: std::ops::Range<usize>) -> Result<(), SceneError> {
    if scene.materials.contains_key(name) {
        return Ok(());
    }
    let known: Vec<&str> = scene.materials.keys().map(String::as_str).collect();
    Err(scene.error_at(span, format!("unknown material \"{name}\", the scene defines: {}", known.join(", "))))
}

fn check_box(
    scene: &Scene,
    span: std::ops::Range<usize>,
    min: Vec3,
    max: Vec3,
    dx: Real,
    what: &str,
) -> Result<(), SceneError> {
    for (a, axis) in ["x", "y", "z"].iter().enumerate() {
        if max[a] - min[a] < dx {
            return Err(scene.error_at(
                span,
                format!(
                    "{what} is {} m wide along {axis} (min {} m, max {} m); it must be at least one particle spacing ({dx} m) with min < max",
                    max[a] - min[a],
                    min[a],
                    max[a]
                ),
            ));
        }
    }
    Ok(())
}

impl Scene {
    /// Samples the scene into particles and builds its simulation.
    pub fn instantiate(&self) -> Result<Simulation, SceneError> {
        let dx = self.spacing_m();
        let h = self.smoothing_length_m();
        let names: Vec<&String> = self.materials.keys().collect();
        let mut materials: Vec<Material> = self.materials.iter().map(|(name, m)| material(name, m, h)).collect();
        let index_of = |name: &str| names.iter().position(|n| n.as_str() == name).unwrap_or(0) as u16;
        let lattice = self.lattice();
        let particle_volume = lattice.particle_volume_m3;
        for m in &mut materials {
            m.particle_mass_kg = m.rest_density_kg_m3 * particle_volume;
        }

        let (mut particles, body_of_particle) = self.sample_bodies(&materials, &index_of, particle_volume);
        set_hydrostatic_pressure(self, &mut particles, &materials, &index_of);

        let (boundary, colliders) = self.sample_walls(&lattice);
        let emitters = self.emitters(&materials, &index_of, particle_volume);

        let settings = SolverSettings {
            gravity_m_s2: self.solver.base.gravity_m_s2.vec(),
            cfl_factor: self.solver.base.cfl_factor.get(),
            max_dt_s: self.solver.base.max_dt_s.get(),
            min_dt_s: 1e-9,
            particle_spacing_m: dx,
            neighbour_skin_ratio: self.neighbour_skin_ratio(),
        };
        let control_paths = self
            .control_particles
            .iter()
            .map(|c| c.get_ref().clone())
            .chain(self.control_animations.iter().flat_map(|a| a.get_ref().paths()))
            .collect();
        calibrate_sheet_volumes(&mut particles, &lattice);
        let bodies: Vec<SceneBody> = self
            .bodies
            .iter()
            .map(|body| SceneBody {
                material: index_of(&body.get_ref().base.material),
                velocity: body.get_ref().base.velocity_m_s.vec(),
                tables: &body.get_ref().tables,
            })
            .collect();
        let mut behaviours = registry::build_methods(&mut BuildContext {
            materials: &materials,
            particles: &mut particles,
            spacing_m: dx,
            lattice_volume_m3: particle_volume,
            bodies: &bodies,
            body_of_particle: &body_of_particle,
            colliders: &colliders,
        });
        behaviours.retain(|b| !self.skipped_methods.contains(&b.name()));
        let solver = self.solver.base.pressure.0.build(&SolverBuild { lattice, tables: &self.solver.tables });
        Ok(Simulation::new(particles, boundary, materials, colliders, emitters, solver, behaviours, settings)
            .with_control_paths(control_paths))
    }
}

impl Scene {
    /// Every body's particles, fluid displaced by solids, with the index of
    /// the body each came from; solid particles get their body's number and
    /// their lattice volume.
    fn sample_bodies(
        &self,
        materials: &[Material],
        index_of: &dyn Fn(&str) -> u16,
        particle_volume: Real,
    ) -> (Particles, Vec<u32>) {
        let (dx, h) = (self.spacing_m(), self.smoothing_length_m());
        let mut particles = Particles::default();
        let mut sampled: Vec<(NewParticle, Option<u32>, u32)> = Vec::new();
        let (mut rigid_bodies, mut elastic_bodies) = (0u32, 0u32);
        for (scene_body, body) in self.bodies.iter().enumerate() {
            let b = &body.get_ref().base;
            let material = index_of(&b.material);
            let m = &materials[material as usize];
            let points = self.sample_body(b, m);
            // Solid bodies are numbered for contacts: rigid ones from 0, elastic and cloth ones apart.
            let solid_body = match m.phase {
                Phase::Rigid => Some(post_increment(&mut rigid_bodies)),
                Phase::Elastic | Phase::Cloth => Some(ELASTIC_BODY_BASE + post_increment(&mut elastic_bodies)),
                _ => None,
            };
            for x in points {
                let new = NewParticle {
                    x,
                    v: b.velocity_m_s.vec(),
                    mass: m.rest_density_kg_m3 * particle_volume,
                    h,
                    rest_density: m.rest_density_kg_m3,
                    material,
                    phase: m.phase,
                };
                sampled.push((new, solid_body, scene_body as u32));
            }
        }
        let mut body_of_particle = Vec::with_capacity(sampled.len());
        for (new, solid_body, scene_body) in displace_fluid(sampled, dx) {
            particles.push(new);
            body_of_particle.push(scene_body);
            if let Some(solid_body) = solid_body {
                // A filled body stands for its lattice volume: fluid beside it sees what it would see beside fluid.
                let solid = particles.solid_mut();
                *solid.body.last_mut().expect("just pushed") = solid_body;
                *solid.volume_m3.last_mut().expect("just pushed") = particle_volume;
            }
        }
        (particles, body_of_particle)
    }

    /// The containers' walls as boundary particles with their volumes, and
    /// every collider: each container's box (the analytic last guard), then the scene's.
    fn sample_walls(&self, lattice: &LatticeCalibration) -> (BoundaryParticles, Vec<Collider>) {
        let (dx, h) = (self.spacing_m(), self.smoothing_length_m());
        let mut boundary = BoundaryParticles::default();
        let mut colliders: Vec<Collider> = Vec::new();
        for wall in &self.walls {
            let WallSpec::Container { min, max, open_top, friction, floor_friction } = wall.get_ref();
            let floor = floor_friction.unwrap_or(*friction).get();
            // The floor layer lies below the box's min y.
            let friction_at = |x: &Vec3| if x.y < min.0[1] { floor } else { friction.get() };
            boundary.extend_static(&box_shell(min.vec(), max.vec(), dx, *open_top), h, friction_at);
            colliders.push(Collider::Container { min: min.0, max: max.0, open_top: *open_top });
        }
        boundary.compute_volumes(lattice, self.solver.base.pressure.0.wall_volumes());
        colliders.extend(self.colliders.iter().map(|c| c.get_ref().clone()));
        (boundary, colliders)
    }

    /// The jets, each emitting particles of its material at the lattice mass.
    fn emitters(&self, materials: &[Material], index_of: &dyn Fn(&str) -> u16, particle_volume: Real) -> Vec<Jet> {
        let (dx, h) = (self.spacing_m(), self.smoothing_length_m());
        self.emitters
            .iter()
            .map(|e| {
                let e = e.get_ref();
                let m = index_of(&e.material);
                let material = &materials[m as usize];
                let mass = material.rest_density_kg_m3 * particle_volume;
                let template = flow_template(mass, h, material.rest_density_kg_m3, m, material.phase);
                Jet::new(e.jet.clone(), dx, template)
            })
            .collect()
    }

    /// The points a body's shape fills at the scene's spacing.
    fn sample_body(&self, b: &super::BodyBase, m: &Material) -> Vec<Vec3> {
        let dx = self.spacing_m();
        match &b.shape {
            // An incompressible solver holds a resting column at rest density.
            Shape::Box { min, max }
                if b.initial_state == InitialState::Hydrostatic && self.solver.base.pressure.0.compressible() =>
            {
                let g = -self.solver.base.gravity_m_s2.0[1];
                hydrostatic_column(fill_box(min.vec(), max.vec(), dx), min.0[1], max.0[1], m, g)
            }
            Shape::Box { min, max } => fill_box(min.vec(), max.vec(), dx),
            Shape::Sheet { corner, edge_u, edge_v } => sample_sheet(corner.vec(), edge_u.vec(), edge_v.vec(), dx),
            solid @ (Shape::Sphere { .. } | Shape::Bowl { .. } | Shape::Funnel { .. }) => {
                let (min, max) = solid.bounding_box();
                fill_box(min, max, dx).into_iter().filter(|x| solid.contains(x)).collect()
            }
        }
    }
}

/// `n`, then adds one to it.
fn post_increment(n: &mut u32) -> u32 {
    *n += 1;
    *n - 1
}

/// A scene material resolved: its constants and every method table it uses,
/// the scene's and those its kind implies, in registry order.
fn material(name: &str, m: &super::MaterialSpec, h: Real) -> Material {
    let kind = m.kind();
    let methods: Vec<MethodTable> = MATERIAL_METHODS
        .iter()
        .filter_map(|method| {
            let given = m.methods.iter().find(|t| t.method == method.name()).cloned();
            let implied = || method.usage().implied_for.contains(&kind).then(|| method.implied_table()).flatten();
            given.or_else(implied)
        })
        .collect();
    // Weights by method in registry order (names checked against the methods used).
    let weights = MATERIAL_METHODS
        .iter()
        .filter_map(|method| m.base.weights.get(method.name()).map(|t| (method.name(), t.clone())))
        .collect();
    Material {
        name: name.to_string(),
        kind,
        phase: kind.phase(),
        rest_density_kg_m3: m.base.rest_density_kg_m3.get(),
        speed_of_sound_m_s: m.base.speed_of_sound_m_s.get(),
        particle_mass_kg: 0.0,
        smoothing_length_m: h,
        colour_rgb: m.base.colour_rgb.unwrap_or(kind.default_colour()),
        methods,
        weights,
        properties: m.base.properties.iter().map(|(k, t)| (k.clone(), t.clone())).collect(),
        timeline_time_s: 0.0,
    }
}

/// A parallelogram sheet sampled at spacing `dx` (one layer).
fn sample_sheet(corner: Vec3, u: Vec3, v: Vec3, dx: Real) -> Vec<Vec3> {
    let (nu, nv) = ((u.norm() / dx).round().max(1.0) as usize, (v.norm() / dx).round().max(1.0) as usize);
    (0..=nu)
        .flat_map(|a| (0..=nv).map(move |b| corner + u * (a as Real / nu as Real) + v * (b as Real / nv as Real)))
        .collect()
}

/// A one-layer sheet is a boundary to the fluid like a wall: its particles get
/// the wall volumes (planar calibration, [`BoundaryParticles::compute_volumes`]).
fn calibrate_sheet_volumes(particles: &mut Particles, lattice: &LatticeCalibration) {
    let sheet: Vec<usize> = (0..particles.len()).filter(|&i| particles.phase[i] == Phase::Cloth).collect();
    if sheet.is_empty() {
        return;
    }
    let mut layer = BoundaryParticles::default();
    for &i in &sheet {
        layer.extend_static(&[particles.x[i]], particles.h[i], |_| 0.0);
    }
    layer.compute_volumes(lattice, WallVolumes::KernelSum);
    let solid = particles.solid_mut();
    for (k, &i) in sheet.iter().enumerate() {
        solid.volume_m3[i] = layer.volume_m3[k];
    }
}

/// Solid bodies displace fluid: fluid particles closer than 0.9 dx to a solid
/// particle are not created (a box placed in a tank pushes the water aside
/// instead of overlapping it).
fn displace_fluid<T>(sampled: Vec<(NewParticle, Option<u32>, T)>, dx: Real) -> Vec<(NewParticle, Option<u32>, T)> {
    let solid: Vec<Vec3> = sampled.iter().filter(|(_, body, _)| body.is_some()).map(|(p, _, _)| p.x).collect();
    if solid.is_empty() {
        return sampled;
    }
    let fluid: Vec<Vec3> = sampled.iter().filter(|(_, body, _)| body.is_none()).map(|(p, _, _)| p.x).collect();
    let reach = 0.9 * dx;
    let (solid_h, fluid_h) = (vec![reach; solid.len()], vec![reach; fluid.len()]);
    let solid_set = PointSet { x: &solid, h: &solid_h };
    let mut grid = GridSearch::default();
    grid.build(solid_set, reach);
    let mut near = NeighbourLists::default();
    grid.query(PointSet { x: &fluid, h: &fluid_h }, solid_set, false, 0.0, &mut near);
    let mut fluid_index = 0;
    sampled
        .into_iter()
        .filter(|(_, body, _)| {
            body.is_some() || {
                fluid_index += 1;
                near.of(fluid_index - 1).is_empty()
            }
        })
        .collect()
}

/// Compresses a column sampled at rest density so that every layer has the
/// density Tait's equation (Eq 3.6) gives under its hydrostatic pressure
/// ρ0 g (H − y): in a column only the vertical spacing can change, so the new
/// height is y' = bottom + ∫ ρ0/ρ(H − s) ds over the nominal height.
fn hydrostatic_column(points: Vec<Vec3>, bottom: Real, top: Real, m: &Material, g: Real) -> Vec<Vec3> {
    let (rho0, b) = (m.rest_density_kg_m3, m.tait_stiffness_pa());
    let density_ratio =
        |depth: Real| (1.0 + rho0 * g * depth.max(0.0) / b).powf(1.0 / crate::materials::TAIT_GAMMA as Real);
    let compressed = |y: Real| {
        let steps = 200;
        let ds = (y - bottom) / steps as Real;
        (0..steps).map(|k| ds / density_ratio(top - (bottom + (k as Real + 0.5) * ds))).sum::<Real>() + bottom
    };
    points.into_iter().map(|x| Vec3::new(x.x, compressed(x.y), x.z)).collect()
}

/// Fluid boxes that start `hydrostatic` start with the pressure ρ0 g (H − y)
/// as well: an implicit solver takes it as its first warm start (from zero, the
/// first solve only stops the bottom layer and the column rings for seconds).
fn set_hydrostatic_pressure(scene: &Scene, p: &mut Particles, materials: &[Material], index_of: &dyn Fn(&str) -> u16) {
    let g = -scene.solver.base.gravity_m_s2.0[1];
    for body in &scene.bodies {
        let b = &body.get_ref().base;
        let Shape::Box { min, max } = &b.shape else { continue };
        if b.initial_state != InitialState::Hydrostatic {
            continue;
        }
        let (material, shape) = (index_of(&b.material), &b.shape);
        let rho0 = materials[material as usize].rest_density_kg_m3;
        for i in (0..p.len()).filter(|&i| p.material[i] == material && shape.contains(&p.x[i])) {
            p.pressure[i] = rho0 * g * (max.0[1] - p.x[i].y).max(0.0);
        }
        let _ = min;
    }
}
