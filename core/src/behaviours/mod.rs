//! Behaviours (thesis ch. 7, "forces"): each physical model is one method in
//! its own file, named after its method, declaring everything about itself
//! once through [`Method`]: its name, its per-material Params (serde, units,
//! defaults and ranges in the types; the live parameters follow from them,
//! [`crate::params::live`]), the material kinds it applies to, the stages it joins
//! ([`Behaviour::stages`]) and how it keeps its state across a parameter change
//! ([`Behaviour::update_parameters`]). [`crate::registry`] lists the methods.
//!
//! The scene decides per material which methods are active (a material's table
//! in the scene file names them, `[materials.water.viscosity_monaghan1992]`);
//! only methods some material uses are built, so an unused model costs
//! nothing: it is not in the pipeline at all.

use crate::geometry::colliders::Collider;
use crate::materials::{Material, MaterialKind, MethodTable};
use crate::neighbours::{GridSearch, NeighbourLists, NeighbourSearch, PointSet};
use crate::particles::Particles;
use crate::pipeline::Behaviour;
use crate::sources::timeline::Dimension;
use crate::{Real, Vec3};
use body_keys::{BodyKeys, BodyTable};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;

pub mod body_keys;
pub mod holds;

/// Declares each method's module and lists it in the registry, one line each:
/// `module::Type`. The order is the order they run in within a stage (and so
/// the order their forces are summed in): fluid models first, then the body
/// models (elastic stresses before rigid bodies sum their forces), merging
/// last among the particle changes.
macro_rules! material_methods {
    ($($module:ident::$method:ident),* $(,)?) => {
        $(pub mod $module;)*

        /// The per-material methods, in pipeline order.
        pub static MATERIAL_METHODS: &[&dyn RegisteredMethod] = &[$(&MethodEntry::<$module::$method>(PhantomData)),*];

        /// Reads the table of the method `name` from a material's map, keeping
        /// the file positions of its errors; `None`: no method of that name has a table.
        pub(crate) fn next_method_table<'de, A: serde::de::MapAccess<'de>>(
            name: &str,
            map: &mut A,
        ) -> Option<Result<MethodTable, A::Error>> {
            $(
                if name == <$module::$method as Method>::NAME && <$module::$method as Method>::USE.has_table {
                    let table = map.next_value::<<$module::$method as Method>::Params>();
                    return Some(table.map(|p| MethodTable::new(<$module::$method as Method>::NAME, p)));
                }
            )*
            None
        }
    };
}

material_methods! {
    viscosity_monaghan1992::ViscosityMonaghan1992,
    surface_tension_becker2007::SurfaceTensionBecker2007,
    control_thuerey2006::ControlThuerey2006,
    porous_lenaerts2009::PorousLenaerts2009,
    thin_boundary_lenaerts2009::ThinBoundaryLenaerts2009,
    heat_diffusion_cleary1999::HeatDiffusionCleary1999,
    merging_winchenbach2017::MergingWinchenbach2017,
    sand_zhu2005::SandZhu2005,
    rigid_transition_lenaerts2009::RigidTransitionLenaerts2009,
    elastic_becker2009::ElasticBecker2009,
    cloth_lenaerts2009::ClothLenaerts2009,
    rigid_bodies_baraff1997::RigidBodiesBaraff1997,
}

/// A registered per-material method, with its type erased.
pub trait RegisteredMethod: Sync {
    fn name(&self) -> &'static str;
    fn usage(&self) -> Use;
    /// The table a material of an implied kind gets when its scene gives none.
    fn implied_table(&self) -> Option<MethodTable>;
    /// [`Method::BODY_KEYS`].
    fn body_keys(&self) -> Option<BodyKeys>;
    /// [`Method::EVOLVES`].
    fn evolves(&self) -> &'static [Dimension];
    /// [`Method::SUMMARY`].
    fn summary(&self) -> &'static str;
    /// The keys of its scene table, with their defaults, ranges and descriptions.
    fn table_keys(&self) -> Vec<crate::params::live::KeyDoc>;
    fn build(&self, ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>>;
}

struct MethodEntry<M>(PhantomData<fn() -> M>);

impl<M: Method> RegisteredMethod for MethodEntry<M> {
    fn name(&self) -> &'static str {
        M::NAME
    }

    fn usage(&self) -> Use {
        M::USE
    }

    fn implied_table(&self) -> Option<MethodTable> {
        M::implied_params().map(|p| MethodTable::new(M::NAME, p))
    }

    fn body_keys(&self) -> Option<BodyKeys> {
        M::BODY_KEYS
    }

    fn evolves(&self) -> &'static [Dimension] {
        M::EVOLVES
    }

    fn summary(&self) -> &'static str {
        M::SUMMARY
    }

    fn table_keys(&self) -> Vec<crate::params::live::KeyDoc> {
        crate::params::live::key_docs::<M::Params>()
    }

    fn build(&self, ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>> {
        M::build(ctx)
    }
}

