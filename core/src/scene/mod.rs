//! Scenes: TOML files (serde, `deny_unknown_fields`) and built-in scenes.
//!
//! A scene names the solver settings, the materials with their behaviours and
//! parameters, bodies sampled into particles, walls sampled into boundary
//! particles, emitters, analytic colliders and the output cadence. Every error
//! names the file, line and column and the allowed range; nothing runs on an
//! invalid scene.

mod build;
mod builtin;
mod claimed;
mod error;
mod surface;

pub use builtin::{builtin, builtin_names, builtin_text, BUILTIN_SCENES};
pub use error::SceneError;
pub use surface::SurfaceSpec;

use crate::behaviours::body_keys::{BodyKeys, BodyTable};
use crate::geometry::colliders::Collider;
pub use crate::geometry::shapes::Shape;
pub use crate::materials::MaterialKind;
use crate::materials::MethodTable;
pub use crate::params::ranges;
use crate::params::ranges::{Finite3, NonNegative, Positive, Ranged, SmoothingRatio, UnitInterval};
use crate::sources::emitters::JetSpec;
use crate::Real;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

/// A parsed scene, with the text it came from (kept for error positions and recordings).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub solver: SolverSpec,
    pub materials: BTreeMap<String, MaterialSpec>,
    #[serde(default)]
    pub bodies: Vec<Spanned<BodySpec>>,
    #[serde(default)]
    pub walls: Vec<Spanned<WallSpec>>,
    #[serde(default)]
    pub emitters: Vec<Spanned<EmitterSpec>>,
    #[serde(default)]
    pub colliders: Vec<Spanned<Collider>>,
    #[serde(default)]
    pub control_particles: Vec<Spanned<crate::sources::control::ControlPath>>,
    #[serde(default)]
    pub control_animations: Vec<Spanned<crate::sources::control::ControlAnimation>>,
    #[serde(default)]
    pub output: OutputSpec,
    #[serde(skip)]
    source: Source,
    /// Methods built but left out of the pipeline ([`Scene::leave_out_method`]).
    #[serde(skip)]
    skipped_methods: Vec<&'static str>,
}

/// Where a scene came from.
#[derive(Clone, Debug, Default)]
struct Source {
    file: String,
    text: String,
}

/// `[solver]`: the keys below, and a table of each pressure solver that has
/// one (`[solver.dfsph]`, [`crate::solvers::PressureMethod::TABLE`]), read
/// whichever solver runs so that a scene can switch solvers with `--set`.
#[derive(Clone, Debug)]
pub struct SolverSpec {
    pub base: SolverBase,
    /// The solvers' tables the scene gives.
    pub tables: Vec<MethodTable>,
}

impl<'de> Deserialize<'de> for SolverSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(SolverVisitor)
    }
}

struct SolverVisitor;

impl<'de> serde::de::Visitor<'de> for SolverVisitor {
    type Value = SolverSpec;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("the solver table")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<SolverSpec, A::Error> {
        let mut tables = SolverTables(Vec::new());
        let base = claimed::read_with_claims(map, &mut tables)?;
        Ok(SolverSpec { base, tables: tables.0 })
    }
}

/// The solvers' tables of `[solver]`, as they pass.
struct SolverTables(Vec<MethodTable>);

impl<'de> claimed::Claims<'de> for SolverTables {
    fn claims(&self, key: &str) -> bool {
        crate::registry::PRESSURE_SOLVERS.iter().any(|s| s.table() == Some(key))
    }

    fn listed(&self) -> String {
        let tables: Vec<String> = crate::registry::PRESSURE_SOLVERS
            .iter()
            .filter_map(|s| s.table().map(|t| format!("{t} ({})", s.name())))
            .collect();
        format!("a solver's table: {}", tables.join(", "))
    }

    fn take<A: serde::de::MapAccess<'de>>(&mut self, key: String, map: &mut A) -> Result<(), A::Error> {
        self.0.push(crate::solvers::next_solver_table(&key, map).expect("claimed")?);
        Ok(())
    }
}

