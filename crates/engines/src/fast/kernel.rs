//! The batched pose kernel: [`LANES`] poses of one design at a time, one pose per SIMD lane, and
//! its runtime-selected builds ([`Kernel`]).
//!
//! The pose arithmetic is written once, branch-free ([`eval_lane`]: an unreachable chain's
//! NaN root computed on, and the lane's result masked), and applied to [`LANES`] independent
//! poses in a loop over structure-of-arrays inputs read in place from the region tables, which
//! LLVM's loop vectoriser turns into one vector instruction per operation for all lanes. The determinant is
//! the Schur complement of the force block of three chains ([`abs_inv_det6`]): straight-line
//! code with no pivot choice, so the 8-lane build keeps it in registers; the rare lanes whose
//! block is ill-conditioned go to the pivoting elimination ([`super::det6`]).
//!
//! The same code is compiled three times: portable (the baseline target, SSE2 on x86-64), and
//! with AVX2+FMA or AVX-512 enabled through `#[target_feature]`, chosen at run time by
//! [`Kernel::detect`]. Rust never contracts `a * b + c` into a fused multiply-add or reorders
//! floating-point operations. The kernel asks for its fused multiply-adds explicitly
//! ([`fused`], `f64::mul_add`), in every build: a fused multiply-add is exactly rounded,
//! so all builds still give bit-identical results, equal to the scalar [`super::eval_pose`]. The
//! AVX2 and AVX-512 builds (and aarch64) do them in one instruction, which made the census about
//! 11 % faster on the AVX-512 build; the x86-64 baseline has no such instruction and calls the
//! math library's `fma` for each (Rust's compiler-builtins: the FMA instruction where the CPU
//! has it, exact software arithmetic where not), so the portable census takes about 6 times as
//! long: 58 us a design here against 9 us unfused. Only CPUs without AVX2 and FMA (x86-64
//! before 2013) run that build; the price is paid so that a design gives the same numbers on
//! every CPU.

use super::{cross, dot, FlatGeometry, PoseEval, V3};
use hsm_model::accuracy::{GeafResult, PoseStatus};
use hsm_model::error_model::{bound_flags, SINGULAR_COS};
use hsm_model::math::CHAINS;

/// a * b + c with one rounding (`f64::mul_add`), as the kernel and the link rule's inverse
/// kinematics take their multiply-adds: one instruction where the build has FMA, a call to
/// the math library's `fma` on the x86-64 baseline; the same value either way.
#[inline(always)]
pub fn fused(a: f64, b: f64, c: f64) -> f64 {
    a.mul_add(b, c)
}

/// a * b + c, fused where `FUSED` ([`fused`]), else with two roundings.
#[inline(always)]
fn madd<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED {
        fused(a, b, c)
    } else {
        a * b + c
    }
}

/// a_i . d and the discriminant (a_i . d)^2 - |d|^2 + l^2 of a chain's loop equation (`l2`:
/// l^2), in fused multiply-adds: the census kernel's arithmetic, which the link rule repeats
/// where it solves the chains itself, so that both find the same travels bit for bit.
#[inline(always)]
pub fn loop_discriminant(a: &V3, d: &V3, l2: f64) -> (f64, f64) {
    let ad = fused(a[2], d[2], fused(a[1], d[1], a[0] * d[0]));
    let dd = fused(d[2], d[2], fused(d[1], d[1], d[0] * d[0]));
    (ad, fused(ad, ad, l2 - dd))
}

/// Poses per batch: 8 f64 fill one AVX-512 register (two AVX2 ones), and 8 independent
/// eliminations hide the latency of the divisions.
pub const LANES: usize = 8;

/// `if c { a } else { b }`, which LLVM emits as a select (a blend across lanes).
#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// Smallest |det [n_0; n_2; n_4]| (the force rows of chains 0, 2 and 4, unit vectors) that
/// [`abs_inv_det6`] trusts. Its error grows like the inverse of this block's condition; at
/// 0.03 the Schur determinant stays within a few 1e-11 of the exact one on every one of
/// 4e5 poses of the benchmark designs tried (the pivoting elimination: the same order), and
/// about 0.1 % of the reachable poses fall back to [`super::det6`].
pub const PIVOT_BLOCK_MIN: f64 = 0.03;

/// The top block of [`abs_inv_det6`]'s Schur complement, from the rows of chains 0, 2 and 4.
#[derive(Debug, Clone, Copy)]
pub struct SchurTop {
    /// det A (A: the force parts n_0, n_2, n_4).
    pub d: f64,
    /// The columns of adj(A): n_2 x n_4, n_4 x n_0, n_0 x n_2.
    pub adj: [V3; 3],
    /// X = adj(A) B (B: the moment parts of the three rows): `X[j][c] = sum_k adj_k[j] B[k][c]`.
    pub x: [[f64; 3]; 3],
}

/// [`SchurTop`] of the rows `r0`, `r2`, `r4` (chains 0, 2, 4), its multiply-adds fused where
/// `FUSED` (the census kernel: [`fused`]) or not (the fallbacks, built for the baseline target,
/// where a fused multiply-add is a library call).
#[inline(always)]
pub fn schur_top<const FUSED: bool>(r0: &[f64; 6], r2: &[f64; 6], r4: &[f64; 6]) -> SchurTop {
    let (a0, a1, a2) = (
        [r0[0], r0[1], r0[2]],
        [r2[0], r2[1], r2[2]],
        [r4[0], r4[1], r4[2]],
    );
    let adj = [cross(&a1, &a2), cross(&a2, &a0), cross(&a0, &a1)];
    let d = dot(&a0, &adj[0]);
    let x = std::array::from_fn(|j| {
        std::array::from_fn(|c| {
            let x = adj[0][j] * r0[3 + c];
            madd::<FUSED>(adj[2][j], r4[3 + c], madd::<FUSED>(adj[1][j], r2[3 + c], x))
        })
    });
    SchurTop { d, adj, x }
}

