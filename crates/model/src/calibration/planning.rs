//! Pose planning (docs/model.md, Calibration): choose N of K candidate poses for the D criterion (largest
//! log det of Phi^T Phi on the identifiable subspace), A (least trace of its inverse) or
//! accuracy (least predicted largest 3 sigma of a position component over the region poses,
//! the designer's own number).
//!
//! Every criterion starts from the greedy D-optimal plan, improved by a DETMAX exchange for D
//! (add the candidate of largest gain, drop the plan pose of least loss, while that gains);
//! A and accuracy then exchange from there by their own values. The exchanges work in the
//! m-dimensional identifiable subspace of the candidates ([`Reduced`]) and keep, for every
//! candidate k, Z_k = B_k M^-1 B_k^T (B_k: its 6 x m block, M the plan's information):
//! adding or dropping a pose is a rank-6 change of M^-1 = M^-1 -/+ W W^T, so every Z_k follows
//! by Z_k -/+ (B_k W)(B_k W)^T, 6 m 6 multiplications a candidate instead of the 6 m^2 of a
//! new product, and the D gain of adding k is ln det(I + Z_k), of dropping j ln det(I - Z_j).
//! A small ridge delta I (1e-6 of a pose's mean information) keeps M invertible while the plan
//! has fewer than m / 6 poses; reported values are recomputed exactly ([`super::prediction`]).

use super::identifiability::Identifiability;
use super::jacobian::stack_blocks;
use crate::math::{Mat6x48, Real, ERROR_SOURCES, POSE_COMPONENTS};
use crate::philox::TrialStream;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

const R: usize = POSE_COMPONENTS;
/// Candidates per parallel task.
const CHUNK: usize = 2048;
/// Candidates whose stacked Phi gives the identifiable subspace of a pool.
const BASIS_SAMPLE: usize = 512;
/// Rank-6 updates between exact recomputations of M^-1 and every Z_k (rounding drift).
const REFRESH_EVERY: usize = 64;
/// Candidates the A and accuracy exchanges evaluate exactly per step, from each shortlist.
const SHORTLIST: usize = 64;
/// Region functionals of largest variance that score every candidate for the shortlist.
const WORST_FUNCTIONALS: usize = 8;
/// Additions tried per exchange step before the exchange stops.
const TRIES: usize = 4;
/// Ridge of the greedy start relative to a pose's mean information per direction: it keeps
/// the rank-6 updates well conditioned while the plan has fewer than m / 6 poses.
const RIDGE: Real = 1e-6;
/// Ridge of the exchanges (a full-rank plan): far below any eigenvalue that matters, so that
/// log det and the variances are the plan's own even where N is barely above m / 6 (with the
/// greedy ridge, directions weaker than it would all look alike).
const EXCHANGE_RIDGE: Real = 1e-12;
/// Width of [`block_products`]: the 6 columns of W, or the worst functionals.
const LANES: usize = 8;
/// Stream tag of the random sets (the Philox key is the seed plus the tag).
pub const RANDOM_SET_TAG: u64 = 0xCA1B_0000_0000_0002;

/// What a plan optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// Largest log det(Phi^T Phi) on the identifiable subspace.
    D,
    /// Least trace((Phi^T Phi)^-1) on the identifiable subspace.
    A,
    /// Least predicted 3 sigma of x, y and z, maximum over region poses.
    Accuracy,
}

impl Criterion {
    pub fn name(self) -> &'static str {
        match self {
            Criterion::D => "d",
            Criterion::A => "a",
            Criterion::Accuracy => "accuracy",
        }
    }
}

/// The candidates' blocks of Phi in an orthonormal basis Q (48 x m) of their identifiable
/// subspace: B_k = A_k Q.
#[derive(Debug, Clone)]
pub struct Reduced {
    pub m: usize,
    pub basis: DMatrix<Real>,
    /// m x 6K: column 6 k + r is row r of B_k (so a block is 6 m contiguous numbers).
    pub cols: DMatrix<Real>,
}

