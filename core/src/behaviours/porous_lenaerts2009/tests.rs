use super::*;
use crate::particles::Phase;
use crate::Simulation;

/// Two static porous blocks, one on the other, 4 × 4 × 4 particles each.
fn blocks(gravity: Real, wet_saturation: Real, dry_saturation: Real) -> Simulation {
    let text = format!(
        r#"
name = "t"
[solver]
particle_spacing_m = 0.01
gravity_m_s2 = [0.0, {gravity}, 0.0]
max_dt_s = 0.01
[materials.wet]
kind = "rigid"
[materials.wet.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = {wet_saturation}
[materials.dry]
kind = "rigid"
[materials.dry.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = {dry_saturation}
[[bodies]]
material = "dry"
motion = "static"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.04, 0.04, 0.04] }} }}
[[bodies]]
material = "wet"
motion = "static"
shape = {{ box = {{ min = [0.0, 0.04, 0.0], max = [0.04, 0.08, 0.04] }} }}
"#
    );
    crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap()
}

fn absorbed(sim: &Simulation) -> &[Real] {
    &sim.particles.optional.block::<PorousFields>().unwrap().absorbed_mass_kg
}

#[test]
fn water_moves_into_the_dry_block_and_the_total_stays_exact() {
    let mut sim = blocks(-9.81, 1.0, 0.0);
    let total: Real = absorbed(&sim).iter().sum();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let p = &sim.particles;
    let porous = p.optional.block::<PorousFields>().unwrap();
    let now: Real = porous.absorbed_mass_kg.iter().sum();
    assert!((now - total).abs() <= 1e-13 * total, "total {total} → {now}");
    for i in 0..p.len() {
        let capacity = pore_capacity_kg(p, &sim.materials, i);
        let m = porous.absorbed_mass_kg[i];
        assert!((0.0..=capacity * (1.0 + 1e-12)).contains(&m), "particle {i}: {m} of {capacity} kg");
    }
    let in_dry: Real = (0..p.len()).filter(|&i| p.x[i].y < 0.04).map(|i| porous.absorbed_mass_kg[i]).sum();
    assert!(in_dry > 0.05 * total, "only {in_dry} of {total} kg moved down");
}

#[test]
fn uniform_saturation_without_gravity_does_not_flow() {
    let mut sim = blocks(0.0, 0.5, 0.5);
    let before = absorbed(&sim).to_vec();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    assert_eq!(absorbed(&sim), before.as_slice());
}

#[test]
fn fluid_on_a_dry_sponge_is_absorbed_and_removed_with_the_total_exact() {
    let text = r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.sponge]
kind = "rigid"
[materials.sponge.porous_lenaerts2009]
permeability_m2 = 1e-9
[[bodies]]
material = "sponge"
motion = "static"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.16, 0.08, 0.16] } }
[[bodies]]
material = "water"
shape = { box = { min = [0.04, 0.08, 0.04], max = [0.12, 0.12, 0.12] } }
"#;
    let mut sim = crate::Scene::parse(text, "t").unwrap().instantiate().unwrap();
    let total = water_total;
    let (before, count) = (total(&sim), sim.particles.len());
    let full = sim.materials.iter().find(|m| m.name == "water").unwrap().particle_mass_kg;
    for _ in 0..2000 {
        sim.step().unwrap();
        let p = &sim.particles;
        for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid) {
            assert!(p.mass[i] >= MIN_FLUID_MASS_SHARE * full * (1.0 - 1e-9), "particle {} below the floor", p.id[i]);
        }
    }
    assert!((total(&sim) - before).abs() <= 1e-13 * before, "{before} → {}", total(&sim));
    let p = &sim.particles;
    let smallest = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).map(|i| p.mass[i] / full).fold(1.0, Real::min);
    assert!(
        sim.particles.len() < count,
        "no fluid particle was absorbed whole (smallest {smallest}, t {})",
        sim.time_s()
    );
    let mut ids = sim.particles.id.clone();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), sim.particles.len(), "ids stay unique");
}

#[test]
/// Without capillary suction (k_c = 0) gravity drains the sponge; with it the
/// steep P^c near S = 1 (α = 0.1) holds almost everything back.
fn a_saturated_sponge_gives_water_back_to_shrunk_fluid_below_it() {
    let text = r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.sponge]
