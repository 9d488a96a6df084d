//! The D bound of the continuous optimal design (docs/model.md, Calibration; Kiefer-Wolfowitz): no plan of N
//! poses from the candidates has log det(Phi^T Phi) (on the identifiable subspace, dimension m)
//! above m ln N + log det M*, M* the information of the best design measure w on the
//! candidates (weights summing to 1). For any w, with d_k(w) = trace(M(w)^-1 M_k) and
//! d_max its largest value over all candidates, concavity of log det and the arithmetic-
//! geometric mean inequality give log det M* <= log det M(w) + m ln(d_max / m); at the optimum
//! d_max = m (the equivalence theorem), so the bound tightens as w converges.
//!
//! w comes from the multiplicative algorithm (w_k <- w_k d_k / m, Silvey, Titterington and
//! Torsney) on a support: every candidate for small sets, else the plan and the candidates of
//! largest variance under it, enlarged by those with d_k > m while any remain (column
//! generation). d_max is always taken over every candidate, so the bound holds whatever the
//! support.

use super::planning::Reduced;
use crate::math::{Real, POSE_COMPONENTS};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

const R: usize = POSE_COMPONENTS;
/// Every candidate is in the support up to this many.
const FULL_SUPPORT: usize = 2048;
/// Candidates added to the support per round.
const SUPPORT_STEP: usize = 512;
/// Multiplicative iterations per round, at most.
const ITERATIONS: usize = 400;
/// Rounds of support enlargement, at most.
const ROUNDS: usize = 4;
/// Stop when d_max <= m (1 + this).
const EQUIVALENCE_GAP: Real = 1e-3;
/// Iterations between prunings of the support.
const PRUNE_EVERY: usize = 25;
/// Weights below this times the largest leave the support.
const PRUNE_WEIGHT: Real = 1e-6;

/// The D bound of N-pose plans.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DBound {
    /// m ln N + log det M(w) + m ln(d_max / m): no N-pose plan's log det exceeds it.
    pub log_det_bound: Real,
    /// log det M(w) of the continuous design found (weights summing to 1).
    pub log_det_continuous: Real,
    /// d_max / m (1 at the continuous optimum).
    pub equivalence_ratio: Real,
    /// Candidates with weight above 1e-6 of the largest.
    pub support: usize,
}

/// d_k = trace(M^-1 B_k^T B_k) of every candidate.
fn variances(red: &Reduced, minv: &DMatrix<Real>) -> Vec<Real> {
    let k = red.len();
    let chunk = 2048;
    (0..k.div_ceil(chunk))
        .into_par_iter()
        .flat_map_iter(|c| {
            let first = c * chunk;
            let n = chunk.min(k - first);
            let cols = red.cols.columns(R * first, R * n);
            let p = minv * cols;
            (0..n)
                .map(|i| {
                    (0..R)
                        .map(|r| cols.column(R * i + r).dot(&p.column(R * i + r)))
                        .sum::<Real>()
                })
                .collect::<Vec<_>>()
                .into_iter()
        })
        .collect()
}

