//! The constant-orientation status kernel behind [`super::FastEngine`]'s
//! [`crate::engine::Engine::position_statuses`]: the status of one design at every point of a
//! [`PositionGrid`] at one orientation, without the EAF.
//!
//! What the workspace needs per point is the status only (MODEL.md, Workspace): the six loop
//! discriminants, lambda_i and the stroke test, and, for every reachable point (the singular
//! verdict outranks the stroke test), the unit-free singularity verdict. So, compared with the
//! general pose kernel ([`super::kernel`]):
//!
//! * the platform joints are rotated once per call (R B'_i is the same at every point), and no
//!   pose, rotation or EAF is built per point;
//! * along a grid row only x changes: the y and z parts of d_i = OC + R B'_i - A_i,0 are row
//!   constants, x is a lane index;
//! * a batch of [`LANES`] neighbouring points of a row first gets its discriminants only; when
//!   no lane is reachable (about 40 % of the paper designs' boxes) the batch is done;
//! * otherwise every lane runs the pose kernel's arithmetic in structure-of-arrays form (each
//!   operation a loop over the lanes, which LLVM vectorises): the same expressions in the same
//!   order as [`super::kernel::eval_lane`] (so the statuses are bit-identical to
//!   [`super::FastEngine`]'s `eaf_grid` at those poses), the division-free determinant of
//!   [`super::kernel::abs_inv_det6`], the bounds of [`crate::error_model::bound_flags`] on the
//!   length-scaled G, and the scalar [`super::eval_pose_pivoting`] (an SVD behind it) for the
//!   rare lanes the bounds cannot decide or the division-free determinant cannot be trusted.
//!   The numerator of EAF is never formed.
//!
//! Built three times like the pose kernel ([`Kernel`]: portable, AVX2+FMA, AVX-512 through
//! `#[target_feature]`); Rust never contracts or reorders floating-point operations, so all
//! builds give the same statuses.

use super::kernel::{Kernel, LANES, SCALE_RANGE};
use super::{eval_pose_pivoting, mat_vec, FlatGeometry, V3};
use crate::accuracy::PoseStatus;
use crate::design::Design;
use crate::engine::PositionGrid;
use crate::error_model::{bound_flags, SINGULAR_COS};
use crate::kinematics::Pose;
use crate::math::{Vec3, CHAINS};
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

/// `if c { a } else { b }`, a select across lanes.
#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// R B'_i at the orientation `angles` (rad), computed as the fast engine's `eaf_grid` does at
/// each pose (rows of [`Pose::rotation`], [`mat_vec`]).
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
        codes
            .par_chunks_mut(rows * nx)
            .enumerate()
            .for_each(|(t, out)| grid_rows(kernel, &g, &rb, grid, t * rows, out));
    }
    codes.into_iter().map(status_of).collect()
}

/// The status codes of the rows `first_row ..` of `grid` (row r: iy = r % n[1], iz = r / n[1])
/// into `out` (whole rows), in batches of `N` points.
#[inline(always)]
fn rows_generic<const N: usize>(
    g: &FlatGeometry,
    rb: &[V3; CHAINS],
    grid: &PositionGrid,
    first_row: usize,
    out: &mut [u8],
) {
    let nx = grid.n[0];
    let ny = grid.n[1];
    // The row's x coordinates, the same in every row; lanes past the row's end repeat its
    // last point.
    let batches = nx.div_ceil(N);
    let xs: Vec<f64> = (0..batches * N)
        .map(|ix| grid.coordinate(0, ix.min(nx - 1)))
        .collect();
    for (r, row) in out.chunks_exact_mut(nx).enumerate() {
        let r = first_row + r;
        let y = grid.coordinate(1, r % ny);
        let z = grid.coordinate(2, r / ny);
        // d_i's y and z parts, row constants (the expressions of `kernel::chain`).
        let d12: [[f64; 2]; CHAINS] =
            std::array::from_fn(|i| [y + rb[i][1] - g.a0[i][1], z + rb[i][2] - g.a0[i][2]]);
        for (o, x) in row.chunks_mut(N).zip(xs.chunks_exact(N)) {
            let x: &[f64; N] = x.try_into().expect("a whole batch");
            let codes = batch::<N>(g, rb, &d12, x, y, z);
            for (o, c) in o.iter_mut().zip(codes) {
                *o = c as u8;
            }
        }
    }
}

