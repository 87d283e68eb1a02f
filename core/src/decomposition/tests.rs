//! A split run gives the bits of the whole: scenes on one rank, and on two,
//! three and four ranks as threads ([`ThreadExchange`]), the cuts moving
//! during the run by measured time or pseudo-randomly at every step.

use super::ThreadExchange;
use crate::scene::Scene;
use crate::{Real, Simulation, Vec3};

/// A built-in scene at a coarse spacing, with the pressure solver `solver` (its own by default).
#[derive(Clone, Copy, Debug)]
struct Case {
    /// A built-in scene's name, or a scene's text.
    scene: &'static str,
    spacing_m: Real,
    solver: Option<&'static str>,
    /// Further scene overrides.
    overrides: &'static [&'static str],
    steps: usize,
    cuts: Cuts,
}

/// How the cuts move during a split run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cuts {
    /// By the ranks' measured time, at every rebuild (they differ from run to run).
    Balanced,
    /// Pseudo-randomly at every step, the same in every run ([`jitter`]).
    Jittered,
}

impl Case {
    /// The scene's name, for messages.
    fn label(&self) -> &'static str {
        if crate::scene::builtin_text(self.scene).is_some() {
            self.scene
        } else {
            "the test's scene"
        }
    }

    fn build(self) -> Simulation {
        let text = crate::scene::builtin_text(self.scene).unwrap_or(self.scene);
        let mut overrides = vec![format!("solver.particle_spacing_m={}", self.spacing_m)];
        overrides.extend(self.solver.map(|s| format!("solver.pressure=\"{s}\"")));
        overrides.extend(self.overrides.iter().map(|o| o.to_string()));
        Scene::parse_with_overrides(text, self.label(), &overrides).unwrap().instantiate().unwrap()
    }
}

const DAM_BREAK: Case =
    Case { scene: "dam_break", spacing_m: 0.05, solver: None, overrides: &[], steps: 200, cuts: Cuts::Jittered };

/// What a run ends with: positions and masses by id (NaN for ids no
/// particle has), the particle count and the lists' rebuilds.
#[derive(Debug)]
struct Outcome {
    positions: Vec<Vec3>,
    masses: Vec<Real>,
    particles: usize,
    rebuilds: u64,
}

impl Outcome {
    fn of(p: &crate::particles::Particles, rebuilds: u64) -> Self {
        let mut masses = vec![Real::NAN; p.next_id() as usize];
        for (k, &id) in p.id.iter().enumerate() {
            masses[id as usize] = p.mass[k];
        }
        Outcome { positions: p.positions_by_id(), masses, particles: p.len(), rebuilds }
    }
}

/// The cuts `first` moved by up to 0.4 of the narrowest slab each way, the
/// same on every rank and in every run (a hash of `step`).
fn jitter(first: &[Real], step: usize) -> Vec<Real> {
    let widths = first.windows(2).map(|w| w[1] - w[0]);
    let narrowest = widths.fold(if first.len() > 1 { Real::INFINITY } else { 0.2 }, Real::min);
    let unit = |k: u64| ((k.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40) as Real / (1u64 << 24) as Real) * 2.0 - 1.0;
    first.iter().enumerate().map(|(k, c)| c + 0.4 * narrowest * unit((step * 31 + k) as u64 + 1)).collect()
}

fn run(case: Case, ranks: Option<usize>) -> Outcome {
    match ranks {
        None => {
            let mut sim = case.build();
            for _ in 0..case.steps {
                sim.step().unwrap();
            }
            Outcome::of(&sim.particles, sim.neighbour_rebuilds())
        }
        Some(n) => {
            let handles: Vec<_> = ThreadExchange::group(n)
                .into_iter()
                .map(|exchange| {
                    std::thread::spawn(move || {
                        let mut sim = case.build().decompose(Box::new(exchange)).unwrap();
                        // The cuts move at every rebuild: who owns a particle must not change its bits.
                        let jittered = case.cuts == Cuts::Jittered;
                        sim.decomposition_mut().unwrap().set_balance_limit(if jittered { f64::INFINITY } else { 0.0 });
                        let first_cuts = sim.decomposition().unwrap().slabs.cuts.clone();
                        for step in 0..case.steps {
                            if jittered {
                                sim.decomposition_mut().unwrap().slabs.cuts = jitter(&first_cuts, step);
                            }
                            sim.step().unwrap();
                        }
                        let traffic = sim.decomposition().unwrap().traffic();
                        assert!(jittered || traffic.rebalances > 1);
                        assert_ne!(sim.decomposition().unwrap().slabs.cuts, first_cuts, "the cuts never moved");
                        let all = sim.gather_particles().unwrap();
                        (all.map(|p| Outcome::of(&p, sim.neighbour_rebuilds())), traffic)
                    })
                })
                .collect();
            let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
            assert!(results.iter().all(|r| r.1.ghosts > 0 && r.1.owned > 0), "every rank holds a share and a halo");
            results.into_iter().find_map(|r| r.0).expect("rank 0 gathers")
        }
    }
}

