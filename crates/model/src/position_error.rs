//! The analytic 3 sigma position error of an error budget at a solved pose: the largest
//! position component of the covariance E S E^T (docs/model.md, Monte Carlo; S from the design's
//! Table 2 budget), in micrometres. The engines' accuracy-constrained workspace census
//! (`hsm_engines::engine::Engine::accurate_positions`) is decided by it; the workspace job wraps it
//! in `hsm_jobs::workspace::accuracy`.
//!
//! ## The covariance without E
//! E = J K with K = [I6 M N1 N2] (see [`crate::error_model`]). Every row of K touches the
//! columns of its own chain only and S is diagonal, so K S K^T is diagonal:
//! `D_ii = sum_k K_ik^2 S_k` (for the default budget `s_act + (s_link + s_pj |R^T n_i|^2 +
//! s_bj |n_i|^2) / c_i^2`). Hence `E S E^T = J D J^T` and the variance of position component j
//! is `sum_i J_ji^2 D_ii`: one 6x6 inverse per point instead of the 6x48 product. Positions
//! come out in um (the errors are in um and the position rows of E are dimensionless). The
//! tests compare it with [`crate::montecarlo::analytic_three_sigma`] on the full E.
//!
//! With J = (diag(1/c) G)^-1 = G^-1 diag(c), the same variance is `sum_i (G^-1)_ji^2 c_i^2
//! D_ii`, where `c_i^2 D_ii = c_i^2 s_act + s_link + sum_j (R^T n_i)_j^2 s_pj + sum_j n_ij^2
//! s_bj` has no division: the form the GPU kernel evaluates (`shaders/workspace.wgsl`).

use crate::design::ErrorBudget;
use crate::error_model::{inverse_jacobian, is_singular, plucker_matrix, source_matrix};
use crate::geometry::Geometry;
use crate::kinematics::{inverse_frame, Frame, IkSolution};
use crate::math::{Real, CHAINS, ERROR_SOURCES};

/// The analytic 3 sigma position error of one design's error budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionAccuracy {
    variances: [Real; ERROR_SOURCES],
}

impl PositionAccuracy {
    /// For the error budget of a design file (Table 2 by default).
    pub fn new(budget: &ErrorBudget) -> PositionAccuracy {
        PositionAccuracy {
            variances: budget.variances(),
        }
    }

    /// The variances S_k of the 48 error sources (um^2, column order of E).
    pub fn variances(&self) -> &[Real; ERROR_SOURCES] {
        &self.variances
    }

    /// 3 sigma of x, y and z (um) at a solved pose; `None` when singular.
    pub fn three_sigma_of(&self, sol: &IkSolution, frame: &Frame) -> Option<[Real; 3]> {
        let g = plucker_matrix(sol, &frame.position);
        if is_singular(sol, &g) {
            return None;
        }
        self.three_sigma_regular(sol, frame)
    }

    /// [`PositionAccuracy::three_sigma_of`] at a pose known to be regular, without the
    /// singularity verdict (an SVD, most of the cost): the column volume's accuracy limit,
    /// whose singular poses have no volume. `None` where J^-1 cannot be inverted.
    pub fn three_sigma_regular(&self, sol: &IkSolution, frame: &Frame) -> Option<[Real; 3]> {
        let s = self.three_sigma_components(sol, frame)?;
        let out = [s[0], s[1], s[2]];
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// 3 sigma of all six pose components at a pose known to be regular, in E's units (um for
    /// positions; `montecarlo::to_report_units` converts the rotations to degrees), by the
    /// covariance without E (module docs): var_j = sum_i J_ji^2 D_ii. `None` where J^-1 cannot
    /// be inverted; a component may be non-finite where J is that badly conditioned.
    pub fn three_sigma_components(&self, sol: &IkSolution, frame: &Frame) -> Option<[Real; 6]> {
        let j = inverse_jacobian(sol, &frame.position).try_inverse()?;
        let k = source_matrix(sol, &frame.rotation);
        let d: [Real; CHAINS] = std::array::from_fn(|i| {
            (0..ERROR_SOURCES)
                .map(|c| k[(i, c)] * k[(i, c)] * self.variances[c])
                .sum()
        });
        Some(std::array::from_fn(|r| {
            let var: Real = (0..CHAINS).map(|i| j[(r, i)] * j[(r, i)] * d[i]).sum();
            3.0 * var.sqrt()
        }))
    }

    /// The largest of the three position 3 sigma (um) at a frame; `None` when unreachable or
    /// singular.
    pub fn max_three_sigma(&self, g: &Geometry, frame: &Frame) -> Option<Real> {
        let sol = inverse_frame(g, frame).ok()?;
        self.three_sigma_of(&sol, frame)
            .map(|s| s[0].max(s[1]).max(s[2]))
    }

    /// Whether the largest 3 sigma at `frame` is at most `max_error_um` (false where
    /// unreachable or singular): the verdict of the accuracy-constrained workspace.
    pub fn within(&self, g: &Geometry, frame: &Frame, max_error_um: Real) -> bool {
        self.max_three_sigma(g, frame)
            .is_some_and(|e| e <= max_error_um)
    }
}
