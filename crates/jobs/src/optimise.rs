//! Design optimisation: minimise GEAF over the six free variables subject to the constraints of
//! docs/model.md, with the CMA-ES of [`hsm_model::cmaes`] whose whole population is assessed in
//! one batch
//! by the active engine.
//!
//! * Variables are scaled to [0, 1] by their bounds, so one step size suits all of them; the
//!   bounds are handled by CMA-ES's smooth bound transform (every asked point is inside).
//! * The objective is log10(GEAF) (rank-invariant, but it makes the tolerances meaningful).
//! * Constraints: feasibility-first ranking (Deb's rules) on the summed, dimensionless violation
//!   amounts of [`hsm_model::constraints::Violation::amount`]: a feasible design always beats an
//!   infeasible one, infeasible ones are ranked by how far they are from feasible. This needs no
//!   penalty weight to tune, and the best design returned is the best feasible one ever
//!   evaluated, so the result is feasible whenever any feasible design was seen (the start
//!   design usually is).
//! * IPOP restarts (population doubled) refine the result.
//! * [`Objective::ToleranceCost`] replaces GEAF by the designer's real objective: the cost of the
//!   cost-optimal tolerance allocation that meets an accuracy target
//!   ([`hsm_model::tolerance::allocation_cost`], a convex program solved per candidate that satisfies
//!   every constraint), with GEAF as its proxy.

use hsm_model::cmaes::{minimize, CmaesError, CmaesOptions, Evaluation};
use hsm_model::constraints::Violation;
pub use hsm_model::constraints::{active, Margin};

/// Margins of every constraint side at a design, and which are active:
/// [`hsm_model::constraints::margins`], then with a `[task]` the task's sides
/// ([`hsm_model::task::margins`], measured by the f64 reference path).
pub fn margins(p: &Problem) -> Vec<Margin> {
    let mut out = hsm_model::constraints::margins(p);
    if let Some(r) = hsm_model::task::reference_report(p, hsm_model::accuracy::EafMethod::Svd) {
        out.extend(hsm_model::task::margins(p, &r));
    }
    out
}
use hsm_engines::engine::{Assessment, Engine, LevelTable, Precision};
use hsm_model::design::{Design, Problem, Var};
use hsm_model::error::EngineError;
use hsm_model::position_error::PositionAccuracy;
use hsm_model::room::{column_volume, ColumnVolume, VolumeSpec};
use hsm_model::tolerance::{allocation_cost, Mode, Target};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// What the optimiser minimises over the feasible designs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Objective {
    /// GEAF (the paper's objective).
    #[default]
    Geaf,
    /// The cost sum c_g / t_g of the cheapest tolerances that meet `target` at every region pose.
    ToleranceCost { target: Target, mode: Mode },
}

/// Violation amount of a design that satisfies every constraint but whose tolerances cannot
/// meet the target within the process limits (ranked after every design that can).
const ALLOCATION_INFEASIBLE: f64 = 1e-3;

/// Options of [`optimise`].
#[derive(Debug, Clone)]
pub struct OptimiseOptions {
    /// What to minimise.
    pub objective: Objective,
    pub seed: u64,
    /// Initial step size in bound-scaled units (the box is [0, 1]^6).
    pub sigma0: f64,
    /// Largest number of designs assessed.
    pub max_evals: usize,
    /// IPOP restarts after the first run.
    pub restarts: usize,
    /// Stop a run when log10(GEAF) stalls within this.
    pub tol_fun: f64,
    /// The constraint `volume`: the collision-free workspace volume at R = I (the column
    /// volume of [`hsm_model::room`] on [`hsm_model::room::columns::DEFAULT_COLUMNS`] columns per
    /// side, within 0.5 % of the true volume on the paper designs) must be at least this
    /// (m^3).
    pub min_volume_m3: Option<f64>,
}

impl Default for OptimiseOptions {
    fn default() -> Self {
        OptimiseOptions {
            objective: Objective::Geaf,
            seed: 1,
            sigma0: 0.25,
            max_evals: 40_000,
            restarts: 1,
            tol_fun: 1e-7,
            min_volume_m3: None,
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
        "no feasible design was found in {evaluations} evaluations (least violated: {})",
        joined(.violations)
    )]
    NoFeasible {
        evaluations: usize,
        /// The violations of the least violated design checked (empty: none was checked).
        violations: Vec<Violation>,
    },
    #[error(
        "no feasible design with a collision-free workspace volume of at least {min_m3} m^3 was \
         found in {evaluations} evaluations (the most room of a feasible design checked: \
         {best_m3:.4} m^3; `hsm-gpu pareto` shows the room this problem can give)"
    )]
    NoRoom {
        evaluations: usize,
        min_m3: f64,
        best_m3: f64,
    },
}

