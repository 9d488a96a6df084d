//! The WGSL shaders without a GPU: every kernel validates with naga at both precisions; the
//! host mirrors of the shader structs (crates/engines/src/gpu/layout.rs) have the WGSL member offsets and
//! sizes; the constants of the generated header are the Rust values they come from (the error
//! columns of `error_model`, the Monte Carlo layouts, status codes), and the shader files write
//! none of them as literals; the explicit bind-group layouts are the shaders' bindings.

use hsm_engines::engine::Precision;
use hsm_engines::gpu::layout::{self, f32_layout, f64_layout, BindingKind, Kernel};
use hsm_model::accuracy::PoseStatus;
use hsm_model::error_model::columns;
use hsm_model::math::{CHAINS, ERROR_SOURCES, POSE_COMPONENTS};
use hsm_model::montecarlo::DRAWS_PER_TRIAL;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::mem::{offset_of, size_of};

fn parse(k: Kernel, p: Precision) -> naga::Module {
    let src = k.source(p);
    naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("{k:?} {p:?}: {}", e.emit_to_string(&src)))
}

#[test]
fn every_shader_validates_at_both_precisions() {
    for k in Kernel::ALL {
        for p in [Precision::F32, Precision::F64] {
            let m = parse(k, p);
            let caps = if p == Precision::F64 {
                Capabilities::FLOAT64
            } else {
                Capabilities::empty()
            };
            Validator::new(ValidationFlags::all(), caps)
                .validate(&m)
                .unwrap_or_else(|e| panic!("{k:?} {p:?}: {}", e.emit_to_string(&k.source(p))));
            for entry in k.entry_points() {
                assert!(
                    m.entry_points.iter().any(|e| e.name == *entry),
                    "{k:?}: no entry point {entry}"
                );
            }
        }
    }
}

#[test]
fn f32_shaders_need_no_f64() {
    for k in Kernel::ALL {
        let m = parse(k, Precision::F32);
        Validator::new(ValidationFlags::all(), Capabilities::empty())
            .validate(&m)
            .unwrap();
    }
}

/// (member, offset, size) of a WGSL struct.
fn wgsl_struct(m: &naga::Module, name: &str) -> (Vec<(String, u32, u32)>, u32) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(m.to_ctx()).unwrap();
    for (_, ty) in m.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let v = members
                    .iter()
                    .map(|mb| {
                        (
                            mb.name.clone().unwrap_or_default(),
                            mb.offset,
                            layouter[mb.ty].size,
                        )
                    })
                    .collect();
                return (v, *span);
            }
        }
    }
    panic!("no struct {name}");
}

macro_rules! host {
    ($t:ty; $($f:ident),*) => {{
        let z: $t = bytemuck::Zeroable::zeroed();
        let v: Vec<(String, u32, u32)> = vec![$(
            (stringify!($f).to_string(), offset_of!($t, $f) as u32, std::mem::size_of_val(&z.$f) as u32)
        ),*];
        (v, size_of::<$t>() as u32)
    }};
}

fn check(k: Kernel, p: Precision, name: &str, host: (Vec<(String, u32, u32)>, u32)) {
    let (members, span) = wgsl_struct(&parse(k, p), name);
    assert_eq!(
        members, host.0,
        "{name} ({p:?}): WGSL members vs host fields"
    );
    assert_eq!(span, host.1, "{name} ({p:?}): WGSL size vs host size");
}

