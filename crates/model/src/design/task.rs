//! The task space of a design file (`[task]`, docs/model.md, "Task space and the accuracy-room
//! front"): a cylinder or box of platform-centre positions around the region centre, a
//! tilt range, a sampling grid and an optional accuracy limit. This is the specification and its
//! validation; the poses it stands for and the constraint `task` are [`crate::task`]'s.
//!
//! The file form is read through [`RawTask`] (every key optional, unknown keys refused), so
//! that a key of the other shape (`radius` in a box) or a missing one is an error that names
//! the key, and the numbers are checked by [`TaskSpace::validate`] (`task.radius`, ...).

use super::MAX_LENGTH_MM;
use crate::error::DesignError;
use crate::math::Real;
use serde::{Deserialize, Serialize};

/// Default orientation levels per angle.
pub const DEFAULT_TASK_LEVELS: usize = 3;
/// Default lattice size per axis.
pub const DEFAULT_TASK_GRID: usize = 9;
/// Lattice sizes allowed (`grid`).
pub const TASK_GRID_RANGE: std::ops::RangeInclusive<usize> = 2..=64;
/// Orientation levels allowed (`levels`).
pub const TASK_LEVELS_RANGE: std::ops::RangeInclusive<usize> = 1..=9;
/// Most task poses (positions x orientations) of one design: each is an inverse kinematics,
/// a singularity verdict and, at an inside pose, 45 segment distances (and the 6 x 48 error
/// matrix with `max_error`), so this bounds both the memory (about 130 bytes a pose while a
/// batch is evaluated) and the time (about 1 s per design on one core at the limit).
pub const MAX_TASK_POSES: usize = 250_000;

/// The shape of the task's positions, mm, centred on the task centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskShape {
    /// A vertical cylinder of `radius`, `height` (z from -height/2 to +height/2).
    Cylinder { radius: Real, height: Real },
    /// A box of half-widths `half_x`, `half_y`, `half_z`.
    Box {
        half_x: Real,
        half_y: Real,
        half_z: Real,
    },
}

impl TaskShape {
    /// The half-widths of the shape's bounding box (mm).
    pub fn half_extent(&self) -> [Real; 3] {
        match *self {
            TaskShape::Cylinder { radius, height } => [radius, radius, height / 2.0],
            TaskShape::Box {
                half_x,
                half_y,
                half_z,
            } => [half_x, half_y, half_z],
        }
    }

    /// The name in files ("cylinder" or "box").
    pub fn name(&self) -> &'static str {
        match self {
            TaskShape::Cylinder { .. } => "cylinder",
            TaskShape::Box { .. } => "box",
        }
    }
}

/// `[task]`: the poses a machine must serve (docs/model.md). Angles in degrees, lengths in mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawTask", into = "RawTask")]
pub struct TaskSpace {
    pub shape: TaskShape,
    /// Height of the task centre above the region centre (mm).
    pub offset_z: Real,
    /// Largest |theta|, |psi|, |phi| (deg); 0: the level orientation R = I only.
    pub tilt: Real,
    /// Orientation levels per angle, evenly spaced over [-tilt, tilt] (ignored when tilt = 0).
    pub levels: usize,
    /// Lattice points per axis of the shape's bounding box, ends included.
    pub grid: usize,
    /// Largest analytic 3 sigma of x, y, z (um) and theta_x, theta_y, theta_z (deg) under the
    /// design's `[budget]`, at every task pose.
    pub max_error: Option<[Real; 6]>,
}

/// The file form of `[task]`: every key optional, checked against the shape by
/// `TryFrom<RawTask>`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTask {
    shape: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    radius: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    height: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    half_x: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    half_y: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    half_z: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    offset_z: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tilt: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    levels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    grid: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_error: Option<Vec<Real>>,
}

impl TryFrom<RawTask> for TaskSpace {
    type Error = String;