kind = "rigid"
[materials.sponge.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = 1.0
capillary_pressure_pa = 0.0
[[bodies]]
material = "water"
shape = { box = { min = [0.0, 0.0, 0.0], max = [0.12, 0.04, 0.12] } }
[[bodies]]
material = "sponge"
motion = "static"
shape = { box = { min = [0.0, 0.04, 0.0], max = [0.12, 0.1, 0.12] } }
[[colliders]]
plane = { point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }
"#;
    let mut sim = crate::Scene::parse(text, "t").unwrap().instantiate().unwrap();
    let fluid: Vec<usize> = (0..sim.particles.len()).filter(|&i| sim.particles.phase[i] == Phase::Fluid).collect();
    for &i in &fluid {
        sim.particles.mass[i] *= 0.5;
    }
    let free = |sim: &Simulation| sim.particles.free_fluid_mass_kg();
    let (free_before, absorbed_before) = (free(&sim), absorbed(&sim).iter().sum::<Real>());
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let (free_after, absorbed_after) = (free(&sim), absorbed(&sim).iter().sum::<Real>());
    assert!(free_after > free_before * 1.01, "no emission: free water {free_before} → {free_after} kg");
    let (total_before, total_after) = (free_before + absorbed_before, free_after + absorbed_after);
    assert!((total_after - total_before).abs() <= 1e-13 * total_before, "{total_before} → {total_after}");
    let full = sim.materials.iter().find(|m| m.name == "water").unwrap().particle_mass_kg;
    let p = &sim.particles;
    let too_big = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).any(|i| p.mass[i] > full * (1.0 + 1e-12));
    assert!(!too_big, "fluid grows back to full size at most");
}

/// A free elastic porous block without gravity, at saturation `s`.
fn elastic_block(s: Real, effective_stress_factor: Real) -> Simulation {
    let text = format!(
        r#"
name = "t"
[solver]
particle_spacing_m = 0.02
gravity_m_s2 = [0.0, 0.0, 0.0]
[materials.foam]
kind = "elastic"
rest_density_kg_m3 = 400.0
[materials.foam.elastic_becker2009]
youngs_modulus_pa = 2e5
[materials.foam.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = {s}
effective_stress_factor = {effective_stress_factor}
[[bodies]]
material = "foam"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.12, 0.12, 0.12] }} }}
"#
    );
    crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap()
}

fn width(sim: &Simulation) -> Real {
    let xs = sim.particles.x.iter().map(|x| x.x);
    xs.clone().fold(Real::MIN, Real::max) - xs.fold(Real::MAX, Real::min)
}

#[test]
fn an_undeformed_wet_elastic_body_has_no_pore_pressure_flow() {
    let mut sim = elastic_block(0.6, 0.0);
    let before = absorbed(&sim).to_vec();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    // Round-off of the resting body's positions is all that may move (≈1e-16 relative).
    for (now, then) in absorbed(&sim).iter().zip(&before) {
        assert!((now - then).abs() <= 1e-12 * then, "{now} against {then}");
    }
}

#[test]
fn a_wet_elastic_body_swells() {
    let (mut dry, mut wet) = (elastic_block(0.0, 1.0), elastic_block(1.0, 1.0));
    let start = width(&dry);
    for _ in 0..400 {
        dry.step().unwrap();
        wet.step().unwrap();
    }
    assert!((width(&dry) - start).abs() < 1e-6, "the dry block stays as it is: {start} → {}", width(&dry));
    // η k_p / (3 K) with K = E/(3(1 − 2ν)): about 10 % linear strain for these values.
    assert!(width(&wet) > start * 1.03, "the wet block swells: {start} → {}", width(&wet));
}

#[test]
fn wet_colour_darkens_by_delta_at_full_wetness() {
    assert_eq!(wet_colour([200, 100, 50], 0.0, 0.4), [200, 100, 50]);
    assert_eq!(wet_colour([200, 100, 50], 1.0, 0.4), [80, 40, 20]);
}

/// A saturated static sponge in the air over a floor, with water in the scene's materials.
fn hanging_sponge(saturation: Real) -> Simulation {
    let floor = "[[colliders]]\nplane = { point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }";
    static_sponge(saturation, [[0.0, 0.2, 0.0], [0.1, 0.26, 0.1]], floor)
}

