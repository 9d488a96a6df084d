//! The linear error model of docs/model.md (paper eqs. 2-19): dX = E d_eps with
//! E = J [I6 M N1 N2], d_eps = [dLambda(6); dL(6); dCB'(18); dOA_0 + dA(18)].

use crate::kinematics::IkSolution;
use crate::math::{Mat3, Mat6, Mat6x48, Real, Vec3, CHAINS};

/// The column blocks of E (defined with the matrix sizes in [`crate::math`]).
pub use crate::math::columns;

/// The Hadamard ratio of the former singularity test, |det G| <= SINGULAR_RATIO * prod of the
/// row norms of G. Not unit-free (rows mix unit-free n_i and mm-valued moments); no engine uses it
/// any more (they all decide by [`KAPPA_SINGULAR`]). Kept only so that a test can count the
/// verdicts that changed (see [`legacy_hadamard_singular`]).
pub const SINGULAR_RATIO: Real = 1e-12;
/// |c_i| = |a_i . n_i| below which a chain counts as singular (link perpendicular to its rail).
/// Unit-free already.
pub const SINGULAR_COS: Real = 1e-9;

/// Condition number of the length-scaled G ([`scaled_plucker_matrix`]) above which a pose is
/// singular (Type II).
///
/// docs/model.md (Singular configurations) requires that no pose with condition number <= 1e6 be
/// called singular, so 1e6 is the
/// smallest admissible threshold, and it is the one chosen: the EAF of a pose is 1/|det G| up to
/// a well-conditioned factor, and an f64 computation of det G (elimination or SVD alike) carries
/// a relative error of about kappa * eps from the rounding of G's entries alone. At kappa = 1e6
/// that is ~2e-10, the agreement the engines are held to (1e-10 on EAF); above it two correct
/// f64 implementations no longer agree on the EAF, so such a pose has no reproducible value and
/// is called singular. Random reachable poses have kappa ~ 1e1..5e4 (10^4 sampled), so the
/// threshold sits well above them; the poses the former test called singular had kappa 1e2..4e5.
pub const KAPPA_SINGULAR: Real = 1e6;

/// How far a cheap bound on the condition number must clear [`KAPPA_SINGULAR`] before the fast
/// engines trust it without an SVD. It only has to absorb the rounding of det G and of the
/// Frobenius norm, a relative ~kappa * eps <= ~1e-9 near the threshold, and rounding of a
/// near-zero det on the singular side (a backward error of eps * F, negligible against the
/// ~4e-7 F the singular bound implies): 1 % is ample.
pub const BOUND_MARGIN: Real = 1.01;

/// The platform's characteristic length for the unit-free verdict: the RMS distance of the
/// platform joints B_i from their centroid. For a nominal design the centroid is OC and every
/// |B_i - OC| = |B'_i| = R_B, so this is R_B; it needs only the solved joints and is defined
/// for perturbed geometries too.
pub fn platform_length(sol: &IkSolution) -> Real {
    let c = sol.b.iter().sum::<Vec3>() / CHAINS as Real;
    (sol.b.iter().map(|b| (b - c).norm_squared()).sum::<Real>() / CHAINS as Real).sqrt()
}

/// G with its moment columns divided by `length`: every entry unit-free.
pub fn scaled_plucker_matrix(g: &Mat6, length: Real) -> Mat6 {
    let mut s = *g;
    for i in 0..CHAINS {
        for k in 3..6 {
            s[(i, k)] /= length;
        }
    }
    s
}

/// The 2-norm condition number sigma_max / sigma_min of a matrix by SVD: +infinity for a
/// rank-deficient matrix or one with non-finite entries.
pub fn condition_number(m: &Mat6) -> Real {
    // nalgebra's SVD iterates until it converges: on a non-finite matrix, forever.
    if !m.iter().all(|v| v.is_finite()) {
        return Real::INFINITY;
    }
    let sv = m.singular_values();
    let k = sv.max() / sv.min();
    if k.is_nan() {
        Real::INFINITY
    } else {
        k
    }
}

/// The singularity verdict: some |c_i| < [`SINGULAR_COS`] (Type I), or the condition number of
/// G scaled by [`platform_length`] above [`KAPPA_SINGULAR`] (Type II, NaN included). Unit-free:
/// the same design and pose in metres get the same verdict.
pub fn is_singular(sol: &IkSolution, g: &Mat6) -> bool {
    if sol.c.iter().any(|c| !(c.abs() >= SINGULAR_COS)) {
        return true;
    }
    !(scaled_condition_number(sol, g) <= KAPPA_SINGULAR)
}

/// The singularity verdict's measure: the condition number of G (of the solved pose `sol`)
/// with its moment columns divided by [`platform_length`], by SVD.
pub fn scaled_condition_number(sol: &IkSolution, g: &Mat6) -> Real {
    condition_number(&scaled_plucker_matrix(g, platform_length(sol)))
}

