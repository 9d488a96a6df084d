//! Every layout fact shared by the host and the WGSL shaders, in one place: workgroup sizes,
//! the 48-column error layout of E, the Monte Carlo partial and accumulator layouts, status codes
//! and singularity thresholds are substituted into the shader text by [`header`] (from
//! [`header_u32_constants`]), so no shader or host code writes them as literals; the bindings of
//! each kernel ([`Kernel::bindings`]) are the one source of the explicit bind-group layouts; the
//! structs are mirrored here as `#[repr(C)]` [`bytemuck::Pod`] types (one module per precision).
//! `tests/gpu_shaders.rs` reflects the shaders with naga and checks all three against this file.

use crate::engine::Precision;
use bytemuck::{Pod, Zeroable};
use hsm_model::accuracy::PoseStatus;
use hsm_model::constraints::ConstraintKind;
use hsm_model::error_model::{
    columns, BOUND_MARGIN, KAPPA_SINGULAR, KAPPA_UPPER_DIVISOR, SINGULAR_COS,
};
use hsm_model::math::{CHAINS, ERROR_SOURCES, POSE_COMPONENTS};
use hsm_model::montecarlo::DRAWS_PER_TRIAL;
use std::mem::size_of;

/// Invocations per workgroup of the EAF kernels (one sample each).
pub const EAF_WG: u32 = 64;
/// Invocations per workgroup of the GEAF census (one workgroup per design; a power of two).
pub const GEAF_WG: u32 = 64;
/// Trials per Monte Carlo block: the unit of the fixed-order reduction (each block partial is
/// summed in trial order, blocks in block order within a group of [`MC_GROUP`], groups in
/// group order).
pub const MC_BLOCK: u32 = 64;
/// Blocks per Monte Carlo merge group: `mc_group` sums the groups of a chunk in parallel and
/// `mc_merge` folds them in order, so a chunk of B blocks has a serial depth of MC_GROUP + B /
/// MC_GROUP instead of B.
pub const MC_GROUP: u32 = 64;
/// Invocations per workgroup of the Monte Carlo group sums.
pub const MC_GROUP_WG: u32 = 64;
/// Invocations per workgroup of the Monte Carlo draw (one trial each).
pub const MC_DRAW_WG: u32 = 64;
/// Rows of E (pose, component) per workgroup of the Monte Carlo propagation.
pub const MC_ROWS_WG: u32 = 256;
/// Invocations per workgroup of the Monte Carlo merge.
pub const MC_MERGE_WG: u32 = 64;
/// Invocations per workgroup of the Philox test kernel.
pub const PHILOX_WG: u32 = 64;
/// Invocations per workgroup of the design generator (one design each).
pub const GEN_WG: u32 = 64;
/// Flags of a generated design ([`f32_layout::GenStatics`] `flags`): the links reach the
/// centred level pose at both stroke ends (it has a region).
pub const GEN_HAS_REGION: u32 = 1;
/// Whether it has a region is within the device's rounding: the host assesses the design.
pub const GEN_REGION_UNSURE: u32 = 2;
/// A static verdict is within the device's rounding, or a level is outside its bounds: the
/// host computes the static constraints of the design in f64.
pub const GEN_STATIC_HOST: u32 = 4;
/// R_0 < R_B (architecture singularity).
pub const GEN_ARCH: u32 = 8;
/// The pair chord is below the joint spacing.
pub const GEN_PAIR: u32 = 16;
/// The between-pairs chord is below the joint spacing.
pub const GEN_BETWEEN: u32 = 32;
/// Two neighbouring rails are closer than the actuator width.
pub const GEN_GAP: u32 = 64;
/// Designs per tile of the full sweep's reduction (`full_reduce`, one workgroup per tile).
pub const RED_WG: u32 = 256;
/// Words of a tile's mask of designs left to the host.
pub const RED_MASK_WORDS: u32 = RED_WG / 32;
/// Offsets of a tile's counts (`tile_counts`): the host mask, the designs violating each
/// constraint kind ([`ConstraintKind::code`] order), the feasible count, then (evaluated,
/// feasible) per level entry and the best designs' tile-local indices.
pub const RED_MASK: u32 = 0;
pub const RED_VIOLATIONS: u32 = RED_MASK + RED_MASK_WORDS;
pub const RED_FEASIBLE: u32 = RED_VIOLATIONS + ConstraintKind::COUNT as u32;
pub const RED_LEVELS: u32 = RED_FEASIBLE + 1;
/// A best-design slot of a tile with fewer feasible designs.
pub const RED_EMPTY: u32 = 0xFFFF_FFFF;
/// State bits of a design in the reduction (above the constraint bits): the device decided
/// it; it is feasible.
pub const RED_CERTAIN: u32 = 1 << 16;
pub const RED_FEASIBLE_BIT: u32 = 1 << 17;
/// Offset of `sum[6]` (sum of dX per component) in a Monte Carlo (block, pose) partial.
pub const MC_SUM: u32 = 0;
/// Offset of `sum_sq[6]` (sum of dX^2) in a partial.
pub const MC_SUM_SQ: u32 = MC_SUM + POSE_COMPONENTS as u32;
/// Offset of `max_abs[6]` (largest |dX|) in a partial.
pub const MC_MAX_ABS: u32 = MC_SUM_SQ + POSE_COMPONENTS as u32;
/// Floats per (block, pose) partial: `sum[6]`, `sum_sq[6]`, `max_abs[6]`.
pub const MC_PARTIAL_STRIDE: u32 = MC_MAX_ABS + POSE_COMPONENTS as u32;
/// Floats per pose of the Monte Carlo accumulator: `value[18]`, `compensation[18]`, then the
/// carry of a group left unfinished by a chunk (`value[18]`, `compensation[18]`).
pub const MC_ACC_STRIDE: u32 = 4 * MC_PARTIAL_STRIDE;
/// Trials per exact Monte Carlo block: one `exact_solve` invocation runs a block at one pose in
/// trial order and writes one partial; the host folds the partials in block order.
pub const EXACT_BLOCK: u32 = 64;
/// Invocations per workgroup of the exact Monte Carlo draw (one trial each).
pub const EXACT_DRAW_WG: u32 = 64;
/// Invocations per workgroup of the exact Newton kernel (one (block, pose) each).
pub const EXACT_SOLVE_WG: u32 = 64;
/// Chord iterations of the device's exact Newton (the first is the linear step) before a run
/// counts as not converged.
pub const EXACT_ITERATIONS: u32 = 40;
/// Bins of the iteration histogram in a partial (0 ..= EXACT_ITERATIONS).
pub const EXACT_HIST: u32 = EXACT_ITERATIONS + 1;
/// Offsets of an exact Monte Carlo (block, pose) partial: seven 6-vectors (sums of x_lin,
/// x_lin^2, largest |x_lin|, sums of y, y^2, x_lin y, largest |y|; y = dX_exact - x_lin, E
/// units), then samples, failures and the iteration histogram.
pub const EX_SUM_LIN: u32 = 0;
pub const EX_SUM_SQ_LIN: u32 = EX_SUM_LIN + POSE_COMPONENTS as u32;
pub const EX_MAX_LIN: u32 = EX_SUM_SQ_LIN + POSE_COMPONENTS as u32;
pub const EX_SUM_DIFF: u32 = EX_MAX_LIN + POSE_COMPONENTS as u32;
pub const EX_SUM_SQ_DIFF: u32 = EX_SUM_DIFF + POSE_COMPONENTS as u32;
pub const EX_SUM_CROSS: u32 = EX_SUM_SQ_DIFF + POSE_COMPONENTS as u32;
pub const EX_MAX_DIFF: u32 = EX_SUM_CROSS + POSE_COMPONENTS as u32;
pub const EX_SAMPLES: u32 = EX_MAX_DIFF + POSE_COMPONENTS as u32;
pub const EX_FAILED: u32 = EX_SAMPLES + 1;
pub const EX_HIST: u32 = EX_FAILED + 1;
/// Floats per exact (block, pose) partial.
pub const EXACT_PARTIAL_STRIDE: u32 = EX_HIST + EXACT_HIST;
/// The f32 device's relative step floor: a step at most this times |y| (2^-14, ~500 ulp) is at
/// f32's resolution of y, whose residuals carry the rounding of quantities larger than y; there
/// the 1e-9 mm test cannot be met (large scales), and the run counts as converged.
pub const EXACT_STEP_RELATIVE: f64 = 1.0 / 16_384.0;