/// A static porous sponge (box `[min, max]`, spacing 0.02) at `saturation`,
/// with water as the scene's fluid and `floor` (scene tables) under it.
fn static_sponge(saturation: Real, [min, max]: [[Real; 3]; 2], floor: &str) -> Simulation {
    let text = format!(
        r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.sponge]
kind = "rigid"
[materials.sponge.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = {saturation}
[[bodies]]
material = "sponge"
motion = "static"
shape = {{ box = {{ min = {min:?}, max = {max:?} }} }}
{floor}
"#
    );
    crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap()
}

fn water_total(sim: &Simulation) -> Real {
    sim.particles.free_fluid_mass_kg() + absorbed_mass_kg(&sim.particles)
}

#[test]
fn a_saturated_sponge_drips_new_particles_and_a_damp_one_holds_its_water() {
    let (mut wet, mut damp) = (hanging_sponge(1.0), hanging_sponge(0.6));
    let (total, solids) = (water_total(&wet), wet.particles.len());
    for _ in 0..1500 {
        wet.step().unwrap();
        damp.step().unwrap();
    }
    let drops = wet.particles.len() - solids;
    assert!(drops > 0, "no water left the saturated sponge");
    assert!((water_total(&wet) - total).abs() <= 1e-13 * total, "{total} → {}", water_total(&wet));
    let p = &wet.particles;
    assert!(
        (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).all(|i| p.x[i].y < 0.2 + 1e-9),
        "drops fall out below"
    );
    let full = wet.materials.iter().find(|m| m.name == "water").unwrap().particle_mass_kg;
    let smallest = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).map(|i| p.mass[i] / full).fold(1.0, Real::min);
    assert!(smallest >= MIN_FLUID_MASS_SHARE, "a drop of {smallest} of a full particle");
    let mut ids = p.id.clone();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), p.len());
    assert_eq!(damp.particles.len(), solids, "capillarity holds the water of a damp sponge");
}

/// A nearly saturated elastic porous blob on the floor; with `squeeze` a
/// kinematic plate comes down on it.
fn blob(squeeze: bool) -> Simulation {
    let plate = if squeeze {
        r#"
[[bodies]]
material = "steel"
motion = "kinematic"
velocity_m_s = [0.0, -0.1, 0.0]
shape = { box = { min = [-0.06, 0.13, -0.06], max = [0.18, 0.16, 0.18] } }
"#
    } else {
        ""
    };
    let text = format!(
        r#"
name = "t"
[solver]
particle_spacing_m = 0.02
[materials.water]
kind = "fluid"
speed_of_sound_m_s = 20.0
[materials.steel]
kind = "rigid"
rest_density_kg_m3 = 7800.0
[materials.foam]
kind = "elastic"
rest_density_kg_m3 = 300.0
[materials.foam.elastic_becker2009]
youngs_modulus_pa = 2e5
[materials.foam.porous_lenaerts2009]
permeability_m2 = 1e-9
initial_saturation = 0.95
effective_stress_factor = 0.0
[[bodies]]
material = "foam"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.12, 0.12, 0.12] }} }}
{plate}
[[colliders]]
plane = {{ point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }}
"#
    );
    crate::Scene::parse(&text, "t").unwrap().instantiate().unwrap()
}

#[test]
fn squeezing_a_wet_elastic_blob_presses_water_out() {
    let (mut pressed, mut resting) = (blob(true), blob(false));
    let (total, count) = (water_total(&pressed), pressed.particles.len());
    while pressed.time_s() < 0.3 {
        pressed.step().unwrap();
    }
    while resting.time_s() < 0.3 {
        resting.step().unwrap();
    }
    let free = |sim: &Simulation| sim.particles.free_fluid_mass_kg();
    assert!((water_total(&pressed) - total).abs() <= 1e-12 * total, "{total} → {}", water_total(&pressed));
    assert!(
        free(&pressed) > 0.05 * total && free(&pressed) > 5.0 * free(&resting).max(1e-9),
        "squeezed: {} kg out of {total} (resting: {} kg), {} new particles",
        free(&pressed),
        free(&resting),
        pressed.particles.len() - count
    );
}