#[test]
fn host_structs_match_the_wgsl_layouts() {
    use Precision::{F32, F64};
    check(
        Kernel::Eaf,
        F32,
        "Design",
        host!(f32_layout::GpuDesign; a0, a, bp, l, lambda_max, centre_z, platform_length, region),
    );
    check(
        Kernel::Eaf,
        F64,
        "Design",
        host!(f64_layout::GpuDesign; a0, a, bp, l, lambda_max, centre_z, platform_length, region),
    );
    check(Kernel::Eaf, F32, "Pose", host!(f32_layout::GpuPose; p, r));
    check(Kernel::Eaf, F64, "Pose", host!(f64_layout::GpuPose; p, r));
    // The census record is written by one kernel and read by the other.
    for k in [Kernel::Geaf, Kernel::Reduce] {
        check(
            k,
            F32,
            "Census",
            host!(f32_layout::GpuCensus; sum, stroke_excess, link_rail, link_link, unreachable,
                  out_of_stroke, singular, undecided, link_rail_pose, link_rail_first,
                  link_rail_second, link_link_pose, link_link_first, link_link_second),
        );
        check(
            k,
            F64,
            "Census",
            host!(f64_layout::GpuCensus; sum, stroke_excess, link_rail, link_link, unreachable,
                  out_of_stroke, singular, undecided, link_rail_pose, link_rail_first,
                  link_rail_second, link_link_pose, link_link_first, link_link_second),
        );
    }
    for p in [F32, F64] {
        check(
            Kernel::Eaf,
            p,
            "EafParams",
            host!(layout::EafParams; count, n_poses, pad0, pad1),
        );
        check(
            Kernel::Geaf,
            p,
            "GeafParams",
            host!(layout::GeafParams; n_designs, n_poses, undecided_capacity, single_poses),
        );
    }
    check(
        Kernel::MonteCarlo,
        F32,
        "McParams",
        host!(layout::McParams; first_lo, first_hi, trials_lo, trials_hi, n_poses, n_blocks, seed_lo, seed_hi,
              actuator, link, platform_joint, base_joint, rail_alignment, last_chunk, pad1, pad2),
    );
    check(
        Kernel::Exact,
        F32,
        "ExactParams",
        host!(layout::ExactParams; first_lo, first_hi, trials_lo, trials_hi, n_poses, n_blocks, seed_lo, seed_hi,
              actuator, link, platform_joint, base_joint, rail_alignment, last_chunk, pad1, pad2),
    );
    check(
        Kernel::Exact,
        F32,
        "ExactPose",
        host!(layout::ExactPose; n, b, a, c, half_inv_l, r, platform_length, g_inv),
    );
    for p in [F32, F64] {
        check(
            Kernel::DesignGen,
            p,
            "GenParams",
            host!(layout::GenParams; n, list, n_axes, first, offset, count, start, axis),
        );
    }
    check(
        Kernel::DesignGen,
        F32,
        "Design",
        host!(f32_layout::GpuDesign; a0, a, bp, l, lambda_max, centre_z, platform_length, region),
    );
    check(
        Kernel::DesignGen,
        F32,
        "GenLevel",
        host!(f32_layout::GenLevel; value, c, s, extra, bound_fail, pad0, phi_c, phi_s),
    );
    check(
        Kernel::DesignGen,
        F64,
        "GenLevel",
        host!(f64_layout::GenLevel; value, c, s, extra, bound_fail, pad0, phi_c, phi_s),
    );
    for k in [Kernel::DesignGen, Kernel::Reduce] {
        check(
            k,
            F32,
            "GenConsts",
            host!(f32_layout::GenConsts; r_a, lambda_max, joint_spacing, actuator_width,
                  height_fraction, link_limit, theta_c, theta_s),
        );
        check(
            k,
            F64,
            "GenConsts",
            host!(f64_layout::GenConsts; r_a, lambda_max, joint_spacing, actuator_width,
                  height_fraction, link_limit, theta_c, theta_s),
        );
    }
    check(
        Kernel::DesignGen,
        F32,
        "GenStatics",
        host!(f32_layout::GenStatics; r0, pair, between, gap, gap_first, gap_second, flags, pad0),
    );
    check(
        Kernel::DesignGen,
        F64,
        "GenStatics",
        host!(f64_layout::GenStatics; r0, pair, between, gap, gap_first, gap_second, flags, pad0),
    );
    for p in [F32, F64] {
        check(
            Kernel::Reduce,
            p,
            "ReduceParams",
            host!(layout::ReduceParams; n_poses, top, n_stats, pad0),
        );
        check(
            Kernel::Reduce,
            p,
            "GenParams",
            host!(layout::GenParams; n, list, n_axes, first, offset, count, start, axis),
        );
    }
    for p in [F32, F64] {
        check(
            Kernel::Workspace,
            p,
            "WsParams",
            host!(layout::WsParams; first, count, nx, ny, accuracy, pad0, pad1, pad2),
        );
    }
    check(
        Kernel::Workspace,
        F32,
        "WsDesign",
        host!(f32_layout::GpuWorkspaceDesign; offset, a, rb, rt, variances, l, step, lambda_max,
              platform_length, max_error_um, pad0),
    );
    check(
        Kernel::Workspace,
        F64,
        "WsDesign",
        host!(f64_layout::GpuWorkspaceDesign; offset, a, rb, rt, variances, l, step, lambda_max,
              platform_length, max_error_um, pad0),
    );
    for p in [F32, F64] {
        check(
            Kernel::Room,
            p,
            "RoomParams",
            host!(layout::RoomParams; first, count, n, rows),
        );
    }
    check(
        Kernel::Room,
        F32,
        "RoomDesign",
        host!(f32_layout::GpuRoomDesign; a0, a, bp, l, lo, h, lambda_max, clearance),
    );
    check(
        Kernel::Room,
        F64,
        "RoomDesign",
        host!(f64_layout::GpuRoomDesign; a0, a, bp, l, lo, h, lambda_max, clearance),
    );
    check(
        Kernel::Philox,
        F32,
        "PhiloxParams",
        host!(layout::PhiloxParams; seed_lo, seed_hi, trial_lo, trial_hi, count, pad0, pad1, pad2),
    );
}