fn joined(violations: &[Violation]) -> String {
    violations
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// One generation of the convergence log.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LogRow {
    pub run: usize,
    pub generation: usize,
    pub evaluations: usize,
    pub popsize: usize,
    pub sigma: f64,
    /// Best feasible objective so far: GEAF, or the tolerance cost with
    /// [`Objective::ToleranceCost`] (infinite before the first feasible design).
    pub best_geaf: f64,
}

/// The result of an optimisation.
#[derive(Debug, Clone)]
pub struct OptimiseResult {
    pub best: Problem,
    pub geaf: f64,
    /// With [`Objective::ToleranceCost`]: the allocation cost of the best design.
    pub tolerance_cost: Option<f64>,
    pub feasible: bool,
    pub evaluations: usize,
    pub seconds: f64,
    pub stop: String,
    pub restarts: usize,
    pub log: Vec<LogRow>,
    /// Every constraint's margin, the volume's last with `min_volume_m3`.
    pub margins: Vec<Margin>,
    /// With `min_volume_m3`: the best design's volume (m^3), as the constraint measures it.
    pub volume_m3: Option<f64>,
}

/// The volume constraint of [`OptimiseOptions::min_volume_m3`].
#[derive(Debug, Clone)]
struct MinVolume {
    min_m3: f64,
    spec: VolumeSpec,
    accuracy: PositionAccuracy,
    /// The most room of a design that met every other constraint in the search (m^3).
    most_seen: std::cell::Cell<f64>,
}

/// A volume margin below this share of the limit counts as active.
const VOLUME_ACTIVE: f64 = 1e-3;

impl MinVolume {
    fn new(p: &Problem, min_m3: f64) -> MinVolume {
        MinVolume {
            min_m3,
            spec: VolumeSpec {
                link_clearance: p.limits.link_clearance,
                ..VolumeSpec::default()
            },
            accuracy: PositionAccuracy::new(&p.budget),
            most_seen: std::cell::Cell::new(0.0),
        }
    }

    /// The shortfall's violation amount: (V_min - V) / V_min, 0 when met.
    fn amount(&self, volume_m3: f64) -> f64 {
        ((self.min_m3 - volume_m3) / self.min_m3).max(0.0)
    }

    /// The volume of the constraint (m^3), in f64 on the host: the same column volume as
    /// the search's, whatever engine ran it.
    fn check(&self, d: &Design) -> f64 {
        column_volume(d, &self.spec, None).volume_collision_free_mm3 / 1e9
    }

    fn margin(&self, volume_m3: f64) -> Margin {
        let margin = volume_m3 - self.min_m3;
        Margin {
            constraint: format!("volume >= {} m^3", self.min_m3),
            margin,
            unit: "m^3",
            active: margin < VOLUME_ACTIVE * self.min_m3,
        }
    }
}

/// Bound-scaled coordinates (the box [0, 1]^6) of design `d`'s free variables.
pub(crate) fn to_unit(p: &Problem, d: &Design) -> Vec<f64> {
    Var::ALL
        .iter()
        .map(|&v| {
            let [lo, hi] = p.bounds.of(v);
            ((d.get(v) - lo) / (hi - lo)).clamp(0.0, 1.0)
        })
        .collect()
}

/// The free variables (file units, [`Var::ALL`] order) of bound-scaled point `u`.
pub(crate) fn unit_values(p: &Problem, u: &[f64]) -> [f64; 6] {
    std::array::from_fn(|k| {
        let [lo, hi] = p.bounds.of(Var::ALL[k]);
        lo + u[k].clamp(0.0, 1.0) * (hi - lo)
    })
}

fn from_unit(p: &Problem, u: &[f64]) -> Design {
    p.design.with_free_vector(&unit_values(p, u))
}

/// log10 of the allocation cost of a design that satisfies every constraint.
fn cost_evaluation(p: &Problem, target: &Target, mode: Mode) -> Evaluation {
    match allocation_cost(p, target, mode) {
        Ok(c) if c.is_finite() && c > 0.0 => Evaluation::new(c.log10(), 0.0),
        _ => Evaluation::new(f64::INFINITY, ALLOCATION_INFEASIBLE),
    }
}

