//! hsm-jobs: the jobs a designer runs on an engine — [`optimise`] (CMA-ES over a problem's
//! bounds), [`sweep`] (maps and full-factorial sweeps, sharded and resumable), [`workspace`]
//! (the reachable, collision-free and accurate room), [`pareto`] (the accuracy-room front),
//! [`bench`](mod@bench) (throughput figures), and [`report`]: each command's `--json` object,
//! built once for the command line and the Python package.

// `!(x >= 0.0)` is used on purpose where NaN must take the failing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod optimise;
pub mod pareto;
pub mod report;
pub mod sweep;
pub mod workspace;
