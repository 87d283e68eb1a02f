//! Speed against error for every model with a reference (`soak bench --only
//! accuracy`). Each [`Study`] runs one model's reference problem at three
//! spacings; each run gives its errors against the reference and its cost in
//! wall seconds per simulated second. From the three runs [`PowerLaw`] fits
//! error ≈ C dx^p (p is the observed order of convergence) and cost ≈ K dx^−q,
//! and [`needed`] turns them into the spacing a target error asks for and
//! what that spacing costs.
//!
//! The runs are the validation cases' own runners at another spacing, so a
//! study measures what `soak validate` checks. Errors are relative (a share of
//! the reference), so that "10 %" means the same for every model; each
//! study's `errors` say what they are relative to.

use super::{
    absorption_sqrt_t, angle_of_repose, dam_break, floating, granular_collapse, heat_diffusion, hydrostatic, plate,
    porous_mass, sinking_box, CaseReport,
};
use soak_core::Real;
use std::time::Instant;

/// One run of a study at one spacing.
#[derive(Clone, Debug)]
pub struct Sample {
    pub spacing_m: Real,
    pub particles: usize,
    pub steps: u64,
    pub simulated_s: Real,
    pub wall_s: f64,
    /// Relative errors against the reference, in the study's `errors` order.
    pub errors: Vec<Real>,
    /// Further figures of the run (reported, not fitted).
    pub metrics: Vec<(String, Real)>,
}

impl Sample {
    pub fn wall_s_per_simulated_s(&self) -> f64 {
        self.wall_s / soak_core::real_to_f64(self.simulated_s)
    }

    pub fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_s
    }

    /// A validation case's run, with `errors` read from it.
    fn from_report(dx: Real, report: CaseReport, errors: Vec<Real>) -> Result<Self, String> {
        let simulated_s = report.simulated_s.ok_or_else(|| format!("{} reports no simulated time", report.name))?;
        Ok(Self {
            spacing_m: dx,
            particles: report.particles,
            steps: report.steps,
            simulated_s,
            wall_s: report.wall_s,
            errors,
            metrics: report.metrics,
        })
    }
}

/// One model's reference problem, run at three spacings.
pub struct Study {
    pub name: &'static str,
    /// The model, as a user would look it up.
    pub model: &'static str,
    /// Each error's key and what it is, relative to what (in [`Sample::errors`] order).
    pub errors: &'static [(&'static str, &'static str)],
    /// Coarsest first; the finest is the validation case's own where it has one.
    pub spacings_m: [Real; 3],
    run: fn(Real) -> Result<Sample, String>,
}

impl Study {
    pub fn run_at(&self, dx: Real) -> Result<Sample, String> {
        let sample = (self.run)(dx)?;
        if sample.errors.len() != self.errors.len() {
            return Err(format!(
                "{}: {} errors measured for {} declared",
                self.name,
                sample.errors.len(),
                self.errors.len()
            ));
        }
        Ok(sample)
    }
}

/// A metric of a case's report, or an error naming it.
fn metric(report: &CaseReport, name: &str) -> Result<Real, String> {
    report.metric(name).ok_or_else(|| format!("{} reports no {name}", report.name))
}

fn dam_break_with(solver: &str, dx: Real) -> Result<Sample, String> {
    let scene = dam_break::scene(dx, &[format!("solver.pressure=\"{solver}\"")]).map_err(|e| e.to_string())?;
    let run = dam_break::run(scene.instantiate().map_err(|e| e.to_string())?, dam_break::END_TIME_S)?;
    Ok(Sample {
        spacing_m: dx,
        particles: run.particles,
        steps: run.steps,
        simulated_s: run.simulated_s,
        wall_s: run.wall_s,
        errors: vec![run.rms_martin_moyce, run.rms_koshizuka_oka],
        metrics: vec![("escaped_particles".into(), run.escaped as Real), ("mean_dt_s".into(), run.mean_dt_s())],
    })
}

