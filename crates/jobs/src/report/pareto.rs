//! `pareto`: the paper's designs beside a front ([`PaperComparison`]) and the `--json` object
//! of the front ([`result_json`], also written as front.json).

use super::{design_json, num};
use crate::pareto::{FrontDesign, ParetoResult, MM3_PER_M3};
use hsm_engines::engine::assess_reference;
use hsm_model::accuracy::EafMethod;
use hsm_model::design::{Design, Problem};
use hsm_model::position_error::PositionAccuracy;
use hsm_model::room::columns::{MAX_COLUMNS, MIN_COLUMNS};
use hsm_model::room::{column_volume, VolumeSpec};

/// Most designs a search may evaluate.
pub const MAX_EVALS: usize = 10_000_000;
/// Most volume levels (and half NSGA-II's population).
pub const MAX_POINTS: usize = 1000;

/// The search's sizes within their ranges: `evals` in [1, [`MAX_EVALS`]], `points` in
/// [2, [`MAX_POINTS`]], `columns` in [MIN_COLUMNS, MAX_COLUMNS / 4] (the check uses four times
/// as many); else the option at fault and why.
pub fn check_search(
    evals: usize,
    points: usize,
    columns: usize,
) -> Result<(), (&'static str, String)> {
    if !(1..=MAX_EVALS).contains(&evals) {
        return Err(("evals", format!("must be in [1, {MAX_EVALS}], got {evals}")));
    }
    if !(2..=MAX_POINTS).contains(&points) {
        return Err((
            "points",
            format!("must be in [2, {MAX_POINTS}], got {points}"),
        ));
    }
    let (lo, hi) = (MIN_COLUMNS, MAX_COLUMNS / 4);
    if !(lo..=hi).contains(&columns) {
        return Err(("columns", format!("must be in [{lo}, {hi}], got {columns}")));
    }
    Ok(())
}

/// One 3 sigma limit of the accurate room (`name` x, y or z): a positive number of um, at most
/// 1e6.
pub fn check_max_error(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 && v <= 1e6 {
        Ok(())
    } else {
        Err(format!(
            "{name} = {v} must be a positive number of um, at most 1e6"
        ))
    }
}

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
