//! The collision rules of docs/model.md ("Constraints"): exact segment-to-segment distance, the
//! actuator spacing of neighbouring rails, and the interference of the links with the other
//! chains' rails and with each other, at one pose and over a design's region.
//!
//! Chains are numbered as in [`crate::geometry`] (i = 2k + j). "Neighbouring rails" are chains
//! i and i + 1 mod 6: the two rails of a pair and the facing rails of neighbouring pairs. A link
//! is the segment A_i -> B_i (slider to platform joint); a rail is the segment
//! A_i,0 -> A_i,1 = A_i,0 + lambda_max a_i.
//!
//! The per-pose functions work on plain `[f64; 3]` arrays and allocate nothing:
//! [`link_clearance_flat`] evaluates every pair by the exact [`segment_distance_flat`] (the
//! reference, also behind [`link_clearance`] and [`region_link_clearance`] on the model types);
//! [`Rails::link_clearance`] is the fast census's form (rails prepared once per design, the
//! quadratic form of the distance, far pairs skipped by a separating-axis test).

use crate::geometry::Geometry;
use crate::kinematics::{inverse, IkSolution};
use crate::math::{at, dot, sub, Real, Vec3, CHAINS, V3};
use crate::region::Region;

// The limits these rules are held to are `[limits] actuator_width` and `link_clearance`
// (`crate::design::Limits`, defaults 100 and 50 mm, docs/model.md).

#[inline(always)]
fn dist2(a: &V3, b: &V3) -> f64 {
    let d = sub(a, b);
    dot(&d, &d)
}

/// Closest points of two segments: the distance and the parameters (0..=1) of the closest
/// points on each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    pub distance: Real,
    /// Closest point on the first segment: p0 + s (p1 - p0).
    pub s: Real,
    /// Closest point on the second segment: q0 + t (q1 - q0).
    pub t: Real,
}

