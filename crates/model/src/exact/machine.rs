//! The perturbed machine (docs/model.md, "Exact Monte Carlo"): one trial's 48 errors
//! applied to the HexaSlide itself, and its forward kinematics by Newton from the commanded pose.
//!
//! Errors (um, the column order of E, [`crate::error_model::columns`]) move the machine so:
//! A_i,0 by the dOA_0 + dA block (base frame, a position offset of the rail; a_i unchanged),
//! l_i to l + dl_i, B'_i by dCB'_i (platform frame), and slider i sits at lambda_i + dLambda_i,
//! lambda_i the nominal inverse kinematics of the commanded pose (p, R).
//!
//! # Difference formulation
//! The unknown is the small offset of the true pose from the commanded one, x = (u, w): the
//! true pose is (p + u, `exp([w]x) R`), so w is the rotation vector of R_true R^T and x is dX_exact
//! (mm, rad). With the nominal b_i = R B'_i, n_i (unit link), l, the nominal loop vector is
//! v_i^0 = p + b_i - A_i,0 - lambda_i a_i = l n_i, and the perturbed one is l n_i + D_i with
//!
//! ```text
//! D_i(x) = u + (exp([w]x) - I)(b_i + db_i) + db_i - dA_i - dLambda_i a_i,   db_i = R dCB'_i.
//! ```
//!
//! The loop |v_i| = l + dl_i, halved and divided by l, is the residual (mm)
//!
//! ```text
//! g_i(x) = n_i.D_i + |D_i|^2 / (2 l) - dl_i - dl_i^2 / (2 l) = 0,
//! ```
//!
//! built only from small quantities and f64-precomputed nominal ones (so f32 resolves
//! micrometres on metre-scale geometry, the GPU kernel's form). Its linear part is
//! G x - r, G the Plucker matrix (rows [n_i^T, (b_i x n_i)^T], J^-1 = diag(1/c) G) and
//! r_i = c_i dLambda_i + dl_i - n_i.db_i + n_i.dA_i, so G^-1 r = J K d_eps = E d_eps: the
//! first-order model is the first step of the chord method x <- x - G^-1 g(x) from 0.
//!
//! Jacobian (analytic): with m_i = n_i + D_i / l and `q_i = exp([w]x)(b_i + db_i)`, row i is
//! [m_i^T, (q_i x m_i)^T J_l(w)], J_l the left Jacobian of SO(3)
//! (`d exp([w]x) v / dw = -[exp([w]x) v]x J_l(w)`); at x = 0 without errors it is G.

use crate::geometry::Geometry;
use crate::kinematics::{inverse, Frame, Pose};
use crate::math::{Mat3, Mat6, Real, Vec3, Vec6, CHAINS, ERROR_SOURCES};

/// Newton stops when the position step is below this (mm) and the rotation step times the
/// platform length L is below it too (the matching angular tolerance: a rotation by w moves the
/// platform joints by about |w| L).
pub const STEP_TOLERANCE_MM: Real = 1e-9;
/// Newton iterations after which a forward kinematics counts as not converged.
pub const MAX_NEWTON_ITERATIONS: u32 = 50;
/// Micrometres (error units) to millimetres (geometry units).
pub const UM_TO_MM: Real = 1e-3;

/// One trial's errors applied to the machine, in millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Slider offsets dLambda_i.
    pub d_lambda: [Real; CHAINS],
    /// Link length errors dl_i.
    pub d_link: [Real; CHAINS],
    /// Platform joint offsets dCB'_i (platform frame).
    pub d_platform: [Vec3; CHAINS],
    /// Rail start offsets dOA_i,0 + dA_i (base frame).
    pub d_base: [Vec3; CHAINS],
}

impl Perturbation {
    /// From the 48 errors of a trial (um, the column order of E).
    pub fn from_errors(eps: &[Real; ERROR_SOURCES]) -> Perturbation {
        use crate::error_model::columns::{ACTUATOR, BASE_JOINT, LINK, PLATFORM_JOINT};
        let f = UM_TO_MM;
        let v = |c: usize| Vec3::new(eps[c], eps[c + 1], eps[c + 2]) * f;
        Perturbation {
            d_lambda: std::array::from_fn(|i| eps[ACTUATOR + i] * f),
            d_link: std::array::from_fn(|i| eps[LINK + i] * f),
            d_platform: std::array::from_fn(|i| v(PLATFORM_JOINT + 3 * i)),
            d_base: std::array::from_fn(|i| v(BASE_JOINT + 3 * i)),
        }
    }

    /// No error at all.
    pub fn zero() -> Perturbation {
        Perturbation::from_errors(&[0.0; ERROR_SOURCES])
    }
}

/// Why a commanded pose has no nominal solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NominalError {
    /// A link cannot reach its rail.
    Unreachable,
    /// The Plucker matrix G cannot be inverted.
    Singular,
}

