//! Calibrate, then validate, through the exact kinematics (docs/model.md, Calibration). Each trial draws the
//! machine's true errors from the budget (the Monte Carlo's Philox streams,
//! [`crate::montecarlo::draw_errors`]), measures the planned poses on the perturbed machine
//! (its forward kinematics, [`crate::exact::machine`]) with the tracker's Gaussian noise,
//! identifies the errors (eps_hat = Phi^+ y, as predicted), and compensates them: to reach a
//! region pose the controller sets each slider where the identified machine's inverse
//! kinematics puts it, less the identified actuator offset. The true machine's pose error
//! there (its forward kinematics again) is the error after calibration; the same trial
//! without compensation is the error before.
//!
//! Reported as the Monte Carlo is: per component, the maximum over region poses of 3 sigma
//! over trials. Trials run in blocks reduced in order, so results do not depend on the thread
//! count.

use super::identifiability::Identifiability;
use super::jacobian::{pose_error_matrix, scaled_block, stack_blocks, Noise, Scaling};
use crate::design::Problem;
use crate::error::AnalysisError;
use crate::exact::machine::{NominalPose, Perturbation};
use crate::geometry::Geometry;
use crate::kinematics::{inverse, Pose};
use crate::math::{Real, CHAINS, ERROR_SOURCES, POSE_COMPONENTS};
use crate::montecarlo::{draw_errors, max_over_poses, to_report_units};
use crate::philox::TrialStream;
use crate::region::Region;
use nalgebra::DVector;
use rayon::prelude::*;
use serde::Serialize;

/// Stream tag of the measurement noise (the Philox key is the seed plus the tag; the trial's
/// errors come from the seed's own stream, as the Monte Carlo draws them).
pub const NOISE_TAG: u64 = 0xCA1B_0000_0000_0003;
/// Trials per reduction block.
const BLOCK: u64 = 32;
/// E's row units (um, 1e-3 rad) per geometry unit (mm, rad).
const TO_E_UNITS: Real = 1e3;

/// The simulated accuracy before and after calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationReport {
    pub trials: u64,
    pub seed: u64,
    /// Trials left out because some forward kinematics did not converge, or the identified
    /// machine could not reach a region pose.
    pub failed: u64,
    /// Max over region poses of 3 sigma (x, y, z um; theta_x, theta_y, theta_z deg).
    pub three_sigma_before: [Real; POSE_COMPONENTS],
    pub three_sigma_after: [Real; POSE_COMPONENTS],
}

#[derive(Debug, Clone)]
struct Sums {
    trials: u64,
    failed: u64,
    before: Vec<[Real; 12]>,
    after: Vec<[Real; 12]>,
}

impl Sums {
    fn new(poses: usize) -> Sums {
        Sums {
            trials: 0,
            failed: 0,
            before: vec![[0.0; 12]; poses],
            after: vec![[0.0; 12]; poses],
        }
    }