/// Parameter (clamped to 0..=1) of the point of segment p0 + s d closest to `x`; 0 for a
/// zero-length segment.
#[inline(always)]
fn project(p0: &V3, d: &V3, x: &V3) -> f64 {
    let dd = dot(d, d);
    if dd > 0.0 {
        (dot(&sub(x, p0), d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Exact distance between segments p0-p1 and q0-q1, with the closest points.
///
/// The minimum of the (convex) squared distance over the unit square of parameters lies either
/// inside the square, where it is the closest pair of the two lines, or on its boundary, where
/// one point is an end point and the other its projection on the other segment. All five
/// candidates that exist are evaluated as actual pairs of points on the segments and the
/// nearest is kept: parallel segments (no interior candidate), crossing segments (interior,
/// distance 0) and zero-length segments (end points only) need no special tolerance, and a
/// badly conditioned interior solution of nearly parallel segments can only lose to a boundary
/// candidate, never give a distance below the true one by more than rounding.
#[inline(always)]
pub fn segment_distance_flat(p0: &V3, p1: &V3, q0: &V3, q1: &V3) -> Closest {
    let d1 = sub(p1, p0);
    let d2 = sub(q1, q0);
    let mut best = Closest {
        distance: f64::INFINITY,
        s: 0.0,
        t: 0.0,
    };
    let consider = |s: f64, t: f64, best: &mut Closest| {
        let e2 = dist2(&at(p0, &d1, s), &at(q0, &d2, t));
        if e2 < best.distance {
            *best = Closest { distance: e2, s, t };
        }
    };
    // End points of one segment against the other.
    consider(0.0, project(q0, &d2, p0), &mut best);
    consider(1.0, project(q0, &d2, p1), &mut best);
    consider(project(p0, &d1, q0), 0.0, &mut best);
    consider(project(p0, &d1, q1), 1.0, &mut best);
    // The lines' closest pair, when it falls inside both segments.
    let a = dot(&d1, &d1);
    let e = dot(&d2, &d2);
    let b = dot(&d1, &d2);
    let r = sub(p0, q0);
    let c = dot(&d1, &r);
    let f = dot(&d2, &r);
    let denom = a * e - b * b;
    if denom > 0.0 {
        let s = (b * f - c * e) / denom;
        let t = (a * f - b * c) / denom;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            consider(s, t, &mut best);
        }
    }
    best.distance = best.distance.sqrt();
    best
}

/// [`segment_distance_flat`] on model vectors.
pub fn segment_distance(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) -> Closest {
    let f = |v: &Vec3| [v.x, v.y, v.z];
    segment_distance_flat(&f(p0), &f(p1), &f(q0), &f(q1))
}

/// A smallest distance and the two chains it is between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Distance (mm); +infinity when nothing was measured.
    pub distance: Real,
    /// The first chain (for link interference: the link's chain).
    pub first: usize,
    /// The second chain (for link interference: the other rail's or link's chain).
    pub second: usize,
}

impl Clearance {
    /// Nothing measured yet.
    pub const NONE: Clearance = Clearance {
        distance: Real::INFINITY,
        first: 0,
        second: 0,
    };

    #[inline(always)]
    fn keep_min(&mut self, distance: Real, first: usize, second: usize) {
        if distance < self.distance {
            *self = Clearance {
                distance,
                first,
                second,
            };
        }
    }
}

/// The actuator spacing rule's measure: the smallest distance between neighbouring rails
/// (chains i and i + 1 mod 6), as segments A_i,0 -> A_i,1. Zero when two rails cross.
pub fn actuator_spacing(g: &Geometry) -> Clearance {
    let ends: [(Vec3, Vec3); CHAINS] = std::array::from_fn(|i| (g.a0[i], g.rail_end(i)));
    let boxes = ends.map(|(a, b)| (a.inf(&b), a.sup(&b)));
    let mut out = Clearance::NONE;
    for i in 0..CHAINS {
        let j = (i + 1) % CHAINS;
        // Two rails whose boxes are farther apart than the smallest distance so far cannot
        // come closer than it: skipped, with a slack far above the rounding of either
        // distance. The result is the same (`keep_min` takes only a smaller distance).
        let gap2 = (boxes[i].0 - boxes[j].1)
            .sup(&(boxes[j].0 - boxes[i].1))
            .sup(&Vec3::zeros())
            .norm_squared();
        let bound = out.distance * (1.0 + 1e-9) + 1e-9;
        if gap2 > bound * bound {
            continue;
        }
        let d = segment_distance(&ends[i].0, &ends[i].1, &ends[j].0, &ends[j].1);
        out.keep_min(d.distance, i, j);
    }
    out
}

/// The link interference measures at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkClearance {
    /// Smallest distance of a link (chain `first`) from another chain's rail (`second`).
    pub link_rail: Clearance,
    /// Smallest distance between two links (`first` < `second`).
    pub link_link: Clearance,
}

impl LinkClearance {
    /// Nothing measured yet.
    pub const NONE: LinkClearance = LinkClearance {
        link_rail: Clearance::NONE,
        link_link: Clearance::NONE,
    };

    /// The smaller of each measure.
    pub fn min(&self, other: &LinkClearance) -> LinkClearance {
        let pick = |a: Clearance, b: Clearance| if b.distance < a.distance { b } else { a };
        LinkClearance {
            link_rail: pick(self.link_rail, other.link_rail),
            link_link: pick(self.link_link, other.link_link),
        }
    }
}

/// Link interference at one pose from flat arrays: rail start points `a0`, rail directions
/// `a`, the stroke, the slider positions `lambda` and the platform joints `b` (base frame).
/// Each link A_i -> B_i against the five other rails and the other links (15 pairs); no
/// allocation (the fast census's per-pose form).
#[inline(always)]
pub fn link_clearance_flat(
    a0: &[V3; CHAINS],
    a: &[V3; CHAINS],
    lambda_max: f64,
    lambda: &[f64; CHAINS],
    b: &[V3; CHAINS],
) -> LinkClearance {
    let slider: [V3; CHAINS] = std::array::from_fn(|i| at(&a0[i], &a[i], lambda[i]));
    let rail_end: [V3; CHAINS] = std::array::from_fn(|i| at(&a0[i], &a[i], lambda_max));
    let mut out = LinkClearance::NONE;
    for i in 0..CHAINS {
        for j in 0..CHAINS {
            if j != i {
                let d = segment_distance_flat(&slider[i], &b[i], &a0[j], &rail_end[j]);
                out.link_rail.keep_min(d.distance, i, j);
            }
        }
        for j in i + 1..CHAINS {
            let d = segment_distance_flat(&slider[i], &b[i], &slider[j], &b[j]);
            out.link_link.keep_min(d.distance, i, j);
        }
    }
    out
}

/// Squared distance of segments p0 + s d1 and q0 + t d2 (0 <= s, t <= 1) from r = p0 - q0,
/// with `inv_a` = 1/|d1|^2 and `inv_e` = 1/|d2|^2 given (0 for a zero-length segment): the
/// candidates of [`segment_distance_flat`], each evaluated by the quadratic form
/// |r + s d1 - t d2|^2 instead of the points. The form loses digits only when the segments
/// nearly touch (an absolute error of about sqrt(eps) |r| in the distance, ~1e-5 mm for metre
/// sized segments at distance 0); at distances of a clearance limit it is exact to ~1e-12.
#[inline(always)]
pub fn distance2_known_lengths(r: &V3, d1: &V3, inv_a: f64, d2: &V3, inv_e: f64) -> f64 {
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let b = dot(d1, d2);
    let c = dot(d1, r);
    let f = dot(d2, r);
    let rr = dot(r, r);
    let q = |s: f64, t: f64| rr + s * (s * a + 2.0 * (c - t * b)) + t * (t * e - 2.0 * f);
    // Clamps and minima as compares and selects, one vector instruction each (f64::clamp and
    // f64::min also order NaNs, which cost three); the same values for finite operands.
    let unit = |x: f64| {
        let x = if x > 0.0 { x } else { 0.0 };
        if x < 1.0 {
            x
        } else {
            1.0
        }
    };
    let least = |x: f64, y: f64| if y < x { y } else { x };
    let mut best = q(0.0, unit(f * inv_e));
    best = least(best, q(1.0, unit((f + b) * inv_e)));
    best = least(best, q(unit(-c * inv_a), 0.0));
    best = least(best, q(unit((b - c) * inv_a), 1.0));
    // The interior candidate, by selects rather than branches (so that a loop of this over
    // many poses vectorises); a zero or negative denominator (parallel segments) leaves s and
    // t infinite or NaN, which fail the range test.
    let denom = a * e - b * b;
    let inv = 1.0 / denom;
    let s = (b * f - c * e) * inv;
    let t = (a * f - b * c) * inv;
    let inside = denom > 0.0 && (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t);
    let interior = q(s, t);
    best = if inside { least(best, interior) } else { best };
    if best > 0.0 {
        best
    } else {
        0.0
    }
}

/// A design's rails prepared for the link interference of the fast census
/// ([`Rails::link_clearance`], `hsm_engines::fast::links`): start points, directions and rail
/// vectors lambda_max a_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rails {
    a0: [V3; CHAINS],
    a: [V3; CHAINS],
    d: [V3; CHAINS],
    /// 1 / |rail|^2 (0 for a zero stroke).
    inv_len2: f64,
    /// Each rail's box (lower and upper corner).
    boxes: [(V3, V3); CHAINS],
}

