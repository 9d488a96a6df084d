//! `geaf`: GEAF and the constraint report of one design ([`GeafReport`]), and the assessment
//! of a table of designs ([`assess_table`]).

use super::num;
use hsm_engines::engine::{task_reports, Assessment, Engine};
use hsm_model::design::{Design, Problem};
use hsm_model::error::{DesignError, EngineError};
use hsm_model::geometry::Geometry;
use hsm_model::task::TaskReport;
use serde_json::Value;

/// GEAF, constraints, z limits and the task's report of one design.
#[derive(Debug, Clone)]
pub struct GeafReport {
    pub assessment: Assessment,
    /// The z limits on the axis (mm), where the axis meets the workspace.
    pub z_limits: Option<(f64, f64)>,
    /// The task's report with a `[task]` (None inside: the design has no region).
    pub task: Option<Option<TaskReport>>,
}

/// Assess `p`'s design on `engine`.
pub fn geaf(engine: &dyn Engine, p: &Problem) -> Result<GeafReport, EngineError> {
    let assessment = engine.assess(p, &[p.design])?.remove(0);
    let z_limits = Geometry::from_design(&p.design).z_limits();
    // The task's report of this design whatever its other constraints say (the assessment
    // evaluates the task only where they all hold).
    let task = match p.task {
        Some(_) => Some(task_reports(engine, p, &[p.design])?.remove(0)),
        None => None,
    };
    Ok(GeafReport {
        assessment,
        z_limits,
        task,
    })
}

/// The violations of an assessment as strings.
pub fn violation_strings(a: &Assessment) -> Vec<String> {
    a.violations.iter().map(|v| v.to_string()).collect()
}

impl GeafReport {
    /// The `geaf --json` object; `engine` from [`super::engine_json`].
    pub fn json(&self, p: &Problem, engine: Value) -> Value {
        let r = &self.assessment;
        serde_json::json!({
            "geaf": r.geaf_value(),
            "feasible": r.feasible(),
            "violations": violation_strings(r),
            "poses": r.geaf.poses,
            "unreachable": r.geaf.unreachable,
            "out_of_stroke": r.geaf.out_of_stroke,
            "singular": r.geaf.singular,
            "z_limits": self.z_limits.map(|(a, b)| vec![num(a), num(b)]),
            "task": task_json(p, self.task.as_ref().and_then(|t| t.as_ref())),
            "engine": engine,
        })
    }
}

/// The `task` object of `geaf --json`: null without a `[task]`; else the poses tested, how
/// many fail (and by reason), the worst failing pose (pose, reason, margin) and, with
/// `max_error`, the 3 sigma nearest its limit.
pub fn task_json(p: &Problem, r: Option<&TaskReport>) -> Value {
    let Some(t) = &p.task else {
        return Value::Null;
    };
    let Some(r) = r else {
        return serde_json::json!({
            "evaluated": false,
            "reason": "the design has no region (its task centre is the region centre)",
        });
    };
    serde_json::json!({
        "evaluated": true,
        "shape": t.shape.name(),
        "poses": r.poses,
        "failing": r.failing,
        "passes": r.passes(),
        "by_reason": r.by_reason,
        "worst": r.worst,
        "accuracy": r.accuracy,
    })
}

/// The assessment of each design of a table under `base`'s region, bounds and limits; a
/// design that fails its own validation is not assessed and keeps its error.
pub fn assess_table(
    engine: &dyn Engine,
    base: &Problem,
    designs: &[Design],
) -> Result<Vec<Result<Assessment, DesignError>>, EngineError> {
    let checked: Vec<Result<(), DesignError>> = designs.iter().map(|d| d.validate()).collect();
    let batch: Vec<Design> = designs
        .iter()
        .zip(&checked)
        .filter(|(_, c)| c.is_ok())
        .map(|(d, _)| *d)
        .collect();
    let mut results = engine.assess(base, &batch)?.into_iter();
    Ok(checked
        .into_iter()
        .map(|c| c.map(|()| results.next().expect("one assessment per valid design")))
        .collect())
}
