//! The constant-orientation workspace of a design (docs/model.md, Workspace; the paper's Fig. 6):
//! the platform-centre positions at one orientation where every chain is reachable, in stroke
//! and not singular.
//!
//! * [`bounds`]: the box that provably contains it (the intersection of the six chains'
//!   capsule boxes; derivation there);
//! * [`grid`]: the N^3 cell centres of that box evaluated on an [`Engine`] in slabs, the plane
//!   sections and the z range on the axis;
//! * [`interference`]: the link-interference rule on the grid, decided for blocks of points
//!   at once (exactly the verdict of [`interferes`] at each point);
//! * [`accuracy`]: the accuracy-constrained part, where the largest analytic 3 sigma position
//!   error (Table 2 budget) is within a limit.
//!
//! The volume is the inside count times the cell volume (midpoint rule). Its discretisation
//! error is bounded by the cells with a face neighbour of the other class times the cell volume
//! ([`grid::boundary_cells`]); the tests compare N with 2N and with a Monte Carlo estimate on
//! the reference path. The collision-free volume applies the link-interference rule through
//! one hook, [`interferes`].

pub mod accuracy;
/// The box that contains the workspace (it lives with the room's geometry, [`hsm_model::room`]).
pub use hsm_model::room::bounds;
pub mod grid;
pub mod interference;

use accuracy::PositionAccuracy;
use bounds::{workspace_box, Aabb};
use grid::{boundary_cells, cell_size, flag, PointJob, PointState};
use hsm_engines::engine::Engine;
use hsm_model::accuracy::PoseStatus;
use hsm_model::design::Problem;
use hsm_model::error::EngineError;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Frame;
use hsm_model::math::{rotation_xyz, Real, Vec3};
use hsm_model::region::centre_height;
use serde::Serialize;
use thiserror::Error;

/// Smallest grid size N.
pub const MIN_GRID: usize = 2;
/// Largest grid size N (the flag grid holds N^3 bytes: 134 MB at 512).
pub const MAX_GRID: usize = 512;
/// Default grid size N.
pub const DEFAULT_GRID: usize = 128;
/// Cells per side of each plane section.
pub const SECTION_CELLS: usize = 300;
/// Heights sampled on the axis before the ends are refined.
pub const AXIS_SAMPLES: usize = 4096;

/// What to compute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceSpec {
    /// Grid cells per side, N.
    pub grid: usize,
    /// Orientation (theta, psi, phi) in degrees, R = Rx(theta) Ry(psi) Rz(phi).
    pub orientation_deg: [Real; 3],
    /// Accuracy limit (um) of the accuracy-constrained workspace, if asked for.
    pub max_error_um: Option<Real>,
    /// Link clearance of the interference rule (mm; a design file's `[limits] link_clearance`).
    pub link_clearance: Real,
    /// Cells per side of each section.
    pub section_cells: usize,
}

impl Default for WorkspaceSpec {
    fn default() -> Self {
        WorkspaceSpec {
            grid: DEFAULT_GRID,
            orientation_deg: [0.0; 3],
            max_error_um: None,
            link_clearance: hsm_model::design::Limits::default().link_clearance,
            section_cells: SECTION_CELLS,
        }
    }
}

/// Why a workspace cannot be computed.
#[derive(Debug, Error)]
pub enum WorkspaceError {
    #[error("the grid size must be an integer in [{MIN_GRID}, {MAX_GRID}], got {0}")]
    Grid(usize),
    #[error("the orientation must be three finite angles in [-180, 180] deg, got {0:?}")]
    Orientation([Real; 3]),
    #[error("the error limit must be a positive, finite number of um, got {0}")]
    MaxError(Real),
    #[error("the link clearance must be a finite, non-negative length (mm), got {0}")]
    LinkClearance(Real),
    #[error("the section size must be in [2, 4096] cells, got {0}")]
    SectionCells(usize),
    #[error("workspace evaluation failed")]
    Engine(#[from] EngineError),
}

impl WorkspaceSpec {
    /// Check every field.
    pub fn validate(&self) -> Result<(), WorkspaceError> {
        if !(MIN_GRID..=MAX_GRID).contains(&self.grid) {
            return Err(WorkspaceError::Grid(self.grid));
        }
        if !self
            .orientation_deg
            .iter()
            .all(|a| a.is_finite() && a.abs() <= 180.0)
        {
            return Err(WorkspaceError::Orientation(self.orientation_deg));
        }
        if let Some(x) = self.max_error_um {
            if !(x.is_finite() && x > 0.0) {
                return Err(WorkspaceError::MaxError(x));
            }
        }
        if !(self.link_clearance.is_finite() && self.link_clearance >= 0.0) {
            return Err(WorkspaceError::LinkClearance(self.link_clearance));
        }
        if !(2..=4096).contains(&self.section_cells) {
            return Err(WorkspaceError::SectionCells(self.section_cells));
        }
        Ok(())
    }

