//! Ask/tell CMA-ES (covariance matrix adaptation evolution strategy) on `nalgebra`.
//!
//! The algorithm follows N. Hansen, *The CMA Evolution Strategy: A Tutorial* (2016,
//! arXiv:1604.00772) with the pycma 4.x defaults:
//!
//! * population `lambda = 4 + floor(3 ln n)`, parent number `mu = floor(lambda / 2)`,
//!   log-decreasing recombination weights `w_i ∝ ln((lambda + 1) / 2) - ln i`;
//! * cumulative step-size adaptation (CSA) with the tutorial's `c_sigma`, `d_sigma`
//!   (the exponent of the step-size change is capped at 1, as in pycma);
//! * rank-one and rank-mu covariance updates with the `h_sigma` stall of the rank-one
//!   path;
//! * **active CMA**: the worse half of the population gets negative weights scaled by
//!   `min(alpha_mu^-, alpha_mu_eff^-, alpha_posdef^-)` (tutorial eq. 53) and, in the
//!   covariance update, rescaled by `n / |C^{-1/2} y_i|^2`;
//! * lazy eigendecomposition of `C` (`nalgebra::SymmetricEigen`) every
//!   `max(1, floor(1 / (c1 + c_mu) / n / 10))` generations, symmetry enforced.
//!
//! All randomness comes from a [`Xoshiro256PlusPlus`] generator seeded with
//! [`CmaesOptions::seed`]; the same seed and the same fitness values give
//! bit-identical runs.
//!
//! # Batch (ask/tell) use
//!
//! [`Cmaes::ask`] returns the whole population, the caller evaluates it at once
//! (e.g. on a GPU) and passes the fitness values back with [`Cmaes::tell`] or, for
//! constrained problems, [`Cmaes::tell_constrained`]. [`minimize`] wraps this loop and
//! adds IPOP restarts.
//!
//! # Ranking and constraints
//!
//! Candidates are ranked feasibility-first (Deb's rules): a feasible candidate
//! (violation `<= 0`) beats an infeasible one (violation `> 0`); feasible candidates
//! are ordered by `f`, infeasible ones by their violation (their `f` is ignored).
//! Worst of all rank, in order of appearance, feasible candidates with a non-finite
//! `f` (NaN, `±inf`) and candidates whose violation is NaN or `+inf`. Nothing panics
//! on such values.
//!
//! # Bounds
//!
//! Box bounds are handled with the smooth transformation of pycma's `BoundTransform`
//! (`BoxConstraintsLinQuadTransformation`): the internal ("genotype") distribution is
//! unbounded and every coordinate is mapped through a function that is the identity
//! in the interior, quadratic in a margin of width `a = min((hi - lo) / 2,
//! (1 + |bound|) / 20)` next to each bound (reaching the bound with zero slope), and
//! continued periodically (by reflection) outside. Every point returned by
//! [`Cmaes::ask`] therefore lies in `[lo, hi]`, and an optimum on a bound corresponds
//! to a smooth, non-degenerate optimum of the internal problem, so it is found to
//! full precision. Bounds may be infinite on one or both sides per coordinate.
//! Internal stopping tolerances (`tol_x`) are measured in genotype coordinates,
//! which coincide with the user's coordinates in the interior.

#![warn(missing_docs)]

