//! The simulation and its step. [`Simulation::step`] reads like the stage list
//! of DESIGN.md; each stage is a short method below it.

use crate::behaviours::porous_lenaerts2009::PorousFields;
use crate::decomposition::{Decomposition, Reduce};
use crate::diagnostics::{StepDiagnostics, StepError};
use crate::geometry::boundary::BoundaryParticles;
use crate::geometry::colliders::Collider;
use crate::geometry::domain::Domain;
use crate::materials::Material;
use crate::neighbours::{zorder_permutation, GridSearch, NeighbourLists, PairLists, PointSet};
use crate::particles::{Particles, PermuteScratch, Phase};
use crate::pipeline::{Behaviour, Stage, StageClock, StepContext};
use crate::solvers::PressureSolver;
use crate::sources::control::{ControlParticles, ControlPath};
use crate::sources::emitters::Jet;
use crate::timestep::FlowLimits;
use crate::{Real, Vec3};
use rayon::prelude::*;

mod decomposed;
mod finite;
mod keyframes;
mod parameters;
mod surface;

/// Global solver settings (scene `[solver]`).
#[derive(Clone, Debug)]
pub struct SolverSettings {
    pub gravity_m_s2: Vec3,
    /// λ of Eq 3.15, in (0, 1].
    pub cfl_factor: Real,
    pub max_dt_s: Real,
    /// A step below this is reported as a collapse instead of crawling on.
    pub min_dt_s: Real,
    pub particle_spacing_m: Real,
    /// Verlet skin of the neighbour lists as a fraction of the largest h.
    pub neighbour_skin_ratio: Real,
}

/// Neighbour lists and what is needed to know when they are stale.
#[derive(Default)]
struct Neighbours {
    search: GridSearch,
    /// Grid of the (static) boundary particles, built once with this cell size.
    wall_grid: GridSearch,
    wall_grid_cell: Real,
    /// Verlet candidates, rebuilt when particles moved more than half the skin.
    fluid: NeighbourLists,
    walls: NeighbourLists,
    /// This step's exact pairs.
    fluid_pairs: PairLists,
    wall_pairs: PairLists,
    x_at_build: Vec<Vec3>,
    /// The last build had no skin: it wrote this step's exact pairs straight
    /// away and kept no candidate lists (the next step builds again).
    exact_at_build: bool,
    /// `Particles::version()` the lists were built or last followed for.
    particles_version: u64,
    valid: bool,
    scratch: PermuteScratch,
    rebuilds: u64,
}

impl Neighbours {
    /// Keeps the candidate lists of the particles a removal kept (`kept`, old
    /// indices in order) instead of searching again.
    fn follow_removal(&mut self, kept: &[u32]) {
        if self.exact_at_build {
            // No candidates to follow: a build without skin is redone every step anyway.
            self.valid = false;
        }
        if !self.valid {
            return;
        }
        self.fluid.retain(kept, true);
        self.walls.retain(kept, false);
        self.x_at_build = kept.iter().map(|&k| self.x_at_build[k as usize]).collect();
    }
}

/// A running simulation: particles, walls, materials and the step pipeline.
pub struct Simulation {
    pub particles: Particles,
    pub boundary: BoundaryParticles,
    pub materials: Vec<Material>,
    pub colliders: Vec<Collider>,
    pub settings: SolverSettings,
    emitters: Vec<Jet>,
    /// Control particles of this step, from the scene's paths and from outside.
    pub control: ControlParticles,
    control_paths: Vec<ControlPath>,
    external_control: ControlParticles,
    solver: Box<dyn PressureSolver>,
    /// The methods some material uses, in registry order.
    behaviours: Vec<Box<dyn Behaviour>>,
    neighbours: Neighbours,
    /// This step's Δt once chosen (before the pressure solve of an implicit solver).
    step_dt_s: Option<Real>,
    time_s: Real,
    step: u64,
    diagnostics: StepDiagnostics,
    /// Where the scene starts, with a margin (fixed at construction).
    domain: Domain,
    /// The keyframed properties' last applied values, per material and track.
    applied_properties: Vec<Vec<Real>>,
    /// One weight column's values while they are computed (reused every step).
    weight_scratch: Vec<Real>,
    /// This rank's share, when the simulation is split over ranks ([`Simulation::decompose`]).
    decomposition: Option<Decomposition>,
}

