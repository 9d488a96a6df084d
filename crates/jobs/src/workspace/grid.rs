//! Chunked evaluation of workspace points on an engine: the N^3 grid in slabs of z layers
//! (memory stays bounded: one slab per worker, never all N^3 poses), the plane sections,
//! and the z range on the axis (a fine scan refined by subdivision).
//!
//! The grid's statuses come from [`Engine::position_statuses`] (a status-only kernel on the
//! fast CPU engine; [`Engine::eaf_grid`] at those poses elsewhere); inside points (status ok)
//! then get the link-interference rule, block by block ([`super::interference`]: the verdict
//! of the collision hook [`super::interferes`] at every point). Where a limit is asked for, the
//! statuses and the accuracy verdict (the analytic 3 sigma of [`super::accuracy`] against the
//! limit) come together from [`Engine::accurate_positions`] (f64 on the host by default, on the
//! device on the GPU engine). The sections and the axis take the EAF and status of
//! each point through [`Engine::eaf_grid`].

use super::accuracy::PositionAccuracy;
use super::bounds::Aabb;
use super::interference::{LinkRule, TILE};
use hsm_engines::engine::{EafValue, Engine, PositionGrid};
use hsm_model::accuracy::PoseStatus;
use hsm_model::design::Design;
use hsm_model::error::EngineError;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{Frame, Pose};
use hsm_model::math::{Mat3, Real, Vec3};
use rayon::prelude::*;

/// Points per engine call at most (about 3 MB of poses on the default path), unless one z layer
/// is more: large enough for a GPU dispatch, small enough that a few slabs in flight stay cheap.
pub const CHUNK_POINTS: usize = 1 << 16;

/// z layers per slab: the link-interference rule decides blocks of [`TILE`]^2 columns of a
/// slab at once ([`LinkRule`]).
pub const SLAB_LAYERS: usize = TILE;

/// Bits of a grid cell's flag byte.
pub mod flag {
    /// The two low bits hold [`hsm_model::accuracy::PoseStatus::code`].
    pub const STATUS: u8 = 0b0011;
    /// Inside, but the link-interference rule fails.
    pub const INTERFERING: u8 = 0b0100;
    /// Inside and the largest 3 sigma position error is within the limit.
    pub const ACCURATE: u8 = 0b1000;
}

/// What is evaluated at each point: the design at one orientation on one engine.
#[derive(Clone, Copy)]
pub struct PointJob<'a> {
    pub engine: &'a dyn Engine,
    pub design: Design,
    pub geometry: Geometry,
    /// Orientation angles (rad) and the rotation they make.
    pub angles: Vec3,
    pub rotation: Mat3,
    /// The analytic 3 sigma model of the design's error budget.
    pub accuracy: PositionAccuracy,
    /// Largest 3 sigma position error allowed (um) on the grid, if asked for.
    pub max_error_um: Option<Real>,
    /// Link clearance of the interference rule (mm).
    pub link_clearance: Real,
}

/// The verdict at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    pub status: PoseStatus,
    /// EAF from the engine (+infinity when unreachable or singular).
    pub eaf: Real,
    /// Inside and interfering (the collision hook).
    pub interfering: bool,
    /// Largest 3 sigma position error (um), inside points only, when computed.
    pub error_um: Option<Real>,
}

impl PointState {
    /// In the workspace (status ok).
    pub fn inside(&self) -> bool {
        self.status == PoseStatus::Ok
    }

    /// The flag byte of a grid cell; `limit` is the accuracy limit when there is one.
    pub fn flags(&self, limit: Option<Real>) -> u8 {
        let mut f = self.status.code() as u8 & flag::STATUS;
        if self.inside() && self.interfering {
            f |= flag::INTERFERING;
        }
        if let (Some(lim), Some(e)) = (limit, self.error_um) {
            if self.inside() && e <= lim {
                f |= flag::ACCURATE;
            }
        }
        f
    }
}

