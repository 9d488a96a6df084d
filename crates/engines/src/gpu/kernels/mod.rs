//! One host driver per kernel: each cuts its work into chunks under the context's limits,
//! uploads, dispatches and reads back through [`super::context::GpuContext`], and turns the
//! device's output into the engine's types.
//!
//! * [`eaf`]: EAF over a designs x poses grid or (design, pose) pairs.
//! * [`geaf`]: the region census per design, folded into [`hsm_model::accuracy::GeafResult`].
//! * [`montecarlo`]: the Monte Carlo draw, propagation and fixed-order merge.
//! * [`philox`]: the Philox test kernel (bit-identity with [`hsm_model::philox`]).
//! * [`exact`]: the exact-kinematics Monte Carlo (draw, f32 Newton, block partials).
//! * [`generate`]: the designs of a level table built on the device, and their census.
//! * [`reduce`]: a full sweep's chunk generated, measured and reduced on the device.
//! * [`workspace`]: the constant-orientation workspace's status and accuracy census, points
//!   generated on the device.

pub(super) mod eaf;
pub(super) mod exact;
pub(super) mod geaf;
pub(super) mod generate;
pub(super) mod montecarlo;
pub(super) mod philox;
pub(super) mod reduce;
pub(super) mod room;
pub(super) mod workspace;

use super::layout::{f32_layout, f64_layout, NO_POSE};
use crate::engine::Precision;
use bytemuck::Pod;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;

/// Per-precision host types of the EAF and GEAF kernels (the structs of [`super::layout`]).
pub(super) trait Variant {
    /// The kernels' precision.
    const PRECISION: Precision;
    type Design: Pod + Send + Sync;
    type Pose: Pod + Send + Sync;
    type Census: Pod;
    type Real: Pod;
    type Level: Pod;
    type Consts: Pod;
    type Statics: Pod;
    fn design(g: &Geometry, centre_z: f64) -> Self::Design;
    /// A device design in f64 host terms.
    fn design_back(d: &Self::Design) -> generate::DeviceDesign;
    fn level(l: &generate::LevelValues) -> Self::Level;
    fn consts(c: &generate::ConstValues) -> Self::Consts;
    fn statics(s: &Self::Statics) -> generate::DeviceStatics;
    fn pose(p: &Pose) -> Self::Pose;
    /// The census in f64 host terms.
    fn census(c: &Self::Census) -> geaf::DeviceCensus;
    fn real(x: Self::Real) -> f64;
}

/// The f32 kernels.
pub(super) struct V32;
/// The f64 kernels.
pub(super) struct V64;

/// The least f32 at or above `x`: an f32 d is below `x` exactly when it is below this.
fn up_f32(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) < x {
        y.next_up()
    } else {
        y
    }
}

fn up_f64(x: f64) -> f64 {
    x
}

macro_rules! variant {
    ($v:ty, $m:ident, $up:ident, $p:expr) => {
        impl Variant for $v {
            const PRECISION: Precision = $p;
            type Design = $m::GpuDesign;
            type Pose = $m::GpuPose;
            type Census = $m::GpuCensus;
            type Real = $m::Real;
            type Level = $m::GenLevel;
            type Consts = $m::GenConsts;
            type Statics = $m::GenStatics;
            fn design(g: &Geometry, centre_z: f64) -> Self::Design {
                $m::GpuDesign::new(g, centre_z)
            }
            fn design_back(d: &Self::Design) -> generate::DeviceDesign {
                let v = |x: &[$m::Real], i: usize| {
                    hsm_model::math::Vec3::new(
                        x[3 * i] as f64,
                        x[3 * i + 1] as f64,
                        x[3 * i + 2] as f64,
                    )
                };
                generate::DeviceDesign {
                    geometry: Geometry {
                        a0: std::array::from_fn(|i| v(&d.a0, i)),
                        a: std::array::from_fn(|i| v(&d.a, i)),
                        bp: std::array::from_fn(|i| v(&d.bp, i)),
                        l: d.l.map(|x| x as f64),
                        lambda_max: d.lambda_max as f64,
                    },
                    centre_z: d.centre_z as f64,
                    platform_length: d.platform_length as f64,
                    region: d.region != 0.0,
                }
            }
            fn level(l: &generate::LevelValues) -> Self::Level {
                $m::GenLevel {
                    value: l.value as $m::Real,
                    c: l.c as $m::Real,
                    s: l.s as $m::Real,
                    extra: l.extra as $m::Real,
                    bound_fail: if l.bound_fail { 1.0 } else { 0.0 },
                    pad0: 0.0,
                    phi_c: l.phi_c.map(|x| x as $m::Real),
                    phi_s: l.phi_s.map(|x| x as $m::Real),
                }
            }
            fn consts(c: &generate::ConstValues) -> Self::Consts {
                $m::GenConsts {
                    r_a: c.r_a as $m::Real,
                    lambda_max: c.lambda_max as $m::Real,
                    joint_spacing: c.joint_spacing as $m::Real,
                    actuator_width: c.actuator_width as $m::Real,
                    height_fraction: c.height_fraction as $m::Real,
                    link_limit: $up(c.link_limit),
                    theta_c: c.theta_c.map(|x| x as $m::Real),
                    theta_s: c.theta_s.map(|x| x as $m::Real),
                }
            }
            fn statics(s: &Self::Statics) -> generate::DeviceStatics {
                generate::DeviceStatics {
                    r0: s.r0 as f64,
                    pair: s.pair as f64,
                    between: s.between as f64,
                    gap: s.gap as f64,
                    gap_rails: [s.gap_first as usize, s.gap_second as usize],
                    flags: s.flags,
                }
            }
            fn pose(p: &Pose) -> Self::Pose {
                $m::GpuPose::new(p)
            }
            fn census(c: &Self::Census) -> geaf::DeviceCensus {
                let at = |pose: u32, first: u32, second: u32| {
                    (pose != NO_POSE).then_some((pose as usize, first as usize, second as usize))
                };
                geaf::DeviceCensus {
                    sum: c.sum as f64,
                    stroke_excess: c.stroke_excess as f64,
                    unreachable: c.unreachable as usize,
                    out_of_stroke: c.out_of_stroke as usize,
                    singular: c.singular as usize,
                    undecided: c.undecided as usize,
                    link_rail: c.link_rail as f64,
                    link_rail_at: at(c.link_rail_pose, c.link_rail_first, c.link_rail_second),
                    link_link: c.link_link as f64,
                    link_link_at: at(c.link_link_pose, c.link_link_first, c.link_link_second),
                }
            }
            fn real(x: Self::Real) -> f64 {
                x as f64
            }
        }
    };
}
variant!(V32, f32_layout, up_f32, Precision::F32);
variant!(V64, f64_layout, up_f64, Precision::F64);
