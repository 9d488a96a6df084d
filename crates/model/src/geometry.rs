//! Geometry of a HexaSlide built from its design: rail start points, rail directions,
//! platform joints and link lengths, per chain (general, so perturbed geometries work too).

use crate::design::Design;
use crate::math::{Real, Vec3, CHAINS};

/// Per-chain geometry in the base frame (A_i,0, a_i) and the platform frame (B'_i).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Rail start points A_i,0.
    pub a0: [Vec3; CHAINS],
    /// Unit rail directions a_i.
    pub a: [Vec3; CHAINS],
    /// Platform joints B'_i in the platform frame.
    pub bp: [Vec3; CHAINS],
    /// Link lengths l_i.
    pub l: [Real; CHAINS],
    /// Actuator stroke.
    pub lambda_max: Real,
}

/// Pair index k and side s (-1 or +1) of chain i = 2k + j.
pub fn pair_and_side(i: usize) -> (usize, Real) {
    (i / 2, if i.is_multiple_of(2) { -1.0 } else { 1.0 })
}

/// The chain onto which the mirror y -> -y takes chain `i` of a nominal design: pair k goes to
/// pair -k mod 3 and side s to side -s (so chains 0 <-> 1, 2 <-> 5, 3 <-> 4), with A_i,0, a_i
/// and B'_i mirrored ([`crate::region::MIRROR_HALF`] rests on it).
pub fn mirror_chain(i: usize) -> usize {
    let (k, j) = (i / 2, i % 2);
    2 * ((3 - k) % 3) + (1 - j)
}

impl Geometry {
    /// The nominal geometry of docs/model.md.
    pub fn from_design(d: &Design) -> Geometry {
        let mut g = Geometry {
            a0: [Vec3::zeros(); CHAINS],
            a: [Vec3::zeros(); CHAINS],
            bp: [Vec3::zeros(); CHAINS],
            l: [d.l; CHAINS],
            lambda_max: d.lambda_max,
        };
        let radial = (d.r_a * d.r_a - d.h * d.h / 4.0).sqrt();
        let (sb, cb) = d.beta.sin_cos();
        let (sa, ca) = d.alpha.sin_cos();
        // The platform joints' half spread: each joint's angle theta_k + s psi / 2 by the angle
        // sum, one sin_cos for the six (a sin_cos each took 3 % of the fast engine's time).
        let (sp, cp) = (d.psi / 2.0).sin_cos();
        // Pair k's direction, shared by its two chains (one sin_cos per pair).
        let thetas = [0.0, 1.0, 2.0].map(|k: Real| (120.0 as Real).to_radians() * k);
        let dirs = thetas.map(Real::sin_cos);
        for i in 0..CHAINS {
            let (k, s) = pair_and_side(i);
            let (st, ct) = dirs[k];
            let u = Vec3::new(ct, st, 0.0);
            let t = Vec3::new(-st, ct, 0.0);
            let ez = Vec3::z();
            g.a0[i] = radial * u + s * (d.h / 2.0) * t;
            g.a[i] = cb * (-ca * u + s * sa * t) + sb * ez;
            // cos and sin of theta + s psi / 2.
            let (cphi, sphi) = (ct * cp - s * (st * sp), st * cp + s * (ct * sp));
            g.bp[i] = d.r_b * Vec3::new(cphi, sphi, 0.0);
        }
        g
    }

    /// Rail end A_i,1 = A_i,0 + lambda_max a_i.
    pub fn rail_end(&self, i: usize) -> Vec3 {
        self.a0[i] + self.lambda_max * self.a[i]
    }

    /// R_0: the horizontal distance of the rail ends from the z axis (the smallest over chains).
    pub fn r0(&self) -> Real {
        (0..CHAINS)
            .map(|i| self.rail_end(i).xy().norm())
            .fold(Real::INFINITY, Real::min)
    }

    /// Height of OC (x = y = 0, R = I) at which chain `i` sits at slider position `lambda`,
    /// platform above the slider; `None` when the link cannot reach.
    pub fn centred_height(&self, i: usize, lambda: Real) -> Option<Real> {
        let q = self.bp[i] - self.a0[i] - lambda * self.a[i];
        let r2 = self.l[i] * self.l[i] - q.xy().norm_squared();
        (r2 >= 0.0).then(|| -q.z + r2.sqrt())
    }

    /// (z_min, z_max): heights of OC (centred, level) with the sliders at 0 and lambda_max.
    /// For a symmetric design every chain gives the same heights; in general the range where
    /// all chains are within stroke is returned. `None` if a link cannot reach.
    pub fn z_limits(&self) -> Option<(Real, Real)> {
        let mut lo = Real::NEG_INFINITY;
        let mut hi = Real::INFINITY;
        for i in 0..CHAINS {
            let z0 = self.centred_height(i, 0.0)?;
            let z1 = self.centred_height(i, self.lambda_max)?;
            lo = lo.max(z0.min(z1));
            hi = hi.min(z0.max(z1));
        }
        Some((lo, hi))
    }
}
