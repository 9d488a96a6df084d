//! Calibration of a built machine (docs/model.md, "Calibration: identifying the errors of a built
//! machine"): which of the 48 errors a set of measured poses identifies, how accurate the
//! machine is after their identification and compensation, and which poses to measure.
//!
//! * [`jacobian`]: the scaled identification Jacobian Phi (rows over the tracker's noise,
//!   columns times the error budget) and the noise of the tracker;
//! * [`names`]: the 48 errors in words;
//! * [`identifiability`]: the SVD of Phi, the identifiable dimension m, the combinations outside
//!   it named, and the observability indices O1..O5;
//! * [`prediction`]: the pose covariance after calibration and its 3 sigma over the region;
//! * [`pool`]: candidate poses, drawn in the collision-free workspace or read from a table;
//! * [`planning`]: greedy and exchange plans for the D, A and accuracy criteria, and random sets;
//! * [`continuous`]: the D bound of the continuous optimal design (Kiefer-Wolfowitz);
//! * [`simulate`]: calibrate and validate through the exact kinematics of the perturbed machine.

pub mod continuous;
pub mod identifiability;
pub mod jacobian;
pub mod names;
pub mod planning;
pub mod pool;
pub mod prediction;
pub mod simulate;
pub mod study;

pub use identifiability::{Identifiability, Indices};
pub use jacobian::{Noise, Scaling};
pub use planning::{Criterion, Plan, Planner};
pub use prediction::Predictor;
