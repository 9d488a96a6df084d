//! `pareto`: the paper's designs beside a front ([`PaperComparison`]) and the `--json` object
//! of the front ([`result_json`], also written as front.json).

use super::{design_json, num};
use crate::accuracy::EafMethod;
use crate::design::{Design, Problem};
use crate::engine::assess_reference;
use crate::pareto::{FrontDesign, ParetoResult, MM3_PER_M3};
use crate::position_error::PositionAccuracy;
use crate::room::{column_volume, VolumeSpec};

/// Most designs a search may evaluate.
pub const MAX_EVALS: usize = 10_000_000;
/// Most volume levels (and half NSGA-II's population).
pub const MAX_POINTS: usize = 1000;

/// The paper's designs beside the front (GEAF by the reference engine, room on the check's
/// grid, under the problem's region, limits and budget), and the front's best design with at
/// least the paper optimum's room.
#[derive(Debug, Clone, Copy)]
pub struct PaperComparison {
    pub initial_geaf: f64,
    pub initial_room_m3: f64,
    pub paper_geaf: f64,
    pub paper_room_m3: f64,
    pub best: Option<FrontDesign>,
}

/// GEAF (reference engine) and room (m^3, on `columns`) of `d` under `problem`.
fn geaf_and_room(
    problem: &Problem,
    d: Design,
    columns: usize,
    max_error: Option<[f64; 3]>,
) -> (f64, f64) {
    let p = problem.with_design(d);
    let a = assess_reference(&p, EafMethod::Svd);
    let spec = VolumeSpec {
        columns,
        link_clearance: problem.limits.link_clearance,
        max_error_um: max_error,
    };
    let pa = PositionAccuracy::new(&problem.budget);
    let v = column_volume(&d, &spec, Some(&pa));
    (
        a.geaf.geaf,
        v.volume_accurate_mm3.unwrap_or(v.volume_collision_free_mm3) / MM3_PER_M3,
    )
}

impl PaperComparison {
    /// The paper's two designs under `problem` beside the front `r` (rooms under `max_error`
    /// when given, as the front's).
    pub fn of(problem: &Problem, r: &ParetoResult, max_error: Option<[f64; 3]>) -> Self {
        let (ig, iv) = geaf_and_room(problem, Design::paper_initial(), r.check_columns, max_error);
        let (pg, pv) = geaf_and_room(problem, Design::paper_optimum(), r.check_columns, max_error);
        PaperComparison {
            initial_geaf: ig,
            initial_room_m3: iv,
            paper_geaf: pg,
            paper_room_m3: pv,
            best: r.best_with_room(pv).copied(),
        }
    }

    /// The `dominates_paper_optimum` object: the front's best design with at least the paper
    /// optimum's room, or null.
    pub fn json(&self) -> serde_json::Value {
        match &self.best {
            Some(b) => serde_json::json!({
                "design": design_json(&b.design),
                "geaf": b.geaf,
                "volume_m3": b.volume_m3,
                "room_m3": b.room_m3(),
                "paper_optimum_geaf": num(self.paper_geaf),
                "paper_optimum_room_m3": self.paper_room_m3,
                "geaf_ratio": num(b.geaf / self.paper_geaf),
            }),
            None => serde_json::Value::Null,
        }
    }
}

fn front_json(r: &ParetoResult) -> Vec<serde_json::Value> {
    r.front
        .iter()
        .map(|d| {
            let mut o = serde_json::json!({
                "design": design_json(&d.design),
                "geaf": d.geaf,
                "volume_m3": d.volume_m3,
            });
            if let Some(v) = d.volume_accurate_m3 {
                o["volume_accurate_m3"] = serde_json::json!(v);
            }
            o
        })
        .collect()
}

/// The `--json` object (and front.json).
pub fn result_json(
    r: &ParetoResult,
    cmp: &PaperComparison,
    engine: Option<serde_json::Value>,
) -> serde_json::Value {
    serde_json::json!({
        "method": r.method.name(),
        "front": front_json(r),
        "hypervolume": r.hypervolume,
        "search_hypervolume": r.search_hypervolume,
        "reference_point": r.reference_point,
        "evaluations": r.evaluations,
        "seconds": r.seconds,
        "rejected": r.rejected,
        "columns": r.columns,
        "check_columns": r.check_columns,
        "dominates_paper_optimum": cmp.json(),
        "history": r.history,
        "engine": engine,
    })
}