impl Reduced {
    /// The subspace from the SVD of up to `BASIS_SAMPLE` evenly spaced candidates' Phi.
    pub fn new(blocks: &[Mat6x48]) -> Reduced {
        let step = blocks.len().div_ceil(BASIS_SAMPLE).max(1);
        let sample: Vec<&Mat6x48> = blocks.iter().step_by(step).collect();
        let n = sample.len();
        let id = Identifiability::of_phi(&stack_blocks(sample.into_iter()), n);
        Reduced::with_basis(blocks, id.v.columns(0, id.rank).clone_owned())
    }

    /// The blocks in a given orthonormal basis (48 x m).
    pub fn with_basis(blocks: &[Mat6x48], basis: DMatrix<Real>) -> Reduced {
        let m = basis.ncols();
        let mut cols = DMatrix::zeros(m, R * blocks.len());
        if m > 0 {
            cols.as_mut_slice()
                .par_chunks_mut(R * m)
                .zip(blocks.par_iter())
                .for_each(|(dst, b)| {
                    for r in 0..R {
                        for c in 0..m {
                            let mut s = 0.0;
                            for j in 0..ERROR_SOURCES {
                                s += b[(r, j)] * basis[(j, c)];
                            }
                            dst[r * m + c] = s;
                        }
                    }
                });
        }
        Reduced { m, basis, cols }
    }

    /// Candidates K.
    pub fn len(&self) -> usize {
        self.cols.ncols() / R
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// B_k^T (m x 6).
    pub fn block(&self, k: usize) -> nalgebra::DMatrixView<'_, Real> {
        self.cols.columns(R * k, R)
    }

    /// M = sum over `chosen` of B_k^T B_k (m x m).
    pub fn information(&self, chosen: &[usize]) -> DMatrix<Real> {
        let mut m = DMatrix::zeros(self.m, self.m);
        for &k in chosen {
            let b = self.block(k);
            m.gemm(1.0, &b, &b.transpose(), 1.0);
        }
        m
    }

    /// Mean information per pose and direction: trace(sum_k B_k^T B_k) / (K m).
    pub fn mean_information(&self) -> Real {
        self.cols.norm_squared() / (self.len() as Real * self.m.max(1) as Real)
    }
}

/// A symmetric 6 x 6 matrix, row-major.
pub type Sym6 = [Real; 36];

/// The Cholesky factor (lower, row-major) of a symmetric 6 x 6 matrix, or `None` when it is
/// not positive definite.
pub fn cholesky6(a: &Sym6) -> Option<Sym6> {
    let mut l = [0.0; 36];
    for i in 0..R {
        for j in 0..=i {
            let mut s = a[i * R + j];
            for k in 0..j {
                s -= l[i * R + k] * l[j * R + k];
            }
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[i * R + i] = s.sqrt();
            } else {
                l[i * R + j] = s / l[j * R + j];
            }
        }
    }
    Some(l)
}

/// ln det of a Cholesky factor's matrix.
fn log_det6(l: &Sym6) -> Real {
    (0..R).map(|i| 2.0 * l[i * R + i].ln()).sum()
}

/// h^T (L L^T)^-1 h.
fn quad6(l: &Sym6, h: &[Real; R]) -> Real {
    let mut y = [0.0; R];
    let mut s = 0.0;
    for i in 0..R {
        let mut v = h[i];
        for k in 0..i {
            v -= l[i * R + k] * y[k];
        }
        y[i] = v / l[i * R + i];
        s += y[i] * y[i];
    }
    s
}

/// Up to [`LANES`] columns of an m x q matrix interleaved, w[c * LANES + q] (zero-padded), for
/// [`block_products`].
fn interleave(w: &DMatrix<Real>) -> Vec<Real> {
    assert!(w.ncols() <= LANES);
    let mut out = vec![0.0; w.nrows() * LANES];
    for c in 0..w.nrows() {
        for q in 0..w.ncols() {
            out[c * LANES + q] = w[(c, q)];
        }
    }
    out
}