/// A case's run whose one error is its metric `name`.
fn one_metric(dx: Real, report: Result<CaseReport, String>, name: &str) -> Result<Sample, String> {
    let report = report?;
    let errors = vec![metric(&report, name)?];
    Sample::from_report(dx, report, errors)
}

/// The errors of the dam-break studies (both solvers).
const FRONT_ERRORS: &[(&str, &str)] = &[
    ("front_rms_mm", "surge front RMS vs Martin & Moyce 1952"),
    ("front_rms_ko", "surge front RMS vs Koshizuka & Oka 1996"),
];
/// The errors of the resting-column studies (both solvers).
const COLUMN_ERRORS: &[(&str, &str)] =
    &[("pressure_l2", "pressure L2 vs ρ0 g (H − y)"), ("surface_drift", "surface drift over 2 s / H")];

fn hydrostatic_with(run: fn(Real) -> Result<CaseReport, String>, dx: Real) -> Result<Sample, String> {
    let report = run(dx)?;
    let errors = vec![metric(&report, "pressure_rel_l2")?, metric(&report, "surface_drift_rel")?];
    Sample::from_report(dx, report, errors)
}

/// The runs of a collapse at aspect ratio 2, where Lube et al. give both the run-out and the height.
fn sand_collapse(dx: Real) -> Result<Sample, String> {
    const A: Real = 2.0;
    let start = Instant::now();
    let c = granular_collapse::run_collapse(&granular_collapse::collapse_scene(A, dx, false)?, A)?;
    let (runout, height) = (granular_collapse::lube_runout(A), granular_collapse::lube_height(A));
    Ok(Sample {
        spacing_m: dx,
        particles: c.particles,
        steps: c.steps,
        simulated_s: c.simulated_s,
        wall_s: start.elapsed().as_secs_f64(),
        errors: vec![(c.runout - runout).abs() / runout, (c.height - height).abs() / height],
        metrics: vec![
            ("runout_over_l0".into(), c.runout),
            ("height_over_l0".into(), c.height),
            ("stopped_s".into(), c.stopped_s),
        ],
    })
}

