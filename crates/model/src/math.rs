//! Scalar and linear-algebra types used throughout the crate (a small facade, as parry's `math`).
//!
//! The reference path works in `f64` with nalgebra; the throughput paths use plain arrays.

pub use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, Vector3, Vector6};

/// The scalar type of the reference path.
pub type Real = f64;
/// A 3-vector (mm or unit direction).
pub type Vec3 = Vector3<Real>;
/// A 3x3 matrix.
pub type Mat3 = Matrix3<Real>;
/// A 6x6 matrix (the inverse Jacobian J^-1, E E^T).
pub type Mat6 = Matrix6<Real>;
/// The 6x48 error matrix E.
pub type Mat6x48 = SMatrix<Real, 6, 48>;
/// A pose error or twist (dx, dy, dz, dtheta_x, dtheta_y, dtheta_z).
pub type Vec6 = Vector6<Real>;

/// Number of kinematic chains of a HexaSlide.
pub const CHAINS: usize = 6;
/// Number of error sources in the error model (columns of E; their blocks are
/// [`crate::error_model::columns`]).
pub const ERROR_SOURCES: usize = 48;
/// Components of a pose error (dx, dy, dz, dtheta_x, dtheta_y, dtheta_z): the rows of E.
pub const POSE_COMPONENTS: usize = 6;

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

/// A 3-vector as a plain array: the throughput paths' (and the collision rules') vector.
pub type V3 = [Real; 3];

/// a - b.
#[inline(always)]
pub fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a . b.
#[inline(always)]
pub fn dot(a: &V3, b: &V3) -> Real {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a x b.
#[inline(always)]
pub fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// p + s d.
#[inline(always)]
pub fn at(p: &V3, d: &V3, s: Real) -> V3 {
    [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]]
}

/// Rotation about x by `a` radians.
pub fn rot_x(a: Real) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a` radians.
pub fn rot_y(a: Real) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a` radians.
pub fn rot_z(a: Real) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The paper's orientation convention: R = Rx(theta) Ry(psi) Rz(phi).
pub fn rotation_xyz(theta: Real, psi: Real, phi: Real) -> Mat3 {
    rot_x(theta) * rot_y(psi) * rot_z(phi)
}

/// The rotation vector w (axis times angle, |w| < pi) of a rotation matrix: `exp([w]x) = R`.
/// Robust near the identity, where it tends to vee((R - R^T) / 2).
pub fn rotation_log(r: &Mat3) -> Vec3 {
    let v = 0.5
        * Vec3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let s = v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let angle = s.atan2(c);
    if s < 1e-300 {
        v
    } else {
        v * (angle / s)
    }
}