/// Entries of E per pose (6 x 48, row-major).
pub const E_ENTRIES: usize = POSE_COMPONENTS * ERROR_SOURCES;
/// `vec4<f32>` per error vector (the Monte Carlo propagation holds a row of E as this many
/// vec4 registers, unrolled in `mc_rows`).
pub const EPS_VEC4: usize = ERROR_SOURCES / 4;
/// Philox blocks (4 words) per trial.
pub const DRAW_BLOCKS: u32 = DRAWS_PER_TRIAL.div_ceil(4) as u32;
/// Most workgroups per dispatch dimension (WebGPU's guaranteed limit).
pub const MAX_WORKGROUPS_PER_DIM: u32 = 65535;
/// GPU-only status code of a pose whose singularity verdict the device leaves to the host
/// (not a [`PoseStatus`]: the host evaluates the pose in f64 by the reference determinant path
/// and replaces it). Defined here once and generated into the shader header.
pub const STATUS_UNDECIDED: u32 = 0xFFFF_FFFF;
/// Pose index of a census clearance that measured nothing (no reachable pose in the chunk).
pub const NO_POSE: u32 = 0xFFFF_FFFF;
/// The distance a census clearance starts from (larger than any distance it measures, and
/// finite in f32: WGSL has no infinity literal).
pub const CLEARANCE_NONE: f64 = 1e30;
/// Entries of the undecided-pose list per design and region pose of a census dispatch (the
/// list has at least [`UNDECIDED_MIN_CAPACITY`] entries; designs whose entries did not fit are
/// recomputed on the host).
pub const UNDECIDED_PER_POSE: u64 = 32;
/// The smallest capacity of the undecided-pose list of one census dispatch.
pub const UNDECIDED_MIN_CAPACITY: u64 = 1024;

/// Invocations per workgroup of the workspace kernel (one point each; the workgroup packs its
/// points into WS_WG / [`WS_PER_WORD`] words).
pub const WS_WG: u32 = 64;
/// Workgroup size of `room_columns` (one column each).
pub const ROOM_WG: u32 = 64;
/// Most columns per side the device's column volume takes (its decision points per interval
/// are held in a fixed array of `ROOM_POINTS` = 160 in `shaders/room.wgsl`).
pub const ROOM_MAX_COLUMNS: usize = 128;
/// Bits of one point's code in the workspace kernel's output.
pub const WS_BITS: u32 = 4;
/// Points per output word of the workspace kernel (point j of word w is point
/// `w * WS_PER_WORD + j` of the chunk, at bits `WS_BITS * j ..`).
pub const WS_PER_WORD: u32 = 32 / WS_BITS;
/// The low bits of a point's code: [`PoseStatus::code`].
pub const WS_STATUS_MASK: u32 = 0b0011;
/// Set (with status ok): the largest 3 sigma position error is within the limit.
pub const WS_ACCURATE: u32 = 0b0100;
/// Set (with status ok): the device leaves the accuracy verdict to the host.
pub const WS_ACCURACY_OPEN: u32 = 0b1000;
/// The code of a point whose status the device leaves to the host.
pub const WS_OPEN: u32 = 0b1111;

/// The singularity verdict the shaders take on q = F^6 / |det Gs| (Gs: G with its moment columns
/// divided by the platform length, F^2 its squared Frobenius norm) and min |c_i|, per precision.
///
/// * f64: Type I singular when min |c_i| < [`SINGULAR_COS`]; regular when q <= `q_regular` =
///   108 [`KAPPA_SINGULAR`] / [`BOUND_MARGIN`] (then kappa <= 1e6 / 1.01 for certain);
///   singular when q > `q_singular` = 216 ([`KAPPA_SINGULAR`] [`BOUND_MARGIN`])^6 (then
///   kappa > 1.01e6 for certain): the fast engine's [`hsm_model::error_model::bound_flags`] exactly.
///   Anything else (NaN included) is [`STATUS_UNDECIDED`].
/// * f32: the device never calls a pose singular (`decides_singular` false). Regular when
///   q <= 108 [`KAPPA_SINGULAR`] / 2 and min |c_i| >= 1e-5 (`cos_regular`): an f32 det of
///   the scaled G carries a relative error of about kappa * 1e-7 (<= 5e-2 below the bound), so
///   a factor 2 on the bound keeps the regular verdict certain, and |c_i| >= 1e-5 is four
///   decades above f32's rounding of c (~1e-7 relative to |a| |n| = 1) and of
///   [`SINGULAR_COS`]. Everything else (non-finite included) is [`STATUS_UNDECIDED`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceVerdict {
    /// min |c_i| below this: Type I singular (f64 only).
    pub cos_singular: f64,
    /// min |c_i| at least this is needed for a regular verdict.
    pub cos_regular: f64,
    /// q at most this: regular.
    pub q_regular: f64,
    /// q above this: singular (where `decides_singular`).
    pub q_singular: f64,
    /// Whether the device may call a pose singular.
    pub decides_singular: bool,
}