/// The nominal quantities of a commanded pose, computed once in f64 and shared by every trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalPose {
    /// Commanded pose.
    pub position: Vec3,
    pub rotation: Mat3,
    /// Nominal slider positions lambda_i.
    pub lambda: [Real; CHAINS],
    /// Unit link vectors n_i.
    pub n: [Vec3; CHAINS],
    /// R B'_i.
    pub b: [Vec3; CHAINS],
    /// Rail directions a_i.
    pub a: [Vec3; CHAINS],
    /// c_i = a_i . n_i.
    pub c: [Real; CHAINS],
    /// Nominal link lengths.
    pub l: [Real; CHAINS],
    /// Plucker matrix G (rows [n_i^T, (b_i x n_i)^T]) and its inverse.
    pub g: Mat6,
    pub g_inv: Mat6,
    /// RMS distance of the platform joints from their centroid (the angular tolerance's length).
    pub platform_length: Real,
}

impl NominalPose {
    /// The nominal quantities of `pose` on the nominal geometry `geom`.
    pub fn new(geom: &Geometry, pose: &Pose) -> Result<NominalPose, NominalError> {
        let sol = inverse(geom, pose).map_err(|_| NominalError::Unreachable)?;
        let rotation = pose.rotation();
        let b: [Vec3; CHAINS] = std::array::from_fn(|i| rotation * geom.bp[i]);
        let mut g = Mat6::zeros();
        for i in 0..CHAINS {
            let m = b[i].cross(&sol.n[i]);
            for k in 0..3 {
                g[(i, k)] = sol.n[i][k];
                g[(i, 3 + k)] = m[k];
            }
        }
        let g_inv = g.try_inverse().ok_or(NominalError::Singular)?;
        if !g_inv.iter().all(|x| x.is_finite()) {
            return Err(NominalError::Singular);
        }
        Ok(NominalPose {
            position: pose.position,
            rotation,
            lambda: sol.lambda,
            n: sol.n,
            b,
            a: geom.a,
            c: sol.c,
            l: geom.l,
            g,
            g_inv,
            platform_length: crate::error_model::platform_length(&sol),
        })
    }

    /// Whether a Newton step (mm, rad) is below the convergence tolerance.
    pub fn step_converged(&self, step: &[Real; 6]) -> bool {
        let pos = step[0].abs().max(step[1].abs()).max(step[2].abs());
        let rot = step[3].abs().max(step[4].abs()).max(step[5].abs());
        pos < STEP_TOLERANCE_MM && rot * self.platform_length < STEP_TOLERANCE_MM
    }

    /// The platform joint offsets in the base frame, db_i = R dCB'_i.
    pub fn rotated_platform_errors(&self, e: &Perturbation) -> [Vec3; CHAINS] {
        std::array::from_fn(|i| self.rotation * e.d_platform[i])
    }

    /// r of the linear part G x - r of the residuals: r_i = c_i dLambda_i + dl_i - n_i.db_i
    /// + n_i.dA_i.
    pub fn linear_rhs(&self, e: &Perturbation) -> [Real; CHAINS] {
        let db = self.rotated_platform_errors(e);
        std::array::from_fn(|i| {
            self.c[i] * e.d_lambda[i] + e.d_link[i] - self.n[i].dot(&db[i])
                + self.n[i].dot(&e.d_base[i])
        })
    }

    /// The first-order pose offset G^-1 r = E d_eps (mm, rad).
    pub fn linear_offset(&self, e: &Perturbation) -> [Real; 6] {
        let r = Vec6::from(self.linear_rhs(e));
        let x = self.g_inv * r;
        std::array::from_fn(|k| x[k])
    }

    /// D_i(x) of the module docs for every chain, with q_i = exp([w]x)(b_i + db_i).
    fn offsets(&self, e: &Perturbation, x: &[Real; 6]) -> ([Vec3; CHAINS], [Vec3; CHAINS]) {
        let u = Vec3::new(x[0], x[1], x[2]);
        let w = Vec3::new(x[3], x[4], x[5]);
        let (s1, s2) = exp_coefficients(w.norm_squared());
        let db = self.rotated_platform_errors(e);
        let mut d = [Vec3::zeros(); CHAINS];
        let mut q = [Vec3::zeros(); CHAINS];
        for i in 0..CHAINS {
            let v = self.b[i] + db[i];
            let wv = w.cross(&v);
            let rot = s1 * wv + s2 * w.cross(&wv); // (exp([w]x) - I) v
            d[i] = u + rot + db[i] - e.d_base[i] - e.d_lambda[i] * self.a[i];
            q[i] = v + rot;
        }
        (d, q)
    }

    /// The loop residuals g_i(x) (mm) of the perturbed machine at pose offset x (mm, rad).
    pub fn residuals(&self, e: &Perturbation, x: &[Real; 6]) -> [Real; CHAINS] {
        let (d, _) = self.offsets(e, x);
        std::array::from_fn(|i| {
            let l = self.l[i];
            let dl = e.d_link[i];
            self.n[i].dot(&d[i]) + d[i].norm_squared() / (2.0 * l) - dl - dl * dl / (2.0 * l)
        })
    }

