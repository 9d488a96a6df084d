//! One host driver per kernel: each cuts its work into chunks under the context's limits,
//! uploads, dispatches and reads back through [`super::context::GpuContext`], and turns the
//! device's output into the engine's types.
//!
//! * [`eaf`]: EAF over a designs x poses grid or (design, pose) pairs.
//! * [`geaf`]: the region census per design, folded into [`crate::accuracy::GeafResult`].
//! * [`montecarlo`]: the Monte Carlo draw, propagation and fixed-order merge.
//! * [`philox`]: the Philox test kernel (bit-identity with [`crate::philox`]).
//! * [`exact`]: the exact-kinematics Monte Carlo (draw, f32 Newton, block partials).
//! * [`workspace`]: the constant-orientation workspace's status and accuracy census, points
//!   generated on the device.

pub(super) mod eaf;
pub(super) mod exact;
pub(super) mod geaf;
pub(super) mod montecarlo;
pub(super) mod philox;
pub(super) mod workspace;

use super::layout::{f32_layout, f64_layout, NO_POSE};
use crate::geometry::Geometry;
use crate::kinematics::Pose;
use bytemuck::Pod;

/// Per-precision host types of the EAF and GEAF kernels (the structs of [`super::layout`]).
pub(super) trait Variant {
    type Design: Pod + Send + Sync;
    type Pose: Pod + Send + Sync;
    type Census: Pod;
    type Real: Pod;
    fn design(g: &Geometry, centre_z: f64) -> Self::Design;
    fn pose(p: &Pose) -> Self::Pose;
    /// The census in f64 host terms.
    fn census(c: &Self::Census) -> geaf::DeviceCensus;
    fn real(x: Self::Real) -> f64;
}

/// The f32 kernels.
pub(super) struct V32;
/// The f64 kernels.
pub(super) struct V64;

macro_rules! variant {
    ($v:ty, $m:ident) => {
        impl Variant for $v {
            type Design = $m::GpuDesign;
            type Pose = $m::GpuPose;
            type Census = $m::GpuCensus;
            type Real = $m::Real;
            fn design(g: &Geometry, centre_z: f64) -> Self::Design {
                $m::GpuDesign::new(g, centre_z)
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
variant!(V32, f32_layout);
variant!(V64, f64_layout);
