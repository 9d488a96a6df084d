//! The link-interference rule on the workspace grid: the verdict of [`super::interferes`] at
//! every inside point, computed exactly but mostly for whole blocks of points at once.
//!
//! ## Why a block can be decided at one point
//! At a point p every link is the segment A_i(p) B_i(p), with B_i(p) = p + R B'_i and the
//! slider A_i(p) = A_i,0 + lambda_i(p) a_i. Between two points p and q of one orientation the
//! point at parameter s of link i moves by at most r_i = max(|p - q|, |lambda_i(p) -
//! lambda_i(q)|) (both ends move by at most that, and so does every convex combination); the
//! rails do not move. The distance between two segments changes by no more than the largest
//! move of their points, so for every point q of a block, with p one of its points (the
//! representative),
//!
//! `dist_q(link i, rail j) >= dist_p(link i, rail j) - r_i` and
//! `dist_q(link i, link j) >= dist_p(link i, link j) - r_i - r_j`,
//!
//! r_i a bound on the largest such move over the block (from its bounding box and the range of
//! each lambda_i), and the same with `+` as upper bounds. A pair
//! whose lower bound clears the limit by [`MARGIN`] cannot make any point of the block
//! interfere and is dropped; a pair whose upper bound is below the limit by [`MARGIN`] makes
//! every point interfere. The pairs left are tried again on the two halves of the block, down
//! to single points, where a pair within [`MARGIN`] of the limit (or a point whose f64
//! inverse kinematics fails here) is decided by [`super::interferes`] itself. The distances
//! are the exact [`segment_distance_flat`] of the rule; the margin, 1e-6 mm, is far above
//! their rounding (~1e-12 mm), so the verdicts are those of [`super::interferes`] at every
//! point.
//!
//! Blocks start as [`TILE`] x [`TILE`] columns of the slab's layers: about 45 segment
//! distances per block where the links are well clear (the paper designs everywhere), instead
//! of 45 per point.

use super::interferes;
use hsm_engines::engine::PositionGrid;
use hsm_engines::fast::lanes::{F8, M8, WIDTH};
use hsm_model::collision::segment_distance_flat;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Frame;
use hsm_model::math::V3;
use hsm_model::math::{Mat3, Real, Vec3, CHAINS};

/// Points per side (x and y) of a first block: one lane per x.
pub const TILE: usize = WIDTH;

/// How far (mm) a bound must clear the limit before it decides without the exact rule.
pub const MARGIN: Real = 1e-6;

/// One pair of the rule: link `i` against rail `j` or against link `j` (i < j).
#[derive(Debug, Clone, Copy)]
struct Pair {
    i: u8,
    j: u8,
    link: bool,
}

/// Every pair of the rule: 30 link-to-rail, 15 link-to-link.
fn all_pairs() -> Vec<Pair> {
    let mut v = Vec::with_capacity(45);
    for i in 0..CHAINS {
        for j in 0..CHAINS {
            if j != i {
                v.push(Pair {
                    i: i as u8,
                    j: j as u8,
                    link: false,
                });
            }
        }
        for j in i + 1..CHAINS {
            v.push(Pair {
                i: i as u8,
                j: j as u8,
                link: true,
            });
        }
    }
    v
}

/// An inside point: its index in the block's grid, position and slider positions.
#[derive(Debug, Clone, Copy)]
struct Point {
    at: usize,
    p: V3,
    lambda: [Real; CHAINS],
}

/// The rule for one design at one orientation.
#[derive(Debug, Clone)]
pub struct LinkRule {
    geometry: Geometry,
    rotation: Mat3,
    clearance: Real,
    a0: [V3; CHAINS],
    a: [V3; CHAINS],
    rail_end: [V3; CHAINS],
    /// R B'_i.
    rb: [V3; CHAINS],
    pairs: Vec<Pair>,
}

fn flat(v: &Vec3) -> V3 {
    [v.x, v.y, v.z]
}

impl LinkRule {
    /// The rule with limit `clearance` (mm) for geometry `g` at `rotation`.
    pub fn new(g: &Geometry, rotation: &Mat3, clearance: Real) -> LinkRule {
        let a0 = g.a0.each_ref().map(flat);
        let a = g.a.each_ref().map(flat);
        LinkRule {
            geometry: *g,
            rotation: *rotation,
            clearance,
            a0,
            a,
            rail_end: std::array::from_fn(|i| {
                std::array::from_fn(|k| a0[i][k] + g.lambda_max * a[i][k])
            }),
            rb: std::array::from_fn(|i| flat(&(rotation * g.bp[i]))),
            pairs: all_pairs(),
        }
    }

