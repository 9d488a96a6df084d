//! The fast CPU engine: rayon over designs, the determinant shortcut
//! EAF = prod sqrt(c_i^2 + 3) / |det G| (see [`hsm_model::accuracy`]), and a batched SIMD kernel
//! ([`kernel`]) that evaluates [`kernel::LANES`] poses of a design at once, built for the best
//! vector ISA of the CPU at run time. f64 throughout, so it agrees with the reference to ~1e-12.
//!
//! Per design, [`Assessor`] builds the geometry once, rotates the platform joints by the
//! region's rotations (computed once per [`Engine::assess`] call, shared by all designs and all
//! region points) into reusable tables, and runs the kernel over them. It evaluates the
//! region's mirror half only ([`MIRROR_HALF`]: the centre and the four vertices below it in y,
//! the vertices counted twice at every rotation, the centre, its own image, at its half of the
//! rotations, [`centre_half_orientations`]), since every nominal design is symmetric about the
//! xz plane and the region is closed under that mirror: 18 + 4 x 27 poses stand for the 243,
//! for the census and for the link rule. [`eval_pose`] is the
//! kernel's arithmetic on a single pose (used for `eaf_pairs`); [`eval_pose_pivoting`] is the
//! ordinary elimination with partial pivoting and divisions ([`det6`]), the kernel's fallback
//! where its Schur determinant cannot be trusted; where only its singularity bounds
//! cannot decide, the lane's rows ([`chains`]) go to the second tier ([`svd_singular`]).
//!
//! The singularity verdict ([`singular_verdict`]) is the reference's
//! ([`hsm_model::error_model::is_singular`]): Type I when some |c_i| < SINGULAR_COS, Type II when the
//! condition number of G with its moment columns divided by the platform length exceeds
//! KAPPA_SINGULAR. The kernel decides it from det G and the Frobenius norm of the scaled G
//! ([`hsm_model::error_model::bound_flags`]) and hands the few poses those bounds leave open to the
//! scalar path, which takes an SVD.

use crate::engine::{
    append_task, check_pairs, Assessment, EafValue, Engine, PositionGrid, Precision,
};
use hsm_model::accuracy::{GeafResult, PoseStatus};
use hsm_model::collision::RegionLinkClearance;
use hsm_model::constraints::{static_violations_with, Measure, STATIC_MEASURES};
use hsm_model::design::{Design, Problem, RegionSpec};
use hsm_model::error::EngineError;
use hsm_model::error_model::{
    bound_verdict, condition_number, scaled_plucker_matrix, BoundVerdict, BOUND_MARGIN,
    KAPPA_SINGULAR, SINGULAR_COS,
};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::math::CHAINS;
use hsm_model::montecarlo::McReport;
use hsm_model::region::{
    centre_half_orientations, centre_height, mirror_half_points, region_pose_of_half, MIRROR_HALF,
};
use rayon::prelude::*;

pub mod exact;
#[cfg(feature = "internals")]
pub mod kernel;
#[cfg(not(feature = "internals"))]
mod kernel;
#[cfg(feature = "internals")]
pub mod lanes;
#[cfg(not(feature = "internals"))]
mod lanes;
#[cfg(feature = "internals")]
pub mod links;
#[cfg(not(feature = "internals"))]
mod links;
pub mod montecarlo;
pub mod workspace;

pub use kernel::{Kernel, RegionTables, LANES};
pub use links::{region_links, region_links_in, LinkScratch};

pub use hsm_model::math::V3;
use hsm_model::math::{cross, dot};

#[inline(always)]
fn mat_vec(r: &[V3; 3], v: &V3) -> V3 {
    [dot(&r[0], v), dot(&r[1], v), dot(&r[2], v)]
}

/// A design's geometry as flat arrays.
#[derive(Debug, Clone, Copy)]
pub struct FlatGeometry {
    pub a0: [V3; CHAINS],
    pub a: [V3; CHAINS],
    pub bp: [V3; CHAINS],
    pub l: f64,
    pub lambda_max: f64,
    /// The characteristic length of the singularity verdict: the RMS distance of the B'_i
    /// from their centroid (R_B for a nominal design; [`hsm_model::error_model::platform_length`]).
    pub platform_length: f64,
}

