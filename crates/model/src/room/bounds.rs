//! The bounding box that provably contains the constant-orientation workspace.
//!
//! ## Derivation
//! At a reachable, in-stroke pose (OC, R) every chain i closes its loop: |B_i - A_i| = l_i with
//! B_i = OC + R B'_i and the slider A_i = A_i,0 + lambda_i a_i on the rail *segment*
//! [A_i,0, A_i,1] (0 <= lambda_i <= lambda_max). Hence
//!
//! `OC = A_i + (B_i - A_i) - R B'_i`, with `A_i - R B'_i` on the segment
//! `[A_i,0 - R B'_i, A_i,1 - R B'_i]` and `|B_i - A_i| = l_i`,
//!
//! so OC lies in the capsule of radius l_i around the rail segment shifted by -R B'_i (the
//! capsule is the Minkowski sum of the segment and a ball of radius l_i). The workspace lies in
//! the intersection of the six capsules, hence in the intersection of their axis-aligned
//! bounding boxes. The box of a capsule is exact: per axis, from the smaller endpoint
//! coordinate minus l_i to the larger plus l_i. Nothing else is assumed (the singularity rule
//! only removes points), so every point outside the box is unreachable or out of stroke; the
//! tests check that on random points.

use crate::geometry::Geometry;
use crate::math::{Mat3, Real, Vec3, CHAINS};
use serde::Serialize;

/// An axis-aligned box [lo, hi] (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Aabb {
    pub lo: [Real; 3],
    pub hi: [Real; 3],
}

impl Aabb {
    /// Whether every side has positive length.
    pub fn is_empty(&self) -> bool {
        (0..3).any(|k| !(self.hi[k] > self.lo[k]))
    }

    /// Side lengths (mm; 0 where empty).
    pub fn size(&self) -> [Real; 3] {
        std::array::from_fn(|k| (self.hi[k] - self.lo[k]).max(0.0))
    }

    /// Volume (mm^3; 0 when empty).
    pub fn volume(&self) -> Real {
        self.size().iter().product()
    }

    /// Whether `p` lies in the closed box.
    pub fn contains(&self, p: &Vec3) -> bool {
        (0..3).all(|k| p[k] >= self.lo[k] && p[k] <= self.hi[k])
    }

    /// The intersection with another box (may be empty).
    pub fn intersect(&self, o: &Aabb) -> Aabb {
        Aabb {
            lo: std::array::from_fn(|k| self.lo[k].max(o.lo[k])),
            hi: std::array::from_fn(|k| self.hi[k].min(o.hi[k])),
        }
    }
}

/// The box of chain i's capsule: positions of OC at which chain i can close its loop with its
/// slider inside the stroke, at orientation `rotation` (see the module docs).
pub fn chain_box(g: &Geometry, i: usize, rotation: &Mat3) -> Aabb {
    let rb = rotation * g.bp[i];
    let p0 = g.a0[i] - rb;
    let p1 = g.rail_end(i) - rb;
    let l = g.l[i];
    Aabb {
        lo: std::array::from_fn(|k| p0[k].min(p1[k]) - l),
        hi: std::array::from_fn(|k| p0[k].max(p1[k]) + l),
    }
}

/// The box that contains the workspace at orientation `rotation`: the intersection of the six
/// chains' capsule boxes. Empty when the capsules' boxes do not overlap (then so is the
/// workspace).
pub fn workspace_box(g: &Geometry, rotation: &Mat3) -> Aabb {
    (1..CHAINS).fold(chain_box(g, 0, rotation), |b, i| {
        b.intersect(&chain_box(g, i, rotation))
    })
}