impl DeviceVerdict {
    /// The thresholds of a precision.
    pub fn of(precision: Precision) -> DeviceVerdict {
        let lower = KAPPA_SINGULAR * BOUND_MARGIN;
        let q_singular = 216.0 * lower.powi(6);
        match precision {
            Precision::F64 => DeviceVerdict {
                cos_singular: SINGULAR_COS,
                cos_regular: SINGULAR_COS,
                q_regular: KAPPA_UPPER_DIVISOR * (KAPPA_SINGULAR / BOUND_MARGIN),
                q_singular,
                decides_singular: true,
            },
            Precision::F32 => DeviceVerdict {
                cos_singular: 0.0,
                cos_regular: F32_COS_REGULAR,
                q_regular: KAPPA_UPPER_DIVISOR * (KAPPA_SINGULAR / F32_MARGIN),
                q_singular,
                decides_singular: false,
            },
        }
    }
}

/// The f32 device's margin on the regular bound (see [`DeviceVerdict`]).
pub const F32_MARGIN: f64 = 2.0;
/// The smallest min |c_i| the f32 device calls regular (see [`DeviceVerdict`]).
pub const F32_COS_REGULAR: f64 = 1e-5;

/// The margins of the workspace kernel (`shaders/workspace.wgsl`), per precision, on top of
/// [`DeviceVerdict`]: the device decides only what these make certain and leaves every other
/// point to the host's f64 (status by the reference determinant path, accuracy by
/// [`hsm_model::position_error::PositionAccuracy`]), so its census equals the f64 one.
///
/// * Reachability and stroke: with S = (a.d)^2 + |d|^2 + l^2 per chain, the device's
///   discriminant is within `ik_tol` S of the exact one at the f64 grid point (f32: the point's
///   coordinates and d_i rounded to f32, about 16 ulp of S, plus the arithmetic, about 5 ulp;
///   `ik_tol` = 1e-5 is some 160 ulp). A chain is unreachable for certain below -`ik_tol` S,
///   reachable above +`ik_tol` S, else open; then lambda = a.d - s (s = sqrt disc) is within
///   `ik_tol` (|a.d| + s + S / s) of the exact one, and a lambda that close to 0 or lambda_max
///   leaves the stroke test open.
/// * The rows of G: to first order the rounding of the inputs (|dd| <= ~M u, M the larger of
///   the summands of d_i) moves n_i by |dd| (1 + l / s) / l, the discriminant's arithmetic by
///   ~S u / (s l) and n's own by ~u, so G's entries carry a relative error below `delta` =
///   `rounding` max_i (1 + (M / l) (1 + l / s) + S / (s l)), `rounding` = 8 u. A perturbation
///   of relative size `delta` changes |det| by a factor within 1 +- 6 kappa `delta` and the
///   rows of G^-1 by a relative kappa `delta`, with kappa <= q / 108 (the upper bound of
///   [`hsm_model::error_model::bound_flags`]): a regular verdict also needs 6 kappa_ub `delta` <=
///   `det_change` (0.5: with the factor 2 of [`F32_MARGIN`] the exact q is still below the f64
///   bound), min |c_i| must clear its thresholds by 2 `delta`, and the f64 device's singular
///   verdict by q needs `delta` <= `singular_delta`.
/// * Accuracy: 3 sigma is compared with the limit within the relative band `accuracy_band` +
///   6 kappa_ub `delta` (`accuracy_band` = 1e-3 covers the f32 rounding of the covariance
///   itself); points in the band are left to the host.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceMargins {
    pub ik_tol: f64,
    pub rounding: f64,
    pub det_change: f64,
    pub singular_delta: f64,
    pub accuracy_band: f64,
}

impl WorkspaceMargins {
    /// The margins of a precision.
    pub fn of(precision: Precision) -> WorkspaceMargins {
        match precision {
            Precision::F32 => WorkspaceMargins {
                ik_tol: 1e-5,
                rounding: 8.0 * f32::EPSILON as f64 / 2.0,
                det_change: 0.5,
                singular_delta: 0.0,
                accuracy_band: 1e-3,
            },
            Precision::F64 => WorkspaceMargins {
                ik_tol: 1e-13,
                rounding: 8.0 * f64::EPSILON / 2.0,
                det_change: 0.5,
                singular_delta: 1e-9,
                accuracy_band: 1e-3,
            },
        }
    }
}