impl FlatGeometry {
    /// Flatten the nominal geometry of a design.
    pub fn new(d: &Design) -> FlatGeometry {
        FlatGeometry::from_geometry(&Geometry::from_design(d))
    }

    /// Flatten a geometry whose chains have equal link lengths (the nominal ones); the link
    /// length of chain 0 is used.
    pub fn from_geometry(g: &Geometry) -> FlatGeometry {
        let v = |x: &hsm_model::math::Vec3| [x.x, x.y, x.z];
        FlatGeometry {
            a0: g.a0.each_ref().map(v),
            a: g.a.each_ref().map(v),
            bp: g.bp.each_ref().map(v),
            l: g.l[0],
            lambda_max: g.lambda_max,
            platform_length: platform_length(&g.bp.each_ref().map(v)),
        }
    }
}

/// RMS distance of the points `bp` from their centroid.
pub fn platform_length(bp: &[V3; CHAINS]) -> f64 {
    let mut c = [0.0; 3];
    for b in bp {
        for (x, y) in c.iter_mut().zip(b) {
            *x += y;
        }
    }
    let c = c.map(|x| x / CHAINS as f64);
    let sum: f64 = bp
        .iter()
        .map(|b| {
            let d = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
            dot(&d, &d)
        })
        .sum();
    (sum / CHAINS as f64).sqrt()
}

/// The exact Type II verdict where the bounds cannot decide: the condition number of the rows
/// of G (`[n_i, w_i]`) with the moment columns divided by `length`, as the reference takes it
/// ([`scaled_plucker_matrix`]): by [`inverse_bound_verdict`] where it decides, else by the SVD.
pub fn svd_singular(rows: &[[f64; 6]; 6], length: f64) -> bool {
    let g = hsm_model::math::Mat6::from_fn(|i, k| rows[i][k]);
    let scaled = scaled_plucker_matrix(&g, length);
    match inverse_bound_verdict(&scaled) {
        BoundVerdict::Regular => false,
        BoundVerdict::Singular => true,
        BoundVerdict::Undecided => !(condition_number(&scaled) <= KAPPA_SINGULAR),
    }
}

/// Largest Frobenius condition number [`inverse_bound_verdict`] trusts on the singular side:
/// there the inverse's relative error, ~kappa * 1e-16, is still below 1e-3.
const INVERSE_TRUSTED_KAPPA: f64 = 1e13;

/// One Gauss-Jordan step of [`inverse_frobenius2`] at column `K` on `m` and the inverse being
/// built, `inv`: partial pivoting, the pivot row scaled to a unit pivot, column `K` cleared in
/// every other row. False where the pivot is zero or not finite.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // rows r and K side by side, as in the maths
fn gauss_jordan_step<const K: usize>(m: &mut [[f64; 6]; 6], inv: &mut [[f64; 6]; 6]) -> bool {
    let mut p = K;
    for r in K + 1..6 {
        if m[r][K].abs() > m[p][K].abs() {
            p = r;
        }
    }
    let pivot = m[p][K];
    if !(pivot != 0.0 && pivot.is_finite()) {
        return false;
    }
    m.swap(p, K);
    inv.swap(p, K);
    let ip = 1.0 / pivot;
    for c in K + 1..6 {
        m[K][c] *= ip;
    }
    for c in 0..6 {
        inv[K][c] *= ip;
    }
    let (mk, ik) = (m[K], inv[K]);
    for r in 0..6 {
        if r == K {
            continue;
        }
        let f = m[r][K];
        for c in K + 1..6 {
            m[r][c] -= f * mk[c];
        }
        for c in 0..6 {
            inv[r][c] -= f * ik[c];
        }
    }
    true
}

/// ||A^-1||_F^2 of a 6x6 matrix (rows), by Gauss-Jordan elimination with partial pivoting
/// (unrolled on arrays: a fraction of the time of the library's LU inverse, which the kernel's
/// rare open verdicts used to take); None where a pivot is zero or not finite.
pub fn inverse_frobenius2(a: &[[f64; 6]; 6]) -> Option<f64> {
    let mut m = *a;
    let mut inv = [[0.0f64; 6]; 6];
    for (k, row) in inv.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    let ok = gauss_jordan_step::<0>(&mut m, &mut inv)
        && gauss_jordan_step::<1>(&mut m, &mut inv)
        && gauss_jordan_step::<2>(&mut m, &mut inv)
        && gauss_jordan_step::<3>(&mut m, &mut inv)
        && gauss_jordan_step::<4>(&mut m, &mut inv)
        && gauss_jordan_step::<5>(&mut m, &mut inv);
    let s: f64 = inv.iter().flatten().map(|x| x * x).sum();
    (ok && s.is_finite()).then_some(s)
}

