//! The room of a design at one orientation, as geometry: the box that provably contains its
//! constant-orientation workspace ([`bounds`]) and, at R = I, the workspace's volume by
//! columns ([`columns`]), fast enough to be an objective (the accuracy-room front,
//! `optimise --min-volume`). The point-grid workspace job (`hsm_jobs::workspace`) builds on the
//! box and is the column volume's judge in the tests.

pub mod bounds;
pub mod columns;

pub use columns::{column_volume, ColumnModel, ColumnVolume, VolumeSpec};