fn evaluation(a: &Assessment) -> Evaluation {
    let f = a.geaf_value().map_or(f64::INFINITY, f64::log10);
    Evaluation::new(f, a.violation_amount())
}

/// One batch of a search, evaluated as every search here does it.
pub(crate) struct Batch {
    /// The designs of the bound-scaled points, in order.
    pub designs: Vec<Design>,
    pub assessed: Vec<Assessment>,
    /// With a room to measure: the volume of each design that meets every constraint and has
    /// a GEAF (None for the others, and for all without one).
    pub rooms: Vec<Option<ColumnVolume>>,
}

/// The bound-scaled points `xs` on `start` as one level table (six values per design: an
/// engine may build the designs itself; the same designs are built here for the caller),
/// assessed on `engine` in one batch, and with `room` (the volume's spec and the budget's
/// accuracy model) the feasible designs' volumes in one more.
pub(crate) fn assess_batch(
    engine: &dyn Engine,
    start: &Problem,
    xs: &[Vec<f64>],
    room: Option<(&VolumeSpec, &PositionAccuracy)>,
) -> Result<Batch, EngineError> {
    let values: Vec<[f64; 6]> = xs.iter().map(|u| unit_values(start, u)).collect();
    let table = LevelTable::list(start.design, &values);
    let designs: Vec<Design> = (0..xs.len() as u64).map(|k| table.design(k)).collect();
    let assessed = engine.assess_levels(start, &table, 0..xs.len() as u64)?;
    let mut rooms = vec![None; designs.len()];
    if let Some((spec, accuracy)) = room {
        let met: Vec<usize> = (0..designs.len())
            .filter(|&k| assessed[k].feasible() && assessed[k].geaf_value().is_some())
            .collect();
        let picked: Vec<Design> = met.iter().map(|&k| designs[k]).collect();
        for (&k, v) in met.iter().zip(engine.volumes(&picked, spec, accuracy)?) {
            rooms[k] = Some(v);
        }
    }
    Ok(Batch {
        designs,
        assessed,
        rooms,
    })
}

/// One CMA-ES search on `engine` from `x0` (bound-scaled), logging into `log` with
/// evaluations and run numbers continued from what is there, and keeping the best feasible
/// designs in `archive`.
#[allow(clippy::too_many_arguments)]
fn search(
    start: &Problem,
    objective: Objective,
    room: Option<&MinVolume>,
    engine: &dyn Engine,
    x0: &[f64],
    cma: &CmaesOptions,
    archive: &mut Archive,
    log: &mut Vec<LogRow>,
    progress: &mut dyn FnMut(&LogRow),
) -> Result<hsm_model::cmaes::CmaesResult, OptimiseError> {
    let (eval0, run0) = log.last().map_or((0, 0), |r| (r.evaluations, r.run + 1));
    let best0 = log.last().map_or(f64::INFINITY, |r| r.best_geaf);
    let mut failure: Option<EngineError> = None;
    let result = minimize(
        |xs: &[Vec<f64>]| {
            let spec = room.map(|r| (&r.spec, &r.accuracy));
            match assess_batch(engine, start, xs, spec) {
                Ok(Batch {
                    designs,
                    assessed,
                    rooms,
                }) => {
                    let mut evals: Vec<Evaluation> = assessed.iter().map(evaluation).collect();
                    if let Some(room) = room {
                        for (e, v) in evals.iter_mut().zip(&rooms) {
                            if let Some(v) = v {
                                let m3 = v.volume_collision_free_mm3 / 1e9;
                                room.most_seen.set(room.most_seen.get().max(m3));
                                e.violation += room.amount(m3);
                            }
                        }
                    }
                    if let Objective::ToleranceCost { target, mode } = objective {
                        evals.par_iter_mut().zip(&designs).for_each(|(e, d)| {
                            if e.violation <= 0.0 && e.f.is_finite() {
                                *e = cost_evaluation(&start.with_design(*d), &target, mode);
                            }
                        });
                    }
                    for (e, d) in evals.iter().zip(&designs) {
                        if e.violation <= 0.0 && e.f.is_finite() {
                            archive.offer(e.f, *d);
                        }
                    }
                    evals
                }
                Err(e) => {
                    failure.get_or_insert(e);
                    vec![Evaluation::new(f64::NAN, f64::INFINITY); xs.len()]
                }
            }
        },
        x0,
        cma,
        |g| {
            let found = if g.best_violation <= 0.0 {
                10f64.powf(g.best_f)
            } else {
                f64::INFINITY
            };
            let row = LogRow {
                run: run0 + g.run,
                generation: g.generation,
                evaluations: eval0 + g.evaluations,
                popsize: g.popsize,
                sigma: g.sigma,
                best_geaf: found.min(best0),
            };
            progress(&row);
            log.push(row);
        },
    )?;
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(result),
    }
}

