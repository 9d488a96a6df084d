//! `optimise`: the search under either objective ([`optimise_objective`]) and its `--json`
//! object ([`OptimiseRun::json`]).

use super::design_json;
use crate::optimise::{active, Objective, OptimiseOptions, OptimiseResult};
use hsm_engines::engine::assess_reference;
use hsm_model::accuracy::EafMethod;
use hsm_model::design::Problem;
use hsm_model::tolerance::{allocation_cost, ToleranceError};
use serde_json::Value;

/// Largest `--min-volume` (m^3): far beyond any machine of the file's length limit's scale
/// that the column volume resolves.
pub const MAX_MIN_VOLUME_M3: f64 = 1e6;

/// Initial step (bound-scaled) of the tolerance-cost search from the GEAF optimum.
pub const COST_SEARCH_SIGMA: f64 = 0.1;

/// The result of an optimisation and, under the tolerance-cost objective, the GEAF optimum it
/// started from with that optimum's allocation cost.
#[derive(Debug, Clone)]
pub struct OptimiseRun {
    pub result: OptimiseResult,
    pub geaf_optimum: Option<(OptimiseResult, f64)>,
}

/// How an optimisation failed: in a search (the caller's error), or allocating the
/// tolerances of the GEAF optimum.
#[derive(Debug)]
pub enum RunError<E> {
    Search(E),
    Allocation(ToleranceError),
}

/// Optimise `start` under `opts.objective`, each search run by `search` (which chooses the
/// engine and reports progress; its extra value `T` of the last search is returned).
///
/// Under the tolerance-cost objective the GEAF optimum comes first: its allocation is the
/// comparison a designer asks for, and the cost search starts from it (GEAF is the cost's
/// proxy, so its optimum is a good start), with a smaller step.
pub fn optimise_objective<T, E>(
    start: &Problem,
    opts: &OptimiseOptions,
    mut search: impl FnMut(&Problem, &OptimiseOptions) -> Result<(OptimiseResult, T), E>,
) -> Result<(OptimiseRun, T), RunError<E>> {
    let versus_geaf = match opts.objective {
        Objective::Geaf => None,
        Objective::ToleranceCost { target, mode } => {
            let (g, _) = search(
                start,
                &OptimiseOptions {
                    objective: Objective::Geaf,
                    ..opts.clone()
                },
            )
            .map_err(RunError::Search)?;
            let cost = allocation_cost(&g.best, &target, mode).map_err(RunError::Allocation)?;
            Some((g, cost))
        }
    };
    let (r, extra) = match &versus_geaf {
        None => search(start, opts).map_err(RunError::Search)?,
        Some((g, geaf_cost)) => {
            let (mut r, extra) = search(
                &g.best,
                &OptimiseOptions {
                    sigma0: COST_SEARCH_SIGMA,
                    ..opts.clone()
                },
            )
            .map_err(RunError::Search)?;
            // The search starts from the GEAF optimum but CMA-ES never evaluates its mean:
            // the answer is never costlier than that start.
            if r.tolerance_cost.is_none_or(|c| c > *geaf_cost) {
                r = OptimiseResult {
                    best: g.best,
                    geaf: g.geaf,
                    tolerance_cost: Some(*geaf_cost),
                    margins: g.margins.clone(),
                    ..r
                };
            }
            (r, extra)
        }
    };
    Ok((
        OptimiseRun {
            result: r,
            geaf_optimum: versus_geaf,
        },
        extra,
    ))
}

impl OptimiseRun {
    /// The `optimise --json` object: `start` the start problem, `min_volume_m3` the volume
    /// constraint, `engine` from [`super::engine_json`].
    pub fn json(
        &self,
        start: &Problem,
        objective: &Objective,
        min_volume_m3: Option<f64>,
        engine: Value,
    ) -> Value {
        let r = &self.result;
        serde_json::json!({
            "best": design_json(&r.best.design),
            "geaf": r.geaf,
            "feasible": r.feasible,
            "evaluations": r.evaluations,
            "seconds": r.seconds,
            "stop": r.stop,
            "restarts": r.restarts,
            "active_constraints": active(&r.margins),
            "margins": r.margins,
            "start_geaf": assess_reference(start, EafMethod::Svd).geaf_value(),
            "objective": match objective { Objective::Geaf => "geaf", Objective::ToleranceCost { .. } => "tolerance-cost" },
            "tolerance_cost": r.tolerance_cost,
            "volume_m3": r.volume_m3,
            "min_volume_m3": min_volume_m3,
            "geaf_optimum": self.geaf_optimum.as_ref().map(|(g, cost)| serde_json::json!({
                "best": design_json(&g.best.design),
                "geaf": g.geaf,
                "tolerance_cost": cost,
                "cost_reduction": r.tolerance_cost.map(|c| 1.0 - c / cost),
            })),
            "engine": engine,
        })
    }
}