/// y[r][q] = b_r . w_q for the 6 rows b_r of a candidate's block (6 m contiguous numbers) and
/// the interleaved columns w_q: one 8-lane multiply-add per entry of the block. The products
/// of a thin matrix with every block; a general matrix product would first copy (pack) all
/// blocks, and that copy took 40 % of a plan's time.
#[inline]
fn block_products(wi: &[Real], block: &[Real], m: usize) -> [[Real; LANES]; R] {
    let mut y = [[0.0; LANES]; R];
    for (r, yr) in y.iter_mut().enumerate() {
        let b = &block[r * m..(r + 1) * m];
        let mut acc = [0.0; LANES];
        for (x, w) in b.iter().zip(wi.chunks_exact(LANES)) {
            for q in 0..LANES {
                acc[q] += w[q] * x;
            }
        }
        *yr = acc;
    }
    y
}

/// I + sign Z.
fn shifted(z: &Sym6, sign: Real) -> Sym6 {
    std::array::from_fn(|q| (if q % 7 == 0 { 1.0 } else { 0.0 }) + sign * z[q])
}

/// The exchange's state: a plan, M^-1 (ridged) and every candidate's Z_k.
#[derive(Debug, Clone)]
struct State {
    delta: Real,
    minv: DMatrix<Real>,
    z: Vec<Sym6>,
    chosen: Vec<usize>,
    in_plan: Vec<bool>,
    log_det: Real,
    updates: usize,
}

/// The planner of one candidate set and region.
#[derive(Debug, Clone)]
pub struct Planner {
    pub reduced: Reduced,
    /// c_f (m x F): the region poses' x, y, z rows of E_p S in the basis.
    functionals: DMatrix<Real>,
    /// The part of each functional's variance outside the candidates' subspace, which no plan
    /// changes: r_f^T P S0 P r_f, P = I - Q Q^T.
    constants: Vec<Real>,
}

/// A plan: the chosen candidates (ascending) and how it was found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub criterion: Criterion,
    pub chosen: Vec<usize>,
    /// The greedy D-optimal start (ascending).
    pub greedy_d: Vec<usize>,
    /// Accepted exchanges.
    pub exchanges: usize,
}

impl Planner {
    /// A planner over the scaled candidate blocks `blocks` (Phi's, [`super::jacobian`]) for the
    /// region maps `region` (E_p S, [`super::prediction::Predictor`]) and the prior `kappa`.
    pub fn new(blocks: &[Mat6x48], region: &[Mat6x48], kappa: &[Real; ERROR_SOURCES]) -> Planner {
        let reduced = Reduced::new(blocks);
        let q = &reduced.basis;
        let f = 3 * region.len();
        let mut functionals = DMatrix::zeros(reduced.m, f);
        let mut constants = Vec::with_capacity(f);
        for (p, e) in region.iter().enumerate() {
            for j in 0..3 {
                let r = DVector::from_fn(ERROR_SOURCES, |k, _| e[(j, k)]);
                let c = q.transpose() * &r;
                let outside = &r - q * &c;
                constants.push(
                    outside
                        .iter()
                        .zip(kappa)
                        .map(|(x, k)| x * x * k)
                        .sum::<Real>(),
                );
                functionals.column_mut(3 * p + j).copy_from(&c);
            }
        }
        Planner {
            reduced,
            functionals,
            constants,
        }
    }

    /// The identifiable dimension of the candidates.
    pub fn dimension(&self) -> usize {
        self.reduced.m
    }

    fn empty_state(&self, ridge: Real) -> State {
        let k = self.reduced.len();
        let delta = ridge * self.reduced.mean_information();
        let mut s = State {
            delta,
            minv: DMatrix::zeros(0, 0),
            z: vec![[0.0; 36]; k],
            chosen: Vec::new(),
            in_plan: vec![false; k],
            log_det: 0.0,
            updates: 0,
        };
        self.refresh(&mut s);
        s
    }