/// Minimise GEAF from `start` (its design is the first mean) on `engine`. `progress` sees every
/// generation.
///
/// On an f32 engine the result is polished by a short search on `polish` (an f64 engine, the
/// fast CPU engine in the command line) from the f32 optimum: the optimum lies on constraint
/// boundaries (the stroke limit), where f32 verdicts can differ from the f64 reference's. An
/// f64 `engine` is not polished and `polish` is not used.
pub fn optimise(
    start: &Problem,
    engine: &dyn Engine,
    polish: &dyn Engine,
    opts: &OptimiseOptions,
    mut progress: impl FnMut(&LogRow),
) -> Result<OptimiseResult, OptimiseError> {
    let t0 = Instant::now();
    let room = opts.min_volume_m3.map(|v| MinVolume::new(start, v));
    let mut x0 = to_unit(start, &start.design);
    let mut room_evals = 0;
    if let Some(r) = &room {
        // Room first: a start design short of it is moved to a design with it, so that the
        // GEAF search starts feasible (from the paper's initial design, a search ranked on
        // the summed shortfall alone stalls near 0.7 m^3 where the front reaches 3).
        let (x, evals) = reach_room(start, r, engine, opts)?;
        x0 = x;
        room_evals = evals;
    }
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
    let mut log = Vec::new();
    let mut archive = Archive::new(ARCHIVE);
    let first = search(
        start,
        opts.objective,
        room.as_ref(),
        engine,
        &x0,
        &cma,
        &mut archive,
        &mut log,
        &mut progress,
    )?;
    let mut evaluations = first.evaluations + room_evals;
    let mut restarts = first.runs.len().saturating_sub(1);
    let mut stop = format!("{:?}", first.stop);
    // Candidates for the reference check, best first.
    let mut candidates = vec![from_unit(start, &first.best.x)];
    candidates.extend(archive.sorted());
    if engine.precision() == Precision::F32 && evaluations < opts.max_evals {
        let polish_opts = CmaesOptions {
            sigma0: POLISH_SIGMA,
            seed: opts.seed ^ 0x5DEE_CE66_D1CE_4E5B,
            max_evals: POLISH_EVALS.min(opts.max_evals - evaluations),
            ipop_restarts: 0,
            ..cma.clone()
        };
        let mut polish_archive = Archive::new(ARCHIVE);
        let polish = search(
            start,
            opts.objective,
            room.as_ref(),
            polish,
            &first.best.x,
            &polish_opts,
            &mut polish_archive,
            &mut log,
            &mut progress,
        )?;
        evaluations += polish.evaluations;
        restarts += 1;
        stop = format!("{:?} (f64 polish: {:?})", first.stop, polish.stop);
        let mut polished = vec![from_unit(start, &polish.best.x)];
        polished.extend(polish_archive.sorted());
        polished.append(&mut candidates);
        candidates = polished;
    }
    // The verdict on the returned design comes from the reference path.
    let mut least: Option<Assessment> = None;
    let mut found = None;
    // The most room of a feasible candidate that lacks it.
    let mut most_room: f64 = 0.0;
    for d in candidates {
        let p = start.with_design(d);
        let check = hsm_engines::engine::assess_reference(&p, hsm_model::accuracy::EafMethod::Svd);
        let volume = room.as_ref().map(|r| r.check(&d));
        let roomy = match (&room, volume) {
            (Some(r), Some(v)) => r.amount(v) <= 0.0,
            _ => true,
        };
        if check.feasible() && roomy {
            found = Some((p, check, volume));
            break;
        }
        if check.feasible() {
            most_room = most_room.max(volume.unwrap_or(0.0));
            continue;
        }
        if least
            .as_ref()
            .is_none_or(|l| check.violation_amount() < l.violation_amount())
        {
            least = Some(check);
        }
    }
    let Some((best, check, volume_m3)) = found else {
        if let Some(r) = room
            .as_ref()
            .filter(|r| r.most_seen.get().max(most_room) < r.min_m3)
        {
            return Err(OptimiseError::NoRoom {
                evaluations,
                min_m3: r.min_m3,
                best_m3: r.most_seen.get().max(most_room),
            });
        }
        return Err(OptimiseError::NoFeasible {
            evaluations,
            violations: least.map(|c| c.violations).unwrap_or_default(),
        });
    };
    let tolerance_cost = match opts.objective {
        Objective::Geaf => None,
        Objective::ToleranceCost { target, mode } => allocation_cost(&best, &target, mode).ok(),
    };
    Ok(OptimiseResult {
        best,
        geaf: check.geaf.geaf,
        tolerance_cost,
        feasible: true,
        evaluations,
        seconds: t0.elapsed().as_secs_f64(),
        stop,
        restarts,
        log,
        margins: {
            let mut m = margins(&best);
            if let (Some(r), Some(v)) = (&room, volume_m3) {
                m.push(r.margin(v));
            }
            m
        },
        volume_m3,
    })
}

