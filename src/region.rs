//! The central region of the workspace over which GEAF is averaged (MODEL.md, eq. 27).

use crate::design::RegionSpec;
use crate::geometry::Geometry;
use crate::kinematics::Pose;
use crate::math::{Real, Vec3};

/// The region poses of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Heights of OC with the sliders at 0 and lambda_max.
    pub z_limits: (Real, Real),
    /// Region centre.
    pub centre: Vec3,
    /// The poses: for each of the 9 points (centre first, then the box vertices with x varying
    /// fastest), every orientation (theta, psi, phi) with phi varying fastest.
    pub poses: Vec<Pose>,
}

/// The 9 points of the region around `centre`: the centre, then the 8 box vertices.
pub fn region_points(centre: Vec3, spec: &RegionSpec) -> [Vec3; 9] {
    let mut pts = [centre; 9];
    for (v, p) in pts.iter_mut().skip(1).enumerate() {
        let sx = if v & 1 == 0 { -1.0 } else { 1.0 };
        let sy = if v & 2 == 0 { -1.0 } else { 1.0 };
        let sz = if v & 4 == 0 { -1.0 } else { 1.0 };
        *p = centre + Vec3::new(sx * spec.half_x, sy * spec.half_y, sz * spec.half_z);
    }
    pts
}

/// Region centre height for the given z limits.
pub fn centre_height(z_limits: (Real, Real), spec: &RegionSpec) -> Real {
    z_limits.0 + (z_limits.1 - z_limits.0) * spec.height_fraction
}

/// The region's orientations (theta, psi, phi), phi varying fastest: the one enumeration of
/// region orientations every engine uses.
pub fn orientations(spec: &RegionSpec) -> impl Iterator<Item = [Real; 3]> {
    let levels = spec.angle_levels();
    let n = levels.len();
    (0..n * n * n).map(move |k| [levels[k / (n * n)], levels[(k / n) % n], levels[k % n]])
}

/// The region poses around `centre` in [`Region`] order: each of the 9 points
/// ([`region_points`]), every orientation ([`orientations`]) at each. With `centre` at the
/// origin these are the poses relative to the region centre.
pub fn poses_around(centre: Vec3, spec: &RegionSpec) -> impl Iterator<Item = Pose> + '_ {
    region_points(centre, spec).into_iter().flat_map(move |p| {
        orientations(spec).map(move |[t, s, f]| Pose::new(p.x, p.y, p.z, t, s, f))
    })
}

impl Region {
    /// The region of a geometry, or `None` when its z limits do not exist (a link cannot reach
    /// the centred pose at lambda = 0 or lambda_max).
    pub fn new(g: &Geometry, spec: &RegionSpec) -> Option<Region> {
        let z_limits = g.z_limits()?;
        let centre = Vec3::new(0.0, 0.0, centre_height(z_limits, spec));
        let poses = poses_around(centre, spec).collect();
        Some(Region {
            z_limits,
            centre,
            poses,
        })
    }
}