/// One row of the scaled Schur complement S = d D - C X for the row `r` of chain 1, 3 or 5
/// (`FUSED` as for [`schur_top`]).
#[inline(always)]
pub fn schur_row<const FUSED: bool>(d: f64, x: &[[f64; 3]; 3], r: &[f64; 6]) -> V3 {
    std::array::from_fn(|c| {
        if FUSED {
            let t = fused(-r[0], x[0][c], d * r[3 + c]);
            fused(-r[2], x[2][c], fused(-r[1], x[1][c], t))
        } else {
            d * r[3 + c] - (r[0] * x[0][c] + r[1] * x[1][c] + r[2] * x[2][c])
        }
    })
}

/// 1/|det G| of the rows of G by the Schur complement of the force block of chains 0, 2 and
/// 4, and whether it can be trusted (|d| >= [`PIVOT_BLOCK_MIN`]): with the rows reordered
/// (0, 2, 4 | 1, 3, 5), G = [A B; C D] and det G = det A det(D - C A^-1 B). With
/// S = d D - C adj(A) B = d (D - C A^-1 B), det S = d^3 det(D - C A^-1 B), so
/// |det G| = |det S| / d^2, and one division gives 1/|det G|.
///
/// Straight-line code with no pivot choice, no select and no dynamic index, about 160
/// operations (the pivoting elimination it replaced took about 350 with its selects), and few
/// enough values live at once that the 8-lane build keeps them in registers. A near-singular
/// block A (three link directions nearly coplanar) would amplify rounding, so such lanes are
/// not trusted and go to the pivoting elimination.
#[inline(always)]
pub fn abs_inv_det6(m: &[[f64; 6]; 6]) -> (f64, bool) {
    let (top, s) = schur_blocks(m);
    schur_finish(top.d, &s)
}

/// The top block and the rows of S of the rows of G.
#[inline(always)]
fn schur_blocks(m: &[[f64; 6]; 6]) -> (SchurTop, [V3; 3]) {
    let top = schur_top::<false>(&m[0], &m[2], &m[4]);
    let s = [1, 3, 5].map(|i| schur_row::<false>(top.d, &top.x, &m[i]));
    (top, s)
}

/// ||G^-1||_F^2 from the blocks of [`abs_inv_det6`]'s Schur complement, where that is trusted
/// (else None): with P = A^-1 B = X / d, Q = C A^-1 = C adj(A) / d and
/// R = (D - C A^-1 B)^-1 = d S^-1, the inverse of the reordered G is
/// `[A^-1 + P R Q, -P R; -R Q, R]`, and reordering G's rows only permutes the columns of its
/// inverse. About a third of the arithmetic of [`super::inverse_frobenius2`], and as accurate
/// as the determinant (relative ~kappa eps / |d|), which the verdict's margin absorbs.
#[allow(clippy::needless_range_loop)] // the 3x3 blocks indexed as in the maths
pub fn schur_inverse_frobenius2(m: &[[f64; 6]; 6]) -> Option<f64> {
    let (SchurTop { d, adj, x }, s) = schur_blocks(m);
    let cs = [
        cross(&s[1], &s[2]),
        cross(&s[2], &s[0]),
        cross(&s[0], &s[1]),
    ];
    let det_s = dot(&s[0], &cs[0]);
    if !(d.abs() >= PIVOT_BLOCK_MIN && det_s != 0.0 && det_s.is_finite()) {
        return None;
    }
    // S^-1 has the columns cs_k / det S, so R[j][k] = d cs_k[j] / det S.
    let r: [[f64; 3]; 3] = std::array::from_fn(|j| std::array::from_fn(|k| d * cs[k][j] / det_s));
    let p: [[f64; 3]; 3] = x.map(|row| row.map(|v| v / d));
    let q: [[f64; 3]; 3] = [1, 3, 5].map(|i| {
        let n = [m[i][0], m[i][1], m[i][2]];
        std::array::from_fn(|k| dot(&n, &adj[k]) / d)
    });
    let mul = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|k| (0..3).map(|j| a[i][j] * b[j][k]).sum()))
    };
    let pr = mul(&p, &r);
    let rq = mul(&r, &q);
    let prq = mul(&pr, &q);
    let mut sum = 0.0;
    for i in 0..3 {
        for k in 0..3 {
            let top_left = adj[k][i] / d + prq[i][k];
            sum +=
                top_left * top_left + pr[i][k] * pr[i][k] + rq[i][k] * rq[i][k] + r[i][k] * r[i][k];
        }
    }
    sum.is_finite().then_some(sum)
}

/// 1/|det G| = d^2 / |det S| from the rows of S, and whether it is trusted.
#[inline(always)]
fn schur_finish(d: f64, s: &[V3; 3]) -> (f64, bool) {
    let det_s = dot(&s[0], &cross(&s[1], &s[2]));
    ((d * d / det_s).abs(), d.abs() >= PIVOT_BLOCK_MIN)
}

/// Status bits of a lane in [`LaneOut::code`].
pub mod code {
    /// Some loop equation has no real root (the other bits and values are then meaningless).
    pub const UNREACHABLE: u64 = 1;
    /// Type I or II singular.
    pub const SINGULAR: u64 = 2;
    /// Some slider outside [0, lambda_max].
    pub const OUT_OF_STROKE: u64 = 4;
    /// The Schur determinant cannot be trusted (a near-singular force block): the
    /// lane must be recomputed by [`super::super::eval_pose_pivoting`]. Never in a finished
    /// result.
    pub const RECOMPUTE: u64 = 8;
    /// The determinant is trusted but its condition-number bounds cannot decide the
    /// singularity verdict: the second tier ([`super::super::svd_singular`]) must decide it on
    /// the lane's rows of G. Never in a finished result.
    pub const UNDECIDED: u64 = 16;
}

/// One lane's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lane {
    /// [`code`] bits.
    pub code: u64,
    /// EAF, +infinity where singular or not finite.
    pub eaf: f64,
    /// max(0, largest slider travel beyond the stroke), mm.
    pub excess: f64,
}

