//! The exact-kinematics Monte Carlo: per trial and region pose, dX_exact (the perturbed
//! machine's forward kinematics, [`super::machine`]) beside dX = E d_eps from the same draws
//! ([`crate::montecarlo::draw_errors`]), reduced per pose into [`ExactSums`] and reported as
//! [`ExactReport`] (shared by every engine); [`run`] is the plain f64 reference.
//!
//! The sums keep dX_lin = E d_eps and the difference d = dX_exact - dX_lin (not dX_exact
//! itself): var(dX_exact) = var(dX_lin) + 2 cov(dX_lin, d) + var(d) then carries the small
//! difference at full relative precision, in f32 on the GPU too.
//!
//! A trial-pose whose Newton does not converge is counted in [`Convergence::failed`] and left out
//! of that pose's sums (every sum of the pose alike, so the moments stay consistent); the
//! report says how many.
//!
//! Units of the sums: as E's rows, um for positions and um / mm (1e-3 rad) for angles.

use super::machine::{NominalPose, Perturbation};
use crate::design::Problem;
use crate::error::AnalysisError;
use crate::geometry::Geometry;
use crate::math::{Mat6x48, Real, ERROR_SOURCES, POSE_COMPONENTS};
use crate::montecarlo::{
    analytic_three_sigma, draw_errors, max_over_poses, region_error_matrices, to_report_units,
    McReport,
};
use crate::region::Region;
use nalgebra::SVector;
use serde::Serialize;

/// Per-pose components (x, y, z, theta_x, theta_y, theta_z).
pub type Components = [Real; POSE_COMPONENTS];

/// Geometry units (mm, rad) to the units of E's rows (um, 1e-3 rad).
pub const TO_E_UNITS: Real = 1e3;

/// Per-pose sums over the converged trials of dX_lin = E d_eps and d = dX_exact - dX_lin.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactSums {
    pub trials: u64,
    /// Converged samples per pose (the count of every sum of the pose).
    pub samples: Vec<u64>,
    pub sum_lin: Vec<Components>,
    pub sum_sq_lin: Vec<Components>,
    pub max_abs_lin: Vec<Components>,
    pub sum_diff: Vec<Components>,
    pub sum_sq_diff: Vec<Components>,
    /// Sum of dX_lin * d.
    pub sum_cross: Vec<Components>,
    /// Largest |d| (the linearisation error).
    pub max_abs_diff: Vec<Components>,
    /// Trial-poses whose Newton did not converge.
    pub failed: u64,
    /// `iterations[k]`: trial-poses (converged or not) that took k Newton iterations.
    pub iterations: Vec<u64>,
}

impl ExactSums {
    /// Zero sums for `poses` poses.
    pub fn new(poses: usize) -> ExactSums {
        let z = vec![[0.0; POSE_COMPONENTS]; poses];
        ExactSums {
            trials: 0,
            samples: vec![0; poses],
            sum_lin: z.clone(),
            sum_sq_lin: z.clone(),
            max_abs_lin: z.clone(),
            sum_diff: z.clone(),
            sum_sq_diff: z.clone(),
            sum_cross: z.clone(),
            max_abs_diff: z,
            failed: 0,
            iterations: Vec::new(),
        }
    }

    /// Add one converged sample at pose `p` (E units).
    #[inline]
    pub fn add(&mut self, p: usize, lin: &Components, diff: &Components) {
        self.samples[p] += 1;
        for j in 0..POSE_COMPONENTS {
            let (l, d) = (lin[j], diff[j]);
            self.sum_lin[p][j] += l;
            self.sum_sq_lin[p][j] += l * l;
            self.max_abs_lin[p][j] = self.max_abs_lin[p][j].max(l.abs());
            self.sum_diff[p][j] += d;
            self.sum_sq_diff[p][j] += d * d;
            self.sum_cross[p][j] += l * d;
            self.max_abs_diff[p][j] = self.max_abs_diff[p][j].max(d.abs());
        }
    }

    /// Count one Newton run of `iterations` iterations.
    #[inline]
    pub fn count_iterations(&mut self, iterations: u32) {
        let k = iterations as usize;
        if self.iterations.len() <= k {
            self.iterations.resize(k + 1, 0);
        }
        self.iterations[k] += 1;
    }

    /// Add another block's sums (in a fixed order, for reproducibility).
    pub fn merge(&mut self, o: &ExactSums) {
        self.trials += o.trials;
        self.failed += o.failed;
        for p in 0..self.samples.len() {
            self.samples[p] += o.samples[p];
            for j in 0..POSE_COMPONENTS {
                self.sum_lin[p][j] += o.sum_lin[p][j];
                self.sum_sq_lin[p][j] += o.sum_sq_lin[p][j];
                self.max_abs_lin[p][j] = self.max_abs_lin[p][j].max(o.max_abs_lin[p][j]);
                self.sum_diff[p][j] += o.sum_diff[p][j];
                self.sum_sq_diff[p][j] += o.sum_sq_diff[p][j];
                self.sum_cross[p][j] += o.sum_cross[p][j];
                self.max_abs_diff[p][j] = self.max_abs_diff[p][j].max(o.max_abs_diff[p][j]);
            }
        }
        if self.iterations.len() < o.iterations.len() {
            self.iterations.resize(o.iterations.len(), 0);
        }
        for (a, b) in self.iterations.iter_mut().zip(&o.iterations) {
            *a += b;
        }
    }

