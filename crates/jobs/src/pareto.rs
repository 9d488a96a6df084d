//! The accuracy-room front (docs/model.md, Task space and the accuracy-room front): the
//! feasible designs that no other feasible design beats in both GEAF (less is better) and the
//! collision-free workspace volume V at R = I (more is better; with an accuracy limit, the
//! accuracy-constrained volume V_T), and its hypervolume in (log10 GEAF, V in m^3) against the
//! fixed reference point (-5, 0).
//!
//! Every design a search evaluates goes through [`Evaluator`]: the whole batch is assessed by
//! the active engine (GEAF and every constraint, [`Engine::assess_levels`]), the feasible ones'
//! volumes in one more batch ([`Engine::volumes`]), and every feasible design is offered to the
//! non-dominated archive, whose hypervolume after each batch is the convergence history.
//!
//! ## The methods
//! * [`Method::EpsilonCmaes`] (the default): the epsilon-constraint method with CMA-ES. Two
//!   anchor runs find the front's ends (least GEAF, as `optimise` does; most room), then one
//!   CMA-ES run per level V_k of `points` levels evenly spaced between the ends' volumes
//!   minimises GEAF subject to V >= V_k (the shortfall (V_k - V) / V_k is one more violation
//!   amount under the feasibility-first ranking of [`hsm_model::cmaes`]), each warm-started from
//!   the archive's best design with at least V_k, with a small step. Why: the front of this
//!   problem is a one-parameter family of constrained optima that lie on constraint
//!   boundaries (bounds, stroke, rail gap); CMA-ES is what finds the GEAF optimum to 1e-3
//!   here, and a warm start from the neighbour level costs a few generations where a
//!   population method must rediscover each boundary. The levels spread the designs along
//!   the front by construction.
//! * [`Method::Nsga2`]: NSGA-II (Deb et al. 2002: non-dominated sorting, crowding distance,
//!   binary tournaments, SBX crossover and polynomial mutation, constraint domination), the
//!   alternative it is compared with on the same budget (`docs/pareto.md`).
//!
//! After the search every archived design is checked again by the reference engine (GEAF by
//! SVD and every constraint, [`hsm_engines::engine::assess_reference`]) and its volume on a finer
//! column grid ([`ParetoOptions::check_columns`]); the front and its hypervolume are those of
//! the checked values.

use crate::optimise::{assess_batch, to_unit};
use hsm_engines::engine::{assess_reference, Engine};
use hsm_model::cmaes::{minimize, CmaesError, CmaesOptions, Evaluation};
use hsm_model::design::{Design, Problem};
use hsm_model::error::EngineError;
use hsm_model::position_error::PositionAccuracy;
use hsm_model::room::{ColumnVolume, VolumeSpec};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// The hypervolume's reference point: log10 GEAF = -5, V = 0 m^3 (docs/model.md).
pub const REFERENCE_POINT: [f64; 2] = [-5.0, 0.0];

/// mm^3 per m^3.
pub const MM3_PER_M3: f64 = 1e9;

/// How the front is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// A CMA-ES run to the least GEAF, then NSGA-II seeded with what it found.
    #[default]
    Hybrid,
    /// Epsilon-constraint CMA-ES runs over volume levels, warm-started from their neighbours.
    EpsilonCmaes,
    /// NSGA-II.
    Nsga2,
}

impl Method {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Hybrid => "hybrid",
            Method::EpsilonCmaes => "eps-cmaes",
            Method::Nsga2 => "nsga2",
        }
    }
}

/// Options of [`pareto`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParetoOptions {
    pub method: Method,
    /// Designs evaluated (the budget; a batch is always finished).
    pub evals: usize,
    /// Volume levels of the epsilon-constraint method (the front's resolution); NSGA-II's
    /// population is twice this, rounded up to a multiple of 4.
    pub points: usize,
    pub seed: u64,
    /// 3 sigma limits of x, y, z (um): the room is then the accuracy-constrained volume V_T.
    pub max_error_um: Option<[f64; 3]>,
    /// Columns per side of the search's volumes.
    pub columns: usize,
    /// Columns per side of the check's volumes.
    pub check_columns: usize,
}

impl Default for ParetoOptions {
    fn default() -> Self {
        ParetoOptions {
            method: Method::Hybrid,
            evals: 10_000,
            points: 40,
            seed: 1,
            max_error_um: None,
            columns: hsm_model::room::columns::DEFAULT_COLUMNS,
            check_columns: 4 * hsm_model::room::columns::DEFAULT_COLUMNS,
        }
    }
}

