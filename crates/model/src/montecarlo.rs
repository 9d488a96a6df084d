//! Monte Carlo error propagation (paper section 6, Table 2) and the exact covariance E S E^T.
//!
//! Each trial draws one structural error vector d_eps (48 sources, micrometres) with
//! Philox4x32-10 keyed by (seed, trial, draw), holds it for every region pose and maps it
//! through E. The report is, per pose component, the maximum over region poses of 3 sigma
//! over trials; positions in um, angles in degrees.

use crate::design::{ErrorBudget, Problem};
use crate::error::AnalysisError;
use crate::error_model::{columns, error_factors};
use crate::geometry::Geometry;
use crate::kinematics::inverse;
use crate::math::{Mat6, Mat6x48, Real, CHAINS, ERROR_SOURCES};
use crate::philox::{self, TrialStream};
use crate::region::Region;
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Uniform draws used per trial: 12 scalars and 18 balls of 3.
pub const DRAWS_PER_TRIAL: usize = 66;
/// Trials per deterministic reduction block: results do not depend on the thread count.
pub const TRIAL_BLOCK: u64 = 256;
/// Factor from E's angle rows (um / mm = 1e-3 rad) to degrees.
pub const ANGLE_TO_DEG: Real = 1e-3 * 180.0 / std::f64::consts::PI;

/// The arithmetic of a draw, on one value ([`Real`]) or on lanes of values side by side (the
/// fast engine's `F8`). Implementations are the IEEE operations themselves (no fused
/// multiply-add, no reordering), so every lane of a lane value equals the scalar result bit for
/// bit: the draw formulas below are written once, generically.
pub trait DrawArith:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Every lane `x`.
    fn splat(x: Real) -> Self;
    /// Lane-wise floor.
    fn floor(self) -> Self;
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// Lane-wise `if self > o { self } else { o }`.
    fn max(self, o: Self) -> Self;
    /// Lane-wise [`cbrt_guess`].
    fn cbrt_guess(self) -> Self;
    /// Lane-wise `if self == k { a } else { b }`.
    fn select_eq(self, k: Real, a: Self, b: Self) -> Self;
}

/// A first guess of u^(1/3) within 4 %: the bits (exponent and mantissa) divided by three.
#[inline(always)]
pub fn cbrt_guess(u: Real) -> Real {
    f64::from_bits(u.to_bits() / 3 + 0x2A9F_7893_782D_A1CE)
}

