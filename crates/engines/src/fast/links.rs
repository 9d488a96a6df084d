//! The link rule of the fast census over a design's region ([`region_links`]): the
//! smallest distance of a link from another chain's rail and from another link, exact below the
//! rule's limit, many poses at a time.
//!
//! The work is laid out by pose, structure-of-arrays, so that each step is one loop over the
//! region's poses that LLVM vectorises (and that [`region_links_in`] compiles for the kernel's
//! SIMD builds):
//! 1. the inverse kinematics of every chain at every pose (the sliders' travel), or the
//!    census's travels where it ran first on the same region, read in place
//!    ([`RegionTables::travel_table`]: the same arithmetic, so the same values);
//! 2. a box around each link over the whole region (its platform joints' box is that of the
//!    points plus that of the rotated joint, its slider's the rail between the extreme
//!    travels over every pose), which rules out the pairs that are never within the limit
//!    ([`Rails::region_skips`]: all but about 4 of the 45 on the benchmark's designs that
//!    reach the rule); then, for the links of the pairs left only, a box around the link at
//!    each region point (the same over the point's rotations) and a [`Capsule`]: the link at
//!    the mid travel and the middle rotation, and how far the link moves from it over the
//!    point's rotations;
//! 3. the exact squared distance of each remaining pair at every pose
//!    ([`distance2_known_lengths`]) but at the points where the pair's boxes are farther apart
//!    than the limit ([`boxes_apart`]) or, failing that, its capsules ([`capsules_apart`]:
//!    their lines' distance, else one exact segment distance, less the radii); and per pose
//!    the smallest of the rail and the link pairs; only these (pair, point) blocks are
//!    measured and stored. Boxes are loose around long oblique links and rails; on the
//!    benchmark's designs that reach the link rule the capsules rule out 94 % of the points
//!    the boxes leave (4,631 of 74,881 over all 9 region points; no pair of them comes within
//!    the limit);
//! 4. the region minimum, in pose order, visiting only the poses whose smallest distance is
//!    below the running minimum (no other pose can change it); where no pair was measured at
//!    any point (most designs), the limit at the first reachable pose, with no walk
//!    (`limit_only`: the walk took about a fifth of the rule).
//!
//! Step 4 keeps the result of measuring every pose in turn ([`Rails::link_clearance`] with the
//! running minimum as the limit): the first pose of a tie, at a pose the first pair of
//! [`Rails::pairs`], the limit itself (chains 0, 0) where nothing comes closer. The kernel
//! builds give bit-identical results (tested): the distances have no fused multiply-adds, and
//! the inverse kinematics fuses its own in every build, as the census does
//! ([`super::kernel::loop_discriminant`]).

use super::kernel::{loop_discriminant, Kernel, RegionTables, LANES};
use super::{mat_vec, FlatGeometry, V3};
use hsm_model::collision::{
    boxes_apart, distance2_known_lengths, inverse_length2, Clearance, LinkClearance, LinkPair,
    Rails, RegionLinkClearance, LINK_PAIRS,
};
use hsm_model::math::CHAINS;

