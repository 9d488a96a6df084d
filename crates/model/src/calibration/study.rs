//! One calibration study (`hsm-gpu calibrate`): the candidates, a plan of N poses, what it
//! identifies, the predicted accuracy before and after beside the greedy D-optimal plan, the
//! median of random sets and the D bound, and optionally the simulated calibration.

use super::continuous::d_bound;
use super::identifiability::{Identifiability, Indices};
use super::jacobian::{scaled_block, stack_blocks, Noise};
use super::planning::{random_sets, Criterion, Planner};
use super::pool::{self, Candidates, PoolSpec};
use super::prediction::Predictor;
use super::simulate::{simulate, SimulationReport};
use crate::design::Problem;
use crate::error::AnalysisError;
use crate::geometry::Geometry;
use crate::kinematics::Pose;
use crate::math::{Mat6x48, Real, POSE_COMPONENTS};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Random sets of N candidates a plan is judged against (docs/model.md, Calibration).
pub const RANDOM_SETS: usize = 100;

/// Where the candidates come from.
#[derive(Debug, Clone)]
pub enum Source {
    /// A pose table's rows.
    Poses(Vec<Pose>),
    /// A pool drawn in the collision-free workspace.
    Pool(PoolSpec),
}

/// What to study.
#[derive(Debug, Clone)]
pub struct StudySpec {
    pub source: Source,
    /// Poses to plan, N.
    pub poses: usize,
    pub noise: Noise,
    pub criterion: Criterion,
    /// Seed of the random sets and of the simulation (the pool has its own in [`PoolSpec`]).
    pub seed: u64,
    /// Trials of the simulated calibration, if any.
    pub simulate: Option<u64>,
}

/// Seconds spent per stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Timing {
    pub candidates: Real,
    pub plan: Real,
    pub bound: Real,
    pub random_sets: Real,
    pub simulate: Real,
}

/// A study's results (the `--json` keys of CLI.md and more).
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationReport {
    pub candidates: usize,
    pub poses: usize,
    pub criterion: Criterion,
    pub noise: Noise,
    /// m of the plan's Phi.
    pub identifiable: usize,
    /// m of every candidate together.
    pub identifiable_candidates: usize,
    pub unidentifiable: Vec<String>,
    pub indices: Indices,
    /// 0-based candidate rows, ascending.
    pub chosen: Vec<usize>,
    pub three_sigma_before: [Real; POSE_COMPONENTS],
    pub three_sigma_after: [Real; POSE_COMPONENTS],
    /// Exchanges the plan's search accepted after its greedy D start.
    pub exchanges: usize,
    /// The greedy D-optimal plan from the same candidates.
    pub greedy_d: Vec<usize>,
    pub three_sigma_after_greedy_d: [Real; POSE_COMPONENTS],
    /// Per component, the median over [`RANDOM_SETS`] random sets of N candidates.
    pub random_median_after: [Real; POSE_COMPONENTS],
    /// log det(Phi^T Phi) on the identifiable subspace of the plan.
    pub d_log_det: Real,
    /// No N-pose plan of these candidates has a larger log det ([`super::continuous`]).
    pub d_bound: Option<Real>,
    /// exp((d_log_det - d_bound) / m): at least the plan's D efficiency.
    pub d_efficiency_at_least: Option<Real>,
    pub three_sigma_after_simulated: Option<[Real; POSE_COMPONENTS]>,
    pub simulation: Option<SimulationReport>,
    pub seconds: Timing,
    #[serde(skip)]
    pub plan_poses: Vec<Pose>,
    #[serde(skip)]
    pub candidate_poses: Vec<Pose>,
}

/// Scaled blocks of Phi for candidates.
pub fn scaled_blocks(c: &Candidates, p: &Problem, noise: &Noise) -> Vec<Mat6x48> {
    let s = super::jacobian::Scaling::new(&p.budget);
    c.errors
        .par_iter()
        .map(|e| scaled_block(e, noise, &s))
        .collect()
}

/// The identification of a set of candidates and its predicted 3 sigma after calibration.
pub fn after(
    blocks: &[Mat6x48],
    chosen: &[usize],
    pred: &Predictor,
) -> (Identifiability, [Real; POSE_COMPONENTS]) {
    let phi = stack_blocks(
        chosen
            .iter()
            .map(|&k| &blocks[k])
            .collect::<Vec<_>>()
            .into_iter(),
    );
    let id = Identifiability::of_phi(&phi, chosen.len());
    let a = pred.three_sigma_after(&id);
    (id, a)
}

/// Per component, the median of 3 sigma after calibration over `sets` random sets of n.
pub fn random_median(
    blocks: &[Mat6x48],
    n: usize,
    sets: usize,
    seed: u64,
    pred: &Predictor,
) -> [Real; POSE_COMPONENTS] {
    let values: Vec<[Real; POSE_COMPONENTS]> = random_sets(blocks.len(), n, sets, seed)
        .par_iter()
        .map(|set| after(blocks, set, pred).1)
        .collect();
    std::array::from_fn(|j| {
        let mut v: Vec<Real> = values.iter().map(|x| x[j]).collect();
        v.sort_by(|a, b| a.total_cmp(b));
        let h = v.len() / 2;
        if v.len() % 2 == 1 {
            v[h]
        } else {
            0.5 * (v[h - 1] + v[h])
        }
    })
}

