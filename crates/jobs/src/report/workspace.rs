//! `workspace`: the `--json` object of a constant-orientation workspace.

use super::num;
use crate::workspace::WorkspaceResult;
use serde_json::Value;

/// The `workspace --json` object; `engine` from [`super::engine_json`].
pub fn json(r: &WorkspaceResult, engine: Value) -> Value {
    let mut v = serde_json::to_value(r).expect("a workspace result serialises");
    v["z_range"] = match r.z_range {
        Some([lo, hi]) => serde_json::json!([num(lo), num(hi)]),
        None => Value::Null,
    };
    v["points_per_second"] = num(r.points_per_second());
    v["engine"] = engine;
    v
}
