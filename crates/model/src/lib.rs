//! hsm-model: the HexaSlide (6-PUS) model in f64 — design files and problems, geometry, inverse
//! and exact kinematics, the 6x48 error matrix and the accuracy measures (EAF, GEAF), the
//! constraints and collision rules, the central region, Monte Carlo, tolerance allocation, the
//! room (workspace) and the task space, and CMA-ES. No GPU, no plotting, no command line.
//!
//! The model this crate implements is described in the project's `docs/model.md`. The reference
//! path ([`accuracy`], [`error_model`]: nalgebra, full SVD) is the judge of the throughput
//! engines of the `hsm-engines` crate.

// `!(x >= 0.0)` is used on purpose where NaN must take the failing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accuracy;
pub mod calibration;
pub mod cmaes;
pub mod collision;
pub mod constraints;
pub mod design;
pub mod error;
pub mod error_groups;
pub mod error_model;
pub mod exact;
pub mod exact_sum;
pub mod geometry;
pub mod io;
pub mod kinematics;
pub mod math;
pub mod montecarlo;
pub mod pair;
pub mod paper;
pub mod philox;
pub mod position_error;
pub mod region;
pub mod room;
pub mod table;
pub mod task;
pub mod tolerance;

pub use accuracy::{EafMethod, EafSample, GeafResult, PoseStatus};
pub use design::{Design, Problem, Var};
pub use geometry::Geometry;
pub use kinematics::Pose;