/// The `u32` constants of the workspace kernel in the header.
pub fn workspace_u32_constants() -> [(&'static str, u32); 7] {
    [
        ("WS_WG", WS_WG),
        ("WS_BITS", WS_BITS),
        ("WS_PER_WORD", WS_PER_WORD),
        ("WS_STATUS_MASK", WS_STATUS_MASK),
        ("WS_ACCURATE", WS_ACCURATE),
        ("WS_ACCURACY_OPEN", WS_ACCURACY_OPEN),
        ("WS_OPEN", WS_OPEN),
    ]
}

/// The `real` constants of the workspace kernel in the header at `precision`: the margins of
/// [`WorkspaceMargins::of`] and the divisor of the condition number's upper bound.
pub fn workspace_real_constants(precision: Precision) -> [(&'static str, f64); 6] {
    let m = WorkspaceMargins::of(precision);
    [
        ("WS_IK_TOL", m.ik_tol),
        ("WS_ROUNDING", m.rounding),
        ("WS_DET_CHANGE", m.det_change),
        ("WS_SINGULAR_DELTA", m.singular_delta),
        ("WS_ACCURACY_BAND", m.accuracy_band),
        ("WS_KAPPA_DIVISOR", KAPPA_UPPER_DIVISOR),
    ]
}

/// Bytes of one Monte Carlo block of f32 error vectors (the largest unit that cannot be split,
/// and the workgroup-memory tile of `mc_rows`).
pub const MC_EPS_BLOCK_BYTES: u64 =
    MC_BLOCK as u64 * ERROR_SOURCES as u64 * size_of::<f32>() as u64;

// Compile-time checks of the constants' relations.
const _: () = {
    assert!(GEAF_WG.is_power_of_two());
    // The reduction: whole mask words, constraint bits below its state bits.
    assert!(RED_WG.is_multiple_of(32) && ConstraintKind::COUNT <= 16);
    // The undecided code is none of PoseStatus's.
    assert!(STATUS_UNDECIDED > 3);
    // The workspace kernel's codes: whole points per word, the bits apart, the open code
    // within a point's bits and none of the codes with status bits alone.
    assert!(WS_BITS * WS_PER_WORD == 32 && WS_WG.is_multiple_of(WS_PER_WORD));
    assert!(WS_ACCURATE & WS_STATUS_MASK == 0);
    assert!(WS_ACCURACY_OPEN & (WS_STATUS_MASK | WS_ACCURATE) == 0);
    assert!(WS_OPEN < 1 << WS_BITS && WS_OPEN > WS_STATUS_MASK);
    assert!(MC_ACC_STRIDE == 4 * MC_PARTIAL_STRIDE);
    assert!(E_ENTRIES == CHAINS * ERROR_SOURCES);
    assert!(DRAW_BLOCKS as usize * 4 >= DRAWS_PER_TRIAL);
    // `mc_rows` holds a row of E as 12 vec4 registers, written out (no dynamic indexing):
    // a change of the error count must change that kernel too.
    assert!(ERROR_SOURCES.is_multiple_of(4) && EPS_VEC4 == 12);
    // The error blocks of E tile its 48 columns in order: 6 actuators, 6 links, 6 x 3 platform
    // joints, 6 x 3 base joints.
    assert!(columns::ACTUATOR == 0);
    assert!(columns::LINK == columns::ACTUATOR + CHAINS);
    assert!(columns::PLATFORM_JOINT == columns::LINK + CHAINS);
    assert!(columns::BASE_JOINT == columns::PLATFORM_JOINT + 3 * CHAINS);
    assert!(ERROR_SOURCES == columns::BASE_JOINT + 3 * CHAINS);
    // The error vectors of one block live in workgroup memory: within WebGPU's 16 KiB default.
    assert!(MC_EPS_BLOCK_BYTES <= 16384);
    // The exact partial: seven pose-component vectors, then samples, failures, histogram.
    assert!(EX_SAMPLES == 7 * POSE_COMPONENTS as u32);
    assert!(EXACT_PARTIAL_STRIDE == EX_HIST + EXACT_ITERATIONS + 1);
};

/// The `u32` constants of the generated shader header, by WGSL name (the one list the header
/// is written from and the shader tests check).
pub fn header_u32_constants() -> [(&'static str, u32); 72] {
    [
        ("EAF_WG", EAF_WG),
        ("GEAF_WG", GEAF_WG),
        ("MC_BLOCK", MC_BLOCK),
        ("MC_DRAW_WG", MC_DRAW_WG),
        ("MC_ROWS_WG", MC_ROWS_WG),
        ("MC_MERGE_WG", MC_MERGE_WG),
        ("MC_GROUP", MC_GROUP),
        ("MC_GROUP_WG", MC_GROUP_WG),
        ("RED_WG", RED_WG),
        ("RED_MASK_WORDS", RED_MASK_WORDS),
        ("RED_MASK", RED_MASK),
        ("RED_VIOLATIONS", RED_VIOLATIONS),
        ("RED_FEASIBLE", RED_FEASIBLE),
        ("RED_LEVELS", RED_LEVELS),
        ("RED_EMPTY", RED_EMPTY),
        ("RED_CERTAIN", RED_CERTAIN),
        ("RED_FEASIBLE_BIT", RED_FEASIBLE_BIT),
        ("KIND_COUNT", ConstraintKind::COUNT as u32),
        ("KIND_WORKSPACE", ConstraintKind::Workspace.code() as u32),
        (
            "KIND_ARCHITECTURE",
            ConstraintKind::ArchitectureSingularity.code() as u32,
        ),
        (
            "KIND_JOINT_SPACING",
            ConstraintKind::JointSpacing.code() as u32,
        ),
        (
            "KIND_ACTUATOR_SPACING",
            ConstraintKind::ActuatorSpacing.code() as u32,
        ),
        (
            "KIND_LINK_INTERFERENCE",
            ConstraintKind::LinkInterference.code() as u32,
        ),
        ("PHILOX_WG", PHILOX_WG),
        ("ROOM_WG", ROOM_WG),
        ("CHAINS", CHAINS as u32),
        ("POSE_COMPONENTS", POSE_COMPONENTS as u32),
        ("ERROR_SOURCES", ERROR_SOURCES as u32),
        ("E_ENTRIES", E_ENTRIES as u32),
        ("EPS_VEC4", EPS_VEC4 as u32),
        ("COL_ACTUATOR", columns::ACTUATOR as u32),
        ("COL_LINK", columns::LINK as u32),
        ("COL_PLATFORM_JOINT", columns::PLATFORM_JOINT as u32),
        ("COL_BASE_JOINT", columns::BASE_JOINT as u32),
        ("MC_SUM", MC_SUM),
        ("MC_SUM_SQ", MC_SUM_SQ),
        ("MC_MAX_ABS", MC_MAX_ABS),
        ("MC_PARTIAL_STRIDE", MC_PARTIAL_STRIDE),
        ("MC_ACC_STRIDE", MC_ACC_STRIDE),
        ("DRAW_BLOCKS", DRAW_BLOCKS),
        ("STATUS_OK", PoseStatus::Ok.code()),
        ("STATUS_OUT_OF_STROKE", PoseStatus::OutOfStroke.code()),
        ("STATUS_UNREACHABLE", PoseStatus::Unreachable.code()),
        ("STATUS_SINGULAR", PoseStatus::Singular.code()),
        ("STATUS_UNDECIDED", STATUS_UNDECIDED),
        ("NO_POSE", NO_POSE),
        ("MAX_WORKGROUPS_PER_DIM", MAX_WORKGROUPS_PER_DIM),
        ("DRAWS_PER_TRIAL", DRAWS_PER_TRIAL as u32),
        ("EXACT_BLOCK", EXACT_BLOCK),
        ("EXACT_DRAW_WG", EXACT_DRAW_WG),
        ("EXACT_SOLVE_WG", EXACT_SOLVE_WG),
        ("EXACT_ITERATIONS", EXACT_ITERATIONS),
        ("EXACT_HIST", EXACT_HIST),
        ("EX_SUM_LIN", EX_SUM_LIN),
        ("EX_SUM_SQ_LIN", EX_SUM_SQ_LIN),
        ("EX_MAX_LIN", EX_MAX_LIN),
        ("EX_SUM_DIFF", EX_SUM_DIFF),
        ("EX_SUM_SQ_DIFF", EX_SUM_SQ_DIFF),
        ("EX_SUM_CROSS", EX_SUM_CROSS),
        ("EX_MAX_DIFF", EX_MAX_DIFF),
        ("EX_SAMPLES", EX_SAMPLES),
        ("EX_FAILED", EX_FAILED),
        ("EX_HIST", EX_HIST),
        ("EXACT_PARTIAL_STRIDE", EXACT_PARTIAL_STRIDE),
        ("GEN_WG", GEN_WG),
        ("GEN_HAS_REGION", GEN_HAS_REGION),
        ("GEN_REGION_UNSURE", GEN_REGION_UNSURE),
        ("GEN_STATIC_HOST", GEN_STATIC_HOST),
        ("GEN_ARCH", GEN_ARCH),
        ("GEN_PAIR", GEN_PAIR),
        ("GEN_BETWEEN", GEN_BETWEEN),
        ("GEN_GAP", GEN_GAP),
    ]
}

/// The `f32` constants of the header (the exact Monte Carlo kernel is always f32): its step
/// tolerance ([`hsm_model::exact::machine::STEP_TOLERANCE_MM`]), relative step floor, and unit
/// factors (um to mm, mm and rad to E's units).
pub fn header_f32_constants() -> [(&'static str, f64); 4] {
    [
        ("EXACT_TOL_MM", hsm_model::exact::machine::STEP_TOLERANCE_MM),
        ("EXACT_STEP_RELATIVE", EXACT_STEP_RELATIVE),
        ("EXACT_UM_TO_MM", hsm_model::exact::machine::UM_TO_MM),
        ("EXACT_TO_E_UNITS", hsm_model::exact::montecarlo::TO_E_UNITS),
    ]
}

/// The `real` constants of the header at `precision` (the precision of the kernel): the
/// thresholds of [`DeviceVerdict::of`], [`CLEARANCE_NONE`] and the generator's bands
/// ([`gen_bands`]).
pub fn header_real_constants(precision: Precision) -> [(&'static str, f64); 7] {
    let v = DeviceVerdict::of(precision);
    let (region, statics) = gen_bands(precision);
    [
        ("COS_SINGULAR", v.cos_singular),
        ("COS_REGULAR", v.cos_regular),
        ("Q_REGULAR", v.q_regular),
        ("Q_SINGULAR", v.q_singular),
        ("CLEARANCE_NONE", CLEARANCE_NONE),
        ("GEN_BAND_REGION", region),
        ("GEN_BAND_STATIC", statics),
    ]
}

/// The design generator's bands at `precision`: (region, static). A link's reach
/// r^2 = l^2 - |q_xy|^2 at a stroke end within `region` (l^2 + |q_xy|^2) of 0 leaves the
/// region to the host ([`GEN_REGION_UNSURE`]); a static measure within `static` (r_a +
/// lambda_max + r_b) of its limit leaves the static constraints to the host
/// ([`GEN_STATIC_HOST`]). f32: 1e-4, about a thousand times the rounding of geometry built in
/// f32 from f64 sines and lengths (relative ~1e-7 of the design's size); f64: 1e-10.
pub fn gen_bands(precision: Precision) -> (f64, f64) {
    match precision {
        Precision::F32 => (1e-4, 1e-4),
        Precision::F64 => (1e-10, 1e-10),
    }
}

/// The `bool` constants of the header at `precision`.
pub fn header_bool_constants(precision: Precision) -> [(&'static str, bool); 1] {
    [(
        "DECIDES_SINGULAR",
        DeviceVerdict::of(precision).decides_singular,
    )]
}

/// The generated first lines of every shader: the `real` alias and the constants above.
pub fn header(precision: Precision) -> String {
    use std::fmt::Write;
    let real = match precision {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    };
    let mut s =
        format!("// Generated by crates/engines/src/gpu/layout.rs.\nalias real = {real};\n");
    for (name, v) in header_u32_constants() {
        let _ = writeln!(s, "const {name}: u32 = {v}u;");
    }
    for (name, v) in header_real_constants(precision) {
        let _ = writeln!(s, "const {name}: real = {v:e};");
    }
    for (name, v) in header_f32_constants() {
        let _ = writeln!(s, "const {name}: f32 = {v:e};");
    }
    for (name, v) in header_bool_constants(precision) {
        let _ = writeln!(s, "const {name}: bool = {v};");
    }
    for (name, v) in workspace_u32_constants() {
        let _ = writeln!(s, "const {name}: u32 = {v}u;");
    }
    for (name, v) in workspace_real_constants(precision) {
        let _ = writeln!(s, "const {name}: real = {v:e};");
    }
    s
}

/// The shader programs (each a header plus WGSL files concatenated: WGSL has no includes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// `eaf_grid` and `eaf_pairs`.
    Eaf,
    /// `geaf_census`.
    Geaf,
    /// `mc_draw`, `mc_rows`, `mc_group` and `mc_merge` (always f32).
    MonteCarlo,
    /// `philox_blocks` (always f32).
    Philox,
    /// `exact_draw` and `exact_solve`: the exact-kinematics Monte Carlo (always f32).
    Exact,
    /// `design_gen`: designs of a level table built on the device.
    DesignGen,
    /// `workspace_points`: the constant-orientation workspace's status and accuracy census.
    Workspace,
    /// `full_reduce`: a full sweep's chunk reduced on the device.
    Reduce,
    /// `room_columns`: the column volume of a population of designs at R = I.
    Room,
}

impl Kernel {
    /// Every kernel.
    pub const ALL: [Kernel; 9] = [
        Kernel::Eaf,
        Kernel::Geaf,
        Kernel::MonteCarlo,
        Kernel::Philox,
        Kernel::Exact,
        Kernel::DesignGen,
        Kernel::Workspace,
        Kernel::Reduce,
        Kernel::Room,
    ];

    /// Whether the kernel has an f64 variant.
    pub fn has_f64(self) -> bool {
        matches!(
            self,
            Kernel::Eaf
                | Kernel::Geaf
                | Kernel::DesignGen
                | Kernel::Workspace
                | Kernel::Reduce
                | Kernel::Room
        )
    }

    /// Entry points.
    pub fn entry_points(self) -> &'static [&'static str] {
        match self {
            Kernel::Eaf => &["eaf_grid", "eaf_pairs"],
            Kernel::Geaf => &["geaf_census"],
            Kernel::MonteCarlo => &["mc_draw", "mc_rows", "mc_group", "mc_merge"],
            Kernel::Philox => &["philox_blocks"],
            Kernel::Exact => &["exact_draw", "exact_solve"],
            Kernel::DesignGen => &["design_gen"],
            Kernel::Workspace => &["workspace_points"],
            Kernel::Reduce => &["full_reduce"],
            Kernel::Room => &["room_columns"],
        }
    }

    /// The buffers of the kernel's bind group 0, in binding order (binding i is entry i): the
    /// one source of the explicit bind-group layouts (`gpu/pipelines.rs`), checked against the
    /// shaders' declarations by `tests/gpu_shaders.rs`. Every entry point of a kernel shares
    /// this layout.
    pub fn bindings(self) -> &'static [Binding] {
        use BindingKind::{ReadOnly, ReadWrite, Uniform};
        const fn b(binding: u32, name: &'static str, kind: BindingKind) -> Binding {
            Binding {
                binding,
                name,
                kind,
            }
        }
        const EAF: [Binding; 5] = [
            b(0, "params", Uniform(size_of::<EafParams>() as u64)),
            b(1, "designs", ReadOnly),
            b(2, "poses", ReadOnly),
            b(3, "out_eaf", ReadWrite),
            b(4, "out_status", ReadWrite),
        ];
        const GEAF: [Binding; 6] = [
            b(0, "gp", Uniform(size_of::<GeafParams>() as u64)),
            b(1, "designs", ReadOnly),
            b(2, "region", ReadOnly),
            b(3, "census", ReadWrite),
            b(4, "undecided_count", ReadWrite),
            b(5, "undecided", ReadWrite),
        ];
        const MONTECARLO: [Binding; 5] = [
            b(0, "mp", Uniform(size_of::<McParams>() as u64)),
            b(1, "emat", ReadOnly),
            b(2, "partials", ReadWrite),
            b(3, "acc", ReadWrite),
            b(4, "eps", ReadWrite),
        ];
        const PHILOX: [Binding; 2] = [
            b(0, "pp", Uniform(size_of::<PhiloxParams>() as u64)),
            b(1, "words", ReadWrite),
        ];
        const EXACT: [Binding; 4] = [
            b(0, "xp", Uniform(size_of::<ExactParams>() as u64)),
            b(1, "poses", ReadOnly),
            b(2, "eps", ReadWrite),
            b(3, "partials", ReadWrite),
        ];
        const DESIGN_GEN: [Binding; 5] = [
            b(0, "gp", Uniform(size_of::<GenParams>() as u64)),
            b(1, "consts", ReadOnly),
            b(2, "levels", ReadOnly),
            b(3, "gen_designs", ReadWrite),
            b(4, "gen_statics", ReadWrite),
        ];
        const REDUCE: [Binding; 7] = [
            b(0, "gp", Uniform(size_of::<GenParams>() as u64)),
            b(1, "rp", Uniform(size_of::<ReduceParams>() as u64)),
            b(2, "consts", ReadOnly),
            b(3, "census", ReadOnly),
            b(4, "gen_statics", ReadOnly),
            b(5, "tile_counts", ReadWrite),
            b(6, "tile_sums", ReadWrite),
        ];
        const WORKSPACE: [Binding; 3] = [
            b(0, "wp", Uniform(size_of::<WsParams>() as u64)),
            b(1, "wd", ReadOnly),
            b(2, "codes", ReadWrite),
        ];
        const ROOM: [Binding; 3] = [
            b(0, "rp", Uniform(size_of::<RoomParams>() as u64)),
            b(1, "rooms", ReadOnly),
            b(2, "lengths", ReadWrite),
        ];
        match self {
            Kernel::Eaf => &EAF,
            Kernel::Geaf => &GEAF,
            Kernel::MonteCarlo => &MONTECARLO,
            Kernel::Philox => &PHILOX,
            Kernel::Exact => &EXACT,
            Kernel::DesignGen => &DESIGN_GEN,
            Kernel::Workspace => &WORKSPACE,
            Kernel::Reduce => &REDUCE,
            Kernel::Room => &ROOM,
        }
    }

    /// The full WGSL text of the kernel at `precision` (kernels without an f64 variant
    /// ignore it).
    pub fn source(self, precision: Precision) -> String {
        let p = if self.has_f64() {
            precision
        } else {
            Precision::F32
        };
        let parts: &[&str] = match self {
            Kernel::Eaf => &[MODEL_WGSL, EAF_WGSL],
            Kernel::Geaf => &[MODEL_WGSL, COLLISION_WGSL, CENSUS_WGSL, GEAF_WGSL],
            Kernel::MonteCarlo => &[
                PHILOX_WGSL,
                ERROR_DRAWS_WGSL,
                COMPENSATED_WGSL,
                MONTECARLO_WGSL,
            ],
            Kernel::Philox => &[PHILOX_WGSL, PHILOX_TEST_WGSL],
            Kernel::Exact => &[PHILOX_WGSL, ERROR_DRAWS_WGSL, EXACT_WGSL],
            Kernel::DesignGen => &[MODEL_WGSL, DESIGN_TABLE_WGSL, DESIGN_GEN_WGSL],
            Kernel::Workspace => &[WORKSPACE_WGSL],
            Kernel::Reduce => &[
                DESIGN_TABLE_WGSL,
                CENSUS_WGSL,
                COMPENSATED_WGSL,
                REDUCE_WGSL,
            ],
            Kernel::Room => &[MODEL_WGSL, COLLISION_WGSL, ROOM_WGSL],
        };
        let mut s = header(p);
        for part in parts {
            s.push('\n');
            s.push_str(part);
        }
        s
    }
}

/// How a kernel binds one buffer (all in group 0, visible to compute).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BindingKind {
    /// A uniform parameter block of this many bytes (`size_of` its host struct).
    Uniform(u64),
    /// A read-only storage array.
    ReadOnly,
    /// A read-write storage array.
    ReadWrite,
}

/// One binding of a kernel: index, WGSL variable name and kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub binding: u32,
    pub name: &'static str,
    pub kind: BindingKind,
}

const MODEL_WGSL: &str = include_str!("../../../../shaders/model.wgsl");
const EAF_WGSL: &str = include_str!("../../../../shaders/eaf.wgsl");
const COLLISION_WGSL: &str = include_str!("../../../../shaders/collision.wgsl");
const GEAF_WGSL: &str = include_str!("../../../../shaders/geaf.wgsl");
const PHILOX_WGSL: &str = include_str!("../../../../shaders/philox.wgsl");
const PHILOX_TEST_WGSL: &str = include_str!("../../../../shaders/philox_test.wgsl");
const ERROR_DRAWS_WGSL: &str = include_str!("../../../../shaders/error_draws.wgsl");
const MONTECARLO_WGSL: &str = include_str!("../../../../shaders/montecarlo.wgsl");
const EXACT_WGSL: &str = include_str!("../../../../shaders/exact.wgsl");
const DESIGN_GEN_WGSL: &str = include_str!("../../../../shaders/design_gen.wgsl");
const DESIGN_TABLE_WGSL: &str = include_str!("../../../../shaders/design_table.wgsl");
const CENSUS_WGSL: &str = include_str!("../../../../shaders/census.wgsl");
const REDUCE_WGSL: &str = include_str!("../../../../shaders/reduce.wgsl");
const COMPENSATED_WGSL: &str = include_str!("../../../../shaders/compensated.wgsl");
const WORKSPACE_WGSL: &str = include_str!("../../../../shaders/workspace.wgsl");
const ROOM_WGSL: &str = include_str!("../../../../shaders/room.wgsl");

/// Uniform parameters of `eaf_grid` / `eaf_pairs` (WGSL `EafParams`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct EafParams {
    pub count: u32,
    pub n_poses: u32,
    pub pad0: u32,
    pub pad1: u32,
}