/// One chain of [`eval_lane`]: inverse kinematics and row `I` of G.
///
/// The slim form of the pose arithmetic. With |a_i| = 1, the force row is taken unscaled,
/// n'_i = d - lambda a_i = l n_i, with moment w'_i = (R B'_i) x n'_i = l w_i: G' = l G, so
/// det G' = l^6 det G. The cosine c_i = a_i . n_i = (a_i . d - lambda) / l = sqrt(disc) / l, so
/// c_i^2 + 3 = (disc + 3 l^2) / l^2, and
///
///   EAF = sqrt(prod (c_i^2 + 3)) / |det G| = sqrt(prod (disc_i + 3 l^2)) / |det G'|:
///
/// the powers of l cancel, and no row is scaled. The Type I test is on disc itself,
/// |c_i| l = sqrt(disc) >= SINGULAR_COS l as disc >= (SINGULAR_COS l)^2 (no product with a_i,
/// no |c_i|; the two differ only within a rounding of the threshold), and |n_i| = 1, so the
/// force block's squared Frobenius norm is 6 (no sum). All of it is exact up to the rounding of |a_i| and of n'_i, relative ~1e-16, far
/// inside the margins of the verdicts ([`hsm_model::error_model::BOUND_MARGIN`]).
#[inline(always)]
fn chain<const I: usize>(g: &FlatGeometry, oc: &V3, rb: &[V3; CHAINS], s: &mut LaneState) {
    let a = &g.a[I];
    let b = &rb[I];
    let d = [
        oc[0] + b[0] - g.a0[I][0],
        oc[1] + b[1] - g.a0[I][1],
        oc[2] + b[2] - g.a0[I][2],
    ];
    let l2 = g.l * g.l;
    let (ad, disc) = loop_discriminant(a, &d, l2);
    s.reachable &= disc >= 0.0;
    // The Type I test's smallest disc, taken at once: on the root it waited for the square
    // root, and LLVM kept every chain's root for it until the end of the batch, spilled (the
    // census took about 4 % longer).
    s.min_disc = sel(disc < s.min_disc, disc, s.min_disc);
    // NaN where the chain has no root (disc < 0, or NaN), and so is its travel: no select. The
    // lane's other values are then meaningless, and its code says so (unreachable); a NaN
    // never wins the compares below.
    let root = disc.sqrt();
    let lambda = ad - root;
    // The travel's range over the chains; the excess beyond [0, lambda_max] follows from it.
    s.lambda_min = sel(lambda < s.lambda_min, lambda, s.lambda_min);
    s.lambda_max = sel(lambda > s.lambda_max, lambda, s.lambda_max);
    s.lambda[I] = lambda;
    let n = [
        fused(-lambda, a[0], d[0]),
        fused(-lambda, a[1], d[1]),
        fused(-lambda, a[2], d[2]),
    ];
    s.num *= disc + 3.0 * l2;
    // n' x (OC - B_i) = (R B'_i) x n'
    let w = [
        fused(b[1], n[2], -(b[2] * n[1])),
        fused(b[2], n[0], -(b[0] * n[2])),
        fused(b[0], n[1], -(b[1] * n[0])),
    ];
    s.ww = fused(w[2], w[2], fused(w[1], w[1], fused(w[0], w[0], s.ww)));
    s.m[I] = [n[0], n[1], n[2], w[0], w[1], w[2]];
}

/// What [`chain`] accumulates.
struct LaneState {
    m: [[f64; 6]; 6],
    reachable: bool,
    /// prod (disc_i + 3 l^2).
    num: f64,
    /// Sum of |n'_i x B_iC|^2 = l^2 sum |n_i x B_iC|^2 (the moment block, mm^4).
    ww: f64,
    /// Smallest disc_i = (l c_i)^2.
    min_disc: f64,
    /// Smallest and largest slider travel.
    lambda_min: f64,
    lambda_max: f64,
    /// Each slider's travel (NaN where its chain has no root).
    lambda: [f64; CHAINS],
}

/// EAF at one pose given OC and the rotated platform joints R B'_i: the arithmetic of
/// [`super::eval_pose`], branch-free, so that a loop of it over lanes vectorises.
#[inline(always)]
pub fn eval_lane(g: &FlatGeometry, oc: &V3, rb: &[V3; CHAINS]) -> Lane {
    eval_lane_travel(g, oc, rb).0
}

/// [`eval_lane`] and each slider's travel (NaN where its chain has no root), which the link
/// rule reuses ([`RegionTables::travel`]).
#[inline(always)]
pub fn eval_lane_travel(g: &FlatGeometry, oc: &V3, rb: &[V3; CHAINS]) -> (Lane, [f64; CHAINS]) {
    let mut s = LaneState {
        m: [[0.0; 6]; 6],
        reachable: true,
        num: 1.0,
        ww: 0.0,
        min_disc: f64::INFINITY,
        lambda_min: f64::INFINITY,
        lambda_max: f64::NEG_INFINITY,
        lambda: [0.0; CHAINS],
    };
    // [`abs_inv_det6`] in the order that keeps the fewest values live: the top block's chains,
    // then each bottom chain folded into its row of S as soon as it is solved.
    chain::<0>(g, oc, rb, &mut s);
    chain::<2>(g, oc, rb, &mut s);
    chain::<4>(g, oc, rb, &mut s);
    let SchurTop { d, x, .. } = schur_top::<true>(&s.m[0], &s.m[2], &s.m[4]);
    chain::<1>(g, oc, rb, &mut s);
    let s1 = schur_row::<true>(d, &x, &s.m[1]);
    chain::<3>(g, oc, rb, &mut s);
    let s3 = schur_row::<true>(d, &x, &s.m[3]);
    chain::<5>(g, oc, rb, &mut s);
    let s5 = schur_row::<true>(d, &x, &s.m[5]);
    // 1/|det G'| = d'^2 / |det S'|, trusted where the unit block's determinant d = d' / l^3 is
    // at least PIVOT_BLOCK_MIN.
    let (inv_det, _) = schur_finish(d, &[s1, s3, s5]);
    let l = g.l;
    let trusted = d.abs() >= PIVOT_BLOCK_MIN * (l * l * l);
    // The unit-free verdict on G with its moment columns divided by the platform length L:
    // F^2 = sum |n_i|^2 + sum |w_i|^2 / L^2 = 6 + sum |w'_i|^2 / (l^2 L^2), and
    // 1/|det G| scaled by L^3 is l^6 L^3 / |det G'|.
    // Type I, or the lower bound on kappa far above the threshold: singular; the upper bound
    // below it: regular; neither (a pose with kappa near the threshold, rare): the lane's rows
    // go to the verdict's second tier (`eval_batch`).
    let len = g.platform_length;
    let (bound_regular, bound_singular) = bound_flags(
        CHAINS as f64 + s.ww * (1.0 / (l * l * (len * len))),
        inv_det * ((l * l) * (l * l) * (l * l) * (len * len * len)),
    );
    let type1 = !(s.min_disc >= (SINGULAR_COS * l) * (SINGULAR_COS * l));
    let singular = type1 || bound_singular;
    let undecided = !type1 && !bound_regular && !bound_singular;
    let e = s.num.sqrt() * inv_det;
    let eaf = sel(singular || !e.is_finite(), f64::INFINITY, e);
    let below = -s.lambda_min;
    let above = s.lambda_max - g.lambda_max;
    let excess = sel(above > below, above, below);
    let in_stroke = excess <= 0.0;
    let code = (!s.reachable as u64) * code::UNREACHABLE
        + (singular as u64) * code::SINGULAR
        + (!in_stroke as u64) * code::OUT_OF_STROKE
        + (!trusted as u64) * code::RECOMPUTE
        + (undecided as u64) * code::UNDECIDED;
    let lane = Lane {
        code,
        eaf,
        excess: sel(excess > 0.0, excess, 0.0),
    };
    (lane, s.lambda)
}