/// Why no front could be computed.
#[derive(Debug, Error)]
pub enum ParetoError {
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error("pareto: {0}")]
    Cmaes(#[from] CmaesError),
    #[error("no feasible design with room was found in {0} evaluations")]
    NoFeasible(usize),
}

/// One design of the front.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrontDesign {
    #[serde(skip)]
    pub design: Design,
    /// GEAF by the reference engine.
    pub geaf: f64,
    /// Collision-free volume at R = I (m^3), on the check's grid.
    pub volume_m3: f64,
    /// Accuracy-constrained volume (m^3), with a limit.
    pub volume_accurate_m3: Option<f64>,
}

impl FrontDesign {
    /// The room that is the second objective: V_T with a limit, else V.
    pub fn room_m3(&self) -> f64 {
        self.volume_accurate_m3.unwrap_or(self.volume_m3)
    }
}

/// The hypervolume of the archive after a batch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HistoryRow {
    pub evaluations: usize,
    pub hypervolume: f64,
    /// Designs on the archive's front.
    pub front: usize,
}

/// The result of [`pareto`].
#[derive(Debug, Clone, Serialize)]
pub struct ParetoResult {
    pub method: Method,
    /// Checked, non-dominated, sorted by room (ascending).
    pub front: Vec<FrontDesign>,
    /// Of the checked front (decades x m^3).
    pub hypervolume: f64,
    /// Of the search's own archive, at the search's resolution.
    pub search_hypervolume: f64,
    pub reference_point: [f64; 2],
    pub evaluations: usize,
    pub seconds: f64,
    /// Archived designs that the check found infeasible.
    pub rejected: usize,
    pub columns: usize,
    pub check_columns: usize,
    pub history: Vec<HistoryRow>,
}

impl ParetoResult {
    /// The front's least GEAF among the designs with at least `room_m3` of room.
    pub fn best_with_room(&self, room_m3: f64) -> Option<&FrontDesign> {
        self.front
            .iter()
            .filter(|d| d.room_m3() >= room_m3)
            .min_by(|a, b| a.geaf.total_cmp(&b.geaf))
    }
}

/// The hypervolume of points (log10 GEAF, room m^3) against [`REFERENCE_POINT`]: the area of
/// the points with log10 GEAF <= -5 and room >= 0 that some point dominates.
pub fn hypervolume(points: &[(f64, f64)]) -> f64 {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(f, v)| f < REFERENCE_POINT[0] && v > REFERENCE_POINT[1])
        .collect();
    p.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.total_cmp(&b.0)));
    // Walking from the most room down, the strip of room between a point and the next one
    // down is dominated up to the least GEAF of every point at or above it.
    let mut area = 0.0;
    let mut best_f = REFERENCE_POINT[0];
    let mut walk = p.iter().peekable();
    while let Some(&(f, v)) = walk.next() {
        best_f = best_f.min(f);
        let next = walk.peek().map_or(REFERENCE_POINT[1], |q| q.1);
        area += (REFERENCE_POINT[0] - best_f) * (v - next);
    }
    area
}

/// One evaluated feasible design in the archive.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Point {
    /// log10 GEAF.
    f: f64,
    /// The room objective (m^3).
    v: f64,
    design: Design,
}

/// The non-dominated feasible designs seen, sorted by room ascending (and so GEAF ascending).
#[derive(Debug, Clone, Default)]
struct Archive {
    points: Vec<Point>,
}

impl Archive {
    fn offer(&mut self, p: Point) {
        if self
            .points
            .iter()
            .any(|q| q.f <= p.f && q.v >= p.v && (q.f < p.f || q.v > p.v || q.design == p.design))
        {
            return;
        }
        self.points.retain(|q| !(p.f <= q.f && p.v >= q.v));
        let at = self.points.partition_point(|q| q.v < p.v);
        self.points.insert(at, p);
    }

    fn hypervolume(&self) -> f64 {
        hypervolume(&self.points.iter().map(|p| (p.f, p.v)).collect::<Vec<_>>())
    }

    /// The least-GEAF design with room at least `v`.
    fn best_with_room(&self, v: f64) -> Option<&Point> {
        self.points
            .iter()
            .filter(|p| p.v >= v)
            .min_by(|a, b| a.f.total_cmp(&b.f))
    }
}

/// A design's scores: log10 GEAF (infinite where infeasible), room (m^3; 0 where infeasible)
/// and the constraint violation amount.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    pub f: f64,
    pub v: f64,
    pub violation: f64,
}