    fn merge(&mut self, o: &Sums) {
        self.trials += o.trials;
        self.failed += o.failed;
        for (a, b) in self.before.iter_mut().zip(&o.before) {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        for (a, b) in self.after.iter_mut().zip(&o.after) {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
    }

    fn three_sigma(&self, s: &[[Real; 12]]) -> [Real; POSE_COMPONENTS] {
        let n = self.trials as Real;
        max_over_poses(s.iter().map(|q| {
            std::array::from_fn(|j| {
                let var = ((q[6 + j] - q[j] * q[j] / n) / (n - 1.0)).max(0.0);
                to_report_units(j, 3.0 * var.sqrt())
            })
        }))
    }
}

fn add(acc: &mut [Real; 12], x: &[Real; 6]) {
    for j in 0..6 {
        let v = x[j] * TO_E_UNITS;
        acc[j] += v;
        acc[6 + j] += v * v;
    }
}

/// Two standard normal numbers from two uniforms (Box-Muller).
fn normal_pair(s: &mut TrialStream) -> (Real, Real) {
    let (u, v) = (s.next_unit(), s.next_unit());
    let r = (-2.0 * u.ln()).sqrt();
    let (sn, cs) = (std::f64::consts::TAU * v).sin_cos();
    (r * cs, r * sn)
}

/// Simulate `trials` calibrations on the measured poses `plan`.
pub fn simulate(
    p: &Problem,
    plan: &[Pose],
    noise: &Noise,
    trials: u64,
    seed: u64,
) -> Result<SimulationReport, AnalysisError> {
    if trials < 2 {
        return Err(AnalysisError::Input {
            field: "simulate".into(),
            reason: format!("must be at least 2 trials, got {trials}"),
        });
    }
    let g = Geometry::from_design(&p.design);
    let scaling = Scaling::new(&p.budget);
    let unusable = |what: &str, index: usize| AnalysisError::PoseNotUsable {
        index,
        status: format!("{what} (a calibration pose)"),
    };
    let mut blocks = Vec::with_capacity(plan.len());
    let mut measured = Vec::with_capacity(plan.len());
    for (k, pose) in plan.iter().enumerate() {
        let e = pose_error_matrix(&g, pose).ok_or_else(|| unusable("not measurable", k))?;
        blocks.push(scaled_block(&e, noise, &scaling));
        measured.push(NominalPose::new(&g, pose).map_err(|_| unusable("singular", k))?);
    }
    let phi = stack_blocks(blocks.iter());
    let id = Identifiability::of_phi(&phi, plan.len());
    let pinv = id.pseudo_inverse(&phi);
    let region = Region::new(&g, &p.region).ok_or(AnalysisError::NoRegion)?;
    let targets: Vec<NominalPose> = region
        .poses
        .iter()
        .enumerate()
        .map(|(k, pose)| {
            NominalPose::new(&g, pose).map_err(|_| AnalysisError::PoseNotUsable {
                index: k,
                status: "unreachable or singular".into(),
            })
        })
        .collect::<Result<_, _>>()?;
    let sig = noise.sigmas();
    let trial = |t: u64, sums: &mut Sums| -> Option<()> {
        let eps = draw_errors(&p.budget, seed, t);
        let truth = Perturbation::from_errors(&eps);
        let mut ns = TrialStream::new(seed.wrapping_add(NOISE_TAG), t);
        let mut y = DVector::zeros(POSE_COMPONENTS * plan.len());
        for (k, nom) in measured.iter().enumerate() {
            let sol = nom.solve(&truth);
            if !sol.converged {
                return None;
            }
            for j in (0..6).step_by(2) {
                let (a, b) = normal_pair(&mut ns);
                for (jj, z) in [(j, a), (j + 1, b)] {
                    let v = sol.offset[jj] * TO_E_UNITS + sig[jj] * z;
                    y[6 * k + jj] = v / sig[jj];
                }
            }
        }
        let xs = &pinv * y;
        let hat: [Real; ERROR_SOURCES] = std::array::from_fn(|j| xs[j] * scaling.t[j]);
        let est = Perturbation::from_errors(&hat);
        let mut gid = g;
        for i in 0..CHAINS {
            gid.a0[i] += est.d_base[i];
            gid.bp[i] += est.d_platform[i];
            gid.l[i] += est.d_link[i];
        }
        let mut before = vec![[0.0; 6]; targets.len()];
        let mut after = vec![[0.0; 6]; targets.len()];
        for (q, (nom, pose)) in targets.iter().zip(&region.poses).enumerate() {
            let b = nom.solve(&truth);
            let lam = inverse(&gid, pose).ok()?.lambda;
            let mut comp = truth;
            for (i, l) in lam.iter().enumerate() {
                comp.d_lambda[i] = l - est.d_lambda[i] + truth.d_lambda[i] - nom.lambda[i];
            }
            let a = nom.solve(&comp);
            if !(a.converged && b.converged) {
                return None;
            }
            before[q] = b.offset;
            after[q] = a.offset;
        }
        for q in 0..targets.len() {
            add(&mut sums.before[q], &before[q]);
            add(&mut sums.after[q], &after[q]);
        }
        sums.trials += 1;
        Some(())
    };
    let blocks_n = trials.div_ceil(BLOCK);
    let parts: Vec<Sums> = (0..blocks_n)
        .into_par_iter()
        .map(|b| {
            let mut s = Sums::new(targets.len());
            for t in b * BLOCK..((b + 1) * BLOCK).min(trials) {
                if trial(t, &mut s).is_none() {
                    s.failed += 1;
                }
            }
            s
        })
        .collect();
    let mut total = Sums::new(targets.len());
    for part in &parts {
        total.merge(part);
    }
    if total.trials < 2 {
        return Err(AnalysisError::Input {
            field: "simulate".into(),
            reason: format!(
                "{} of {trials} trials failed (forward kinematics or compensation)",
                total.failed
            ),
        });
    }
    Ok(SimulationReport {
        trials: total.trials,
        seed,
        failed: total.failed,
        three_sigma_before: total.three_sigma(&total.before),
        three_sigma_after: total.three_sigma(&total.after),
    })
}