impl Lane {
    /// From a [`PoseEval`].
    pub fn from_pose_eval(e: &PoseEval) -> Lane {
        let code = match e.status {
            PoseStatus::Unreachable => code::UNREACHABLE,
            PoseStatus::Singular => code::SINGULAR,
            PoseStatus::Ok | PoseStatus::OutOfStroke => 0,
        } + if e.in_stroke || e.status == PoseStatus::Unreachable {
            0
        } else {
            code::OUT_OF_STROKE
        };
        Lane {
            code,
            eaf: e.eaf,
            excess: e.stroke_excess,
        }
    }

    /// As a [`PoseEval`] (the scalar path's result).
    pub fn pose_eval(&self) -> PoseEval {
        if self.code & code::UNREACHABLE != 0 {
            return super::UNREACHABLE;
        }
        let in_stroke = self.code & code::OUT_OF_STROKE == 0;
        let status = PoseStatus::of_reachable(self.code & code::SINGULAR != 0, in_stroke);
        PoseEval {
            status,
            in_stroke,
            eaf: self.eaf,
            stroke_excess: self.excess,
        }
    }
}

/// N poses in structure-of-arrays form: `oc[c][j]`, `rb[i][c][j]`.
#[derive(Debug, Clone, Copy)]
pub struct Batch<const N: usize> {
    pub oc: [[f64; N]; 3],
    pub rb: [[[f64; N]; 3]; CHAINS],
}