/// The keys of `[solver]` that are not a solver's table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverBase {
    /// Pressure solver, one of the registry's: `wcsph_becker2007` (default,
    /// the thesis' Tait WCSPH) or `dfsph_bender2017` (implicit, divergence-free;
    /// time step from the flow's speed).
    #[serde(default)]
    pub pressure: PressureSolverName,
    /// Particle spacing dx (m), > 0: bodies are sampled on a lattice of this spacing.
    pub particle_spacing_m: Ranged<Positive>,
    /// The kernel the pressure solver sums densities and pressure gradients
    /// with: `poly6` (with WCSPH the thesis' pair, Poly6 density and Spiky
    /// gradient), `cubic_spline` or `wendland_c2`. Default: the solver's
    /// (`poly6` for WCSPH, `cubic_spline` for DFSPH). Masses and wall volumes
    /// are calibrated on it.
    #[serde(default)]
    pub kernel: Option<crate::kernels::SolverKernel>,
    /// ε of Eq 3.19 (h = ε dx, h the kernel's support), in [1, 4]. Default:
    /// the kernel's, 1.55 for `poly6` (the thesis' value), 2 for the others.
    #[serde(default)]
    pub smoothing_ratio: Option<Ranged<SmoothingRatio>>,
    /// λ scaling Eq 3.15, in (0, 1]. Default 1.
    #[serde(default = "one")]
    pub cfl_factor: Ranged<UnitInterval>,
    /// Largest time step (s), > 0. Default 0.005.
    #[serde(default = "default_max_dt")]
    pub max_dt_s: Ranged<Positive>,
    /// Verlet skin of the neighbour lists as a fraction of h, in [0, 1].
    /// Default 0.25 with WCSPH (lists last several of its short steps) and 0
    /// with DFSPH (its velocity CFL moves the fastest particle 0.4 h per step,
    /// so lists are rebuilt every step and a skin only adds candidates).
    #[serde(default)]
    pub neighbour_skin_ratio: Option<Ranged<ranges::Fraction>>,
    /// Gravity (m/s²). Default [0, −9.81, 0].
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: Finite3,
    /// Simulated time `soak run` stops at unless `--until` says otherwise (s), > 0. Default 2.
    #[serde(default = "default_end_time")]
    pub end_time_s: Ranged<Positive>,
}

/// The name of a registered pressure solver ([`crate::registry::PRESSURE_SOLVERS`]).
#[derive(Clone, Copy)]
pub struct PressureSolverName(pub &'static dyn crate::registry::RegisteredSolver);

impl PressureSolverName {
    pub fn name(&self) -> &'static str {
        self.0.name()
    }
}

impl Default for PressureSolverName {
    fn default() -> Self {
        Self(crate::registry::PRESSURE_SOLVERS[0])
    }
}

impl std::fmt::Debug for PressureSolverName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl PartialEq for PressureSolverName {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl<'de> Deserialize<'de> for PressureSolverName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        crate::registry::pressure_solver(&name).map(Self).ok_or_else(|| {
            let known: Vec<&str> = crate::registry::PRESSURE_SOLVERS.iter().map(|s| s.name()).collect();
            serde::de::Error::custom(format!(
                "unknown pressure solver \"{name}\", expected one of {}",
                known.join(", ")
            ))
        })
    }
}

/// `[materials.NAME]`: a material and the methods it uses. Besides the keys
/// below, each key names a method of the registry with its table
/// (`[materials.water.viscosity_monaghan1992]`).
#[derive(Clone, Debug)]
pub struct MaterialSpec {
    pub base: MaterialBase,
    /// The tables the scene gives, in the file's order.
    pub methods: Vec<MethodTable>,
}

/// The keys of `[materials.NAME]` that are not method tables.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialBase {
    pub kind: MaterialKind,
    /// ρ0 (kg/m³), > 0. Default 1000.
    #[serde(default = "default_rest_density")]
    pub rest_density_kg_m3: Ranged<Positive>,
    /// c_s of Eq 3.7 (m/s), > 0: about 10× the fastest expected flow keeps
    /// density variations near 1 %. Default 44.3 (a 1 m water column).
    #[serde(default = "default_speed_of_sound")]
    pub speed_of_sound_m_s: Ranged<Positive>,
    /// Display colour. Default per kind.
    #[serde(default)]
    pub colour_rgb: Option<[u8; 3]>,
    /// `[materials.NAME.weights]`: a keyframed weight in [0, 1] per method the
    /// material uses (thesis 7.2.1), on the time line or on the particle's
    /// temperature: `viscosity_monaghan1992 = { keys = [[0.0, 0.0], [1.0, 1.0]] }`.
    #[serde(default)]
    pub weights: BTreeMap<String, crate::sources::timeline::Track>,
    /// `[materials.NAME.properties]`: keyframed live parameters of the material
    /// on the time line: `"viscosity_monaghan1992.alpha" = { keys = [[0.0, 0.02], [2.0, 0.5]] }`.
    #[serde(default)]
    pub properties: BTreeMap<String, crate::sources::timeline::Track>,
}

