//! The JSON report (schema in the README). Non-finite numbers are `null`.
//! Everything except `seconds`, `samples_per_second` and `threads` is the
//! same for any thread count.

use serde_json::{Map, Value, json};

use crate::analysis::Analysis;
use crate::design::{levels, treatment_label};
use crate::mc::Snapshot;
use crate::report::evaluate_checks;

fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The report of a run.
pub fn run_report(snapshot: &Snapshot, source: &str) -> Value {
    let study = &snapshot.study;
    let table = &snapshot.table;
    let k = study.factors.len();
    let responses: Vec<&str> = table.responses.iter().map(|r| r.name()).collect();
    let units: Map<String, Value> = table
        .responses
        .iter()
        .map(|r| (r.name().to_string(), json!(r.unit())))
        .collect();
    let factors: Vec<Value> = study
        .factors
        .iter()
        .map(|f| {
            json!({
                "name": f.name,
                "parameter": f.param.to_string(),
                "low": f.low,
                "high": f.high,
                "distribution": f.distribution.name(),
                "unit": f.param.unit(),
            })
        })
        .collect();
    let configs: Vec<Value> = (0..table.configs)
        .map(|c| {
            let stats: Map<String, Value> = table
                .responses
                .iter()
                .enumerate()
                .map(|(ri, r)| {
                    let s = table.summary(c, ri);
                    (
                        r.name().to_string(),
                        json!({
                            "mean": num(s.mean), "std": num(s.std), "rms": num(s.rms), "p95": num(s.p95),
                            "min": num(s.min), "max": num(s.max), "n": s.n,
                            "ci95": [num(s.ci95.0), num(s.ci95.1)],
                        }),
                    )
                })
                .collect();
            json!({
                "label": treatment_label(c, k),
                "levels": levels(c, k),
                "infeasible": table.infeasible_config(c),
                "stats": stats,
            })
        })
        .collect();
    let checks: Vec<Value> = evaluate_checks(snapshot)
        .iter()
        .map(|c| {
            json!({
                "response": c.response.name(),
                "statistic": c.statistic.name(),
                "limit": c.limit,
                "unit": c.response.unit(),
                "value": num(c.value),
                "config": c.config,
                "pass": c.pass,
            })
        })
        .collect();
    json!({
        "preset": study.name,
        "source": source,
        "description": study.description,
        "seed": study.monte_carlo.seed,
        "state": snapshot.state.name(),
        "partial": snapshot.is_partial(),
        "factors": factors,
        "responses": responses,
        "units": units,
        "monte_carlo": {
            "positions": study.monte_carlo.positions,
            "samples": study.monte_carlo.samples,
            "replicates": study.monte_carlo.replicates,
            "common_random_numbers": study.monte_carlo.common_random_numbers,
        },
        "configs": configs,
        "analysis": analysis_map(table.responses.iter().map(|r| r.name().to_string()), &snapshot.analysis),
        "checks": checks,
        "samples": snapshot.samples_done,
        "infeasible": table.infeasible_total(),
        "seconds": snapshot.elapsed.as_secs_f64(),
        "samples_per_second": snapshot.samples_per_second(),
        "threads": snapshot.threads,
    })
}

/// `{response: analysis}`; analyses serialize with null for missing values.
pub fn analysis_map(names: impl Iterator<Item = String>, analyses: &[Analysis]) -> Value {
    let map: Map<String, Value> = names
        .zip(analyses)
        .map(|(n, a)| (n, serde_json::to_value(a).unwrap_or(Value::Null)))
        .collect();
    Value::Object(map)
}

/// Pretty JSON text with a final newline.
pub fn to_string(value: &Value) -> String {
    let mut s = serde_json::to_string_pretty(value).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}
