//! hsm-gpu: accuracy analysis and optimal architecture design of HexaSlide (6-PUS) parallel
//! manipulators, after Ryu & Cha, "Optimal Architecture Design of Parallel Manipulators for
//! Best Accuracy". See `../shared/spec/MODEL.md` (summarised in the README) for the model.
//!
//! The reference path ([`accuracy`], [`error_model`], f64 nalgebra, full SVD) is the judge of the
//! throughput engines ([`fast`], [`gpu`]), which implement the [`engine::Engine`] trait;
//! [`backend`] chooses between them.

// `!(x >= 0.0)` is used on purpose where NaN must take the failing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accuracy;
pub mod backend;
pub mod bench;
pub mod calibration;
pub mod cmaes;
pub mod collision;
pub mod constraints;
pub mod design;
pub mod engine;
pub mod error;
pub mod error_groups;
pub mod error_model;
pub mod exact;
pub mod exact_sum;
pub mod fast;
pub mod geometry;
pub mod gpu;
pub mod io;
pub mod kinematics;
pub mod math;
pub mod montecarlo;
pub mod optimise;
pub mod paper;
pub mod pareto;
pub mod philox;
pub mod plot;
pub mod position_error;
pub mod region;
pub mod room;
pub mod sweep;
pub mod table;
pub mod task;
pub mod tolerance;
pub mod workspace;

pub use accuracy::{EafMethod, EafSample, GeafResult, PoseStatus};
pub use design::{Design, Problem, Var};
pub use geometry::Geometry;
pub use kinematics::Pose;