/// The second tier of the verdict, for the poses the determinant bounds leave open: kappa_F =
/// ||G|| ||G^-1|| in the Frobenius norm, G^-1 from the blocks of the kernel's Schur complement
/// ([`kernel::schur_inverse_frobenius2`]) where its force block is well conditioned, else by
/// Gauss-Jordan elimination with partial pivoting ([`inverse_frobenius2`]); either is a small
/// fraction of an SVD. Since
/// ||A||_2 <= ||A||_F <= sqrt(6) ||A||_2 for a 6 x 6 matrix,
/// `kappa_F / 6 <= kappa <= kappa_F`: regular when kappa_F clears [`KAPPA_SINGULAR`] by
/// [`BOUND_MARGIN`], singular when kappa_F / 6 exceeds it by the margin (and kappa_F is small
/// enough for the inverse to be accurate), else undecided (the SVD decides). The margin
/// absorbs the inverse's rounding (relative ~kappa * eps, at most ~1e-10 near the threshold).
pub fn inverse_bound_verdict(scaled: &hsm_model::math::Mat6) -> BoundVerdict {
    inverse_bound_verdict_of(&std::array::from_fn(|i| {
        std::array::from_fn(|k| scaled[(i, k)])
    }))
}

/// [`inverse_bound_verdict`] of a matrix given by its rows.
pub fn inverse_bound_verdict_of(scaled: &[[f64; 6]; 6]) -> BoundVerdict {
    let inv2 = kernel::schur_inverse_frobenius2(scaled).or_else(|| inverse_frobenius2(scaled));
    let Some(inv2) = inv2 else {
        return BoundVerdict::Undecided;
    };
    let norm2: f64 = scaled.iter().flatten().map(|x| x * x).sum();
    let kappa_f = (norm2 * inv2).sqrt();
    if !kappa_f.is_finite() {
        BoundVerdict::Undecided
    } else if kappa_f * BOUND_MARGIN <= KAPPA_SINGULAR {
        BoundVerdict::Regular
    } else if kappa_f / 6.0 > KAPPA_SINGULAR * BOUND_MARGIN && kappa_f < INVERSE_TRUSTED_KAPPA {
        BoundVerdict::Singular
    } else {
        BoundVerdict::Undecided
    }
}

/// The singularity verdict of the fast engines from what the elimination gives: min |c_i|, the
/// rows of G, 1/|det G| (unscaled) and the sums of |n_i|^2 and |w_i|^2. Type I first, then the
/// cheap condition-number bounds of [`hsm_model::error_model::bound_flags`] on the length-scaled G,
/// then (rarely) the SVD.
pub fn singular_verdict(
    g: &FlatGeometry,
    min_c: f64,
    rows: &[[f64; 6]; 6],
    inv_abs_det: f64,
    nn: f64,
    ww: f64,
) -> bool {
    if !(min_c >= SINGULAR_COS) {
        return true;
    }
    let len = g.platform_length;
    match bound_verdict(nn + ww / (len * len), inv_abs_det * (len * len * len)) {
        BoundVerdict::Regular => false,
        BoundVerdict::Singular => true,
        BoundVerdict::Undecided => svd_singular(rows, len),
    }
}

/// The result of one pose: status, EAF and the largest stroke excess (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEval {
    pub status: PoseStatus,
    pub in_stroke: bool,
    pub eaf: f64,
    pub stroke_excess: f64,
}

const UNREACHABLE: PoseEval = PoseEval {
    status: PoseStatus::Unreachable,
    in_stroke: false,
    eaf: f64::INFINITY,
    stroke_excess: 0.0,
};