/// Scratch space of [`region_links_in`], reused from design to design (its size follows the
/// region's pose count). Poses are indexed `p = k * nr + r` for point k and rotation r, with
/// `nr` the rotation count rounded up to whole [`LANES`], so that every loop runs in whole
/// vectors; the padding rotations repeat the first ones (rotation `r % nrot`, as the census
/// tables do), widen no box and are never measured.
#[derive(Debug, Clone, Default)]
pub struct LinkScratch {
    /// `rb[(3 i + c) * nr + r]`: component c of R_r B'_i.
    rb: Vec<f64>,
    /// `lambda[i * npad + p]`: slider i's travel at pose p (NaN where chain i has no root;
    /// npad = nr times the point count), where the census did not keep the travels.
    lambda: Vec<f64>,
    /// `(q, k)`: the q-th pair at point k, for each block of `e2` (in pair order, then point
    /// order): the points where the pair may come within the limit.
    blocks: Vec<(usize, usize)>,
    /// `e2[b * nr + r]`: squared distance of block b's pair at rotation r of its point.
    e2: Vec<f64>,
    /// `boxes[i * points + k]`: the box of link i over the rotations at point k (None where
    /// chain i has no root there).
    boxes: Vec<Option<([f64; 3], [f64; 3])>>,
    /// `capsules[i * points + k]`: link i over the rotations at point k as a reference
    /// segment and a radius ([`Capsule`]; None where chain i has no root there).
    capsules: Vec<Option<Capsule>>,
    /// `ranges[i * points + k]`: the smallest and largest travel of slider i at point k
    /// (reversed infinities where chain i has no root there).
    ranges: Vec<(f64, f64)>,
    /// `least[k][p]`: the smallest e2 of the link-to-rail (k = 0) and link-to-link (k = 1)
    /// pairs at pose p.
    least: [Vec<f64>; 2],
}

impl LinkScratch {
    /// The capsule of link `i` at region point `k` of the last [`region_links_in`] with this
    /// scratch space (None where chain i has no root at that point, or no pose is reachable).
    pub fn capsule(&self, i: usize, k: usize) -> Option<Capsule> {
        let points = self.capsules.len() / CHAINS;
        (k < points)
            .then(|| self.capsules[i * points + k])
            .flatten()
    }
}

/// A link over the rotations of one region point: every link segment S_i -> B_i there lies
/// within `radius` of the segment `s` -> `b`, point by corresponding point (the slider moves
/// along its unit rail direction by at most half its range of travel from the mid travel, the
/// platform joint by at most its largest displacement from one rotation's), so by convexity
/// its distance from any set is at least that of `s` -> `b` less `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub s: V3,
    pub b: V3,
    pub radius: f64,
}

/// Relative slack of [`capsules_apart`] (of the limit plus the link's and the rail's lengths,
/// mm): far above the rounding of the distances and radii (~1e-12 relative), so that a pair
/// it rules out is never measured below the limit by the exact distance.
pub const CAPSULE_SLACK: f64 = 1e-6;

/// Whether link i's capsule is more than `below` (with [`CAPSULE_SLACK`]) from the segment
/// `q0` -> `q1` widened by `radius` (the other link's capsule, or a rail with radius 0): then
/// the pair is farther apart than the limit at every rotation of the point.
///
/// The lines through the two segments first ([`lines_apart`]): no closer than the segments,
/// and a few operations, it decides about half the pairs on the benchmark's designs (20,374
/// of 41,671 capsule tests), so that only the others take the exact segment distance.
#[inline(always)]
pub fn capsules_apart(c: &Capsule, q0: &V3, q1: &V3, radius: f64, below: f64, scale: f64) -> bool {
    let slack = CAPSULE_SLACK * (below + scale);
    if lines_apart(&c.s, &c.b, q0, q1, below + slack + c.radius + radius) {
        return true;
    }
    let d = hsm_model::collision::segment_distance_flat(&c.s, &c.b, q0, q1).distance;
    d - c.radius - radius > below + slack
}

/// Smallest squared sine of the angle between two segments at which [`lines_apart`] trusts
/// their lines' distance: its rounding is then at most ~1e-9 of the segments' offset, far
/// below [`CAPSULE_SLACK`].
pub const LINE_SIN2_MIN: f64 = 1e-12;

/// Whether the lines through the segments `p0` -> `p1` and `q0` -> `q1` are more than `gap`
/// apart, and so the segments too: |r . n| > gap |n| with n = (p1 - p0) x (q1 - q0) and
/// r = p0 - q0, in squares (no division, no square root). False where the segments are
/// nearly parallel (sin^2 of their angle below [`LINE_SIN2_MIN`]), of zero length, or not
/// finite: then it does not know.
#[inline(always)]
pub fn lines_apart(p0: &V3, p1: &V3, q0: &V3, q1: &V3, gap: f64) -> bool {
    let d1 = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
    let d2 = [q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]];
    let r = [p0[0] - q0[0], p0[1] - q0[1], p0[2] - q0[2]];
    let n = super::cross(&d1, &d2);
    let nn = super::dot(&n, &n);
    let rn = super::dot(&r, &n);
    nn >= LINE_SIN2_MIN * super::dot(&d1, &d1) * super::dot(&d2, &d2) && rn * rn > gap * gap * nn
}