use std::cmp::Ordering;
use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Errors reported for invalid input. No function of this module panics on bad input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CmaesError {
    /// The start point has no coordinates.
    #[error("x0 must have at least one coordinate")]
    EmptyX0,
    /// A coordinate of the start point is NaN or infinite.
    #[error("x0[{index}] = {value} is not finite")]
    NonFiniteX0 {
        /// Offending coordinate.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The initial step size is not finite and positive.
    #[error("sigma0 = {sigma0} must be finite and > 0")]
    InvalidSigma {
        /// The rejected step size.
        sigma0: f64,
    },
    /// The bound vectors do not have the dimension of `x0`.
    #[error("bounds have lengths (lower {lower}, upper {upper}), expected {expected}")]
    BoundsDimensionMismatch {
        /// Dimension of `x0`.
        expected: usize,
        /// Length of the lower-bound vector.
        lower: usize,
        /// Length of the upper-bound vector.
        upper: usize,
    },
    /// A bound pair is not `lower < upper` (or is NaN).
    #[error("bounds[{index}]: lower {lower} must be < upper {upper}")]
    InvalidBounds {
        /// Offending coordinate.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The start point lies outside the bounds.
    #[error("x0[{index}] = {value} lies outside [{lower}, {upper}]")]
    X0OutOfBounds {
        /// Offending coordinate.
        index: usize,
        /// Its value.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The population size is below 2.
    #[error("popsize = {popsize} must be >= 2")]
    InvalidPopsize {
        /// The rejected population size.
        popsize: usize,
    },
    /// The evaluation budget is zero.
    #[error("max_evals = {max_evals} must be >= 1")]
    InvalidMaxEvals {
        /// The rejected budget.
        max_evals: usize,
    },
    /// A tolerance is negative or NaN.
    #[error("{name} = {value} must be >= 0 and not NaN")]
    InvalidTolerance {
        /// Option name (`"tol_fun"` or `"tol_x"`).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The target value is NaN.
    #[error("ftarget = {ftarget} must not be NaN")]
    InvalidFtarget {
        /// The rejected target.
        ftarget: f64,
    },
    /// The IPOP population growth factor is not finite and `> 1`.
    #[error("ipop_factor = {factor} must be finite and > 1")]
    InvalidIpopFactor {
        /// The rejected factor.
        factor: f64,
    },
    /// The number of fitness values does not match the population size.
    #[error("got {got} fitness values, expected {expected}")]
    FitnessLengthMismatch {
        /// Population size.
        expected: usize,
        /// Number of values received.
        got: usize,
    },
    /// The number of constraint violations does not match the population size.
    #[error("got {got} constraint violations, expected {expected}")]
    ViolationLengthMismatch {
        /// Population size.
        expected: usize,
        /// Number of values received.
        got: usize,
    },
    /// `tell` was called without a preceding `ask`.
    #[error("tell called without a pending population (call ask first)")]
    NoPendingPopulation,
}

/// Where IPOP restarts (runs after the first) start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RestartFrom {
    /// Restart from the user's `x0` (pycma's default).
    #[default]
    X0,
    /// Restart from a point drawn uniformly in the box (seeded); coordinates that
    /// are not bounded on both sides keep their `x0` value.
    UniformInBounds,
}

/// Options of a CMA-ES run (and of [`minimize`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CmaesOptions {
    /// Initial step size (standard deviation of every coordinate). Default 1.0.
    pub sigma0: f64,
    /// Population size `lambda`; `None` for the default `4 + floor(3 ln n)`.
    pub popsize: Option<usize>,
    /// Seed of the random generator. Default 0.
    pub seed: u64,
    /// Evaluation budget (over all restarts in [`minimize`]). A generation is always
    /// evaluated completely, so the budget can be exceeded by less than one
    /// population. Default 100 000.
    pub max_evals: usize,
    /// Stop as soon as a feasible candidate with `f <= ftarget` was evaluated.
    /// Default `None`.
    pub ftarget: Option<f64>,
    /// Stop when the range of the best `f` values of the last
    /// `10 + ceil(30 n / lambda)` generations and the range of the current
    /// generation's `f` values are both below `tol_fun` (only while feasible).
    /// Default 1e-12.
    pub tol_fun: f64,
    /// Stop when `sigma * max(|p_c,i|, sqrt(C_ii)) < tol_x` for every coordinate.
    /// Default 1e-11.
    pub tol_x: f64,
    /// Box bounds `(lower, upper)`, one entry per coordinate, `lower < upper`;
    /// entries may be infinite. Default `None` (unbounded).
    pub bounds: Option<(Vec<f64>, Vec<f64>)>,
    /// Number of IPOP restarts [`minimize`] may do after the first run. Default 0.
    pub ipop_restarts: usize,
    /// Factor by which the population grows at each restart. Default 2.
    pub ipop_factor: f64,
    /// Start point of restarts. Default [`RestartFrom::X0`].
    pub restart_from: RestartFrom,
    /// Active CMA (negative weights). Default `true`.
    pub active: bool,
}

impl Default for CmaesOptions {
    fn default() -> Self {
        Self {
            sigma0: 1.0,
            popsize: None,
            seed: 0,
            max_evals: 100_000,
            ftarget: None,
            tol_fun: 1e-12,
            tol_x: 1e-11,
            bounds: None,
            ipop_restarts: 0,
            ipop_factor: 2.0,
            restart_from: RestartFrom::X0,
            active: true,
        }
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// A feasible candidate reached `ftarget`.
    FTarget,
    /// The evaluation budget is spent.
    MaxEvals,
    /// Recent best values and the current generation's values vary less than `tol_fun`.
    TolFun,
    /// The search distribution is narrower than `tol_x` in every coordinate.
    TolX,
    /// The condition number of `C` exceeds 1e14.
    ConditionCov,
    /// Adding 0.1 standard deviations along a principal axis does not change the mean.
    NoEffectAxis,
    /// Adding 0.2 standard deviations in a coordinate does not change the mean.
    NoEffectCoord,
    /// The step size or the covariance matrix became non-finite or degenerate.
    NumericalError,
}

/// Result of one evaluation of the objective (used by [`minimize`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Objective value (to be minimised).
    pub f: f64,
    /// Constraint violation; `<= 0` means feasible.
    pub violation: f64,
}

impl Evaluation {
    /// An evaluation with objective `f` and constraint violation `violation`.
    pub fn new(f: f64, violation: f64) -> Self {
        Self { f, violation }
    }

    /// A feasible evaluation with objective `f`.
    pub fn feasible(f: f64) -> Self {
        Self { f, violation: 0.0 }
    }
}

impl From<f64> for Evaluation {
    fn from(f: f64) -> Self {
        Self::feasible(f)
    }
}

/// An evaluated point (in user coordinates, i.e. inside the bounds).
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The point.
    pub x: Vec<f64>,
    /// Its objective value.
    pub f: f64,
    /// Its constraint violation (`<= 0`: feasible).
    pub violation: f64,
}

impl Candidate {
    /// Whether the candidate is feasible (violation `<= 0`, not NaN).
    pub fn is_feasible(&self) -> bool {
        self.violation <= 0.0
    }
}

/// Progress report after each generation of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationInfo {
    /// Run index (0 for the first run, `k` after `k` restarts).
    pub run: usize,
    /// Generation number within the run (1 after the first `tell`).
    pub generation: usize,
    /// Evaluations so far, over all runs.
    pub evaluations: usize,
    /// Population size of the run.
    pub popsize: usize,
    /// Step size after the update.
    pub sigma: f64,
    /// Objective value of the best candidate so far (over all runs, ranked as
    /// described in the module docs).
    pub best_f: f64,
    /// Violation of the best candidate so far.
    pub best_violation: f64,
    /// Objective value of this generation's best-ranked candidate.
    pub generation_best_f: f64,
    /// Violation of this generation's best-ranked candidate.
    pub generation_best_violation: f64,
}

