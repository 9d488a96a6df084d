//! Monte Carlo error propagation (paper section 6, Table 2) and the exact covariance E S E^T.
//!
//! Each trial draws one structural error vector d_eps (48 sources, micrometres) with
//! Philox4x32-10 keyed by (seed, trial, draw), holds it for every region pose and maps it
//! through E. The report is, per pose component, the maximum over region poses of 3 sigma
//! over trials; positions in um, angles in degrees.

use crate::design::{ErrorBudget, Problem};
use crate::error::AnalysisError;
use crate::error_model::{columns, error_matrix};
use crate::geometry::Geometry;
use crate::kinematics::inverse;
use crate::math::{Mat6x48, Real, CHAINS, ERROR_SOURCES};
use crate::philox::{self, TrialStream};
use crate::region::Region;
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;

/// Uniform draws used per trial: 12 scalars and 18 balls of 3.
pub const DRAWS_PER_TRIAL: usize = 66;
/// Trials per deterministic reduction block: results do not depend on the thread count.
pub const TRIAL_BLOCK: u64 = 256;
/// Factor from E's angle rows (um / mm = 1e-3 rad) to degrees.
pub const ANGLE_TO_DEG: Real = 1e-3 * 180.0 / std::f64::consts::PI;

/// u^(1/3) for u in (0, 1] to within a few units in the last place: the exponent divided by
/// three in the bits (within 4 %), two Halley steps (cubic: to ~1e-13) and a Newton step. About
/// three times as fast as `f64::cbrt` here (the software cbrt of `compiler_builtins`, a sixth
/// of the Monte Carlo's time); the draws' radii are the cube roots to ~1e-15.
#[inline]
pub fn cbrt_unit(u: Real) -> Real {
    let y = f64::from_bits(u.to_bits() / 3 + 0x2A9F_7893_782D_A1CE);
    let halley = |y: Real| {
        let y3 = y * y * y;
        y * (y3 + 2.0 * u) / (2.0 * y3 + u)
    };
    let y = halley(halley(y));
    y - (y * y * y - u) / (3.0 * y * y)
}

/// A uniform point in the ball of radius `r` from three uniforms in (0, 1).
#[inline]
pub fn ball_point(r: Real, u_r: Real, u_z: Real, u_phi: Real) -> [Real; 3] {
    let rho = r * cbrt_unit(u_r);
    let z = 2.0 * u_z - 1.0;
    let s = (1.0 - z * z).max(0.0).sqrt();
    let (sp, cp) = (2.0 * std::f64::consts::PI * u_phi).sin_cos();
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
    mut next_unit: impl FnMut() -> Real,
) -> [Real; ERROR_SOURCES] {
    let mut e = [0.0; ERROR_SOURCES];
    for x in &mut e[columns::ACTUATOR..columns::ACTUATOR + CHAINS] {
        *x = budget.actuator * (2.0 * next_unit() - 1.0);
    }
    for x in &mut e[columns::LINK..columns::LINK + CHAINS] {
        *x = budget.link * (2.0 * next_unit() - 1.0);
    }
    let mut ball = |r: Real| {
        let (a, b, c) = (next_unit(), next_unit(), next_unit());
        ball_point(r, a, b, c)
    };
    for i in 0..CHAINS {
        let c = columns::PLATFORM_JOINT + 3 * i;
        e[c..c + 3].copy_from_slice(&ball(budget.platform_joint));
    }
    for i in 0..CHAINS {
        let c = columns::BASE_JOINT + 3 * i;
        e[c..c + 3].copy_from_slice(&ball(budget.base_joint));
    }
    for i in 0..CHAINS {
        let p = ball(budget.rail_alignment);
        let c = columns::BASE_JOINT + 3 * i;
        for k in 0..3 {
            e[c + k] += p[k];
        }
    }
    e
}

/// The error matrices of every region pose of a problem.
pub fn region_error_matrices(p: &Problem) -> Result<Vec<Mat6x48>, AnalysisError> {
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
            error_matrix(&sol, &pose.position, &pose.rotation()).ok_or(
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
/// packed once (a 48 x n matrix), and each run of [`POSES_PER_GEMM`] poses is one matrix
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
    let rows = stacked.nrows();
    let n = count as usize;
    let mut eps = DMatrix::<Real>::zeros(ERROR_SOURCES, n);
    for (c, t) in (first..first + count).enumerate() {
        eps.column_mut(c)
            .copy_from_slice(&draw_errors(budget, seed, t));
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

/// The sums over `trials` trials at `poses` poses from `block(first, count)`, the sums of the
/// trials [first, first + count): blocks of [`TRIAL_BLOCK`] trials on rayon's current pool,
/// merged in block order, so the result does not depend on the thread count. Every CPU
/// Monte Carlo runs through here.
pub fn simulate_blocks(
    poses: usize,
    trials: u64,
    progress: &(dyn Fn(u64) + Sync),
    block: impl Fn(u64, u64) -> McSums + Sync,
) -> McSums {
    let blocks = trials.div_ceil(TRIAL_BLOCK);
    let mut total = McSums::new(poses);
    const GROUP: u64 = 64;
    let mut b0 = 0;
    while b0 < blocks {
        let b1 = (b0 + GROUP).min(blocks);
        let parts: Vec<McSums> = (b0..b1)
            .into_par_iter()
            .map(|b| {
                let first = b * TRIAL_BLOCK;
                let count = TRIAL_BLOCK.min(trials - first);
                block(first, count)
            })
            .collect();
        for part in &parts {
            total.merge(part);
        }
        progress(total.trials);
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
