//! A split run gives the bits of the whole: the dam break (WCSPH) on one
//! rank, and on two and three ranks as threads ([`ThreadExchange`]).

use super::ThreadExchange;
use crate::scene::Scene;
use crate::{Real, Simulation, Vec3};

const STEPS: usize = 200;

/// The dam break at 0.05 m with the pressure solver `solver` (its own, DFSPH, by default).
fn dam_break(solver: Option<&str>) -> Simulation {
    let text = crate::scene::builtin_text("dam_break").expect("built-in");
    let mut overrides = vec!["solver.particle_spacing_m=0.05".to_string()];
    overrides.extend(solver.map(|s| format!("solver.pressure=\"{s}\"")));
    Scene::parse_with_overrides(text, "dam_break", &overrides).unwrap().instantiate().unwrap()
}

/// Positions by id after `STEPS` steps, and the number of times the lists were rebuilt.
fn run(solver: Option<&'static str>, ranks: Option<usize>) -> (Vec<Vec3>, u64) {
    match ranks {
        None => {
            let mut sim = dam_break(solver);
            for _ in 0..STEPS {
                sim.step().unwrap();
            }
            (sim.particles.positions_by_id(), sim.neighbour_rebuilds())
        }
        Some(n) => {
            let handles: Vec<_> = ThreadExchange::group(n)
                .into_iter()
                .map(|exchange| {
                    std::thread::spawn(move || {
                        let mut sim = dam_break(solver).decompose(Box::new(exchange)).unwrap();
                        // The cuts move at every rebuild: who owns a particle must not change its bits.
                        sim.decomposition_mut().unwrap().set_balance_limit(0.0);
                        let first_cuts = sim.decomposition().unwrap().slabs.cuts.clone();
                        for _ in 0..STEPS {
                            sim.step().unwrap();
                        }
                        let traffic = sim.decomposition().unwrap().traffic();
                        assert!(traffic.rebalances > 1);
                        assert_ne!(sim.decomposition().unwrap().slabs.cuts, first_cuts, "the cuts never moved");
                        let all = sim.gather_particles().unwrap();
                        (all.map(|p| p.positions_by_id()), sim.neighbour_rebuilds(), traffic)
                    })
                })
                .collect();
            let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
            assert!(results.iter().all(|r| r.2.ghosts > 0 && r.2.owned > 0), "every rank holds a share and a halo");
            let rebuilds = results[0].1;
            (results.into_iter().find_map(|r| r.0).expect("rank 0 gathers"), rebuilds)
        }
    }
}

fn same_bits(a: &[Vec3], b: &[Vec3]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (0..3).all(|k| p[k].to_bits() == q[k].to_bits()))
}

fn split_runs_match(solver: Option<&'static str>) {
    let (whole, rebuilds) = run(solver, None);
    assert!(rebuilds > 1, "the lists must be rebuilt during the run, so that particles migrate");
    for ranks in [2, 3, 4] {
        let (split, split_rebuilds) = run(solver, Some(ranks));
        assert_eq!(split_rebuilds, rebuilds, "{solver:?}, {ranks} ranks rebuilt the lists at other steps");
        let worst = whole.iter().zip(&split).map(|(a, b)| (a - b).norm()).fold(0.0 as Real, Real::max);
        assert!(same_bits(&whole, &split), "{solver:?}, {ranks} ranks: positions differ by up to {worst:e} m");
    }
}

#[test]
fn a_split_dam_break_moves_every_particle_to_the_same_bits() {
    split_runs_match(Some("wcsph_becker2007"));
}

#[test]
fn a_split_dam_break_with_dfsph_moves_every_particle_to_the_same_bits() {
    split_runs_match(None);
}

#[test]
fn what_does_not_split_yet_is_refused_with_the_reason() {
    let text = crate::scene::builtin_text("jet_into_tank").expect("built-in");
    let jet = Scene::parse(text, "jet_into_tank").unwrap().instantiate().unwrap();
    let exchange = ThreadExchange::group(1).pop().unwrap();
    let e = jet.decompose(Box::new(exchange)).err().expect("refused");
    assert!(e.contains("emitters"), "{e}");
    let text = crate::scene::builtin_text("boxes_in_tank").expect("built-in");
    let rigid = Scene::parse_with_overrides(text, "boxes_in_tank", &["solver.pressure=\"wcsph_becker2007\"".into()]);
    let e = rigid.unwrap().instantiate().unwrap().decompose(Box::new(ThreadExchange::group(1).pop().unwrap()));
    assert!(e.err().expect("refused").contains("rigid_bodies_baraff1997"));
}