/// The candidates of a source.
pub fn candidates(p: &Problem, source: &Source) -> Result<Candidates, AnalysisError> {
    match source {
        Source::Poses(poses) => pool::from_poses(p, poses),
        Source::Pool(spec) => pool::draw(p, spec),
    }
}

/// Run a study.
pub fn run(p: &Problem, spec: &StudySpec) -> Result<CalibrationReport, AnalysisError> {
    let input = |field: &str, reason: String| AnalysisError::Input {
        field: field.into(),
        reason,
    };
    if !spec.noise.is_valid() {
        return Err(input(
            "noise",
            format!(
                "both sigmas must be finite and positive, got {} um, {} deg",
                spec.noise.position_um, spec.noise.orientation_deg
            ),
        ));
    }
    if spec.poses == 0 {
        return Err(input("poses", "must be at least 1".into()));
    }
    let t0 = Instant::now();
    let pred = Predictor::new(p)?;
    let mut cands = candidates(p, &spec.source)?;
    if spec.poses > cands.len() {
        return Err(input(
            "poses",
            format!(
                "asks for {} poses of {} candidates",
                spec.poses,
                cands.len()
            ),
        ));
    }
    let blocks = scaled_blocks(&cands, p, &spec.noise);
    // Only the scaled blocks are used from here (230 MB of E for 1e5 candidates).
    drop(std::mem::take(&mut cands.errors));
    let t_cand = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let planner = Planner::new(&blocks, &pred.region, &pred.scaling.kappa);
    let plan = planner.plan(spec.poses, spec.criterion);
    let t_plan = t1.elapsed().as_secs_f64();

    let (id, three_sigma_after) = after(&blocks, &plan.chosen, &pred);
    let (_, three_sigma_after_greedy_d) = after(&blocks, &plan.greedy_d, &pred);
    let g = Geometry::from_design(&p.design);
    let d_log_det: Real = id.identifiable_values().iter().map(|s| 2.0 * s.ln()).sum();

    let t2 = Instant::now();
    let bound = d_bound(&planner.reduced, spec.poses, &plan.chosen);
    let t_bound = t2.elapsed().as_secs_f64();
    let m = planner.dimension() as Real;
    let d_efficiency = bound
        .filter(|_| id.rank == planner.dimension())
        .map(|b| ((d_log_det - b.log_det_bound) / m).exp());

    let t3 = Instant::now();
    let random_median_after = random_median(&blocks, spec.poses, RANDOM_SETS, spec.seed, &pred);
    let t_random = t3.elapsed().as_secs_f64();

    let plan_poses: Vec<Pose> = plan.chosen.iter().map(|&k| cands.poses[k]).collect();
    let t4 = Instant::now();
    let simulation = match spec.simulate {
        Some(trials) => Some(simulate(p, &plan_poses, &spec.noise, trials, spec.seed)?),
        None => None,
    };
    let t_sim = t4.elapsed().as_secs_f64();
    Ok(CalibrationReport {
        candidates: cands.len(),
        poses: spec.poses,
        criterion: spec.criterion,
        noise: spec.noise,
        identifiable: id.rank,
        identifiable_candidates: planner.dimension(),
        unidentifiable: id.unidentifiable(&g, &pred.scaling),
        indices: id.indices(),
        chosen: plan.chosen.clone(),
        three_sigma_before: pred.three_sigma_before(),
        three_sigma_after,
        exchanges: plan.exchanges,
        greedy_d: plan.greedy_d.clone(),
        three_sigma_after_greedy_d,
        random_median_after,
        d_log_det,
        d_bound: bound.map(|b| b.log_det_bound),
        d_efficiency_at_least: d_efficiency,
        three_sigma_after_simulated: simulation.as_ref().map(|s| s.three_sigma_after),
        simulation,
        seconds: Timing {
            candidates: t_cand,
            plan: t_plan,
            bound: t_bound,
            random_sets: t_random,
            simulate: t_sim,
        },
        plan_poses,
        candidate_poses: cands.poses,
    })
}

/// One point of the accuracy-against-N curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    pub poses: usize,
    pub planned: [Real; POSE_COMPONENTS],
    pub random_median: [Real; POSE_COMPONENTS],
}

/// Predicted 3 sigma after calibration against N, planned and random (the figure's data).
pub fn curve(
    blocks: &[Mat6x48],
    pred: &Predictor,
    planner: &Planner,
    ns: &[usize],
    criterion: Criterion,
    seed: u64,
) -> Vec<CurvePoint> {
    ns.iter()
        .filter(|&&n| n <= blocks.len())
        .map(|&n| {
            let plan = planner.plan(n, criterion);
            CurvePoint {
                poses: n,
                planned: after(blocks, &plan.chosen, pred).1,
                random_median: random_median(blocks, n, RANDOM_SETS, seed, pred),
            }
        })
        .collect()
}