impl PointJob<'_> {
    fn poses(&self, points: &[Vec3]) -> Vec<Pose> {
        points
            .iter()
            .map(|p| Pose {
                position: *p,
                angles: self.angles,
            })
            .collect()
    }

    /// Status and EAF of the points from the engine only, the status in the workspace's order
    /// ([`PoseStatus::at_position`]: a singular pose out of stroke is out of stroke, by the
    /// f64 inverse kinematics), as on the grid.
    pub fn statuses(&self, points: &[Vec3]) -> Result<Vec<EafValue>, EngineError> {
        let mut values = self
            .engine
            .eaf_grid(std::slice::from_ref(&self.design), &self.poses(points))?;
        for (v, p) in values.iter_mut().zip(points) {
            let frame = Frame {
                position: *p,
                rotation: self.rotation,
            };
            v.status = v.status.at_position_of(&self.geometry, &frame);
        }
        Ok(values)
    }

    /// The full verdict at each point; `with_error` computes the 3 sigma error at inside points
    /// (with or without a limit).
    pub fn evaluate(
        &self,
        points: &[Vec3],
        with_error: bool,
    ) -> Result<Vec<PointState>, EngineError> {
        let values = self.statuses(points)?;
        let model = with_error.then_some(&self.accuracy);
        Ok(values
            .par_iter()
            .zip(points)
            .with_min_len(1024)
            .map(|(v, p)| {
                let inside = v.status == PoseStatus::Ok;
                let frame = Frame {
                    position: *p,
                    rotation: self.rotation,
                };
                PointState {
                    status: v.status,
                    eaf: v.eaf,
                    interfering: inside
                        && super::interferes(&self.geometry, &frame, self.link_clearance),
                    error_um: model
                        .filter(|_| inside)
                        .and_then(|m| m.max_three_sigma(&self.geometry, &frame)),
                }
            })
            .collect())
    }

    /// The flag bytes of the N^3 cell centres of `bounds`, index (iz * N + iy) * N + ix: the
    /// statuses from [`Engine::position_statuses`] (with the accuracy verdict from
    /// [`Engine::accurate_positions`] where a limit is set), then at the inside points the
    /// link-interference rule ([`LinkRule`], the verdict of [`super::interferes`]). Evaluated in slabs of [`SLAB_LAYERS`] z layers, the
    /// slabs in parallel; the engine gets at most [`CHUNK_POINTS`] points (at least one layer)
    /// per call.
    pub fn grid_flags(&self, bounds: &Aabb, n: usize) -> Result<Vec<u8>, EngineError> {
        self.grid_flags_of(bounds, n, true)
    }

    /// The statuses only (the flag bytes without [`flag::INTERFERING`] and
    /// [`flag::ACCURATE`]): what the volume needs.
    pub fn grid_status_flags(&self, bounds: &Aabb, n: usize) -> Result<Vec<u8>, EngineError> {
        self.grid_flags_of(bounds, n, false)
    }

    fn grid_flags_of(&self, bounds: &Aabb, n: usize, all: bool) -> Result<Vec<u8>, EngineError> {
        let layer = n * n;
        let mut flags = vec![0u8; layer * n];
        let h = cell_size(bounds, n);
        let limit = self.max_error_um.filter(|_| all);
        let rule = all.then(|| LinkRule::new(&self.geometry, &self.rotation, self.link_clearance));
        let per_call = (CHUNK_POINTS / layer).max(1);
        flags
            .par_chunks_mut(SLAB_LAYERS * layer)
            .enumerate()
            .try_for_each(|(c, out)| -> Result<(), EngineError> {
                let z0 = c * SLAB_LAYERS;
                let layers = out.len() / layer;
                for (k, part) in out.chunks_mut(per_call * layer).enumerate() {
                    let grid = PositionGrid {
                        lo: bounds.lo,
                        step: h,
                        first: [0, 0, z0 + k * per_call],
                        n: [n, n, part.len() / layer],
                    };
                    if let Some(lim) = limit {
                        let states = self.engine.accurate_positions(
                            &self.design,
                            &self.angles,
                            &grid,
                            &self.accuracy,
                            lim,
                        )?;
                        for (o, (s, accurate)) in part.iter_mut().zip(&states) {
                            *o = s.code() as u8 & flag::STATUS;
                            if *accurate {
                                *o |= flag::ACCURATE;
                            }
                        }
                    } else {
                        let states =
                            self.engine
                                .position_statuses(&self.design, &self.angles, &grid)?;
                        for (o, s) in part.iter_mut().zip(&states) {
                            *o = s.code() as u8 & flag::STATUS;
                        }
                    }
                }
                let grid = PositionGrid {
                    lo: bounds.lo,
                    step: h,
                    first: [0, 0, z0],
                    n: [n, n, layers],
                };
                let ok = PoseStatus::Ok.code() as u8;
                if let Some(rule) = &rule {
                    let inside: Vec<u8> = out
                        .iter()
                        .map(|&f| u8::from(f & flag::STATUS == ok))
                        .collect();
                    for k in rule.interfering(&grid, &inside) {
                        out[k] |= flag::INTERFERING;
                    }
                }
                Ok(())
            })?;
        Ok(flags)
    }

    /// The intervals of the workspace on the axis x = y = 0 within [lo, hi], lowest first:
    /// `samples` evenly spaced heights (ends included), then each end of every run of inside
    /// samples refined by [`REFINE_ROUNDS`] rounds of [`REFINE_POINTS`] points in the bracketing
    /// step (an end at lo or hi stays there: the box bounds the workspace). Gaps shorter than
    /// one step can be missed.
    pub fn axis_intervals(
        &self,
        lo: Real,
        hi: Real,
        samples: usize,
    ) -> Result<Vec<[Real; 2]>, EngineError> {
        let samples = samples.max(2);
        let step = (hi - lo) / (samples - 1) as Real;
        let z: Vec<Real> = (0..samples).map(|k| lo + step * k as Real).collect();
        let inside = self.inside_on_axis(&z)?;
        let mut out = Vec::new();
        let mut k = 0;
        while k < samples {
            if !inside[k] {
                k += 1;
                continue;
            }
            let first = k;
            while k + 1 < samples && inside[k + 1] {
                k += 1;
            }
            let last = k;
            let bottom = if first == 0 {
                z[0]
            } else {
                self.refine(z[first - 1], z[first])?
            };
            let top = if last == samples - 1 {
                z[samples - 1]
            } else {
                self.refine(z[last + 1], z[last])?
            };
            out.push([bottom, top]);
            k += 1;
        }
        Ok(out)
    }

    fn inside_on_axis(&self, z: &[Real]) -> Result<Vec<bool>, EngineError> {
        let pts: Vec<Vec3> = z.iter().map(|&z| Vec3::new(0.0, 0.0, z)).collect();
        Ok(self
            .statuses(&pts)?
            .iter()
            .map(|v| v.status == PoseStatus::Ok)
            .collect())
    }

    /// The boundary between `out` (outside) and `inn` (inside) on the axis.
    fn refine(&self, mut out: Real, mut inn: Real) -> Result<Real, EngineError> {
        for _ in 0..REFINE_ROUNDS {
            let z: Vec<Real> = (1..=REFINE_POINTS)
                .map(|k| out + (inn - out) * k as Real / (REFINE_POINTS + 1) as Real)
                .collect();
            let inside = self.inside_on_axis(&z)?;
            // the first inside point walking from `out` towards `inn`
            match inside.iter().position(|&b| b) {
                Some(0) => inn = z[0],
                Some(k) => {
                    out = z[k - 1];
                    inn = z[k];
                }
                None => out = z[REFINE_POINTS - 1],
            }
        }
        Ok(0.5 * (out + inn))
    }
}