    /// M^-1 and every Z_k computed afresh from the plan.
    fn refresh(&self, s: &mut State) {
        let red = &self.reduced;
        if s.chosen.is_empty() {
            // M = delta I: Z_k = B_k B_k^T / delta, without the m x m products.
            s.log_det = red.m as Real * s.delta.ln();
            s.minv = DMatrix::identity(red.m, red.m) / s.delta;
            let inv = 1.0 / s.delta;
            s.z.par_chunks_mut(CHUNK).enumerate().for_each(|(c, z)| {
                let first = c * CHUNK;
                for (i, zk) in z.iter_mut().enumerate() {
                    let b = red.block(first + i);
                    for r in 0..R {
                        for t in 0..R {
                            zk[r * R + t] = b.column(r).dot(&b.column(t)) * inv;
                        }
                    }
                }
            });
            s.updates = 0;
            return;
        }
        let info = red.information(&s.chosen);
        // A rank-deficient plan under the fine ridge can lose definiteness to rounding: raise
        // the ridge until it holds.
        let chol = loop {
            let m = &info + DMatrix::identity(red.m, red.m) * s.delta;
            match m.cholesky() {
                Some(c) => break c,
                None => s.delta *= 1e3,
            }
        };
        s.log_det = chol.l_dirty().diagonal().iter().map(|x| 2.0 * x.ln()).sum();
        s.minv = chol.inverse();
        let minv = &s.minv;
        s.z.par_chunks_mut(CHUNK).enumerate().for_each(|(c, z)| {
            let first = c * CHUNK;
            let cols = red.cols.columns(R * first, R * z.len());
            let p = minv * cols;
            for (i, zk) in z.iter_mut().enumerate() {
                for r in 0..R {
                    for t in 0..R {
                        zk[r * R + t] = cols.column(R * i + r).dot(&p.column(R * i + t));
                    }
                }
            }
        });
        s.updates = 0;
    }

    /// Add (sign 1) or drop (sign -1) candidate k: M^-1 and every Z_k by the rank-6 change.
    /// False (and nothing changed) when dropping would leave M singular.
    fn change(&self, s: &mut State, k: usize, sign: Real) -> bool {
        let red = &self.reduced;
        let Some((l, w)) = self.rank6(s, k, sign) else {
            return false;
        };
        // det(M +/- B^T B) = det M det(I +/- Z_k), T = I +/- Z_k either way.
        s.log_det += log_det6(&l);
        // M^-1 -= sign W W^T (adding lowers it).
        s.minv.gemm(-sign, &w, &w.transpose(), 1.0);
        let wi = interleave(&w);
        let m = red.m;
        let all = red.cols.as_slice();
        s.z.par_chunks_mut(CHUNK).enumerate().for_each(|(c, z)| {
            let first = c * CHUNK;
            for (i, zk) in z.iter_mut().enumerate() {
                let k = first + i;
                let y = block_products(&wi, &all[R * m * k..R * m * (k + 1)], m);
                for r in 0..R {
                    for t in r..R {
                        let d: Real = (0..R).map(|q| y[r][q] * y[t][q]).sum();
                        zk[r * R + t] -= sign * d;
                        if t != r {
                            zk[t * R + r] -= sign * d;
                        }
                    }
                }
            }
        });
        if sign > 0.0 {
            s.chosen.push(k);
            s.in_plan[k] = true;
        } else {
            s.chosen.retain(|&j| j != k);
            s.in_plan[k] = false;
        }
        s.updates += 1;
        if s.updates >= REFRESH_EVERY {
            self.refresh(s);
        }
        true
    }

    /// For adding (sign 1) or dropping (sign -1) candidate k: the Cholesky factor L of
    /// T = I +/- Z_k (from B_k afresh) and W = M^-1 B_k^T L^-T, so that the new M^-1 is
    /// M^-1 -/+ W W^T. `None` when T is not positive definite (a drop that leaves M singular).
    fn rank6(&self, s: &State, k: usize, sign: Real) -> Option<(Sym6, DMatrix<Real>)> {
        let red = &self.reduced;
        let b = red.block(k);
        let u = &s.minv * b; // m x 6
        let zk = b.transpose() * &u;
        let t: Sym6 = std::array::from_fn(|q| {
            (if q % 7 == 0 { 1.0 } else { 0.0 }) + sign * zk[(q / R, q % R)]
        });
        let l = cholesky6(&t)?;
        // W = U L^-T: row-wise forward substitution on U's rows.
        let mut w = u;
        for row in 0..red.m {
            for i in 0..R {
                let mut v = w[(row, i)];
                for q in 0..i {
                    v -= l[i * R + q] * w[(row, q)];
                }
                w[(row, i)] = v / l[i * R + i];
            }
        }
        Some((l, w))
    }

