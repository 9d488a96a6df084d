//! The GPU engine: the model of docs/model.md in WGSL compute shaders (`shaders/`), run through
//! wgpu.
//!
//! One [`GpuEngine`] holds the device, queue, pipelines and a pool of buffers that grow and are
//! reused across calls. Work is cut into chunks under the adapter's real limits (storage binding
//! size, buffer size, 65535 workgroups per dimension, dispatched in 2-D), so any batch size
//! works; [`GpuOptions::max_binding_bytes`] forces small chunks (tests).
//!
//! * EAF over a grid or pairs: inverse kinematics, workspace flags and the determinant shortcut
//!   per sample, EAF and status read back.
//! * GEAF: one workgroup per design over its region poses, reduced on the device to a census
//!   (sum, unreachable, out of stroke, singular, stroke excess) and the smallest link-to-rail
//!   and link-to-link clearances with where they occur (link interference); the static
//!   constraints are evaluated on the host with [`static_violations`] and combined by
//!   [`Assessment::from_parts`], exactly as the reference does.
//! * Designs generated on the device ([`Engine::assess_levels`]: sweeps' maps and full grids,
//!   optimiser populations, `bench`): the host sends the base design and per-variable level
//!   tables (values, sines and cosines prepared in f64); `design_gen` builds each design's
//!   geometry, region centre and static constraints on the device and the census runs on
//!   them in the same submission. Verdicts within the device's rounding of a limit are the
//!   host's f64 ones (`kernels/generate.rs`).
//! * Singularity: the unit-free verdict on G with its moment columns divided by the platform
//!   length, by the bounds of [`hsm_model::error_model::bound_flags`] on q = F^6 / |det| with the
//!   thresholds of [`layout::DeviceVerdict`]. In f64 the device calls a pose regular or
//!   singular where the bounds are certain; in f32 it only ever calls a pose regular. Every
//!   other pose (rare) is handed to the host and evaluated in f64 by the reference determinant
//!   path, in the EAF kernels and in the census alike.
//! * Workspace ([`Engine::position_statuses`], [`Engine::accurate_positions`]): the points of a
//!   grid generated on the device from a compact design at one orientation (R B'_i rotated once
//!   on the host), the status and, with a limit, the analytic 3 sigma position error against it
//!   (the covariance J D J^T formed in the shader), packed 8 points to a word; the same
//!   verdict rules, with margins on reachability, stroke and the limit
//!   ([`layout::WorkspaceMargins`]), every open point decided in f64 on the host.
//! * Monte Carlo: the 48 errors of each trial are drawn with Philox4x32-10 in the shader (the
//!   stream of [`hsm_model::philox`]), propagated through E (f64 on the host, f32 on the device) at
//!   every region pose and reduced on the device per block of [`layout::MC_BLOCK`] trials; the
//!   blocks are summed per group of [`layout::MC_GROUP`] in parallel and the groups folded in
//!   order (a group cut by a chunk goes on from a carry): the result does not depend on the
//!   chunk size.
//! * Full grids ([`Engine::summarise_levels`]): generated, measured and reduced on the device
//!   (`kernels/reduce.rs`): per tile of designs the counts, per-level statistics and best
//!   designs come back, and the host assesses only the designs the device leaves open.
//! * Verdicts near a limit (reach, stroke, singularity, the static constraints, the link rule)
//!   are the host's f64 ones: the device leaves them open within its rounding.
//!
//! Files: `adapter.rs` (which adapter, [`list_adapters`]), `context.rs` (the device context built
//! once per engine: device, queue, limits, error capture, command encoding), `buffers.rs` (the
//! buffer pool, uploads, read-back), `pipelines.rs` (shader modules and the explicit bind-group
//! and pipeline layouts, built once), [`layout`] (every fact shared with the WGSL: constants of
//! the generated header, bindings, struct mirrors), `kernels/` (one host driver per kernel).
//!
//! * Exact-kinematics Monte Carlo: the same draws, the perturbed machine's forward kinematics
//!   by an f32 chord Newton in the difference formulation of [`hsm_model::exact::machine`] (nominal
//!   quantities precomputed in f64 per region pose), block partials folded in f64 on the host.
//!
//! Precision: f32 by default; [`Precision::F64`] needs the adapter's `SHADER_F64` feature
//! (trigonometry is always done on the host, as SPIR-V has no f64 sin/cos). The Monte Carlo
//! kernel is always f32.

