//! `calibrate`: the `--json` object of a calibration plan.

use super::montecarlo::UNITS;
use super::num;
use hsm_model::calibration::study::CalibrationReport;
use serde_json::Value;

/// Pool size when neither candidates nor a pool size is given.
pub const DEFAULT_POOL: usize = 1500;

/// The `calibrate --json` object.
pub fn json(r: &CalibrationReport) -> Value {
    let mut v = serde_json::to_value(r).expect("a calibration report serialises");
    v["d_bound"] = r.d_bound.map_or(Value::Null, num);
    v["units"] = serde_json::json!(UNITS);
    v
}