/// One elimination step of [`det6`] at column `K`: branch-free pivot choice, row swap,
/// elimination below the pivot. Returns the pivot (negated when rows were swapped).
#[inline(always)]
fn elim_step<const K: usize>(m: &mut [[f64; 6]; 6]) -> f64 {
    let mut p = K;
    let mut best = m[K][K].abs();
    for (r, row) in m.iter().enumerate().skip(K + 1) {
        let v = row[K].abs();
        let better = v > best;
        best = if better { v } else { best };
        p = if better { r } else { p };
    }
    let sign = if p != K { -1.0 } else { 1.0 };
    m.swap(p, K);
    let pivot = m[K][K];
    let inv = if pivot != 0.0 { 1.0 / pivot } else { 0.0 };
    let pk = m[K];
    for row in m.iter_mut().skip(K + 1) {
        let f = row[K] * inv;
        for c in K + 1..6 {
            row[c] -= f * pk[c];
        }
    }
    sign * pivot
}

/// Determinant of a 6x6 matrix by Gaussian elimination with partial pivoting (unrolled).
#[inline(always)]
pub fn det6(m: &mut [[f64; 6]; 6]) -> f64 {
    elim_step::<0>(m)
        * elim_step::<1>(m)
        * elim_step::<2>(m)
        * elim_step::<3>(m)
        * elim_step::<4>(m)
        * m[5][5]
}

/// EAF at a pose given OC and the rotated platform joints R B'_i: the kernel's arithmetic
/// ([`kernel::eval_lane`], the Schur determinant) on one pose.
pub fn eval_pose(g: &FlatGeometry, oc: &V3, rb: &[V3; CHAINS]) -> PoseEval {
    let b = kernel::Batch::<1> {
        oc: oc.map(|x| [x]),
        rb: rb.map(|v| v.map(|x| [x])),
    };
    kernel::eval_batch(g, &b.lanes()).lane(0).pose_eval()
}

/// The inverse kinematics of one pose in scalar form, as the fallbacks need it.
#[derive(Debug, Clone, Copy)]
pub struct Chains {
    /// Rows `[n_i, w_i]` of G.
    pub rows: [[f64; 6]; 6],
    /// prod (c_i^2 + 3).
    pub num: f64,
    /// Sums of |n_i|^2 and of |w_i|^2.
    pub nn: f64,
    pub ww: f64,
    /// Smallest |c_i|.
    pub min_c: f64,
    /// Largest slider travel beyond [0, lambda_max] (negative or 0 when none).
    pub excess: f64,
}

/// The inverse kinematics and rows of G at a pose given OC and the rotated platform joints
/// R B'_i (None: some chain has no real root).
#[allow(clippy::needless_range_loop)] // chain i of every table, as in the maths
pub fn chains(g: &FlatGeometry, oc: &V3, rb: &[V3; CHAINS]) -> Option<Chains> {
    let mut out = Chains {
        rows: [[0.0; 6]; 6],
        num: 1.0,
        nn: 0.0,
        ww: 0.0,
        min_c: f64::INFINITY,
        excess: 0.0,
    };
    let l2 = g.l * g.l;
    let inv_l = 1.0 / g.l;
    for i in 0..CHAINS {
        let d = [
            oc[0] + rb[i][0] - g.a0[i][0],
            oc[1] + rb[i][1] - g.a0[i][1],
            oc[2] + rb[i][2] - g.a0[i][2],
        ];
        let a = &g.a[i];
        let ad = dot(a, &d);
        let disc = ad * ad - dot(&d, &d) + l2;
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let lambda = ad - disc.sqrt();
        out.excess = out.excess.max(-lambda).max(lambda - g.lambda_max);
        let n = [
            (d[0] - lambda * a[0]) * inv_l,
            (d[1] - lambda * a[1]) * inv_l,
            (d[2] - lambda * a[2]) * inv_l,
        ];
        let c = dot(a, &n);
        out.min_c = out.min_c.min(c.abs());
        out.num *= c * c + 3.0;
        let w = cross(&rb[i], &n); // n x (OC - B_i) = (R B'_i) x n
        out.nn += dot(&n, &n);
        out.ww += dot(&w, &w);
        out.rows[i] = [n[0], n[1], n[2], w[0], w[1], w[2]];
    }
    Some(out)
}