/// Every model with a reference, in the order the bench runs them.
pub const STUDIES: &[Study] = &[
    Study {
        name: "dam_break_dfsph",
        model: "fluid, DFSPH (Bender & Koschier 2017)",
        errors: FRONT_ERRORS,
        spacings_m: [0.05, 0.025, 0.0125],
        run: |dx| dam_break_with("dfsph_bender2017", dx),
    },
    Study {
        name: "dam_break_wcsph",
        model: "fluid, WCSPH (Becker & Teschner 2007, thesis 3.2)",
        errors: FRONT_ERRORS,
        spacings_m: [0.05, 0.025, 0.0125],
        run: |dx| dam_break_with("wcsph_becker2007", dx),
    },
    Study {
        name: "hydrostatic_dfsph",
        model: "fluid, DFSPH, at rest",
        errors: COLUMN_ERRORS,
        spacings_m: [0.05, 0.0354, hydrostatic::DEFAULT_SPACING_M],
        run: |dx| hydrostatic_with(hydrostatic::run_at, dx),
    },
    Study {
        name: "hydrostatic_wcsph",
        model: "fluid, WCSPH, at rest",
        errors: COLUMN_ERRORS,
        spacings_m: [0.05, 0.0354, hydrostatic::DEFAULT_SPACING_M],
        run: |dx| hydrostatic_with(hydrostatic::run_wcsph_at, dx),
    },
    Study {
        name: "plate_period",
        model: "elastic solid (Becker et al. 2009, thesis 4.2)",
        errors: &[("period", "period vs Gray et al. 2001's 2π/ω")],
        // 4, 6 and 8 particles through the 2 cm plate.
        spacings_m: [0.005, 0.02 / 6.0, 0.0025],
        run: |dx| one_metric(dx, plate::run_at(dx, 1.6), "period_rel_error"),
    },
    Study {
        name: "floating_draft",
        model: "rigid body in fluid (thesis 4.3)",
        errors: &[("draft", "submerged fraction vs Archimedes ρb/ρf (worst of two boxes)")],
        // 4, 6 and 8 particles along the 16 cm box.
        spacings_m: [0.04, 0.16 / 6.0, 0.02],
        run: |dx| one_metric(dx, floating::run_at(dx), "draft_rel_error"),
    },
    Study {
        name: "sinking_box_rest",
        model: "rigid body on a floor, under fluid (thesis 4.3)",
        errors: &[("rest_height", "resting centre height vs half the brick's height")],
        // 3, 4 and 5 particles up the 10 cm brick.
        spacings_m: [0.1 / 3.0, 0.025, 0.02],
        run: |dx| {
            let report = sinking_box::run_with(&[super::spacing_override(dx)])?;
            let half = 0.5 * sinking_box::BRICK_HEIGHT_M;
            let errors = vec![metric(&report, "centre_height_error_abs_m")? / half];
            Sample::from_report(dx, report, errors)
        },
    },
    Study {
        name: "absorption_front",
        model: "porous flow (thesis 6.3–6.4)",
        errors: &[
            ("exponent", "exponent of absorbed mass ∝ t^n vs ½"),
            ("prefactor", "prefactor vs the sharp Darcy (Washburn) front"),
        ],
        spacings_m: [0.02, 0.0141, absorption_sqrt_t::DEFAULT_SPACING_M],
        run: |dx| {
            let report = absorption_sqrt_t::run_at(dx)?;
            let errors =
                vec![metric(&report, "exponent_error")? / 0.5, (metric(&report, "prefactor_ratio")? - 1.0).abs()];
            Sample::from_report(dx, report, errors)
        },
    },
    Study {
        name: "porous_mass_drift",
        model: "porous flow, mass (thesis 6.4)",
        errors: &[("mass_drift", "largest |M(t) − M(0)|/M(0) of free + absorbed water over 10⁴ steps")],
        spacings_m: [0.04, 0.0283, 0.02],
        run: |dx| one_metric(dx, porous_mass::run_at(dx), "mass_drift_rel"),
    },
    Study {
        name: "sand_collapse",
        model: "sand (Zhu & Bridson 2005, thesis 5)",
        errors: &[
            ("runout", "run-out (L∞ − L0)/L0 at a = 2 vs Lube et al. 2005"),
            ("height", "final height H∞/L0 at a = 2 vs Lube et al. 2005"),
        ],
        spacings_m: [0.01, 0.0075, 0.005],
        run: sand_collapse,
    },
    Study {
        name: "angle_of_repose",
        model: "sand, at rest (thesis 5)",
        errors: &[("slope", "flank slope vs the friction angle (worst of 25° and 35°)")],
        spacings_m: [0.0125, 0.01, angle_of_repose::DEFAULT_SPACING_M],
        run: |dx| {
            let report = angle_of_repose::run_at(dx)?;
            let errors = vec![angle_of_repose::ANGLES_DEG
                .iter()
                .map(|phi| Ok((metric(&report, &format!("slope_deg_phi{phi}"))? - phi).abs() / phi))
                .collect::<Result<Vec<Real>, String>>()?
                .into_iter()
                .fold(0.0, Real::max)];
            Sample::from_report(dx, report, errors)
        },
    },
    Study {
        name: "heat_profile",
        model: "heat conduction (Cleary & Monaghan 1999, thesis 7)",
        errors: &[("profile_l2", "temperature profile L2 vs erfc (worst of 0.5, 1, 2 s)")],
        // 5, 6 and 9 particles across the 9 cm slab.
        spacings_m: [0.018, 0.015, heat_diffusion::DEFAULT_SPACING_M],
        run: |dx| one_metric(dx, heat_diffusion::run_at(dx), "profile_rel_l2"),
    },
];

