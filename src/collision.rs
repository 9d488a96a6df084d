//! The collision rules of MODEL.md ("Constraints"): exact segment-to-segment distance, the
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
use crate::math::{Real, Vec3, CHAINS};
use crate::region::Region;

// The limits these rules are held to are `[limits] actuator_width` and `link_clearance`
// (`crate::design::Limits`, MODEL.md's defaults 100 and 50 mm).

/// A point as a plain array.
pub type P3 = [f64; 3];

#[inline(always)]
fn sub(a: &P3, b: &P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn dot(a: &P3, b: &P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn at(p: &P3, d: &P3, s: f64) -> P3 {
    [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]]
}

#[inline(always)]
fn dist2(a: &P3, b: &P3) -> f64 {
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
fn project(p0: &P3, d: &P3, x: &P3) -> f64 {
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
pub fn segment_distance_flat(p0: &P3, p1: &P3, q0: &P3, q1: &P3) -> Closest {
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
    let mut out = Clearance::NONE;
    for i in 0..CHAINS {
        let j = (i + 1) % CHAINS;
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
    a0: &[P3; CHAINS],
    a: &[P3; CHAINS],
    lambda_max: f64,
    lambda: &[f64; CHAINS],
    b: &[P3; CHAINS],
) -> LinkClearance {
    let slider: [P3; CHAINS] = std::array::from_fn(|i| at(&a0[i], &a[i], lambda[i]));
    let rail_end: [P3; CHAINS] = std::array::from_fn(|i| at(&a0[i], &a[i], lambda_max));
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
fn distance2_known_lengths(r: &P3, d1: &P3, inv_a: f64, d2: &P3, inv_e: f64) -> f64 {
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let b = dot(d1, d2);
    let c = dot(d1, r);
    let f = dot(d2, r);
    let rr = dot(r, r);
    let q = |s: f64, t: f64| rr + s * (s * a + 2.0 * (c - t * b)) + t * (t * e - 2.0 * f);
    let mut best = q(0.0, (f * inv_e).clamp(0.0, 1.0));
    best = best.min(q(1.0, ((f + b) * inv_e).clamp(0.0, 1.0)));
    best = best.min(q((-c * inv_a).clamp(0.0, 1.0), 0.0));
    best = best.min(q(((b - c) * inv_a).clamp(0.0, 1.0), 1.0));
    let denom = a * e - b * b;
    if denom > 0.0 {
        let inv = 1.0 / denom;
        let s = (b * f - c * e) * inv;
        let t = (a * f - b * c) * inv;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            best = best.min(q(s, t));
        }
    }
    best.max(0.0)
}

/// A design's rails prepared for the per-pose link interference of the fast census
/// ([`Rails::link_clearance`]): start points, rail vectors lambda_max a_i, midpoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rails {
    a0: [P3; CHAINS],
    a: [P3; CHAINS],
    d: [P3; CHAINS],
    mid: [P3; CHAINS],
    /// 1 / |rail|^2 (0 for a zero stroke).
    inv_len2: f64,
    /// Half the length of each rail, a hair long (see [`SAFE`]).
    half_rail: [f64; CHAINS],
}

/// The order in which a link meets the other chains' rails and links: neighbours first, so
/// that the running minimum is small early and the separating-axis test skips far pairs.
const OTHERS: [usize; 5] = [1, 5, 2, 4, 3];

impl Rails {
    /// From rail start points `a0`, unit directions `a` and the stroke.
    pub fn new(a0: &[P3; CHAINS], a: &[P3; CHAINS], lambda_max: f64) -> Rails {
        let d = a.map(|x| x.map(|c| c * lambda_max));
        let len2 = lambda_max * lambda_max;
        Rails {
            a0: *a0,
            a: *a,
            d,
            mid: std::array::from_fn(|i| at(&a0[i], &d[i], 0.5)),
            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
            half_rail: d.map(|x| 0.5 * dot(&x, &x).sqrt() * SAFE),
        }
    }

    /// [`link_clearance_flat`] for this design's rails at one pose (slider positions `lambda`,
    /// platform joints `b`): the same minima to ~1e-12 relative (see
    /// [`distance2_known_lengths`]) and the same chains barring exact ties. Pairs that a
    /// separating axis (the line of their midpoints) shows to be farther apart than the
    /// running minimum are skipped. No allocation;
    /// about 0.5 us of CPU per pose (45 pairs before pruning; the exact [`link_clearance_flat`]
    /// takes about 1.3 us), so ~0.12 ms for a 243-pose region.
    #[inline]
    pub fn link_clearance(&self, lambda: &[f64; CHAINS], b: &[P3; CHAINS]) -> LinkClearance {
        self.link_clearance_below(lambda, b, f64::INFINITY)
    }

    /// [`Rails::link_clearance`] where only distances below `below` matter (the limit of the
    /// rule): a pair the separating axis shows to be at least `below` apart is skipped, so a
    /// measure with no pair closer than `below` reads exactly `below` (and its chains are 0, 0).
    /// Below it the minima are exact as in [`Rails::link_clearance`]. The fast census asks with
    /// the `link_clearance` limit: the verdict and a violation's numbers need nothing more, and
    /// most pairs of a buildable design are far beyond the limit.
    #[inline]
    pub fn link_clearance_below(
        &self,
        lambda: &[f64; CHAINS],
        b: &[P3; CHAINS],
        below: f64,
    ) -> LinkClearance {
        self.link_clearance_under(lambda, b, [below, below], 0)
    }

    /// [`Rails::link_clearance_below`] with separate limits for the link-to-rail and the
    /// link-to-link measure (`below = [rail, link]`) and the pairs of `skip` left out: bit
    /// [`Rails::rail_pair_bit`]`(i, j)` and [`Rails::link_pair_bit`]`(i, j)`, set by the caller
    /// only for pairs it has shown to be at least the limit apart (as [`Rails::region_skips`]
    /// does), so the result is that of [`Rails::link_clearance_below`] wherever a measure comes
    /// below its limit, and the limit itself (chains 0, 0) otherwise.
    ///
    /// Each pair is first tested by the spheres around the midpoints (half-lengths l / 2 and
    /// lambda_max / 2: no root, no dot products with the segment vectors), then by the
    /// separating axis, and only then measured.
    #[inline]
    pub fn link_clearance_under(
        &self,
        lambda: &[f64; CHAINS],
        b: &[P3; CHAINS],
        below: [f64; 2],
        skip: u64,
    ) -> LinkClearance {
        let slider: [P3; CHAINS] = std::array::from_fn(|i| at(&self.a0[i], &self.a[i], lambda[i]));
        let link: [P3; CHAINS] = std::array::from_fn(|i| sub(&b[i], &slider[i]));
        let mid: [P3; CHAINS] = std::array::from_fn(|i| at(&slider[i], &link[i], 0.5));
        let len2: [f64; CHAINS] = std::array::from_fn(|i| dot(&link[i], &link[i]));
        let inv: [f64; CHAINS] = std::array::from_fn(|i| {
            let x = len2[i];
            if x > 0.0 {
                1.0 / x
            } else {
                0.0
            }
        });
        // Half-lengths (a hair long, so the sphere test stays conservative under rounding).
        let half: [f64; CHAINS] = std::array::from_fn(|i| 0.5 * len2[i].sqrt() * SAFE);
        let mut out = LinkClearance::NONE;
        // Squared running minima and their roots, starting at the limits.
        let (mut rail_best, mut link_best) = (below[0] * below[0], below[1] * below[1]);
        let (mut rail_root, mut link_root) = (below[0], below[1]);
        // Sphere bound: distance >= |delta| - h1 - h2; then the separating-axis bound along
        // the line of the midpoints: segment k projects onto u = delta / |delta| as an
        // interval of half-width |v_k . u| / 2 (v_k the segment vector) around its midpoint,
        // so distance >= |delta| - (|v1.delta| + |v2.delta|) / (2 |delta|). Skip when either
        // exceeds the running minimum `root`.
        let far = |m1: &P3, v1: &P3, h1: f64, m2: &P3, v2: &P3, h2: f64, root: f64| {
            let delta = sub(m1, m2);
            let n2 = dot(&delta, &delta);
            let r = root * SAFE + h1 + h2;
            if n2 > r * r {
                return true;
            }
            let reach = 0.5 * (dot(v1, &delta).abs() + dot(v2, &delta).abs());
            n2 - reach > root * n2.sqrt()
        };
        for i in 0..CHAINS {
            for (k, o) in OTHERS.into_iter().enumerate() {
                let j = (i + o) % CHAINS;
                if skip & (1 << (5 * i + k)) != 0
                    || far(
                        &mid[i],
                        &link[i],
                        half[i],
                        &self.mid[j],
                        &self.d[j],
                        self.half_rail[j],
                        rail_root,
                    )
                {
                    continue;
                }
                let r = sub(&slider[i], &self.a0[j]);
                let e2 = distance2_known_lengths(&r, &link[i], inv[i], &self.d[j], self.inv_len2);
                if e2 < rail_best {
                    rail_best = e2;
                    rail_root = e2.sqrt();
                    out.link_rail = Clearance {
                        distance: 0.0,
                        first: i,
                        second: j,
                    };
                }
            }
            for j in i + 1..CHAINS {
                if skip & (1 << Rails::link_pair_bit(i, j)) != 0
                    || far(
                        &mid[i], &link[i], half[i], &mid[j], &link[j], half[j], link_root,
                    )
                {
                    continue;
                }
                let r = sub(&slider[i], &slider[j]);
                let e2 = distance2_known_lengths(&r, &link[i], inv[i], &link[j], inv[j]);
                if e2 < link_best {
                    link_best = e2;
                    link_root = e2.sqrt();
                    out.link_link = Clearance {
                        distance: 0.0,
                        first: i,
                        second: j,
                    };
                }
            }
        }
        out.link_rail.distance = rail_best.sqrt();
        out.link_link.distance = link_best.sqrt();
        out
    }

    /// The bit of [`Rails::link_clearance_under`]'s `skip` for link `i` against rail `j`.
    pub fn rail_pair_bit(i: usize, j: usize) -> u32 {
        let o = (j + CHAINS - i) % CHAINS;
        let k = OTHERS.iter().position(|&x| x == o).expect("another chain");
        (5 * i + k) as u32
    }

    /// The bit of [`Rails::link_clearance_under`]'s `skip` for links `i` and `j` (i < j).
    pub fn link_pair_bit(i: usize, j: usize) -> u32 {
        debug_assert!(i < j && j < CHAINS);
        // Pairs (i, j > i) in order: 30 + the number of pairs before row i, + (j - i - 1).
        (30 + i * (2 * CHAINS - i - 1) / 2 + (j - i - 1)) as u32
    }

    /// The pairs that cannot come closer than `below` anywhere in a region, as a `skip` mask
    /// for [`Rails::link_clearance_under`]: `lo[i]` and `hi[i]` bound every point of link `i`
    /// (its slider and platform joint) over the region's reachable poses, so its distance from
    /// rail `j` (or link `j`) is at least the distance of their axis-aligned boxes.
    pub fn region_skips(&self, lo: &[P3; CHAINS], hi: &[P3; CHAINS], below: [f64; 2]) -> u64 {
        let gap2 = |alo: &P3, ahi: &P3, blo: &P3, bhi: &P3| {
            (0..3)
                .map(|c| {
                    let g = (alo[c] - bhi[c]).max(blo[c] - ahi[c]).max(0.0);
                    g * g
                })
                .sum::<f64>()
        };
        let lim = |x: f64| {
            let r = x * SAFE;
            r * r
        };
        let mut skip = 0u64;
        for i in 0..CHAINS {
            for j in 0..CHAINS {
                if j == i {
                    continue;
                }
                let end = at(&self.a0[j], &self.d[j], 1.0);
                let rlo: P3 = std::array::from_fn(|c| self.a0[j][c].min(end[c]));
                let rhi: P3 = std::array::from_fn(|c| self.a0[j][c].max(end[c]));
                if gap2(&lo[i], &hi[i], &rlo, &rhi) > lim(below[0]) {
                    skip |= 1 << Rails::rail_pair_bit(i, j);
                }
                if j > i && gap2(&lo[i], &hi[i], &lo[j], &hi[j]) > lim(below[1]) {
                    skip |= 1 << Rails::link_pair_bit(i, j);
                }
            }
        }
        skip
    }
}

/// Relative slack of the conservative skips of [`Rails::link_clearance_under`] (far above the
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