/// The order in which a link meets the other chains' rails: neighbours first.
const OTHERS: [usize; 5] = [1, 5, 2, 4, 3];

/// How many pairs the link rule measures: each link against the other chains' rails and
/// links.
pub const LINK_PAIRS: usize = CHAINS * (CHAINS - 1) + CHAINS * (CHAINS - 1) / 2;

/// The bit of link `i` against the rail of chain `i + OTHERS[k]`: the first 30 bits.
const fn rail_bit(i: usize, k: usize) -> u32 {
    (OTHERS.len() * i + k) as u32
}

/// Every pair in the order of [`Rails::pairs`], each with its bit ([`LinkPair::bit`]).
const PAIR_ORDER: [(LinkPair, u32); LINK_PAIRS] = {
    let none = LinkPair {
        first: 0,
        second: 0,
        rail: true,
    };
    let mut out = [(none, 0); LINK_PAIRS];
    let (mut n, mut i) = (0, 0);
    while i < CHAINS {
        let mut k = 0;
        while k < OTHERS.len() {
            let pair = LinkPair {
                first: i,
                second: (i + OTHERS[k]) % CHAINS,
                rail: true,
            };
            out[n] = (pair, rail_bit(i, k));
            n += 1;
            k += 1;
        }
        let mut j = i + 1;
        while j < CHAINS {
            let pair = LinkPair {
                first: i,
                second: j,
                rail: false,
            };
            out[n] = (pair, Rails::link_pair_bit(i, j));
            n += 1;
            j += 1;
        }
        i += 1;
    }
    out
};

/// One pair of the link rule: link `first` against the rail (`rail`) or the link of chain
/// `second`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkPair {
    pub first: usize,
    pub second: usize,
    pub rail: bool,
}

impl LinkPair {
    /// Its bit in a `skip` mask.
    pub fn bit(&self) -> u32 {
        if self.rail {
            Rails::rail_pair_bit(self.first, self.second)
        } else {
            Rails::link_pair_bit(self.first, self.second)
        }
    }
}