impl MaterialSpec {
    pub fn kind(&self) -> MaterialKind {
        self.base.kind
    }

    /// Whether the scene gives the table of `method`.
    pub fn has(&self, method: &str) -> bool {
        self.methods.iter().any(|t| t.method == method)
    }

    /// The table of the method whose Params are `P`, if the scene gives it.
    pub fn params<P: 'static>(&self) -> Option<&P> {
        self.methods.iter().find_map(|t| (*t.params).as_any().downcast_ref::<P>())
    }
}

impl<'de> Deserialize<'de> for MaterialSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(MaterialVisitor)
    }
}

/// Reads `[materials.NAME]`: the keys that name a method become its table,
/// read with its own Params type ([`claimed`]); the others are [`MaterialBase`]'s.
struct MaterialVisitor;

impl<'de> serde::de::Visitor<'de> for MaterialVisitor {
    type Value = MaterialSpec;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a material table")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<MaterialSpec, A::Error> {
        let mut methods = MethodTables(Vec::new());
        let base = claimed::read_with_claims(map, &mut methods)?;
        Ok(MaterialSpec { base, methods: methods.0 })
    }
}

/// The method tables of a material, as they pass.
struct MethodTables(Vec<MethodTable>);

impl<'de> claimed::Claims<'de> for MethodTables {
    fn claims(&self, key: &str) -> bool {
        crate::registry::material_method(key).is_some_and(|m| m.usage().has_table)
    }

    fn listed(&self) -> String {
        let methods: Vec<&str> =
            crate::registry::MATERIAL_METHODS.iter().filter(|m| m.usage().has_table).map(|m| m.name()).collect();
        format!("a method table: {}", methods.join(", "))
    }

    fn take<A: serde::de::MapAccess<'de>>(&mut self, key: String, map: &mut A) -> Result<(), A::Error> {
        self.0.push(crate::registry::next_method_table(&key, map).expect("claimed")?);
        Ok(())
    }
}

/// `[[bodies]]`: a shape filled with particles of one material. Besides the
/// keys below, the methods of its material add their own
/// ([`crate::behaviours::Method::BODY_KEYS`]): a rigid body's `motion` and
/// `angular_velocity_rad_s`, an elastic or cloth body's `pinned` and `grips`,
/// a porous body's `porous_regions`.
#[derive(Clone, Debug)]
pub struct BodySpec {
    pub base: BodyBase,
    /// The methods' keys the scene gives, one struct per method.
    pub tables: Vec<BodyTable>,
}

/// The keys of `[[bodies]]` that every body has.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyBase {
    pub material: String,
    pub shape: Shape,
    /// Initial velocity (m/s). Default 0.
    #[serde(default)]
    pub velocity_m_s: Finite3,
    /// Initial state of a fluid box: `rest` (a lattice at rest density, the
    /// default) or `hydrostatic` (layers compressed as Tait's equation gives for
    /// p = ρ0 g (H − y), so a resting column starts in equilibrium; gravity along −y).
    #[serde(default)]
    pub initial_state: InitialState,
}

impl BodySpec {
    /// The body's struct `T` of method keys, if the scene gave any of them.
    pub fn params_mut<T: 'static>(&mut self) -> Option<&mut T> {
        self.tables.iter_mut().find_map(|t| t.get_mut::<T>())
    }
}

impl<'de> Deserialize<'de> for BodySpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(BodyVisitor)
    }
}

/// Reads `[[bodies]]`: the keys a method declares go to its struct, the others are [`BodyBase`]'s.
struct BodyVisitor;

