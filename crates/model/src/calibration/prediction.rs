//! The accuracy after calibration (docs/model.md, Calibration). The identified errors eps_hat = Phi^+ y leave
//! the residual eps - eps_hat = P_null eps - Phi^+ noise (scaled units), whose covariance is
//! C = P_null S0 P_null + (Phi^T Phi)^+ (S0 = diag(kappa), the prior of the scaled errors); the
//! compensated machine's error at pose p is E_p S (eps - eps_hat), of covariance
//! E_p S C S E_p^T. Its 3 sigma per component, maximum over the region poses, is the predicted
//! accuracy after calibration; with C = S0 it is the uncalibrated one (the analytic 3 sigma of
//! the Monte Carlo).

use super::identifiability::Identifiability;
use super::jacobian::{budget_scaled, Scaling};
use crate::design::Problem;
use crate::error::AnalysisError;
use crate::math::{Mat6x48, Real, ERROR_SOURCES, POSE_COMPONENTS};
use crate::montecarlo::{region_error_matrices, to_report_units};
use nalgebra::DMatrix;

/// The region poses' maps from scaled errors to pose errors, E_p S.
#[derive(Debug, Clone)]
pub struct Predictor {
    pub scaling: Scaling,
    /// E_p S of every region pose (E's row units per scaled error).
    pub region: Vec<Mat6x48>,
}

impl Predictor {
    /// The predictor of a problem's region and budget.
    pub fn new(p: &Problem) -> Result<Predictor, AnalysisError> {
        let scaling = Scaling::new(&p.budget);
        let region = region_error_matrices(p)?
            .iter()
            .map(|e| budget_scaled(e, &scaling))
            .collect();
        Ok(Predictor { scaling, region })
    }

    /// The prior covariance S0 of the scaled errors.
    pub fn prior(&self) -> DMatrix<Real> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.scaling.kappa))
    }

    /// C = P_null S0 P_null + (Phi^T Phi)^+ of an identification.
    pub fn residual_covariance(&self, id: &Identifiability) -> DMatrix<Real> {
        let p = id.null_projector();
        &p * self.prior() * &p + id.gram_pseudo_inverse()
    }

    /// 3 sigma per component (um and degrees) at every region pose for a covariance `c` of the
    /// scaled errors.
    pub fn three_sigma_per_pose(&self, c: &DMatrix<Real>) -> Vec<[Real; POSE_COMPONENTS]> {
        self.region
            .iter()
            .map(|e| {
                let ed = DMatrix::from_fn(POSE_COMPONENTS, ERROR_SOURCES, |j, k| e[(j, k)]);
                let ec = &ed * c;
                std::array::from_fn(|j| {
                    let var = ec.row(j).dot(&ed.row(j)).max(0.0);
                    to_report_units(j, 3.0 * var.sqrt())
                })
            })
            .collect()
    }

    /// The maximum over region poses of 3 sigma per component for a covariance `c`.
    pub fn three_sigma(&self, c: &DMatrix<Real>) -> [Real; POSE_COMPONENTS] {
        crate::montecarlo::max_over_poses(self.three_sigma_per_pose(c))
    }

    /// Uncalibrated: the maximum over region poses of 3 sigma from the budget alone.
    pub fn three_sigma_before(&self) -> [Real; POSE_COMPONENTS] {
        self.three_sigma(&self.prior())
    }

    /// After calibration with the identification `id`.
    pub fn three_sigma_after(&self, id: &Identifiability) -> [Real; POSE_COMPONENTS] {
        self.three_sigma(&self.residual_covariance(id))
    }
}