mod adapter;
mod buffers;
mod context;
mod kernels;
#[cfg(feature = "internals")]
pub mod layout;
#[cfg(not(feature = "internals"))]
mod layout;
mod options;
mod pipelines;

pub use adapter::{list_adapters, AdapterDescription};
pub use kernels::generate::{DeviceDesign, DeviceStatics};
pub use options::{GpuOptions, DEFAULT_MC_TRIALS_PER_CHUNK};

use crate::engine::{
    append_task, check_pairs, summarise_assessed, Assessment, EafValue, Engine, LevelSummary,
    LevelTable, PositionGrid, Precision,
};
use context::{panic_message, GpuContext};
use hsm_model::accuracy::{GeafResult, PoseStatus};
use hsm_model::collision::RegionLinkClearance;
use hsm_model::constraints::static_violations;
use hsm_model::design::{Design, ErrorBudget, Problem};
use hsm_model::error::{AnalysisError, EngineError};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::math::{Mat6x48, Vec3, ERROR_SOURCES};
use hsm_model::montecarlo::{region_error_matrices, report_from_sums, McReport, McSums};
use hsm_model::position_error::PositionAccuracy;
use hsm_model::region::centre_height;
use kernels::{V32, V64};
use pipelines::Pipelines;
use rayon::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// `f::<V32>(args)` or `f::<V64>(args)` by the precision `p`: a kernel driver at the engine's
/// precision.
macro_rules! by_precision {
    ($p:expr, $($f:ident)::+ ($($arg:expr),* $(,)?)) => {
        match $p {
            Precision::F32 => $($f)::+::<V32>($($arg),*),
            Precision::F64 => $($f)::+::<V64>($($arg),*),
        }
    };
}

/// The smallest binding cap [`GpuOptions::max_binding_bytes`] can force: one Monte Carlo block
/// of error vectors (the largest unit that cannot be split).
pub const MIN_BINDING_BYTES: u64 = layout::MC_EPS_BLOCK_BYTES + 4096;

/// The GPU engine (name "gpu"). Create once and reuse: the device context, pipelines and
/// buffers live as long as the engine. Calls are serialised internally.
pub struct GpuEngine {
    options: GpuOptions,
    adapter: AdapterDescription,
    ctx: GpuContext,
    pipes: Pipelines,
}

impl GpuEngine {
    /// Create the engine: pick an adapter (hardware first; software only when
    /// `allow_software`), create the device with the adapter's limits and compile the
    /// pipelines. Errors: [`EngineError::NoAdapter`], [`EngineError::Unsupported`] (f64 without
    /// `SHADER_F64`), [`EngineError::Device`].
    pub fn new(options: &GpuOptions) -> Result<GpuEngine, EngineError> {
        match catch_unwind(AssertUnwindSafe(|| Self::create(options))) {
            Ok(r) => r,
            Err(p) => Err(EngineError::Device(format!(
                "wgpu panicked while creating the device: {}",
                panic_message(p)
            ))),
        }
    }

