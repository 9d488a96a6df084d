//! Every layout fact shared by the host and the WGSL shaders, in one place: workgroup sizes,
//! the 48-column error layout of E, the Monte Carlo partial and accumulator layouts, status codes
//! and singularity thresholds are substituted into the shader text by [`header`] (from
//! [`header_u32_constants`]), so no shader or host code writes them as literals; the bindings of
//! each kernel ([`Kernel::bindings`]) are the one source of the explicit bind-group layouts; the
//! structs are mirrored here as `#[repr(C)]` [`bytemuck::Pod`] types (one module per precision).
//! `tests/gpu_shaders.rs` reflects the shaders with naga and checks all three against this file.

use crate::accuracy::PoseStatus;
use crate::engine::Precision;
use crate::error_model::{columns, SINGULAR_COS, SINGULAR_RATIO};
use crate::math::{CHAINS, ERROR_SOURCES, POSE_COMPONENTS};
use crate::montecarlo::DRAWS_PER_TRIAL;
use bytemuck::{Pod, Zeroable};
use std::mem::size_of;

/// Invocations per workgroup of the EAF kernels (one sample each).
pub const EAF_WG: u32 = 64;
/// Invocations per workgroup of the GEAF census (one workgroup per design; a power of two).
pub const GEAF_WG: u32 = 64;
/// Trials per Monte Carlo block: the unit of the fixed-order reduction (each block partial is
/// summed in trial order, blocks are folded in block order).
pub const MC_BLOCK: u32 = 64;
/// Invocations per workgroup of the Monte Carlo draw (one trial each).
pub const MC_DRAW_WG: u32 = 64;
/// Rows of E (pose, component) per workgroup of the Monte Carlo propagation.
pub const MC_ROWS_WG: u32 = 256;
/// Invocations per workgroup of the Monte Carlo merge.
pub const MC_MERGE_WG: u32 = 64;
/// Invocations per workgroup of the Philox test kernel.
pub const PHILOX_WG: u32 = 64;
/// Offset of `sum[6]` (sum of dX per component) in a Monte Carlo (block, pose) partial.
pub const MC_SUM: u32 = 0;
/// Offset of `sum_sq[6]` (sum of dX^2) in a partial.
pub const MC_SUM_SQ: u32 = MC_SUM + POSE_COMPONENTS as u32;
/// Offset of `max_abs[6]` (largest |dX|) in a partial.
pub const MC_MAX_ABS: u32 = MC_SUM_SQ + POSE_COMPONENTS as u32;
/// Floats per (block, pose) partial: `sum[6]`, `sum_sq[6]`, `max_abs[6]`.
pub const MC_PARTIAL_STRIDE: u32 = MC_MAX_ABS + POSE_COMPONENTS as u32;
/// Floats per pose of the Monte Carlo accumulator: `value[18]` then `compensation[18]`.
pub const MC_ACC_STRIDE: u32 = 2 * MC_PARTIAL_STRIDE;
/// Entries of E per pose (6 x 48, row-major).
pub const E_ENTRIES: usize = POSE_COMPONENTS * ERROR_SOURCES;
/// `vec4<f32>` per error vector (the Monte Carlo propagation holds a row of E as this many
/// vec4 registers, unrolled in `mc_rows`).
pub const EPS_VEC4: usize = ERROR_SOURCES / 4;
/// Philox blocks (4 words) per trial.
pub const DRAW_BLOCKS: u32 = DRAWS_PER_TRIAL.div_ceil(4) as u32;
/// Most workgroups per dispatch dimension (WebGPU's guaranteed limit).
pub const MAX_WORKGROUPS_PER_DIM: u32 = 65535;
/// Bytes of one Monte Carlo block of f32 error vectors (the largest unit that cannot be split,
/// and the workgroup-memory tile of `mc_rows`).
pub const MC_EPS_BLOCK_BYTES: u64 =
    MC_BLOCK as u64 * ERROR_SOURCES as u64 * size_of::<f32>() as u64;

// Compile-time checks of the constants' relations.
const _: () = {
    assert!(GEAF_WG.is_power_of_two());
    assert!(MC_ACC_STRIDE == 2 * MC_PARTIAL_STRIDE);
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
};