/// Evaluates batches of bound-scaled points on the engine, keeping the archive and history.
pub struct Evaluator<'a> {
    start: &'a Problem,
    engine: &'a dyn Engine,
    spec: VolumeSpec,
    accuracy: PositionAccuracy,
    archive: Archive,
    evaluations: usize,
    history: Vec<HistoryRow>,
    budget: usize,
}

impl<'a> Evaluator<'a> {
    fn new(start: &'a Problem, engine: &'a dyn Engine, opts: &ParetoOptions) -> Evaluator<'a> {
        Evaluator {
            start,
            engine,
            spec: VolumeSpec {
                columns: opts.columns,
                link_clearance: start.limits.link_clearance,
                max_error_um: opts.max_error_um,
            },
            accuracy: PositionAccuracy::new(&start.budget),
            archive: Archive::default(),
            evaluations: 0,
            history: Vec::new(),
            budget: opts.evals,
        }
    }

    fn left(&self) -> usize {
        self.budget.saturating_sub(self.evaluations)
    }

    /// Scores of the bound-scaled points `xs`, in order.
    fn evaluate(&mut self, xs: &[Vec<f64>]) -> Result<Vec<Score>, EngineError> {
        let spec = Some((&self.spec, &self.accuracy));
        let batch = assess_batch(self.engine, self.start, xs, spec)?;
        let mut out = Vec::with_capacity(xs.len());
        for ((a, room), d) in batch.assessed.iter().zip(&batch.rooms).zip(&batch.designs) {
            let Some(room) = room else {
                out.push(Score {
                    f: f64::INFINITY,
                    v: 0.0,
                    violation: a
                        .violation_amount()
                        .max(if a.feasible() { 0.0 } else { 1e-9 }),
                });
                continue;
            };
            let f = a.geaf_value().map_or(f64::INFINITY, f64::log10);
            let v = room_of(room) / MM3_PER_M3;
            out.push(Score {
                f,
                v,
                violation: 0.0,
            });
            if v > 0.0 {
                self.archive.offer(Point { f, v, design: *d });
            }
        }
        self.evaluations += xs.len();
        self.history.push(HistoryRow {
            evaluations: self.evaluations,
            hypervolume: self.archive.hypervolume(),
            front: self.archive.points.len(),
        });
        Ok(out)
    }
}

fn room_of(c: &ColumnVolume) -> f64 {
    c.volume_accurate_mm3.unwrap_or(c.volume_collision_free_mm3)
}

/// The accuracy-room front of `start`'s problem on `engine`. `progress` sees the history as it
/// grows.
pub fn pareto(
    start: &Problem,
    engine: &dyn Engine,
    opts: &ParetoOptions,
    mut progress: impl FnMut(&HistoryRow),
) -> Result<ParetoResult, ParetoError> {
    let t0 = Instant::now();
    let mut ev = Evaluator::new(start, engine, opts);
    match opts.method {
        Method::EpsilonCmaes => epsilon_cmaes(&mut ev, opts, &mut progress)?,
        Method::Nsga2 => nsga2(&mut ev, opts, &mut progress, Vec::new())?,
        Method::Hybrid => hybrid(&mut ev, opts, &mut progress)?,
    }
    if ev.archive.points.is_empty() {
        return Err(ParetoError::NoFeasible(ev.evaluations));
    }
    let search_hypervolume = ev.archive.hypervolume();
    let (front, rejected) = check(start, &ev.archive, opts);
    let hv = hypervolume(
        &front
            .iter()
            .map(|d| (d.geaf.log10(), d.room_m3()))
            .collect::<Vec<_>>(),
    );
    Ok(ParetoResult {
        method: opts.method,
        front,
        hypervolume: hv,
        search_hypervolume,
        reference_point: REFERENCE_POINT,
        evaluations: ev.evaluations,
        seconds: t0.elapsed().as_secs_f64(),
        rejected,
        columns: opts.columns,
        check_columns: opts.check_columns,
        history: ev.history,
    })
}

