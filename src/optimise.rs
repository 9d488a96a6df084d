//! Design optimisation: minimise GEAF over the six free variables subject to the constraints of
//! MODEL.md, with the CMA-ES of [`crate::cmaes`] whose whole population is assessed in one batch
//! by the active engine.
//!
//! * Variables are scaled to [0, 1] by their bounds, so one step size suits all of them; the
//!   bounds are handled by CMA-ES's smooth bound transform (every asked point is inside).
//! * The objective is log10(GEAF) (rank-invariant, but it makes the tolerances meaningful).
//! * Constraints: feasibility-first ranking (Deb's rules) on the summed, dimensionless violation
//!   amounts of [`crate::constraints::Violation::amount`]: a feasible design always beats an
//!   infeasible one, infeasible ones are ranked by how far they are from feasible. This needs no
//!   penalty weight to tune, and the best design returned is the best feasible one ever
//!   evaluated, so the result is feasible whenever any feasible design was seen (the start
//!   design usually is).
//! * IPOP restarts (population doubled) refine the result.

use crate::cmaes::{minimize, CmaesError, CmaesOptions, Evaluation};
use crate::design::{Design, Problem, Var};
use crate::engine::{Assessment, Engine};
use crate::error::EngineError;
use crate::geometry::Geometry;
use crate::kinematics::inverse;
use crate::math::Real;
use crate::region::Region;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// Options of [`optimise`].
#[derive(Debug, Clone)]
pub struct OptimiseOptions {
    pub seed: u64,
    /// Initial step size in bound-scaled units (the box is [0, 1]^6).
    pub sigma0: f64,
    /// Largest number of designs assessed.
    pub max_evals: usize,
    /// IPOP restarts after the first run.
    pub restarts: usize,
    /// Stop a run when log10(GEAF) stalls within this.
    pub tol_fun: f64,
}

impl Default for OptimiseOptions {
    fn default() -> Self {
        OptimiseOptions {
            seed: 1,
            sigma0: 0.25,
            max_evals: 40_000,
            restarts: 1,
            tol_fun: 1e-7,
        }
    }
}

/// Why the optimiser could not run.
#[derive(Debug, Error)]
pub enum OptimiseError {
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error("optimiser: {0}")]
    Cmaes(#[from] CmaesError),
    #[error(
        "no feasible design was found in {evaluations} evaluations (least violated: {violations})"
    )]
    NoFeasible {
        evaluations: usize,
        violations: String,
    },
}

/// One generation of the convergence log.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LogRow {
    pub run: usize,
    pub generation: usize,
    pub evaluations: usize,
    pub popsize: usize,
    pub sigma: f64,
    /// Best feasible GEAF so far (infinite before the first feasible design).
    pub best_geaf: f64,
}

/// How close a constraint is to binding at the optimum.
#[derive(Debug, Clone, Serialize)]
pub struct Margin {
    pub constraint: String,
    /// Distance to the limit, in `unit` (>= 0 when satisfied).
    pub margin: f64,
    pub unit: &'static str,
    /// Whether the margin is below the activity tolerance.
    pub active: bool,
}

/// The result of an optimisation.
#[derive(Debug, Clone)]
pub struct OptimiseResult {
    pub best: Problem,
    pub geaf: f64,
    pub feasible: bool,
    pub evaluations: usize,
    pub seconds: f64,
    pub stop: String,
    pub restarts: usize,
    pub log: Vec<LogRow>,
    pub margins: Vec<Margin>,
}

fn to_unit(p: &Problem, d: &Design) -> Vec<f64> {
    Var::ALL
        .iter()
        .map(|&v| {
            let [lo, hi] = p.bounds.of(v);
            ((d.get(v) - lo) / (hi - lo)).clamp(0.0, 1.0)
        })
        .collect()
}

fn from_unit(p: &Problem, u: &[f64]) -> Design {
    let mut d = p.design;
    for (k, &v) in Var::ALL.iter().enumerate() {
        let [lo, hi] = p.bounds.of(v);
        d.set(v, lo + u[k].clamp(0.0, 1.0) * (hi - lo));
    }
    d
}

fn evaluation(a: &Assessment) -> Evaluation {
    let f = a.geaf_value().map_or(f64::INFINITY, f64::log10);
    Evaluation::new(f, a.violation_amount())
}