/// Summary of one run (the first run or an IPOP restart) of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Population size.
    pub popsize: usize,
    /// Start point of the run.
    pub x0: Vec<f64>,
    /// Generations done.
    pub generations: usize,
    /// Evaluations done in this run.
    pub evaluations: usize,
    /// Why the run stopped.
    pub stop: StopReason,
    /// Best candidate of the run.
    pub best: Candidate,
}

/// Result of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct CmaesResult {
    /// Best candidate over all runs: the best feasible candidate ever evaluated if
    /// any exists, otherwise the one with the smallest violation.
    pub best: Candidate,
    /// Evaluations over all runs.
    pub evaluations: usize,
    /// Stop reason of the last run.
    pub stop: StopReason,
    /// One summary per run; `runs.len() - 1` restarts were done.
    pub runs: Vec<RunSummary>,
    /// One entry per generation, over all runs.
    pub log: Vec<GenerationInfo>,
}

/// Default population size `4 + floor(3 ln n)` for dimension `n`.
pub fn default_popsize(n: usize) -> usize {
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

/// Strategy parameters (tutorial Table 1).
#[derive(Debug, Clone)]
struct Params {
    n: usize,
    lambda: usize,
    mu: usize,
    /// All `lambda` weights; positive ones sum to 1, negative ones to
    /// `-min(alpha_mu^-, alpha_mueff^-, alpha_posdef^-)` (0 if not active).
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    damps: f64,
    c1: f64,
    cmu: f64,
    chi_n: f64,
    eigen_interval: usize,
    hist_len: usize,
}

impl Params {
    fn new(n: usize, lambda: usize, active: bool) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let half = ((lambda as f64) + 1.0) / 2.0;
        let raw: Vec<f64> = (1..=lambda).map(|i| half.ln() - (i as f64).ln()).collect();
        let pos_sum: f64 = raw.iter().filter(|w| **w > 0.0).sum();
        let pos_sq: f64 = raw.iter().filter(|w| **w > 0.0).map(|w| w * w).sum();
        let mueff = pos_sum * pos_sum / pos_sq;
        let neg_sum: f64 = raw.iter().filter(|w| **w < 0.0).map(|w| -w).sum();
        let neg_sq: f64 = raw.iter().filter(|w| **w < 0.0).map(|w| w * w).sum();

        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let alpha_cov = 2.0;
        let c1 = alpha_cov / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(
            alpha_cov * (mueff - 2.0 + 1.0 / mueff)
                / ((nf + 2.0).powi(2) + alpha_cov * mueff / 2.0),
        );
        let cmu = cmu.max(0.0);

        let neg_scale = if active && neg_sum > 0.0 && cmu > 0.0 {
            let mueff_neg = neg_sum * neg_sum / neg_sq;
            let alpha_mu = 1.0 + c1 / cmu;
            let alpha_mueff = 1.0 + 2.0 * mueff_neg / (mueff + 2.0);
            let alpha_posdef = (1.0 - c1 - cmu) / (nf * cmu);
            alpha_mu.min(alpha_mueff).min(alpha_posdef).max(0.0) / neg_sum
        } else {
            0.0
        };
        let weights = raw
            .iter()
            .map(|&w| if w > 0.0 { w / pos_sum } else { w * neg_scale })
            .collect();

        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let eigen_interval = ((1.0 / (c1 + cmu) / nf / 10.0).floor() as usize).max(1);
        let hist_len = 10 + (30.0 * nf / lambda as f64).ceil() as usize;
        Self {
            n,
            lambda,
            mu,
            weights,
            mueff,
            cc,
            cs,
            damps,
            c1,
            cmu,
            chi_n,
            eigen_interval,
            hist_len,
        }
    }
}

/// Per-coordinate smooth box transformation (pycma's `BoundTransform`).
#[derive(Debug, Clone)]
struct BoundTransform {
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Width of the quadratic margin at the lower bound.
    al: Vec<f64>,
    /// Width of the quadratic margin at the upper bound.
    au: Vec<f64>,
}

impl BoundTransform {
    fn new(lo: Vec<f64>, hi: Vec<f64>) -> Self {
        let margin = |b: f64, other: f64| {
            let width = (other - b).abs();
            ((1.0 + b.abs()) / 20.0).min(width / 2.0)
        };
        let al = lo
            .iter()
            .zip(&hi)
            .map(|(&l, &h)| if l.is_finite() { margin(l, h) } else { 0.0 })
            .collect();
        let au = lo
            .iter()
            .zip(&hi)
            .map(|(&l, &h)| if h.is_finite() { margin(h, l) } else { 0.0 })
            .collect();
        Self { lo, hi, al, au }
    }