    /// The D gain ln det(I + Z_k) of every candidate (-inf for those in the plan).
    fn d_gains(&self, s: &State) -> Vec<Real> {
        s.z.par_iter()
            .zip(s.in_plan.par_iter())
            .map(|(z, &inp)| {
                if inp {
                    return Real::NEG_INFINITY;
                }
                cholesky6(&shifted(z, 1.0)).map_or(Real::NEG_INFINITY, |l| log_det6(&l))
            })
            .collect()
    }

    /// The variances of the accuracy functionals (ridged M^-1), and G = M^-1 C.
    fn variances(&self, s: &State) -> (Vec<Real>, DMatrix<Real>) {
        self.variances_of(&s.minv)
    }

    fn variances_of(&self, minv: &DMatrix<Real>) -> (Vec<Real>, DMatrix<Real>) {
        let g = minv * &self.functionals;
        let var = (0..g.ncols())
            .map(|f| self.functionals.column(f).dot(&g.column(f)) + self.constants[f])
            .collect();
        (var, g)
    }

    /// The criterion's value of the state (lower is better): -ln det, trace(M^-1), or the
    /// largest functional variance.
    fn value(&self, s: &State, c: Criterion) -> Real {
        match c {
            Criterion::D => -s.log_det,
            Criterion::A => s.minv.trace(),
            Criterion::Accuracy => self.variances(s).0.into_iter().fold(0.0, Real::max),
        }
    }

    /// The value after adding (sign 1) or dropping (sign -1) candidate k, exactly.
    #[allow(clippy::too_many_arguments)]
    fn value_after(
        &self,
        minv: &DMatrix<Real>,
        log_det: Real,
        zk: &Sym6,
        c: Criterion,
        k: usize,
        sign: Real,
        var: &VarCache,
    ) -> Real {
        let t = shifted(zk, sign);
        let Some(l) = cholesky6(&t) else {
            return Real::INFINITY;
        };
        match c {
            Criterion::D => -(log_det + log_det6(&l)),
            Criterion::A => {
                let b = self.reduced.block(k);
                let u = minv * b;
                let utu = u.transpose() * &u;
                // trace(T^-1 U^T U) = sum over columns of L^-1 (U^T U) L^-T's diagonal
                let mut tr = 0.0;
                let uu: Sym6 = std::array::from_fn(|q| utu[(q / R, q % R)]);
                let lc = nalgebra::Matrix6::from_row_slice(&l);
                let um = nalgebra::Matrix6::from_row_slice(&uu);
                if let Some(li) = lc.try_inverse() {
                    tr = (li * um * li.transpose()).trace();
                }
                minv.trace() - sign * tr
            }
            Criterion::Accuracy => {
                let (var, g) = (&var.var, &var.g);
                let b = self.reduced.block(k);
                let h = b.transpose() * g; // 6 x F
                let mut worst: Real = 0.0;
                for f in 0..h.ncols() {
                    let hf: [Real; R] = std::array::from_fn(|r| h[(r, f)]);
                    worst = worst.max(var[f] - sign * quad6(&l, &hf));
                }
                worst
            }
        }
    }

    /// The candidates worth an exact evaluation for an addition, with their value after it
    /// (ascending), at most `count`.
    fn best_adds(&self, s: &State, c: Criterion, count: usize) -> Vec<(usize, Real)> {
        let gains = self.d_gains(s);
        let mut short = top(&gains, if c == Criterion::D { count } else { SHORTLIST });
        let cache = VarCache::new(self, s, c);
        if c == Criterion::Accuracy {
            short.extend(self.worst_set_shortlist(s, &cache));
            short.sort_unstable();
            short.dedup();
        }
        let mut out: Vec<(usize, Real)> = if c == Criterion::D {
            short
                .iter()
                .map(|&k| (k, -(s.log_det + gains[k])))
                .collect()
        } else {
            short
                .par_iter()
                .map(|&k| {
                    let v = self.value_after(&s.minv, s.log_det, &s.z[k], c, k, 1.0, &cache);
                    (k, v)
                })
                .collect()
        };
        out.sort_by(|a, b| a.1.total_cmp(&b.1));
        out.truncate(count);
        out
    }