/// The archive checked by the reference engine and the finer volumes, then thinned to its
/// non-dominated designs; with the count of designs found infeasible.
fn check(start: &Problem, archive: &Archive, opts: &ParetoOptions) -> (Vec<FrontDesign>, usize) {
    let spec = VolumeSpec {
        columns: opts.check_columns,
        link_clearance: start.limits.link_clearance,
        max_error_um: opts.max_error_um,
    };
    let accuracy = PositionAccuracy::new(&start.budget);
    let checked: Vec<Option<FrontDesign>> = archive
        .points
        .par_iter()
        .map(|p| {
            let problem = start.with_design(p.design);
            let a = assess_reference(&problem, hsm_model::accuracy::EafMethod::Svd);
            let geaf = a.geaf_value()?;
            if !a.feasible() {
                return None;
            }
            let room = hsm_model::room::column_volume(&p.design, &spec, Some(&accuracy));
            Some(FrontDesign {
                design: p.design,
                geaf,
                volume_m3: room.volume_collision_free_mm3 / MM3_PER_M3,
                volume_accurate_m3: room.volume_accurate_mm3.map(|v| v / MM3_PER_M3),
            })
        })
        .collect();
    let rejected = checked.iter().filter(|c| c.is_none()).count();
    let mut thin = Archive::default();
    let mut by_design = Vec::new();
    for d in checked.into_iter().flatten() {
        if d.room_m3() > 0.0 {
            thin.offer(Point {
                f: d.geaf.log10(),
                v: d.room_m3(),
                design: d.design,
            });
            by_design.push(d);
        }
    }
    let front = thin
        .points
        .iter()
        .filter_map(|p| by_design.iter().find(|d| d.design == p.design).copied())
        .collect();
    (front, rejected)
}

/// The settings of one CMA-ES run of a front search.
#[derive(Debug, Clone, Copy)]
struct Run {
    sigma0: f64,
    evals: usize,
    seed: u64,
    restarts: usize,
    tol_fun: f64,
}

/// CMA-ES from `x0` (bound-scaled) minimising `objective` of the scores, within `run.evals`.
fn run_cmaes(
    ev: &mut Evaluator,
    x0: &[f64],
    run: Run,
    objective: &dyn Fn(&Score) -> Evaluation,
    progress: &mut dyn FnMut(&HistoryRow),
) -> Result<(), ParetoError> {
    let Run {
        sigma0,
        evals,
        seed,
        restarts,
        tol_fun,
    } = run;
    let evals = evals.min(ev.left());
    if evals == 0 {
        return Ok(());
    }
    let cma = CmaesOptions {
        sigma0,
        seed,
        max_evals: evals,
        tol_fun,
        tol_x: 1e-10,
        bounds: Some((vec![0.0; 6], vec![1.0; 6])),
        ipop_restarts: restarts,
        ..CmaesOptions::default()
    };
    let mut failure: Option<EngineError> = None;
    minimize(
        |xs: &[Vec<f64>]| match ev.evaluate(xs) {
            Ok(scores) => {
                if let Some(h) = ev.history.last() {
                    progress(h);
                }
                scores.iter().map(objective).collect()
            }
            Err(e) => {
                failure.get_or_insert(e);
                vec![Evaluation::new(f64::NAN, f64::INFINITY); xs.len()]
            }
        },
        x0,
        &cma,
        |_| {},
    )?;
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}

/// Share of the budget of each anchor run of the epsilon-constraint method.
const ANCHOR_SHARE: f64 = 0.15;
/// Step size (bound-scaled) of a level's run.
const LEVEL_SIGMA: f64 = 0.05;

/// The front's ends by CMA-ES from the start design: the least GEAF (the objective of
/// `optimise`, with its settings) and the most room, each with [`ANCHOR_SHARE`] of the budget.
fn anchors(
    ev: &mut Evaluator,
    opts: &ParetoOptions,
    progress: &mut dyn FnMut(&HistoryRow),
) -> Result<(), ParetoError> {
    let x0 = to_unit(ev.start, &ev.start.design);
    let anchor = ((opts.evals as f64 * ANCHOR_SHARE) as usize).max(1);
    let geaf = |s: &Score| Evaluation::new(s.f, s.violation);
    let run = Run {
        sigma0: 0.25,
        evals: anchor,
        seed: opts.seed,
        restarts: 1,
        tol_fun: 1e-7,
    };
    run_cmaes(ev, &x0, run, &geaf, progress)?;
    let room = |s: &Score| Evaluation::new(-s.v, s.violation);
    let run = Run {
        seed: opts.seed ^ 0x9E37_79B9_7F4A_7C15,
        tol_fun: 1e-6,
        ..run
    };
    run_cmaes(ev, &x0, run, &room, progress)
}

fn epsilon_cmaes(
    ev: &mut Evaluator,
    opts: &ParetoOptions,
    progress: &mut dyn FnMut(&HistoryRow),
) -> Result<(), ParetoError> {
    anchors(ev, opts, progress)?;
    volume_levels(ev, opts, opts.points.max(2), progress)
}