fn same_bits(a: &[Vec3], b: &[Vec3]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| (0..3).all(|k| p[k].to_bits() == q[k].to_bits()))
}

/// Runs `case` whole and on 2, 3 and 4 ranks; returns the whole run.
fn split_runs_match(case: Case) -> Outcome {
    let whole = run(case, None);
    assert!(whole.rebuilds > 1, "the lists must be rebuilt during the run, so that particles migrate");
    for ranks in [2, 3, 4] {
        let split = run(case, Some(ranks));
        assert_eq!(split.rebuilds, whole.rebuilds, "{}, {ranks} ranks rebuilt the lists at other steps", case.label());
        assert_eq!(split.particles, whole.particles, "{}, {ranks} ranks", case.label());
        let worst = whole.positions.iter().zip(&split.positions).map(|(a, b)| (a - b).norm()).fold(0.0, Real::max);
        assert!(
            same_bits(&whole.positions, &split.positions),
            "{}, {ranks} ranks: positions differ by up to {worst:e} m",
            case.label()
        );
        let same_masses = whole.masses.len() == split.masses.len()
            && whole.masses.iter().zip(&split.masses).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same_masses, "{}, {ranks} ranks: the masses differ", case.label());
    }
    whole
}

#[test]
fn a_split_dam_break_moves_every_particle_to_the_same_bits() {
    split_runs_match(Case { solver: Some("wcsph_becker2007"), cuts: Cuts::Balanced, ..DAM_BREAK });
}

#[test]
fn a_split_dam_break_with_dfsph_moves_every_particle_to_the_same_bits() {
    split_runs_match(DAM_BREAK);
}

#[test]
fn split_rigid_bodies_falling_into_water_move_to_the_same_bits() {
    split_runs_match(Case { scene: "boxes_in_tank", spacing_m: 0.04, ..DAM_BREAK });
}

#[test]
fn what_does_not_split_yet_is_refused_with_the_reason() {
    let text = crate::scene::builtin_text("jet_into_tank").expect("built-in");
    let jet = Scene::parse(text, "jet_into_tank").unwrap().instantiate().unwrap();
    let exchange = ThreadExchange::group(1).pop().unwrap();
    let e = jet.decompose(Box::new(exchange)).err().expect("refused");
    assert!(e.contains("emitters"), "{e}");
    let text = crate::scene::builtin_text("sand_collapse").expect("built-in");
    let sand = Scene::parse(text, "sand_collapse").unwrap().instantiate().unwrap();
    let e = sand.decompose(Box::new(ThreadExchange::group(1).pop().unwrap()));
    assert!(e.err().expect("refused").contains("sand_zhu2005"));
}

/// Porous flow both ways across the cuts (the slabs run along x): a dry
/// porous box floats in a tank, absorbs water and sinks; a soaked static
/// one hangs above the water and drips into it.
const SOAKING_AND_DRIPPING: &str = include_str!("soaking_and_dripping.toml");

#[test]
fn split_porous_flow_soaks_drips_and_sinks_to_the_same_bits() {
    let case = Case { scene: SOAKING_AND_DRIPPING, spacing_m: 0.04, steps: 300, ..DAM_BREAK };
    let built = case.build().particles.len();
    let whole = split_runs_match(case);
    // In 300 steps the soaked box made 16 drops, and 16 fluid particles went
    // (absorbed by the dry box or merged; measured).
    let made = whole.masses.len() - built;
    assert!(made > 0, "the soaked box made no drop");
    assert!(whole.particles < built + made, "no fluid particle was absorbed or merged");
}