    /// Per pose: (var of dX_lin, var of dX_exact, var of d), E units squared.
    pub fn variances(&self) -> Vec<[(Real, Real, Real); POSE_COMPONENTS]> {
        (0..self.samples.len())
            .map(|p| {
                let n = self.samples[p] as Real;
                std::array::from_fn(|j| {
                    let (sl, sd) = (self.sum_lin[p][j], self.sum_diff[p][j]);
                    let var_l = ((self.sum_sq_lin[p][j] - sl * sl / n) / (n - 1.0)).max(0.0);
                    let var_d = ((self.sum_sq_diff[p][j] - sd * sd / n) / (n - 1.0)).max(0.0);
                    let cov = (self.sum_cross[p][j] - sl * sd / n) / (n - 1.0);
                    let var_e = (var_l + 2.0 * cov + var_d).max(0.0);
                    (var_l, var_e, var_d)
                })
            })
            .collect()
    }
}

/// How the Newton runs went, over every trial and region pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Convergence {
    /// trials x region poses.
    pub trial_poses: u64,
    pub converged: u64,
    /// Not converged within the iteration limit (left out of the sums, never silently).
    pub failed: u64,
    pub iterations_mean: Real,
    pub iterations_max: u32,
    /// `iterations_histogram[k]`: runs that took k iterations.
    pub iterations_histogram: Vec<u64>,
}

/// The exact-kinematics Monte Carlo report of a problem at an error scale.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExactReport {
    /// The linear Monte Carlo of the same draws at the scaled budget (three_sigma_mc is the
    /// 3 sigma of E d_eps; three_sigma_analytic from E S E^T).
    #[serde(flatten)]
    pub linear: McReport,
    /// The factor on every error.
    pub scale: Real,
    /// Max over region poses of 3 sigma of dX_exact (x, y, z um; angles deg).
    pub three_sigma_exact: Components,
    /// Largest |dX_exact - E d_eps| over trials and poses (um, deg).
    pub linearisation_error: Components,
    /// (three_sigma_exact - three_sigma_mc) / three_sigma_mc, per component: how far the
    /// reported 3 sigma move when the kinematics are exact.
    pub relative_gap: Components,
    /// Max over region poses of sigma(dX_exact - E d_eps) / sigma(E d_eps), per component: the
    /// linearisation error relative to the error, per sample (grows in proportion with the
    /// scale).
    pub linearisation_ratio: Components,
    pub convergence: Convergence,
}

impl ExactReport {
    /// The largest |relative_gap| over components.
    pub fn max_relative_gap(&self) -> Real {
        self.relative_gap.iter().fold(0.0, |m, g| m.max(g.abs()))
    }

    /// The largest linearisation_ratio over components.
    pub fn max_linearisation_ratio(&self) -> Real {
        self.linearisation_ratio.iter().fold(0.0, |m, g| m.max(*g))
    }
}

/// The range of the exact Monte Carlo's error scale: from a thousandth of the budget, where the
/// difference from the linear model is still many orders above rounding, to a thousand times
/// it (errors of centimetres), where the perturbed machine's kinematics still converge on the
/// paper's designs. At 0 the linearisation ratios are 0/0; at 1e5 no pose converges.
pub const SCALE_RANGE: [Real; 2] = [1e-3, 1e3];

/// The problem with every error of its budget multiplied by `scale` (in [`SCALE_RANGE`]).
pub fn scaled_problem(p: &Problem, scale: Real) -> Result<Problem, AnalysisError> {
    if !(SCALE_RANGE[0]..=SCALE_RANGE[1]).contains(&scale) {
        return Err(AnalysisError::Input {
            field: "scale".into(),
            reason: format!(
                "must be in [{}, {}] (a factor on every error of the budget), got {scale}",
                SCALE_RANGE[0], SCALE_RANGE[1]
            ),
        });
    }
    let mut q = *p;
    let b = &mut q.budget;
    b.actuator *= scale;
    b.link *= scale;
    b.platform_joint *= scale;
    b.base_joint *= scale;
    b.rail_alignment *= scale;
    Ok(q)
}