#[test]
fn the_wetness_field_is_sampled_outside_every_surface_particle() {
    // Two 4 × 4 × 4 blocks at S = 0.5, one on the other: a 4 × 8 × 4 column of
    // 128 particles with a 2 × 6 × 2 core of 24 inside.
    let sim = blocks(0.0, 0.5, 0.5);
    let samples = wetness::surface_wetness(&sim.particles, &sim.materials);
    assert_eq!(samples.len(), 128 - 24);
    for s in &samples {
        assert!((s.wetness - 0.35).abs() < 1e-9 && (s.saturation - 0.5).abs() < 1e-9, "{s:?}");
        let own = sim.particles.x[s.particle];
        assert!(((s.x - own).norm() - sim.particles.h[s.particle] / 3.1).abs() < 1e-12, "half a spacing out");
    }
}

#[test]
fn a_saturated_sponge_on_the_floor_never_emits_into_it() {
    let floors = [
        "[[walls]]\ncontainer = { min = [0.0, 0.0, 0.0], max = [0.18, 0.2, 0.18], open_top = true }",
        "[[colliders]]\nplane = { point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }",
    ];
    for floor in floors {
        // Before walls and colliders counted as occupied, the tank's version
        // made a drop at y = −dx/2 after 1217 steps (measured).
        let mut sim = static_sponge(1.0, [[0.04, 0.0, 0.04], [0.14, 0.06, 0.14]], floor);
        let total = water_total(&sim);
        for _ in 0..1500 {
            sim.step().unwrap();
            let p = &sim.particles;
            let lowest = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid).map(|i| p.x[i].y).fold(1.0, Real::min);
            assert!(
                lowest >= 0.0,
                "{floor}: water made at y = {lowest} m, inside the floor (step {})",
                sim.step_count()
            );
        }
        assert!((water_total(&sim) - total).abs() <= 1e-13 * total, "{floor}: {total} → {}", water_total(&sim));
    }
}

/// The evaluation of the region between local sub-steps gives the fast
/// pairs' rates, the region's pore velocities and the fast particles' fill
/// rates a full one gives, bit for bit, on a sponge soaking up a pool (a
/// front, shrinking fluid).
#[test]
fn a_region_evaluation_gives_the_rates_of_a_full_one() {
    let text = crate::scene::builtin_text("porous_drop").unwrap();
    let mut sim = crate::Scene::parse_with_overrides(text, "porous_drop", &["solver.particle_spacing_m=0.04".into()])
        .unwrap()
        .instantiate()
        .unwrap();
    let mut compared = 0;
    for step in 1..=400 {
        sim.step().unwrap();
        let (ctx, _, behaviours) = sim.split();
        let Some(porous) = behaviours.iter_mut().find_map(|b| (**b).as_any_mut().downcast_mut::<PorousLenaerts2009>())
        else {
            panic!("porous_drop has porous flow")
        };
        let mut ctx = ctx;
        porous.prepare(&mut ctx);
        // An interval four times the shortest bound: some particles are fast.
        let bound = porous.sub_step_bound_s();
        if !bound.is_finite() {
            continue;
        }
        porous.mark_fast(4.0 * bound, &mut ctx);
        let (fast, region) = (porous.fast.clone(), porous.region.clone());
        let mut doomed = vec![false; ctx.particles.len()];
        porous.exchange_masses(0.5 * bound, &mut ctx, &mut doomed, local::Pairs::Fast { fast: &fast, region: &region });
        if porous.change.iter().all(|&c| c == 0.0) {
            continue;
        }
        porous.refresh_participants(&ctx, &region);
        porous.refresh_rates(&mut ctx, &fast, &region);
        let in_region = (porous.pair_rates.clone(), porous.pore_velocity.clone(), porous.max_fill_rate);
        porous.prepare(&mut ctx);
        let lists = ctx.neighbours;
        for &i in &region {
            let i = i as usize;
            assert_eq!(in_region.1[i], porous.pore_velocity[i], "pore velocity of {i}, step {}", step);
            for (k, &j) in lists.of(i).0.iter().enumerate() {
                if fast[i] || fast[j as usize] {
                    let (a, b) = (lists.per_slot(&in_region.0, i)[k], lists.per_slot(&porous.pair_rates, i)[k]);
                    assert!(a.out == b.out && a.inflow == b.inflow, "pair {i}–{j}, step {}", step);
                }
            }
        }
        let fill = region.iter().filter(|&&i| fast[i as usize]).map(|&i| porous.fill_rate(lists, i as usize));
        assert_eq!(in_region.2, fill.fold(0.0, Real::max), "step {}", step);
        compared += 1;
    }
    assert!(compared > 10, "only {compared} steps exchanged anything");
}
