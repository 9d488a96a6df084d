//! The linear error model of MODEL.md (paper eqs. 2-19): dX = E d_eps with
//! E = J [I6 M N1 N2], d_eps = [dLambda(6); dL(6); dCB'(18); dOA_0 + dA(18)].

use crate::kinematics::IkSolution;
use crate::math::{Mat3, Mat6, Mat6x48, Real, Vec3, CHAINS};

/// Column offsets of the four error blocks in E.
pub mod columns {
    /// dLambda_i: column i.
    pub const ACTUATOR: usize = 0;
    /// dl_i: column 6 + i.
    pub const LINK: usize = 6;
    /// dCB'_i (platform frame): columns 12 + 3i .. 12 + 3i + 3.
    pub const PLATFORM_JOINT: usize = 12;
    /// dOA_i,0 + lambda_i da_i (base frame): columns 30 + 3i .. 30 + 3i + 3.
    pub const BASE_JOINT: usize = 30;
}

/// Relative size below which the platform Jacobian counts as singular: |det G| is compared
/// with the product of its row norms (Hadamard's bound), so the test is scale-free.
pub const SINGULAR_RATIO: Real = 1e-12;
/// |c_i| = |a_i . n_i| below which a chain counts as singular (link perpendicular to its rail).
pub const SINGULAR_COS: Real = 1e-9;

/// G: rows [n_i^T, (n_i x B_iC)^T]; J^-1 = diag(1/c_i) G.
pub fn plucker_matrix(sol: &IkSolution, position: &Vec3) -> Mat6 {
    let mut g = Mat6::zeros();
    for i in 0..CHAINS {
        let n = sol.n[i];
        let m = n.cross(&(position - sol.b[i]));
        for k in 0..3 {
            g[(i, k)] = n[k];
            g[(i, 3 + k)] = m[k];
        }
    }
    g
}

/// The inverse Jacobian J^-1: row i = [n_i^T, (n_i x B_iC)^T] / c_i.
pub fn inverse_jacobian(sol: &IkSolution, position: &Vec3) -> Mat6 {
    let mut g = plucker_matrix(sol, position);
    for i in 0..CHAINS {
        let inv_c = 1.0 / sol.c[i];
        for k in 0..6 {
            g[(i, k)] *= inv_c;
        }
    }
    g
}

/// Whether the configuration is singular (Type I: some c_i ~ 0; Type II: G rank-deficient).
pub fn is_singular(sol: &IkSolution, g: &Mat6) -> bool {
    is_singular_with(sol, g, g.determinant())
}

/// [`is_singular`] when det G is already known.
pub fn is_singular_with(sol: &IkSolution, g: &Mat6, det: Real) -> bool {
    if sol.c.iter().any(|c| c.abs() < SINGULAR_COS) {
        return true;
    }
    let rows: Real = (0..CHAINS).map(|i| g.row(i).norm()).product();
    !(det.abs() > SINGULAR_RATIO * rows)
}

/// The 6x48 matrix K = [I6 M N1 N2] (each row touches one chain only).
pub fn source_matrix(sol: &IkSolution, rotation: &Mat3) -> Mat6x48 {
    let mut k = Mat6x48::zeros();
    for i in 0..CHAINS {
        let inv_c = 1.0 / sol.c[i];
        let n = sol.n[i];
        let nr = rotation.transpose() * n; // (n^T R)^T
        k[(i, columns::ACTUATOR + i)] = 1.0;
        k[(i, columns::LINK + i)] = inv_c;
        for j in 0..3 {
            k[(i, columns::PLATFORM_JOINT + 3 * i + j)] = -nr[j] * inv_c;
            k[(i, columns::BASE_JOINT + 3 * i + j)] = n[j] * inv_c;
        }
    }
    k
}

/// The error matrix E = J K, or `None` at a singular configuration.
pub fn error_matrix(sol: &IkSolution, position: &Vec3, rotation: &Mat3) -> Option<Mat6x48> {
    let g = plucker_matrix(sol, position);
    if is_singular(sol, &g) {
        return None;
    }
    let j = inverse_jacobian(sol, position).try_inverse()?;
    Some(j * source_matrix(sol, rotation))
}
