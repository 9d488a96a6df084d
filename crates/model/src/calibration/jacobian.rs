//! The scaled identification Jacobian (docs/model.md, Calibration): Phi = [E_1; ...; E_N] with each row divided
//! by the tracker's noise sigma of its component and each column multiplied by the error's
//! budget t_j, so that Phi eps_s = y_s maps scaled errors (eps = S eps_s, S = diag(t_j)) to
//! measurements in units of their noise (unit variance each).
//!
//! Units: E maps errors in um to positions in um and angles in um / mm = 1e-3 rad, so the
//! angular noise enters in 1e-3 rad.

use crate::design::ErrorBudget;
use crate::error_model::{columns, error_matrix};
use crate::geometry::Geometry;
use crate::kinematics::{inverse, Pose};
use crate::math::{Mat6x48, Real, CHAINS, ERROR_SOURCES, POSE_COMPONENTS};
use nalgebra::DMatrix;
use serde::Serialize;

/// The tracker's measurement noise: one standard deviation per position axis and per rotation
/// axis (docs/model.md defaults: 10 um and 0.001 deg, a laser tracker).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Noise {
    /// Per position axis, um.
    pub position_um: Real,
    /// Per rotation axis, degrees.
    pub orientation_deg: Real,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            position_um: 10.0,
            orientation_deg: 0.001,
        }
    }
}

impl Noise {
    /// The noise sigma of pose component `j` in the units of E's rows (um, 1e-3 rad).
    pub fn sigma(&self, j: usize) -> Real {
        if j < 3 {
            self.position_um
        } else {
            self.orientation_deg.to_radians() * 1e3
        }
    }

    /// The six sigmas in E's row units.
    pub fn sigmas(&self) -> [Real; POSE_COMPONENTS] {
        std::array::from_fn(|j| self.sigma(j))
    }

    /// Whether both sigmas are finite and positive (the weights 1 / sigma exist).
    pub fn is_valid(&self) -> bool {
        self.position_um.is_finite()
            && self.position_um > 0.0
            && self.orientation_deg.is_finite()
            && self.orientation_deg > 0.0
    }
}

/// The column scaling of Phi and the prior of the scaled errors, from the error budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// t_j (um): the half-width of an interval error, the radius of a ball; the shared
    /// dOA_0 + dA columns take the root sum of squares of their two radii.
    pub t: [Real; ERROR_SOURCES],
    /// kappa_j: the variance of the scaled error eps_j / t_j (1/3 for an interval, 1/5 per
    /// component of a ball; the sum of two balls of radii r1, r2 has (r1^2 + r2^2) / 5 = t^2 / 5).
    pub kappa: [Real; ERROR_SOURCES],
}

impl Scaling {
    /// The scaling of a budget (Table 2 by default).
    pub fn new(b: &ErrorBudget) -> Scaling {
        let mut t = [0.0; ERROR_SOURCES];
        let mut kappa = [0.2; ERROR_SOURCES];
        let base = b.base_joint.hypot(b.rail_alignment);
        for i in 0..CHAINS {
            t[columns::ACTUATOR + i] = b.actuator;
            t[columns::LINK + i] = b.link;
            kappa[columns::ACTUATOR + i] = 1.0 / 3.0;
            kappa[columns::LINK + i] = 1.0 / 3.0;
            for k in 0..3 {
                t[columns::PLATFORM_JOINT + 3 * i + k] = b.platform_joint;
                t[columns::BASE_JOINT + 3 * i + k] = base;
            }
        }
        Scaling { t, kappa }
    }
}

/// The error matrix E at a pose of the nominal machine, or `None` where the pose is unreachable,
/// out of stroke or singular (no calibration measurement can be taken there).
pub fn pose_error_matrix(g: &Geometry, pose: &Pose) -> Option<Mat6x48> {
    let sol = inverse(g, pose).ok()?;
    if !sol.in_stroke {
        return None;
    }
    error_matrix(&sol, &pose.position, &pose.rotation())
}

/// One pose's block of Phi: E with row j over sigma_j and column k times t_k.
pub fn scaled_block(e: &Mat6x48, noise: &Noise, s: &Scaling) -> Mat6x48 {
    let sig = noise.sigmas();
    Mat6x48::from_fn(|j, k| e[(j, k)] * s.t[k] / sig[j])
}

/// E S: the map from scaled errors to a pose's error (E's row units), for predictions.
pub fn budget_scaled(e: &Mat6x48, s: &Scaling) -> Mat6x48 {
    Mat6x48::from_fn(|j, k| e[(j, k)] * s.t[k])
}

/// Phi of a set of scaled blocks: block p's rows at 6 p.. 6 p + 6.
pub fn stack_blocks<'a>(blocks: impl ExactSizeIterator<Item = &'a Mat6x48>) -> DMatrix<Real> {
    let n = blocks.len();
    let mut phi = DMatrix::zeros(POSE_COMPONENTS * n, ERROR_SOURCES);
    for (p, b) in blocks.enumerate() {
        phi.view_mut((POSE_COMPONENTS * p, 0), (POSE_COMPONENTS, ERROR_SOURCES))
            .copy_from(b);
    }
    phi
}