/// Looks up the study `name`.
pub fn find_study(name: &str) -> Result<&'static Study, String> {
    STUDIES.iter().find(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = STUDIES.iter().map(|s| s.name).collect();
        format!("unknown accuracy study \"{name}\"; the studies are: {}", names.join(", "))
    })
}

/// y = coefficient · x^exponent, fitted by least squares in log–log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLaw {
    pub coefficient: Real,
    pub exponent: Real,
}

impl PowerLaw {
    /// The fit through the points with x, y > 0; `None` with fewer than two
    /// such points or a single x.
    pub fn fit(points: &[(Real, Real)]) -> Option<Self> {
        let logs: Vec<(Real, Real)> = points
            .iter()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
            .map(|(x, y)| (x.ln(), y.ln()))
            .collect();
        let n = logs.len() as Real;
        if logs.len() < 2 {
            return None;
        }
        let (mx, my) = logs.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
        let (sxy, sxx) = logs.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + (x - mx) * (y - my), b + (x - mx).powi(2)));
        (sxx > 0.0).then(|| {
            let exponent = sxy / sxx;
            Self { coefficient: (my - exponent * mx).exp(), exponent }
        })
    }

    pub fn at(&self, x: Real) -> Real {
        self.coefficient * x.powf(self.exponent)
    }

    /// The x where the law reaches y.
    pub fn solve(&self, y: Real) -> Option<Real> {
        (self.exponent != 0.0 && y > 0.0).then(|| (y / self.coefficient).powf(1.0 / self.exponent))
    }
}

/// Below this observed order an error is taken as not falling with the spacing.
pub const MIN_CONVERGING_ORDER: Real = 0.5;

/// The spacing a target error asks for, and its cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Needed {
    /// Met at a measured spacing (the coarsest from which every finer one meets it too).
    Measured { spacing_m: Real, wall_s_per_simulated_s: f64, particles: usize },
    /// Extrapolated along the fitted laws.
    Extrapolated { spacing_m: Real, wall_s_per_simulated_s: f64, particles: f64 },
    /// Not met, and the error does not fall steadily with the spacing: it
    /// grows somewhere from a coarser run to a finer one, or its order is
    /// below [`MIN_CONVERGING_ORDER`] (an extrapolation would be a guess).
    NotConverging,
}

/// What `samples` (any order) say about reaching `target` in error `k`.
pub fn needed(samples: &[Sample], k: usize, target: Real) -> Needed {
    let mut by_spacing: Vec<&Sample> = samples.iter().collect();
    by_spacing.sort_by(|a, b| a.spacing_m.total_cmp(&b.spacing_m));
    // Finest first: extend while every finer run meets the target.
    let met = by_spacing.iter().take_while(|s| s.errors[k].is_finite() && s.errors[k] <= target).last();
    if let Some(s) = met {
        return Needed::Measured {
            spacing_m: s.spacing_m,
            wall_s_per_simulated_s: s.wall_s_per_simulated_s(),
            particles: s.particles,
        };
    }
    // Finest first, so a steady fall is an error that grows along the list.
    let falls_steadily = by_spacing.windows(2).all(|w| w[0].errors[k] < w[1].errors[k]);
    if !falls_steadily {
        return Needed::NotConverging;
    }
    let error = PowerLaw::fit(&samples.iter().map(|s| (s.spacing_m, s.errors[k])).collect::<Vec<_>>());
    let cost =
        PowerLaw::fit(&samples.iter().map(|s| (s.spacing_m, s.wall_s_per_simulated_s() as Real)).collect::<Vec<_>>());
    let particles = PowerLaw::fit(&samples.iter().map(|s| (s.spacing_m, s.particles as Real)).collect::<Vec<_>>());
    match (error, cost, particles) {
        (Some(e), Some(c), Some(n)) if e.exponent >= MIN_CONVERGING_ORDER => match e.solve(target) {
            Some(dx) => Needed::Extrapolated {
                spacing_m: dx,
                wall_s_per_simulated_s: soak_core::real_to_f64(c.at(dx)),
                particles: soak_core::real_to_f64(n.at(dx)),
            },
            None => Needed::NotConverging,
        },
        _ => Needed::NotConverging,
    }
}