    /// The exact rule at one point.
    fn exact(&self, p: &V3) -> bool {
        let frame = Frame {
            position: Vec3::new(p[0], p[1], p[2]),
            rotation: self.rotation,
        };
        interferes(&self.geometry, &frame, self.clearance)
    }

    /// The slider positions of chain `i` at the [`WIDTH`] points (x[j], y, z), and where the
    /// loop has a real root.
    fn lambdas(&self, x: &F8, y: Real, z: Real) -> ([F8; CHAINS], M8) {
        let g = &self.geometry;
        let mut out = [F8::splat(0.0); CHAINS];
        let mut real = M8::splat(true);
        for (i, o) in out.iter_mut().enumerate() {
            let d0 = *x + F8::splat(self.rb[i][0] - self.a0[i][0]);
            let d1 = y + self.rb[i][1] - self.a0[i][1];
            let d2 = z + self.rb[i][2] - self.a0[i][2];
            let ad =
                F8::splat(self.a[i][0]) * d0 + F8::splat(self.a[i][1] * d1 + self.a[i][2] * d2);
            let disc = ad * ad - d0 * d0 + F8::splat(g.l[i] * g.l[i] - d1 * d1 - d2 * d2);
            let root = disc.ge(F8::splat(0.0));
            real = real.and(root);
            *o = ad - root.select(disc, F8::splat(0.0)).sqrt();
        }
        (out, real)
    }

    /// The grid indices of the points of `grid` that interfere, among those in the workspace
    /// (`inside[k]` nonzero for point k, grid order), in increasing order.
    pub fn interfering(&self, grid: &PositionGrid, inside: &[u8]) -> Vec<usize> {
        assert_eq!(inside.len(), grid.len(), "one inside byte per point");
        // A run of a row holds an inside point: eight bytes at a time (a run of the first
        // blocks is [`TILE`] points).
        let any_inside = |run: std::ops::Range<usize>| match inside.get(run.clone()) {
            Some(b) if b.len() == 8 => u64::from_ne_bytes(b.try_into().unwrap()) != 0,
            Some(b) => b.iter().any(|&f| f != 0),
            None => false,
        };
        let inside = |k: usize| inside[k] != 0;
        let [nx, ny, nz] = grid.n;
        let mut out = Vec::new();
        let mut points = Vec::with_capacity(TILE * TILE * nz);
        for ty in (0..ny).step_by(TILE) {
            for tx in (0..nx).step_by(TILE) {
                points.clear();
                for iz in 0..nz {
                    let z = grid.coordinate(2, iz);
                    for iy in ty..(ty + TILE).min(ny) {
                        let row = (iz * ny + iy) * nx;
                        let run = tx..(tx + TILE).min(nx);
                        if !any_inside(row + run.start..row + run.end) {
                            continue;
                        }
                        let y = grid.coordinate(1, iy);
                        let x = F8(std::array::from_fn(|j| {
                            grid.coordinate(0, (tx + j).min(nx - 1))
                        }));
                        let (lambda, real) = self.lambdas(&x, y, z);
                        for (j, ix) in run.enumerate() {
                            let at = row + ix;
                            if !inside(at) {
                                continue;
                            }
                            let p = [x.0[j], y, z];
                            if real.test(j) {
                                points.push(Point {
                                    at,
                                    p,
                                    lambda: std::array::from_fn(|i| lambda[i].0[j]),
                                });
                            } else if self.exact(&p) {
                                out.push(at);
                            }
                        }
                    }
                }
                self.block(&mut points, &self.pairs, &mut out);
            }
        }
        out.sort_unstable();
        out
    }