    /// Genotype -> phenotype for coordinate `i`; the result lies in `[lo_i, hi_i]`.
    fn forward(&self, i: usize, x: f64) -> f64 {
        let (lb, ub, al, au) = (self.lo[i], self.hi[i], self.al[i], self.au[i]);
        let (lf, uf) = (lb.is_finite(), ub.is_finite());
        if !lf && !uf {
            return x;
        }
        if x.is_nan() {
            return if lf && uf {
                lb + (ub - lb) / 2.0
            } else if lf {
                lb
            } else {
                ub
            };
        }
        let mut x = x;
        if lf && uf {
            let period = 2.0 * (ub - lb + al + au);
            let start = lb - al;
            if x < start || x >= start + period {
                x -= period * ((x - start) / period).floor();
            }
            if x > ub + au {
                x = 2.0 * (ub + au) - x;
            }
        } else if lf {
            if x < lb - al {
                x = 2.0 * (lb - al) - x;
            }
        } else if x > ub + au {
            x = 2.0 * (ub + au) - x;
        }
        let y = if lf && x < lb + al {
            lb + (x - (lb - al)).powi(2) / (4.0 * al)
        } else if uf && x > ub - au {
            ub - (x - (ub + au)).powi(2) / (4.0 * au)
        } else {
            x
        };
        y.max(lb).min(ub)
    }

    /// Phenotype in `[lo_i, hi_i]` -> genotype (a preimage of [`Self::forward`]).
    fn inverse(&self, i: usize, y: f64) -> f64 {
        let (lb, ub, al, au) = (self.lo[i], self.hi[i], self.al[i], self.au[i]);
        if lb.is_finite() && y < lb + al {
            lb - al + 2.0 * (al * (y - lb)).max(0.0).sqrt()
        } else if ub.is_finite() && y > ub - au {
            ub + au - 2.0 * (au * (ub - y)).max(0.0).sqrt()
        } else {
            y
        }
    }

    /// Shifts a genotype coordinate by whole periods into the fundamental domain
    /// (an exact symmetry of the transformation); identity unless both bounds are
    /// finite.
    fn wrap(&self, i: usize, x: f64) -> f64 {
        let (lb, ub, al, au) = (self.lo[i], self.hi[i], self.al[i], self.au[i]);
        if !(lb.is_finite() && ub.is_finite() && x.is_finite()) {
            return x;
        }
        let period = 2.0 * (ub - lb + al + au);
        let start = lb - al - period / 4.0;
        if x < start || x >= start + period {
            x - period * ((x - start) / period).floor()
        } else {
            x
        }
    }
}

/// Ranking key: (class, value); smaller is better. See the module docs.
fn rank_key(f: f64, violation: f64) -> (u8, f64) {
    if violation.is_nan() || violation == f64::INFINITY {
        (2, 0.0)
    } else if violation > 0.0 {
        (1, violation)
    } else if f.is_finite() {
        (0, f)
    } else {
        (2, 0.0)
    }
}

fn cmp_key(a: (u8, f64), b: (u8, f64)) -> Ordering {
    a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
}

/// A sampled population waiting for its fitness values.
#[derive(Debug, Clone)]
struct Pending {
    /// Standard-normal samples `z_k`.
    z: Vec<DVector<f64>>,
    /// `y_k = B D z_k` (genotype = mean + sigma * y_k).
    y: Vec<DVector<f64>>,
    /// Candidates in user coordinates (inside the bounds).
    x: Vec<Vec<f64>>,
}

/// One CMA-ES run with an ask/tell interface: the sphere function in three variables.
///
/// ```
/// use hsm_model::cmaes::{Cmaes, CmaesOptions};
/// let opts = CmaesOptions { sigma0: 0.5, ftarget: Some(1e-10), ..Default::default() };
/// let mut es = Cmaes::new(&[1.0, 2.0, 3.0], &opts).unwrap();
/// while es.stop().is_none() {
///     let xs = es.ask();
///     let f: Vec<f64> = xs.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
///     es.tell(&f).unwrap();
/// }
/// assert!(es.best().unwrap().f <= 1e-10);
/// ```
#[derive(Debug, Clone)]
pub struct Cmaes {
    p: Params,
    ftarget: Option<f64>,
    tol_fun: f64,
    tol_x: f64,
    max_evals: usize,
    bounds: Option<BoundTransform>,
    rng: Xoshiro256PlusPlus,
    /// Genotype mean.
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    /// Square roots of the eigenvalues of `C`.
    d: DVector<f64>,
    pc: DVector<f64>,
    ps: DVector<f64>,
    generation: usize,
    evaluations: usize,
    last_eigen: usize,
    condition: f64,
    pending: Option<Pending>,
    best: Option<Candidate>,
    best_key: (u8, f64),
    /// Best feasible `f` of recent generations (`None`: no feasible candidate).
    f_hist: VecDeque<Option<f64>>,
    stop: Option<StopReason>,
}