/// The observed order of error `k` (the fitted exponent of error against spacing).
pub fn observed_order(samples: &[Sample], k: usize) -> Option<Real> {
    PowerLaw::fit(&samples.iter().map(|s| (s.spacing_m, s.errors[k])).collect::<Vec<_>>()).map(|l| l.exponent)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(dx: Real, error: Real) -> Sample {
        Sample {
            spacing_m: dx,
            particles: (1.0 / (dx * dx * dx)) as usize,
            steps: 100,
            simulated_s: 1.0,
            wall_s: 1e-3 / (dx * dx * dx * dx),
            errors: vec![error],
            metrics: Vec::new(),
        }
    }

    #[test]
    fn a_power_law_is_recovered_and_solved() {
        let points: Vec<(Real, Real)> = [0.1, 0.05, 0.025].iter().map(|&x| (x, 3.0 * x * x)).collect();
        let law = PowerLaw::fit(&points).unwrap();
        assert!((law.exponent - 2.0).abs() < 1e-9 && (law.coefficient - 3.0).abs() < 1e-9);
        assert!((law.solve(3.0 * 0.01 * 0.01).unwrap() - 0.01).abs() < 1e-9);
        assert!(PowerLaw::fit(&[(0.1, 1.0), (0.1, 2.0)]).is_none());
        assert!(PowerLaw::fit(&[(0.1, 0.0), (0.05, 1.0)]).is_none());
    }

    #[test]
    fn a_first_order_error_is_extrapolated_with_its_cost() {
        let samples: Vec<Sample> = [0.04, 0.02, 0.01].iter().map(|&dx| sample(dx, 4.0 * dx)).collect();
        assert_eq!(observed_order(&samples, 0).map(|p| (p * 1e6).round() / 1e6), Some(1.0));
        let Needed::Extrapolated { spacing_m, wall_s_per_simulated_s, .. } = needed(&samples, 0, 0.02) else {
            panic!("4 % at the finest: 2 % is extrapolated")
        };
        assert!((spacing_m - 0.005).abs() < 1e-9);
        assert!((wall_s_per_simulated_s - 1e-3 / 0.005f64.powi(4)).abs() / wall_s_per_simulated_s < 1e-6);
        // 10 % is met from 0.02 down, not at 0.04 (16 %).
        assert!(matches!(needed(&samples, 0, 0.1), Needed::Measured { spacing_m, .. } if spacing_m == 0.02));
    }

    #[test]
    fn an_error_that_does_not_fall_is_not_extrapolated() {
        let samples: Vec<Sample> = [0.04, 0.02, 0.01].iter().map(|&dx| sample(dx, 0.2)).collect();
        assert_eq!(needed(&samples, 0, 0.1), Needed::NotConverging);
        // One finer run outside the target: the coarser ones that meet it do not count.
        let mixed = vec![sample(0.04, 0.05), sample(0.02, 0.05), sample(0.01, 0.2)];
        assert_eq!(needed(&mixed, 0, 0.1), Needed::NotConverging);
        // An error that falls on the whole but not steadily is not extrapolated.
        let noisy = vec![sample(0.04, 0.3), sample(0.02, 0.5), sample(0.01, 0.2)];
        assert_eq!(needed(&noisy, 0, 0.1), Needed::NotConverging);
    }

    #[test]
    fn every_study_declares_its_errors_and_coarsest_first_spacings() {
        for s in STUDIES {
            assert!(!s.errors.is_empty(), "{}", s.name);
            assert!(s.spacings_m.windows(2).all(|w| w[0] > w[1]), "{}: {:?}", s.name, s.spacings_m);
        }
        assert!(find_study("no_such").err().is_some_and(|e| e.contains("heat_profile")));
    }
}