/// The bound for plans of `n` poses, starting the support from `plan`.
pub fn d_bound(red: &Reduced, n: usize, plan: &[usize]) -> Option<DBound> {
    let m = red.m;
    let k = red.len();
    if m == 0 || k == 0 {
        return None;
    }
    let mf = m as Real;
    let mut support: Vec<usize> = if k <= FULL_SUPPORT {
        (0..k).collect()
    } else {
        let pm = red.information(plan) / plan.len().max(1) as Real
            + DMatrix::identity(m, m) * 1e-9 * red.mean_information();
        let minv = pm.try_inverse()?;
        let d = variances(red, &minv);
        let mut s = largest(&d, SUPPORT_STEP, &[]);
        s.extend_from_slice(plan);
        s.sort_unstable();
        s.dedup();
        s
    };
    let mut weights: Vec<Real> = vec![1.0 / support.len() as Real; support.len()];
    let build = |support: &[usize]| {
        // Each support candidate's information as a column of m^2 numbers.
        let mut mk = DMatrix::zeros(m * m, support.len());
        mk.as_mut_slice()
            .par_chunks_mut(m * m)
            .zip(support.par_iter())
            .for_each(|(dst, &c)| {
                let b = red.block(c);
                let info = b * b.transpose();
                dst.copy_from_slice(info.as_slice());
            });
        mk
    };
    for round in 0..ROUNDS {
        let mut mk = build(&support);
        for it in 0..ITERATIONS {
            let w = DVector::from_column_slice(&weights);
            let mw = DMatrix::from_column_slice(m, m, (&mk * &w).as_slice());
            let minv = mw.cholesky().map(|c| c.inverse())?;
            let d = mk.transpose() * DVector::from_column_slice(minv.as_slice());
            let dmax = d.iter().copied().fold(0.0, Real::max);
            for (wk, dk) in weights.iter_mut().zip(d.iter()) {
                *wk *= dk / mf;
            }
            let total: Real = weights.iter().sum();
            weights.iter_mut().for_each(|w| *w /= total);
            if dmax <= mf * (1.0 + EQUIVALENCE_GAP) {
                break;
            }
            // Candidates whose weight has all but vanished leave the support (the final
            // d_max over every candidate brings back any that the optimum needs).
            if it % PRUNE_EVERY == PRUNE_EVERY - 1 {
                let wmax = weights.iter().copied().fold(0.0, Real::max);
                let keep: Vec<usize> = (0..support.len())
                    .filter(|&i| weights[i] > PRUNE_WEIGHT * wmax)
                    .collect();
                if keep.len() < support.len() {
                    support = keep.iter().map(|&i| support[i]).collect();
                    weights = keep.iter().map(|&i| weights[i]).collect();
                    let total: Real = weights.iter().sum();
                    weights.iter_mut().for_each(|w| *w /= total);
                    mk = build(&support);
                }
            }
        }
        let w = DVector::from_column_slice(&weights);
        let mw = DMatrix::from_column_slice(m, m, (&mk * &w).as_slice());
        let chol = mw.cholesky()?;
        let log_det: Real = chol.l_dirty().diagonal().iter().map(|x| 2.0 * x.ln()).sum();
        let d = variances(red, &chol.inverse());
        let dmax = d.iter().copied().fold(0.0, Real::max);
        let outside: Vec<usize> = (0..k)
            .filter(|c| d[*c] > mf * (1.0 + EQUIVALENCE_GAP) && support.binary_search(c).is_err())
            .collect();
        let wmax = weights.iter().copied().fold(0.0, Real::max);
        let result = DBound {
            log_det_bound: mf * (n as Real).ln() + log_det + mf * (dmax / mf).ln(),
            log_det_continuous: log_det,
            equivalence_ratio: dmax / mf,
            support: weights.iter().filter(|&&x| x > 1e-6 * wmax).count(),
        };
        if outside.is_empty() {
            return Some(result);
        }
        let add = largest(&d, SUPPORT_STEP, &support);
        // Keep the weights of the old support, give the new candidates a small share.
        let mut merged: Vec<(usize, Real)> = support.iter().copied().zip(weights).collect();
        let share = 1.0 / (support.len() + add.len()) as Real;
        merged.extend(add.into_iter().map(|c| (c, share)));
        merged.sort_by_key(|x| x.0);
        merged.dedup_by_key(|x| x.0);
        let total: Real = merged.iter().map(|x| x.1).sum();
        support = merged.iter().map(|x| x.0).collect();
        weights = merged.iter().map(|x| x.1 / total).collect();
        if round + 1 == ROUNDS {
            return Some(result);
        }
    }
    None
}

/// The `count` candidates of largest value not in `exclude` (sorted).
fn largest(d: &[Real], count: usize, exclude: &[usize]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..d.len())
        .filter(|c| exclude.binary_search(c).is_err())
        .collect();
    idx.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
    idx.truncate(count);
    idx.sort_unstable();
    idx
}