impl Cmaes {
    /// Validates the options and creates a run starting at `x0` (user coordinates,
    /// inside the bounds if given).
    pub fn new(x0: &[f64], opts: &CmaesOptions) -> Result<Self, CmaesError> {
        let n = x0.len();
        if n == 0 {
            return Err(CmaesError::EmptyX0);
        }
        if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CmaesError::NonFiniteX0 { index, value });
        }
        if !(opts.sigma0.is_finite() && opts.sigma0 > 0.0) {
            return Err(CmaesError::InvalidSigma {
                sigma0: opts.sigma0,
            });
        }
        let lambda = opts.popsize.unwrap_or_else(|| default_popsize(n));
        if lambda < 2 {
            return Err(CmaesError::InvalidPopsize { popsize: lambda });
        }
        if opts.max_evals == 0 {
            return Err(CmaesError::InvalidMaxEvals {
                max_evals: opts.max_evals,
            });
        }
        for (name, value) in [("tol_fun", opts.tol_fun), ("tol_x", opts.tol_x)] {
            if value.is_nan() || value < 0.0 {
                return Err(CmaesError::InvalidTolerance { name, value });
            }
        }
        if let Some(ftarget) = opts.ftarget.filter(|t| t.is_nan()) {
            return Err(CmaesError::InvalidFtarget { ftarget });
        }
        if !(opts.ipop_factor.is_finite() && opts.ipop_factor > 1.0) {
            return Err(CmaesError::InvalidIpopFactor {
                factor: opts.ipop_factor,
            });
        }
        let bounds = match &opts.bounds {
            None => None,
            Some((lo, hi)) => {
                if lo.len() != n || hi.len() != n {
                    return Err(CmaesError::BoundsDimensionMismatch {
                        expected: n,
                        lower: lo.len(),
                        upper: hi.len(),
                    });
                }
                for (index, (&lower, &upper)) in lo.iter().zip(hi).enumerate() {
                    if lower.partial_cmp(&upper) != Some(Ordering::Less) {
                        return Err(CmaesError::InvalidBounds {
                            index,
                            lower,
                            upper,
                        });
                    }
                }
                for (index, ((&value, &lower), &upper)) in x0.iter().zip(lo).zip(hi).enumerate() {
                    if value < lower || value > upper {
                        return Err(CmaesError::X0OutOfBounds {
                            index,
                            value,
                            lower,
                            upper,
                        });
                    }
                }
                Some(BoundTransform::new(lo.clone(), hi.clone()))
            }
        };
        let mean = DVector::from_iterator(
            n,
            x0.iter().enumerate().map(|(i, &v)| match &bounds {
                Some(t) => t.inverse(i, v),
                None => v,
            }),
        );
        let p = Params::new(n, lambda, opts.active);
        let hist_len = p.hist_len;
        Ok(Self {
            p,
            ftarget: opts.ftarget,
            tol_fun: opts.tol_fun,
            tol_x: opts.tol_x,
            max_evals: opts.max_evals,
            bounds,
            rng: Xoshiro256PlusPlus::seed_from_u64(opts.seed),
            mean,
            sigma: opts.sigma0,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            generation: 0,
            evaluations: 0,
            last_eigen: 0,
            condition: 1.0,
            pending: None,
            best: None,
            best_key: (u8::MAX, 0.0),
            f_hist: VecDeque::with_capacity(hist_len + 1),
            stop: None,
        })
    }

    /// Dimension of the problem.
    pub fn dim(&self) -> usize {
        self.p.n
    }

    /// Population size `lambda`.
    pub fn popsize(&self) -> usize {
        self.p.lambda
    }

    /// Samples a population of [`Self::popsize`] candidates, already mapped into
    /// the bounds. Calling `ask` again before `tell` returns the same population
    /// (no new random numbers are drawn).
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        if let Some(p) = &self.pending {
            return p.x.clone();
        }
        let (n, lambda) = (self.p.n, self.p.lambda);
        let mut zs = Vec::with_capacity(lambda);
        let mut ys = Vec::with_capacity(lambda);
        let mut xs = Vec::with_capacity(lambda);
        for _ in 0..lambda {
            let z = DVector::from_iterator(n, (0..n).map(|_| self.rng.sample(StandardNormal)));
            let y = &self.b * z.component_mul(&self.d);
            let x = self.to_user(&(&self.mean + &y * self.sigma));
            zs.push(z);
            ys.push(y);
            xs.push(x);
        }
        self.pending = Some(Pending {
            z: zs,
            y: ys,
            x: xs.clone(),
        });
        xs
    }

    /// Passes the objective values of the population of the last [`Self::ask`]
    /// (same order) and updates the distribution. All candidates are feasible.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), CmaesError> {
        let zeros = vec![0.0; fitness.len()];
        self.tell_constrained(fitness, &zeros)
    }

    /// Like [`Self::tell_constrained`], taking one [`Evaluation`] per candidate.
    pub fn tell_evaluations(&mut self, evaluations: &[Evaluation]) -> Result<(), CmaesError> {
        let f: Vec<f64> = evaluations.iter().map(|e| e.f).collect();
        let v: Vec<f64> = evaluations.iter().map(|e| e.violation).collect();
        self.tell_constrained(&f, &v)
    }

    /// Like [`Self::tell`] with a constraint violation per candidate (`<= 0`:
    /// feasible); ranking is feasibility-first (see the module docs).
    pub fn tell_constrained(
        &mut self,
        fitness: &[f64],
        violation: &[f64],
    ) -> Result<(), CmaesError> {
        let lambda = self.p.lambda;
        if self.pending.is_none() {
            return Err(CmaesError::NoPendingPopulation);
        }
        if fitness.len() != lambda {
            return Err(CmaesError::FitnessLengthMismatch {
                expected: lambda,
                got: fitness.len(),
            });
        }
        if violation.len() != lambda {
            return Err(CmaesError::ViolationLengthMismatch {
                expected: lambda,
                got: violation.len(),
            });
        }
        let pop = self.pending.take().expect("checked above");
        let keys: Vec<(u8, f64)> = fitness
            .iter()
            .zip(violation)
            .map(|(&f, &v)| rank_key(f, v))
            .collect();
        let mut order: Vec<usize> = (0..lambda).collect();
        order.sort_by(|&a, &b| cmp_key(keys[a], keys[b]));

        // Best-so-far bookkeeping.
        let top = order[0];
        if self.best.is_none() || cmp_key(keys[top], self.best_key) == Ordering::Less {
            self.best_key = keys[top];
            self.best = Some(Candidate {
                x: pop.x[top].clone(),
                f: fitness[top],
                violation: violation[top],
            });
        }
        let gen_best_feasible = if keys[top].0 == 0 {
            Some(keys[top].1)
        } else {
            None
        };
        self.f_hist.push_back(gen_best_feasible);
        if self.f_hist.len() > self.p.hist_len {
            self.f_hist.pop_front();
        }

        self.update_distribution(&pop, &order);
        self.generation += 1;
        self.evaluations += lambda;
        if self.generation - self.last_eigen >= self.p.eigen_interval {
            self.update_eigen();
        }
        if self.stop.is_none() {
            self.stop = self.check_stop(&keys);
        }
        Ok(())
    }

    fn update_distribution(&mut self, pop: &Pending, order: &[usize]) {
        let p = &self.p;
        let n = p.n;
        let nf = n as f64;
        let mut yw = DVector::zeros(n);
        let mut zw = DVector::zeros(n);
        for (rank, &k) in order.iter().take(p.mu).enumerate() {
            let w = p.weights[rank];
            yw.axpy(w, &pop.y[k], 1.0);
            zw.axpy(w, &pop.z[k], 1.0);
        }
        // Mean (c_m = 1).
        self.mean.axpy(self.sigma, &yw, 1.0);
        if let Some(t) = &self.bounds {
            for i in 0..n {
                self.mean[i] = t.wrap(i, self.mean[i]);
            }
        }
        // Step-size path: C^{-1/2} y_w = B z_w.
        let csn = (p.cs * (2.0 - p.cs) * p.mueff).sqrt();
        let bz = &self.b * zw;
        self.ps.axpy(csn, &bz, 1.0 - p.cs);
        let ps_norm = self.ps.norm();
        let g1 = (self.generation + 1) as f64;
        let hsig_denom = (1.0 - (1.0 - p.cs).powf(2.0 * g1)).sqrt();
        let hsig = ps_norm / hsig_denom < (1.4 + 2.0 / (nf + 1.0)) * p.chi_n;
        // Covariance path.
        let ccn = (p.cc * (2.0 - p.cc) * p.mueff).sqrt();
        self.pc.axpy(if hsig { ccn } else { 0.0 }, &yw, 1.0 - p.cc);
        // Covariance matrix.
        let delta_h = if hsig { 0.0 } else { p.cc * (2.0 - p.cc) };
        let wsum: f64 = p.weights.iter().sum();
        let decay = 1.0 + p.c1 * delta_h - p.c1 - p.cmu * wsum;
        self.c *= decay;
        self.c.ger(p.c1, &self.pc, &self.pc, 1.0);
        for (rank, &k) in order.iter().enumerate() {
            let mut w = p.weights[rank];
            if w == 0.0 {
                continue;
            }
            if w < 0.0 {
                // |C^{-1/2} y_k|^2 = |z_k|^2 for the decomposition used in sampling.
                let zz = pop.z[k].norm_squared();
                w *= if zz > 0.0 { nf / zz } else { 0.0 };
            }
            self.c.ger(p.cmu * w, &pop.y[k], &pop.y[k], 1.0);
        }
        self.c.fill_lower_triangle_with_upper_triangle();
        // Step size (exponent capped at 1 as in pycma).
        let expo = (p.cs / p.damps * (ps_norm / p.chi_n - 1.0)).min(1.0);
        self.sigma *= expo.exp();
    }

    fn update_eigen(&mut self) {
        self.last_eigen = self.generation;
        if !self.c.iter().all(|v| v.is_finite()) {
            self.stop.get_or_insert(StopReason::NumericalError);
            return;
        }
        self.c.fill_lower_triangle_with_upper_triangle();
        let eig = SymmetricEigen::new(self.c.clone());
        let vals = &eig.eigenvalues;
        if !vals.iter().all(|v| v.is_finite()) {
            self.stop.get_or_insert(StopReason::NumericalError);
            return;
        }
        let max = vals.max();
        let min = vals.min();
        if max <= 0.0 {
            self.stop.get_or_insert(StopReason::NumericalError);
            return;
        }
        self.condition = if min > 0.0 { max / min } else { f64::INFINITY };
        let floor = max * 1e-20;
        self.d = vals.map(|v| v.max(floor).sqrt());
        self.b = eig.eigenvectors;
    }

    fn check_stop(&self, keys: &[(u8, f64)]) -> Option<StopReason> {
        if let (Some(target), Some(best)) = (self.ftarget, &self.best) {
            if self.best_key.0 == 0 && best.f <= target {
                return Some(StopReason::FTarget);
            }
        }
        if self.evaluations >= self.max_evals {
            return Some(StopReason::MaxEvals);
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return Some(StopReason::NumericalError);
        }
        let n = self.p.n;
        // TolFun.
        if self.f_hist.len() >= self.p.hist_len && keys.iter().all(|k| k.0 == 0) {
            let hist: Option<Vec<f64>> = self.f_hist.iter().copied().collect();
            if let Some(hist) = hist {
                let range = |it: &mut dyn Iterator<Item = f64>| {
                    let (lo, hi) = it.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        (lo.min(v), hi.max(v))
                    });
                    hi - lo
                };
                let hr = range(&mut hist.into_iter());
                let cr = range(&mut keys.iter().map(|k| k.1));
                if hr < self.tol_fun && cr < self.tol_fun {
                    return Some(StopReason::TolFun);
                }
            }
        }
        // TolX.
        if (0..n).all(|i| self.sigma * self.pc[i].abs().max(self.c[(i, i)].sqrt()) < self.tol_x) {
            return Some(StopReason::TolX);
        }
        if self.condition > 1e14 {
            return Some(StopReason::ConditionCov);
        }
        // NoEffectAxis: principal axis generation % n.
        let a = self.generation % n;
        let step = 0.1 * self.sigma * self.d[a];
        if (0..n).all(|i| self.mean[i] == self.mean[i] + step * self.b[(i, a)]) {
            return Some(StopReason::NoEffectAxis);
        }
        if (0..n).any(|i| self.mean[i] == self.mean[i] + 0.2 * self.sigma * self.c[(i, i)].sqrt()) {
            return Some(StopReason::NoEffectCoord);
        }
        None
    }

    fn to_user(&self, g: &DVector<f64>) -> Vec<f64> {
        match &self.bounds {
            None => g.iter().copied().collect(),
            Some(t) => g
                .iter()
                .enumerate()
                .map(|(i, &v)| t.forward(i, v))
                .collect(),
        }
    }

    /// Why the run should stop, `None` while it should go on. Checked after each
    /// `tell`; the first reason found is kept. Asking and telling further
    /// generations stays possible.
    pub fn stop(&self) -> Option<StopReason> {
        self.stop
    }

    /// Current step size.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Generations done (number of successful `tell` calls).
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// Evaluations done (`generation * popsize`).
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Best candidate so far: the best feasible candidate ever evaluated if any
    /// exists, else the least-violating one; `None` before the first `tell`.
    pub fn best(&self) -> Option<&Candidate> {
        self.best.as_ref()
    }

    /// Mean of the search distribution in user coordinates (mapped into the bounds).
    pub fn mean(&self) -> Vec<f64> {
        self.to_user(&self.mean)
    }

    /// Condition number of `C` at the last eigendecomposition.
    pub fn condition_number(&self) -> f64 {
        self.condition
    }
}

