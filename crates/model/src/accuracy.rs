//! The accuracy measures: EAF = sqrt(det(E E^T)) at a pose (paper eq. 26) and GEAF, its mean
//! over the central region (eq. 27).
//!
//! ## The determinant shortcut
//! Write E = J K with K = [I6 M N1 N2]. Row i of K is non-zero only in the columns of chain i,
//! so K K^T is diagonal with
//! `D_ii = 1 + 1/c_i^2 + |R^T n_i|^2/c_i^2 + |n_i|^2/c_i^2 = 1 + 3/c_i^2` (n_i is a unit
//! vector and R is orthogonal). Hence E E^T = J D J^T and
//! `det(E E^T) = det(J)^2 prod(1 + 3/c_i^2)`. With J^-1 = diag(1/c_i) G, where G has rows
//! `[n_i^T, (n_i x B_iC)^T]`, `det(J) = prod(c_i) / det(G)`, so
//!
//! `EAF = prod_i sqrt(c_i^2 + 3) / |det G|`,
//!
//! a 6x6 determinant and no SVD. [`eaf_determinant`] uses it; [`eaf_svd`] takes the product of
//! the singular values of E, and the tests check that the two agree.

use crate::error_model::{error_matrix, is_singular_with, plucker_matrix};
use crate::geometry::Geometry;
use crate::kinematics::{inverse_frame, Frame, IkSolution, Pose};
use crate::math::{Real, CHAINS};
use crate::region::Region;
use serde::Serialize;

/// What a pose is for a design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseStatus {
    /// Reachable, within stroke, not singular.
    Ok,
    /// Reachable but some slider is outside [0, lambda_max] (EAF is still defined).
    OutOfStroke,
    /// Some loop equation has no real root.
    Unreachable,
    /// Reachable but singular (EAF infinite).
    Singular,
}

impl PoseStatus {
    /// Stable numeric code (shared with the GPU shaders).
    pub fn code(self) -> u32 {
        match self {
            PoseStatus::Ok => 0,
            PoseStatus::OutOfStroke => 1,
            PoseStatus::Unreachable => 2,
            PoseStatus::Singular => 3,
        }
    }

    /// Inverse of [`PoseStatus::code`].
    pub fn from_code(c: u32) -> Option<PoseStatus> {
        Some(match c {
            0 => PoseStatus::Ok,
            1 => PoseStatus::OutOfStroke,
            2 => PoseStatus::Unreachable,
            3 => PoseStatus::Singular,
            _ => return None,
        })
    }

    /// Name as written in tables.
    pub fn name(self) -> &'static str {
        match self {
            PoseStatus::Ok => "ok",
            PoseStatus::OutOfStroke => "out_of_stroke",
            PoseStatus::Unreachable => "unreachable",
            PoseStatus::Singular => "singular",
        }
    }

    /// The status of a reachable pose: singular first, then in or out of stroke. Every engine
    /// classifies its poses through here (unreachable poses have no IK and are named directly).
    #[inline(always)]
    pub fn of_reachable(singular: bool, in_stroke: bool) -> PoseStatus {
        if singular {
            PoseStatus::Singular
        } else if in_stroke {
            PoseStatus::Ok
        } else {
            PoseStatus::OutOfStroke
        }
    }

    /// The status of a point of the constant-orientation workspace (docs/model.md, Workspace) whose
    /// pose has status `self` and stroke verdict `in_stroke`: the first condition the point
    /// fails in the order a machine meets them, reach, then stroke, then singularity. It
    /// differs from the pose status only where a pose is singular out of stroke: a
    /// configuration with a slider off its rail, which the machine can never take, so its
    /// singularity does not count (the point is out of stroke). Inside points (ok) and so
    /// every volume are the same under both orders. The default
    /// `hsm_engines::engine::Engine::position_statuses` and the GPU's host decisions classify
    /// through here; the fast kernel and the workspace shader test the stroke before they form
    /// G (the conformance suite checks every engine at singular points in and out of stroke).
    #[inline(always)]
    pub fn at_position(self, in_stroke: bool) -> PoseStatus {
        match self {
            PoseStatus::Singular if !in_stroke => PoseStatus::OutOfStroke,
            s => s,
        }
    }

    /// [`PoseStatus::at_position`] of the pose at `frame` of geometry `g` whose pose status is
    /// `self`, for callers without the stroke verdict: the f64 inverse kinematics gives it,
    /// asked only where it can matter (a singular pose).
    pub fn at_position_of(self, g: &Geometry, frame: &Frame) -> PoseStatus {
        match self {
            PoseStatus::Singular => {
                self.at_position(inverse_frame(g, frame).is_ok_and(|sol| sol.in_stroke))
            }
            s => s,
        }
    }

    /// Whether the IK has a solution.
    pub fn reachable(self) -> bool {
        !matches!(self, PoseStatus::Unreachable)
    }
}

