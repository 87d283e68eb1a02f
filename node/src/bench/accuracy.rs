//! `soak bench --only accuracy`: every model's error against its reference at
//! three spacings, with the wall time per simulated second beside each, the
//! observed order of convergence and the spacing (and cost) that 10 % and 3 %
//! error ask for. One table per model in bench.md, one plot per model
//! (`accuracy_<study>.png`), and one JSON record per run.

use crate::plot::{self, Series};
use crate::report::{format_value, CaseJson};
use anyhow::{anyhow, Context, Result};
use soak_core::{real_to_f64, Real};
use soak_validation::accuracy::{needed, observed_order, Needed, Sample, Study, STUDIES};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The error targets each model is asked about.
const TARGETS: [Real; 2] = [0.10, 0.03];

/// One study's runs (a run that failed keeps its error message).
pub struct StudyRuns {
    pub study: &'static Study,
    pub samples: Vec<Sample>,
    pub failures: Vec<(Real, String)>,
}

/// Runs the studies named in `only` (all when empty).
pub fn run(only: &[String]) -> Result<Vec<StudyRuns>> {
    for name in only {
        soak_validation::accuracy::find_study(name).map_err(anyhow::Error::msg)?;
    }
    let mut all = Vec::new();
    for study in STUDIES.iter().filter(|s| only.is_empty() || only.iter().any(|n| n == s.name)) {
        let mut runs = StudyRuns { study, samples: Vec::new(), failures: Vec::new() };
        for &dx in &study.spacings_m {
            eprintln!("soak bench: accuracy {} at dx {dx:.4} m …", study.name);
            match study.run_at(dx) {
                Ok(s) => {
                    let errors: Vec<String> = s.errors.iter().map(|e| format_value(real_to_f64(*e))).collect();
                    eprintln!(
                        "  {} particles, {:.1} s wall for {:.2} s simulated ({:.1} s per s): errors {}",
                        s.particles,
                        s.wall_s,
                        real_to_f64(s.simulated_s),
                        s.wall_s_per_simulated_s(),
                        errors.join(", ")
                    );
                    runs.samples.push(s);
                }
                Err(e) => {
                    eprintln!("  failed: {e}");
                    runs.failures.push((dx, e));
                }
            }
        }
        all.push(runs);
    }
    Ok(all)
}

/// The runs recorded in an earlier bench JSON (its `accuracy_<study>_dx…`
/// records), to draw the tables and plots again without running anything.
pub fn from_json(path: &Path) -> Result<Vec<StudyRuns>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let records = json["cases"].as_array().ok_or_else(|| anyhow!("{}: no \"cases\" list", path.display()))?;
    let mut all = Vec::new();
    for study in STUDIES {
        let prefix = format!("accuracy_{}_dx", study.name);
        let mut samples = Vec::new();
        for r in records.iter().filter(|r| r["name"].as_str().is_some_and(|n| n.starts_with(&prefix))) {
            let name = r["name"].as_str().unwrap_or_default();
            let number = |v: &serde_json::Value, what: &str| {
                v.as_f64().ok_or_else(|| anyhow!("{}: record {name} has no number {what}", path.display()))
            };
            let m = &r["metrics"];
            let errors = study
                .errors
                .iter()
                .map(|(key, _)| number(&m[format!("error_{key}")], &format!("metrics.error_{key}")).map(|v| v as Real))
                .collect::<Result<Vec<Real>>>()?;
            samples.push(Sample {
                spacing_m: number(&m["spacing_m"], "metrics.spacing_m")? as Real,
                particles: number(&r["particles"], "particles")? as usize,
                steps: number(&r["steps"], "steps")? as u64,
                simulated_s: number(&m["simulated_s"], "metrics.simulated_s")? as Real,
                wall_s: number(&r["wall_s"], "wall_s")?,
                errors,
                // Kept whole: the figures derived from the others are written again the same.
                metrics: m
                    .as_object()
                    .map(|o| o.iter().filter_map(|(k, v)| Some((k.clone(), v.as_f64()? as Real))).collect())
                    .unwrap_or_default(),
            });
        }
        if !samples.is_empty() {
            all.push(StudyRuns { study, samples, failures: Vec::new() });
        }
    }
    if all.is_empty() {
        return Err(anyhow!("{} holds no accuracy runs", path.display()));
    }
    Ok(all)
}

/// One JSON record per run, and one per study with its orders and needs.
pub fn cases(runs: &[StudyRuns]) -> Vec<CaseJson> {
    let mut cases = Vec::new();
    for r in runs {
        for s in &r.samples {
            let mut metrics: BTreeMap<String, f64> =
                s.metrics.iter().map(|(k, v)| (k.clone(), real_to_f64(*v))).collect();
            for ((key, _), e) in r.study.errors.iter().zip(&s.errors) {
                metrics.insert(format!("error_{key}"), real_to_f64(*e));
            }
            metrics.insert("spacing_m".into(), real_to_f64(s.spacing_m));
            metrics.insert("simulated_s".into(), real_to_f64(s.simulated_s));
            metrics.insert("wall_s_per_simulated_s".into(), s.wall_s_per_simulated_s());
            metrics.insert("particle_steps_per_s".into(), s.particle_steps_per_s());
            cases.push(CaseJson {
                name: format!("accuracy_{}_dx{}", r.study.name, spacing(s.spacing_m)),
                particles: s.particles,
                steps: s.steps,
                wall_s: s.wall_s,
                metrics,
                reference: error_list(r.study),
                passed: s.errors.iter().all(|e| e.is_finite()),
                controls: Vec::new(),
            });
        }
        let mut metrics = BTreeMap::new();
        for (k, (key, _)) in r.study.errors.iter().enumerate() {
            if let Some(order) = observed_order(&r.samples, k) {
                metrics.insert(format!("order_{key}"), real_to_f64(order));
            }
            for target in TARGETS {
                let tag = format!("{key}_{}pct", (target * 100.0).round());
                if let Needed::Measured { spacing_m, wall_s_per_simulated_s, .. }
                | Needed::Extrapolated { spacing_m, wall_s_per_simulated_s, .. } = needed(&r.samples, k, target)
                {
                    metrics.insert(format!("spacing_m_for_{tag}"), real_to_f64(spacing_m));
                    metrics.insert(format!("wall_s_per_simulated_s_for_{tag}"), wall_s_per_simulated_s);
                }
            }
        }
        cases.push(CaseJson {
            name: format!("accuracy_{}", r.study.name),
            particles: r.samples.iter().map(|s| s.particles).max().unwrap_or(0),
            steps: r.samples.iter().map(|s| s.steps).sum(),
            wall_s: r.samples.iter().map(|s| s.wall_s).sum(),
            metrics,
            reference: format!("{}: {}", r.study.model, error_list(r.study)),
            passed: r.failures.is_empty(),
            controls: Vec::new(),
        });
    }
    cases
}