/// EAF at a pose given OC and the rotated platform joints R B'_i, by the ordinary elimination
/// with partial pivoting and divisions ([`det6`]): the kernel's fallback for the lanes its
/// Schur determinant cannot be trusted with, and its yardstick in the tests.
pub fn eval_pose_pivoting(g: &FlatGeometry, oc: &V3, rb: &[V3; CHAINS]) -> PoseEval {
    let Some(c) = chains(g, oc, rb) else {
        return UNREACHABLE;
    };
    let mut m = c.rows;
    let det = det6(&mut m).abs();
    let in_stroke = c.excess <= 0.0;
    let singular = singular_verdict(g, c.min_c, &c.rows, 1.0 / det, c.nn, c.ww);
    let status = PoseStatus::of_reachable(singular, in_stroke);
    let eaf = if singular {
        f64::INFINITY
    } else {
        let e = c.num.sqrt() / det;
        if e.is_finite() {
            e
        } else {
            f64::INFINITY
        }
    };
    PoseEval {
        status,
        in_stroke,
        eaf,
        stroke_excess: c.excess.max(0.0),
    }
}

/// A pose as OC and rotation rows.
#[derive(Debug, Clone, Copy)]
struct FlatPose {
    oc: V3,
    r: [V3; 3],
}

impl FlatPose {
    fn new(p: &Pose) -> FlatPose {
        let r = p.rotation();
        FlatPose {
            oc: [p.position.x, p.position.y, p.position.z],
            r: [
                [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
            ],
        }
    }

    /// EAF at this pose by the given kernel build (a batch with one pose: the build's fused
    /// multiply-adds are instructions, where [`eval_pose`] would call the math library's `fma`).
    fn eval(&self, kernel: Kernel, g: &FlatGeometry) -> PoseEval {
        let mut out = [UNREACHABLE];
        kernel::eval_poses(kernel, g, &[(self.oc, self.r)], &mut out);
        out[0]
    }
}

fn to_value(e: PoseEval) -> EafValue {
    EafValue {
        status: e.status,
        eaf: e.eaf,
    }
}

/// The region's rotations (rows of R, in [`hsm_model::region::Region`] order: theta, psi, phi with
/// phi fastest), which depend on the region spec only.
pub fn region_rotations(spec: &RegionSpec) -> Vec<[V3; 3]> {
    hsm_model::region::orientations(spec)
        .map(|[t, s, f]| FlatPose::new(&Pose::new(0.0, 0.0, 0.0, t, s, f)).r)
        .collect()
}

/// Assesses designs of one problem on one thread: the region rotations are computed once and
/// the kernel's tables are reused from design to design.
#[derive(Debug, Clone)]
pub struct Assessor {
    base: Problem,
    kernel: Kernel,
    tables: RegionTables,
    links: LinkScratch,
    rotations: Vec<[V3; 3]>,
    /// The static constraints' measures of the last design (a buffer, not a result).
    measures: Vec<Measure>,
}

impl Assessor {
    /// For designs of `base` (its region, bounds and limits), with the given kernel build.
    pub fn new(base: &Problem, kernel: Kernel) -> Assessor {
        let rotations = region_rotations(&base.region);
        Assessor {
            base: *base,
            kernel,
            tables: RegionTables::weighted(
                &rotations,
                &MIRROR_HALF.map(|(_, w)| w),
                &centre_half_orientations(base.region.levels),
            ),
            links: LinkScratch::default(),
            rotations,
            measures: Vec::with_capacity(STATIC_MEASURES),
        }
    }

    /// The region census of a design (None: no region).
    pub fn census(&mut self, d: &Design) -> Option<GeafResult> {
        let geom = Geometry::from_design(d);
        let g = FlatGeometry::from_geometry(&geom);
        self.census_of(&geom, &g, false).map(|(c, _)| c)
    }

    /// The census and the region's mirror half (None: no region); the tables keep the
    /// sliders' travels for the link rule where `travel`.
    fn census_of(
        &mut self,
        geom: &Geometry,
        g: &FlatGeometry,
        travel: bool,
    ) -> Option<(GeafResult, [V3; 5])> {
        let points = half_points_of(geom, &self.base.region)?;
        let census = if travel {
            kernel::census_keeping_travel
        } else {
            kernel::census
        };
        Some((census(self.kernel, g, &mut self.tables, &points), points))
    }