impl Simulation {
    /// A simulation of `particles` with the `behaviours` built for `materials`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        boundary: BoundaryParticles,
        materials: Vec<Material>,
        colliders: Vec<Collider>,
        emitters: Vec<Jet>,
        solver: Box<dyn PressureSolver>,
        behaviours: Vec<Box<dyn Behaviour>>,
        settings: SolverSettings,
    ) -> Self {
        let mut sim = Self {
            particles,
            boundary,
            materials,
            colliders,
            settings,
            emitters,
            control: ControlParticles::default(),
            control_paths: Vec::new(),
            external_control: ControlParticles::default(),
            solver,
            behaviours,
            neighbours: Neighbours::default(),
            step_dt_s: None,
            time_s: 0.0,
            step: 0,
            diagnostics: StepDiagnostics::default(),
            domain: Domain::around([]),
            applied_properties: Vec::new(),
            weight_scratch: Vec::new(),
            decomposition: None,
        };
        sim.start_keyframes();
        sim.domain = Domain::around(sim.scene_points());
        sim.update_diagnostics([0.0; Stage::COUNT], 0);
        sim
    }

    /// Adds the scene's keyframed control particles.
    pub fn with_control_paths(mut self, paths: Vec<ControlPath>) -> Self {
        self.control_paths = paths;
        self.domain = Domain::around(self.scene_points());
        self
    }

    /// Where the scene starts: particles, boundary particles, jet nozzles, control keyframes.
    fn scene_points(&self) -> impl Iterator<Item = Vec3> + '_ {
        let keyframes = self.control_paths.iter().flat_map(|p| p.keyframes.iter().map(|k| k.position.vec()));
        self.particles
            .x
            .iter()
            .chain(&self.boundary.x)
            .copied()
            .chain(self.emitters.iter().map(Jet::origin))
            .chain(keyframes)
    }

    /// The box the scene starts in, grown by its size on every side ([`Domain`]).
    pub fn domain(&self) -> Domain {
        self.domain
    }

    /// The behaviour of type `B`, if the scene uses its method.
    pub fn behaviour<B: Behaviour + 'static>(&self) -> Option<&B> {
        self.behaviours.iter().find_map(|b| (**b).as_any().downcast_ref::<B>())
    }

    /// The per-particle fields the scene's methods publish (a temperature), in registry order.
    pub fn published_fields(&self) -> Vec<(&'static str, &[Real])> {
        self.behaviours.iter().flat_map(|b| b.published(&self.particles)).collect()
    }

    /// Every behaviour takes the materials' changed parameters (keeping its state).
    pub(crate) fn update_parameters(&mut self) {
        for b in &mut self.behaviours {
            b.update_parameters(&self.materials);
        }
    }

    /// Replaces the control particles that come from outside (applied from the next step on).
    pub fn set_external_control(&mut self, control: ControlParticles) {
        self.external_control = control;
    }

    /// The guard that names a non-finite value where this step stands.
    fn finite_guard(&self) -> finite::FiniteGuard<'_> {
        finite::FiniteGuard { ids: &self.particles.id, step: self.step, time_s: self.time_s }
    }

    /// Advances the simulation by one adaptive time step.
    pub fn step(&mut self) -> Result<&StepDiagnostics, StepError> {
        let mut clock = StageClock::start();
        self.step_dt_s = None;
        // A velocity set from outside between steps: named here, before a solve spreads it.
        self.finite_guard().check(&self.particles.v, "velocity", Stage::Timeline)?;
        self.evaluate_timeline();
        clock.lap(Stage::Timeline);
        self.find_neighbours()?;
        clock.lap(Stage::Neighbours);
        self.density_pass()?;
        clock.lap(Stage::Density);
        self.pair_force_pass()?;
        clock.lap(Stage::PairForces);
        self.run_behaviours(Stage::Stress);
        clock.lap(Stage::Stress);
        self.pressure_solve()?;
        clock.lap(Stage::PressureSolve);
        self.run_behaviours(Stage::Clusters);
        clock.lap(Stage::Clusters);
        self.run_behaviours(Stage::MassExchange);
        clock.lap(Stage::MassExchange);
        // Books the integration and the particle changes of mass exchange apart.
        let corrections = self.integrate(&mut clock)?;
        self.update_diagnostics(clock.seconds, corrections);
        Ok(&self.diagnostics)
    }

    /// Stage 1: control particles, emitters, then keyframed properties and behaviour weights.
    fn evaluate_timeline(&mut self) {
        self.control.clear();
        for path in &self.control_paths {
            let (x, v) = path.at(self.time_s);
            let weight = path.weight.as_ref().map_or(1.0, |w| w.at(self.time_s));
            self.control.push_weighted(
                x,
                v,
                path.strength_m_s2.map(|s| s.get()),
                path.radius_m.map(|r| r.get()),
                weight,
            );
        }
        self.control.extend_from(&self.external_control);
        let before = self.particles.version();
        for jet in &mut self.emitters {
            jet.emit(self.time_s, &mut self.particles);
        }
        if self.particles.version() != before {
            self.neighbours.valid = false;
        }
        self.evaluate_keyframes();
    }

    /// Stage 2: rebuilds the candidate lists (and reorders the particles in
    /// Z-order) only when some particle moved more than half the skin since the
    /// last build, so they always hold every pair within max(hi, hj); then keeps
    /// this step's exact pairs.
    fn find_neighbours(&mut self) -> Result<(), StepError> {
        self.rebuild_candidates_if_stale()?;
        if self.neighbours.exact_at_build && self.diagnostics.neighbours_rebuilt {
            return Ok(());
        }
        let nb = &mut self.neighbours;
        let fluid = PointSet { x: &self.particles.x, h: &self.particles.h };
        let walls = PointSet { x: &self.boundary.x, h: &self.boundary.h };
        nb.fluid_pairs.refresh(&nb.fluid, fluid, fluid);
        nb.wall_pairs.refresh(&nb.walls, fluid, walls);
        Ok(())
    }

    fn rebuild_candidates_if_stale(&mut self) -> Result<(), StepError> {
        let particle_h = self.particles.max_h();
        let local_max_h = particle_h.max(self.boundary.h.iter().copied().fold(0.0, Real::max));
        let max_h = self.reduced(local_max_h, Reduce::Max);
        let skin = self.settings.neighbour_skin_ratio * max_h;
        // Lists made stale by new particles on any rank rebuild on every rank.
        // Without a skin every step builds again (nothing moved less than 0).
        let moved2 = if self.neighbours.valid && skin > 0.0 {
            let owned = self.decomposition.as_ref().map(Decomposition::owned);
            self.particles
                .x
                .par_iter()
                .zip(self.neighbours.x_at_build.par_iter())
                .enumerate()
                .filter(|(i, _)| owned.is_none_or(|o| o[*i]))
                .map(|(_, (x, x0))| (x - x0).norm_squared())
                .reduce(|| 0.0, Real::max)
        } else {
            Real::INFINITY
        };
        if self.reduced(moved2, Reduce::Max) < 0.25 * skin * skin {
            self.diagnostics.neighbours_rebuilt = false;
            if let Some(d) = &mut self.decomposition {
                let rank = d.rank();
                d.refresh_if_deferred(&mut self.particles).map_err(|e| decomposed::damaged(rank, self.step, e))?;
            }
            return Ok(());
        }
        let particle_max_h = self.reduced(particle_h, Reduce::Max);
        let nb = &mut self.neighbours;
        if let Some(d) = &mut self.decomposition {
            let halo = Decomposition::halo_m(max_h, skin);
            let rank = d.rank();
            d.redistribute(&mut self.particles, halo, &mut nb.scratch)
                .map_err(|e| decomposed::damaged(rank, self.step, e))?;
        }
        let order = zorder_permutation(&self.particles.x, &self.particles.id, max_h + skin);
        self.particles.permute(&order, &mut nb.scratch);
        if let Some(d) = &mut self.decomposition {
            d.reindex(&self.particles);
        }
        let fluid = PointSet { x: &self.particles.x, h: &self.particles.h };
        let walls = PointSet { x: &self.boundary.x, h: &self.boundary.h };
        // Cells as large on every rank as on one: a cell's size orders the candidates.
        nb.search.build(fluid, (particle_max_h + skin).max(Real::MIN_POSITIVE));
        if nb.wall_grid_cell < max_h + skin {
            nb.wall_grid_cell = max_h + skin;
            nb.wall_grid.build(walls, nb.wall_grid_cell);
        }
        // Without a skin the candidates are this step's pairs: no lists to keep and test again.
        nb.exact_at_build = skin == 0.0;
        if nb.exact_at_build {
            nb.search.query_pairs(fluid, fluid, true, &mut nb.fluid_pairs);
            nb.wall_grid.query_pairs(fluid, walls, false, &mut nb.wall_pairs);
            nb.fluid.clear();
            nb.walls.clear();
        } else {
            nb.search.query(fluid, fluid, true, skin, &mut nb.fluid);
            nb.wall_grid.query(fluid, walls, false, skin, &mut nb.walls);
            nb.x_at_build.clone_from(&self.particles.x);
        }
        nb.particles_version = self.particles.version();
        nb.valid = true;
        nb.rebuilds += 1;
        self.diagnostics.neighbours_rebuilt = true;
        Ok(())
    }

    /// What a stage works on, and the models that work on it (borrowed apart).
    pub(crate) fn split(&mut self) -> (StepContext<'_>, &mut dyn PressureSolver, &mut [Box<dyn Behaviour>]) {
        let ctx = StepContext {
            particles: &mut self.particles,
            neighbours: &self.neighbours.fluid_pairs,
            boundary: &self.boundary,
            boundary_neighbours: &self.neighbours.wall_pairs,
            materials: &self.materials,
            control: &self.control,
            time_s: self.time_s,
            step: self.step,
            gravity_m_s2: self.settings.gravity_m_s2,
            colliders: &self.colliders,
            dt_s: self.step_dt_s,
            particles_version_at_lists: self.neighbours.particles_version,
            decomposition: self.decomposition.as_mut(),
        };
        (ctx, self.solver.as_mut(), &mut self.behaviours)
    }

    /// Stage 3: densities and pressures.
    fn density_pass(&mut self) -> Result<(), StepError> {
        let (mut ctx, solver, behaviours) = self.split();
        solver.density(&mut ctx);
        for b in behaviours.iter_mut().filter(|b| b.stages().contains(&Stage::Density)) {
            b.run(Stage::Density, &mut ctx);
        }
        self.finite_guard().check(&self.particles.density, "density", Stage::Density)?;
        self.finite_guard().check(&self.particles.pressure, "pressure", Stage::Density)
    }

    /// Stage 4: accelerations start from gravity, then pressure and every pair behaviour add to them.
    fn pair_force_pass(&mut self) -> Result<(), StepError> {
        let g = self.settings.gravity_m_s2;
        self.particles.a.par_iter_mut().for_each(|a| *a = g);
        let (mut ctx, solver, behaviours) = self.split();
        solver.pressure_accelerations(&mut ctx);
        for b in behaviours.iter_mut().filter(|b| b.stages().contains(&Stage::PairForces)) {
            b.run(Stage::PairForces, &mut ctx);
        }
        self.finite_guard().check(&self.particles.a, "acceleration", Stage::PairForces)
    }

    /// Stage 6, implicit solvers only: Δt is chosen from the step's other
    /// forces and the solver adds the pressure that keeps the fluid at rest density.
    fn pressure_solve(&mut self) -> Result<(), StepError> {
        if !self.solver.is_implicit() {
            return Ok(());
        }
        let dt = self.checked_dt()?;
        self.step_dt_s = Some(dt);
        let (mut ctx, solver, _) = self.split();
        solver.solve(&mut ctx, dt);
        self.finite_guard().check(&self.particles.a, "acceleration", Stage::PressureSolve)
    }

    /// Δt of Eq 3.15 (or the solver's own bound), refused when it collapsed.
    fn checked_dt(&mut self) -> Result<Real, StepError> {
        let dt = self.next_dt_s();
        // NaN compares false, so a NaN step is refused here too.
        if dt.is_nan() || dt < self.settings.min_dt_s {
            return Err(StepError::TimeStepCollapsed { dt_s: dt, step: self.step, time_s: self.time_s });
        }
        Ok(dt)
    }

    /// Stages 5, 7, 8: behaviours only (the pressure solver joins none of them).
    fn run_behaviours(&mut self, stage: Stage) {
        let (mut ctx, _, behaviours) = self.split();
        for b in behaviours.iter_mut().filter(|b| b.stages().contains(&stage)) {
            b.run(stage, &mut ctx);
        }
    }

    /// Stage 9: choose Δt (Eq 3.15) unless the pressure solve did, symplectic
    /// Euler, analytic colliders.
    fn integrate(&mut self, clock: &mut StageClock) -> Result<usize, StepError> {
        let dt = match self.step_dt_s {
            Some(dt) => dt,
            None => self.checked_dt()?,
        };
        self.step_dt_s = Some(dt);
        let colliders = &self.colliders;
        let owned = self.decomposition.as_ref().map(Decomposition::owned);
        let p = &mut self.particles;
        // One pass: integrate, collide, and find the first non-finite particle
        // (of this rank's own: a ghost is its owner's to judge).
        let (corrections, first_bad) =
            p.x.par_iter_mut()
                .zip(p.v.par_iter_mut())
                .zip(p.a.par_iter())
                .zip(p.phase.par_iter())
                .enumerate()
                .map(|(i, (((x, v), a), phase))| {
                    *v += a * dt;
                    *x += *v * dt;
                    // Rigid particles are placed by their body, which handles its contacts.
                    let collides = *phase != Phase::Rigid;
                    let hits = if collides { colliders.iter().filter(|c| c.enforce(x, v)).count() } else { 0 };
                    let finite = x.iter().chain(v.iter()).all(|c| c.is_finite()) || owned.is_some_and(|o| !o[i]);
                    (hits, if finite { usize::MAX } else { i })
                })
                .reduce(|| (0, usize::MAX), |p, q| (p.0 + q.0, p.1.min(q.1)));
        // By id: the models below may remove particles.
        let bad = (first_bad != usize::MAX).then(|| {
            let field = if p.v[first_bad].iter().all(|c| c.is_finite()) { "position" } else { "velocity" };
            (p.id[first_bad], field)
        });
        let version = self.particles.version();
        {
            let (mut ctx, _, behaviours) = self.split();
            for b in behaviours.iter_mut() {
                b.after_integrate(dt, &mut ctx);
            }
        }
        // Every ghost as its owner integrated it, for the models that change
        // particles below (they keep their ghosts up to date themselves);
        // without them, when the next step needs it.
        let exchanges_mass = self.behaviours.iter().any(|b| b.stages().contains(&Stage::MassExchange));
        if let Some(d) = &mut self.decomposition {
            let rank = d.rank();
            match exchanges_mass {
                true => d.refresh(&mut self.particles).map_err(|e| decomposed::damaged(rank, self.step, e))?,
                false => d.defer_refresh(),
            }
        }
        clock.lap(Stage::Integrate);
        {
            let (mut ctx, _, behaviours) = self.split();
            for b in behaviours.iter_mut() {
                b.change_particles(dt, &mut ctx);
            }
            clock.lap(Stage::MassExchange);
        }
        // Mass exchange may have removed or created particles: the lists follow
        // a removal alone, anything else rebuilds them.
        if self.particles.version() != version {
            match self.particles.kept_by_last_change() {
                Some(kept) if self.particles.version() == version + 1 => {
                    self.neighbours.follow_removal(kept);
                    self.neighbours.particles_version = self.particles.version();
                }
                _ => self.neighbours.valid = false,
            }
        }
        self.time_s += dt;
        self.step += 1;
        self.diagnostics.dt_s = dt;
        if let Some((id, field)) = bad {
            return Err(StepError::NonFinite {
                field,
                id,
                stage: Stage::Integrate.name(),
                step: self.step,
                time_s: self.time_s,
            });
        }
        if self.particles.version() != version || exchanges_mass {
            // Masses moved, particles made or merged by mass exchange: named as its own.
            self.finite_guard().check(&self.particles.mass, "mass", Stage::MassExchange)?;
            self.finite_guard().check(&self.particles.x, "position", Stage::MassExchange)?;
        }
        Ok(corrections)
    }

    /// Δt of Eq 3.15 for the current accelerations, velocities and behaviours.
    fn next_dt_s(&mut self) -> Real {
        let owned = self.decomposition.as_ref().map(Decomposition::owned);
        let limits =
            FlowLimits::of_owned(&self.particles, &self.neighbours.fluid_pairs, self.settings.gravity_m_s2, owned);
        let mut dt = self.solver.max_dt_s(&self.materials, &limits).min(limits.force_dt_s);
        let (ctx, _, behaviours) = self.split();
        for b in behaviours.iter() {
            if let Some(limit) = b.max_dt_s(&ctx) {
                dt = dt.min(limit);
            }
        }
        let dt = (self.settings.cfl_factor * dt).min(self.settings.max_dt_s);
        self.reduced(dt, Reduce::Min)
    }

    fn update_diagnostics(&mut self, stage_seconds: [f64; Stage::COUNT], collider_corrections: usize) {
        let p = &self.particles;
        let materials = &self.materials;
        let g = self.settings.gravity_m_s2;
        let owned = self.decomposition.as_ref().map(Decomposition::owned);
        let own = |i: usize| owned.is_none_or(|o| o[i]);
        let d = &mut self.diagnostics;
        d.step = self.step;
        d.time_s = self.time_s;
        d.particles = (0..p.len()).filter(|&i| own(i)).count();
        d.boundary_particles = self.boundary.len();
        d.stage_seconds = stage_seconds;
        d.collider_corrections = collider_corrections;
        d.neighbour_pairs = self.neighbours.fluid_pairs.pair_count();
        d.particles_per_material.clear();
        d.particles_per_material.resize(materials.len(), 0);
        for (i, &m) in p.material.iter().enumerate() {
            d.particles_per_material[m as usize] += own(i) as usize;
        }
        let absorbed = p.optional.block::<PorousFields>().map(|q| &q.absorbed_mass_kg);
        let mut sums = (0..p.len())
            .into_par_iter()
            .filter(|&i| own(i))
            .map(|i| {
                let m = p.mass[i];
                let speed2 = p.v[i].norm_squared();
                let fluid = p.phase[i] == Phase::Fluid;
                let rest = materials[p.material[i] as usize].rest_density_kg_m3;
                let compression = if fluid { (p.density[i] / rest - 1.0).max(0.0) } else { 0.0 };
                Sums {
                    fluid_mass: if fluid { m } else { 0.0 },
                    absorbed: absorbed.map_or(0.0, |a| a[i]),
                    fluid_count: fluid as usize,
                    kinetic: 0.5 * m * speed2,
                    potential: -m * g.dot(&p.x[i]),
                    compression,
                    max_compression: compression,
                    max_speed2: speed2,
                }
            })
            .reduce(Sums::default, Sums::merge);
        if let Some(dec) = &mut self.decomposition {
            sums = sums.over_ranks(dec);
            d.particles = dec.reduce(d.particles as f64, Reduce::Sum) as usize;
            d.neighbour_pairs = dec.reduce(d.neighbour_pairs as f64, Reduce::Sum) as usize;
            d.collider_corrections = dec.reduce(d.collider_corrections as f64, Reduce::Sum) as usize;
            for count in &mut d.particles_per_material {
                *count = dec.reduce(*count as f64, Reduce::Sum) as usize;
            }
        }
        d.fluid_mass_kg = sums.fluid_mass;
        d.absorbed_mass_kg = sums.absorbed;
        d.kinetic_energy_j = sums.kinetic;
        d.potential_energy_j = sums.potential;
        d.mean_density_error = sums.compression / sums.fluid_count.max(1) as Real;
        d.max_density_error = sums.max_compression;
        d.max_speed_m_s = sums.max_speed2.sqrt();
        d.solver = self.solver.report();
    }

    pub fn time_s(&self) -> Real {
        self.time_s
    }

    pub fn step_count(&self) -> u64 {
        self.step
    }

    pub fn diagnostics(&self) -> &StepDiagnostics {
        &self.diagnostics
    }

    /// How often the neighbour lists were rebuilt.
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.neighbours.rebuilds
    }

    /// The pressure solver's live parameters.
    pub(crate) fn solver_parameters(&self) -> Vec<crate::params::live::ParameterSpec> {
        self.solver.parameters()
    }

    /// Sets one of the pressure solver's parameters (`None`: not one of them).
    pub(crate) fn set_solver_parameter(
        &mut self,
        name: &str,
        value: Real,
    ) -> Option<Result<(), crate::params::live::ParameterError>> {
        self.solver.set_parameter(name, value)
    }

    /// Names of the behaviours in the pipeline (the pressure solver first).
    pub fn pipeline(&self) -> Vec<&'static str> {
        std::iter::once(self.solver.name()).chain(self.behaviours.iter().map(|b| b.name())).collect()
    }
}

