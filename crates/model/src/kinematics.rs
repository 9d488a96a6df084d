//! Poses, inverse kinematics (the assembly mode of docs/model.md) and forward kinematics (Newton).

use crate::error::ForwardError;
use crate::geometry::Geometry;
use crate::math::{rotation_xyz, Mat3, Mat6, Real, Vec3, Vec6, CHAINS};

/// A platform pose: position of OC (mm) and orientation angles (rad), R = Rx(theta) Ry(psi) Rz(phi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub position: Vec3,
    /// (theta, psi, phi) in radians.
    pub angles: Vec3,
}

impl Pose {
    /// A pose from millimetres and radians.
    pub fn new(x: Real, y: Real, z: Real, theta: Real, psi: Real, phi: Real) -> Pose {
        Pose {
            position: Vec3::new(x, y, z),
            angles: Vec3::new(theta, psi, phi),
        }
    }

    /// A pose from millimetres and degrees (the units of pose tables).
    pub fn from_degrees(x: Real, y: Real, z: Real, theta: Real, psi: Real, phi: Real) -> Pose {
        Pose::new(
            x,
            y,
            z,
            theta.to_radians(),
            psi.to_radians(),
            phi.to_radians(),
        )
    }

    /// The rotation matrix R.
    pub fn rotation(&self) -> Mat3 {
        rotation_xyz(self.angles.x, self.angles.y, self.angles.z)
    }
}

/// A pose given by its rotation matrix (what forward kinematics returns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub position: Vec3,
    pub rotation: Mat3,
}

impl From<&Pose> for Frame {
    fn from(p: &Pose) -> Frame {
        Frame {
            position: p.position,
            rotation: p.rotation(),
        }
    }
}

/// The solved chains at a reachable pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Slider positions lambda_i.
    pub lambda: [Real; CHAINS],
    /// Unit link vectors n_i (slider to platform).
    pub n: [Vec3; CHAINS],
    /// Platform joints B_i in the base frame.
    pub b: [Vec3; CHAINS],
    /// c_i = a_i . n_i.
    pub c: [Real; CHAINS],
    /// Whether 0 <= lambda_i <= lambda_max for every chain.
    pub in_stroke: bool,
}

/// Why a pose has no inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unreachable {
    /// The first chain whose loop equation has no real root.
    pub chain: usize,
}

/// Inverse kinematics at a frame: the smaller root of the loop equation for every chain.
pub fn inverse_frame(g: &Geometry, f: &Frame) -> Result<IkSolution, Unreachable> {
    let mut sol = IkSolution {
        lambda: [0.0; CHAINS],
        n: [Vec3::zeros(); CHAINS],
        b: [Vec3::zeros(); CHAINS],
        c: [0.0; CHAINS],
        in_stroke: true,
    };
    for i in 0..CHAINS {
        let b = f.position + f.rotation * g.bp[i];
        let d = b - g.a0[i];
        let ad = g.a[i].dot(&d);
        let disc = ad * ad - d.norm_squared() + g.l[i] * g.l[i];
        if !(disc >= 0.0) {
            return Err(Unreachable { chain: i });
        }
        let lambda = ad - disc.sqrt();
        let n = (b - g.a0[i] - lambda * g.a[i]) / g.l[i];
        sol.lambda[i] = lambda;
        sol.n[i] = n;
        sol.b[i] = b;
        sol.c[i] = g.a[i].dot(&n);
        if !(0.0..=g.lambda_max).contains(&lambda) {
            sol.in_stroke = false;
        }
    }
    Ok(sol)
}

/// Inverse kinematics at a pose.
pub fn inverse(g: &Geometry, p: &Pose) -> Result<IkSolution, Unreachable> {
    inverse_frame(g, &Frame::from(p))
}

/// Options of the forward kinematics.
#[derive(Debug, Clone, Copy)]
pub struct ForwardOptions {
    pub max_iterations: usize,
    /// Converged when the Newton step is below this (mm and rad).
    pub step_tolerance: Real,
    /// ... and every loop residual (|B_i - A_i|^2 - l_i^2)/2 is below this (mm^2).
    pub residual_tolerance: Real,
}

impl Default for ForwardOptions {
    fn default() -> Self {
        ForwardOptions {
            max_iterations: 50,
            step_tolerance: 1e-12,
            residual_tolerance: 1e-6,
        }
    }
}

/// Forward kinematics: the frame at which the sliders sit at `lambda`, by Newton's method on
/// the six loop equations |B_i - A_i|^2 = l_i^2 from `guess`. Orientation updates are applied as
/// `R <- exp([w]x) R`, so the solution is a proper rotation.
pub fn forward(
    g: &Geometry,
    lambda: &[Real; CHAINS],
    guess: &Frame,
    opts: &ForwardOptions,
) -> Result<Frame, ForwardError> {
    let mut f = *guess;
    let mut residual = Real::INFINITY;
    for iteration in 0..opts.max_iterations {
        let mut jac = Mat6::zeros();
        let mut r = Vec6::zeros();
        for i in 0..CHAINS {
            let rb = f.rotation * g.bp[i];
            let v = f.position + rb - g.a0[i] - lambda[i] * g.a[i];
            r[i] = 0.5 * (v.norm_squared() - g.l[i] * g.l[i]);
            let w = rb.cross(&v);
            jac.fixed_view_mut::<1, 3>(i, 0).copy_from(&v.transpose());
            jac.fixed_view_mut::<1, 3>(i, 3).copy_from(&w.transpose());
        }
        residual = r.amax();
        let step = jac
            .lu()
            .solve(&(-r))
            .ok_or(ForwardError::Singular { iteration })?;
        f.position += step.fixed_rows::<3>(0);
        let w = Vec3::from(step.fixed_rows::<3>(3));
        f.rotation = crate::math::Rotation3::new(w).matrix() * f.rotation;
        if residual <= opts.residual_tolerance && step.amax() <= opts.step_tolerance {
            return Ok(f);
        }
    }
    Err(ForwardError::NoConvergence {
        iterations: opts.max_iterations,
        residual,
    })
}