/// Everything a method declares about itself, once, in its own file.
pub trait Method: 'static {
    /// The method's name: its file, its scene table, its parameters' prefix.
    const NAME: &'static str;
    /// What it adds, in a sentence, with the equations it follows (the methods page).
    const SUMMARY: &'static str;
    /// The per-material table `[materials.NAME.<method>]` ([`NoTable`] for a
    /// method that has none and is implied by others).
    type Params: Serialize
        + DeserializeOwned
        + crate::params::live::Described
        + Clone
        + std::fmt::Debug
        + Send
        + Sync
        + 'static;
    /// Which materials may use it.
    const USE: Use = Use::ANY;
    /// Keys it adds to the `[[bodies]]` of its materials, read into one struct.
    const BODY_KEYS: Option<BodyKeys> = None;
    /// The per-particle dimensions it evolves, which weights may be keyed on
    /// besides time ([`crate::sources::timeline::Dimension`]).
    const EVOLVES: &'static [Dimension] = &[];
    /// The table a material of a kind in [`Use::implied_for`] gets when its scene gives none.
    fn implied_params() -> Option<Self::Params> {
        None
    }
    /// The method's behaviour if some material uses it, `None` otherwise.
    fn build(ctx: &mut BuildContext) -> Option<Box<dyn Behaviour>>;
}

/// Which materials a method applies to.
#[derive(Clone, Copy, Debug)]
pub struct Use {
    /// Kinds whose scene table may name the method.
    pub kinds: &'static [MaterialKind],
    /// Kinds that use it even when their scene gives no table ([`Method::implied_params`]).
    pub implied_for: &'static [MaterialKind],
    /// Kinds that must give its table.
    pub required_for: &'static [MaterialKind],
    /// Whether scene files name it (false: implied by other methods, no table).
    pub has_table: bool,
}

impl Use {
    pub const ANY: Use = Use { kinds: MaterialKind::ALL, implied_for: &[], required_for: &[], has_table: true };
}

/// The table of a method that has none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, crate::params::live::Described)]
#[serde(deny_unknown_fields)]
pub struct NoTable {}

/// What a method is built from: the scene's materials and bodies, and its sampled particles.
pub struct BuildContext<'a> {
    pub materials: &'a [Material],
    /// The particles as sampled, with every field set (a body model may set its own).
    pub particles: &'a mut Particles,
    /// The scene's particle spacing dx (m).
    pub spacing_m: Real,
    /// The volume of one particle of the sampling lattice, 1/Σ_lattice W (m³).
    pub lattice_volume_m3: Real,
    /// The scene's bodies, in its order.
    pub bodies: &'a [SceneBody<'a>],
    /// For each particle, the index in `bodies` of the body it was sampled from.
    pub body_of_particle: &'a [u32],
    pub colliders: &'a [Collider],
}

/// A body of the scene as its methods see it.
pub struct SceneBody<'a> {
    /// Index of its material in [`BuildContext::materials`].
    pub material: u16,
    /// Its initial velocity (m/s).
    pub velocity: Vec3,
    /// The keys its methods declare ([`Method::BODY_KEYS`]).
    pub tables: &'a [BodyTable],
}

impl SceneBody<'_> {
    /// The body's struct `T` of method keys, if the scene gave any of them.
    pub fn params<T: 'static>(&self) -> Option<&T> {
        self.tables.iter().find_map(|t| t.get::<T>())
    }
}

impl BuildContext<'_> {
    /// The body particle `i` was sampled from.
    pub fn body_of(&self, i: usize) -> &SceneBody<'_> {
        &self.bodies[self.body_of_particle[i] as usize]
    }
}

/// The rest neighbourhood of every member particle (elastic bodies, cloth): the
/// other members of the same body within its h, as the particles are now, with
/// the offset x_j − x_i and the distance. One grid search over the members.
pub(crate) fn rest_neighbourhoods(p: &Particles, members: &[usize], body: &[u32]) -> Vec<Vec<(usize, Vec3, Real)>> {
    let x: Vec<Vec3> = members.iter().map(|&i| p.x[i]).collect();
    let h: Vec<Real> = members.iter().map(|&i| p.h[i]).collect();
    let set = PointSet { x: &x, h: &h };
    let mut lists = NeighbourLists::default();
    GridSearch::default().search(set, set, true, 0.0, &mut lists);
    members
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            lists
                .of(k)
                .iter()
                .map(|&c| members[c as usize])
                .filter_map(|j| {
                    let r = p.x[j] - p.x[i];
                    let dist = r.norm();
                    (body[j] == body[i] && dist < p.h[i]).then_some((j, r, dist))
                })
                .collect()
        })
        .collect()
}

/// Per-material coefficients of one method from its Params `P`, indexed by
/// material; `None` where the material does not use it, and `None` overall
/// when no material does.
pub(crate) fn per_material<P: 'static, C>(
    materials: &[Material],
    coefficients: impl Fn(&Material, &P) -> C,
) -> Option<Vec<Option<C>>> {
    let table: Vec<Option<C>> = materials.iter().map(|m| m.params::<P>().map(|p| coefficients(m, p))).collect();
    table.iter().any(Option::is_some).then_some(table)
}