    fn try_from(r: RawTask) -> Result<TaskSpace, String> {
        let need = |key: &str, v: Option<Real>, shape: &str, keys: &str| {
            v.ok_or_else(|| format!("task.{key} is missing: a {shape} needs {keys} (mm)"))
        };
        let refuse = |given: &[(&str, Option<Real>)], shape: &str, keys: &str| match given
            .iter()
            .find(|(_, v)| v.is_some())
        {
            Some((key, _)) => Err(format!(
                "task.{key} does not apply to shape = \"{shape}\" (a {shape} takes {keys}, mm)"
            )),
            None => Ok(()),
        };
        let shape = match r.shape.as_str() {
            "cylinder" => {
                let keys = "radius and height";
                refuse(
                    &[
                        ("half_x", r.half_x),
                        ("half_y", r.half_y),
                        ("half_z", r.half_z),
                    ],
                    "cylinder",
                    keys,
                )?;
                TaskShape::Cylinder {
                    radius: need("radius", r.radius, "cylinder", keys)?,
                    height: need("height", r.height, "cylinder", keys)?,
                }
            }
            "box" => {
                let keys = "half_x, half_y and half_z";
                refuse(&[("radius", r.radius), ("height", r.height)], "box", keys)?;
                TaskShape::Box {
                    half_x: need("half_x", r.half_x, "box", keys)?,
                    half_y: need("half_y", r.half_y, "box", keys)?,
                    half_z: need("half_z", r.half_z, "box", keys)?,
                }
            }
            other => {
                return Err(format!(
                    "task.shape = \"{other}\" is not a task shape (\"cylinder\" or \"box\")"
                ))
            }
        };
        let max_error = match r.max_error {
            None => None,
            Some(v) => Some(<[Real; 6]>::try_from(v.as_slice()).map_err(|_| {
                format!(
                    "task.max_error is 6 numbers (3 sigma of x, y, z in um, theta_x, theta_y, \
                     theta_z in deg), got {}",
                    v.len()
                )
            })?),
        };
        Ok(TaskSpace {
            shape,
            offset_z: r.offset_z.unwrap_or(0.0),
            tilt: r.tilt.unwrap_or(0.0),
            levels: r.levels.unwrap_or(DEFAULT_TASK_LEVELS),
            grid: r.grid.unwrap_or(DEFAULT_TASK_GRID),
            max_error,
        })
    }
}

impl From<TaskSpace> for RawTask {
    fn from(t: TaskSpace) -> RawTask {
        let mut r = RawTask {
            shape: t.shape.name().into(),
            radius: None,
            height: None,
            half_x: None,
            half_y: None,
            half_z: None,
            offset_z: Some(t.offset_z),
            tilt: Some(t.tilt),
            levels: Some(t.levels),
            grid: Some(t.grid),
            max_error: t.max_error.map(|m| m.to_vec()),
        };
        match t.shape {
            TaskShape::Cylinder { radius, height } => {
                r.radius = Some(radius);
                r.height = Some(height);
            }
            TaskShape::Box {
                half_x,
                half_y,
                half_z,
            } => {
                r.half_x = Some(half_x);
                r.half_y = Some(half_y);
                r.half_z = Some(half_z);
            }
        }
        r
    }
}

/// The names of the six `max_error` components, in order, with their units.
pub const MAX_ERROR_COMPONENTS: [(&str, &str); 6] = [
    ("x", "um"),
    ("y", "um"),
    ("z", "um"),
    ("theta_x", "deg"),
    ("theta_y", "deg"),
    ("theta_z", "deg"),
];

impl TaskSpace {
    /// The orientation angle levels (rad): `levels` evenly spaced values over [-tilt, tilt],
    /// or the single level 0 when tilt = 0 or levels = 1.
    pub fn angle_levels(&self) -> Vec<Real> {
        let a = self.tilt.to_radians();
        if self.levels == 1 || self.tilt == 0.0 {
            return vec![0.0];
        }
        (0..self.levels)
            .map(|k| -a + 2.0 * a * k as Real / (self.levels - 1) as Real)
            .collect()
    }