    /// Decide the points of one block for the pairs `pairs` (those not yet cleared for it).
    fn block(&self, pts: &mut [Point], pairs: &[Pair], out: &mut Vec<usize>) {
        if pts.is_empty() || pairs.is_empty() {
            return;
        }
        let rep = pts[pts.len() / 2];
        // The block's bounding box and the range of each slider position, in one pass (plain
        // comparisons: every value is finite).
        let (mut lo, mut hi) = (rep.p, rep.p);
        let (mut lam_lo, mut lam_hi) = (rep.lambda, rep.lambda);
        for q in pts.iter() {
            for k in 0..3 {
                lo[k] = if q.p[k] < lo[k] { q.p[k] } else { lo[k] };
                hi[k] = if q.p[k] > hi[k] { q.p[k] } else { hi[k] };
            }
            for i in 0..CHAINS {
                let l = q.lambda[i];
                lam_lo[i] = if l < lam_lo[i] { l } else { lam_lo[i] };
                lam_hi[i] = if l > lam_hi[i] { l } else { lam_hi[i] };
            }
        }
        // The largest move of each link's points over the block, bounded through the box: no
        // point is farther from the representative than the box's farthest corner, and no
        // slider moves more than its range allows.
        let moved = (0..3)
            .map(|k| {
                let e = (hi[k] - rep.p[k]).max(rep.p[k] - lo[k]);
                e * e
            })
            .sum::<Real>()
            .sqrt();
        let r: [Real; CHAINS] = std::array::from_fn(|i| {
            moved
                .max(lam_hi[i] - rep.lambda[i])
                .max(rep.lambda[i] - lam_lo[i])
        });
        let slider: [V3; CHAINS] = std::array::from_fn(|i| {
            std::array::from_fn(|k| self.a0[i][k] + rep.lambda[i] * self.a[i][k])
        });
        let b: [V3; CHAINS] =
            std::array::from_fn(|i| std::array::from_fn(|k| rep.p[k] + self.rb[i][k]));
        let single = pts.len() == 1;
        let mut open: Vec<Pair> = Vec::new();
        let mut ambiguous = false;
        for &pair in pairs {
            let (i, j) = (pair.i as usize, pair.j as usize);
            let (dist, reach) = if pair.link {
                let d = segment_distance_flat(&slider[i], &b[i], &slider[j], &b[j]).distance;
                (d, r[i] + r[j])
            } else {
                let d = segment_distance_flat(&slider[i], &b[i], &self.a0[j], &self.rail_end[j])
                    .distance;
                (d, r[i])
            };
            if dist - reach >= self.clearance + MARGIN {
                continue; // clear everywhere in the block
            }
            if dist + reach < self.clearance - MARGIN {
                // too close everywhere in the block
                out.extend(pts.iter().map(|q| q.at));
                return;
            }
            if single {
                ambiguous = true;
                break;
            }
            open.push(pair);
        }
        if single {
            if ambiguous && self.exact(&rep.p) {
                out.push(rep.at);
            }
            return;
        }
        if open.is_empty() {
            return;
        }
        // Halve the block across its longest side and try the open pairs on each half.
        let k = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mid = 0.5 * (lo[k] + hi[k]);
        let mut split = 0;
        for t in 0..pts.len() {
            if pts[t].p[k] <= mid {
                pts.swap(t, split);
                split += 1;
            }
        }
        // Points all on one side (equal coordinates): split by count.
        if split == 0 || split == pts.len() {
            split = pts.len() / 2;
        }
        let (a, rest) = pts.split_at_mut(split);
        self.block(a, &open, out);
        self.block(rest, &open, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsm_model::design::Design;
    use hsm_model::math::rotation_xyz;

    /// The block verdicts equal the exact rule at every reachable point, for limits at which
    /// few, some and all points interfere.
    #[test]
    fn block_verdicts_equal_the_exact_rule() {
        let d = Design::paper_initial();
        let g = Geometry::from_design(&d);
        let rotation = rotation_xyz(0.1, -0.05, 0.2);
        let b = super::super::bounds::workspace_box(&g, &rotation);
        let n = 20;
        let h = super::super::grid::cell_size(&b, n);
        let grid = PositionGrid {
            lo: b.lo,
            step: h,
            first: [0, 0, 6],
            n: [n, n, 5],
        };
        for clearance in [10.0, 50.0, 150.0] {
            let rule = LinkRule::new(&g, &rotation, clearance);
            let reachable = |k: usize| {
                let p = grid.point(k);
                hsm_model::kinematics::inverse_frame(
                    &g,
                    &Frame {
                        position: p,
                        rotation,
                    },
                )
                .is_ok()
            };
            let mask: Vec<u8> = (0..grid.len()).map(|k| reachable(k) as u8).collect();
            let got = rule.interfering(&grid, &mask);
            let want: Vec<usize> = (0..grid.len())
                .filter(|&k| reachable(k))
                .filter(|&k| {
                    let p = grid.point(k);
                    interferes(
                        &g,
                        &Frame {
                            position: p,
                            rotation,
                        },
                        clearance,
                    )
                })
                .collect();
            assert_eq!(got, want, "limit {clearance}");
            let all = (0..grid.len()).filter(|&k| reachable(k)).count();
            eprintln!("limit {clearance}: {} of {all} interfere", want.len());
            if clearance == 50.0 {
                // reachable points, out of stroke included: some links pass close to a rail
                assert!(!want.is_empty() && want.len() < all, "limit {clearance}");
            }
        }
    }
}