/// Uniform parameters of `geaf_census` (WGSL `GeafParams`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GeafParams {
    pub n_designs: u32,
    pub n_poses: u32,
    /// Entries of the undecided-pose list.
    pub undecided_capacity: u32,
    /// Poses of the chunk, from its first, that stand for themselves; each of the others
    /// stands for two (the region's mirror half, [`hsm_model::region::MIRROR_HALF`]).
    pub single_poses: u32,
}

/// Uniform parameters of `design_gen` (WGSL `GenParams`): per free variable ([`hsm_model::design::Var::ALL`]
/// order, entry v at `[v / 4][v % 4]`) its first entry in the level buffer, its level count and
/// (grid) the level of the chunk's first design; the grid's variables fastest first.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct GenParams {
    /// Designs in this chunk.
    pub n: u32,
    /// 1: list indexing; 0: grid.
    pub list: u32,
    /// Grid axes.
    pub n_axes: u32,
    /// List: index of the chunk's first design.
    pub first: u32,
    pub offset: [[u32; 4]; 2],
    pub count: [[u32; 4]; 2],
    pub start: [[u32; 4]; 2],
    pub axis: [[u32; 4]; 2],
}

/// Uniform parameters of the full sweep's reduction (WGSL `ReduceParams`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ReduceParams {
    /// Region poses.
    pub n_poses: u32,
    /// Best designs kept per tile (at most [`RED_WG`]).
    pub top: u32,
    /// Level entries of the table.
    pub n_stats: u32,
    pub pad0: u32,
}