/// EAF at one pose, with what the inverse kinematics found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EafSample {
    pub status: PoseStatus,
    /// EAF; +infinity when unreachable or singular, never NaN.
    pub eaf: Real,
    /// Slider positions when reachable.
    pub lambda: Option<[Real; CHAINS]>,
    /// Whether every slider is within stroke (false when unreachable).
    pub in_stroke: bool,
}

/// How EAF is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EafMethod {
    /// Product of the singular values of the full 6x48 E (the reference).
    Svd,
    /// prod sqrt(c_i^2 + 3) / |det G| (see the module docs).
    Determinant,
}

fn classify(sol: &IkSolution, singular: bool) -> PoseStatus {
    PoseStatus::of_reachable(singular, sol.in_stroke)
}

/// EAF at `pose` by the chosen method.
pub fn eaf(g: &Geometry, pose: &Pose, method: EafMethod) -> EafSample {
    eaf_at(g, &Frame::from(pose), method)
}

/// EAF at a frame (position and rotation matrix) by the chosen method.
pub fn eaf_at(g: &Geometry, frame: &Frame, method: EafMethod) -> EafSample {
    let sol = match inverse_frame(g, frame) {
        Ok(s) => s,
        Err(_) => {
            return EafSample {
                status: PoseStatus::Unreachable,
                eaf: Real::INFINITY,
                lambda: None,
                in_stroke: false,
            }
        }
    };
    let value = match method {
        EafMethod::Svd => error_matrix(&sol, &frame.position, &frame.rotation)
            // A non-finite E has no SVD (nalgebra's would not return): no value.
            .filter(|e| e.iter().all(|v| v.is_finite()))
            .map(|e| e.svd(false, false).singular_values.product()),
        EafMethod::Determinant => {
            let gm = plucker_matrix(&sol, &frame.position);
            let det = gm.determinant();
            (!is_singular_with(&sol, &gm, det)).then(|| {
                let num: Real = sol.c.iter().map(|c| (c * c + 3.0).sqrt()).product();
                num / det.abs()
            })
        }
    };
    let status = classify(&sol, value.is_none());
    EafSample {
        status,
        eaf: value.filter(|v| v.is_finite()).unwrap_or(Real::INFINITY),
        lambda: Some(sol.lambda),
        in_stroke: sol.in_stroke,
    }
}

/// EAF by the SVD of E (the reference).
pub fn eaf_svd(g: &Geometry, pose: &Pose) -> EafSample {
    eaf(g, pose, EafMethod::Svd)
}

/// EAF by the determinant shortcut.
pub fn eaf_determinant(g: &Geometry, pose: &Pose) -> EafSample {
    eaf(g, pose, EafMethod::Determinant)
}

/// GEAF over a region, with the workspace census of its poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GeafResult {
    /// Mean EAF over the region; +infinity when some pose is unreachable or singular.
    pub geaf: Real,
    /// Number of region poses.
    pub poses: usize,
    /// Poses with no inverse kinematics.
    pub unreachable: usize,
    /// Reachable poses with a slider outside [0, lambda_max] (singular ones included).
    pub out_of_stroke: usize,
    /// Reachable poses at a singular configuration.
    pub singular: usize,
    /// Largest slider travel beyond [0, lambda_max] over reachable poses (mm, 0 if none).
    pub stroke_excess: Real,
}

