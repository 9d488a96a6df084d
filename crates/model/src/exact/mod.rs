//! Exact-kinematics Monte Carlo (docs/model.md): does the linear model dX = E d_eps hold?
//!
//! Each trial's 48 errors are applied to the machine itself ([`machine`]: the perturbed machine
//! and its forward kinematics by Newton from the commanded pose, in the difference
//! formulation) and propagated beside E d_eps from the same Philox draws ([`montecarlo`]: the
//! per-pose sums, the f64 reference run and the report every engine returns).

pub mod machine;
pub mod montecarlo;

pub use machine::{NominalPose, Perturbation, Solution};
pub use montecarlo::{Convergence, ExactReport, ExactSums};