/// The smallest and largest of `v`, NaNs left out (infinite, reversed, for none): compares and
/// selects, which vectorise, over its whole [`LANES`], then the rest one by one.
#[inline(always)]
fn range(v: &[f64]) -> (f64, f64) {
    let mut lo = [f64::INFINITY; LANES];
    let mut hi = [f64::NEG_INFINITY; LANES];
    let chunks = v.chunks_exact(LANES);
    let rest = chunks.remainder();
    for vs in chunks {
        for j in 0..LANES {
            let x = vs[j];
            lo[j] = if x < lo[j] { x } else { lo[j] };
            hi[j] = if x > hi[j] { x } else { hi[j] };
        }
    }
    for (j, &x) in rest.iter().enumerate() {
        lo[j] = if x < lo[j] { x } else { lo[j] };
        hi[j] = if x > hi[j] { x } else { hi[j] };
    }
    // No NaN reaches `lo` or `hi`, so a compare and a select fold them (f64::min and max also
    // order NaNs, at three instructions each), halving the lanes at each step (three dependent
    // steps, not seven).
    let mut w = LANES;
    while w > 1 {
        w /= 2;
        for j in 0..w {
            lo[j] = if lo[j + w] < lo[j] { lo[j + w] } else { lo[j] };
            hi[j] = if hi[j + w] > hi[j] { hi[j + w] } else { hi[j] };
        }
    }
    (lo[0], hi[0])
}

/// Each slider's travel at each region point, read where it was computed: in place in the
/// census's tables (a point's run `nrot` after the last's, the first point's its rotations:
/// [`RegionTables`]) or in the scratch space (`nr` after it: [`LinkScratch`]).
#[derive(Clone, Copy)]
struct Travels<'a> {
    lambda: &'a [f64],
    /// From one slider's row to the next.
    row: usize,
    /// From the first point's run to the second's.
    first: usize,
    /// From one point's run to the next after that.
    point: usize,
    /// Rotations per point rounded up to whole [`LANES`].
    nr: usize,
    /// Values of a slider's row that are travels at some region pose: the census's tables pad
    /// their last batch with the last pose again, the scratch space pads each point's run with
    /// its first rotations again.
    len: usize,
}

impl<'a> Travels<'a> {
    /// Slider i's travel at the rotations of point k (NaN where chain i has no root), then up
    /// to whole [`LANES`] values that are no travel at that point: those are computed on
    /// like the others but never read as travels (no range, box, distance or verdict reads
    /// them).
    #[inline(always)]
    fn run(&self, i: usize, k: usize) -> &'a [f64] {
        let start = if k == 0 {
            0
        } else {
            self.first + (k - 1) * self.point
        };
        &self.lambda[i * self.row + start..][..self.nr]
    }

    /// Slider i's travel at every region pose (some more than once; NaN where chain i has no
    /// root).
    #[inline(always)]
    fn all(&self, i: usize) -> &'a [f64] {
        &self.lambda[i * self.row..][..self.len]
    }
}

/// The box of link i: its slider over the travels `lmin..=lmax` along the rail from `a0` in
/// the direction `a`, and its platform joints over the box `joints_lo..=joints_hi`. Rounding
/// is monotone, so the slider's box is spanned by the two extreme travels' positions.
#[inline(always)]
fn link_box(a0: &V3, a: &V3, (lmin, lmax): (f64, f64), joints_lo: V3, joints_hi: V3) -> (V3, V3) {
    let mut b = ([0.0; 3], [0.0; 3]);
    for c in 0..3 {
        let s0 = a0[c] + lmin * a[c];
        let s1 = a0[c] + lmax * a[c];
        b.0[c] = joints_lo[c].min(s0).min(s1);
        b.1[c] = joints_hi[c].max(s0).max(s1);
    }
    b
}

