//! hsm-engines: the engines that evaluate the HexaSlide model in bulk behind one trait
//! ([`engine::Engine`]): the f64 reference ([`engine::ReferenceEngine`]), the fast CPU path
//! ([`fast`], rayon and SIMD) and the wgpu shaders ([`gpu`]), and the [`backend`] selection
//! between them with its run-time fallback.
//!
//! Features: `gpu` (default) builds the wgpu engine; `internals` makes the kernels' building
//! blocks (`fast::kernel`, `fast::lanes`, `fast::links`, `gpu::layout`) and the GPU engine's
//! test hooks public, for this project's own tests and benches: they are not a stable API.

// `!(x >= 0.0)` is used on purpose where NaN must take the failing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Without `internals` the kernels' counters and test hooks are built but not reachable.
#![cfg_attr(not(feature = "internals"), allow(dead_code))]

pub mod backend;
pub mod engine;
pub mod fast;
#[cfg(feature = "gpu")]
pub mod gpu;