    /// The analytic Jacobian dg/dx (6x6) at x.
    pub fn jacobian(&self, e: &Perturbation, x: &[Real; 6]) -> Mat6 {
        let (d, q) = self.offsets(e, x);
        let w = Vec3::new(x[3], x[4], x[5]);
        let jl = left_jacobian(&w);
        let mut j = Mat6::zeros();
        for i in 0..CHAINS {
            let m = self.n[i] + d[i] / self.l[i];
            let rot = jl.transpose() * q[i].cross(&m);
            for k in 0..3 {
                j[(i, k)] = m[k];
                j[(i, 3 + k)] = rot[k];
            }
        }
        j
    }

    /// The forward kinematics of the perturbed machine: Newton with the analytic Jacobian from
    /// the commanded pose (x = 0) until the step is below the tolerance.
    pub fn solve(&self, e: &Perturbation) -> Solution {
        let mut x = [0.0; 6];
        for it in 1..=MAX_NEWTON_ITERATIONS {
            let g = Vec6::from(self.residuals(e, &x));
            let Some(step) = self.jacobian(e, &x).lu().solve(&(-g)) else {
                break;
            };
            let step: [Real; 6] = std::array::from_fn(|k| step[k]);
            for k in 0..6 {
                x[k] += step[k];
            }
            if !x.iter().all(|v| v.is_finite()) {
                break;
            }
            if self.step_converged(&step) {
                return Solution {
                    offset: x,
                    iterations: it,
                    converged: true,
                };
            }
        }
        Solution {
            offset: x,
            iterations: MAX_NEWTON_ITERATIONS,
            converged: false,
        }
    }

    /// The true frame of a pose offset x.
    pub fn frame(&self, x: &[Real; 6]) -> Frame {
        let w = Vec3::new(x[3], x[4], x[5]);
        Frame {
            position: self.position + Vec3::new(x[0], x[1], x[2]),
            rotation: crate::math::Rotation3::new(w).matrix() * self.rotation,
        }
    }
}

/// The outcome of one forward kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// dX_exact = (u mm, w rad): the true pose minus the commanded one.
    pub offset: [Real; 6],
    /// Newton iterations (linear solves) used.
    pub iterations: u32,
    /// Whether the step fell below the tolerance.
    pub converged: bool,
}

/// (sin t / t, (1 - cos t) / t^2) of t = sqrt(t2), by their series where t is small (the
/// closed forms cancel there): `exp([w]x) = I + s1 [w]x + s2 [w]x^2`.
#[inline]
pub fn exp_coefficients(t2: Real) -> (Real, Real) {
    if t2 < 1e-6 {
        (
            1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)),
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)),
        )
    } else {
        let t = t2.sqrt();
        let h = (0.5 * t).sin();
        (t.sin() / t, 2.0 * h * h / t2)
    }
}

/// The left Jacobian of SO(3): `J_l(w) = I + (1 - cos t)/t^2 [w]x + (t - sin t)/t^3 [w]x^2`.
pub fn left_jacobian(w: &Vec3) -> Mat3 {
    let t2 = w.norm_squared();
    let (s1, s2) = exp_coefficients(t2);
    // (t - sin t) / t^3 = (1 - s1) / t^2, by its series where t is small.
    let s3 = if t2 < 1e-6 {
        (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)) / 6.0
    } else {
        (1.0 - s1) / t2
    };
    let k = w.cross_matrix();
    Mat3::identity() + s2 * k + s3 * k * k
}

/// The perturbed machine in absolute form: its geometry (A_i,0 + dA_i, B'_i + dCB'_i,
/// l + dl_i) and slider positions lambda_i + dLambda_i. For tests and for
/// [`crate::kinematics::forward`], which solves the same machine in absolute coordinates.
pub fn perturbed_geometry(
    geom: &Geometry,
    nominal: &NominalPose,
    e: &Perturbation,
) -> (Geometry, [Real; CHAINS]) {
    let mut g = *geom;
    for i in 0..CHAINS {
        g.a0[i] += e.d_base[i];
        g.bp[i] += e.d_platform[i];
        g.l[i] += e.d_link[i];
    }
    (
        g,
        std::array::from_fn(|i| nominal.lambda[i] + e.d_lambda[i]),
    )
}

/// |B_i - A_i| - l_i of every chain of a machine (absolute form) at a frame (mm): zero where
/// the frame solves the machine's loop equations.
pub fn loop_residuals(g: &Geometry, lambda: &[Real; CHAINS], f: &Frame) -> [Real; CHAINS] {
    std::array::from_fn(|i| {
        let b = f.position + f.rotation * g.bp[i];
        let a = g.a0[i] + lambda[i] * g.a[i];
        (b - a).norm() - g.l[i]
    })
}