/// [`is_singular`] for callers that have det G at hand (the determinant EAF path). The verdict
/// does not need it (it is the SVD condition number); the argument stays so those callers need
/// not change.
pub fn is_singular_with(sol: &IkSolution, g: &Mat6, _det: Real) -> bool {
    is_singular(sol, g)
}

/// What the cheap bounds on the condition number of the scaled G say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundVerdict {
    /// kappa <= KAPPA_SINGULAR / BOUND_MARGIN for certain.
    Regular,
    /// kappa > KAPPA_SINGULAR * BOUND_MARGIN for certain.
    Singular,
    /// Neither: an SVD must decide.
    Undecided,
}

/// The divisor of the upper bound on the condition number of a 6x6 matrix from its squared
/// Frobenius norm F^2 and its determinant: `kappa <= F^6 / (108 |det|)`.
///
/// With the singular values sigma_1 >= ... >= sigma_6 and |det| = sigma_1 ... sigma_6,
/// kappa = sigma_1 / sigma_6 = sigma_1^2 sigma_2 sigma_3 sigma_4 sigma_5 / |det|. With
/// x_k = sigma_k^2, the numerator x_1 (x_2 x_3 x_4 x_5)^(1/2) under x_1 + ... + x_5 <= F^2 is
/// largest (weighted AM-GM, weights 1, 1/2, 1/2, 1/2, 1/2) at x_1 = F^2 / 3 and
/// x_2 = ... = x_5 = F^2 / 6, where it is F^6 / (3 * 36). The bound is attained there (with
/// sigma_6 -> 0), so no larger divisor holds for every matrix. (Until 2026-12-15 the engines
/// took 5^(5/2) = 55.9, from sigma_1 <= F and sigma_1 ... sigma_5 <= (F^2 / 5)^(5/2) apart:
/// a bound about twice as loose, which left 1.7 times as many poses to the second tier.)
pub const KAPPA_UPPER_DIVISOR: Real = 108.0;

/// Bounds on kappa of a 6x6 matrix from its squared Frobenius norm `frob2` = F^2 and
/// `inv_abs_det` = 1/|det|:
/// `F / (sqrt(6) |det|^(1/6)) <= kappa <= F^6 / (108 |det|)`.
/// Below: sigma_max >= F / sqrt 6 and sigma_min <= |det|^(1/6). Above:
/// [`KAPPA_UPPER_DIVISOR`]. Regular when the upper bound is <= KAPPA_SINGULAR / BOUND_MARGIN,
/// singular when the lower one is > KAPPA_SINGULAR * BOUND_MARGIN (compared as sixth powers:
/// no roots), undecided otherwise (NaN included). Both are branch-free comparisons, so the
/// kernel's lanes vectorise.
#[inline(always)]
pub fn bound_flags(frob2: Real, inv_abs_det: Real) -> (bool, bool) {
    let f6_over_det = frob2 * frob2 * frob2 * inv_abs_det;
    let regular = f6_over_det <= KAPPA_UPPER_DIVISOR * (KAPPA_SINGULAR / BOUND_MARGIN);
    let lower = KAPPA_SINGULAR * BOUND_MARGIN;
    // kappa^6 >= F^6 / (216 |det|) > lower^6
    let singular = f6_over_det > 216.0 * lower * lower * lower * lower * lower * lower;
    (regular, singular)
}

/// [`bound_flags`] as a [`BoundVerdict`].
pub fn bound_verdict(frob2: Real, inv_abs_det: Real) -> BoundVerdict {
    match bound_flags(frob2, inv_abs_det) {
        (true, _) => BoundVerdict::Regular,
        (false, true) => BoundVerdict::Singular,
        (false, false) => BoundVerdict::Undecided,
    }
}

/// The former test (|det G| against [`SINGULAR_RATIO`] times the product of the row norms),
/// for comparisons and for the GPU shader's port. Depends on the length unit.
pub fn legacy_hadamard_singular(sol: &IkSolution, g: &Mat6, det: Real) -> bool {
    if sol.c.iter().any(|c| c.abs() < SINGULAR_COS) {
        return true;
    }
    let rows: Real = (0..CHAINS).map(|i| g.row(i).norm()).product();
    !(det.abs() > SINGULAR_RATIO * rows)
}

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

/// The factors (J, K) of E = J K, or `None` at a singular configuration.
pub fn error_factors(
    sol: &IkSolution,
    position: &Vec3,
    rotation: &Mat3,
) -> Option<(Mat6, Mat6x48)> {
    let g = plucker_matrix(sol, position);
    if is_singular(sol, &g) {
        return None;
    }
    let j = inverse_jacobian(sol, position).try_inverse()?;
    Some((j, source_matrix(sol, rotation)))
}

/// The error matrix E = J K, or `None` at a singular configuration.
pub fn error_matrix(sol: &IkSolution, position: &Vec3, rotation: &Mat3) -> Option<Mat6x48> {
    error_factors(sol, position, rotation).map(|(j, k)| j * k)
}