    fn create(options: &GpuOptions) -> Result<GpuEngine, EngineError> {
        let chosen = adapter::choose(options)?;
        let ctx = GpuContext::new(&chosen, options)?;
        let pipes = Pipelines::new(&ctx.device, options.precision)?;
        Ok(GpuEngine {
            options: options.clone(),
            adapter: chosen.description,
            ctx,
            pipes,
        })
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &AdapterDescription {
        &self.adapter
    }

    /// The options the engine was created with.
    pub fn options(&self) -> &GpuOptions {
        &self.options
    }

    /// The largest storage binding the engine uses per chunk (bytes).
    pub fn binding_limit(&self) -> u64 {
        self.ctx.limits.binding
    }

    /// Device time of the kernels of the last call (seconds), where the adapter has
    /// timestamp queries.
    pub fn last_kernel_seconds(&self) -> Option<f64> {
        self.ctx.last_kernel_ns().map(|ns| ns * 1e-9)
    }

    /// Philox4x32-10 blocks computed by the shader (the test of bit-identity with
    /// [`hsm_model::philox`]): block i is counter (trial, draw block) with
    /// trial = first_trial + i / [`layout::DRAW_BLOCKS`], draw block i % DRAW_BLOCKS.
    #[cfg(feature = "internals")]
    pub fn philox_blocks(
        &self,
        seed: u64,
        first_trial: u64,
        count: usize,
    ) -> Result<Vec<[u32; 4]>, EngineError> {
        self.ctx
            .op(|| kernels::philox::blocks(&self.ctx, &self.pipes, seed, first_trial, count))
    }

    /// The error vectors the Monte Carlo kernel draws (`mc_draw`, f32, column order of E) for
    /// trials [first_trial, first_trial + count) under `seed`: the read-back test of the draw
    /// buffer against [`hsm_model::montecarlo::draw_errors`].
    #[cfg(feature = "internals")]
    pub fn mc_draws(
        &self,
        budget: &ErrorBudget,
        seed: u64,
        first_trial: u64,
        count: usize,
    ) -> Result<Vec<[f32; ERROR_SOURCES]>, EngineError> {
        self.ctx.op(|| {
            kernels::montecarlo::draws(&self.ctx, &self.pipes, budget, seed, first_trial, count)
        })
    }

    /// Monte Carlo sums on the device: E of every region pose (f64 host, f32 device) and the
    /// per-pose sums over `trials` trials.
    pub fn montecarlo_sums(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<Mat6x48>, McSums), EngineError> {
        if trials < 2 {
            return Err(AnalysisError::Input {
                field: "trials".into(),
                reason: format!("must be at least 2, got {trials}"),
            }
            .into());
        }
        let es = region_error_matrices(problem)?;
        let sums = self.ctx.op(|| {
            kernels::montecarlo::run(
                &self.ctx,
                &self.pipes,
                self.options.mc_trials_per_chunk,
                &es,
                problem,
                trials,
                seed,
                progress,
            )
        })?;
        Ok((es, sums))
    }

    /// The census and link clearances of each design's region as the device measures them
    /// (None: the design has no region): the test of the shader's link interference against
    /// [`hsm_model::collision::region_link_clearance`].
    #[cfg(feature = "internals")]
    pub fn region_census(
        &self,
        base: &Problem,
        designs: &[Design],
    ) -> Result<Vec<Option<(GeafResult, RegionLinkClearance)>>, EngineError> {
        let geoms: Vec<(Geometry, Option<f64>)> = designs
            .iter()
            .map(|d| {
                let g = Geometry::from_design(d);
                let c = g.z_limits().map(|z| centre_height(z, &base.region));
                (g, c)
            })
            .collect();
        let items: Vec<(Geometry, f64)> = geoms
            .iter()
            .filter_map(|(g, c)| c.map(|z| (*g, z)))
            .collect();
        let mut census = self.census(&items, &base.region)?.into_iter();
        Ok(geoms
            .iter()
            .map(|(_, c)| c.and_then(|_| census.next()))
            .collect())
    }

    /// The designs `range` of `table` as the device generates them (geometry, centre height,
    /// platform length) with their static verdicts: the test of the generator against the
    /// host's [`Geometry::from_design`] and [`static_violations`].
    #[cfg(feature = "internals")]
    pub fn generated_designs(
        &self,
        base: &Problem,
        table: &LevelTable,
        range: std::ops::Range<u64>,
    ) -> Result<Vec<(DeviceDesign, DeviceStatics)>, EngineError> {
        table.check_range(&range)?;
        by_precision!(
            self.options.precision,
            kernels::generate::generate(&self.ctx, &self.pipes, base, table, range)
        )
    }

    fn eaf(
        &self,
        designs: &[Design],
        poses: &[Pose],
        grid: bool,
    ) -> Result<Vec<EafValue>, EngineError> {
        by_precision!(
            self.options.precision,
            kernels::eaf::run(&self.ctx, &self.pipes, designs, poses, grid)
        )
    }

    fn workspace(
        &self,
        design: &Design,
        angles: &Vec3,
        grid: &PositionGrid,
        accuracy: Option<(&PositionAccuracy, f64)>,
    ) -> Result<Vec<(PoseStatus, bool)>, EngineError> {
        by_precision!(
            self.options.precision,
            kernels::workspace::run(&self.ctx, &self.pipes, design, angles, grid, accuracy)
        )
    }

    fn room(
        &self,
        designs: &[Design],
        spec: &hsm_model::room::VolumeSpec,
    ) -> Result<Vec<hsm_model::room::ColumnVolume>, EngineError> {
        by_precision!(
            self.options.precision,
            kernels::room::run(&self.ctx, &self.pipes, designs, spec)
        )
    }

    fn census(
        &self,
        items: &[(Geometry, f64)],
        spec: &hsm_model::design::RegionSpec,
    ) -> Result<Vec<(GeafResult, RegionLinkClearance)>, EngineError> {
        by_precision!(
            self.options.precision,
            kernels::geaf::run(&self.ctx, &self.pipes, items, spec)
        )
    }
}

/// How often the host stepped in for the device's open singularity verdicts, counted over the
/// process (all engines): tests read it to check that the host path ran.
#[cfg(feature = "internals")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HostResolved {
    /// EAF samples (`eaf_pairs`, `eaf_grid`) evaluated on the host.
    pub eaf_samples: usize,
    /// Census poses evaluated on the host.
    pub census_poses: usize,
    /// Designs whose census was recomputed on the host (the undecided list overflowed).
    pub census_designs: usize,
    /// Workspace grid points whose status was decided on the host.
    pub workspace_points: usize,
    /// Inside workspace points whose accuracy verdict was decided on the host.
    pub workspace_accuracy: usize,
    /// Tiles of full-sweep designs reduced on the device.
    pub reduced_tiles: usize,
    /// Designs of those tiles the reduction left to the host.
    pub reduce_host_designs: usize,
    /// Designs whose link verdict was taken from f64 clearances measured on the host (the
    /// device's smallest clearance within its band of the limit).
    pub link_designs: usize,
}

