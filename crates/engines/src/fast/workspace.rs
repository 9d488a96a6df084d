//! The constant-orientation status kernel behind [`super::FastEngine`]'s
//! [`crate::engine::Engine::position_statuses`]: the status of one design at every point of a
//! [`PositionGrid`] at one orientation, without the EAF.
//!
//! What the workspace needs per point is the status only (docs/model.md, Workspace), in the
//! workspace's order of verdicts ([`PoseStatus::at_position`]: reach, stroke, singularity): the
//! six loop discriminants, lambda_i and the stroke test, and, only for a point within stroke,
//! the unit-free singularity verdict. So, compared with the general pose kernel
//! ([`super::kernel`]):
//!
//! * the platform joints are rotated once per call (R B'_i is the same at every point), and no
//!   pose, rotation or EAF is built per point;
//! * along a grid row only x changes: d_i's x part, a_i0 times it and its square are tabled
//!   once per task for every batch of x, the y and z terms of a.d and |d|^2 once per row, so a
//!   discriminant costs seven operations and is still summed in the reference's order;
//! * a batch of [`WIDTH`] neighbouring points of a row first gets its discriminants only; when
//!   no lane is reachable (about 40 % of the paper designs' boxes) the batch is done;
//! * then lambda_i and the stroke test; when no reachable lane is within stroke (most of the
//!   rest: 80-87 % of the reachable points of the paper designs' boxes are out of stroke)
//!   the batch is done;
//! * otherwise every lane gets the rows [n_i, (R B'_i) x n_i] of G and |det G| by the
//!   Schur complement of the three links n_0, n_2, n_4 (`abs_det6`, about 160 operations; the
//!   Laplace expansion `det6` where those three are nearly coplanar), all in [`F8`] lane
//!   values (one AVX-512 register per quantity), then the bounds of
//!   [`hsm_model::error_model::bound_flags`] on the length-scaled G, and the scalar
//!   [`super::eval_pose_pivoting`] (an SVD behind it) for the rare lanes the bounds cannot
//!   decide. The numerator of EAF is never formed.
//!
//! The statuses equal the reference's and the pose kernel's at the same poses, boundaries
//! included (the conformance suite straddles every status change with points 1e-6 mm apart):
//! the discriminant and lambda_i are computed with the reference's expressions in its order,
//! and the singularity bounds are decided with a 1 % margin
//! ([`hsm_model::error_model::BOUND_MARGIN`]) that no determinant's rounding comes near, the
//! undecided lanes going to the same exact path.
//!
//! Built three times like the pose kernel ([`Kernel`]: portable, AVX2+FMA, AVX-512 through
//! `#[target_feature]`); Rust never contracts or reorders floating-point operations, so all
//! builds give bit-identical statuses.

use super::kernel::Kernel;
use super::lanes::{F8, M8, WIDTH};
use super::{eval_pose_pivoting, mat_vec, FlatGeometry, V3};
use crate::engine::PositionGrid;
use hsm_model::accuracy::PoseStatus;
use hsm_model::design::Design;
use hsm_model::error_model::{bound_flags, SINGULAR_COS};
use hsm_model::kinematics::Pose;
use hsm_model::math::{Vec3, CHAINS};
use rayon::prelude::*;

/// Points per rayon task (whole rows; a row is never split).
const POINTS_PER_TASK: usize = 4096;

/// Status codes in the kernel's output (those of [`PoseStatus::code`]).
const OK: u8 = 0;
const OUT_OF_STROKE: u8 = 1;
const UNREACHABLE: u8 = 2;
const SINGULAR: u8 = 3;

fn status_of(code: u8) -> PoseStatus {
    match code {
        OK => PoseStatus::Ok,
        OUT_OF_STROKE => PoseStatus::OutOfStroke,
        SINGULAR => PoseStatus::Singular,
        _ => PoseStatus::Unreachable,
    }
}