#[derive(Default, Clone, Copy)]
struct Sums {
    fluid_mass: Real,
    /// Fluid held in porous particles (kg).
    absorbed: Real,
    fluid_count: usize,
    kinetic: Real,
    potential: Real,
    compression: Real,
    max_compression: Real,
    max_speed2: Real,
}

impl Sums {
    /// The sums and maxima over every rank.
    fn over_ranks(self, d: &mut Decomposition) -> Sums {
        let mut sum = |v: Real| d.reduce(crate::real_to_f64(v), Reduce::Sum) as Real;
        let (fluid_mass, absorbed, kinetic, potential, compression) =
            (sum(self.fluid_mass), sum(self.absorbed), sum(self.kinetic), sum(self.potential), sum(self.compression));
        let fluid_count = d.reduce(self.fluid_count as f64, Reduce::Sum) as usize;
        let mut max = |v: Real| d.reduce(crate::real_to_f64(v), Reduce::Max) as Real;
        Sums {
            fluid_mass,
            absorbed,
            fluid_count,
            kinetic,
            potential,
            compression,
            max_compression: max(self.max_compression),
            max_speed2: max(self.max_speed2),
        }
    }

    fn merge(a: Sums, b: Sums) -> Sums {
        Sums {
            fluid_mass: a.fluid_mass + b.fluid_mass,
            absorbed: a.absorbed + b.absorbed,
            fluid_count: a.fluid_count + b.fluid_count,
            kinetic: a.kinetic + b.kinetic,
            potential: a.potential + b.potential,
            compression: a.compression + b.compression,
            max_compression: a.max_compression.max(b.max_compression),
            max_speed2: a.max_speed2.max(b.max_speed2),
        }
    }
}