    /// GEAF, census and constraints of a design.
    pub fn assess(&mut self, d: &Design) -> Assessment {
        let p = self.base.with_design(*d);
        let geom = Geometry::from_design(d);
        // The link rule runs only where the static constraints hold (and the workspace), so
        // only then does the census keep the travels it shares with the rule.
        let statics = static_violations_with(&p, &geom, &mut self.measures);
        let g = FlatGeometry::from_geometry(&geom);
        let census = self.census_of(&geom, &g, statics.is_empty());
        let below = p.limits.link_clearance;
        let links = || {
            census.map(|(c, points)| {
                let half = region_links_in(
                    self.kernel,
                    &g,
                    &points,
                    &self.rotations,
                    below,
                    self.tables.has_travel().then_some(&self.tables),
                    &mut self.links,
                );
                whole_region_links(half, self.rotations.len(), c.unreachable)
            })
        };
        Assessment::from_parts(census.map(|(c, _)| c), statics, links, below)
    }
}

/// The region points of [`MIRROR_HALF`] for a geometry (None: no region).
fn half_points_of(geom: &Geometry, spec: &RegionSpec) -> Option<[V3; 5]> {
    let z = geom.z_limits()?;
    let centre = hsm_model::math::Vec3::new(0.0, 0.0, centre_height(z, spec));
    Some(mirror_half_points(centre, spec).map(|p| [p.x, p.y, p.z]))
}

/// The link clearances of a whole region from those of its mirror half (the
/// [`MIRROR_HALF`] points at every one of `nrot` rotations): the same minima, with their
/// poses renumbered as region poses, and `unreachable` region poses (the census's count).
fn whole_region_links(
    half: RegionLinkClearance,
    nrot: usize,
    unreachable: usize,
) -> RegionLinkClearance {
    RegionLinkClearance {
        link_rail_pose: region_pose_of_half(half.link_rail_pose, nrot),
        link_link_pose: region_pose_of_half(half.link_link_pose, nrot),
        unreachable,
        ..half
    }
}

/// Region census of one design by the scalar [`eval_pose`] (the batched kernel's yardstick),
/// over the region's mirror half as the kernel takes it ([`MIRROR_HALF`], the centre at its
/// half of the orientations, [`centre_half_orientations`]), its EAF summed in the kernel's
/// order.
pub fn region_census(g: &FlatGeometry, p: &Problem, geom: &Geometry) -> Option<GeafResult> {
    let points = half_points_of(geom, &p.region)?;
    let rbs: Vec<[V3; CHAINS]> = region_rotations(&p.region)
        .iter()
        .map(|r| g.bp.each_ref().map(|b| mat_vec(r, b)))
        .collect();
    let centre = centre_half_orientations(p.region.levels);
    let mut acc = GeafResult::empty();
    // EAF summed as the kernel sums it: pose q into partial sum q % LANES, then the partial
    // sums in order.
    let mut sums = [0.0; LANES];
    let mut q = 0;
    for (k, (oc, (_, point_times))) in points.iter().zip(MIRROR_HALF).enumerate() {
        for (r, rb) in rbs.iter().enumerate() {
            let times = if k == 0 {
                match centre.get(r) {
                    Some(w) => point_times * w,
                    None => break,
                }
            } else {
                point_times
            };
            let e = eval_pose(g, oc, rb);
            acc.record_times(times, e.status, e.in_stroke, e.stroke_excess, e.eaf);
            sums[q % LANES] += times as f64 * e.eaf;
            q += 1;
        }
    }
    acc.geaf = 0.0;
    for x in sums {
        acc.geaf += x;
    }
    Some(acc.finish())
}

/// Assessment of one design by the fast path (the best kernel build; for many designs use an
/// [`Assessor`] or [`FastEngine`]).
pub fn assess_one(base: &Problem, d: &Design) -> Assessment {
    Assessor::new(base, Kernel::detect()).assess(d)
}

/// Designs per rayon task in [`FastEngine::assess`] (one design is ~10 us of work).
const DESIGNS_PER_TASK: usize = 16;

/// The fast multi-core CPU engine.
pub struct FastEngine {
    pool: Option<rayon::ThreadPool>,
    kernel: Kernel,
}

impl Default for FastEngine {
    fn default() -> Self {
        FastEngine::new()
    }
}

impl FastEngine {
    /// On rayon's global pool (all cores), with the best kernel build for this CPU.
    pub fn new() -> FastEngine {
        FastEngine {
            pool: None,
            kernel: Kernel::detect(),
        }
    }

