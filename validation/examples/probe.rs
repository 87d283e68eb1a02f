//! `probe SCENE T [name=value…]`: runs a built-in scene for T s and prints, every 0.1 s,
//! the particles per material, the highest particle, the fastest speed, the
//! mechanical energy and the water mass. `PROBE_FASTEST=1` prints the fastest
//! particle and the highest sand; `PROBE_KICKS=DV` every particle whose velocity
//! changes by more than DV m/s in a step; `PROBE_TRACK=ID` the particle ID every step; `PROBE_ESCAPES=1` sand leaving its container; `PROBE_BOXES=1` each material's
//! bounding box and centre.
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().expect("scene");
    let end: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let file = std::fs::read_to_string(name).ok();
    let text = file.as_deref().or_else(|| soak_core::scene::builtin_text(name)).expect("built-in scene or file");
    let overrides: Vec<String> = args.iter().skip(2).cloned().collect();
    let scene = soak_core::scene::Scene::parse_with_overrides(text, name, &overrides).expect("scene");
    let mut sim = scene.instantiate().expect("instantiate");
    let t = std::time::Instant::now();
    let mut next = 0.0;
    // PROBE_KICKS=DV prints every particle whose speed changes by more than DV m/s in one step.
    let kick: Option<f64> = std::env::var("PROBE_KICKS").ok().and_then(|v| v.parse().ok());
    // PROBE_ESCAPES=1 prints sand as it leaves its container (granular_stability's test).
    let escapes = std::env::var("PROBE_ESCAPES").is_ok();
    let mut ever_out = Vec::new();
    // PROBE_TRACK=ID prints that particle every step.
    let track: Option<u32> = std::env::var("PROBE_TRACK").ok().and_then(|v| v.parse().ok());
    let mut before: std::collections::HashMap<u32, soak_core::Vec3> = Default::default();
    while sim.time_s() < end {
        if kick.is_some() {
            before = (0..sim.particles.len()).map(|i| (sim.particles.id[i], sim.particles.v[i])).collect();
        }
        if let Err(e) = sim.step() {
            println!("error: {e}");
            break;
        }
        if let Some(limit) = kick {
            print_kicks(&sim, &before, limit);
        }
        if let Some(id) = track {
            print_track(&sim, id);
        }
        if escapes {
            let before = ever_out.iter().filter(|&&o| o).count();
            soak_validation::granular_stability::mark_escaped(&sim, &scene, &mut ever_out);
            if ever_out.iter().filter(|&&o| o).count() > before {
                let p = &sim.particles;
                for i in (0..p.len()).filter(|&i| ever_out.get(p.id[i] as usize) == Some(&true)) {
                    println!(
                        "  escaped by t={:.4}: id {} x {:.3?} v {:.2?}",
                        sim.time_s(),
                        p.id[i],
                        p.x[i].as_slice(),
                        p.v[i].as_slice()
                    );
                }
            }
        }
        if sim.time_s() >= next {
            next += 0.1;
            let d = sim.diagnostics();
            let top = sim.particles.x.iter().map(|x| x.y).fold(0.0, f64::max);
            let p = &sim.particles;
            let sand_top = (0..p.len())
                .filter(|&i| p.phase[i] == soak_core::Phase::Granular)
                .map(|i| p.x[i].y)
                .fold(0.0, f64::max);
            let fastest = (0..sim.particles.len())
                .max_by(|&a, &b| sim.particles.v[a].norm().total_cmp(&sim.particles.v[b].norm()))
                .unwrap_or(0);
            let p = &sim.particles;
            if std::env::var("PROBE_BOXES").is_ok() {
                print_boxes(&sim);
            }
            if std::env::var("PROBE_FASTEST").is_ok() {
                let highest_sand = (0..p.len())
                    .filter(|&i| p.phase[i] == soak_core::Phase::Granular)
                    .max_by(|&a, &b| p.x[a].y.total_cmp(&p.x[b].y));
                for (what, i) in [("fastest", Some(fastest)), ("highest sand", highest_sand)] {
                    let Some(i) = i else { continue };
                    println!(
                        "  {what}: id {} material {} mass {:.2e} h {:.2e} x {:.3?} v {:.2?} rho {:.0} p {:.0}",
                        p.id[i],
                        p.material[i],
                        p.mass[i],
                        p.h[i],
                        p.x[i].as_slice(),
                        p.v[i].as_slice(),
                        p.density[i],
                        p.pressure[i]
                    );
                }
            }
            println!(
                "t={:.2} n={:?} top={:.3} sand_top={sand_top:.3} vmax={:.2} E={:.3}J water={:.6e} dt={:.1e} wall={:.1}s",
                sim.time_s(),
                d.particles_per_material,
                top,
                d.max_speed_m_s,
                d.kinetic_energy_j + d.potential_energy_j,
                d.fluid_mass_kg + d.absorbed_mass_kg,
                d.dt_s,
                t.elapsed().as_secs_f64()
            );
        }
    }
}