impl GeafResult {
    /// Accumulate one pose.
    pub fn add(&mut self, s: &EafSample, lambda_max: Real) {
        self.add_times(1, s, lambda_max);
    }

    /// [`GeafResult::add`] for `times` poses with the same evaluation (a pose of the region's
    /// mirror half, [`crate::region::MIRROR_HALF`]).
    pub fn add_times(&mut self, times: usize, s: &EafSample, lambda_max: Real) {
        let excess = s.lambda.map_or(0.0, |l| {
            l.iter()
                .fold(0.0, |m: Real, &v| m.max(-v).max(v - lambda_max))
        });
        self.record_times(times, s.status, s.in_stroke, excess, s.eaf);
    }

    /// Accumulate one pose from its status, stroke flag, stroke excess (mm; ignored when
    /// unreachable) and EAF. Every engine's census counts through here.
    #[inline(always)]
    pub fn record(&mut self, status: PoseStatus, in_stroke: bool, stroke_excess: Real, eaf: Real) {
        self.record_times(1, status, in_stroke, stroke_excess, eaf);
    }

    /// [`GeafResult::record`] for `times` poses with the same evaluation (the fast census's
    /// mirror images, [`crate::region::MIRROR_HALF`]): counts grow by `times` and the sum by
    /// `times * eaf`, exact for 1 and 2.
    #[inline(always)]
    pub fn record_times(
        &mut self,
        times: usize,
        status: PoseStatus,
        in_stroke: bool,
        stroke_excess: Real,
        eaf: Real,
    ) {
        self.poses += times;
        self.geaf += times as Real * eaf;
        match status {
            PoseStatus::Unreachable => {
                self.unreachable += times;
                return;
            }
            PoseStatus::Singular => self.singular += times,
            PoseStatus::OutOfStroke | PoseStatus::Ok => {}
        }
        if !in_stroke {
            self.out_of_stroke += times;
        }
        self.stroke_excess = self.stroke_excess.max(stroke_excess);
    }

    /// An empty accumulator.
    pub fn empty() -> GeafResult {
        GeafResult {
            geaf: 0.0,
            poses: 0,
            unreachable: 0,
            out_of_stroke: 0,
            singular: 0,
            stroke_excess: 0.0,
        }
    }

    /// An unfinished census of `poses` poses from its counts: `sum` is the sum of EAF over the
    /// poses that are neither unreachable nor singular, as [`GeafResult::record`] accumulates
    /// it before [`GeafResult::finish`] (a device census arrives this way).
    pub fn from_counts(
        poses: usize,
        sum: Real,
        unreachable: usize,
        out_of_stroke: usize,
        singular: usize,
        stroke_excess: Real,
    ) -> GeafResult {
        GeafResult {
            geaf: sum,
            poses,
            unreachable,
            out_of_stroke,
            singular,
            stroke_excess,
        }
    }

    /// Fold the unfinished census `other` of further poses into this one (counts and sums add,
    /// the stroke excess is the larger), as if its poses had been recorded here one by one.
    pub fn merge(&mut self, other: &GeafResult) {
        self.poses += other.poses;
        self.geaf += other.geaf;
        self.unreachable += other.unreachable;
        self.out_of_stroke += other.out_of_stroke;
        self.singular += other.singular;
        self.stroke_excess = self.stroke_excess.max(other.stroke_excess);
    }

    /// Turn the accumulated sum into the mean.
    pub fn finish(mut self) -> GeafResult {
        self.geaf = if self.poses == 0 || self.unreachable + self.singular > 0 {
            Real::INFINITY
        } else {
            self.geaf / self.poses as Real
        };
        self
    }

    /// Whether every region pose is in the workspace.
    pub fn all_in_workspace(&self) -> bool {
        self.poses > 0 && self.unreachable == 0 && self.out_of_stroke == 0
    }
}

/// GEAF of a geometry over its region, by the chosen EAF method.
pub fn geaf(g: &Geometry, region: &Region, method: EafMethod) -> GeafResult {
    let mut acc = GeafResult::empty();
    for p in &region.poses {
        acc.add(&eaf(g, p, method), g.lambda_max);
    }
    acc.finish()
}
