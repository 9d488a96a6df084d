//! `montecarlo`: the `--json` objects of the linear Monte Carlo, of `--exact` and of the
//! `--scales` linearity table.

use hsm_model::exact::ExactReport;
use hsm_model::montecarlo::McReport;
use serde_json::Value;

/// The units of every 3 sigma of a Monte Carlo report.
pub const UNITS: &str = "x, y, z in um; theta_x, theta_y, theta_z in deg";

/// The `montecarlo --json` object; `engine` from [`super::engine_json`].
pub fn json(r: &McReport, engine: Value) -> Value {
    let mut v = serde_json::to_value(r).expect("a report of numbers serialises");
    v["engine"] = engine;
    v["units"] = serde_json::json!(UNITS);
    v
}

/// The `montecarlo --exact --json` object.
pub fn exact_json(r: &ExactReport, engine: Value) -> Value {
    let mut v = serde_json::to_value(r).expect("a report of numbers serialises");
    v["engine"] = engine;
    v["units"] = serde_json::json!(UNITS);
    v
}

/// The `montecarlo --scales --json` object: one exact report per scale.
pub fn linearity_json(trials: u64, seed: u64, reports: &[ExactReport], engine: Value) -> Value {
    serde_json::json!({
        "trials": trials,
        "seed": seed,
        "scales": reports,
        "engine": engine,
        "units": UNITS,
    })
}