/// Uniform parameters of the Monte Carlo kernels (WGSL `McParams`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct McParams {
    pub first_lo: u32,
    pub first_hi: u32,
    pub trials_lo: u32,
    pub trials_hi: u32,
    pub n_poses: u32,
    pub n_blocks: u32,
    pub seed_lo: u32,
    pub seed_hi: u32,
    pub actuator: f32,
    pub link: f32,
    pub platform_joint: f32,
    pub base_joint: f32,
    pub rail_alignment: f32,
    /// 1 when the chunk holds the run's last block (the linear Monte Carlo's merge).
    pub last_chunk: u32,
    pub pad1: u32,
    pub pad2: u32,
}

/// Uniform parameters of the exact Monte Carlo kernels (WGSL `ExactParams`, the same layout):
/// the same trial range, seed and (scaled) error budget as the linear Monte Carlo's.
pub type ExactParams = McParams;

/// The nominal quantities of one region pose for `exact_solve` (WGSL `ExactPose`), computed
/// in f64 on the host ([`hsm_model::exact::NominalPose`]) and rounded to f32: chain i at
/// [3i, 3i + 3), R and G^-1 row-major.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ExactPose {
    pub n: [f32; 18],
    pub b: [f32; 18],
    pub a: [f32; 18],
    pub c: [f32; 6],
    /// 1 / (2 l_i).
    pub half_inv_l: [f32; 6],
    pub r: [f32; 9],
    pub platform_length: f32,
    pub g_inv: [f32; 36],
}