/// `if c { a } else { b }` on integer lanes.
#[inline(always)]
fn sel_u(c: bool, a: u64, b: u64) -> u64 {
    if c {
        a
    } else {
        b
    }
}

/// The status codes of N points (x[j], y, z) of one row (`d12`: the y and z parts of d_i):
/// the reachability pass, then, if some lane is reachable, the pose kernel's arithmetic on
/// every lane. Masks are kept as f64 or u64 lanes, so every loop vectorises.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes indexed side by side, as in the pose kernel
fn batch<const N: usize>(
    g: &FlatGeometry,
    rb: &[V3; CHAINS],
    d12: &[[f64; 2]; CHAINS],
    x: &[f64; N],
    y: f64,
    z: f64,
) -> [u64; N] {
    let l2 = g.l * g.l;
    // 1 where some chain has no real root.
    let mut unreachable = [0.0f64; N];
    for i in 0..CHAINS {
        let a = &g.a[i];
        let [d1, d2] = d12[i];
        for j in 0..N {
            let d0 = x[j] + rb[i][0] - g.a0[i][0];
            let ad = a[0] * d0 + a[1] * d1 + a[2] * d2;
            let disc = ad * ad - (d0 * d0 + d1 * d1 + d2 * d2) + l2;
            unreachable[j] = sel(disc >= 0.0, unreachable[j], 1.0);
        }
    }
    if unreachable.iter().all(|&u| u != 0.0) {
        return [UNREACHABLE as u64; N];
    }

    // Every lane: inverse kinematics and the rows [n_i, (R B'_i) x n_i] of G.
    let inv_l = 1.0 / g.l;
    let mut m = [[[0.0f64; N]; 6]; 6];
    let mut excess = [0.0f64; N];
    let mut min_c = [f64::INFINITY; N];
    let mut nn = [0.0f64; N];
    let mut ww = [0.0f64; N];
    for i in 0..CHAINS {
        let a = &g.a[i];
        let b = &rb[i];
        let [d1, d2] = d12[i];
        let row = &mut m[i];
        for j in 0..N {
            let d0 = x[j] + b[0] - g.a0[i][0];
            let ad = a[0] * d0 + a[1] * d1 + a[2] * d2;
            let disc = ad * ad - (d0 * d0 + d1 * d1 + d2 * d2) + l2;
            let lambda = ad - sel(disc >= 0.0, disc, 0.0).sqrt();
            let e = sel(-lambda > excess[j], -lambda, excess[j]);
            let over = lambda - g.lambda_max;
            excess[j] = sel(over > e, over, e);
            let n = [
                (d0 - lambda * a[0]) * inv_l,
                (d1 - lambda * a[1]) * inv_l,
                (d2 - lambda * a[2]) * inv_l,
            ];
            let c = (a[0] * n[0] + a[1] * n[1] + a[2] * n[2]).abs();
            min_c[j] = sel(c < min_c[j], c, min_c[j]);
            let w = [
                b[1] * n[2] - b[2] * n[1],
                b[2] * n[0] - b[0] * n[2],
                b[0] * n[1] - b[1] * n[0],
            ];
            nn[j] += n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
            ww[j] += w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
            row[0][j] = n[0];
            row[1][j] = n[1];
            row[2][j] = n[2];
            row[3][j] = w[0];
            row[4][j] = w[1];
            row[5][j] = w[2];
        }
    }

    // 1/|det G| by the pose kernel's division-free elimination, lane by lane.
    let p0 = elim_step::<N, 0>(&mut m);
    let p1 = elim_step::<N, 1>(&mut m);
    let p2 = elim_step::<N, 2>(&mut m);
    let p3 = elim_step::<N, 3>(&mut m);
    elim_step::<N, 4>(&mut m);

    let len = g.platform_length;
    let mut codes = [0u64; N];
    let mut recompute = [0u64; N];
    for j in 0..N {
        let s2 = p0[j] * p1[j];
        let s3 = s2 * p2[j];
        let scale = (p0[j] * s2 * s3 * (s3 * p3[j])).abs();
        let trusted = scale >= SCALE_RANGE.0 && scale <= SCALE_RANGE.1;
        let inv_det = (scale / m[5][5][j]).abs();
        let (bound_regular, bound_singular) =
            bound_flags(nn[j] + ww[j] / (len * len), inv_det * (len * len * len));
        let type1 = !(min_c[j] >= SINGULAR_COS);
        let singular = type1 || bound_singular;
        let undecided = !type1 && !bound_regular && !bound_singular;
        let in_stroke = excess[j] <= 0.0;
        let reach = unreachable[j] == 0.0;
        let status = sel_u(
            singular,
            SINGULAR as u64,
            sel_u(in_stroke, OK as u64, OUT_OF_STROKE as u64),
        );
        codes[j] = sel_u(reach, status, UNREACHABLE as u64);
        recompute[j] = (reach && (!trusted || undecided)) as u64;
    }
    // The rare lanes the bounds or the division-free determinant leave open.
    if recompute.iter().any(|&r| r != 0) {
        for j in 0..N {
            if recompute[j] != 0 {
                codes[j] = eval_pose_pivoting(g, &[x[j], y, z], rb).status.code() as u64;
            }
        }
    }
    codes
}

