//! `eaf`: the EAF at one pose ([`eaf_at`], the `--json` object) and at a batch of poses of one
//! design ([`eaf_batch`], the columns of the `--poses` table).

use super::num;
use hsm_engines::engine::{EafValue, Engine};
use hsm_model::accuracy::PoseStatus;
use hsm_model::design::Design;
use hsm_model::error::{EngineError, TableError};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse, IkSolution, Pose};
use hsm_model::table::{pose_component_error, POSE_COLUMNS};
use serde_json::Value;

/// The EAF at one pose and the inverse kinematics behind `lambda` and `in_stroke`.
#[derive(Debug, Clone, Copy)]
pub struct EafAtPose {
    pub value: EafValue,
    /// None where the pose has no inverse kinematics.
    pub solution: Option<IkSolution>,
}

/// EAF of `design` at `pose` on `engine`.
pub fn eaf_at(engine: &dyn Engine, design: &Design, pose: &Pose) -> Result<EafAtPose, EngineError> {
    let value = engine.eaf_pairs(&[*design], &[*pose])?[0];
    let solution = inverse(&Geometry::from_design(design), pose).ok();
    Ok(EafAtPose { value, solution })
}

impl EafAtPose {
    /// The `eaf --pose --json` object; `engine` from [`super::engine_json`].
    pub fn json(&self, engine: Value) -> Value {
        let (v, sol) = (&self.value, &self.solution);
        serde_json::json!({
            "reachable": v.status.reachable(),
            "in_stroke": sol.map(|s| s.in_stroke).unwrap_or(false),
            "status": v.status.name(),
            "eaf": num(v.eaf),
            "lambda": sol.map(|s| s.lambda.to_vec()),
            "engine": engine,
        })
    }
}

/// The pose of one row `x,y,z,theta,psi,phi` (mm, degrees), each component checked as a
/// `--poses` table checks it; `table` and `row` name the row in the error.
pub fn pose_from_row(v: [f64; 6], table: &str, row: usize) -> Result<Pose, TableError> {
    for (k, x) in v.iter().enumerate() {
        if let Some(why) = pose_component_error(k, *x) {
            return Err(TableError::BadField {
                file: table.to_string(),
                row,
                column: POSE_COLUMNS[k].to_string(),
                reason: why,
            });
        }
    }
    Ok(Pose::from_degrees(v[0], v[1], v[2], v[3], v[4], v[5]))
}

/// The columns of a batch: one entry per pose.
#[derive(Debug, Clone, Default)]
pub struct EafColumns {
    /// EAF; +infinity where unreachable or singular.
    pub eaf: Vec<f64>,
    /// [`PoseStatus::code`] of each pose.
    pub status: Vec<u32>,
    pub reachable: Vec<bool>,
    pub in_stroke: Vec<bool>,
    /// Slider positions (mm), six per pose, NaN where the pose has no inverse kinematics.
    pub lambda: Vec<f64>,
}

/// EAF of `design` at every pose on `engine` (the `eaf --poses` table as columns).
pub fn eaf_batch(
    engine: &dyn Engine,
    design: &Design,
    poses: &[Pose],
) -> Result<EafColumns, EngineError> {
    let values = engine.eaf_pairs(&vec![*design; poses.len()], poses)?;
    let g = Geometry::from_design(design);
    let n = poses.len();
    let mut c = EafColumns {
        eaf: Vec::with_capacity(n),
        status: Vec::with_capacity(n),
        reachable: Vec::with_capacity(n),
        in_stroke: Vec::with_capacity(n),
        lambda: Vec::with_capacity(6 * n),
    };
    for (v, pose) in values.iter().zip(poses) {
        let sol = inverse(&g, pose).ok();
        c.eaf.push(v.eaf);
        c.status.push(v.status.code());
        c.reachable.push(v.status.reachable());
        c.in_stroke.push(sol.is_some_and(|s| s.in_stroke));
        match sol {
            Some(s) => c.lambda.extend(s.lambda),
            None => c.lambda.extend([f64::NAN; 6]),
        }
    }
    Ok(c)
}

/// The names of the status codes, by [`PoseStatus::code`].
pub fn status_names() -> [&'static str; 4] {
    std::array::from_fn(|k| {
        PoseStatus::from_code(k as u32)
            .expect("codes 0 to 3")
            .name()
    })
}