impl ExactPose {
    /// From the model's nominal pose.
    pub fn new(nom: &hsm_model::exact::NominalPose) -> ExactPose {
        let mut e = ExactPose::zeroed();
        for i in 0..CHAINS {
            for k in 0..3 {
                e.n[3 * i + k] = nom.n[i][k] as f32;
                e.b[3 * i + k] = nom.b[i][k] as f32;
                e.a[3 * i + k] = nom.a[i][k] as f32;
            }
            e.c[i] = nom.c[i] as f32;
            e.half_inv_l[i] = (0.5 / nom.l[i]) as f32;
        }
        for k in 0..9 {
            e.r[k] = nom.rotation[(k / 3, k % 3)] as f32;
        }
        for k in 0..36 {
            e.g_inv[k] = nom.g_inv[(k / 6, k % 6)] as f32;
        }
        e.platform_length = nom.platform_length as f32;
        e
    }
}

/// Uniform parameters of `workspace_points` (WGSL `WsParams`): the chunk's first point (index in
/// the whole grid, a multiple of [`WS_PER_WORD`]) and point count, the grid's points per x row
/// and per y column, and whether to decide the accuracy bit.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct WsParams {
    pub first: u32,
    pub count: u32,
    pub nx: u32,
    pub ny: u32,
    pub accuracy: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

/// Uniform parameters of `room_columns` (WGSL `RoomParams`): the chunk's first column (over
/// its designs, design-major) and column count, the columns per side and the rows computed
/// per design.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct RoomParams {
    pub first: u32,
    pub count: u32,
    pub n: u32,
    pub rows: u32,
}

/// Uniform parameters of `philox_blocks` (WGSL `PhiloxParams`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct PhiloxParams {
    pub seed_lo: u32,
    pub seed_hi: u32,
    pub trial_lo: u32,
    pub trial_hi: u32,
    pub count: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

/// The platform length of a geometry: the RMS distance of the platform joints B'_i from their
/// centroid, as [`hsm_model::error_model::platform_length`] computes it from solved joints (the
/// distances are invariant under the pose's rigid motion).
pub fn platform_length(g: &hsm_model::geometry::Geometry) -> f64 {
    let c = g.bp.iter().sum::<hsm_model::math::Vec3>() / CHAINS as f64;
    (g.bp.iter().map(|b| (b - c).norm_squared()).sum::<f64>() / CHAINS as f64).sqrt()
}