/// 1 / x for a squared length, 0 for a zero one (a zero-length segment).
#[inline(always)]
pub fn inverse_length2(x: f64) -> f64 {
    if x > 0.0 {
        1.0 / x
    } else {
        0.0
    }
}

impl Rails {
    /// From rail start points `a0`, unit directions `a` and the stroke.
    pub fn new(a0: &[V3; CHAINS], a: &[V3; CHAINS], lambda_max: f64) -> Rails {
        let d = a.map(|x| x.map(|c| c * lambda_max));
        let len2 = lambda_max * lambda_max;
        let boxes = std::array::from_fn(|j| {
            let end = at(&a0[j], &d[j], 1.0);
            (
                std::array::from_fn(|c| a0[j][c].min(end[c])),
                std::array::from_fn(|c| a0[j][c].max(end[c])),
            )
        });
        Rails {
            a0: *a0,
            a: *a,
            d,
            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
            boxes,
        }
    }

    /// [`link_clearance_flat`] for this design's rails at one pose (slider positions `lambda`,
    /// platform joints `b`): every pair of [`Rails::pairs`] measured by
    /// [`distance2_known_lengths`], so the same minima to ~1e-12 relative and the same chains
    /// barring exact ties. The region rule of the fast census (`hsm_engines::fast::links`) measures
    /// the same pairs the same way, many poses at a time.
    pub fn link_clearance(&self, lambda: &[f64; CHAINS], b: &[V3; CHAINS]) -> LinkClearance {
        let slider: [V3; CHAINS] = std::array::from_fn(|i| at(&self.a0[i], &self.a[i], lambda[i]));
        let link: [V3; CHAINS] = std::array::from_fn(|i| sub(&b[i], &slider[i]));
        let inv: [f64; CHAINS] = std::array::from_fn(|i| inverse_length2(dot(&link[i], &link[i])));
        let mut best = [f64::INFINITY; 2];
        let mut out = LinkClearance::NONE;
        for p in Rails::pairs(0) {
            let (i, j) = (p.first, p.second);
            let (e2, slot, c) = if p.rail {
                let r = sub(&slider[i], &self.a0[j]);
                let e2 = distance2_known_lengths(&r, &link[i], inv[i], &self.d[j], self.inv_len2);
                (e2, 0, &mut out.link_rail)
            } else {
                let r = sub(&slider[i], &slider[j]);
                let e2 = distance2_known_lengths(&r, &link[i], inv[i], &link[j], inv[j]);
                (e2, 1, &mut out.link_link)
            };
            if e2 < best[slot] {
                best[slot] = e2;
                *c = Clearance {
                    distance: e2.sqrt(),
                    first: i,
                    second: j,
                };
            }
        }
        out
    }

    /// Start point of rail `j`.
    pub fn start(&self, j: usize) -> &V3 {
        &self.a0[j]
    }

    /// Rail `j` as a vector (lambda_max a_j).
    pub fn rail(&self, j: usize) -> &V3 {
        &self.d[j]
    }

    /// 1 / |rail|^2 (0 for a zero stroke), the `inv_e` of a rail in [`distance2_known_lengths`].
    pub fn inv_len2(&self) -> f64 {
        self.inv_len2
    }

    /// The link-to-rail and link-to-link pairs whose bit is not set in `skip`, in the order
    /// every fast path measures them (which decides between exact ties): for each link i,
    /// the other chains' rails, neighbours first (`OTHERS`), then links j > i.
    pub fn pairs(skip: u64) -> impl Iterator<Item = LinkPair> {
        PAIR_ORDER
            .into_iter()
            .filter(move |(_, bit)| skip & (1u64 << bit) == 0)
            .map(|(p, _)| p)
    }

    /// The bit of a `skip` mask ([`Rails::pairs`]) for link `i` against rail `j`.
    pub fn rail_pair_bit(i: usize, j: usize) -> u32 {
        let o = (j + CHAINS - i) % CHAINS;
        let k = OTHERS.iter().position(|&x| x == o).expect("another chain");
        rail_bit(i, k)
    }

    /// The bit of a `skip` mask ([`Rails::pairs`]) for links `i` and `j` (i < j).
    pub const fn link_pair_bit(i: usize, j: usize) -> u32 {
        debug_assert!(i < j && j < CHAINS);
        // Pairs (i, j > i) in order: 30 + the number of pairs before row i, + (j - i - 1).
        (30 + i * (2 * CHAINS - i - 1) / 2 + (j - i - 1)) as u32
    }