/// Share of the budget the room-first search may take.
const ROOM_SHARE: usize = 4;

/// A bound-scaled point with at least `room`'s volume that meets every other constraint, by
/// CMA-ES maximising the volume from the start design (stopping once it is reached), and the
/// evaluations it took; the start itself when it has the room already.
fn reach_room(
    start: &Problem,
    room: &MinVolume,
    engine: &dyn Engine,
    opts: &OptimiseOptions,
) -> Result<(Vec<f64>, usize), OptimiseError> {
    let x0 = to_unit(start, &start.design);
    let mut failure: Option<EngineError> = None;
    let cma = CmaesOptions {
        sigma0: opts.sigma0,
        seed: opts.seed ^ 0x243F_6A88_85A3_08D3,
        max_evals: (opts.max_evals / ROOM_SHARE).max(1),
        // Enough margin that the constraint's own check meets it.
        ftarget: Some(-room.min_m3 * 1.001),
        tol_fun: 1e-9,
        tol_x: 1e-10,
        bounds: Some((vec![0.0; 6], vec![1.0; 6])),
        ipop_restarts: 2,
        ..CmaesOptions::default()
    };
    let r = minimize(
        |xs: &[Vec<f64>]| match assess_batch(engine, start, xs, Some((&room.spec, &room.accuracy)))
        {
            Ok(b) => b
                .assessed
                .iter()
                .zip(&b.rooms)
                .map(|(a, v)| match v {
                    Some(v) => {
                        let m3 = v.volume_collision_free_mm3 / 1e9;
                        room.most_seen.set(room.most_seen.get().max(m3));
                        Evaluation::new(-m3, 0.0)
                    }
                    None => Evaluation::new(0.0, a.violation_amount().max(1e-12)),
                })
                .collect(),
            Err(e) => {
                failure.get_or_insert(e);
                vec![Evaluation::new(f64::NAN, f64::INFINITY); xs.len()]
            }
        },
        &x0,
        &cma,
        |_| {},
    )?;
    if let Some(e) = failure {
        return Err(e.into());
    }
    let reached = r.best.violation <= 0.0 && -r.best.f >= room.min_m3;
    Ok((if reached { r.best.x } else { x0 }, r.evaluations))
}

/// Step size (bound-scaled) of the f64 polish after an f32 search.
const POLISH_SIGMA: f64 = 1e-3;
/// Largest number of evaluations of the polish.
const POLISH_EVALS: usize = 5000;

/// Feasible designs kept for the final reference check.
const ARCHIVE: usize = 256;

/// The best `cap` feasible designs seen (by objective), distinct by value.
struct Archive {
    cap: usize,
    items: Vec<(f64, Design)>,
}

impl Archive {
    fn new(cap: usize) -> Archive {
        Archive {
            cap,
            items: Vec::with_capacity(cap + 1),
        }
    }

    fn offer(&mut self, f: f64, d: Design) {
        let full = self.items.len() >= self.cap;
        if full && f >= self.items[self.items.len() - 1].0 {
            return;
        }
        let at = self.items.partition_point(|(g, _)| *g < f);
        if self.items.get(at).is_some_and(|(g, e)| *g == f && *e == d) {
            return;
        }
        self.items.insert(at, (f, d));
        self.items.truncate(self.cap);
    }

    /// Best first.
    fn sorted(&self) -> impl Iterator<Item = Design> + '_ {
        self.items.iter().map(|(_, d)| *d)
    }
}