impl<'de> serde::de::Visitor<'de> for BodyVisitor {
    type Value = BodySpec;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a body table")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<BodySpec, A::Error> {
        let mut keys = MethodBodyKeys(
            crate::registry::body_keys()
                .into_iter()
                .map(|(keys, readers)| (keys, readers, toml::Table::new()))
                .collect(),
        );
        let base = claimed::read_with_claims(map, &mut keys)?;
        let tables = keys
            .0
            .into_iter()
            .filter(|(_, _, given)| !given.is_empty())
            .map(|(keys, readers, given)| keys.read(given, readers).map_err(serde::de::Error::custom))
            .collect::<Result<_, _>>()?;
        Ok(BodySpec { base, tables })
    }
}

/// Each method struct of body keys with the methods that read it and the keys given so far.
struct MethodBodyKeys(Vec<(BodyKeys, Vec<&'static str>, toml::Table)>);

impl<'de> claimed::Claims<'de> for MethodBodyKeys {
    fn claims(&self, key: &str) -> bool {
        self.0.iter().any(|(keys, _, _)| keys.fields().contains(&key))
    }

    fn listed(&self) -> String {
        let keys: Vec<String> = self
            .0
            .iter()
            .map(|(keys, readers, _)| format!("{} ({})", keys.fields().join(", "), readers.join(", ")))
            .collect();
        format!("a method's body key: {}", keys.join("; "))
    }

    fn take<A: serde::de::MapAccess<'de>>(&mut self, key: String, map: &mut A) -> Result<(), A::Error> {
        let (keys, _, given) =
            self.0.iter_mut().find(|(keys, _, _)| keys.fields().contains(&key.as_str())).expect("claimed");
        let value = map.next_value_seed(CheckedBodyKey { keys, key: &key })?;
        given.insert(key, value);
        Ok(())
    }
}

/// Reads one body key's value and checks it alone, inside the value's own
/// deserializer, so that its error names the value's line and column.
struct CheckedBodyKey<'k> {
    keys: &'k BodyKeys,
    key: &'k str,
}

impl<'de> serde::de::DeserializeSeed<'de> for CheckedBodyKey<'_> {
    type Value = toml::Value;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<toml::Value, D::Error> {
        let value = toml::Value::deserialize(d)?;
        self.keys.check_one(self.key, &value).map_err(serde::de::Error::custom)?;
        Ok(value)
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    #[default]
    Rest,
    Hydrostatic,
}

/// `[[walls]]`: static geometry sampled into boundary particles.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSpec {
    /// The inside of the box [min, max] holds fluid; walls sit on its faces.
    Container {
        min: Finite3,
        max: Finite3,
        #[serde(default)]
        open_top: bool,
        /// Coulomb friction coefficient of its faces against granular matter
        /// (≥ 0; default 0, smooth).
        #[serde(default = "smooth")]
        friction: Ranged<NonNegative>,
        /// The floor's (its min-y face) coefficient, where it differs from `friction`.
        #[serde(default)]
        floor_friction: Option<Ranged<NonNegative>>,
    },
}

fn smooth() -> Ranged<NonNegative> {
    Ranged::new(0.0)
}

/// `[[emitters]]`
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EmitterSpec {
    pub material: String,
    pub jet: JetSpec,
}

/// `[output]`
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Simulated time between output frames (s), > 0. Default 1/30.
    #[serde(default = "default_output_interval")]
    pub interval_s: Ranged<Positive>,
    /// `[output.surface]`: how the surface meshes are made from the clouds.
    #[serde(default)]
    pub surface: SurfaceSpec,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self { interval_s: default_output_interval(), surface: SurfaceSpec::default() }
    }
}

fn one() -> Ranged<UnitInterval> {
    Ranged::new(1.0)
}
fn default_max_dt() -> Ranged<Positive> {
    Ranged::new(0.005)
}
fn default_gravity() -> Finite3 {
    Finite3([0.0, -9.81, 0.0])
}
fn default_end_time() -> Ranged<Positive> {
    Ranged::new(2.0)
}
fn default_rest_density() -> Ranged<Positive> {
    Ranged::new(1000.0)
}
fn default_speed_of_sound() -> Ranged<Positive> {
    Ranged::new(44.3)
}
fn default_output_interval() -> Ranged<Positive> {
    Ranged::new(1.0 / 30.0)
}