    /// On a pool of `threads` threads.
    pub fn with_threads(threads: usize) -> Result<FastEngine, EngineError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| EngineError::Device(format!("cannot start {threads} threads: {e}")))?;
        Ok(FastEngine {
            pool: Some(pool),
            kernel: Kernel::detect(),
        })
    }

    /// The same engine with another kernel build (an error if this CPU cannot run it).
    pub fn with_kernel(self, kernel: Kernel) -> Result<FastEngine, EngineError> {
        if !kernel.available() {
            return Err(EngineError::Device(format!(
                "this CPU cannot run the {} kernel",
                kernel.name()
            )));
        }
        Ok(FastEngine { kernel, ..self })
    }

    /// The kernel build in use.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads())
    }

    fn run<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }
}

impl Engine for FastEngine {
    fn name(&self) -> &'static str {
        "cpu"
    }
    fn device(&self) -> String {
        format!(
            "CPU, {} threads (f64, determinant shortcut, {} kernel)",
            self.threads(),
            self.kernel.name()
        )
    }
    fn precision(&self) -> Precision {
        Precision::F64
    }
    fn eaf_pairs(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        check_pairs(designs, poses)?;
        Ok(self.run(|| {
            designs
                .par_iter()
                .zip(poses.par_iter())
                .with_min_len(256)
                .map(|(d, p)| to_value(FlatPose::new(p).eval(self.kernel, &FlatGeometry::new(d))))
                .collect()
        }))
    }
    fn eaf_grid(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        let flat: Vec<(V3, [V3; 3])> = poses
            .iter()
            .map(|p| {
                let f = FlatPose::new(p);
                (f.oc, f.r)
            })
            .collect();
        let np = poses.len();
        let mut out = vec![
            EafValue {
                status: PoseStatus::Unreachable,
                eaf: f64::INFINITY
            };
            designs.len() * np
        ];
        if np == 0 {
            return Ok(out);
        }
        let kernel = self.kernel;
        self.run(|| {
            out.par_chunks_mut(np)
                .zip(designs.par_iter())
                .for_each_init(
                    || vec![UNREACHABLE; np],
                    |evals, (row, d)| {
                        let g = FlatGeometry::new(d);
                        kernel::eval_poses(kernel, &g, &flat, evals);
                        for (o, e) in row.iter_mut().zip(evals.iter()) {
                            *o = to_value(*e);
                        }
                    },
                )
        });
        Ok(out)
    }
    fn assess(&self, base: &Problem, designs: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        let assessor = Assessor::new(base, self.kernel);
        let mut out: Vec<Assessment> = self.run(|| {
            designs
                .par_iter()
                .with_min_len(DESIGNS_PER_TASK)
                .map_init(|| assessor.clone(), |a, d| a.assess(d))
                .collect()
        });
        // `[task]`: only where every other constraint holds; nothing without one.
        if base.task.is_some() {
            self.run(|| append_task(self, base, designs, &mut out))?;
        }
        Ok(out)
    }
    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        Ok(self.run(|| montecarlo::run(self.kernel, problem, trials, seed, progress))?)
    }
    fn position_statuses(
        &self,
        design: &Design,
        angles: &hsm_model::math::Vec3,
        grid: &PositionGrid,
    ) -> Result<Vec<PoseStatus>, EngineError> {
        Ok(self.run(|| workspace::position_statuses(self.kernel, design, angles, grid)))
    }
    fn volumes(
        &self,
        designs: &[Design],
        spec: &hsm_model::room::VolumeSpec,
        accuracy: &hsm_model::position_error::PositionAccuracy,
    ) -> Result<Vec<hsm_model::room::ColumnVolume>, EngineError> {
        Ok(self.run(|| hsm_model::room::columns::volumes(designs, spec, accuracy)))
    }
    fn montecarlo_exact(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        scale: f64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<hsm_model::exact::ExactReport, EngineError> {
        Ok(self.run(|| exact::run(problem, trials, seed, scale, progress))?)
    }
}
