//! The accuracy-constrained part of the workspace: the points inside where the largest 3 sigma
//! position error of the analytic covariance (docs/model.md; the design's Table 2 budget) is at
//! most a limit in micrometres (`--max-error`).
//!
//! The model is [`hsm_model::position_error::PositionAccuracy`] (the covariance without E, derived
//! there), re-exported here for the job; the grid's verdict per point comes from the engine
//! ([`hsm_engines::engine::Engine::accurate_positions`]: f64 on the host by default, formed on the
//! device by the GPU engine), the sections' error values from [`PositionAccuracy`] in f64.

pub use hsm_model::position_error::PositionAccuracy;