#[test]
fn the_header_carries_the_layout_constants() {
    let h = layout::header(Precision::F64);
    assert!(h.contains("alias real = f64;"));
    assert!(h.contains(&format!("const MC_BLOCK: u32 = {}u;", layout::MC_BLOCK)));
    assert!(h.contains(&format!("const GEAF_WG: u32 = {}u;", layout::GEAF_WG)));
    assert!(layout::header(Precision::F32).contains("alias real = f32;"));
}

/// The value of the module constant `name` (a literal in the generated header).
fn constant(m: &naga::Module, name: &str) -> naga::Literal {
    let c = m
        .constants
        .iter()
        .map(|(_, c)| c)
        .find(|c| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no constant {name}"));
    match &m.global_expressions[c.init] {
        naga::Expression::Literal(l) => *l,
        e => panic!("{name}: not a literal ({e:?})"),
    }
}

#[test]
fn header_constants_are_the_rust_values() {
    // The table the header is written from, against the Rust facts it names.
    let table: std::collections::HashMap<&str, u32> =
        layout::header_u32_constants().into_iter().collect();
    let want: [(&str, usize); 20] = [
        ("CHAINS", CHAINS),
        ("POSE_COMPONENTS", POSE_COMPONENTS),
        ("ERROR_SOURCES", ERROR_SOURCES),
        ("E_ENTRIES", POSE_COMPONENTS * ERROR_SOURCES),
        ("EPS_VEC4", ERROR_SOURCES / 4),
        ("COL_ACTUATOR", columns::ACTUATOR),
        ("COL_LINK", columns::LINK),
        ("COL_PLATFORM_JOINT", columns::PLATFORM_JOINT),
        ("COL_BASE_JOINT", columns::BASE_JOINT),
        ("MC_SUM", 0),
        ("MC_SUM_SQ", POSE_COMPONENTS),
        ("MC_MAX_ABS", 2 * POSE_COMPONENTS),
        ("MC_PARTIAL_STRIDE", 3 * POSE_COMPONENTS),
        ("MC_ACC_STRIDE", 12 * POSE_COMPONENTS),
        ("DRAWS_PER_TRIAL", DRAWS_PER_TRIAL),
        ("DRAW_BLOCKS", DRAWS_PER_TRIAL.div_ceil(4)),
        ("STATUS_OK", PoseStatus::Ok.code() as usize),
        (
            "STATUS_OUT_OF_STROKE",
            PoseStatus::OutOfStroke.code() as usize,
        ),
        (
            "STATUS_UNREACHABLE",
            PoseStatus::Unreachable.code() as usize,
        ),
        ("STATUS_SINGULAR", PoseStatus::Singular.code() as usize),
    ];
    for (name, v) in want {
        assert_eq!(table.get(name).copied(), Some(v as u32), "{name}");
    }
    // The paper's layout, stated once here as the check of the Rust side.
    assert_eq!(
        (
            ERROR_SOURCES,
            table["E_ENTRIES"],
            columns::LINK,
            columns::PLATFORM_JOINT,
            columns::BASE_JOINT
        ),
        (48, 288, 6, 12, 30)
    );
    assert_eq!(
        (layout::MC_SUM, layout::MC_SUM_SQ, layout::MC_MAX_ABS),
        (0, 6, 12)
    );
    // The exact partial: seven 6-vectors, samples, failures, then the iteration histogram.
    assert_eq!(
        (
            table["EX_SUM_CROSS"],
            table["EX_SAMPLES"],
            table["EX_HIST"],
            table["EXACT_PARTIAL_STRIDE"]
        ),
        (30, 42, 44, 44 + layout::EXACT_ITERATIONS + 1)
    );
    let f32s: std::collections::HashMap<&str, f64> =
        layout::header_f32_constants().into_iter().collect();
    assert_eq!(
        f32s["EXACT_TOL_MM"],
        hsm_model::exact::machine::STEP_TOLERANCE_MM
    );
    assert_eq!(f32s["EXACT_UM_TO_MM"], 1e-3);
    assert_eq!(f32s["EXACT_TO_E_UNITS"], 1e3);
    // Every generated constant reaches every kernel with its value, at both precisions.
    for k in Kernel::ALL {
        for p in [Precision::F32, Precision::F64] {
            let m = parse(k, p);
            for (name, v) in layout::header_u32_constants() {
                assert_eq!(
                    constant(&m, name),
                    naga::Literal::U32(v),
                    "{k:?} {p:?} {name}"
                );
            }
            for (name, v) in layout::header_f32_constants() {
                assert_eq!(
                    constant(&m, name),
                    naga::Literal::F32(v as f32),
                    "{k:?} {p:?} {name}"
                );
            }
            let real_p = if k.has_f64() { p } else { Precision::F32 };
            for (name, v) in layout::header_real_constants(real_p) {
                let want = match real_p {
                    Precision::F32 => naga::Literal::F32(v as f32),
                    Precision::F64 => naga::Literal::F64(v),
                };
                assert_eq!(constant(&m, name), want, "{k:?} {p:?} {name}");
            }
        }
    }
}

/// The workspace kernel's constants reach its shader with their values at both precisions and
/// every status code fits its status bits (the other relations are compile-time checks in
/// layout.rs).
#[test]
fn workspace_constants_reach_the_shader() {
    for p in [Precision::F32, Precision::F64] {
        let m = parse(Kernel::Workspace, p);
        for (name, v) in layout::workspace_u32_constants() {
            assert_eq!(constant(&m, name), naga::Literal::U32(v), "{p:?} {name}");
        }
        for (name, v) in layout::workspace_real_constants(p) {
            let want = match p {
                Precision::F32 => naga::Literal::F32(v as f32),
                Precision::F64 => naga::Literal::F64(v),
            };
            assert_eq!(constant(&m, name), want, "{p:?} {name}");
        }
        let w = layout::WorkspaceMargins::of(p);
        assert!(w.ik_tol > 0.0 && w.accuracy_band == 1e-3 && w.det_change == 0.5);
    }
    for s in [
        PoseStatus::Ok,
        PoseStatus::OutOfStroke,
        PoseStatus::Unreachable,
        PoseStatus::Singular,
    ] {
        assert_eq!(s.code() & !layout::WS_STATUS_MASK, 0, "{s:?}");
        assert_ne!(s.code(), layout::WS_OPEN);
    }
}

/// The verdict thresholds of the header are the fast engine's bounds (f64) and stricter (f32),
/// derived from error_model's constants; the undecided code is no pose status.
#[test]
fn device_verdict_thresholds_come_from_error_model() {
    use hsm_model::error_model::{bound_flags, BOUND_MARGIN, KAPPA_SINGULAR, SINGULAR_COS};
    let f64v = layout::DeviceVerdict::of(Precision::F64);
    let f32v = layout::DeviceVerdict::of(Precision::F32);
    // bound_flags(frob2, 1/det) compares q = frob2^3 / det: at q_regular regular, just above
    // not; above q_singular singular, at it not (frob2 = 1, det = 1/q).
    let q = |q: f64| bound_flags(1.0, q);
    assert_eq!(q(f64v.q_regular), (true, false));
    assert_eq!(q(f64v.q_regular * (1.0 + 1e-12)), (false, false));
    assert_eq!(q(f64v.q_singular * (1.0 + 1e-12)), (false, true));
    assert_eq!(q(f64v.q_singular * (1.0 - 1e-12)), (false, false));
    assert_eq!(f64v.cos_singular, SINGULAR_COS);
    assert_eq!(f64v.cos_regular, SINGULAR_COS);
    assert!(f64v.decides_singular && !f32v.decides_singular);
    // f32: a factor 2 (not BOUND_MARGIN) on the regular bound, |c| >= 1e-5.
    assert!((f32v.q_regular * 2.0 / (f64v.q_regular * BOUND_MARGIN) - 1.0).abs() < 1e-15);
    assert_eq!(f64v.q_regular * BOUND_MARGIN / KAPPA_SINGULAR, 108.0);
    assert_eq!(f32v.cos_regular, 1e-5);
    // q_singular = 216 (1.01e6)^6 ~ 2.2929e38 is finite in f32 too.
    assert!((f64v.q_singular / 2.2929e38 - 1.0).abs() < 1e-4);
    assert!((f64v.q_singular as f32).is_finite());
    assert!(PoseStatus::from_code(layout::STATUS_UNDECIDED).is_none());
    for p in [Precision::F32, Precision::F64] {
        let h = layout::header(p);
        assert!(
            !h.contains("SINGULAR_RATIO"),
            "{p:?}: the Hadamard test is gone"
        );
        let decides = layout::DeviceVerdict::of(p).decides_singular;
        assert!(h.contains(&format!("const DECIDES_SINGULAR: bool = {decides};")));
    }
    for f in ["model.wgsl", "eaf.wgsl", "geaf.wgsl", "collision.wgsl"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("shaders")
            .join(f);
        let text = std::fs::read_to_string(path).unwrap();
        assert!(!text.contains("SINGULAR_RATIO"), "{f}");
    }
}

/// The shader files (not the generated header) write no layout constant as a literal.
#[test]
fn shader_files_write_no_layout_literal() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    // 48 columns, 288 entries of E, the base-joint column 30, the 18-float partial and the
    // 36-float accumulator (`36u` also offsets the unrolled row of E, so only as a stride).
    let banned = ["48u", "288u", "30u", "18u", "66u"];
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "wgsl") {
            continue;
        }
        files += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        for (line_no, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for token in code.split(|c: char| !c.is_ascii_alphanumeric()) {
                assert!(
                    !banned.contains(&token),
                    "{}:{}: literal {token} (use the header constant): {line}",
                    path.display(),
                    line_no + 1
                );
            }
        }
    }
    assert!(files >= 6, "shader files found: {files}");
}