    /// Orientation angles in radians.
    pub fn angles(&self) -> Vec3 {
        Vec3::from_fn(|k, _| self.orientation_deg[k].to_radians())
    }
}

/// The link-interference hook of the collision-free volume: whether, at `frame`, some link
/// segment A_i-B_i comes closer than `clearance` to another chain's rail segment or another
/// link (docs/model.md, Constraints).
#[inline]
pub fn interferes(g: &Geometry, frame: &Frame, clearance: Real) -> bool {
    hsm_model::kinematics::inverse_frame(g, frame).is_ok_and(|sol| {
        let c = hsm_model::collision::link_clearance(g, &sol);
        c.link_rail.distance.min(c.link_link.distance) < clearance
    })
}

/// Points of each status on the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StatusCounts {
    pub ok: u64,
    pub out_of_stroke: u64,
    pub unreachable: u64,
    pub singular: u64,
    /// Inside (ok) points that fail the link-interference rule.
    pub interfering: u64,
}

/// The accuracy-constrained workspace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccuracyVolume {
    /// Largest 3 sigma position error allowed (um).
    pub max_error_um: Real,
    /// Grid points inside with the error within the limit.
    pub inside: u64,
    pub volume_mm3: Real,
    pub boundary_cells: u64,
    pub discretisation_bound_mm3: Real,
}

/// Which plane a section lies in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Plane {
    /// x-y at height z.
    Xy { z: Real },
    /// x-z at y.
    Xz { y: Real },
}

/// A plane section on a regular grid of cell centres: u is x, v is y (x-y) or z (x-z).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub plane: Plane,
    pub u_range: [Real; 2],
    pub v_range: [Real; 2],
    pub cells: usize,
    /// Row-major, v outer (index iv * cells + iu).
    pub states: Vec<PointState>,
}

impl Section {
    /// Coordinates (u, v) of cell (iu, iv).
    pub fn at(&self, iu: usize, iv: usize) -> (Real, Real) {
        let f =
            |r: [Real; 2], i: usize| r[0] + (i as Real + 0.5) * (r[1] - r[0]) / self.cells as Real;
        (f(self.u_range, iu), f(self.v_range, iv))
    }

    /// The position of cell (iu, iv) in the base frame.
    pub fn point(&self, iu: usize, iv: usize) -> Vec3 {
        let (u, v) = self.at(iu, iv);
        match self.plane {
            Plane::Xy { z } => Vec3::new(u, v, z),
            Plane::Xz { y } => Vec3::new(u, y, v),
        }
    }
}

