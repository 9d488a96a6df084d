//! Candidate poses for a calibration plan: read from a pose table, or drawn in the machine's
//! collision-free workspace around the region centre (positions uniform in a ball of radius
//! `reach`, each angle uniform in [-tilt, tilt]), reproducibly from a seed (Philox, one stream
//! per draw, so the pool does not depend on the thread count). A candidate must be reachable,
//! within stroke, regular (the singularity verdict of the error model) and collision-free
//! (every link at least the design's `[limits] link_clearance` from the other rails and links).

use crate::collision::link_clearance;
use crate::design::Problem;
use crate::error::AnalysisError;
use crate::error_model::error_matrix;
use crate::geometry::Geometry;
use crate::kinematics::{inverse, Pose};
use crate::math::{Mat6x48, Real, Vec3};
use crate::montecarlo::ball_point;
use crate::philox::TrialStream;
use crate::region::Region;
use rayon::prelude::*;

/// Stream tag of the pool's draws (the Philox key is the seed plus the tag).
pub const POOL_TAG: u64 = 0xCA1B_0000_0000_0001;
/// Draws per parallel batch.
const BATCH: u64 = 8192;
/// Draws per requested candidate before the pool gives up.
const DRAWS_PER_CANDIDATE: u64 = 200;

/// How to draw a pool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoolSpec {
    /// Candidates wanted.
    pub count: usize,
    /// Largest |angle| per axis, degrees.
    pub tilt_deg: Real,
    /// Radius of the ball of positions around the region centre, mm.
    pub reach_mm: Real,
    pub seed: u64,
}

/// Candidate poses with their error matrices E (unscaled).
#[derive(Debug, Clone, Default)]
pub struct Candidates {
    pub poses: Vec<Pose>,
    pub errors: Vec<Mat6x48>,
}

impl Candidates {
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }
}

/// E at a pose where a calibration measurement can be taken, or why not.
pub fn measurable(g: &Geometry, pose: &Pose, clearance: Real) -> Result<Mat6x48, &'static str> {
    let sol = inverse(g, pose).map_err(|_| "unreachable")?;
    if !sol.in_stroke {
        return Err("out of stroke");
    }
    let e = error_matrix(&sol, &pose.position, &pose.rotation()).ok_or("singular")?;
    let c = link_clearance(g, &sol);
    if c.link_rail.distance.min(c.link_link.distance) < clearance {
        return Err("a link closer than [limits] link_clearance to another rail or link");
    }
    Ok(e)
}

/// The candidates of a pose table; a pose where no measurement can be taken is bad input
/// naming its row (1-based, after the header).
pub fn from_poses(p: &Problem, poses: &[Pose]) -> Result<Candidates, AnalysisError> {
    let g = Geometry::from_design(&p.design);
    let errors = poses
        .par_iter()
        .enumerate()
        .map(|(i, pose)| {
            measurable(&g, pose, p.limits.link_clearance).map_err(|why| AnalysisError::Input {
                field: format!("candidates row {}", i + 1),
                reason: format!("the pose is {why}: no measurement can be taken there"),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Candidates {
        poses: poses.to_vec(),
        errors,
    })
}

/// Draw `t` of the pool: a position in the ball of radius `reach` around `centre` and three
/// angles in [-tilt, tilt].
pub fn draw_pose(spec: &PoolSpec, centre: &Vec3, t: u64) -> Pose {
    let mut s = TrialStream::new(spec.seed.wrapping_add(POOL_TAG), t);
    let (a, b, c) = (s.next_unit(), s.next_unit(), s.next_unit());
    let d = ball_point(spec.reach_mm, a, b, c);
    let tilt = spec.tilt_deg.to_radians();
    let mut angle = || tilt * (2.0 * s.next_unit() - 1.0);
    let (th, ps, ph) = (angle(), angle(), angle());
    Pose::new(
        centre.x + d[0],
        centre.y + d[1],
        centre.z + d[2],
        th,
        ps,
        ph,
    )
}

/// A pool drawn as [`PoolSpec`] says.
pub fn draw(p: &Problem, spec: &PoolSpec) -> Result<Candidates, AnalysisError> {
    let bad = |reason: String| AnalysisError::Input {
        field: "pool".into(),
        reason,
    };
    if spec.count == 0 {
        return Err(bad("must be at least 1 candidate".into()));
    }
    if !(spec.tilt_deg.is_finite() && (0.0..90.0).contains(&spec.tilt_deg)) {
        return Err(AnalysisError::Input {
            field: "tilt".into(),
            reason: format!("must be in [0, 90) degrees, got {}", spec.tilt_deg),
        });
    }
    if !(spec.reach_mm.is_finite() && spec.reach_mm >= 0.0) {
        return Err(AnalysisError::Input {
            field: "reach".into(),
            reason: format!("must be a finite length >= 0 mm, got {}", spec.reach_mm),
        });
    }
    let g = Geometry::from_design(&p.design);
    let region = Region::new(&g, &p.region).ok_or(AnalysisError::NoRegion)?;
    let clearance = p.limits.link_clearance;
    let mut out = Candidates::default();
    let limit = DRAWS_PER_CANDIDATE * spec.count as u64;
    let mut first = 0;
    while out.len() < spec.count && first < limit {
        let found: Vec<(Pose, Mat6x48)> = (first..first + BATCH)
            .into_par_iter()
            .filter_map(|t| {
                let pose = draw_pose(spec, &region.centre, t);
                measurable(&g, &pose, clearance).ok().map(|e| (pose, e))
            })
            .collect();
        for (pose, e) in found {
            if out.len() == spec.count {
                break;
            }
            out.poses.push(pose);
            out.errors.push(e);
        }
        first += BATCH;
    }
    if out.len() < spec.count {
        return Err(bad(format!(
            "only {} of {} draws within {} mm and {} deg of the region centre are measurable \
             (reachable, in stroke, regular, collision-free); {} were asked for",
            out.len(),
            first,
            spec.reach_mm,
            spec.tilt_deg,
            spec.count
        )));
    }
    Ok(out)
}