/// R B'_i at the orientation `angles` (rad), computed as the fast engine's `eaf_grid` does at
/// each pose (rows of [`Pose::rotation`], `mat_vec`).
pub fn rotated_joints(g: &FlatGeometry, angles: &Vec3) -> [V3; CHAINS] {
    let r = Pose {
        position: Vec3::zeros(),
        angles: *angles,
    }
    .rotation();
    let rows = [
        [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
        [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
        [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
    ];
    g.bp.each_ref().map(|b| mat_vec(&rows, b))
}

/// The statuses of `design` at every point of `grid` (grid order) at `angles`, with the given
/// kernel build, the rows shared out over rayon's current pool.
pub fn position_statuses(
    kernel: Kernel,
    design: &Design,
    angles: &Vec3,
    grid: &PositionGrid,
) -> Vec<PoseStatus> {
    let g = FlatGeometry::new(design);
    let rb = rotated_joints(&g, angles);
    let nx = grid.n[0];
    let mut codes = vec![UNREACHABLE; grid.len()];
    if let Some(rows) = POINTS_PER_TASK.checked_div(nx) {
        let rows = rows.max(1);
        let columns = Columns::new(&g, &rb, grid);
        codes
            .par_chunks_mut(rows * nx)
            .enumerate()
            .for_each(|(t, out)| grid_rows(kernel, &g, &rb, grid, &columns, t * rows, out));
    }
    codes.into_iter().map(status_of).collect()
}

/// The 3x3 minors of rows (r0, r1, r2), one per column triple a < b < c in lexicographic order:
/// the 15 2x2 minors of rows r0, r1 (pairs in lexicographic order), then each 3x3 expanded
/// along r2. Written out so every index is a constant.
#[inline(always)]
fn minors3(r0: &[F8; 6], r1: &[F8; 6], r2: &[F8; 6]) -> [F8; 20] {
    macro_rules! m2 {
        ($a:literal, $b:literal) => {
            r0[$a] * r1[$b] - r0[$b] * r1[$a]
        };
    }
    let m2 = [
        m2!(0, 1),
        m2!(0, 2),
        m2!(0, 3),
        m2!(0, 4),
        m2!(0, 5),
        m2!(1, 2),
        m2!(1, 3),
        m2!(1, 4),
        m2!(1, 5),
        m2!(2, 3),
        m2!(2, 4),
        m2!(2, 5),
        m2!(3, 4),
        m2!(3, 5),
        m2!(4, 5),
    ];
    // (a, b, c, pair(b, c), pair(a, c), pair(a, b))
    macro_rules! m3 {
        ($a:literal, $b:literal, $c:literal, $bc:literal, $ac:literal, $ab:literal) => {
            r2[$a] * m2[$bc] - r2[$b] * m2[$ac] + r2[$c] * m2[$ab]
        };
    }
    [
        m3!(0, 1, 2, 5, 1, 0),
        m3!(0, 1, 3, 6, 2, 0),
        m3!(0, 1, 4, 7, 3, 0),
        m3!(0, 1, 5, 8, 4, 0),
        m3!(0, 2, 3, 9, 2, 1),
        m3!(0, 2, 4, 10, 3, 1),
        m3!(0, 2, 5, 11, 4, 1),
        m3!(0, 3, 4, 12, 3, 2),
        m3!(0, 3, 5, 13, 4, 2),
        m3!(0, 4, 5, 14, 4, 3),
        m3!(1, 2, 3, 9, 6, 5),
        m3!(1, 2, 4, 10, 7, 5),
        m3!(1, 2, 5, 11, 8, 5),
        m3!(1, 3, 4, 12, 7, 6),
        m3!(1, 3, 5, 13, 8, 6),
        m3!(1, 4, 5, 14, 8, 7),
        m3!(2, 3, 4, 12, 10, 9),
        m3!(2, 3, 5, 13, 11, 9),
        m3!(2, 4, 5, 14, 11, 10),
        m3!(3, 4, 5, 14, 13, 12),
    ]
}

/// det of the 6x6 matrix with rows `m` by the Laplace expansion along rows 0-2: the sum over
/// the 20 column triples S of (-1)^(sum S + 1) det(rows 0-2, S) det(rows 3-5, complement of S)
/// (in lexicographic order the complement of triple k is triple 19 - k). About 330
/// multiplications and additions, no division, no pivot, no select: every lane does the same
/// work. The rows of G hold unit vectors n_i and moments of bounded size, so no term can
/// overflow, and the rounding error relative to |det| is of the order of the unit roundoff
/// times the condition number, far inside [`hsm_model::error_model::BOUND_MARGIN`] wherever the
/// bounds decide (the rest goes to the exact path).
#[inline(always)]
fn det6(m: &[[F8; 6]; 6]) -> F8 {
    let top = minors3(&m[0], &m[1], &m[2]);
    let bottom = minors3(&m[3], &m[4], &m[5]);
    top[0] * bottom[19] - top[1] * bottom[18] + top[2] * bottom[17] - top[3] * bottom[16]
        + top[4] * bottom[15]
        - top[5] * bottom[14]
        + top[6] * bottom[13]
        + top[7] * bottom[12]
        - top[8] * bottom[11]
        + top[9] * bottom[10]
        - top[10] * bottom[9]
        + top[11] * bottom[8]
        - top[12] * bottom[7]
        - top[13] * bottom[6]
        + top[14] * bottom[5]
        - top[15] * bottom[4]
        + top[16] * bottom[3]
        - top[17] * bottom[2]
        + top[18] * bottom[1]
        - top[19] * bottom[0]
}

/// Smallest |det| of the three unit link vectors n_0, n_2, n_4 for which [`abs_det6`] takes the
/// Schur complement: with |det A| at least this, A's condition number is at most a few hundred
/// and the complement's rounding stays far inside the verdict's margin.
const SCHUR_MIN_DET: f64 = 1e-2;

/// Cross product of two lane vectors.
#[inline(always)]
fn cross(a: &[F8; 3], b: &[F8; 3]) -> [F8; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Dot product of two lane vectors.
#[inline(always)]
fn dot3(a: &[F8; 3], b: &[F8; 3]) -> F8 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// |det| of the 6x6 matrix with rows `m` (rows [n_i, w_i] of G), about 160 operations instead
/// of [`det6`]'s 330 where it is safe. The rows reordered as (0, 2, 4 | 1, 3, 5), one chain of
/// each rail pair first, make G = [[A, B], [C, D]] with A the unit vectors n_0, n_2, n_4; with
/// delta = det A and adj A = [n_2 x n_4 | n_4 x n_0 | n_0 x n_2] (columns),
/// `det G = +-det(delta D - C adj(A) B) / delta^2` (the Schur complement D - C A^-1 B scaled by
/// delta). Where some lane in `lanes` has |delta| < [`SCHUR_MIN_DET`] (three links nearly in a
/// plane), the whole batch takes the Laplace expansion [`det6`] instead.
#[inline(always)]
fn abs_det6(m: &[[F8; 6]; 6], lanes: M8) -> F8 {
    let n = |i: usize| [m[i][0], m[i][1], m[i][2]];
    let w = |i: usize| [m[i][3], m[i][4], m[i][5]];
    let (r0, r1, r2) = (n(0), n(2), n(4));
    let adj = [cross(&r1, &r2), cross(&r2, &r0), cross(&r0, &r1)];
    let delta = dot3(&r0, &adj[0]);
    if delta.abs().lt(F8::splat(SCHUR_MIN_DET)).and(lanes).any() {
        return det6(m).abs();
    }
    let b = [w(0), w(2), w(4)];
    let mut s = [[F8::splat(0.0); 3]; 3];
    for (si, row) in s.iter_mut().zip([1, 3, 5]) {
        let (c, d) = (n(row), w(row));
        // row of C adj(A), then times B
        let ca = [dot3(&c, &adj[0]), dot3(&c, &adj[1]), dot3(&c, &adj[2])];
        for k in 0..3 {
            si[k] = delta * d[k] - (ca[0] * b[0][k] + ca[1] * b[1][k] + ca[2] * b[2][k]);
        }
    }
    let det_s = s[0][0] * (s[1][1] * s[2][2] - s[1][2] * s[2][1])
        - s[0][1] * (s[1][0] * s[2][2] - s[1][2] * s[2][0])
        + s[0][2] * (s[1][0] * s[2][1] - s[1][1] * s[2][0]);
    det_s.abs() * (delta * delta).recip()
}

/// What a row of the grid shares per chain: d_i's y and z parts and their products in a.d
/// and |d|^2.
#[derive(Clone, Copy)]
struct RowChain {
    d1: F8,
    d2: F8,
    /// a1 d1 and a2 d2
    ad1: F8,
    ad2: F8,
    /// d1^2 and d2^2
    d1d1: F8,
    d2d2: F8,
}

/// What every row shares per batch of x and chain: d_i's x part, a0 times it and its square.
#[derive(Clone, Copy)]
struct ColumnChain {
    d0: F8,
    ad0: F8,
    d0d0: F8,
}

/// The x coordinates of a grid's rows in batches of [`WIDTH`] (the same in every row; lanes
/// past the row's end repeat its last point) and their [`ColumnChain`]s: built once per call
/// and shared by every task (built per task, they cost about a tenth of the kernel's time).
struct Columns {
    xs: Vec<F8>,
    chains: Vec<[ColumnChain; CHAINS]>,
}

impl Columns {
    fn new(g: &FlatGeometry, rb: &[V3; CHAINS], grid: &PositionGrid) -> Columns {
        let nx = grid.n[0];
        let batches = nx.div_ceil(WIDTH);
        let mut xs = Vec::with_capacity(batches);
        let mut chains = Vec::with_capacity(batches);
        for b in 0..batches {
            let x = F8(std::array::from_fn(|j| {
                grid.coordinate(0, (b * WIDTH + j).min(nx - 1))
            }));
            xs.push(x);
            chains.push(std::array::from_fn(|i| {
                let d0 = x + F8::splat(rb[i][0] - g.a0[i][0]);
                ColumnChain {
                    d0,
                    ad0: F8::splat(g.a[i][0]) * d0,
                    d0d0: d0 * d0,
                }
            }));
        }
        Columns { xs, chains }
    }
}

/// The status codes of the rows `first_row ..` of `grid` (row r: iy = r % n[1], iz = r / n[1])
/// into `out` (whole rows), in batches of [`WIDTH`] points.
#[inline(always)]
fn rows_generic(
    g: &FlatGeometry,
    rb: &[V3; CHAINS],
    grid: &PositionGrid,
    columns: &Columns,
    first_row: usize,
    out: &mut [u8],
) {
    let nx = grid.n[0];
    let ny = grid.n[1];
    let (xs, columns) = (&columns.xs, &columns.chains);
    for (r, row) in out.chunks_exact_mut(nx).enumerate() {
        let r = first_row + r;
        let y = grid.coordinate(1, r % ny);
        let z = grid.coordinate(2, r / ny);
        let chains: [RowChain; CHAINS] = std::array::from_fn(|i| {
            let d1 = y + rb[i][1] - g.a0[i][1];
            let d2 = z + rb[i][2] - g.a0[i][2];
            RowChain {
                d1: F8::splat(d1),
                d2: F8::splat(d2),
                ad1: F8::splat(g.a[i][1] * d1),
                ad2: F8::splat(g.a[i][2] * d2),
                d1d1: F8::splat(d1 * d1),
                d2d2: F8::splat(d2 * d2),
            }
        });
        for ((o, col), x) in row.chunks_mut(WIDTH).zip(columns).zip(xs) {
            let codes = batch(g, rb, &chains, col, x, y, z);
            // A whole batch as one fixed-size copy (a slice of run-time length is a memcpy
            // call).
            match <&mut [u8; WIDTH]>::try_from(&mut *o) {
                Ok(o) => *o = codes,
                Err(_) => o.copy_from_slice(&codes[..o.len()]),
            }
        }
    }
}

/// The status codes of [`WIDTH`] points (x[j], y, z) of one row: the six discriminants, and,
/// if some lane is reachable, every lane's inverse kinematics, rows [n_i, (R B'_i) x n_i] of G,
/// its determinant ([`det6`]) and the verdicts, with the scalar [`eval_pose_pivoting`] (an SVD
/// behind it) for the rare lanes the bounds cannot decide.
///
/// a.d and |d|^2 are summed in the reference's order from the tabled x terms and the row's y
/// and z terms, so the discriminant and lambda_i are the reference's own (reachability and
/// stroke verdicts identical to it even at a boundary). With |a_i| = 1, a.n = (a.d - lambda) /
/// l, and |n_i| = 1 (the loop closes), so the Frobenius norm of the length-scaled G is 6 + sum
/// |w_i|^2 / len^2.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes of several values side by side
fn batch(
    g: &FlatGeometry,
    rb: &[V3; CHAINS],
    chains: &[RowChain; CHAINS],
    col: &[ColumnChain; CHAINS],
    x: &F8,
    y: f64,
    z: f64,
) -> [u8; WIDTH] {
    let zero = F8::splat(0.0);
    let l2 = F8::splat(g.l * g.l);
    let mut ad = [zero; CHAINS];
    let mut disc = [zero; CHAINS];
    let mut reach = M8::splat(true);
    for i in 0..CHAINS {
        let (c, r) = (&col[i], &chains[i]);
        ad[i] = c.ad0 + r.ad1 + r.ad2;
        disc[i] = ad[i] * ad[i] - (c.d0d0 + r.d1d1 + r.d2d2) + l2;
        reach = reach.and(disc[i].ge(zero));
    }
    if !reach.any() {
        return [UNREACHABLE; WIDTH];
    }

    // lambda_i and the stroke verdict, then the singularity verdict only where it decides
    // the status: a point out of stroke is out of stroke whatever G is
    // ([`PoseStatus::at_position`]), and 80-87 % of the reachable points of the paper
    // designs' boxes are.
    let lambda_max = F8::splat(g.lambda_max);
    let mut lambda = [zero; CHAINS];
    let mut excess = zero;
    for i in 0..CHAINS {
        lambda[i] = ad[i] - disc[i].max(zero).sqrt();
        excess = excess.max(-lambda[i]).max(lambda[i] - lambda_max);
    }
    let in_stroke = excess.le(zero);
    let live = reach.and(in_stroke);
    let mut codes = [0u8; WIDTH];
    for j in 0..WIDTH {
        codes[j] = if !reach.test(j) {
            UNREACHABLE
        } else if !in_stroke.test(j) {
            OUT_OF_STROKE
        } else {
            OK
        };
    }
    if !live.any() {
        return codes;
    }

    let inv_l = F8::splat(1.0 / g.l);
    let mut m = [[zero; 6]; 6];
    let mut min_c = F8::splat(f64::INFINITY);
    let mut ww = zero;
    for i in 0..CHAINS {
        let a = g.a[i].map(F8::splat);
        let b = rb[i].map(F8::splat);
        let lambda = lambda[i];
        let n = [
            (col[i].d0 - lambda * a[0]) * inv_l,
            (chains[i].d1 - lambda * a[1]) * inv_l,
            (chains[i].d2 - lambda * a[2]) * inv_l,
        ];
        min_c = min_c.min(((ad[i] - lambda) * inv_l).abs());
        let w = [
            b[1] * n[2] - b[2] * n[1],
            b[2] * n[0] - b[0] * n[2],
            b[0] * n[1] - b[1] * n[0],
        ];
        ww = ww + (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        m[i] = [n[0], n[1], n[2], w[0], w[1], w[2]];
    }
    let inv_det = abs_det6(&m, live).recip();

    let len = g.platform_length;
    let frob2 = F8::splat(CHAINS as f64) + ww * F8::splat(1.0 / (len * len));
    let scaled = inv_det * F8::splat(len * len * len);
    let type1 = !min_c.ge(F8::splat(SINGULAR_COS));
    let mut recompute = false;
    for j in 0..WIDTH {
        if !live.test(j) {
            continue;
        }
        let (regular, bound_singular) = bound_flags(frob2.0[j], scaled.0[j]);
        if type1.test(j) || bound_singular {
            codes[j] = SINGULAR;
        }
        recompute |= !type1.test(j) && !regular && !bound_singular;
    }
    // The rare lanes the bounds leave open (in stroke: their pose status is the point's).
    if recompute {
        for j in 0..WIDTH {
            let (regular, bound_singular) = bound_flags(frob2.0[j], scaled.0[j]);
            if live.test(j) && !type1.test(j) && !regular && !bound_singular {
                codes[j] = eval_pose_pivoting(g, &[x.0[j], y, z], rb).status.code() as u8;
            }
        }
    }
    codes
}

super::kernel::multiversion! {
    /// [`rows_generic`] with the given build (the portable one where the CPU cannot run it).
    fn grid_rows(g: &FlatGeometry, rb: &[V3; CHAINS], grid: &PositionGrid, columns: &Columns, first_row: usize, out: &mut [u8]) -> () = rows_generic, rows_generic;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;

    /// A xorshift stream of uniforms in [-1, 1).
    fn uniform(mut s: u64) -> impl FnMut() -> f64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// [`det6`] against nalgebra's LU determinant on pseudo-random matrices (every lane a
    /// different one, some near singular): the signs and complements of the Laplace terms.
    #[test]
    fn laplace_determinant_equals_lu() {
        let mut next = uniform(0x2545_f491_4f6c_dd1du64);
        for trial in 0..50 {
            let mats: Vec<hsm_model::math::Mat6> = (0..WIDTH)
                .map(|j| {
                    let mut a = hsm_model::math::Mat6::from_fn(|_, _| next());
                    if (trial + j) % 5 == 0 {
                        // rank deficient up to 1e-9
                        let r = a.row(0) * 0.5 + a.row(1) * 2.0;
                        a.set_row(
                            5,
                            &(r + hsm_model::math::Mat6::from_fn(|_, _| next() * 1e-9).row(0)),
                        );
                    }
                    a
                })
                .collect();
            let m: [[F8; 6]; 6] = std::array::from_fn(|r| {
                std::array::from_fn(|c| F8(std::array::from_fn(|j| mats[j][(r, c)])))
            });
            let got = det6(&m);
            for (j, a) in mats.iter().enumerate() {
                let want = a.determinant();
                let scale: f64 = (0..6).map(|r| a.row(r).norm()).product();
                assert!(
                    (got.0[j] - want).abs() <= 1e-13 * scale,
                    "lane {j}: {} vs {want}",
                    got.0[j]
                );
            }
        }
    }

    /// [`abs_det6`] against nalgebra's LU determinant on matrices shaped like G (unit rows n_i,
    /// moments b_i x n_i), with lanes near singular and lanes where n_0, n_2, n_4 are nearly
    /// coplanar (the Laplace fallback).
    #[test]
    fn schur_determinant_equals_lu() {
        let mut next = uniform(0x9e37_79b9_7f4a_7c15u64);
        let unit = |v: [f64; 3]| {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            v.map(|x| x / l)
        };
        let mut fallbacks = 0;
        for trial in 0..200 {
            let mats: Vec<hsm_model::math::Mat6> = (0..WIDTH)
                .map(|j| {
                    let mut rows = [[0.0; 6]; 6];
                    for i in 0..6 {
                        let mut nv = unit([next(), next(), next() + 1.5]);
                        if trial % 7 == 0 && i == 4 {
                            // n_4 nearly in the plane of n_0 and n_2: the fallback
                            let (a, b) = (rows[0], rows[2]);
                            nv = unit(std::array::from_fn(|k| a[k] + b[k] + 1e-4 * next()));
                        }
                        let bv = [165.0 * next(), 165.0 * next(), 10.0 * next()];
                        let w = [
                            bv[1] * nv[2] - bv[2] * nv[1],
                            bv[2] * nv[0] - bv[0] * nv[2],
                            bv[0] * nv[1] - bv[1] * nv[0],
                        ];
                        rows[i] = [nv[0], nv[1], nv[2], w[0], w[1], w[2]];
                    }
                    if (trial + j) % 5 == 0 {
                        // row 5 nearly a combination of rows 1 and 3
                        rows[5] = std::array::from_fn(|k| {
                            0.3 * rows[1][k] + 0.7 * rows[3][k] + 1e-7 * next()
                        });
                    }
                    hsm_model::math::Mat6::from_fn(|r, c| rows[r][c])
                })
                .collect();
            let m: [[F8; 6]; 6] = std::array::from_fn(|r| {
                std::array::from_fn(|c| F8(std::array::from_fn(|j| mats[j][(r, c)])))
            });
            let delta_small = (0..WIDTH).any(|j| {
                let a = hsm_model::math::Mat3::from_fn(|r, c| mats[j][(2 * r, c)]);
                a.determinant().abs() < SCHUR_MIN_DET
            });
            fallbacks += delta_small as usize;
            let got = abs_det6(&m, M8::splat(true));
            for (j, a) in mats.iter().enumerate() {
                let want = a.determinant().abs();
                let scale: f64 = (0..6).map(|r| a.row(r).norm()).product();
                assert!(
                    (got.0[j] - want).abs() <= 1e-12 * scale,
                    "trial {trial} lane {j}: {} vs {want} (scale {scale})",
                    got.0[j]
                );
            }
        }
        assert!(fallbacks > 0 && fallbacks < 100, "{fallbacks} fallbacks");
    }

    /// The kernel against the fast engine's `eaf_grid` at the same poses, every build, on a
    /// grid over the paper designs' boxes (odd sizes: partial batches at the row ends), the
    /// pose statuses taken in the workspace's order ([`PoseStatus::at_position`], the stroke
    /// verdict from the f64 inverse kinematics).
    #[test]
    fn statuses_equal_the_pose_kernel_on_every_build() {
        for d in [Design::paper_initial(), Design::paper_optimum()] {
            for deg in [[0.0, 0.0, 0.0], [-15.0f64, 10.0, 30.0]] {
                let angles = Vec3::from_fn(|k, _| deg[k].to_radians());
                let grid = PositionGrid {
                    lo: [-900.0, -850.0, -1000.0],
                    step: [1800.0 / 37.0, 1700.0 / 29.0, 2600.0 / 23.0],
                    first: [0, 0, 0],
                    n: [37, 29, 23],
                };
                let poses: Vec<Pose> = (0..grid.len())
                    .map(|k| Pose {
                        position: grid.point(k),
                        angles,
                    })
                    .collect();
                for kernel in Kernel::available_kernels() {
                    let e = super::super::FastEngine::new().with_kernel(kernel).unwrap();
                    let geometry = hsm_model::geometry::Geometry::from_design(&d);
                    let want: Vec<PoseStatus> = e
                        .eaf_grid(&[d], &poses)
                        .unwrap()
                        .iter()
                        .zip(&poses)
                        .map(|(v, p)| {
                            let in_stroke = hsm_model::kinematics::inverse(&geometry, p)
                                .is_ok_and(|s| s.in_stroke);
                            v.status.at_position(in_stroke)
                        })
                        .collect();
                    let got = position_statuses(kernel, &d, &angles, &grid);
                    assert_eq!(got, want, "{} at {deg:?}", kernel.name());
                    for s in [
                        PoseStatus::Ok,
                        PoseStatus::OutOfStroke,
                        PoseStatus::Unreachable,
                    ] {
                        assert!(got.contains(&s), "{s:?} missing at {deg:?}");
                    }
                }
            }
        }
    }
}