/// N poses in structure-of-arrays form, each run of N lane values by reference: the kernel reads
/// the region tables in place (no copy of a batch onto the stack) through these.
#[derive(Debug, Clone, Copy)]
pub struct BatchRef<'a, const N: usize> {
    pub oc: [&'a [f64; N]; 3],
    pub rb: [[&'a [f64; N]; 3]; CHAINS],
}

impl<const N: usize> Batch<N> {
    /// The batch by reference.
    #[inline(always)]
    pub fn lanes(&self) -> BatchRef<'_, N> {
        BatchRef {
            oc: self.oc.each_ref(),
            rb: self.rb.each_ref().map(|r| r.each_ref()),
        }
    }
}

/// N lane results in structure-of-arrays form.
#[derive(Debug, Clone, Copy)]
pub struct LaneOut<const N: usize> {
    pub code: [u64; N],
    pub eaf: [f64; N],
    pub excess: [f64; N],
    /// `lambda[i][j]`: slider i's travel in lane j (NaN where chain i has no root).
    pub lambda: [[f64; N]; CHAINS],
}

impl<const N: usize> LaneOut<N> {
    /// Lane `j`.
    #[inline(always)]
    pub fn lane(&self, j: usize) -> Lane {
        Lane {
            code: self.code[j],
            eaf: self.eaf[j],
            excess: self.excess[j],
        }
    }
}

/// [`eval_lane`] on every lane of a batch (the loop the vectoriser turns into SIMD).
#[inline(always)]
pub fn eval_batch<const N: usize>(g: &FlatGeometry, b: &BatchRef<'_, N>) -> LaneOut<N> {
    let mut out = LaneOut {
        code: [0; N],
        eaf: [0.0; N],
        excess: [0.0; N],
        lambda: [[0.0; N]; CHAINS],
    };
    eval_batch_into(g, b, &mut out);
    out
}

/// Lane j's OC and R B'_i.
#[inline(always)]
fn lane_inputs<const N: usize>(b: &BatchRef<'_, N>, j: usize) -> (V3, [V3; CHAINS]) {
    let oc = [b.oc[0][j], b.oc[1][j], b.oc[2][j]];
    let rb3 = |i: usize| [b.rb[i][0][j], b.rb[i][1][j], b.rb[i][2][j]];
    (oc, [rb3(0), rb3(1), rb3(2), rb3(3), rb3(4), rb3(5)])
}

/// [`eval_batch`] into `out` (every field written), which a census reuses from batch to
/// batch: no copy of the lanes' results on return.
#[inline(always)]
pub fn eval_batch_into<const N: usize>(
    g: &FlatGeometry,
    b: &BatchRef<'_, N>,
    out: &mut LaneOut<N>,
) {
    for j in 0..N {
        let (oc, rb) = lane_inputs(b, j);
        let (r, lambda) = eval_lane_travel(g, &oc, &rb);
        for (dst, x) in out.lambda.iter_mut().zip(lambda) {
            dst[j] = x;
        }
        out.code[j] = r.code;
        out.eaf[j] = r.eaf;
        out.excess[j] = r.excess;
    }
    // The rare lanes the kernel cannot finish (reachable ones only: the others are unreachable
    // whatever the determinant): an untrusted Schur determinant, recomputed by the
    // pivoting elimination, or an open verdict, decided by the second tier. One test of the
    // whole batch first (an OR across lanes, vectorised), so that a batch without any (nearly
    // all) takes no branch per lane.
    let unfinished =
        |c: u64| (c & code::UNREACHABLE == 0) & (c & (code::RECOMPUTE | code::UNDECIDED) != 0);
    if !out.code.iter().fold(false, |any, &c| any | unfinished(c)) {
        return;
    }
    for j in 0..N {
        let c = out.code[j];
        if !unfinished(c) {
            continue;
        }
        let (oc, rb) = lane_inputs(b, j);
        // An open verdict needs only the lane's rows (a reachable lane always has them).
        match (c & code::RECOMPUTE == 0)
            .then(|| super::chains(g, &oc, &rb))
            .flatten()
        {
            Some(chains) => {
                let singular = super::svd_singular(&chains.rows, g.platform_length);
                out.code[j] = (c & !code::UNDECIDED) | ((singular as u64) * code::SINGULAR);
                out.eaf[j] = sel(singular, f64::INFINITY, out.eaf[j]);
            }
            None => {
                let r = Lane::from_pose_eval(&super::eval_pose_pivoting(g, &oc, &rb));
                out.code[j] = r.code;
                out.eaf[j] = r.eaf;
                out.excess[j] = r.excess;
            }
        }
    }
}

/// The N values of `s` from `at` on.
#[inline(always)]
fn run<T, const N: usize>(s: &[T], at: usize) -> &[T; N] {
    s[at..at + N].try_into().expect("N values")
}

/// The batch of poses p.. at rotations s.. from the tables' rows.
#[inline(always)]
fn batch_at<'a, const N: usize>(
    o: &[&'a [f64]; 3],
    r: &[[&'a [f64]; 3]; CHAINS],
    p: usize,
    s: usize,
) -> BatchRef<'a, N> {
    let rb3 = |i: usize| {
        [
            run::<_, N>(r[i][0], s),
            run::<_, N>(r[i][1], s),
            run::<_, N>(r[i][2], s),
        ]
    };
    BatchRef {
        oc: [
            run::<_, N>(o[0], p),
            run::<_, N>(o[1], p),
            run::<_, N>(o[2], p),
        ],
        rb: [rb3(0), rb3(1), rb3(2), rb3(3), rb3(4), rb3(5)],
    }
}

/// The region poses of one design laid out for the kernel: OC per pose and R B'_i per
/// rotation, structure-of-arrays, so a batch of [`LANES`] consecutive poses is a run of
/// contiguous loads. The first point takes the first `first` rotations (all, or the centre's
/// half under the mirror: [`hsm_model::region::centre_half_orientations`]), every other point all
/// `nrot`, in the order of [`hsm_model::region::Region`]: pose `p < first` is the first point at
/// rotation p, pose `first + k nrot + r` point k + 1 at rotation r. The rotation tables hold
/// the first point's rotations, then every rotation, then the first `LANES` again, so that a
/// batch reads contiguously wherever it starts, into the next point included: entry e is
/// rotation e for e < first, else (e - first) % nrot.
#[derive(Debug, Clone)]
pub struct RegionTables {
    nrot: usize,
    /// Rotations at the first point (a prefix of the region's).
    first: usize,
    npose: usize,
    /// Row length of `rot` and `rb`: first + nrot + LANES.
    stride: usize,
    /// Row length of `oc`: npose rounded up to whole batches.
    opad: usize,
    /// `rot[(3 k + c) * stride + e]`: entry (k, c) of the rotation of table entry e (fixed for a
    /// region).
    rot: Vec<f64>,
    /// `rb[(3 i + c) * stride + e]`: component c of R B'_i at the rotation of table entry e.
    rb: Vec<f64>,
    /// `oc[c * opad + p]`: component c of OC at pose p (the last pose repeated as padding).
    oc: Vec<f64>,
    /// `lambda[i * opad + p]`: slider i's travel at pose p as the last census found it (NaN
    /// where chain i has no root), where it kept them (`has_travel`); then a point's run of
    /// whole batches more.
    lambda: Vec<f64>,
    has_travel: bool,
    /// Poses of the tables (each once, whatever its weight) that the last census found
    /// unreachable.
    unreachable: usize,
    /// `weight[p]`: how many region poses pose p stands for, its point's weight (1, or 2 for
    /// a mirror pair: [`hsm_model::region::MIRROR_HALF`]), 0 for padding; per pose, so that the
    /// census divides nothing; u64, as the census's counts (bit arithmetic on the lanes' codes).
    weight: Vec<u64>,
}

impl RegionTables {
    /// Tables for the region `rotations` (rows of R) at each of `points` points.
    pub fn new(rotations: &[[V3; 3]], points: usize) -> RegionTables {
        RegionTables::weighted(rotations, &vec![1; points], &vec![1; rotations.len()])
    }

    /// Tables for the region `rotations` at points that each stand for `weights[k]` region
    /// points (the census counts each of their poses that many times), the first of them at
    /// its first `first.len()` rotations only, rotation r standing for `first[r]` of its poses:
    /// the mirror half of a region ([`hsm_model::region::MIRROR_HALF`], with the centre's half
    /// [`hsm_model::region::centre_half_orientations`]).
    pub fn weighted(rotations: &[[V3; 3]], weights: &[usize], first: &[usize]) -> RegionTables {
        let nrot = rotations.len();
        let points = weights.len();
        assert!(nrot > 0 && points > 0, "an empty region");
        assert!(
            (1..=nrot).contains(&first.len()),
            "the first point's rotations are a prefix of the region's"
        );
        let nfirst = first.len();
        let npose = nfirst + nrot * (points - 1);
        let stride = nfirst + nrot + LANES;
        let opad = npose.div_ceil(LANES) * LANES;
        let mut rot = vec![0.0; 9 * stride];
        for (e, row) in rot.chunks_exact_mut(stride).enumerate() {
            for (r, x) in row.iter_mut().enumerate() {
                let at = if r < nfirst { r } else { (r - nfirst) % nrot };
                *x = rotations[at][e / 3][e % 3];
            }
        }
        let nr = nrot.next_multiple_of(LANES);
        RegionTables {
            nrot,
            first: nfirst,
            npose,
            stride,
            opad,
            rot,
            rb: vec![0.0; 3 * CHAINS * stride],
            oc: vec![0.0; 3 * opad],
            // A point's run of whole batches more, so that the last point's is in bounds
            // (`travel_table`).
            lambda: vec![0.0; CHAINS * opad + nr],
            has_travel: false,
            unreachable: 0,
            weight: first
                .iter()
                .map(|&r| (weights[0] * r) as u64)
                .chain(
                    weights[1..]
                        .iter()
                        .flat_map(|&w| std::iter::repeat_n(w as u64, nrot)),
                )
                .chain(std::iter::repeat_n(0, opad - npose))
                .collect(),
        }
    }

    /// Where point k's run of poses starts in the tables' pose order.
    #[inline(always)]
    fn point_start(&self, k: usize) -> usize {
        if k == 0 {
            0
        } else {
            self.first + (k - 1) * self.nrot
        }
    }

    /// Rotations at point k (the first `rotations_at(k)` of the region's).
    pub fn rotations_at(&self, k: usize) -> usize {
        if k == 0 {
            self.first
        } else {
            self.nrot
        }
    }

    /// Slider i's travel at the rotations of point k (in region order), as the last census
    /// of these tables found it ([`census_keeping_travel`]; NaN where chain i has no root):
    /// the same arithmetic as the link rule's own inverse kinematics, so bit for bit its
    /// values.
    ///
    /// # Panics
    /// If the last census did not keep them ([`RegionTables::has_travel`]).
    pub fn travel(&self, i: usize, k: usize) -> &[f64] {
        let (lambda, row) = self.travel_table();
        &lambda[i * row + self.point_start(k)..][..self.rotations_at(k)]
    }

    /// The whole travel table of the last census and its row length: slider i's travel at
    /// pose p (in the tables' order: [`RegionTables`]) at `i * row + p`, then a point's run of
    /// whole [`LANES`] more, so that the link rule reads each point's travels in place in
    /// whole vectors (the values past the point's are another point's or padding, which it
    /// never reads as travels).
    ///
    /// # Panics
    /// If the last census did not keep them ([`RegionTables::has_travel`]).
    pub fn travel_table(&self) -> (&[f64], usize) {
        assert!(self.has_travel, "the last census kept no travels");
        (&self.lambda, self.opad)
    }

    /// Component c of R_r B'_i at every rotation r of the last [`RegionTables::fill`], then
    /// the first [`LANES`] rotations again (index r for rotation r % nrot), computed as
    /// the fast path's `mat_vec` does (rows of R dotted with B'_i).
    pub fn rotated_joints(&self, i: usize, c: usize) -> &[f64] {
        &self.rb[(3 * i + c) * self.stride + self.first..][..self.nrot + LANES]
    }

    /// How many poses of the tables (each once, whatever its weight) the last census found
    /// unreachable: those where some slider's travel is NaN ([`RegionTables::travel`]), which
    /// the link rule would otherwise count again.
    pub fn unreachable_poses(&self) -> usize {
        self.unreachable
    }

    /// Whether the last census kept the sliders' travels ([`RegionTables::travel`]).
    pub fn has_travel(&self) -> bool {
        self.has_travel
    }

    /// Rotations per region point.
    pub fn rotations(&self) -> usize {
        self.nrot
    }

    /// Poses of the tables (the region's, or its mirror half's).
    pub fn poses(&self) -> usize {
        self.npose
    }

    /// Fill in one design: its platform joints `bp` and the region `points` (as many as the
    /// tables were made for). Inlined into the kernel builds, so the loops use their ISA.
    #[inline(always)]
    pub fn fill(&mut self, bp: &[V3; CHAINS], points: &[V3]) {
        assert_eq!(
            self.first + (points.len() - 1) * self.nrot,
            self.npose,
            "point count"
        );
        let stride = self.stride;
        for (k, row) in self.rb.chunks_exact_mut(stride).enumerate() {
            // Component c of R B'_i, for every rotation: row c of R dotted with B'_i, in the
            // order of `mat_vec`.
            let (b, c) = (&bp[k / 3], k % 3);
            let r0 = &self.rot[3 * c * stride..][..stride];
            let r1 = &self.rot[(3 * c + 1) * stride..][..stride];
            let r2 = &self.rot[(3 * c + 2) * stride..][..stride];
            // Indexed (a `zip` chain is calls to functions built for the baseline target).
            let (r0, r1, r2) = (&r0[..row.len()], &r1[..row.len()], &r2[..row.len()]);
            for r in 0..row.len() {
                row[r] = r0[r] * b[0] + r1[r] * b[1] + r2[r] * b[2];
            }
        }
        for (c, row) in self.oc.chunks_exact_mut(self.opad).enumerate() {
            row[..self.first].fill(points[0][c]);
            for (run, pt) in row[self.first..].chunks_mut(self.nrot).zip(&points[1..]) {
                run.fill(pt[c]);
            }
            // Padding (lanes past the last pose): the last point.
            let last = points[points.len() - 1][c];
            row[self.npose..].fill(last);
        }
    }
}

/// The census of one design's region: GEAF as the sum of EAF, each pose counted as many times
/// as its point's weight in the tables, then [`GeafResult::finish`]. Pose q is summed into
/// partial sum q % N, and the N partial sums in order at the end (one sum in pose order is a
/// chain of dependent additions; the partial sums made the census about 3 % faster).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes indexed side by side
fn census_generic<const N: usize, const TRAVEL: bool>(
    g: &FlatGeometry,
    t: &mut RegionTables,
    points: &[V3],
) -> GeafResult {
    t.fill(&g.bp, points);
    t.has_travel = TRAVEL;
    let (nrot, npose, stride, opad) = (t.nrot, t.npose, t.stride, t.opad);
    // Past the first point's rotations and one run of all, a table entry wraps back by nrot.
    let wrap = t.first + nrot;
    // Each table row sliced once, so a batch's loads need one bounds check per row.
    let oc_rows: [&[f64]; 3] = std::array::from_fn(|c| &t.oc[c * opad..][..opad]);
    let rb_rows: [[&[f64]; 3]; CHAINS] =
        std::array::from_fn(|i| std::array::from_fn(|c| &t.rb[(3 * i + c) * stride..][..stride]));
    let mut e = LaneOut {
        code: [0; N],
        eaf: [0.0; N],
        excess: [0.0; N],
        lambda: [[0.0; N]; CHAINS],
    };
    // The census's counts per lane, summed at the end (integers and a maximum: the order does
    // not matter), so that recording a batch takes no branch.
    let mut unreachable = [0u64; N];
    let mut singular = [0u64; N];
    let mut out_of_stroke = [0u64; N];
    // Unreachable poses of the tables, each counted once (padding lanes, of weight 0, not).
    let mut unreachable_once = [0u64; N];
    let mut excess = [0.0f64; N];
    let mut geaf_lane = [0.0f64; N];
    let (mut p, mut s) = (0, 0);
    while p < npose {
        eval_batch_into(g, &batch_at::<N>(&oc_rows, &rb_rows, p, s), &mut e);
        if TRAVEL {
            for (i, lambda) in e.lambda.iter().enumerate() {
                t.lambda[i * opad + p..][..N].copy_from_slice(lambda);
            }
        }
        // Padding lanes (past the last pose) weigh 0.
        let w = run::<_, N>(&t.weight, p);
        // In bit arithmetic on the codes, no branch and no bool: the same operation on every
        // lane, which LLVM turns into vector instructions (written with `if`, it became about
        // 300 scalar instructions and a branch per lane, a quarter of the batch's).
        for j in 0..N {
            let (c, wj) = (e.code[j], w[j]);
            // All ones where the lane is unreachable, else zero; then the bits of its code.
            let unreach = (c & code::UNREACHABLE).wrapping_neg();
            let bit = |b: u64| ((c & b) >> b.trailing_zeros()).wrapping_neg() & !unreach;
            unreachable[j] += wj & unreach;
            // 1 where wj > 0 (the weights are small), else 0.
            unreachable_once[j] += unreach & ((wj | wj.wrapping_neg()) >> 63);
            singular[j] += wj & bit(code::SINGULAR);
            out_of_stroke[j] += wj & bit(code::OUT_OF_STROKE);
            let reach = unreach == 0;
            let x = sel(reach, e.excess[j], 0.0);
            excess[j] = sel(x > excess[j], x, excess[j]);
            let eaf = sel(reach, e.eaf[j], f64::INFINITY);
            // + 0.0 for a padding lane leaves the sum as it is (it is never -0.0).
            geaf_lane[j] += sel(wj > 0, wj as f64 * eaf, 0.0);
        }
        p += N;
        s += N;
        while s >= wrap {
            s -= nrot;
        }
    }
    t.unreachable = unreachable_once.iter().sum::<u64>() as usize;
    let mut geaf = 0.0;
    for x in geaf_lane {
        geaf += x;
    }
    let acc = GeafResult {
        geaf,
        poses: t.weight.iter().sum::<u64>() as usize,
        unreachable: unreachable.iter().sum::<u64>() as usize,
        out_of_stroke: out_of_stroke.iter().sum::<u64>() as usize,
        singular: singular.iter().sum::<u64>() as usize,
        stroke_excess: excess.iter().fold(0.0, |m, &x| sel(x > m, x, m)),
    };
    acc.finish()
}

/// EAF at arbitrary poses (OC and rows of R each) of one design, in batches.
#[inline(always)]
fn poses_generic<const N: usize>(g: &FlatGeometry, poses: &[(V3, [V3; 3])], out: &mut [PoseEval]) {
    assert_eq!(poses.len(), out.len(), "one result per pose");
    for (ps, os) in poses.chunks(N).zip(out.chunks_mut(N)) {
        let mut b = Batch {
            oc: [[0.0; N]; 3],
            rb: [[[0.0; N]; 3]; CHAINS],
        };
        for j in 0..N {
            let (oc, rot) = &ps[j.min(ps.len() - 1)];
            for (dst, x) in b.oc.iter_mut().zip(oc) {
                dst[j] = *x;
            }
            for (rb, bp) in b.rb.iter_mut().zip(&g.bp) {
                for (dst, x) in rb.iter_mut().zip(super::mat_vec(rot, bp)) {
                    dst[j] = x;
                }
            }
        }
        let e = eval_batch(g, &b.lanes());
        for (j, o) in os.iter_mut().enumerate() {
            *o = e.lane(j).pose_eval();
        }
    }
}

/// A build of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// The baseline target's instructions (SSE2 on x86-64); runs anywhere.
    Portable,
    /// AVX2 and FMA (x86-64).
    Avx2,
    /// AVX-512F with FMA (x86-64; every AVX-512 CPU has FMA).
    Avx512,
}

impl Kernel {
    /// Every build, fastest last.
    pub const ALL: [Kernel; 3] = [Kernel::Portable, Kernel::Avx2, Kernel::Avx512];

    /// Whether this CPU can run the build.
    pub fn available(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => {
                is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The builds this CPU can run.
    pub fn available_kernels() -> Vec<Kernel> {
        Kernel::ALL.into_iter().filter(|k| k.available()).collect()
    }

    /// The fastest build this CPU can run.
    pub fn detect() -> Kernel {
        Kernel::ALL
            .into_iter()
            .rev()
            .find(|k| k.available())
            .unwrap_or(Kernel::Portable)
    }

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }
}

/// Generates the multiversioned entry points of one generic function: a portable one and, on
/// x86-64, `#[target_feature]` builds that are only called after [`Kernel::available`] said yes.
/// `= f;` calls `f::<LANES>` in every build; `= portable, simd;` names the instance of the
/// portable build and that of the SIMD builds (the Monte Carlo's fused multiply-adds).
macro_rules! multiversion {
    ($(#[$doc:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty = $generic:ident;) => {
        $crate::fast::kernel::multiversion! {
            $(#[$doc])* $vis fn $name($($arg: $ty),*) -> $ret = $generic::<LANES>, $generic::<LANES>;
        }
    };
    ($(#[$doc:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty = $portable:expr, $simd:expr;) => {
        $(#[$doc])*
        $vis fn $name(kernel: Kernel, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            mod builds {
                use super::*;
                #[target_feature(enable = "avx2,fma")]
                pub fn avx2($($arg: $ty),*) -> $ret {
                    ($simd)($($arg),*)
                }
                #[target_feature(enable = "avx512f,fma")]
                pub fn avx512($($arg: $ty),*) -> $ret {
                    ($simd)($($arg),*)
                }
            }
            match kernel {
                #[cfg(target_arch = "x86_64")]
                Kernel::Avx2 if kernel.available() => {
                    // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only
                    // requirement of a `#[target_feature(enable = "avx2,fma")]` function.
                    unsafe { builds::avx2($($arg),*) }
                }
                #[cfg(target_arch = "x86_64")]
                Kernel::Avx512 if kernel.available() => {
                    // SAFETY: the CPU supports AVX-512F and FMA (checked just above), the only
                    // requirement of a `#[target_feature(enable = "avx512f,fma")]` function.
                    unsafe { builds::avx512($($arg),*) }
                }
                _ => ($portable)($($arg),*),
            }
        }
    };
}

pub(crate) use multiversion;

multiversion! {
    /// The census of one design (its geometry and region points) with the given build (the
    /// portable one where the CPU cannot run it); `t` is scratch space for the region.
    pub fn census(g: &FlatGeometry, t: &mut RegionTables, points: &[V3]) -> GeafResult = census_generic::<LANES, false>, census_generic::<LANES, false>;
}

multiversion! {
    /// [`census`] keeping the sliders' travels in `t` for the link rule
    /// ([`RegionTables::travel`]); storing them costs the census about 6 % (criterion
    /// `kernels/census`), so the fast engine asks for them only where the link rule may run.
    pub fn census_keeping_travel(g: &FlatGeometry, t: &mut RegionTables, points: &[V3]) -> GeafResult = census_generic::<LANES, true>, census_generic::<LANES, true>;
}

multiversion! {
    /// EAF at arbitrary poses (OC, rows of R) of one design with the given build (the portable
    /// one where the CPU cannot run it).
    pub fn eval_poses(g: &FlatGeometry, poses: &[(V3, [V3; 3])], out: &mut [PoseEval]) -> () = poses_generic;
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Rows like G's: unit force parts n_i in random directions, moment parts b_i x n_i with
    /// |b_i| up to `reach`.
    fn random_plucker(rng: &mut Xoshiro256PlusPlus, reach: f64) -> [[f64; 6]; 6] {
        std::array::from_fn(|_| {
            let v: V3 = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = v.map(|x| x / dot(&v, &v).sqrt());
            let b: V3 = std::array::from_fn(|_| rng.random_range(-reach..reach));
            let w = cross(&b, &n);
            [n[0], n[1], n[2], w[0], w[1], w[2]]
        })
    }

    /// ||m||_F ||m^-1||_F (Gauss-Jordan).
    fn kappa_f(m: &[[f64; 6]; 6]) -> f64 {
        let inv2 = super::super::inverse_frobenius2(m).expect("regular");
        (m.iter().flatten().map(|x| x * x).sum::<f64>() * inv2).sqrt()
    }

    /// The Schur determinant equals the pivoting elimination's wherever it is trusted, to
    /// 1e-11 relative or 1e-15 kappa_F (the rounding both carry on ill-conditioned matrices),
    /// on G-like matrices with random link directions, and is trusted on most of them.
    #[test]
    fn schur_determinant_equals_the_pivoting_one() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut trusted_count = 0;
        for k in 0..10_000 {
            let m = random_plucker(&mut rng, 700.0);
            let det = super::super::det6(&mut m.clone()).abs();
            let (inv, trusted) = abs_inv_det6(&m);
            if !trusted {
                continue;
            }
            trusted_count += 1;
            let kappa_f = kappa_f(&m);
            let err = (inv * det - 1.0).abs();
            assert!(
                err < 1e-11f64.max(1e-15 * kappa_f),
                "matrix {k}: 1/|det| {inv:e} vs |det| {det:e}, {err:e}, kappa_F {kappa_f:e}"
            );
        }
        assert!(trusted_count > 9_000, "{trusted_count} trusted of 10000");
    }

    /// The block inverse's Frobenius norm equals Gauss-Jordan's (to 1e-14 kappa_F relative, the
    /// rounding both carry) wherever the Schur determinant is trusted, and is None elsewhere.
    #[test]
    fn schur_inverse_norm_equals_gauss_jordan() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut some = 0;
        for k in 0..10_000 {
            let m = random_plucker(&mut rng, 700.0);
            let want = super::super::inverse_frobenius2(&m).expect("regular");
            match schur_inverse_frobenius2(&m) {
                Some(got) => {
                    some += 1;
                    let kappa_f = kappa_f(&m);
                    assert!(
                        (got / want - 1.0).abs() < 1e-14 * kappa_f.max(100.0),
                        "matrix {k}: {got:e} vs {want:e}, kappa_F {kappa_f:e}"
                    );
                }
                None => assert!(
                    !abs_inv_det6(&m).1,
                    "matrix {k}: trusted but no block inverse"
                ),
            }
        }
        assert!(some > 9_000, "{some} block inverses of 10000");
    }

    #[test]
    fn near_singular_force_blocks_are_not_trusted() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        // A zero column: det A = 0.
        let mut m = random_plucker(&mut rng, 100.0);
        for r in m.iter_mut() {
            r[1] = 0.0;
        }
        assert!(!abs_inv_det6(&m).1);
        // n_4 nearly in the plane of n_0 and n_2.
        let mut m = random_plucker(&mut rng, 100.0);
        let (r0, r2) = (m[0], m[2]);
        for (c, x) in m[4][..3].iter_mut().enumerate() {
            *x = 0.6 * r0[c] - 0.8 * r2[c] + 1e-3;
        }
        let (_, trusted) = abs_inv_det6(&m);
        let (a0, a1, a2) = (
            [m[0][0], m[0][1], m[0][2]],
            [m[2][0], m[2][1], m[2][2]],
            [m[4][0], m[4][1], m[4][2]],
        );
        assert!(dot(&a0, &cross(&a1, &a2)).abs() < PIVOT_BLOCK_MIN && !trusted);
    }

    #[test]
    fn lanes_and_pose_evals_convert_both_ways() {
        let e = |status, in_stroke, eaf, stroke_excess| PoseEval {
            status,
            in_stroke,
            eaf,
            stroke_excess,
        };
        for p in [
            e(PoseStatus::Ok, true, 2.5, 0.0),
            e(PoseStatus::OutOfStroke, false, 2.5, 3.0),
            e(PoseStatus::Singular, true, f64::INFINITY, 0.0),
            e(PoseStatus::Singular, false, f64::INFINITY, 3.0),
            super::super::UNREACHABLE,
        ] {
            assert_eq!(Lane::from_pose_eval(&p).pose_eval(), p);
        }
    }
}