/// Rounds of [`PointJob::axis_intervals`]'s refinement.
pub const REFINE_ROUNDS: usize = 4;
/// Points per refinement round (each round shrinks the bracket by this + 1).
pub const REFINE_POINTS: usize = 63;

/// The side lengths of a cell of the N^3 grid over `b`.
pub fn cell_size(b: &Aabb, n: usize) -> [Real; 3] {
    std::array::from_fn(|k| (b.hi[k] - b.lo[k]) / n as Real)
}

/// The centre of cell `idx` (ix, iy, iz).
pub fn centre(b: &Aabb, h: &[Real; 3], idx: [usize; 3]) -> Vec3 {
    Vec3::from_fn(|k, _| b.lo[k] + (idx[k] as Real + 0.5) * h[k])
}

/// Cells of the N^3 flag grid with a face neighbour of the other class under `pred` (both
/// sides of the interface; a neighbour beyond the grid counts as outside, since the box contains
/// the workspace). Every cell the true boundary cuts, where the boundary is resolved by the
/// grid, is among them: their count times the cell volume bounds the discretisation error.
pub fn boundary_cells(flags: &[u8], n: usize, pred: impl Fn(u8) -> bool + Sync) -> u64 {
    let layer = n * n;
    let inside: Vec<bool> = flags.par_iter().map(|&f| pred(f)).collect();
    let row = |iz: usize, iy: usize| &inside[iz * layer + iy * n..][..n];
    (0..n)
        .into_par_iter()
        .map(|iz| {
            let mut count = 0u64;
            for iy in 0..n {
                let me_row = row(iz, iy);
                // The face neighbours' rows (None beyond the grid).
                let others = [
                    (iy > 0).then(|| row(iz, iy - 1)),
                    (iy + 1 < n).then(|| row(iz, iy + 1)),
                    (iz > 0).then(|| row(iz - 1, iy)),
                    (iz + 1 < n).then(|| row(iz + 1, iy)),
                ];
                let edge_row = iy == 0 || iz == 0 || iy == n - 1 || iz == n - 1;
                for (ix, &me) in me_row.iter().enumerate() {
                    let edge = edge_row || ix == 0 || ix == n - 1;
                    let differs = (edge && me)
                        || (ix > 0 && me_row[ix - 1] != me)
                        || (ix + 1 < n && me_row[ix + 1] != me)
                        || others.iter().flatten().any(|r| r[ix] != me);
                    count += differs as u64;
                }
            }
            count
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`boundary_cells`] against the definition cell by cell (a neighbour beyond the grid is
    /// outside) on pseudo-random flag grids of a few sizes, and on a solid cube.
    #[test]
    fn boundary_cells_by_definition() {
        let mut s = 0x1234_5678_9abc_def1u64;
        for n in [2usize, 3, 7, 12] {
            let flags: Vec<u8> = (0..n * n * n)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    s.is_multiple_of(3) as u8
                })
                .collect();
            let inside = |x: i64, y: i64, z: i64| {
                let m = n as i64;
                (0..m).contains(&x)
                    && (0..m).contains(&y)
                    && (0..m).contains(&z)
                    && flags[((z * m + y) * m + x) as usize] == 1
            };
            let mut want = 0;
            for z in 0..n as i64 {
                for y in 0..n as i64 {
                    for x in 0..n as i64 {
                        let me = inside(x, y, z);
                        let nb = [
                            (x - 1, y, z),
                            (x + 1, y, z),
                            (x, y - 1, z),
                            (x, y + 1, z),
                            (x, y, z - 1),
                            (x, y, z + 1),
                        ];
                        want += nb.iter().any(|&(a, b, c)| inside(a, b, c) != me) as u64;
                    }
                }
            }
            assert_eq!(boundary_cells(&flags, n, |f| f == 1), want, "n = {n}");
        }
        // A solid 4^3 cube: every cell but the 2^3 core touches the outside.
        assert_eq!(boundary_cells(&[1; 64], 4, |f| f == 1), 56);
    }
}
