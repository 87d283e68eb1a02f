//! Built-in scenes, compiled in from `core/scenes/*.toml` (`soak scenes` lists them).

use super::{Scene, SceneError};

/// (name, TOML text) of every built-in scene; the first is the default.
pub const BUILTIN_SCENES: &[(&str, &str)] = &[
    ("dam_break", include_str!("../../scenes/dam_break.toml")),
    ("hydrostatic", include_str!("../../scenes/hydrostatic.toml")),
    ("obstacle_dam_break", include_str!("../../scenes/obstacle_dam_break.toml")),
    ("jet_into_tank", include_str!("../../scenes/jet_into_tank.toml")),
    ("control_drag", include_str!("../../scenes/control_drag.toml")),
    ("boxes_in_tank", include_str!("../../scenes/boxes_in_tank.toml")),
    ("jelly_in_tank", include_str!("../../scenes/jelly_in_tank.toml")),
    ("sheets_on_spheres", include_str!("../../scenes/sheets_on_spheres.toml")),
    ("jet_on_cloth", include_str!("../../scenes/jet_on_cloth.toml")),
    ("cloth_over_floating_spheres", include_str!("../../scenes/cloth_over_floating_spheres.toml")),
    ("bowl_of_water", include_str!("../../scenes/bowl_of_water.toml")),
    ("sponges_wicking", include_str!("../../scenes/sponges_wicking.toml")),
    ("porous_drop", include_str!("../../scenes/porous_drop.toml")),
    ("porous_box_sinks", include_str!("../../scenes/porous_box_sinks.toml")),
    ("heterogeneous_tank", include_str!("../../scenes/heterogeneous_tank.toml")),
    ("squeezed_blob", include_str!("../../scenes/squeezed_blob.toml")),
    ("four_sponges", include_str!("../../scenes/four_sponges.toml")),
    ("wet_cloth_on_sphere", include_str!("../../scenes/wet_cloth_on_sphere.toml")),
    ("wrung_cloth", include_str!("../../scenes/wrung_cloth.toml")),
    ("funnel_blob", include_str!("../../scenes/funnel_blob.toml")),
    ("heat_slab", include_str!("../../scenes/heat_slab.toml")),
    ("candle", include_str!("../../scenes/candle.toml")),
    ("layered_densities", include_str!("../../scenes/layered_densities.toml")),
    ("fluid_to_elastic", include_str!("../../scenes/fluid_to_elastic.toml")),
    ("fluid_to_rigid", include_str!("../../scenes/fluid_to_rigid.toml")),
    ("fading_materials", include_str!("../../scenes/fading_materials.toml")),
    ("sand_collapse", include_str!("../../scenes/sand_collapse.toml")),
    ("sand_pile_cohesion", include_str!("../../scenes/sand_pile_cohesion.toml")),
    ("sand_pile_water", include_str!("../../scenes/sand_pile_water.toml")),
    ("moist_column", include_str!("../../scenes/moist_column.toml")),
    ("rain_on_soil", include_str!("../../scenes/rain_on_soil.toml")),
    ("sand_on_body", include_str!("../../scenes/sand_on_body.toml")),
];

pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    BUILTIN_SCENES.iter().map(|(n, _)| *n)
}

/// The TOML text of the built-in scene `name`, if there is one.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTIN_SCENES.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The built-in scene `name`, if there is one.
pub fn builtin(name: &str) -> Option<Result<Scene, SceneError>> {
    builtin_text(name).map(|text| Scene::parse(text, &format!("builtin:{name}")))
}
