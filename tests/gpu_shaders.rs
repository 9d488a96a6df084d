//! The WGSL shaders without a GPU: every kernel validates with naga at both precisions, and
//! the host mirrors of the shader structs (src/gpu/layout.rs) have the WGSL member offsets and
//! sizes.

use hsm_gpu::engine::Precision;
use hsm_gpu::gpu::layout::{self, f32_layout, f64_layout, Kernel};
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
        host!(f32_layout::GpuDesign; a0, a, bp, l, lambda_max, centre_z, pad0, pad1),
    );
    check(
        Kernel::Eaf,
        F64,
        "Design",
        host!(f64_layout::GpuDesign; a0, a, bp, l, lambda_max, centre_z, pad0, pad1),
    );
    check(Kernel::Eaf, F32, "Pose", host!(f32_layout::GpuPose; p, r));
    check(Kernel::Eaf, F64, "Pose", host!(f64_layout::GpuPose; p, r));
    check(
        Kernel::Geaf,
        F32,
        "Census",
        host!(f32_layout::GpuCensus; sum, stroke_excess, unreachable, out_of_stroke, singular, pad0),
    );
    check(
        Kernel::Geaf,
        F64,
        "Census",
        host!(f64_layout::GpuCensus; sum, stroke_excess, unreachable, out_of_stroke, singular, pad0),
    );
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
            host!(layout::GeafParams; n_designs, n_poses, pad0, pad1),
        );
    }
    check(
        Kernel::MonteCarlo,
        F32,
        "McParams",
        host!(layout::McParams; first_lo, first_hi, trials_lo, trials_hi, n_poses, n_blocks, seed_lo, seed_hi,
              actuator, link, platform_joint, base_joint, rail_alignment, pad0, pad1, pad2),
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