#[test]
fn bind_group_layouts_are_the_shader_bindings() {
    for k in Kernel::ALL {
        for p in [Precision::F32, Precision::F64] {
            let m = parse(k, p);
            let mut layouter = naga::proc::Layouter::default();
            layouter.update(m.to_ctx()).unwrap();
            let mut shader: Vec<(u32, String, BindingKind)> = m
                .global_variables
                .iter()
                .filter_map(|(_, v)| {
                    let b = v.binding.as_ref()?;
                    assert_eq!(b.group, 0, "{k:?}: group");
                    let kind = match v.space {
                        naga::AddressSpace::Uniform => {
                            BindingKind::Uniform(layouter[v.ty].size as u64)
                        }
                        naga::AddressSpace::Storage { access } => {
                            if access.contains(naga::StorageAccess::STORE) {
                                BindingKind::ReadWrite
                            } else {
                                BindingKind::ReadOnly
                            }
                        }
                        s => panic!("{k:?}: binding {} in {s:?}", b.binding),
                    };
                    Some((b.binding, v.name.clone().unwrap_or_default(), kind))
                })
                .collect();
            shader.sort_by_key(|b| b.0);
            let host: Vec<(u32, String, BindingKind)> = k
                .bindings()
                .iter()
                .map(|b| (b.binding, b.name.to_string(), b.kind))
                .collect();
            assert_eq!(
                shader, host,
                "{k:?} {p:?}: shader bindings vs layout::Kernel::bindings"
            );
            for (i, b) in k.bindings().iter().enumerate() {
                assert_eq!(b.binding as usize, i, "{k:?}: bindings in order from 0");
            }
        }
    }
}

/// Every struct that lives in a buffer has a host mirror checked by
/// `host_structs_match_the_wgsl_layouts`.
#[test]
fn every_buffer_struct_has_a_checked_host_mirror() {
    let mirrored = [
        "Design",
        "Pose",
        "Census",
        "EafParams",
        "GeafParams",
        "McParams",
        "PhiloxParams",
        "ExactParams",
        "ExactPose",
        "GenParams",
        "GenConsts",
        "GenLevel",
        "GenStatics",
        "WsParams",
        "WsDesign",
        "ReduceParams",
        "RoomParams",
        "RoomDesign",
    ];
    for k in Kernel::ALL {
        let m = parse(k, Precision::F32);
        for (_, v) in m.global_variables.iter() {
            if v.binding.is_none() {
                continue;
            }
            let mut ty = &m.types[v.ty];
            if let naga::TypeInner::Array { base, .. } = ty.inner {
                ty = &m.types[base];
            }
            if let naga::TypeInner::Struct { .. } = ty.inner {
                let name = ty.name.as_deref().unwrap_or("");
                assert!(
                    mirrored.contains(&name),
                    "{k:?}: buffer struct {name} has no checked host mirror"
                );
            }
        }
    }
}