/// The `u32` constants of the generated shader header, by WGSL name (the one list the header
/// is written from and the shader tests check).
pub fn header_u32_constants() -> [(&'static str, u32); 28] {
    [
        ("EAF_WG", EAF_WG),
        ("GEAF_WG", GEAF_WG),
        ("MC_BLOCK", MC_BLOCK),
        ("MC_DRAW_WG", MC_DRAW_WG),
        ("MC_ROWS_WG", MC_ROWS_WG),
        ("MC_MERGE_WG", MC_MERGE_WG),
        ("PHILOX_WG", PHILOX_WG),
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
        ("MAX_WORKGROUPS_PER_DIM", MAX_WORKGROUPS_PER_DIM),
        ("DRAWS_PER_TRIAL", DRAWS_PER_TRIAL as u32),
    ]
}

/// The `real` constants of the header (in the precision of the kernel).
pub fn header_real_constants() -> [(&'static str, f64); 2] {
    [
        ("SINGULAR_COS", SINGULAR_COS),
        ("SINGULAR_RATIO", SINGULAR_RATIO),
    ]
}

/// The generated first lines of every shader: the `real` alias and the constants above.
pub fn header(precision: Precision) -> String {
    use std::fmt::Write;
    let real = match precision {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    };
    let mut s = format!("// Generated by src/gpu/layout.rs.\nalias real = {real};\n");
    for (name, v) in header_u32_constants() {
        let _ = writeln!(s, "const {name}: u32 = {v}u;");
    }
    for (name, v) in header_real_constants() {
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
    /// `mc_draw`, `mc_rows` and `mc_merge` (always f32).
    MonteCarlo,
    /// `philox_blocks` (always f32).
    Philox,
}

impl Kernel {
    /// Every kernel.
    pub const ALL: [Kernel; 4] = [
        Kernel::Eaf,
        Kernel::Geaf,
        Kernel::MonteCarlo,
        Kernel::Philox,
    ];

    /// Whether the kernel has an f64 variant.
    pub fn has_f64(self) -> bool {
        matches!(self, Kernel::Eaf | Kernel::Geaf)
    }

    /// Entry points.
    pub fn entry_points(self) -> &'static [&'static str] {
        match self {
            Kernel::Eaf => &["eaf_grid", "eaf_pairs"],
            Kernel::Geaf => &["geaf_census"],
            Kernel::MonteCarlo => &["mc_draw", "mc_rows", "mc_merge"],
            Kernel::Philox => &["philox_blocks"],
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
        const GEAF: [Binding; 4] = [
            b(0, "gp", Uniform(size_of::<GeafParams>() as u64)),
            b(1, "designs", ReadOnly),
            b(2, "region", ReadOnly),
            b(3, "census", ReadWrite),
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
        match self {
            Kernel::Eaf => &EAF,
            Kernel::Geaf => &GEAF,
            Kernel::MonteCarlo => &MONTECARLO,
            Kernel::Philox => &PHILOX,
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
            Kernel::Geaf => &[MODEL_WGSL, GEAF_WGSL],
            Kernel::MonteCarlo => &[PHILOX_WGSL, MONTECARLO_WGSL],
            Kernel::Philox => &[PHILOX_WGSL, PHILOX_TEST_WGSL],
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

const MODEL_WGSL: &str = include_str!("../../shaders/model.wgsl");
const EAF_WGSL: &str = include_str!("../../shaders/eaf.wgsl");
const GEAF_WGSL: &str = include_str!("../../shaders/geaf.wgsl");
const PHILOX_WGSL: &str = include_str!("../../shaders/philox.wgsl");
const PHILOX_TEST_WGSL: &str = include_str!("../../shaders/philox_test.wgsl");
const MONTECARLO_WGSL: &str = include_str!("../../shaders/montecarlo.wgsl");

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
    pub pad0: u32,
    pub pad1: u32,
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
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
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

macro_rules! real_structs {
    ($(#[$m:meta])* $module:ident, $real:ty) => {
        $(#[$m])*
        pub mod $module {
            use crate::geometry::Geometry;
            use crate::kinematics::Pose;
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
                pub pad0: Real,
                pub pad1: Real,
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
                    d
                }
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

            /// Workspace census of one design (WGSL `Census`).
            #[repr(C)]
            #[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
            pub struct GpuCensus {
                pub sum: Real,
                pub stroke_excess: Real,
                pub unreachable: u32,
                pub out_of_stroke: u32,
                pub singular: u32,
                pub pad0: u32,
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