/// One CMA-ES run per level V_k of `levels` evenly spaced between the archive's least and most
/// room, minimising GEAF subject to V >= V_k from the archive's best design with that room,
/// sharing what is left of the budget.
fn volume_levels(
    ev: &mut Evaluator,
    opts: &ParetoOptions,
    levels: usize,
    progress: &mut dyn FnMut(&HistoryRow),
) -> Result<(), ParetoError> {
    let (Some(lo), Some(hi)) = (ev.archive.points.first(), ev.archive.points.last()) else {
        return Ok(());
    };
    let (v_lo, v_hi) = (lo.v, hi.v);
    for k in 1..levels {
        let left = ev.left();
        if left == 0 {
            break;
        }
        let target = v_lo + (v_hi - v_lo) * k as f64 / levels as f64;
        let Some(from) = ev.archive.best_with_room(target) else {
            continue;
        };
        let x = to_unit(ev.start, &from.design);
        let per = left / (levels - k);
        let level = move |s: &Score| {
            let short = if s.violation <= 0.0 && s.v < target {
                (target - s.v) / target
            } else {
                0.0
            };
            Evaluation::new(s.f, s.violation + short)
        };
        let run = Run {
            sigma0: LEVEL_SIGMA,
            evals: per,
            seed: opts.seed.wrapping_add(k as u64),
            restarts: 0,
            tol_fun: 1e-5,
        };
        run_cmaes(ev, &x, run, &level, progress)?;
    }
    Ok(())
}

/// One NSGA-II individual.
#[derive(Debug, Clone)]
struct Individual {
    x: Vec<f64>,
    s: Score,
    rank: usize,
    crowding: f64,
}

/// Constraint domination (Deb): a feasible individual beats an infeasible one, two infeasible
/// ones are ranked by violation, two feasible ones by Pareto dominance in (f, -v).
fn dominates(a: &Score, b: &Score) -> bool {
    match (a.violation <= 0.0, b.violation <= 0.0) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => a.f <= b.f && a.v >= b.v && (a.f < b.f || a.v > b.v),
    }
}