    /// The pairs that cannot come closer than `below` anywhere in a region, as a `skip` mask
    /// for [`Rails::pairs`]: `lo[i]` and `hi[i]` bound every point of link `i`
    /// (its slider and platform joint) over the region's reachable poses, so its distance from
    /// rail `j` (or link `j`) is at least the distance of their axis-aligned boxes.
    #[inline(always)]
    pub fn region_skips(&self, lo: &[V3; CHAINS], hi: &[V3; CHAINS], below: [f64; 2]) -> u64 {
        let mut skip = 0u64;
        for (p, bit) in PAIR_ORDER {
            let (i, j) = (p.first, p.second);
            let link = (lo[i], hi[i]);
            let apart = if p.rail {
                boxes_apart(&link, &self.boxes[j], below[0])
            } else {
                boxes_apart(&link, &(lo[j], hi[j]), below[1])
            };
            skip |= (apart as u64) << bit;
        }
        skip
    }

    /// The far end A0_j + lambda_max a_j of rail `j`.
    #[inline(always)]
    pub fn end(&self, j: usize) -> V3 {
        at(&self.a0[j], &self.d[j], 1.0)
    }

    /// The box (lower and upper corner) of rail `j`.
    #[inline(always)]
    pub fn rail_box(&self, j: usize) -> (V3, V3) {
        self.boxes[j]
    }
}

/// Whether two axis-aligned boxes (lower and upper corners) are more than `below` apart (with
/// the slack `SAFE`, so that rounding in the boxes never makes the answer wrong).
#[inline(always)]
pub fn boxes_apart(a: &(V3, V3), b: &(V3, V3), below: f64) -> bool {
    let gap2: f64 = (0..3)
        .map(|c| {
            let g = (a.0[c] - b.1[c]).max(b.0[c] - a.1[c]).max(0.0);
            g * g
        })
        .sum();
    let r = below * SAFE;
    gap2 > r * r
}

/// Relative slack of the conservative skips of [`Rails::region_skips`] (far above the
/// rounding of the bounds, far below any distance that matters).
const SAFE: f64 = 1.0 + 1e-9;

/// Link interference at one solved pose.
pub fn link_clearance(g: &Geometry, sol: &IkSolution) -> LinkClearance {
    let f = |v: &Vec3| [v.x, v.y, v.z];
    link_clearance_flat(
        &g.a0.each_ref().map(f),
        &g.a.each_ref().map(f),
        g.lambda_max,
        &sol.lambda,
        &sol.b.each_ref().map(f),
    )
}

/// Link interference over a region: the smallest of each measure and the poses (indices into
/// `region.poses`) where they occur.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionLinkClearance {
    pub link_rail: Clearance,
    /// Pose of the smallest link-to-rail distance.
    pub link_rail_pose: usize,
    pub link_link: Clearance,
    /// Pose of the smallest link-to-link distance.
    pub link_link_pose: usize,
    /// Region poses without inverse kinematics (not measured; the workspace rule fails them).
    pub unreachable: usize,
}

impl RegionLinkClearance {
    /// Nothing measured yet.
    pub const NONE: RegionLinkClearance = RegionLinkClearance {
        link_rail: Clearance::NONE,
        link_rail_pose: 0,
        link_link: Clearance::NONE,
        link_link_pose: 0,
        unreachable: 0,
    };

    /// Accumulate region pose `pose`: its clearances, or None when it has no inverse
    /// kinematics. Every engine's region minimum goes through here.
    #[inline]
    pub fn record(&mut self, pose: usize, c: Option<&LinkClearance>) {
        let Some(c) = c else {
            self.unreachable += 1;
            return;
        };
        if c.link_rail.distance < self.link_rail.distance {
            self.link_rail = c.link_rail;
            self.link_rail_pose = pose;
        }
        if c.link_link.distance < self.link_link.distance {
            self.link_link = c.link_link;
            self.link_link_pose = pose;
        }
    }
}

/// Link interference over every reachable pose of `region`.
pub fn region_link_clearance(g: &Geometry, region: &Region) -> RegionLinkClearance {
    let mut out = RegionLinkClearance::NONE;
    for (k, p) in region.poses.iter().enumerate() {
        let c = inverse(g, p).ok().map(|sol| link_clearance(g, &sol));
        out.record(k, c.as_ref());
    }
    out
}