/// The workspace of one design at one orientation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorkspaceResult {
    /// Grid cells per side, N.
    pub grid: usize,
    pub orientation_deg: [Real; 3],
    /// The box that contains the workspace (see [`bounds`]).
    #[serde(rename = "box")]
    pub bounds: Aabb,
    pub cell_mm: [Real; 3],
    pub cell_volume_mm3: Real,
    /// Points evaluated (N^3).
    pub points: u64,
    /// Points in the workspace.
    pub inside: u64,
    pub counts: StatusCounts,
    pub volume_mm3: Real,
    /// Inside and free of link interference.
    pub volume_collision_free_mm3: Real,
    /// Cells with a face neighbour of the other class.
    pub boundary_cells: u64,
    /// boundary_cells x cell volume: a bound on |volume - true volume| where the boundary is
    /// resolved by the grid (conservative: the errors of the cut cells mostly cancel).
    pub discretisation_bound_mm3: Real,
    /// The volume on the grid of N/2 cells per side (None for N < 4) ...
    pub volume_half_grid_mm3: Option<Real>,
    /// ... and |volume - volume_half_grid|, an estimate of the discretisation error of the N/2
    /// grid and so a conservative one of this grid's (the error shrinks with the cell size).
    pub discretisation_estimate_mm3: Option<Real>,
    /// [min, max] of z (mm) on the axis x = y = 0: the interval of the axis in the workspace
    /// that holds the region centre (else the longest); None when the axis misses the workspace.
    pub z_range: Option<[Real; 2]>,
    /// Every interval of the axis in the workspace, lowest first (a design can have a second,
    /// separate part, e.g. with the platform below the rails).
    pub z_intervals: Vec<[Real; 2]>,
    /// How z_range was found.
    pub z_range_method: String,
    /// The central region's centre (docs/model.md) and half-widths (mm); None when the design has
    /// no
    /// region (a link cannot reach the centred pose).
    pub region_centre: Option<[Real; 3]>,
    pub region_half: [Real; 3],
    pub accuracy: Option<AccuracyVolume>,
    /// Seconds spent evaluating the N^3 grid.
    pub grid_seconds: Real,
    /// Sections x-y at the region-centre height and x-z through the axis.
    #[serde(skip)]
    pub sections: [Section; 2],
}

impl WorkspaceResult {
    /// Grid points per second of the N^3 evaluation.
    pub fn points_per_second(&self) -> Real {
        self.points as Real / self.grid_seconds.max(1e-12)
    }
}

