//! `soak validate`: the table and the JSON of DESIGN.md.

use anyhow::{Context, Result};
use serde::Serialize;
use soak_validation::controls::ControlReport;
use soak_validation::{case_names, find_case, CaseReport};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;

/// One `--json` record.
#[derive(Serialize)]
pub struct CaseJson {
    pub name: String,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub metrics: BTreeMap<String, f64>,
    pub reference: String,
    pub passed: bool,
    /// The case's negative controls, when they were run (`--controls`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub controls: Vec<ControlJson>,
}

/// One negative control: `passed` is the case's verdict on the broken model
/// (true means the case cannot tell it from the real one).
#[derive(Serialize)]
pub struct ControlJson {
    pub name: String,
    pub what: String,
    pub passed: bool,
    pub metrics: BTreeMap<String, f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The case's own error on the broken model (a failure: the control caught it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
}

fn metrics_json(metrics: &[(String, soak_core::Real)]) -> BTreeMap<String, f64> {
    metrics.iter().map(|(k, v)| (k.clone(), soak_core::real_to_f64(*v))).collect()
}

impl From<&CaseReport> for CaseJson {
    fn from(r: &CaseReport) -> Self {
        Self {
            name: r.name.clone(),
            particles: r.particles,
            steps: r.steps,
            wall_s: r.wall_s,
            metrics: metrics_json(&r.metrics),
            reference: r.reference.clone(),
            passed: r.passed,
            controls: Vec::new(),
        }
    }
}

impl From<&ControlReport> for ControlJson {
    fn from(c: &ControlReport) -> Self {
        Self {
            name: c.name.clone(),
            what: c.what.clone(),
            passed: c.passed,
            metrics: metrics_json(&c.metrics),
            error: c.error.clone(),
            refused: c.refused.clone(),
        }
    }
}

#[derive(Serialize)]
pub struct CasesJson {
    pub cases: Vec<CaseJson>,
}

pub fn validate(cases: &[String], json: Option<&Path>, with_controls: bool) -> Result<ExitCode> {
    let names: Vec<String> = if cases.is_empty() { case_names().map(String::from).collect() } else { cases.to_vec() };
    let mut reports = Vec::new();
    let mut controls = Vec::new();
    for name in &names {
        let case = find_case(name).map_err(anyhow::Error::msg)?;
        eprintln!("soak validate: running {name} …");
        reports.push(case.run().map_err(|e| anyhow::anyhow!("case {name}: {e}"))?);
        if with_controls {
            match (case.controls.is_empty(), case.controls_in_tests) {
                (true, Some(tests)) => eprintln!("soak validate: {name}'s negative controls are {tests}"),
                (true, None) => eprintln!("soak validate: {name} declares no negative control yet"),
                _ => {}
            }
            let reports = case.controls.iter().map(|control| {
                eprintln!("soak validate: running {name}'s control {} ({}) …", control.name, control.what);
                case.run_control(control)
            });
            controls.push(reports.collect());
        }
    }
    print_table(&reports);
    if with_controls {
        print_controls(&reports, &controls);
    }
    if let Some(path) = json {
        write_json(path, &reports, &controls)?;
    }
    let cases_pass = reports.iter().all(|r| r.passed);
    let controls_catch = controls.iter().flatten().all(ControlReport::caught);
    Ok(if cases_pass && controls_catch { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// The report with each case's controls (`controls[i]` belongs to `reports[i]`; may be empty).
fn write_json(path: &Path, reports: &[CaseReport], controls: &[Vec<ControlReport>]) -> Result<()> {
    let cases = reports
        .iter()
        .enumerate()
        .map(|(i, r)| CaseJson {
            controls: controls.get(i).map(|c| c.iter().map(ControlJson::from).collect()).unwrap_or_default(),
            ..CaseJson::from(r)
        })
        .collect();
    let doc = CasesJson { cases };
    std::fs::write(path, serde_json::to_string_pretty(&doc)?).with_context(|| format!("writing {}", path.display()))
}

/// One line per control: its verdict, "caught" when the case failed it.
fn print_controls(reports: &[CaseReport], controls: &[Vec<ControlReport>]) {
    println!("\nnegative controls (a broken variant must FAIL its case):");
    println!("{:<22} {:<24} {:<10} what is broken", "case", "control", "result");
    for (report, controls) in reports.iter().zip(controls) {
        for c in controls {
            let result = match (&c.error, c.passed) {
                (Some(_), _) => "ERROR",
                (None, true) => "PASSED!",
                (None, false) => "caught",
            };
            println!("{:<22} {:<24} {:<10} {}", report.name, c.name, result, c.what);
            let detail = match c.error.as_ref().or(c.refused.as_ref()) {
                Some(e) => e.clone(),
                None => c
                    .metrics
                    .iter()
                    .map(|(k, v)| format!("{k} = {}", format_value(soak_core::real_to_f64(*v))))
                    .collect::<Vec<_>>()
                    .join(", "),
            };
            println!("{:<22} {:<24} {:<10} {detail}", "", "", "");
        }
    }
}

pub fn print_table(reports: &[CaseReport]) {
    println!(
        "{:<12} {:>9} {:>7} {:>8}  {:<44} {:<6} reference",
        "case", "particles", "steps", "wall s", "metrics", "result"
    );
    for r in reports {
        let mut first = true;
        for (k, v) in &r.metrics {
            let metric = format!("{k} = {}", format_value(soak_core::real_to_f64(*v)));
            if first {
                println!(
                    "{:<12} {:>9} {:>7} {:>8.1}  {:<44} {:<6} {}",
                    r.name,
                    r.particles,
                    r.steps,
                    r.wall_s,
                    metric,
                    if r.passed { "pass" } else { "FAIL" },
                    r.reference
                );
                first = false;
            } else {
                println!("{:<12} {:>9} {:>7} {:>8}  {:<44}", "", "", "", "", metric);
            }
        }
    }
}

pub fn format_value(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}
