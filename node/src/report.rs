//! `soak validate`: the table and the JSON of DESIGN.md.

use anyhow::{Context, Result};
use serde::Serialize;
use soak_core::validation::{case_names, run_case, CaseReport};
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
}

impl From<&CaseReport> for CaseJson {
    fn from(r: &CaseReport) -> Self {
        Self {
            name: r.name.clone(),
            particles: r.particles,
            steps: r.steps,
            wall_s: r.wall_s,
            metrics: r.metrics.iter().map(|(k, v)| (k.clone(), soak_core::real_to_f64(*v))).collect(),
            reference: r.reference.clone(),
            passed: r.passed,
        }
    }
}

#[derive(Serialize)]
pub struct CasesJson {
    pub cases: Vec<CaseJson>,
}

pub fn validate(cases: &[String], json: Option<&Path>) -> Result<ExitCode> {
    let names: Vec<String> = if cases.is_empty() { case_names().map(String::from).collect() } else { cases.to_vec() };
    let mut reports = Vec::new();
    for name in &names {
        eprintln!("soak validate: running {name} …");
        let report = run_case(name).map_err(|e| anyhow::anyhow!("case {name}: {e}"))?;
        reports.push(report);
    }
    print_table(&reports);
    if let Some(path) = json {
        write_json(path, &reports)?;
    }
    Ok(if reports.iter().all(|r| r.passed) { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

pub fn write_json(path: &Path, reports: &[CaseReport]) -> Result<()> {
    let doc = CasesJson { cases: reports.iter().map(CaseJson::from).collect() };
    std::fs::write(path, serde_json::to_string_pretty(&doc)?).with_context(|| format!("writing {}", path.display()))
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