/// One step of [`super::kernel::abs_inv_det6`]'s division-free elimination at column `K`, on
/// every lane: the same tournament of conditional swaps (each row below against the current
/// row K, decided on column K) and the same row update `p row_r - m[r][K] row_K`. Returns the
/// pivots.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // m[r][c] and m[K][c] side by side, as in the maths
fn elim_step<const N: usize, const K: usize>(m: &mut [[[f64; N]; 6]; 6]) -> [f64; N] {
    for r in K + 1..6 {
        // 1 where row r takes the pivot position (an f64 mask: bool lanes do not vectorise).
        let mut swap = [0.0f64; N];
        for j in 0..N {
            swap[j] = sel(m[r][K][j].abs() > m[K][K][j].abs(), 1.0, 0.0);
        }
        for c in K..6 {
            for j in 0..N {
                let s = swap[j] != 0.0;
                let (top, row) = (m[K][c][j], m[r][c][j]);
                m[K][c][j] = sel(s, row, top);
                m[r][c][j] = sel(s, top, row);
            }
        }
    }
    let p = m[K][K];
    for r in K + 1..6 {
        let f = m[r][K];
        for c in K + 1..6 {
            for j in 0..N {
                m[r][c][j] = p[j] * m[r][c][j] - f[j] * m[K][c][j];
            }
        }
    }
    p
}

/// [`rows_generic`] with the given build (the portable one where the CPU cannot run it).
fn grid_rows(
    kernel: Kernel,
    g: &FlatGeometry,
    rb: &[V3; CHAINS],
    grid: &PositionGrid,
    first_row: usize,
    out: &mut [u8],
) {
    #[cfg(target_arch = "x86_64")]
    mod builds {
        use super::*;
        #[target_feature(enable = "avx2,fma")]
        pub fn avx2(
            g: &FlatGeometry,
            rb: &[V3; CHAINS],
            grid: &PositionGrid,
            first_row: usize,
            out: &mut [u8],
        ) {
            rows_generic::<LANES>(g, rb, grid, first_row, out)
        }
        #[target_feature(enable = "avx512f")]
        pub fn avx512(
            g: &FlatGeometry,
            rb: &[V3; CHAINS],
            grid: &PositionGrid,
            first_row: usize,
            out: &mut [u8],
        ) {
            rows_generic::<LANES>(g, rb, grid, first_row, out)
        }
    }
    match kernel {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 if kernel.available() => {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only requirement
            // of a `#[target_feature(enable = "avx2,fma")]` function.
            unsafe { builds::avx2(g, rb, grid, first_row, out) }
        }
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 if kernel.available() => {
            // SAFETY: the CPU supports AVX-512F (checked just above), the only requirement of
            // a `#[target_feature(enable = "avx512f")]` function.
            unsafe { builds::avx512(g, rb, grid, first_row, out) }
        }
        _ => rows_generic::<LANES>(g, rb, grid, first_row, out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;

    /// The kernel against the fast engine's `eaf_grid` at the same poses, every build, on a
    /// grid over the paper designs' boxes (odd sizes: partial batches at the row ends).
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
                    let want: Vec<PoseStatus> = e
                        .eaf_grid(&[d], &poses)
                        .unwrap()
                        .iter()
                        .map(|v| v.status)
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
