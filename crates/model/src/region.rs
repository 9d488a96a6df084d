//! The central region of the workspace over which GEAF is averaged (docs/model.md, EAF and GEAF;
//! the paper's eq. 27).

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

/// The region points that stand for the whole region under the mirror y -> -y, each with the
/// number of region points it stands for: the centre (its own image) and the four box
/// vertices with y below the centre (each the image of the vertex with y above it).
///
/// Every nominal design is symmetric about the xz plane ([`crate::geometry::mirror_chain`]):
/// the mirror M = diag(1, -1, 1) takes chain (pair k, side s) onto chain (pair -k mod 3,
/// side -s), with the same rail direction, rail start and platform joint mirrored. A pose
/// (OC, R) and its image (M OC, M R M) therefore have the same link lengths, travels and
/// angles chain for chain (permuted), the same |det G| and the same EAF, the same stroke and
/// singularity verdicts and the same distances between links and rails. The region is closed
/// under the mirror: its box is centred on the z axis, and with R = R_x(theta) R_y(psi)
/// R_z(phi), M R M = R_x(-theta) R_y(psi) R_z(-phi), which is again a region orientation (the
/// levels are symmetric about 0). So the region's poses are those at these five points (every
/// orientation at each) with the vertices counted twice: 9 x n poses from 5 x n, and every
/// sum, count, maximum and minimum over the region follows from them. The reference engine
/// evaluates all the poses; the fast census uses this, and tests hold the two together.
pub const MIRROR_HALF: [(usize, usize); 5] = [(0, 1), (1, 2), (2, 2), (5, 2), (6, 2)];

/// The region poses that stand for the whole region ([`MIRROR_HALF`]) around `centre`, each
/// with the number of region poses it stands for: the centre's orientations (1 each), then
/// each lower vertex's (2 each).
pub fn mirror_half_poses(centre: Vec3, spec: &RegionSpec) -> Vec<(Pose, usize)> {
    mirror_half_points(centre, spec)
        .into_iter()
        .zip(MIRROR_HALF)
        .flat_map(|(p, (_, times))| {
            orientations(spec).map(move |[t, s, f]| (Pose::new(p.x, p.y, p.z, t, s, f), times))
        })
        .collect()
}

/// The [`MIRROR_HALF`] points of the region around `centre`, in its order.
pub fn mirror_half_points(centre: Vec3, spec: &RegionSpec) -> [Vec3; 5] {
    let points = region_points(centre, spec);
    MIRROR_HALF.map(|(k, _)| points[k])
}

/// The region pose (index in [`Region::poses`]) of pose `h` of the mirror half (index in
/// [`mirror_half_poses`]), with `nrot` orientations per point.
pub fn region_pose_of_half(h: usize, nrot: usize) -> usize {
    MIRROR_HALF[h / nrot].0 * nrot + h % nrot
}

/// The image under the mirror y -> -y of region point `k` (in [`region_points`] order).
pub fn mirror_point(k: usize) -> usize {
    if k == 0 {
        0
    } else {
        1 + ((k - 1) ^ 2)
    }
}

/// The image under the mirror y -> -y of region orientation `r` (in [`orientations`] order,
/// `levels` per axis): theta and phi change sign, psi stays.
pub fn mirror_orientation(r: usize, levels: usize) -> usize {
    let n = levels;
    let (a, b, c) = (r / (n * n), (r / n) % n, r % n);
    ((n - 1 - a) * n + b) * n + (n - 1 - c)
}

/// The orientations at the centre that stand for all of them under the mirror, each with the
/// number of the centre's orientations it stands for: the first `ceil(n / 2) n^2` in
/// [`orientations`] order (`levels` = n per axis, theta's index a slowest). The mirror
/// ([`mirror_orientation`]) takes theta's index a to n - 1 - a and keeps the centre, so the
/// orientations with a below the middle stand for themselves and their images (2 each, the
/// images past the middle), and those with a in the middle (n odd) for themselves only (1
/// each: their images, phi -> -phi, are in the middle too). A prefix, so that the fast
/// census's tables read them in place; 18 of the 27 at three levels.
pub fn centre_half_orientations(levels: usize) -> Vec<usize> {
    let n = levels;
    (0..n.div_ceil(2) * n * n)
        .map(|r| if 2 * (r / (n * n)) + 1 == n { 1 } else { 2 })
        .collect()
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
