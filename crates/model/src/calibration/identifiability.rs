//! What a set of measured poses identifies (docs/model.md, Calibration): the SVD of the scaled identification
//! Jacobian Phi, the identifiable dimension m (singular values above [`RANK_TOLERANCE`] times
//! the largest), the combinations of errors outside it named in words, and the observability
//! indices O1..O5 over the identifiable singular values.

use super::jacobian::Scaling;
use super::names::{error_name, rail_actuator_name};
use crate::error_model::columns::{ACTUATOR, BASE_JOINT};
use crate::geometry::Geometry;
use crate::math::{Real, CHAINS, ERROR_SOURCES};
use nalgebra::DMatrix;
use serde::Serialize;

/// Singular values of Phi at or below this times the largest span no identifiable direction.
pub const RANK_TOLERANCE: Real = 1e-8;

/// A combination counts as outside the identifiable subspace when its projection onto it is
/// below this (unit vectors in scaled units; the structural pairs are at ~1e-15).
const NULL_TOLERANCE: Real = 1e-6;

/// The observability indices over the m identifiable singular values s_i of Phi (docs/model.md, Calibration).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Indices {
    /// (prod s_i)^(1/m) / sqrt(N) (Borm and Menq).
    #[serde(rename = "O1")]
    pub o1: Real,
    /// s_min / s_max.
    #[serde(rename = "O2")]
    pub o2: Real,
    /// s_min.
    #[serde(rename = "O3")]
    pub o3: Real,
    /// s_min^2 / s_max (noise amplification).
    #[serde(rename = "O4")]
    pub o4: Real,
    /// 1 / sum(1 / s_i).
    #[serde(rename = "O5")]
    pub o5: Real,
}

/// The SVD of Phi and what it identifies.
#[derive(Debug, Clone)]
pub struct Identifiability {
    /// Measured poses N.
    pub poses: usize,
    /// All 48 singular values, largest first (zeros where Phi has fewer rows).
    pub singular_values: Vec<Real>,
    /// m: the singular values above [`RANK_TOLERANCE`] times the largest.
    pub rank: usize,
    /// The right singular vectors (48 x 48), in the order of `singular_values`: the first m
    /// columns span the identifiable subspace, the rest its complement (scaled errors).
    pub v: DMatrix<Real>,
}

impl Identifiability {
    /// The SVD of `phi` (6 N x 48 rows, scaled as [`super::jacobian`]).
    pub fn of_phi(phi: &DMatrix<Real>, poses: usize) -> Identifiability {
        // Fewer rows than columns: pad with zero rows, so the SVD returns all 48 right vectors.
        let padded;
        let a = if phi.nrows() < ERROR_SOURCES {
            padded = {
                let mut p = DMatrix::zeros(ERROR_SOURCES, ERROR_SOURCES);
                p.view_mut((0, 0), (phi.nrows(), ERROR_SOURCES))
                    .copy_from(phi);
                p
            };
            &padded
        } else {
            phi
        };
        let svd = a.clone().svd(false, true);
        let vt = svd.v_t.expect("requested V^T");
        let mut order: Vec<usize> = (0..ERROR_SOURCES).collect();
        order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
        let singular_values: Vec<Real> = order.iter().map(|&i| svd.singular_values[i]).collect();
        let v = DMatrix::from_fn(ERROR_SOURCES, ERROR_SOURCES, |r, c| vt[(order[c], r)]);
        let smax = singular_values[0];
        let rank = singular_values
            .iter()
            .take_while(|&&s| smax > 0.0 && s > RANK_TOLERANCE * smax)
            .count();
        Identifiability {
            poses,
            singular_values,
            rank,
            v,
        }
    }

    /// The identifiable singular values (largest first).
    pub fn identifiable_values(&self) -> &[Real] {
        &self.singular_values[..self.rank]
    }

    /// The observability indices (docs/model.md, Calibration); NaN where nothing is identifiable.
    pub fn indices(&self) -> Indices {
        let s = self.identifiable_values();
        let m = s.len() as Real;
        let (smax, smin) = (
            s.first().copied().unwrap_or(Real::NAN),
            s.last().copied().unwrap_or(Real::NAN),
        );
        let log_mean = s.iter().map(|x| x.ln()).sum::<Real>() / m;
        Indices {
            o1: log_mean.exp() / (self.poses as Real).sqrt(),
            o2: smin / smax,
            o3: smin,
            o4: smin * smin / smax,
            o5: 1.0 / s.iter().map(|x| 1.0 / x).sum::<Real>(),
        }
    }

