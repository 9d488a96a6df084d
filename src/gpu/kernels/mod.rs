//! One host driver per kernel: each cuts its work into chunks under the context's limits,
//! uploads, dispatches and reads back through [`super::context::GpuContext`], and turns the
//! device's output into the engine's types.
//!
//! * [`eaf`]: EAF over a designs x poses grid or (design, pose) pairs.
//! * [`geaf`]: the region census per design, folded into [`crate::accuracy::GeafResult`].
//! * [`montecarlo`]: the Monte Carlo draw, propagation and fixed-order merge.
//! * [`philox`]: the Philox test kernel (bit-identity with [`crate::philox`]).

pub(super) mod eaf;
pub(super) mod geaf;
pub(super) mod montecarlo;
pub(super) mod philox;

use super::layout::{f32_layout, f64_layout};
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
    /// (sum, stroke excess, unreachable, out of stroke, singular).
    fn census(c: &Self::Census) -> (f64, f64, usize, usize, usize);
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
            fn census(c: &Self::Census) -> (f64, f64, usize, usize, usize) {
                (
                    c.sum as f64,
                    c.stroke_excess as f64,
                    c.unreachable as usize,
                    c.out_of_stroke as usize,
                    c.singular as usize,
                )
            }
            fn real(x: Self::Real) -> f64 {
                x as f64
            }
        }
    };
}
variant!(V32, f32_layout);
variant!(V64, f64_layout);