    /// The [`SHORTLIST`] candidates that lower most the largest of the
    /// [`WORST_FUNCTIONALS`] variances.
    fn worst_set_shortlist(&self, s: &State, cache: &VarCache) -> Vec<usize> {
        let mut order: Vec<usize> = (0..cache.var.len()).collect();
        order.sort_by(|&a, &b| cache.var[b].total_cmp(&cache.var[a]));
        order.truncate(WORST_FUNCTIONALS);
        let gw = DMatrix::from_fn(self.reduced.m, order.len(), |r, c| cache.g[(r, order[c])]);
        let wi = interleave(&gw);
        let red = &self.reduced;
        let m = red.m;
        let all = red.cols.as_slice();
        let scores: Vec<Real> = (0..red.len())
            .into_par_iter()
            .with_min_len(CHUNK)
            .map(|k| {
                if s.in_plan[k] {
                    return Real::NEG_INFINITY;
                }
                let Some(l) = cholesky6(&shifted(&s.z[k], 1.0)) else {
                    return Real::NEG_INFINITY;
                };
                let y = block_products(&wi, &all[R * m * k..R * m * (k + 1)], m);
                let worst = (0..order.len())
                    .map(|f| {
                        let hf: [Real; R] = std::array::from_fn(|r| y[r][f]);
                        cache.var[order[f]] - quad6(&l, &hf)
                    })
                    .fold(0.0, Real::max);
                -worst
            })
            .collect();
        top(&scores, SHORTLIST)
    }

    /// Greedy D: each step adds the candidate of largest ln det(I + Z_k).
    fn greedy(&self, n: usize) -> State {
        let mut s = self.empty_state(RIDGE);
        for _ in 0..n.min(self.reduced.len()) {
            let (k, _) = self.best_adds(&s, Criterion::D, 1)[0];
            self.change(&mut s, k, 1.0);
        }
        if R * s.chosen.len() >= self.reduced.m {
            s.delta = EXCHANGE_RIDGE * self.reduced.mean_information();
        }
        self.refresh(&mut s);
        s
    }