    /// (Phi^T Phi)^+ (48 x 48, scaled units): the covariance of the identified errors from
    /// unit measurement noise.
    pub fn gram_pseudo_inverse(&self) -> DMatrix<Real> {
        let vm = self.v.columns(0, self.rank);
        let mut scaled = vm.clone_owned();
        for (c, s) in self.identifiable_values().iter().enumerate() {
            scaled.column_mut(c).scale_mut(1.0 / (s * s));
        }
        scaled * vm.transpose()
    }

    /// The projector onto the unidentifiable subspace, P_null = I - V_m V_m^T.
    pub fn null_projector(&self) -> DMatrix<Real> {
        let vn = self.v.columns(self.rank, ERROR_SOURCES - self.rank);
        vn * vn.transpose()
    }

    /// Phi^+ = (Phi^T Phi)^+ Phi^T (48 x 6 N): the minimum-norm least-squares identification.
    pub fn pseudo_inverse(&self, phi: &DMatrix<Real>) -> DMatrix<Real> {
        self.gram_pseudo_inverse() * phi.transpose()
    }

    /// The combinations of errors outside the identifiable subspace, in words: first the
    /// structural ones of the model (an error with budget 0; rail i's start along its rail with
    /// actuator i's offset), then any others by their three largest weights (scaled units).
    pub fn unidentifiable(&self, g: &Geometry, s: &Scaling) -> Vec<String> {
        let k = ERROR_SOURCES - self.rank;
        if k == 0 {
            return Vec::new();
        }
        let vm = self.v.columns(0, self.rank);
        let in_null = |u: &DMatrix<Real>| (vm.transpose() * u).norm() < NULL_TOLERANCE;
        let mut named: Vec<(String, DMatrix<Real>)> = Vec::new();
        for (j, t) in s.t.iter().enumerate() {
            if *t == 0.0 {
                let mut u = DMatrix::zeros(ERROR_SOURCES, 1);
                u[j] = 1.0;
                named.push((format!("{} (budget 0: not in the model)", error_name(j)), u));
            }
        }
        for i in 0..CHAINS {
            let (ta, tb) = (s.t[ACTUATOR + i], s.t[BASE_JOINT + 3 * i]);
            if ta == 0.0 || tb == 0.0 {
                continue;
            }
            // dLambda_i = 1 um with dA_i = -a_i um changes no pose (E's columns: 1 and n / c).
            let mut u = DMatrix::zeros(ERROR_SOURCES, 1);
            u[ACTUATOR + i] = 1.0 / ta;
            for c in 0..3 {
                u[BASE_JOINT + 3 * i + c] = -g.a[i][c] / tb;
            }
            let n = u.norm();
            u /= n;
            if in_null(&u) {
                named.push((rail_actuator_name(i), u));
            }
        }
        let mut out: Vec<String> = named.iter().map(|(n, _)| n.clone()).collect();
        // The rest of the null space: its directions orthogonal to the named ones.
        let mut basis: Vec<DMatrix<Real>> = Vec::new();
        for (_, u) in &named {
            let mut w = u.clone();
            for b in &basis {
                let d = b.dot(&w);
                w -= b * d;
            }
            let n = w.norm();
            if n > 1e-9 {
                basis.push(w / n);
            }
        }
        if basis.len() < k {
            let mut rest = self.v.columns(self.rank, k).clone_owned();
            for b in &basis {
                let coef = b.transpose() * &rest;
                rest -= b * coef;
            }
            let svd = rest.svd(true, false);
            let u = svd.u.expect("requested U");
            let mut dirs: Vec<(Real, usize)> = svd
                .singular_values
                .iter()
                .enumerate()
                .map(|(c, &sv)| (sv, c))
                .filter(|(sv, _)| *sv > 0.5)
                .collect();
            dirs.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (_, c) in dirs.into_iter().take(k - basis.len()) {
                out.push(describe(&u.column(c).clone_owned()));
            }
        }
        out
    }
}

/// A direction of scaled errors by its three largest weights.
fn describe(u: &nalgebra::DVector<Real>) -> String {
    let mut w: Vec<(usize, Real)> = u.iter().copied().enumerate().collect();
    w.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let sign = if w[0].1 < 0.0 { -1.0 } else { 1.0 };
    let terms: Vec<String> = w
        .iter()
        .take(3)
        .map(|(j, x)| format!("{:+.2} {}", sign * x, error_name(*j)))
        .collect();
    format!("a combination: {}, ...", terms.join(" "))
}