/// Minimises with batch evaluation and IPOP restarts.
///
/// `f` evaluates a whole population at once and returns one [`Evaluation`] per
/// candidate, in order. `on_generation` is called after every generation.
///
/// The first run uses `opts.popsize` (or the default) and starts at `x0`. When a
/// run stops for any reason other than [`StopReason::FTarget`] or
/// [`StopReason::MaxEvals`] and restarts are left (`opts.ipop_restarts`), a new run
/// starts with the population multiplied by `opts.ipop_factor` (rounded, at least
/// +1), the same `sigma0`, from `x0` or from a uniform point in the box (see
/// [`RestartFrom`]); run `k` is seeded with
/// `seed ^ (k * 0x9E3779B97F4A7C15)` (run 0 uses `seed` itself). The evaluation
/// budget `opts.max_evals` is shared by all runs.
///
/// The returned best is the best FEASIBLE candidate ever evaluated over all runs if
/// any exists, otherwise the least-violating one.
pub fn minimize<F, G>(
    mut f: F,
    x0: &[f64],
    opts: &CmaesOptions,
    mut on_generation: G,
) -> Result<CmaesResult, CmaesError>
where
    F: FnMut(&[Vec<f64>]) -> Vec<Evaluation>,
    G: FnMut(&GenerationInfo),
{
    // Validate everything once up front.
    let first = Cmaes::new(x0, opts)?;
    let mut popsize = first.popsize();
    let mut es_opt = Some(first);
    let mut restart_rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed ^ 0xD1B5_4A32_D192_ED03);
    let mut evaluations = 0usize;
    let mut best: Option<Candidate> = None;
    let mut best_key = (u8::MAX, 0.0);
    let mut runs = Vec::new();
    let mut log = Vec::new();
    let mut fvals = Vec::new();
    let mut viols = Vec::new();

    for run in 0..=opts.ipop_restarts {
        let start: Vec<f64>;
        let mut es = match es_opt.take() {
            Some(es) => {
                start = x0.to_vec();
                es
            }
            None => {
                popsize = ((popsize as f64 * opts.ipop_factor).round() as usize).max(popsize + 1);
                start = match (opts.restart_from, &opts.bounds) {
                    (RestartFrom::UniformInBounds, Some((lo, hi))) => x0
                        .iter()
                        .zip(lo.iter().zip(hi))
                        .map(|(&x, (&l, &h))| {
                            if l.is_finite() && h.is_finite() {
                                let u: f64 = restart_rng.random();
                                (l + u * (h - l)).max(l).min(h)
                            } else {
                                x
                            }
                        })
                        .collect(),
                    _ => x0.to_vec(),
                };
                let run_opts = CmaesOptions {
                    popsize: Some(popsize),
                    seed: opts.seed ^ (run as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    max_evals: opts.max_evals - evaluations,
                    bounds: opts.bounds.clone(),
                    ..opts.clone()
                };
                Cmaes::new(&start, &run_opts)?
            }
        };
        let stop = loop {
            if let Some(reason) = es.stop() {
                break reason;
            }
            let xs = es.ask();
            let evals = f(&xs);
            if evals.len() != xs.len() {
                return Err(CmaesError::FitnessLengthMismatch {
                    expected: xs.len(),
                    got: evals.len(),
                });
            }
            fvals.clear();
            viols.clear();
            fvals.extend(evals.iter().map(|e| e.f));
            viols.extend(evals.iter().map(|e| e.violation));
            es.tell_constrained(&fvals, &viols)?;
            evaluations += xs.len();
            let run_best = es.best().expect("best exists after tell");
            let key = rank_key(run_best.f, run_best.violation);
            if best.is_none() || cmp_key(key, best_key) == Ordering::Less {
                best_key = key;
                best = Some(run_best.clone());
            }
            let (gi, _) = fvals
                .iter()
                .zip(&viols)
                .map(|(&f, &v)| rank_key(f, v))
                .enumerate()
                .fold((0, (u8::MAX, 0.0)), |acc, (i, k)| {
                    if cmp_key(k, acc.1) == Ordering::Less {
                        (i, k)
                    } else {
                        acc
                    }
                });
            let b = best.as_ref().expect("set above");
            let info = GenerationInfo {
                run,
                generation: es.generation(),
                evaluations,
                popsize: es.popsize(),
                sigma: es.sigma(),
                best_f: b.f,
                best_violation: b.violation,
                generation_best_f: fvals[gi],
                generation_best_violation: viols[gi],
            };
            on_generation(&info);
            log.push(info);
        };
        runs.push(RunSummary {
            popsize: es.popsize(),
            x0: start,
            generations: es.generation(),
            evaluations: es.evaluations(),
            stop,
            best: es.best().cloned().expect("at least one generation per run"),
        });
        if matches!(stop, StopReason::FTarget | StopReason::MaxEvals)
            || evaluations >= opts.max_evals
        {
            break;
        }
    }
    let stop = runs.last().map(|r| r.stop).expect("at least one run");
    Ok(CmaesResult {
        best: best.expect("at least one generation"),
        evaluations,
        stop,
        runs,
        log,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transform_is_continuous_bounded_and_invertible() {
        let t = BoundTransform::new(
            vec![-1.0, 0.0, f64::NEG_INFINITY, 2.0],
            vec![3.0, 0.01, 5.0, f64::INFINITY],
        );
        for i in 0..4 {
            let (lo, hi) = (t.lo[i], t.hi[i]);
            let mut prev = t.forward(i, -50.0);
            let steps = 200_000;
            for s in 1..=steps {
                let x = -50.0 + 100.0 * s as f64 / steps as f64;
                let y = t.forward(i, x);
                assert!(y >= lo && y <= hi, "i={i} x={x} y={y}");
                assert!((y - prev).abs() <= 1.0001 * 100.0 / steps as f64 + 1e-12);
                prev = y;
            }
            for k in 0..=100 {
                let y = if lo.is_finite() && hi.is_finite() {
                    lo + (hi - lo) * k as f64 / 100.0
                } else if lo.is_finite() {
                    lo + k as f64 / 10.0
                } else {
                    hi - k as f64 / 10.0
                };
                let back = t.forward(i, t.inverse(i, y));
                assert!((back - y).abs() < 1e-12, "i={i} y={y} back={back}");
                let w = t.wrap(i, t.inverse(i, y) + 1e3);
                let shifted = t.forward(i, w);
                assert!((shifted - t.forward(i, t.inverse(i, y) + 1e3)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn weights_are_normalised() {
        for n in [2usize, 6, 10, 40] {
            let p = Params::new(n, default_popsize(n), true);
            let pos: f64 = p.weights.iter().filter(|w| **w > 0.0).sum();
            assert!((pos - 1.0).abs() < 1e-12);
            assert!(p.weights.iter().any(|w| *w < 0.0));
            assert!(p.mueff > 1.0 && p.c1 > 0.0 && p.cmu > 0.0 && p.cc > 0.0 && p.damps > 1.0);
        }
    }
}