    /// The best drop after adding candidate k, and the value it leaves, without touching the
    /// other candidates: M^-1 after the addition is M^-1 - W W^T, and a plan pose's Z_j
    /// follows from its block alone. `None` when k cannot be added.
    fn best_pair(&self, s: &State, c: Criterion, k: usize) -> Option<(usize, Real)> {
        let (l, w) = self.rank6(s, k, 1.0)?;
        let mut minv = s.minv.clone();
        minv.gemm(-1.0, &w, &w.transpose(), 1.0);
        let log_det = s.log_det + log_det6(&l);
        let cache = VarCache::of(self, &minv, c);
        let wi = interleave(&w);
        let red = &self.reduced;
        let (m, all) = (red.m, red.cols.as_slice());
        s.chosen
            .par_iter()
            .map(|&j| {
                let y = block_products(&wi, &all[R * m * j..R * m * (j + 1)], m);
                let zj: Sym6 = std::array::from_fn(|q| {
                    let (r, t) = (q / R, q % R);
                    s.z[j][q] - (0..R).map(|i| y[r][i] * y[t][i]).sum::<Real>()
                });
                (j, self.value_after(&minv, log_det, &zj, c, j, -1.0, &cache))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// DETMAX exchange for criterion c: for one of the best [`TRIES`] additions, the drop of
    /// least loss after it ([`Planner::best_pair`]); the pair is made when the value falls.
    /// Returns the exchanges made.
    fn exchange(&self, s: &mut State, c: Criterion, max_steps: usize) -> usize {
        let mut current = self.value(s, c);
        let mut done = 0;
        if s.chosen.is_empty() || s.chosen.len() >= self.reduced.len() {
            return 0;
        }
        for _ in 0..max_steps {
            let mut improved = false;
            for (k, _) in self.best_adds(s, c, TRIES) {
                let Some((j, v)) = self.best_pair(s, c, k) else {
                    continue;
                };
                let tol = 1e-9 * current.abs().max(1e-300);
                if !(v < current - tol) || !self.change(s, k, 1.0) {
                    continue;
                }
                if !self.change(s, j, -1.0) {
                    self.change(s, k, -1.0);
                    continue;
                }
                current = self.value(s, c);
                improved = true;
                done += 1;
                break;
            }
            if !improved {
                break;
            }
        }
        done
    }

    /// The greedy D-optimal plan of n poses (ascending).
    pub fn greedy_d(&self, n: usize) -> Vec<usize> {
        sorted(&self.greedy(n).chosen)
    }

    /// A plan of n poses for criterion c: greedy D, D exchange, then (A, accuracy) the
    /// criterion's own exchange from the better of the two.
    pub fn plan(&self, n: usize, c: Criterion) -> Plan {
        let max_steps = 4 * n + 20;
        let greedy = self.greedy(n);
        let greedy_d = sorted(&greedy.chosen);
        let mut s = greedy.clone();
        let mut exchanges = self.exchange(&mut s, Criterion::D, max_steps);
        if c != Criterion::D {
            if self.value(&greedy, c) < self.value(&s, c) {
                s = greedy;
            }
            exchanges += self.exchange(&mut s, c, max_steps);
        }
        Plan {
            criterion: c,
            chosen: sorted(&s.chosen),
            greedy_d,
            exchanges,
        }
    }

    /// The criterion's value of a set of candidates (ridged, as the exchange sees it): for
    /// accuracy, 3 sigma (E's row units, um) of the worst position component.
    pub fn criterion_value(&self, chosen: &[usize], c: Criterion) -> Real {
        let ridge = if R * chosen.len() >= self.reduced.m {
            EXCHANGE_RIDGE
        } else {
            RIDGE
        };
        let mut s = self.empty_state(ridge);
        s.chosen = chosen.to_vec();
        for &k in chosen {
            s.in_plan[k] = true;
        }
        self.refresh(&mut s);
        let v = self.value(&s, c);
        match c {
            Criterion::Accuracy => 3.0 * v.sqrt(),
            _ => v,
        }
    }
}

/// What the accuracy criterion's evaluations share within one step.
struct VarCache {
    var: Vec<Real>,
    g: DMatrix<Real>,
}

impl VarCache {
    fn new(p: &Planner, s: &State, c: Criterion) -> VarCache {
        VarCache::of(p, &s.minv, c)
    }

    fn of(p: &Planner, minv: &DMatrix<Real>, c: Criterion) -> VarCache {
        if c == Criterion::Accuracy {
            let (var, g) = p.variances_of(minv);
            VarCache { var, g }
        } else {
            VarCache {
                var: Vec::new(),
                g: DMatrix::zeros(0, 0),
            }
        }
    }
}

fn sorted(v: &[usize]) -> Vec<usize> {
    let mut v = v.to_vec();
    v.sort_unstable();
    v
}

/// The indices of the `count` largest finite values, largest first.
fn top(values: &[Real], count: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len())
        .filter(|&k| values[k] > Real::NEG_INFINITY)
        .collect();
    let count = count.min(idx.len());
    if count == 0 {
        return Vec::new();
    }
    let cmp = |a: &usize, b: &usize| values[*b].total_cmp(&values[*a]).then(a.cmp(b));
    idx.select_nth_unstable_by(count - 1, cmp);
    idx.truncate(count);
    idx.sort_by(cmp);
    idx
}

/// `sets` random sets of n distinct candidates out of k, reproducible from `seed` (Philox,
/// one stream per set).
pub fn random_sets(k: usize, n: usize, sets: usize, seed: u64) -> Vec<Vec<usize>> {
    let n = n.min(k);
    (0..sets)
        .map(|set| {
            let mut st = TrialStream::new(seed.wrapping_add(RANDOM_SET_TAG), set as u64);
            let mut chosen: Vec<usize> = Vec::with_capacity(n);
            while chosen.len() < n {
                let c = ((st.next_unit() * k as Real) as usize).min(k - 1);
                if !chosen.contains(&c) {
                    chosen.push(c);
                }
            }
            chosen.sort_unstable();
            chosen
        })
        .collect()
}