/// The workspace of `problem`'s design at the spec's orientation, evaluated on `engine`.
pub fn compute(
    engine: &dyn Engine,
    problem: &Problem,
    spec: &WorkspaceSpec,
) -> Result<WorkspaceResult, WorkspaceError> {
    spec.validate()?;
    let geometry = Geometry::from_design(&problem.design);
    let angles = spec.angles();
    let rotation = rotation_xyz(angles.x, angles.y, angles.z);
    let job = PointJob {
        engine,
        design: problem.design,
        geometry,
        angles,
        rotation,
        accuracy: PositionAccuracy::new(&problem.budget),
        max_error_um: spec.max_error_um,
        link_clearance: spec.link_clearance,
    };
    let bounds = workspace_box(&geometry, &rotation);
    let n = spec.grid;
    let h = cell_size(&bounds, n);
    let cell_volume = if bounds.is_empty() {
        0.0
    } else {
        h.iter().product()
    };

    let start = std::time::Instant::now();
    let flags = if bounds.is_empty() {
        vec![PoseStatus::Unreachable.code() as u8; n * n * n]
    } else {
        job.grid_flags(&bounds, n)?
    };
    let grid_seconds = start.elapsed().as_secs_f64();

    let mut counts = StatusCounts::default();
    let mut accurate = 0u64;
    for &f in &flags {
        match PoseStatus::from_code((f & flag::STATUS) as u32) {
            Some(PoseStatus::Ok) => counts.ok += 1,
            Some(PoseStatus::OutOfStroke) => counts.out_of_stroke += 1,
            Some(PoseStatus::Unreachable) | None => counts.unreachable += 1,
            Some(PoseStatus::Singular) => counts.singular += 1,
        }
        if f & flag::INTERFERING != 0 {
            counts.interfering += 1;
        }
        if f & flag::ACCURATE != 0 {
            accurate += 1;
        }
    }
    let is_inside = |f: u8| f & flag::STATUS == PoseStatus::Ok.code() as u8;
    let boundary = boundary_cells(&flags, n, is_inside);
    let accuracy = spec.max_error_um.map(|lim| {
        let b = boundary_cells(&flags, n, |f| f & flag::ACCURATE != 0);
        AccuracyVolume {
            max_error_um: lim,
            inside: accurate,
            volume_mm3: accurate as Real * cell_volume,
            boundary_cells: b,
            discretisation_bound_mm3: b as Real * cell_volume,
        }
    });
    drop(flags);

    let region_centre = geometry
        .z_limits()
        .map(|z| [0.0, 0.0, centre_height(z, &problem.region)]);
    let z_intervals = if bounds.is_empty() {
        Vec::new()
    } else {
        job.axis_intervals(bounds.lo[2], bounds.hi[2], AXIS_SAMPLES)?
    };
    let holds_centre =
        |iv: &&[Real; 2]| region_centre.is_some_and(|c| iv[0] <= c[2] && c[2] <= iv[1]);
    let z_range = z_intervals
        .iter()
        .find(holds_centre)
        .or_else(|| {
            z_intervals
                .iter()
                .max_by(|a, b| (a[1] - a[0]).total_cmp(&(b[1] - b[0])))
        })
        .copied();
    let volume_half_grid = (n >= 4 && !bounds.is_empty())
        .then(|| -> Result<Real, EngineError> {
            let f = job.grid_status_flags(&bounds, n / 2)?;
            let inside = f.iter().filter(|&&f| is_inside(f)).count();
            let h2 = cell_size(&bounds, n / 2);
            Ok(inside as Real * h2.iter().product::<Real>())
        })
        .transpose()?;
    let step = (bounds.hi[2] - bounds.lo[2]) / (AXIS_SAMPLES - 1) as Real;
    let resolution = step / ((grid::REFINE_POINTS + 1) as Real).powi(grid::REFINE_ROUNDS as i32);
    let z_range_method = format!(
        "{AXIS_SAMPLES} heights over the box on x = y = 0, each end of every inside run refined \
         by {} rounds of {} points (to {resolution:.1e} mm), status from the {} engine; z_range \
         is the interval holding the region centre",
        grid::REFINE_ROUNDS,
        grid::REFINE_POINTS,
        engine.name()
    );

    let section_z = region_centre.map_or(0.5 * (bounds.lo[2] + bounds.hi[2]), |c| c[2]);
    let sections = [
        section(
            &job,
            &bounds,
            Plane::Xy { z: section_z },
            spec.section_cells,
        )?,
        section(&job, &bounds, Plane::Xz { y: 0.0 }, spec.section_cells)?,
    ];

    let inside = counts.ok;
    Ok(WorkspaceResult {
        grid: n,
        orientation_deg: spec.orientation_deg,
        bounds,
        cell_mm: h,
        cell_volume_mm3: cell_volume,
        points: (n * n * n) as u64,
        inside,
        counts,
        volume_mm3: inside as Real * cell_volume,
        volume_collision_free_mm3: (inside - counts.interfering) as Real * cell_volume,
        boundary_cells: boundary,
        discretisation_bound_mm3: boundary as Real * cell_volume,
        volume_half_grid_mm3: volume_half_grid,
        discretisation_estimate_mm3: volume_half_grid
            .map(|v| (v - inside as Real * cell_volume).abs()),
        z_range,
        z_intervals,
        z_range_method,
        region_centre,
        region_half: [
            problem.region.half_x,
            problem.region.half_y,
            problem.region.half_z,
        ],
        accuracy,
        grid_seconds,
        sections,
    })
}

/// One plane section over the box (x-y: the box's x and y ranges; x-z: x and z), with the 3
/// sigma error at every inside point.
fn section(job: &PointJob, b: &Aabb, plane: Plane, cells: usize) -> Result<Section, EngineError> {
    let (u_range, v_range) = match plane {
        Plane::Xy { .. } => ([b.lo[0], b.hi[0]], [b.lo[1], b.hi[1]]),
        Plane::Xz { .. } => ([b.lo[0], b.hi[0]], [b.lo[2], b.hi[2]]),
    };
    let mut s = Section {
        plane,
        u_range,
        v_range,
        cells,
        states: Vec::new(),
    };
    let points: Vec<Vec3> = (0..cells * cells)
        .map(|k| s.point(k % cells, k / cells))
        .collect();
    s.states = if b.is_empty() {
        vec![
            PointState {
                status: PoseStatus::Unreachable,
                eaf: Real::INFINITY,
                interfering: false,
                error_um: None,
            };
            points.len()
        ]
    } else {
        job.evaluate(&points, true)?
    };
    Ok(s)
}