/// The [`HostResolved`] counts so far.
#[cfg(feature = "internals")]
pub fn host_resolved() -> HostResolved {
    let (census_poses, census_designs, link_designs) = kernels::geaf::host_counts();
    let (workspace_points, workspace_accuracy) = kernels::workspace::host_counts();
    let (reduced_tiles, reduce_host_designs) = kernels::reduce::counts();
    HostResolved {
        eaf_samples: kernels::eaf::host_resolved(),
        census_poses,
        census_designs,
        workspace_points,
        workspace_accuracy,
        reduced_tiles,
        reduce_host_designs,
        link_designs,
    }
}

impl Engine for GpuEngine {
    fn name(&self) -> &'static str {
        "gpu"
    }

    fn device(&self) -> String {
        let p = match self.options.precision {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        };
        format!("{} [{p}]", self.adapter)
    }

    fn precision(&self) -> Precision {
        self.options.precision
    }

    fn eaf_pairs(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        check_pairs(designs, poses)?;
        self.eaf(designs, poses, false)
    }

    fn eaf_grid(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        self.eaf(designs, poses, true)
    }

    fn position_statuses(
        &self,
        design: &Design,
        angles: &Vec3,
        grid: &PositionGrid,
    ) -> Result<Vec<PoseStatus>, EngineError> {
        Ok(self
            .workspace(design, angles, grid, None)?
            .into_iter()
            .map(|(s, _)| s)
            .collect())
    }

    fn accurate_positions(
        &self,
        design: &Design,
        angles: &Vec3,
        grid: &PositionGrid,
        accuracy: &PositionAccuracy,
        max_error_um: f64,
    ) -> Result<Vec<(PoseStatus, bool)>, EngineError> {
        self.workspace(design, angles, grid, Some((accuracy, max_error_um)))
    }

    /// On the device in one dispatch per chunk of designs (`kernels::room`); with an accuracy
    /// limit, or more than `layout::ROOM_MAX_COLUMNS` columns, the host's f64 kernel.
    fn volumes(
        &self,
        designs: &[Design],
        spec: &hsm_model::room::VolumeSpec,
        accuracy: &PositionAccuracy,
    ) -> Result<Vec<hsm_model::room::ColumnVolume>, EngineError> {
        if kernels::room::on_device(spec) {
            self.room(designs, spec)
        } else {
            Ok(hsm_model::room::columns::volumes(designs, spec, accuracy))
        }
    }

    fn assess(&self, base: &Problem, designs: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        // Host, f64: geometry, z limits and region centre, static constraints (cheap).
        let prep: Vec<(
            Geometry,
            Option<f64>,
            Vec<hsm_model::constraints::Violation>,
        )> = designs
            .par_iter()
            .map(|d| {
                let g = Geometry::from_design(d);
                let statics = static_violations(&base.with_design(*d), &g);
                let centre = g.z_limits().map(|z| centre_height(z, &base.region));
                (g, centre, statics)
            })
            .collect();
        let items: Vec<(Geometry, f64)> = prep
            .iter()
            .filter_map(|(g, c, _)| c.map(|z| (*g, z)))
            .collect();
        let mut census = self.census(&items, &base.region)?.into_iter();
        Ok(prep
            .into_iter()
            .zip(designs)
            .map(|((g, c, statics), d)| {
                // The device measured the links with the census; they count only where every
                // other constraint holds (as on every engine).
                let region = c.and_then(|_| census.next());
                let limit = base.limits.link_clearance;
                Assessment::from_parts(
                    region.map(|(r, _)| r),
                    statics,
                    || {
                        region.map(|(_, l)| {
                            kernels::geaf::decided_links(
                                l,
                                limit,
                                self.options.precision,
                                d.r_a + d.lambda_max,
                                || g,
                                &base.region,
                            )
                        })
                    },
                    limit,
                )
            })
            .collect::<Vec<_>>())
        .and_then(|mut out| {
            // `[task]`: the device's own EAF statuses at the task poses, where every other
            // constraint holds ([`append_task`]).
            append_task(self, base, designs, &mut out)?;
            Ok(out)
        })
    }

    /// The designs are generated on the device (`kernels::generate`): geometry, region
    /// centre and static constraints, then the census on them, in one submission per chunk.
    fn assess_levels(
        &self,
        base: &Problem,
        table: &LevelTable,
        range: std::ops::Range<u64>,
    ) -> Result<Vec<Assessment>, EngineError> {
        table.check_range(&range)?;
        // A task is evaluated on host-built designs (`assess`): its poses follow each design.
        if base.task.is_some() || !kernels::generate::supported(table, &range) {
            let designs = table.designs(range)?;
            return self.assess(base, &designs);
        }
        let host_built = |ds: &[Design]| self.assess(base, ds);
        by_precision!(
            self.options.precision,
            kernels::generate::assess(
                &self.ctx,
                &self.pipes,
                base,
                table,
                range,
                &host_built,
                false,
            )
        )
    }

    /// A grid is generated, measured and reduced on the device (`kernels/reduce.rs`); the
    /// host reads back per-tile aggregates and assesses only the designs the device leaves
    /// open.
    fn summarise_levels(
        &self,
        base: &Problem,
        table: &LevelTable,
        range: std::ops::Range<u64>,
        top_k: usize,
    ) -> Result<LevelSummary, EngineError> {
        table.check_range(&range)?;
        // The device's reduction knows no task: with one, every design is assessed.
        if base.task.is_none() && kernels::generate::supported(table, &range) {
            let host_built = |ds: &[Design]| self.assess(base, ds);
            let reduced = by_precision!(
                self.options.precision,
                kernels::reduce::summarise(
                    &self.ctx,
                    &self.pipes,
                    base,
                    table,
                    range.clone(),
                    top_k,
                    &host_built,
                )
            )?;
            if let Some(s) = reduced {
                return Ok(s);
            }
        }
        summarise_assessed(self, base, table, range, top_k)
    }

    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        let (es, sums) = self.montecarlo_sums(problem, trials, seed, progress)?;
        Ok(report_from_sums(problem, &es, &sums, seed))
    }

    fn montecarlo_exact(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        scale: f64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<hsm_model::exact::ExactReport, EngineError> {
        use hsm_model::exact::montecarlo as exact;
        exact::check_arguments(trials)?;
        let q = exact::scaled_problem(problem, scale)?;
        let (es, noms) = exact::prepare(&q)?;
        let sums = self.ctx.op(|| {
            kernels::exact::run(
                &self.ctx,
                &self.pipes,
                self.options.mc_trials_per_chunk,
                &noms,
                &q.budget,
                trials,
                seed,
                progress,
            )
        })?;
        Ok(exact::report_from_sums(&q, &es, &sums, seed, scale))
    }
}