/// Three consecutive rows of length `n` from `v[at..]`.
#[inline(always)]
fn rows3(v: &[f64], at: usize, n: usize) -> [&[f64]; 3] {
    [&v[at..][..n], &v[at + n..][..n], &v[at + 2 * n..][..n]]
}

/// Slider S = A0 + lambda a and link vector B - S (B = OC + R B', `rb` = R B') of one chain.
#[inline(always)]
fn link_at(a0: &V3, a: &V3, lambda: f64, oc: &V3, rb: [f64; 3]) -> (V3, V3) {
    let s = [
        a0[0] + lambda * a[0],
        a0[1] + lambda * a[1],
        a0[2] + lambda * a[2],
    ];
    let v = [
        oc[0] + rb[0] - s[0],
        oc[1] + rb[1] - s[1],
        oc[2] + rb[2] - s[2],
    ];
    (s, v)
}

/// Whether the pair is more than `below` apart at every rotation of point `k` (of `points`):
/// its links' boxes there (the rail's box for a link-rail pair), failing that their capsules,
/// tighter for long links; true where a link has no root at that point. The pair is then not
/// measured there. A function, not a closure, so that it is built for the caller's vector ISA.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_apart(
    pair: &LinkPair,
    k: usize,
    points: usize,
    boxes: &[Option<([f64; 3], [f64; 3])>],
    capsules: &[Option<Capsule>],
    rails: &Rails,
    below: f64,
    scale: f64,
) -> bool {
    let (i, j) = (pair.first, pair.second);
    let at = |c: usize| c * points + k;
    let other = if pair.rail {
        Some(rails.rail_box(j))
    } else {
        boxes[at(j)]
    };
    match (boxes[at(i)], other) {
        (Some(a), Some(b)) if !boxes_apart(&a, &b, below) => {}
        _ => return true,
    }
    let Some(ci) = &capsules[at(i)] else {
        return true;
    };
    if pair.rail {
        capsules_apart(ci, rails.start(j), &rails.end(j), 0.0, below, scale)
    } else {
        match &capsules[at(j)] {
            Some(cj) => capsules_apart(ci, &cj.s, &cj.b, cj.radius, below, scale),
            None => false,
        }
    }
}

