//! A split run gives the bits of the whole: the dam break (WCSPH) on one
//! rank, and on two and three ranks as threads ([`ThreadExchange`]).

use super::ThreadExchange;
use crate::scene::Scene;
use crate::{Real, Simulation, Vec3};

const STEPS: usize = 200;

/// A built-in scene at a coarse spacing, with the pressure solver `solver` (its own by default).
#[derive(Clone, Copy, Debug)]
struct Case {
    scene: &'static str,
    spacing_m: Real,
    solver: Option<&'static str>,
}

impl Case {
    fn build(self) -> Simulation {
        let text = crate::scene::builtin_text(self.scene).expect("built-in");
        let mut overrides = vec![format!("solver.particle_spacing_m={}", self.spacing_m)];
        overrides.extend(self.solver.map(|s| format!("solver.pressure=\"{s}\"")));
        Scene::parse_with_overrides(text, self.scene, &overrides).unwrap().instantiate().unwrap()
    }
}

const DAM_BREAK: Case = Case { scene: "dam_break", spacing_m: 0.05, solver: None };

/// Positions by id after `STEPS` steps, and the number of times the lists were rebuilt.
fn run(case: Case, ranks: Option<usize>) -> (Vec<Vec3>, u64) {
    match ranks {
        None => {
            let mut sim = case.build();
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
                        let mut sim = case.build().decompose(Box::new(exchange)).unwrap();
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

fn split_runs_match(case: Case) {
    let (whole, rebuilds) = run(case, None);
    assert!(rebuilds > 1, "the lists must be rebuilt during the run, so that particles migrate");
    for ranks in [2, 3, 4] {
        let (split, split_rebuilds) = run(case, Some(ranks));
        assert_eq!(split_rebuilds, rebuilds, "{case:?}, {ranks} ranks rebuilt the lists at other steps");
        let worst = whole.iter().zip(&split).map(|(a, b)| (a - b).norm()).fold(0.0 as Real, Real::max);
        assert!(same_bits(&whole, &split), "{case:?}, {ranks} ranks: positions differ by up to {worst:e} m");
    }
}

#[test]
fn a_split_dam_break_moves_every_particle_to_the_same_bits() {
    split_runs_match(Case { solver: Some("wcsph_becker2007"), ..DAM_BREAK });
}

#[test]
fn a_split_dam_break_with_dfsph_moves_every_particle_to_the_same_bits() {
    split_runs_match(DAM_BREAK);
}

#[test]
fn split_rigid_bodies_falling_into_water_move_to_the_same_bits() {
    split_runs_match(Case { scene: "boxes_in_tank", spacing_m: 0.04, solver: None });
}

#[test]
fn what_does_not_split_yet_is_refused_with_the_reason() {
    let text = crate::scene::builtin_text("jet_into_tank").expect("built-in");
    let jet = Scene::parse(text, "jet_into_tank").unwrap().instantiate().unwrap();
    let exchange = ThreadExchange::group(1).pop().unwrap();
    let e = jet.decompose(Box::new(exchange)).err().expect("refused");
    assert!(e.contains("emitters"), "{e}");
    let text = crate::scene::builtin_text("porous_box_sinks").expect("built-in");
    let porous = Scene::parse(text, "porous_box_sinks").unwrap().instantiate().unwrap();
    let e = porous.decompose(Box::new(ThreadExchange::group(1).pop().unwrap()));
    assert!(e.err().expect("refused").contains("porous_lenaerts2009"));
}