macro_rules! real_structs {
    ($(#[$m:meta])* $module:ident, $real:ty) => {
        $(#[$m])*
        pub mod $module {
            use hsm_model::geometry::Geometry;
            use hsm_model::kinematics::Pose;
            use bytemuck::{Pod, Zeroable};

            /// The scalar of this variant.
            pub type Real = $real;

            /// One design's geometry (WGSL `Design`).
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GpuDesign {
                pub a0: [Real; 18],
                pub a: [Real; 18],
                pub bp: [Real; 18],
                pub l: [Real; 6],
                pub lambda_max: Real,
                pub centre_z: Real,
                /// The platform length L of the singularity verdict: the RMS distance of the
                /// platform joints B'_i from their centroid (R_B for a nominal design;
                /// [`hsm_model::error_model::platform_length`]).
                pub platform_length: Real,
                /// 1 when the census measures the design (0: a generated design without a
                /// region, or one whose region the host decides).
                pub region: Real,
            }

            impl GpuDesign {
                /// From a geometry (f64) and its region centre height (0 if none).
                pub fn new(g: &Geometry, centre_z: f64) -> GpuDesign {
                    let mut d = GpuDesign::zeroed();
                    for i in 0..6 {
                        for k in 0..3 {
                            d.a0[3 * i + k] = g.a0[i][k] as Real;
                            d.a[3 * i + k] = g.a[i][k] as Real;
                            d.bp[3 * i + k] = g.bp[i][k] as Real;
                        }
                        d.l[i] = g.l[i] as Real;
                    }
                    d.lambda_max = g.lambda_max as Real;
                    d.centre_z = centre_z as Real;
                    d.platform_length = super::platform_length(g) as Real;
                    d.region = 1.0;
                    d
                }
            }

            /// One level of one free variable for `design_gen` (WGSL `GenLevel`), prepared in
            /// f64 on the host.
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GenLevel {
                /// The value in model units (mm, rad).
                pub value: Real,
                /// cos and sin of the angle (beta, alpha), of psi / 2 for psi.
                pub c: Real,
                pub s: Real,
                /// h: sqrt(r_a^2 - h^2 / 4); psi: sin((120 deg - psi) / 2).
                pub extra: Real,
                /// 1 when the level is outside its variable's bounds.
                pub bound_fail: Real,
                pub pad0: Real,
                /// psi: cos and sin of each chain's platform joint angle theta_k + s psi / 2.
                pub phi_c: [Real; 6],
                pub phi_s: [Real; 6],
            }

            /// What every design of a level table shares (WGSL `GenConsts`).
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GenConsts {
                pub r_a: Real,
                pub lambda_max: Real,
                pub joint_spacing: Real,
                pub actuator_width: Real,
                pub height_fraction: Real,
                /// The link clearance limit rounded up to `Real` (the reduction's link rule).
                pub link_limit: Real,
                /// cos and sin of theta_k = 120 deg k.
                pub theta_c: [Real; 3],
                pub theta_s: [Real; 3],
            }

            /// The static constraints of one generated design (WGSL `GenStatics`): R_0, the
            /// pair and between-pairs chords, the smallest neighbouring-rail gap and its rails,
            /// and the `GEN_*` flags.
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GenStatics {
                pub r0: Real,
                pub pair: Real,
                pub between: Real,
                pub gap: Real,
                pub gap_first: u32,
                pub gap_second: u32,
                pub flags: u32,
                pub pad0: u32,
            }

            /// A pose: position and row-major rotation matrix (WGSL `Pose`).
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GpuPose {
                pub p: [Real; 3],
                pub r: [Real; 9],
            }

            impl GpuPose {
                /// From a pose (the rotation is built in f64 on the host).
                pub fn new(pose: &Pose) -> GpuPose {
                    let r = pose.rotation();
                    GpuPose {
                        p: [0, 1, 2].map(|k| pose.position[k] as Real),
                        r: std::array::from_fn(|k| r[(k / 3, k % 3)] as Real),
                    }
                }

                /// A region pose relative to the region centre (0, 0, z_centre).
                pub fn relative(pose: &Pose, centre_z: f64) -> GpuPose {
                    let mut p = GpuPose::new(pose);
                    p.p[2] = (pose.position[2] - centre_z) as Real;
                    p
                }
            }

            /// One design at one orientation for the workspace kernel (WGSL `WsDesign`), built
            /// in f64 on the host: chain i at [3i, 3i + 3).
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GpuWorkspaceDesign {
                /// d_i = OC + R B'_i - A_i,0 at grid index (0, 0, 0).
                pub offset: [Real; 18],
                /// Rail directions a_i.
                pub a: [Real; 18],
                /// R B'_i.
                pub rb: [Real; 18],
                /// R^T, row-major.
                pub rt: [Real; 9],
                /// The variances S_k of the 48 error sources (um^2, column order of E).
                pub variances: [Real; hsm_model::math::ERROR_SOURCES],
                pub l: [Real; 6],
                /// Cell size per axis (mm).
                pub step: [Real; 3],
                pub lambda_max: Real,
                /// The platform length L of the singularity verdict.
                pub platform_length: Real,
                /// The accuracy limit (um; 0 without one).
                pub max_error_um: Real,
                pub pad0: Real,
            }

            /// One design of the column volume (WGSL `RoomDesign`), built in f64 on the host:
            /// chain i at [3i, 3i + 3), R = I.
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GpuRoomDesign {
                pub a0: [Real; 18],
                pub a: [Real; 18],
                pub bp: [Real; 18],
                pub l: [Real; 6],
                /// The box's lower corner and the cell sizes (mm).
                pub lo: [Real; 3],
                pub h: [Real; 3],
                pub lambda_max: Real,
                /// The link rule's clearance (mm).
                pub clearance: Real,
            }

            /// Workspace census of one design (WGSL `Census`).
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GpuCensus {
                pub sum: Real,
                pub stroke_excess: Real,
                /// Smallest link-to-rail distance over the reachable poses (mm).
                pub link_rail: Real,
                /// Smallest link-to-link distance over the reachable poses (mm).
                pub link_link: Real,
                pub unreachable: u32,
                pub out_of_stroke: u32,
                pub singular: u32,
                /// Poses left to the host (not counted above).
                pub undecided: u32,
                /// Pose (index in the chunk; [`super::NO_POSE`] if none), link chain and rail
                /// chain of `link_rail`.
                pub link_rail_pose: u32,
                pub link_rail_first: u32,
                pub link_rail_second: u32,
                /// Pose, first and second link chain of `link_link`.
                pub link_link_pose: u32,
                pub link_link_first: u32,
                pub link_link_second: u32,
            }
        }
    };
}

real_structs!(
    /// Host mirrors of the f32 shader structs.
    f32_layout,
    f32
);
real_structs!(
    /// Host mirrors of the f64 shader structs.
    f64_layout,
    f64
);