#[inline(always)]
fn links_generic<const N: usize>(
    g: &FlatGeometry,
    points: &[V3],
    rotations: &[[V3; 3]],
    below: f64,
    census: Option<&RegionTables>,
    s: &mut LinkScratch,
) -> RegionLinkClearance {
    let nrot = rotations.len();
    let npose = nrot * points.len();
    let mut out = RegionLinkClearance::NONE;
    if npose == 0 {
        return out;
    }
    let rails = Rails::new(&g.a0, &g.a, g.lambda_max);
    let nr = nrot.next_multiple_of(LANES);
    let npad = nr * points.len();
    // Rotations at each point: the first `first_rotations` at the first (the census's tables
    // may hold the centre's half only: `RegionTables::rotations_at`), all at the others. The
    // pose of point k at rotation r is still numbered k nrot + r.
    let first_rotations = census.map_or(nrot, |t| t.rotations_at(0));
    let rotations_at = |k: usize| if k == 0 { first_rotations } else { nrot };
    // (point, rotation) of every pose, in region order.
    let region_poses =
        || (0..points.len()).flat_map(move |k| (0..rotations_at(k)).map(move |r| (k, r)));
    // R B'_i at every (padded) rotation: the census's rows in place where it ran (the same
    // arithmetic, `mat_vec`, so the same values; its padding repeats the first rotations, as
    // here), else computed into the scratch space.
    if let Some(t) = census {
        assert!(
            t.rotations() == nrot && t.poses() == first_rotations + nrot * (points.len() - 1),
            "the census tables of another region"
        );
    } else {
        s.rb.resize(3 * CHAINS * nr, 0.0);
        for r in 0..nr {
            let rot = &rotations[r % nrot];
            for (i, bp) in g.bp.iter().enumerate() {
                for (c, x) in mat_vec(rot, bp).into_iter().enumerate() {
                    s.rb[(3 * i + c) * nr + r] = x;
                }
            }
        }
    }
    let rb_rows = |i: usize| -> [&[f64]; 3] {
        match census {
            Some(t) => [
                &t.rotated_joints(i, 0)[..nr],
                &t.rotated_joints(i, 1)[..nr],
                &t.rotated_joints(i, 2)[..nr],
            ],
            None => rows3(&s.rb, 3 * i * nr, nr),
        }
    };
    let rb_all: [[&[f64]; 3]; CHAINS] = [
        rb_rows(0),
        rb_rows(1),
        rb_rows(2),
        rb_rows(3),
        rb_rows(4),
        rb_rows(5),
    ];
    // 1. Inverse kinematics (B_i - A0_i as (OC + R B'_i) - A0_i, as in the census kernel),
    // or the census's travels where it ran: the same arithmetic, so the same values, read in
    // place (copying them cost about 3,000 instructions a design, a tenth of the rule's time).
    let l2 = g.l * g.l;
    let travels = match census {
        Some(t) => {
            let (lambda, row) = t.travel_table();
            Travels {
                lambda,
                row,
                first: first_rotations,
                point: nrot,
                nr,
                len: row,
            }
        }
        None => {
            s.lambda.resize(CHAINS * npad, 0.0);
            for (i, &[rx, ry, rz]) in rb_all.iter().enumerate() {
                let (a, a0) = (&g.a[i], &g.a0[i]);
                for (k, oc) in points.iter().enumerate() {
                    let lam = &mut s.lambda[i * npad + k * nr..][..nr];
                    for r in 0..nr {
                        let d = [
                            oc[0] + rx[r] - a0[0],
                            oc[1] + ry[r] - a0[1],
                            oc[2] + rz[r] - a0[2],
                        ];
                        let (ad, disc) = loop_discriminant(a, &d, l2);
                        let real = disc >= 0.0;
                        lam[r] = if real { ad - disc.sqrt() } else { f64::NAN };
                    }
                }
            }
            Travels {
                lambda: &s.lambda,
                row: npad,
                first: nr,
                point: nr,
                nr,
                len: npad,
            }
        }
    };
    // Whether every chain has a root at rotation r of point k.
    let reachable = |k: usize, r: usize| (0..CHAINS).all(|i| !travels.run(i, k)[r].is_nan());
    // The first reachable pose (region order), which step 4 records where nothing is measured.
    let first_reachable = region_poses()
        .find(|&(k, r)| reachable(k, r))
        .map(|(k, r)| k * nrot + r);
    let Some(first_reachable) = first_reachable else {
        s.capsules.clear();
        out.unreachable = npose;
        return out;
    };
    // 2. Boxes. Rounding is monotone, so the box of fl(OC + R B'_i) over a point's rotations
    // is fl(OC + box of R B'_i), and that of fl(A0 + lambda a) is spanned by the extreme
    // travels: exactly the boxes of the computed points.
    //
    // First one box per link over the whole region, from the extreme travels over every pose
    // and the box of the points: the union of its boxes at the points below, or larger (it
    // keeps the points where the chain has no root), so still a bound. It rules out most
    // pairs (on the benchmark's designs that reach the rule, all but about 4 of the 45), and
    // only the links of the pairs left get a box and a capsule at each point.
    let mut rboxes = [[(0.0, 0.0); 3]; CHAINS];
    for (rbox, [rx, ry, rz]) in rboxes.iter_mut().zip(&rb_all) {
        *rbox = [range(rx), range(ry), range(rz)];
    }
    let (mut plo, mut phi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for oc in points {
        for c in 0..3 {
            plo[c] = plo[c].min(oc[c]);
            phi[c] = phi[c].max(oc[c]);
        }
    }
    let mut lo = [[0.0; 3]; CHAINS];
    let mut hi = [[0.0; 3]; CHAINS];
    for i in 0..CHAINS {
        // Some pose is reachable, so every chain has a root somewhere: lmin <= lmax.
        let rbox = rboxes[i];
        let joints_lo = [plo[0] + rbox[0].0, plo[1] + rbox[1].0, plo[2] + rbox[2].0];
        let joints_hi = [phi[0] + rbox[0].1, phi[1] + rbox[1].1, phi[2] + rbox[2].1];
        (lo[i], hi[i]) = link_box(
            &g.a0[i],
            &g.a[i],
            range(travels.all(i)),
            joints_lo,
            joints_hi,
        );
    }
    let skip = rails.region_skips(&lo, &hi, [below, below]);
    let mut pairs = [LinkPair {
        first: 0,
        second: 0,
        rail: true,
    }; LINK_PAIRS];
    let mut npairs = 0;
    // The links of the pairs left.
    let mut needed = [false; CHAINS];
    for p in Rails::pairs(skip) {
        pairs[npairs] = p;
        npairs += 1;
        needed[p.first] = true;
        needed[p.second] |= !p.rail;
    }
    let pairs = &pairs[..npairs];
    // Then, for those links, a box and a capsule at each point (None elsewhere: never read).
    // The capsules' reference rotation (the region's middle one, no rotation for an odd
    // number of levels).
    let r0 = nrot / 2;
    let npoints = points.len();
    s.boxes.clear();
    s.boxes.resize(CHAINS * npoints, None);
    s.capsules.clear();
    s.capsules.resize(CHAINS * npoints, None);
    // Every range first, back to back: their folds are independent, so they overlap (each
    // followed by the work that waits for it, they took twice as long).
    s.ranges.clear();
    s.ranges
        .resize(CHAINS * npoints, (f64::INFINITY, f64::NEG_INFINITY));
    for i in (0..CHAINS).filter(|&i| needed[i]) {
        for k in 0..npoints {
            s.ranges[i * npoints + k] = range(&travels.run(i, k)[..rotations_at(k)]);
        }
    }
    for i in (0..CHAINS).filter(|&i| needed[i]) {
        // Rotations beyond nrot repeat the first ones. (No `std::array::from_fn` in this
        // function: its closures are compiled apart, for the baseline target, not for the
        // build's vector ISA.)
        let [rx, ry, rz] = rb_all[i];
        let rbox = rboxes[i];
        let rb0: V3 = [rx[r0], ry[r0], rz[r0]];
        // The largest displacement: the square root of the largest square (the rounded square
        // root is monotone, so that is the largest of the rounded square roots).
        // Over whole vectors: the rotations past nrot repeat the first ones.
        let mut lanes = [0.0; LANES];
        for c in 0..nr / LANES {
            let (x, y, z) = (
                &rx[c * LANES..][..LANES],
                &ry[c * LANES..][..LANES],
                &rz[c * LANES..][..LANES],
            );
            for j in 0..LANES {
                let e = [x[j] - rb0[0], y[j] - rb0[1], z[j] - rb0[2]];
                let x = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
                lanes[j] = if x > lanes[j] { x } else { lanes[j] };
            }
        }
        let swing2 = lanes
            .iter()
            .fold(0.0, |m: f64, &x| if x > m { x } else { m });
        let swing = swing2.sqrt();
        // The link at each point: its sliders over the point's rotations (where chain i has a
        // root, the unreachable poses included, so the box is if anything too large: still a
        // bound) and its platform joints OC + R B'_i. None where chain i has no root there.
        for (k, oc) in points.iter().enumerate() {
            let at = i * npoints + k;
            let (lmin, lmax) = s.ranges[at];
            if lmin > lmax {
                continue;
            }
            let mid = 0.5 * (lmin + lmax);
            let (a0, a) = (&g.a0[i], &g.a[i]);
            s.capsules[at] = Some(Capsule {
                s: [a0[0] + mid * a[0], a0[1] + mid * a[1], a0[2] + mid * a[2]],
                b: [oc[0] + rb0[0], oc[1] + rb0[1], oc[2] + rb0[2]],
                radius: (0.5 * (lmax - lmin)).max(swing),
            });
            let joints_lo = [oc[0] + rbox[0].0, oc[1] + rbox[1].0, oc[2] + rbox[2].0];
            let joints_hi = [oc[0] + rbox[0].1, oc[1] + rbox[1].1, oc[2] + rbox[2].1];
            s.boxes[at] = Some(link_box(a0, a, (lmin, lmax), joints_lo, joints_hi));
        }
    }
    // 3. Each pair's distance, its links' sliders S_i and vectors B_i - S_i formed on the way.
    // Every link is l long (to rounding, at a pose with a root; the others are never read),
    // so 1 / |B_i - S_i|^2 is 1 / l^2: the candidates' parameters move by ~1e-16 relative,
    // which changes the distances at second order only.
    let inv_l2 = inverse_length2(l2);
    let scale = g.l + g.lambda_max;
    s.blocks.clear();
    s.e2.clear();
    for k in &mut s.least {
        k.clear();
        k.resize(npad, f64::INFINITY);
    }
    let chain = |i: usize| (&g.a0[i], &g.a[i], rb_all[i]);
    for (q, pair) in pairs.iter().enumerate() {
        let (a0i, ai, [xi, yi, zi]) = chain(pair.first);
        let least = &mut s.least[usize::from(!pair.rail)][..npad];
        let j = pair.second;
        let (boxes, capsules) = (&s.boxes, &s.capsules);
        // Only the points where the pair may come within the limit are measured, each a
        // block of e2 (the others are never within it: their distances are never read).
        for (k, oc) in points.iter().enumerate() {
            if pair_apart(pair, k, points.len(), boxes, capsules, &rails, below, scale) {
                continue;
            }
            s.blocks.push((q, k));
            let at = k * nr;
            let from = s.e2.len();
            s.e2.resize(from + nr, 0.0);
            let (e2, least) = (&mut s.e2[from..], &mut least[at..][..nr]);
            let lami = travels.run(pair.first, k);
            if pair.rail {
                let (start, rail, inv_rail) = (*rails.start(j), *rails.rail(j), rails.inv_len2());
                for r in 0..nr {
                    let (si, vi) = link_at(a0i, ai, lami[r], oc, [xi[r], yi[r], zi[r]]);
                    let d = [si[0] - start[0], si[1] - start[1], si[2] - start[2]];
                    let x = distance2_known_lengths(&d, &vi, inv_l2, &rail, inv_rail);
                    e2[r] = x;
                    least[r] = if x < least[r] { x } else { least[r] };
                }
            } else {
                let (a0j, aj, [xj, yj, zj]) = chain(j);
                let lamj = travels.run(j, k);
                for r in 0..nr {
                    let (si, vi) = link_at(a0i, ai, lami[r], oc, [xi[r], yi[r], zi[r]]);
                    let (sj, vj) = link_at(a0j, aj, lamj[r], oc, [xj[r], yj[r], zj[r]]);
                    let d = [si[0] - sj[0], si[1] - sj[1], si[2] - sj[2]];
                    let x = distance2_known_lengths(&d, &vi, inv_l2, &vj, inv_l2);
                    e2[r] = x;
                    least[r] = if x < least[r] { x } else { least[r] };
                }
            }
        }
    }
    // 4. The region minimum in pose order.
    if s.blocks.is_empty() {
        // The census counted the unreachable poses where it ran (the same travels).
        let unreachable = census.map_or_else(
            || count_unreachable(&travels, points.len(), rotations_at),
            RegionTables::unreachable_poses,
        );
        return limit_only(first_reachable, unreachable, below);
    }
    // Pose `pose` = k nrot + r of point k at rotation r (its rotations only), padded index
    // p = k nr + r.
    for (k, r) in region_poses() {
        let pose = k * nrot + r;
        let p = k * nr + r;
        if !reachable(k, r) {
            out.record(pose, None);
            continue;
        }
        let limit = [
            below.min(out.link_rail.distance),
            below.min(out.link_link.distance),
        ];
        let mut best = limit.map(|x| x * x);
        let first = out.link_rail.distance == f64::INFINITY;
        if !first && !(s.least[0][p] < best[0]) && !(s.least[1][p] < best[1]) {
            continue;
        }
        let mut c = LinkClearance::NONE;
        // The measured blocks at this pose's point, in pair order (the pairs not measured
        // there are never within the limit).
        for (b, &(q, _)) in s.blocks.iter().enumerate().filter(|(_, (_, at))| *at == k) {
            let pair = &pairs[q];
            let e2 = s.e2[b * nr + r];
            let slot = usize::from(!pair.rail);
            if e2 < best[slot] {
                best[slot] = e2;
                let m = if pair.rail {
                    &mut c.link_rail
                } else {
                    &mut c.link_link
                };
                *m = Clearance {
                    distance: 0.0,
                    first: pair.first,
                    second: pair.second,
                };
            }
        }
        c.link_rail.distance = best[0].sqrt();
        c.link_link.distance = best[1].sqrt();
        out.record(pose, Some(&c));
    }
    out
}

/// Step 4 where no pair was measured at any point (no pair comes within the limit anywhere:
/// nearly every design): what the pose-order walk gives then, without its per-pose tests.
/// The first reachable pose (`first`, a region pose) records the limit (as the walk measures
/// it there, the square root of its square) for both kinds of pair, and no later pose can
/// change it; `unreachable` poses.
#[inline(always)]
fn limit_only(first: usize, unreachable: usize, below: f64) -> RegionLinkClearance {
    let mut out = RegionLinkClearance::NONE;
    let limit = (below * below).sqrt();
    let mut c = LinkClearance::NONE;
    c.link_rail.distance = limit;
    c.link_link.distance = limit;
    out.record(first, Some(&c));
    out.unreachable = unreachable;
    out
}

/// The poses (the first `rotations_at(k)` rotations of each of the `points` points) where some
/// slider has no travel.
#[inline(always)]
fn count_unreachable(
    travels: &Travels<'_>,
    points: usize,
    rotations_at: impl Fn(usize) -> usize,
) -> usize {
    // Per lane, in whole vectors: no short cut, the lanes past the point's rotations masked
    // out.
    let mut unreachable = [0u64; LANES];
    for k in 0..points {
        let nrot = rotations_at(k);
        let runs = [0, 1, 2, 3, 4, 5].map(|i| travels.run(i, k));
        for c in 0..travels.nr / LANES {
            for (j, count) in unreachable.iter_mut().enumerate() {
                let r = c * LANES + j;
                let mut none = false;
                for run in &runs {
                    none |= run[r].is_nan();
                }
                *count += u64::from(none & (r < nrot));
            }
        }
    }
    unreachable.iter().sum::<u64>() as usize
}

super::kernel::multiversion! {
    /// The link clearances of a design over its region (`points` x `rotations`, in
    /// [`hsm_model::region::Region`] order) with the given kernel build: the fast census's form of
    /// [`hsm_model::collision::region_link_clearance`], exact below `below` (the rule's limit),
    /// reading `below` where no pair comes closer (see the module notes); `s` is scratch.
    pub fn region_links_in(g: &FlatGeometry, points: &[V3], rotations: &[[V3; 3]], below: f64, census: Option<&RegionTables>, s: &mut LinkScratch) -> RegionLinkClearance = links_generic;
}

/// [`region_links_in`] with the best build and fresh scratch space.
pub fn region_links(
    g: &FlatGeometry,
    points: &[V3],
    rotations: &[[V3; 3]],
    below: f64,
) -> RegionLinkClearance {
    region_links_in(
        Kernel::detect(),
        g,
        points,
        rotations,
        below,
        None,
        &mut LinkScratch::default(),
    )
}