    /// Number of orientations at each task position.
    pub fn orientation_count(&self) -> usize {
        self.angle_levels().len().pow(3)
    }

    /// Check the numbers (the shape and key combinations were checked on reading).
    pub fn validate(&self) -> Result<(), DesignError> {
        let bad = |field: &str, value: Real, reason: &str| DesignError::Invalid {
            field: format!("task.{field}"),
            value,
            reason: reason.to_string(),
        };
        let sizes: Vec<(&str, Real)> = match self.shape {
            TaskShape::Cylinder { radius, height } => vec![("radius", radius), ("height", height)],
            TaskShape::Box {
                half_x,
                half_y,
                half_z,
            } => vec![("half_x", half_x), ("half_y", half_y), ("half_z", half_z)],
        };
        for (n, v) in sizes {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(n, v, "must be a finite, non-negative length (mm)"));
            }
            if v > MAX_LENGTH_MM {
                return Err(bad(
                    n,
                    v,
                    &format!("must be at most {MAX_LENGTH_MM:e} mm (the length limit)"),
                ));
            }
        }
        if !(self.offset_z.is_finite() && self.offset_z.abs() <= MAX_LENGTH_MM) {
            return Err(bad(
                "offset_z",
                self.offset_z,
                &format!("must be a finite length of at most {MAX_LENGTH_MM:e} mm"),
            ));
        }
        if !(self.tilt.is_finite() && (0.0..90.0).contains(&self.tilt)) {
            return Err(bad(
                "tilt",
                self.tilt,
                "must be in [0, 90) degrees (the largest |theta|, |psi|, |phi|)",
            ));
        }
        if !TASK_LEVELS_RANGE.contains(&self.levels) {
            return Err(bad(
                "levels",
                self.levels as Real,
                &format!(
                    "must be between {} and {} (orientation levels per angle)",
                    TASK_LEVELS_RANGE.start(),
                    TASK_LEVELS_RANGE.end()
                ),
            ));
        }
        if !TASK_GRID_RANGE.contains(&self.grid) {
            return Err(bad(
                "grid",
                self.grid as Real,
                &format!(
                    "must be between {} and {} (lattice points per axis)",
                    TASK_GRID_RANGE.start(),
                    TASK_GRID_RANGE.end()
                ),
            ));
        }
        if let Some(m) = self.max_error {
            for (v, (name, unit)) in m.iter().zip(MAX_ERROR_COMPONENTS) {
                if !(v.is_finite() && *v > 0.0) {
                    return Err(bad(
                        "max_error",
                        *v,
                        &format!("the {name} limit must be a finite, positive 3 sigma ({unit})"),
                    ));
                }
            }
        }
        let poses = self.pose_bound();
        if poses > MAX_TASK_POSES {
            return Err(bad(
                "grid",
                self.grid as Real,
                &format!(
                    "the task would have up to {poses} poses ({} orientations at each position), \
                     above the limit of {MAX_TASK_POSES}: lower grid, levels or tilt",
                    self.orientation_count()
                ),
            ));
        }
        Ok(())
    }

    /// An upper bound on the number of task poses: the lattice and, for a cylinder, its side
    /// circles, times the orientations (the exact count is [`crate::task::task_points`]'s).
    pub fn pose_bound(&self) -> usize {
        let g = self.grid;
        let points = match self.shape {
            TaskShape::Box { .. } => g * g * g,
            TaskShape::Cylinder { .. } => g * g * g + g * circle_points(g),
        };
        points.saturating_mul(self.orientation_count())
    }
}

/// Points on a cylinder's side circle at one height: the circumference 2 pi r sampled at the
/// lattice spacing 2 r / (grid - 1), so ceil(pi (grid - 1)) whatever the radius.
pub fn circle_points(grid: usize) -> usize {
    (std::f64::consts::PI * (grid - 1) as Real).ceil() as usize
}