/// E and the nominal quantities of every region pose of a problem.
pub fn prepare(p: &Problem) -> Result<(Vec<Mat6x48>, Vec<NominalPose>), AnalysisError> {
    let es = region_error_matrices(p)?;
    let g = Geometry::from_design(&p.design);
    let region = Region::new(&g, &p.region).ok_or(AnalysisError::NoRegion)?;
    let noms = region
        .poses
        .iter()
        .enumerate()
        .map(|(index, pose)| {
            NominalPose::new(&g, pose).map_err(|e| AnalysisError::PoseNotUsable {
                index,
                status: format!("{e:?}").to_lowercase(),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((es, noms))
}

/// Check the arguments every engine takes.
pub fn check_arguments(trials: u64) -> Result<(), AnalysisError> {
    if trials < 2 {
        return Err(AnalysisError::Input {
            field: "trials".into(),
            reason: format!("must be at least 2, got {trials}"),
        });
    }
    Ok(())
}

/// Sums of one block of trials [first, first + count), plainly: E d_eps by the 6x48 product,
/// dX_exact by [`NominalPose::solve`] (Newton, analytic Jacobian updated every iteration).
pub fn block_sums(
    es: &[Mat6x48],
    noms: &[NominalPose],
    p: &Problem,
    seed: u64,
    first: u64,
    count: u64,
) -> ExactSums {
    let mut acc = ExactSums::new(es.len());
    acc.trials = count;
    for t in first..first + count {
        let eps = draw_errors(&p.budget, seed, t);
        let pert = Perturbation::from_errors(&eps);
        let eps = SVector::<Real, ERROR_SOURCES>::from(eps);
        for (k, (e, nom)) in es.iter().zip(noms).enumerate() {
            let lin = e * eps;
            let sol = nom.solve(&pert);
            acc.count_iterations(sol.iterations);
            if !sol.converged {
                acc.failed += 1;
                continue;
            }
            let lin: Components = std::array::from_fn(|j| lin[j]);
            let diff = std::array::from_fn(|j| sol.offset[j] * TO_E_UNITS - lin[j]);
            acc.add(k, &lin, &diff);
        }
    }
    acc
}

pub use crate::montecarlo::simulate_blocks;

impl crate::montecarlo::BlockSums for ExactSums {
    fn empty(poses: usize) -> Self {
        ExactSums::new(poses)
    }
    fn merge_block(&mut self, other: &Self) {
        self.merge(other)
    }
    fn trials(&self) -> u64 {
        self.trials
    }
}

/// The exact-kinematics Monte Carlo of a problem, plainly in f64 ([`block_sums`]): `trials`
/// trials under `seed`, every error multiplied by `scale`.
pub fn run(
    p: &Problem,
    trials: u64,
    seed: u64,
    scale: Real,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ExactReport, AnalysisError> {
    check_arguments(trials)?;
    let q = scaled_problem(p, scale)?;
    let (es, noms) = prepare(&q)?;
    let sums = simulate_blocks(es.len(), trials, progress, |first, count| {
        block_sums(&es, &noms, &q, seed, first, count)
    });
    Ok(report_from_sums(&q, &es, &sums, seed, scale))
}

/// Assemble the report from sums (shared by every engine); `scaled` is the problem at the
/// scaled budget.
pub fn report_from_sums(
    scaled: &Problem,
    es: &[Mat6x48],
    sums: &ExactSums,
    seed: u64,
    scale: Real,
) -> ExactReport {
    let vars = sums.variances();
    let three = |j: usize, var: Real| to_report_units(j, 3.0 * var.sqrt());
    let three_sigma_mc = max_over_poses(
        vars.iter()
            .map(|v| std::array::from_fn(|j| three(j, v[j].0))),
    );
    let three_sigma_exact = max_over_poses(
        vars.iter()
            .map(|v| std::array::from_fn(|j| three(j, v[j].1))),
    );
    let linearisation_ratio = max_over_poses(
        vars.iter()
            .map(|v| std::array::from_fn(|j| (v[j].2 / v[j].0).sqrt())),
    );
    let units =
        |m: &Components| -> Components { std::array::from_fn(|j| to_report_units(j, m[j])) };
    let linear = McReport {
        trials: sums.trials,
        seed,
        three_sigma_mc,
        three_sigma_analytic: max_over_poses(
            es.iter().map(|e| analytic_three_sigma(e, &scaled.budget)),
        ),
        max_abs: max_over_poses(sums.max_abs_lin.iter().map(units)),
    };
    let runs: u64 = sums.iterations.iter().sum();
    let weighted: u64 = sums
        .iterations
        .iter()
        .enumerate()
        .map(|(k, n)| k as u64 * n)
        .sum();
    let trial_poses = sums.trials * es.len() as u64;
    ExactReport {
        scale,
        three_sigma_exact,
        linearisation_error: max_over_poses(sums.max_abs_diff.iter().map(units)),
        relative_gap: std::array::from_fn(|j| {
            (three_sigma_exact[j] - three_sigma_mc[j]) / three_sigma_mc[j]
        }),
        linearisation_ratio,
        convergence: Convergence {
            trial_poses,
            converged: trial_poses - sums.failed,
            failed: sums.failed,
            iterations_mean: weighted as Real / runs.max(1) as Real,
            iterations_max: sums.iterations.len().saturating_sub(1) as u32,
            iterations_histogram: sums.iterations.clone(),
        },
        linear,
    }
}
