//! How to create a [`GpuEngine`](super::GpuEngine): precision, software adapters, chunk caps,
//! timestamps.

use crate::engine::Precision;

/// Monte Carlo trials per chunk when [`GpuOptions::mc_trials_per_chunk`] is `None` (limits
/// permitting).
pub const DEFAULT_MC_TRIALS_PER_CHUNK: u64 = 1 << 18;

/// How to create a [`GpuEngine`](super::GpuEngine).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GpuOptions {
    /// Arithmetic precision of the EAF and GEAF kernels.
    pub precision: Precision,
    /// Accept a software adapter (DeviceType::Cpu, e.g. Mesa lavapipe). `--backend auto` wants
    /// hardware only; `--backend gpu` and the tests accept software.
    pub allow_software: bool,
    /// Cap on the bytes of any one storage binding (below the adapter's own limit), to force
    /// small chunks. `None`: the adapter's limits.
    pub max_binding_bytes: Option<u64>,
    /// Trials per Monte Carlo chunk (rounded up to a multiple of
    /// [`MC_BLOCK`](super::layout::MC_BLOCK)). `None`: as many as the limits allow, at most
    /// [`DEFAULT_MC_TRIALS_PER_CHUNK`].
    pub mc_trials_per_chunk: Option<u64>,
    /// Measure kernel time with timestamp queries when the adapter has `TIMESTAMP_QUERY`.
    pub timestamps: bool,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            precision: Precision::F32,
            allow_software: false,
            max_binding_bytes: None,
            mc_trials_per_chunk: None,
            timestamps: true,
        }
    }
}