impl DrawArith for Real {
    #[inline(always)]
    fn splat(x: Real) -> Real {
        x
    }
    #[inline(always)]
    fn floor(self) -> Real {
        Real::floor(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Real {
        Real::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Real) -> Real {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn cbrt_guess(self) -> Real {
        cbrt_guess(self)
    }
    #[inline(always)]
    fn select_eq(self, k: Real, a: Real, b: Real) -> Real {
        if self == k {
            a
        } else {
            b
        }
    }
}

/// u^(1/3) for u in (0, 1] to within a few units in the last place: [`cbrt_guess`], two Halley
/// steps (cubic: to ~1e-13) and a Newton step. About three times as fast as `f64::cbrt` here
/// (the software cbrt of `compiler_builtins`, which took a sixth of the Monte Carlo's time),
/// and it runs in SIMD lanes; the draws' radii are the cube roots to ~1e-15.
#[inline(always)]
pub fn cbrt_unit<T: DrawArith>(u: T) -> T {
    let c = T::splat;
    let halley = |y: T| {
        let y3 = y * y * y;
        y * (y3 + c(2.0) * u) / (c(2.0) * y3 + u)
    };
    let y = halley(halley(u.cbrt_guess()));
    y - (y * y * y - u) / (c(3.0) * y * y)
}

/// The coefficients (-1)^(k+1) / (first + 2k)! of a Taylor series in steps of x^2, from
/// x^first.
const fn alternating_taylor<const N: usize>(first: usize) -> [Real; N] {
    let mut c = [0.0; N];
    // first!
    let mut f = 1.0;
    let mut n = 2;
    while n <= first {
        f *= n as Real;
        n += 1;
    }
    let mut k = 0;
    while k < N {
        // (first + 2k)!
        if k > 0 {
            let n = first + 2 * k;
            f = f * ((n - 1) as Real) * (n as Real);
        }
        c[k] = if k % 2 == 0 { -1.0 / f } else { 1.0 / f };
        k += 1;
    }
    c
}

/// Taylor coefficients of sin x (x^3, x^5, .., x^17) and cos x (x^2, .., x^18).
const SIN_TAYLOR: [Real; 8] = alternating_taylor(3);
const COS_TAYLOR: [Real; 9] = alternating_taylor(2);

/// (sin 2 pi u, cos 2 pi u) for u in [0, 1], to a few 1e-16: the nearest quarter turn q / 4
/// is taken off exactly (u - q / 4 is exact, Sterbenz), the rest, |2 pi f| <= pi / 4, goes to
/// Taylor polynomials through x^17 and x^18 (truncation below 1e-19), and the quadrant swaps
/// and signs the pair. Polynomial arithmetic only, so it runs in SIMD lanes.
#[inline(always)]
pub fn sin_cos_turn<T: DrawArith>(u: T) -> (T, T) {
    let c = T::splat;
    let q = (c(4.0) * u + c(0.5)).floor();
    let x = (u - q * c(0.25)) * c(std::f64::consts::TAU);
    let x2 = x * x;
    let mut ps = c(SIN_TAYLOR[7]);
    for k in (0..7).rev() {
        ps = ps * x2 + c(SIN_TAYLOR[k]);
    }
    let s = x + x * x2 * ps;
    let mut pc = c(COS_TAYLOR[8]);
    for k in (0..8).rev() {
        pc = pc * x2 + c(COS_TAYLOR[k]);
    }
    let co = c(1.0) + x2 * pc;
    // quadrant q (0 and 4 alike): (s, c), (c, -s), (-s, -c), (-c, s)
    let sin = q.select_eq(1.0, co, q.select_eq(2.0, -s, q.select_eq(3.0, -co, s)));
    let cos = q.select_eq(1.0, -s, q.select_eq(2.0, -co, q.select_eq(3.0, s, co)));
    (sin, cos)
}

/// A uniform point in the ball of radius `r` from three uniforms in (0, 1).
#[inline(always)]
pub fn ball_point<T: DrawArith>(r: Real, u_r: T, u_z: T, u_phi: T) -> [T; 3] {
    let c = T::splat;
    let rho = c(r) * cbrt_unit(u_r);
    let z = c(2.0) * u_z - c(1.0);
    let s = (c(1.0) - z * z).max(c(0.0)).sqrt();
    let (sp, cp) = sin_cos_turn(u_phi);
    [rho * s * cp, rho * s * sp, rho * z]
}

/// The error vector of one trial (um), in the column order of E. Draw order: dLambda_1..6,
/// dl_1..6, then 18 balls (3 uniforms each: radius, z, azimuth): dCB'_1..6, dOA_1..6,0,
/// lambda_i da_1..6; the last two are summed per chain.
pub fn draw_errors(budget: &ErrorBudget, seed: u64, trial: u64) -> [Real; ERROR_SOURCES] {
    let mut s = TrialStream::new(seed, trial);
    draw_errors_from(budget, || s.next_unit())
}

/// [`draw_errors`] with the uniforms the GPU's f32 Monte Carlo maps each Philox word to
/// ([`philox::unit_f32`], exact in f64), the rest in f64: the CPU image of the device's draw,
/// which differs from it only by the f32 rounding of the ball arithmetic (the read-back test of
/// the draw buffer).
#[doc(hidden)]
pub fn draw_errors_f32_units(budget: &ErrorBudget, seed: u64, trial: u64) -> [Real; ERROR_SOURCES] {
    let mut s = TrialStream::new(seed, trial);
    draw_errors_from(budget, || philox::unit_f32(s.next_u32()) as Real)
}

/// The draw order of [`draw_errors`] over any stream of uniforms in (0, 1).
pub fn draw_errors_from(
    budget: &ErrorBudget,
    next_unit: impl FnMut() -> Real,
) -> [Real; ERROR_SOURCES] {
    draw_errors_generic(budget, next_unit)
}

/// A ball point of radius `r` from the next three uniforms (radius, z, azimuth). A function,
/// not a closure, so that it inlines into the SIMD builds of the lane draws.
#[inline(always)]
fn next_ball<T: DrawArith>(r: Real, next_unit: &mut impl FnMut() -> T) -> [T; 3] {
    let (a, b, c) = (next_unit(), next_unit(), next_unit());
    ball_point(r, a, b, c)
}

/// [`draw_errors_from`] on any [`DrawArith`] (lanes of trials side by side: each lane's
/// stream of uniforms in its lane).
#[inline(always)]
pub fn draw_errors_generic<T: DrawArith>(
    budget: &ErrorBudget,
    mut next_unit: impl FnMut() -> T,
) -> [T; ERROR_SOURCES] {
    let c = T::splat;
    let mut e = [c(0.0); ERROR_SOURCES];
    for x in &mut e[columns::ACTUATOR..columns::ACTUATOR + CHAINS] {
        *x = c(budget.actuator) * (c(2.0) * next_unit() - c(1.0));
    }
    for x in &mut e[columns::LINK..columns::LINK + CHAINS] {
        *x = c(budget.link) * (c(2.0) * next_unit() - c(1.0));
    }
    for i in 0..CHAINS {
        let k = columns::PLATFORM_JOINT + 3 * i;
        e[k..k + 3].copy_from_slice(&next_ball(budget.platform_joint, &mut next_unit));
    }
    for i in 0..CHAINS {
        let k = columns::BASE_JOINT + 3 * i;
        e[k..k + 3].copy_from_slice(&next_ball(budget.base_joint, &mut next_unit));
    }
    for i in 0..CHAINS {
        let p = next_ball(budget.rail_alignment, &mut next_unit);
        let k = columns::BASE_JOINT + 3 * i;
        for m in 0..3 {
            e[k + m] = e[k + m] + p[m];
        }
    }
    e
}

/// The error matrices of every region pose of a problem.
pub fn region_error_matrices(p: &Problem) -> Result<Vec<Mat6x48>, AnalysisError> {
    Ok(region_error_factors(p)?
        .into_iter()
        .map(|(j, k)| j * k)
        .collect())
}

/// The factors (J, K) of E = J K ([`error_factors`]) at every region pose of a problem, with
/// the errors of [`region_error_matrices`].
pub fn region_error_factors(p: &Problem) -> Result<Vec<(Mat6, Mat6x48)>, AnalysisError> {
    let g = Geometry::from_design(&p.design);
    let region = Region::new(&g, &p.region).ok_or(AnalysisError::NoRegion)?;
    region
        .poses
        .iter()
        .enumerate()
        .map(|(index, pose)| {
            let sol = inverse(&g, pose).map_err(|_| AnalysisError::PoseNotUsable {
                index,
                status: "unreachable".into(),
            })?;
            error_factors(&sol, &pose.position, &pose.rotation()).ok_or(
                AnalysisError::PoseNotUsable {
                    index,
                    status: "singular".into(),
                },
            )
        })
        .collect()
}

/// Scale a pose-error component to report units (um for positions, degrees for angles).
pub fn to_report_units(component: usize, v: Real) -> Real {
    if component < 3 {
        v
    } else {
        v * ANGLE_TO_DEG
    }
}

/// 3 sigma of each pose component from E S E^T (report units).
pub fn analytic_three_sigma(e: &Mat6x48, budget: &ErrorBudget) -> [Real; 6] {
    let s = budget.variances();
    std::array::from_fn(|j| {
        let var: Real = (0..ERROR_SOURCES)
            .map(|k| e[(j, k)] * e[(j, k)] * s[k])
            .sum();
        to_report_units(j, 3.0 * var.sqrt())
    })
}

/// Component-wise maximum over poses.
pub fn max_over_poses(per_pose: impl IntoIterator<Item = [Real; 6]>) -> [Real; 6] {
    per_pose
        .into_iter()
        .fold([0.0; 6], |m, v| std::array::from_fn(|j| m[j].max(v[j])))
}

/// Per-pose sums over trials of dX and dX^2 (internal units), and the largest |dX|.
#[derive(Debug, Clone, PartialEq)]
pub struct McSums {
    pub trials: u64,
    /// Indexed `[pose][component]`.
    pub sum: Vec<[Real; 6]>,
    pub sum_sq: Vec<[Real; 6]>,
    pub max_abs: Vec<[Real; 6]>,
}

impl McSums {
    /// Zero sums for `poses` poses.
    pub fn new(poses: usize) -> McSums {
        McSums {
            trials: 0,
            sum: vec![[0.0; 6]; poses],
            sum_sq: vec![[0.0; 6]; poses],
            max_abs: vec![[0.0; 6]; poses],
        }
    }

    /// Add another block's sums (in a fixed order, for reproducibility).
    pub fn merge(&mut self, o: &McSums) {
        self.trials += o.trials;
        for p in 0..self.sum.len() {
            for j in 0..6 {
                self.sum[p][j] += o.sum[p][j];
                self.sum_sq[p][j] += o.sum_sq[p][j];
                self.max_abs[p][j] = self.max_abs[p][j].max(o.max_abs[p][j]);
            }
        }
    }

    /// Sample standard deviation times 3, per pose and component, in report units.
    pub fn three_sigma(&self) -> Vec<[Real; 6]> {
        let n = self.trials as Real;
        self.sum
            .iter()
            .zip(&self.sum_sq)
            .map(|(s, q)| {
                std::array::from_fn(|j| {
                    let var = ((q[j] - s[j] * s[j] / n) / (n - 1.0)).max(0.0);
                    to_report_units(j, 3.0 * var.sqrt())
                })
            })
            .collect()
    }
}

/// Sums of one block of trials [first, first + count).
pub fn block_sums(
    es: &[Mat6x48],
    budget: &ErrorBudget,
    seed: u64,
    first: u64,
    count: u64,
) -> McSums {
    block_sums_stacked(&stack(es), budget, seed, first, count)
}

/// The error matrices of every pose stacked into one (6 poses) x 48 matrix (row 6 p + j is
/// row j of pose p's E), so that a block of trials maps through every pose in one GEMM.
pub fn stack(es: &[Mat6x48]) -> DMatrix<Real> {
    DMatrix::from_fn(6 * es.len(), ERROR_SOURCES, |r, k| es[r / 6][(r % 6, k)])
}

/// Poses per GEMM of [`block_sums_stacked`]: 32 poses x 256 trials of dX (384 KiB) stay in
/// the core's L2 cache between the product and the moments.
const POSES_PER_GEMM: usize = 32;

/// [`block_sums`] on the [`stack`]ed error matrices: the block's error vectors are drawn and
/// packed once (a 48 x n matrix), and each run of `POSES_PER_GEMM` poses is one matrix
/// product dX = E Eps ((6 x 32) x n), whose columns (one trial each, poses and components
/// contiguous) feed the moments. Each dX entry is the same dot product over the 48 sources as
/// in a per-pose product and the moments add the trials in order, so the sums equal a per-pose
/// loop's.
pub fn block_sums_stacked(
    stacked: &DMatrix<Real>,
    budget: &ErrorBudget,
    seed: u64,
    first: u64,
    count: u64,
) -> McSums {
    block_sums_drawn(stacked, first, count, |t| draw_errors(budget, seed, t))
}

/// [`block_sums_stacked`] with the error vector of trial t from `draw(t)` (the budget's draws,
/// or the per-chain tolerances of an allocation's check).
pub fn block_sums_drawn(
    stacked: &DMatrix<Real>,
    first: u64,
    count: u64,
    draw: impl Fn(u64) -> [Real; ERROR_SOURCES],
) -> McSums {
    let rows = stacked.nrows();
    let n = count as usize;
    let mut eps = DMatrix::<Real>::zeros(ERROR_SOURCES, n);
    for (c, t) in (first..first + count).enumerate() {
        eps.column_mut(c).copy_from_slice(&draw(t));
    }
    let mut sum = vec![0.0; rows];
    let mut sum_sq = vec![0.0; rows];
    let mut max_abs = vec![0.0f64; rows];
    let chunk = 6 * POSES_PER_GEMM;
    let mut dx = DMatrix::<Real>::zeros(chunk.min(rows), n);
    let mut r0 = 0;
    while r0 < rows {
        let nr = chunk.min(rows - r0);
        if nr != dx.nrows() {
            dx = DMatrix::<Real>::zeros(nr, n);
        }
        dx.gemm(1.0, &stacked.rows(r0, nr), &eps, 0.0);
        let (s, q, m) = (
            &mut sum[r0..r0 + nr],
            &mut sum_sq[r0..r0 + nr],
            &mut max_abs[r0..r0 + nr],
        );
        for col in dx.as_slice().chunks_exact(nr) {
            for (((v, s), q), m) in col
                .iter()
                .zip(s.iter_mut())
                .zip(q.iter_mut())
                .zip(m.iter_mut())
            {
                *s += v;
                *q += v * v;
                *m = m.max(v.abs());
            }
        }
        r0 += nr;
    }
    let six = |x: &[Real]| -> Vec<[Real; 6]> {
        x.chunks_exact(6)
            .map(|c| std::array::from_fn(|j| c[j]))
            .collect()
    };
    McSums {
        trials: count,
        sum: six(&sum),
        sum_sq: six(&sum_sq),
        max_abs: six(&max_abs),
    }
}

/// Monte Carlo sums over `trials` trials, in blocks of [`TRIAL_BLOCK`] reduced in order;
/// `progress` is called with the number of trials done.
pub fn simulate(
    es: &[Mat6x48],
    budget: &ErrorBudget,
    seed: u64,
    trials: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> McSums {
    let stacked = stack(es);
    simulate_blocks(es.len(), trials, progress, |first, count| {
        block_sums_stacked(&stacked, budget, seed, first, count)
    })
}

/// Sums that the block-parallel Monte Carlo loop ([`simulate_blocks`]) merges: the linear
/// model's moments ([`McSums`]) or the exact Monte Carlo's
/// ([`crate::exact::montecarlo::ExactSums`]).
pub trait BlockSums: Send + Sized {
    /// No trials at `poses` poses.
    fn empty(poses: usize) -> Self;
    /// Add the trials of `other` (a later block).
    fn merge_block(&mut self, other: &Self);
    /// Trials so far.
    fn trials(&self) -> u64;
}

impl BlockSums for McSums {
    fn empty(poses: usize) -> Self {
        McSums::new(poses)
    }
    fn merge_block(&mut self, other: &Self) {
        self.merge(other)
    }
    fn trials(&self) -> u64 {
        self.trials
    }
}

/// Blocks of [`TRIAL_BLOCK`] trials in flight at once: their sums are held until merged.
pub const BLOCKS_IN_FLIGHT: u64 = 64;

/// The sums over `trials` trials at `poses` poses from `block(first, count)`, the sums of the
/// trials [first, first + count): blocks of [`TRIAL_BLOCK`] trials on rayon's current pool,
/// at most [`BLOCKS_IN_FLIGHT`] at a time (bounded memory), merged in block order, so the
/// result does not depend on the thread count; `progress` gets the trials done. Every CPU
/// Monte Carlo, linear or exact, runs through here.
pub fn simulate_blocks<S: BlockSums>(
    poses: usize,
    trials: u64,
    progress: &(dyn Fn(u64) + Sync),
    block: impl Fn(u64, u64) -> S + Sync,
) -> S {
    let blocks = trials.div_ceil(TRIAL_BLOCK);
    let mut total = S::empty(poses);
    let mut b0 = 0;
    while b0 < blocks {
        let b1 = (b0 + BLOCKS_IN_FLIGHT).min(blocks);
        let parts: Vec<S> = (b0..b1)
            .into_par_iter()
            .map(|b| {
                let first = b * TRIAL_BLOCK;
                block(first, TRIAL_BLOCK.min(trials - first))
            })
            .collect();
        for part in &parts {
            total.merge_block(part);
        }
        progress(total.trials());
        b0 = b1;
    }
    total
}

/// The Monte Carlo report of a problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McReport {
    pub trials: u64,
    pub seed: u64,
    /// Max over region poses of 3 sigma over trials (x, y, z um; theta_x, theta_y, theta_z deg).
    pub three_sigma_mc: [Real; 6],
    /// Max over region poses of 3 sigma from E S E^T.
    pub three_sigma_analytic: [Real; 6],
    /// Largest |dX| seen over trials and poses (report units).
    pub max_abs: [Real; 6],
}

/// Run the CPU Monte Carlo of a problem.
pub fn run(
    p: &Problem,
    trials: u64,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<McReport, AnalysisError> {
    check_trials(trials)?;
    let es = region_error_matrices(p)?;
    let sums = simulate(&es, &p.budget, seed, trials, progress);
    Ok(report_from_sums(p, &es, &sums, seed))
}

/// A Monte Carlo needs at least two trials (a sample standard deviation).
pub fn check_trials(trials: u64) -> Result<(), AnalysisError> {
    if trials < 2 {
        return Err(AnalysisError::Input {
            field: "trials".into(),
            reason: format!("must be at least 2, got {trials}"),
        });
    }
    Ok(())
}

/// Assemble a report from sums (shared by every engine).
pub fn report_from_sums(p: &Problem, es: &[Mat6x48], sums: &McSums, seed: u64) -> McReport {
    let max_abs = max_over_poses(
        sums.max_abs
            .iter()
            .map(|m| std::array::from_fn(|j| to_report_units(j, m[j]))),
    );
    McReport {
        trials: sums.trials,
        seed,
        three_sigma_mc: max_over_poses(sums.three_sigma()),
        three_sigma_analytic: max_over_poses(es.iter().map(|e| analytic_three_sigma(e, &p.budget))),
        max_abs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`sin_cos_turn`] against `f64::sin_cos` of 2 pi u: within 3e-16 (|values| <= 1) over
    /// uniforms and at the quarter turns, and the pair on the unit circle.
    #[test]
    fn turn_sine_and_cosine() {
        let mut s = TrialStream::new(4, 0);
        let mut worst = 0.0f64;
        let check = |u: Real, worst: &mut Real| {
            let (sg, cg) = sin_cos_turn(u);
            // the reference's own argument error, |2 pi u| ulp, is part of the difference
            let (sw, cw) = (std::f64::consts::TAU * u).sin_cos();
            let tol = 3e-16 + 2.0 * f64::EPSILON * std::f64::consts::TAU * u;
            let err = (sg - sw).abs().max((cg - cw).abs());
            *worst = worst.max(err);
            assert!(err <= tol, "u = {u:e}: ({sg}, {cg}) vs ({sw}, {cw})");
            assert!((sg * sg + cg * cg - 1.0).abs() <= 4e-16, "u = {u:e}");
        };
        for _ in 0..200_000 {
            check(s.next_unit(), &mut worst);
        }
        for k in 0..=8 {
            let q = k as Real / 8.0;
            for u in [q, q + 1e-12, (q - 1e-12).max(0.0)] {
                check(u, &mut worst);
            }
        }
        assert_eq!(sin_cos_turn(0.25), (1.0, 0.0));
        assert!(worst > 0.0, "every value exact: the test is not testing");
    }

    /// [`cbrt_unit`] against `f64::cbrt` over the uniforms a draw can give (down to 2^-33)
    /// and at the ends: within 4e-16 relative (a few units in the last place), and its cube
    /// within the same of u.
    #[test]
    fn unit_cube_root_is_the_cube_root() {
        let mut s = TrialStream::new(3, 0);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let w = s.next_unit();
            // every other draw spread over 33 binary orders of magnitude
            let u = if k % 2 == 0 { w } else { w.powf(33.0 * w) };
            let u = u.max(philox::unit_f64(0));
            let (got, want) = (cbrt_unit(u), u.cbrt());
            let rel = (got - want).abs() / want;
            worst = worst.max(rel);
            assert!(rel <= 4e-16, "u = {u:e}: {got:e} vs {want:e} ({rel:e})");
            assert!((got * got * got - u).abs() <= 1e-15 * u, "u = {u:e}");
        }
        for u in [
            philox::unit_f64(0),
            0.125,
            0.5,
            philox::unit_f64(u32::MAX),
            1.0,
        ] {
            assert!(
                (cbrt_unit(u) - u.cbrt()).abs() <= 4e-16 * u.cbrt(),
                "u = {u:e}"
            );
        }
        assert!(worst > 0.0, "every root exact: the test is not testing");
    }
}