/// Every particle whose velocity changed by more than `limit` this step, with its nearest neighbour.
fn print_kicks(sim: &soak_core::Simulation, before: &std::collections::HashMap<u32, soak_core::Vec3>, limit: f64) {
    let p = &sim.particles;
    for i in 0..p.len() {
        let Some(old) = before.get(&p.id[i]) else { continue };
        let dv = (p.v[i] - old).norm();
        if dv <= limit {
            continue;
        }
        let nearest = (0..p.len())
            .filter(|&j| j != i)
            .min_by(|&a, &b| (p.x[a] - p.x[i]).norm().total_cmp(&(p.x[b] - p.x[i]).norm()))
            .unwrap_or(i);
        let count = (0..p.len()).filter(|&j| j != i && (p.x[j] - p.x[i]).norm() < p.h[i].max(p.h[j])).count();
        println!(
            "  kick t={:.5} dv={dv:.2} |v|={:.2} id {} {:?} m {:.2e} h {:.2e} rho {:.0} p {:.0} x {:.3?} n={count} nearest {:?} m {:.2e} at {:.2e} rho {:.0} p {:.0}",
            sim.time_s(),
            p.v[i].norm(),
            p.id[i],
            p.phase[i],
            p.mass[i],
            p.h[i],
            p.density[i],
            p.pressure[i],
            p.x[i].as_slice(),
            p.phase[nearest],
            p.mass[nearest],
            (p.x[nearest] - p.x[i]).norm(),
            p.density[nearest],
            p.pressure[nearest],
        );
    }
}

/// The particle `id` this step: where it is, how fast, its density, pressure and neighbour count.
fn print_track(sim: &soak_core::Simulation, id: u32) {
    let p = &sim.particles;
    let Some(i) = (0..p.len()).find(|&i| p.id[i] == id) else { return };
    let count = (0..p.len()).filter(|&j| j != i && (p.x[j] - p.x[i]).norm() < p.h[i].max(p.h[j])).count();
    println!(
        "  track t={:.5} x {:.4?} v {:.3?} rho {:.0} p {:.0} a {:.1?} n={count}",
        sim.time_s(),
        p.x[i].as_slice(),
        p.v[i].as_slice(),
        p.density[i],
        p.pressure[i],
        p.a[i].as_slice()
    );
    if p.a[i].norm() > 100.0 {
        for j in (0..p.len()).filter(|&j| j != i && (p.x[j] - p.x[i]).norm() < p.h[i].max(p.h[j])) {
            println!(
                "    neighbour id {} {:?} at {:.4?} v {:.3?} rho {:.0} p {:.0}",
                p.id[j],
                p.phase[j],
                (p.x[j] - p.x[i]).as_slice(),
                p.v[j].as_slice(),
                p.density[j],
                p.pressure[j]
            );
        }
    }
}

/// Each material's bounding box and centre of mass.
fn print_boxes(sim: &soak_core::Simulation) {
    let p = &sim.particles;
    for (m, material) in sim.materials.iter().enumerate() {
        let members: Vec<usize> = (0..p.len()).filter(|&i| p.material[i] as usize == m).collect();
        if members.is_empty() {
            continue;
        }
        let (mut lo, mut hi) = (p.x[members[0]], p.x[members[0]]);
        let mut centre = soak_core::Vec3::zeros();
        for &i in &members {
            lo = lo.inf(&p.x[i]);
            hi = hi.sup(&p.x[i]);
            centre += p.x[i] / members.len() as f64;
        }
        println!(
            "  {}: {} particles, box {:.3?} – {:.3?}, centre {:.3?}",
            material.name,
            members.len(),
            lo.as_slice(),
            hi.as_slice(),
            centre.as_slice()
        );
    }
}