fn error_list(study: &Study) -> String {
    study.errors.iter().map(|(_, what)| *what).collect::<Vec<_>>().join("; ")
}

/// The Markdown section: per model, its runs, its orders and what 10 % and 3 % cost.
pub fn write_markdown(md: &mut String, runs: &[StudyRuns]) {
    let _ = writeln!(
        md,
        "\n## Speed against error, every model\n\nErrors are relative to the reference. \
         \"Order\" is the fitted exponent p of error ≈ C dx^p over the three spacings; \
         the spacing for a target is measured where a run met it (and every finer one did), \
         else extrapolated along the fitted error and cost laws.\n"
    );
    for r in runs {
        let s = r.study;
        let _ = writeln!(md, "### {} — {}\n", s.name, s.model);
        let headers: Vec<&str> = s.errors.iter().map(|(key, _)| *key).collect();
        let _ = writeln!(
            md,
            "| spacing (m) | particles | steps | simulated (s) | wall (s) | wall s per simulated s | {} |",
            headers.join(" | ")
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|{}", "---|".repeat(headers.len()));
        for x in &r.samples {
            let errors: Vec<String> = x.errors.iter().map(|e| format_value(real_to_f64(*e))).collect();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.2} | {:.1} | {:.1} | {} |",
                spacing(x.spacing_m),
                x.particles,
                x.steps,
                real_to_f64(x.simulated_s),
                x.wall_s,
                x.wall_s_per_simulated_s(),
                errors.join(" | ")
            );
        }
        for (dx, e) in &r.failures {
            let _ = writeln!(md, "| {dx} | failed: {e} |");
        }
        let _ = writeln!(md);
        for (k, (key, what)) in s.errors.iter().enumerate() {
            let order = observed_order(&r.samples, k).map_or("—".to_string(), |p| format!("{p:.2}"));
            let finest = r.samples.iter().min_by(|a, b| a.spacing_m.total_cmp(&b.spacing_m)).map(|s| s.errors[k]);
            let needs: Vec<String> = TARGETS
                .iter()
                .map(|&t| format!("{:.0} %: {}", t * 100.0, describe(needed(&r.samples, k, t), finest)))
                .collect();
            let _ = writeln!(md, "- `{key}` ({what}): order {order}; {}", needs.join("; "));
        }
        let _ = writeln!(md);
    }
}

fn describe(need: Needed, finest_error: Option<Real>) -> String {
    match need {
        Needed::Measured { spacing_m, wall_s_per_simulated_s, particles } => {
            format!("dx {} m (measured: it and every finer run met it; {particles} particles, {wall_s_per_simulated_s:.1} s per simulated s)", spacing(spacing_m))
        }
        Needed::Extrapolated { spacing_m, wall_s_per_simulated_s, particles } => format!(
            "dx ≈ {} m (extrapolated, ≈{particles:.0} particles, ≈{wall_s_per_simulated_s:.0} s per simulated s)",
            spacing(spacing_m)
        ),
        Needed::NotConverging => format!(
            "not reached: the error does not fall steadily with the spacing ({} at the finest)",
            finest_error.map_or("—".to_string(), |e| format_value(real_to_f64(e)))
        ),
    }
}

/// A spacing to four significant digits.
fn spacing(dx: Real) -> String {
    format!("{}", format!("{:.3e}", real_to_f64(dx)).parse::<f64>().unwrap_or(real_to_f64(dx)))
}

/// One plot per study: each error against wall seconds per simulated second.
pub fn plot(out: &Path, runs: &[StudyRuns]) {
    for r in runs.iter().filter(|r| !r.samples.is_empty()) {
        let spacings: Vec<String> = r.samples.iter().map(|s| spacing(s.spacing_m)).collect();
        let series: Vec<Series> = r
            .study
            .errors
            .iter()
            .enumerate()
            .map(|(k, (key, _))| Series {
                label: format!("{key}, dx {} m", spacings.join(" / ")),
                points: r.samples.iter().map(|s| (s.wall_s_per_simulated_s(), real_to_f64(s.errors[k]))).collect(),
                colour: k,
            })
            .collect();
        let path = out.join(format!("accuracy_{}.png", r.study.name));
        let title = format!("{}: error against compute time", r.study.model);
        match plot::error_against_time(&path, &title, "wall seconds per simulated second", "relative error", &series) {
            Ok(()) => eprintln!("soak bench: wrote {}", path.display()),
            Err(e) => eprintln!("soak bench: {} not written: {e:#}", path.display()),
        }
    }
}