/// Non-dominated sorting and crowding distances of `pop`, in place.
fn rank_population(pop: &mut [Individual]) {
    let n = pop.len();
    let mut dominated_by = vec![0usize; n];
    let mut beats: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i != j && dominates(&pop[i].s, &pop[j].s) {
                beats[i].push(j);
            } else if i != j && dominates(&pop[j].s, &pop[i].s) {
                dominated_by[i] += 1;
            }
        }
    }
    let mut front: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    let mut rank = 0;
    while !front.is_empty() {
        for &i in &front {
            pop[i].rank = rank;
        }
        crowding(pop, &front);
        let mut next = Vec::new();
        for &i in &front {
            for &j in &beats[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        front = next;
        rank += 1;
    }
}

fn crowding(pop: &mut [Individual], front: &[usize]) {
    for &i in front {
        pop[i].crowding = 0.0;
    }
    let objectives: [fn(&Score) -> f64; 2] = [|s| s.f, |s| s.v];
    for obj in objectives {
        let mut idx = front.to_vec();
        idx.sort_by(|&a, &b| obj(&pop[a].s).total_cmp(&obj(&pop[b].s)));
        let (first, last) = (idx[0], idx[idx.len() - 1]);
        let span = obj(&pop[last].s) - obj(&pop[first].s);
        pop[first].crowding = f64::INFINITY;
        pop[last].crowding = f64::INFINITY;
        if !(span.is_finite() && span > 0.0) {
            continue;
        }
        for w in idx.windows(3) {
            let gap = (obj(&pop[w[2]].s) - obj(&pop[w[0]].s)) / span;
            pop[w[1]].crowding += gap;
        }
    }
}

/// The better of two by rank, then crowding.
fn better<'p>(a: &'p Individual, b: &'p Individual) -> &'p Individual {
    if a.rank != b.rank {
        return if a.rank < b.rank { a } else { b };
    }
    if a.crowding >= b.crowding {
        a
    } else {
        b
    }
}

/// SBX crossover and polynomial mutation parameters (Deb's usual ones).
const SBX_ETA: f64 = 15.0;
const MUTATION_ETA: f64 = 20.0;

fn sbx(rng: &mut Xoshiro256PlusPlus, a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = a.to_vec();
    let mut c2 = b.to_vec();
    if rng.random::<f64>() > 0.9 {
        return (c1, c2);
    }
    for k in 0..a.len() {
        if rng.random::<f64>() > 0.5 || (a[k] - b[k]).abs() < 1e-14 {
            continue;
        }
        let u: f64 = rng.random();
        let beta = if u <= 0.5 {
            (2.0 * u).powf(1.0 / (SBX_ETA + 1.0))
        } else {
            (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (SBX_ETA + 1.0))
        };
        let (x, y) = (a[k], b[k]);
        c1[k] = (0.5 * ((1.0 + beta) * x + (1.0 - beta) * y)).clamp(0.0, 1.0);
        c2[k] = (0.5 * ((1.0 - beta) * x + (1.0 + beta) * y)).clamp(0.0, 1.0);
    }
    (c1, c2)
}

fn mutate(rng: &mut Xoshiro256PlusPlus, x: &mut [f64]) {
    let pm = 1.0 / x.len() as f64;
    for v in x.iter_mut() {
        if rng.random::<f64>() >= pm {
            continue;
        }
        let u: f64 = rng.random();
        let delta = if u < 0.5 {
            (2.0 * u).powf(1.0 / (MUTATION_ETA + 1.0)) - 1.0
        } else {
            1.0 - (2.0 * (1.0 - u)).powf(1.0 / (MUTATION_ETA + 1.0))
        };
        *v = (*v + delta).clamp(0.0, 1.0);
    }
}

/// The hybrid: the two CMA-ES anchor runs of [`epsilon_cmaes`] (the least GEAF, the most
/// room), then NSGA-II from a population seeded with the archive's front.
fn hybrid(
    ev: &mut Evaluator,
    opts: &ParetoOptions,
    progress: &mut dyn FnMut(&HistoryRow),
) -> Result<(), ParetoError> {
    anchors(ev, opts, progress)?;
    let seeds: Vec<Vec<f64>> = ev
        .archive
        .points
        .iter()
        .map(|p| to_unit(ev.start, &p.design))
        .collect();
    nsga2(ev, opts, progress, seeds)
}

/// NSGA-II from `seeds` (bound-scaled; the start design when empty), filled up with uniform
/// points of the box.
fn nsga2(
    ev: &mut Evaluator,
    opts: &ParetoOptions,
    progress: &mut dyn FnMut(&HistoryRow),
    seeds: Vec<Vec<f64>>,
) -> Result<(), ParetoError> {
    let n = (2 * opts.points.max(2)).div_ceil(4) * 4;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    // The seeds (evenly thinned to an eighth of the population at most), the start design and uniform
    // points in the box.
    let keep = seeds.len().min(n / 8);
    let mut xs: Vec<Vec<f64>> = (0..keep)
        .map(|k| seeds[k * seeds.len() / keep.max(1)].clone())
        .collect();
    xs.push(to_unit(ev.start, &ev.start.design));
    while xs.len() < n {
        xs.push((0..6).map(|_| rng.random::<f64>()).collect());
    }
    let scores = ev.evaluate(&xs)?;
    if let Some(h) = ev.history.last() {
        progress(h);
    }
    let mut pop: Vec<Individual> = xs
        .into_iter()
        .zip(scores)
        .map(|(x, s)| Individual {
            x,
            s,
            rank: 0,
            crowding: 0.0,
        })
        .collect();
    rank_population(&mut pop);
    while ev.left() > 0 {
        let mut children = Vec::with_capacity(n);
        while children.len() < n.min(ev.left().max(2)) {
            let pick = |rng: &mut Xoshiro256PlusPlus, pop: &[Individual]| {
                let a = &pop[rng.random_range(0..pop.len())];
                let b = &pop[rng.random_range(0..pop.len())];
                better(a, b).x.clone()
            };
            let (p1, p2) = (pick(&mut rng, &pop), pick(&mut rng, &pop));
            let (mut c1, mut c2) = sbx(&mut rng, &p1, &p2);
            mutate(&mut rng, &mut c1);
            mutate(&mut rng, &mut c2);
            children.push(c1);
            children.push(c2);
        }
        let scores = ev.evaluate(&children)?;
        if let Some(h) = ev.history.last() {
            progress(h);
        }
        pop.extend(children.into_iter().zip(scores).map(|(x, s)| Individual {
            x,
            s,
            rank: 0,
            crowding: 0.0,
        }));
        rank_population(&mut pop);
        pop.sort_by(|a, b| a.rank.cmp(&b.rank).then(b.crowding.total_cmp(&a.crowding)));
        pop.truncate(n);
    }
    Ok(())
}
