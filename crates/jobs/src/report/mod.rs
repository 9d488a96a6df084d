//! The reports of the commands: one function (or type) per command that computes its result
//! and builds the object its `--json` prints, so that the command line and the Python package
//! (`crates/python`) give the same keys and the same numbers. Printing, files and progress
//! bars stay with their callers.

pub mod calibrate;
pub mod eaf;
pub mod geaf;
pub mod montecarlo;
pub mod optimise;
pub mod pareto;
pub mod tolerance;
pub mod workspace;

use hsm_engines::backend::Selection;
use hsm_model::design::{Design, DesignValues};
use serde_json::Value;

/// The engine as reported in `--json`: name, device, precision and why `auto` fell back.
pub fn engine_json(s: &Selection) -> Value {
    serde_json::json!({
        "name": s.engine.name(),
        "device": s.engine.device(),
        "precision": s.engine.precision(),
        "fallback": s.fallback,
    })
}

/// A number for JSON: finite, or null.
pub fn num(v: f64) -> Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        Value::Null
    }
}

/// The design as a JSON table in file units (the keys of a design file).
pub fn design_json(d: &Design) -> Value {
    serde_json::to_value(DesignValues::from(d)).expect("plain numbers serialise")
}