/// Minimise GEAF from `start` (its design is the first mean). `progress` sees every generation.
pub fn optimise(
    start: &Problem,
    engine: &dyn Engine,
    opts: &OptimiseOptions,
    mut progress: impl FnMut(&LogRow),
) -> Result<OptimiseResult, OptimiseError> {
    let t0 = Instant::now();
    let x0 = to_unit(start, &start.design);
    let cma = CmaesOptions {
        sigma0: opts.sigma0,
        seed: opts.seed,
        max_evals: opts.max_evals,
        tol_fun: opts.tol_fun,
        tol_x: 1e-10,
        bounds: Some((vec![0.0; 6], vec![1.0; 6])),
        ipop_restarts: opts.restarts,
        ..CmaesOptions::default()
    };
    let mut failure: Option<EngineError> = None;
    let mut log = Vec::new();
    let result = minimize(
        |xs: &[Vec<f64>]| {
            let designs: Vec<Design> = xs.iter().map(|u| from_unit(start, u)).collect();
            match engine.assess(start, &designs) {
                Ok(a) => a.iter().map(evaluation).collect(),
                Err(e) => {
                    failure.get_or_insert(e);
                    vec![Evaluation::new(f64::NAN, f64::INFINITY); xs.len()]
                }
            }
        },
        &x0,
        &cma,
        |g| {
            let row = LogRow {
                run: g.run,
                generation: g.generation,
                evaluations: g.evaluations,
                popsize: g.popsize,
                sigma: g.sigma,
                best_geaf: if g.best_violation <= 0.0 {
                    10f64.powf(g.best_f)
                } else {
                    f64::INFINITY
                },
            };
            progress(&row);
            log.push(row);
        },
    )?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    let best_design = from_unit(start, &result.best.x);
    let best = start.with_design(best_design);
    // The verdict on the returned design comes from the reference path.
    let check = crate::engine::assess_reference(&best, crate::accuracy::EafMethod::Svd);
    if !check.feasible() {
        return Err(OptimiseError::NoFeasible {
            evaluations: result.evaluations,
            violations: check
                .violations
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join("; "),
        });
    }
    Ok(OptimiseResult {
        best,
        geaf: check.geaf.geaf,
        feasible: true,
        evaluations: result.evaluations,
        seconds: t0.elapsed().as_secs_f64(),
        stop: format!("{:?}", result.stop),
        restarts: result.runs.len().saturating_sub(1),
        log,
        margins: margins(&best),
    })
}

/// Margins of every constraint at a design (positive: satisfied), and which are active.
pub fn margins(p: &Problem) -> Vec<Margin> {
    let d = &p.design;
    let g = Geometry::from_design(d);
    let mut out = Vec::new();
    let mut push = |constraint: String, margin: f64, unit: &'static str, tol: f64| {
        out.push(Margin {
            constraint,
            margin,
            unit,
            active: margin < tol,
        });
    };
    for v in Var::ALL {
        let [lo, hi] = p.bounds.of(v);
        let x = d.get(v);
        let tol = 1e-3 * (hi - lo);
        push(format!("bound {} >= {lo}", v.name()), x - lo, v.unit(), tol);
        push(format!("bound {} <= {hi}", v.name()), hi - x, v.unit(), tol);
    }
    push("R_0 >= R_B".into(), g.r0() - d.r_b, "mm", 0.5);
    let min = p.limits.joint_spacing;
    push(
        format!("pair chord >= {min}"),
        2.0 * d.r_b * (d.psi / 2.0).sin() - min,
        "mm",
        0.5,
    );
    push(
        format!("between-pairs chord >= {min}"),
        2.0 * d.r_b * (((120.0 as Real).to_radians() - d.psi) / 2.0).sin() - min,
        "mm",
        0.5,
    );
    if let Some(r) = Region::new(&g, &p.region) {
        let mut low = f64::INFINITY;
        let mut high = f64::INFINITY;
        for pose in &r.poses {
            if let Ok(s) = inverse(&g, pose) {
                for l in s.lambda {
                    low = low.min(l);
                    high = high.min(d.lambda_max - l);
                }
            }
        }
        push("workspace lambda >= 0".into(), low, "mm", 0.5);
        push("workspace lambda <= lambda_max".into(), high, "mm", 0.5);
    }
    out
}

/// Names of the active constraints.
pub fn active(margins: &[Margin]) -> Vec<String> {
    margins
        .iter()
        .filter(|m| m.active)
        .map(|m| m.constraint.clone())
        .collect()
}