impl Scene {
    /// Parses a scene from TOML text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Scene, SceneError> {
        let mut scene: Scene = toml::from_str(text).map_err(|e| SceneError::from_toml(&e, file, text))?;
        scene.source = Source { file: file.to_string(), text: text.to_string() };
        scene.check()?;
        Ok(scene)
    }

    /// Parses a scene and applies `name=value` overrides (dotted TOML paths,
    /// values in TOML syntax, e.g. `solver.cfl_factor=0.5`).
    pub fn parse_with_overrides(text: &str, file: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        let scene = Scene::parse(text, file)?;
        if overrides.is_empty() {
            return Ok(scene);
        }
        let mut table: toml::Table = toml::from_str(text).map_err(|e| SceneError::from_toml(&e, file, text))?;
        for o in overrides {
            apply_override(&mut table, o).map_err(|m| SceneError::unlocated(file, format!("--set {o}: {m}")))?;
        }
        let patched = toml::to_string(&table).map_err(|e| SceneError::unlocated(file, e.to_string()))?;
        let name = format!("{file} (with --set)");
        Scene::parse(&patched, &name)
    }

    /// Builds the method `name` but leaves it out of the pipeline: a
    /// validation case's negative control (soak-validation's `controls`), a
    /// model whose key term never runs. No scene file can ask for it.
    pub fn leave_out_method(&mut self, name: &'static str) {
        self.skipped_methods.push(name);
    }

    /// The TOML text the scene was read from.
    pub fn source_text(&self) -> &str {
        &self.source.text
    }

    /// The file (or built-in name) the scene was read from.
    pub fn source_file(&self) -> &str {
        &self.source.file
    }

    /// An error located at a span of the source text.
    pub(crate) fn error_at(&self, span: std::ops::Range<usize>, message: String) -> SceneError {
        SceneError::at(&self.source.file, &self.source.text, span.start, message)
    }

    /// The neighbour lists' skin ratio, the scene's or the solver's default.
    pub fn neighbour_skin_ratio(&self) -> Real {
        self.solver
            .base
            .neighbour_skin_ratio
            .map_or_else(|| self.solver.base.pressure.0.default_skin_ratio(), |r| r.get())
    }

    /// Spacing dx (m).
    pub fn spacing_m(&self) -> Real {
        self.solver.base.particle_spacing_m.get()
    }

    /// The pressure solver's kernel, the scene's or the solver's default.
    pub fn kernel(&self) -> crate::kernels::SolverKernel {
        self.solver.base.kernel.unwrap_or_else(|| self.solver.base.pressure.0.default_kernel())
    }

    /// ε = h/dx, the scene's or the kernel's default.
    pub fn smoothing_ratio(&self) -> Real {
        self.solver.base.smoothing_ratio.map_or_else(|| self.kernel().default_smoothing_ratio(), |r| r.get())
    }

    /// Smoothing length h = ε dx (Eq 3.19, m).
    pub fn smoothing_length_m(&self) -> Real {
        self.smoothing_ratio() * self.spacing_m()
    }

    /// The kernel sums of the scene's lattice, for its masses and volumes.
    pub fn lattice(&self) -> crate::geometry::lattice::LatticeCalibration {
        crate::geometry::lattice::LatticeCalibration::new(self.kernel(), self.spacing_m(), self.smoothing_length_m())
    }

    /// Checks what the types alone cannot: shapes, names, sizes.
    fn check(&self) -> Result<(), SceneError> {
        build::check(self)
    }
}

fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (path, value) = assignment.split_once('=').ok_or("expected name=value")?;
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", value.trim()))
        .map_err(|e| format!("value is not TOML: {}", e.message()))?
        .remove("v")
        .ok_or("missing value")?;
    let keys: Vec<&str> = path.trim().split('.').collect();
    let (last, parents) = keys.split_last().ok_or("empty name")?;
    let mut at = table;
    for k in parents {
        at = at
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()))
            .as_table_mut()
            .ok_or_else(|| format!("{k} is not a table"))?;
    }
    at.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests;
