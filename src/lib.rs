//! hsm-gpu: accuracy analysis and optimal architecture design of HexaSlide (6-PUS) parallel
//! manipulators, after Ryu & Cha, "Optimal Architecture Design of Parallel Manipulators for
//! Best Accuracy". The model as this project implements it is `docs/model.md`.
//!
//! This crate is the facade: the names a user of the library needs, from the crates that hold
//! them, each a layer of the project —
//!
//! | crate | its job |
//! |---|---|
//! | [`model`] (`hsm-model`) | the model in f64: designs, kinematics, the error matrix, EAF and GEAF, constraints, Monte Carlo, tolerance, room, CMA-ES |
//! | [`engines`] (`hsm-engines`) | the engines behind one trait ([`Engine`]): the f64 reference, the fast CPU path, the wgpu shaders; the [`Backend`] choice |
//! | [`jobs`] (`hsm-jobs`) | what a designer runs on an engine: [`optimise()`], sweeps, [`workspace()`], [`pareto()`], bench |
//! | [`plot`] (`hsm-plot`) | the figures, as PNG files |
//!
//! and the `hsm-gpu` binary on top of them. A design's GEAF on the fast CPU engine:
//!
//! ```
//! use hsm_gpu::{engine, Backend, Problem};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let problem = Problem::load("data/paper_optimum.toml".as_ref())?;
//! let engine = engine(Backend::Cpu)?;
//! let a = &engine.assess(&problem, &[problem.design])?[0];
//! assert!(a.feasible());
//! let geaf = a.geaf_value().unwrap();
//! assert!((geaf / 3.9190e-8 - 1.0).abs() < 1e-4, "GEAF {geaf:e}");
//! # Ok(())
//! # }
//! ```
//!
//! The EAF at poses, one design per pose ([`Engine::eaf_pairs`]) or every design at every
//! pose ([`Engine::eaf_grid`]):
//!
//! ```
//! use hsm_gpu::model::region::Region;
//! use hsm_gpu::{engine, paper_designs, Backend, Geometry, Pose, PoseStatus, Problem};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let (_, design) = paper_designs()[1];
//! let problem = Problem::new(design);
//! // The central region: 9 points times 27 orientations around its centre.
//! let region = Region::new(&Geometry::from_design(&design), &problem.region).unwrap();
//! assert_eq!(region.poses.len(), 243);
//! let c = region.centre;
//! let poses = [Pose::new(c.x, c.y, c.z, 0.0, 0.0, 0.0), region.poses[0]];
//! let out = engine(Backend::Reference)?.eaf_grid(&[design], &poses)?;
//! assert!(out.iter().all(|v| v.status == PoseStatus::Ok && v.eaf.is_finite()));
//! # Ok(())
//! # }
//! ```

// `!(x >= 0.0)` is used on purpose where NaN must take the failing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub use hsm_jobs as jobs;
/// The reports of the commands (`--json`), shared with the Python package.
pub use hsm_jobs::report;
pub use hsm_model as model;
pub use hsm_plot as plot;

/// The engines (crate `hsm-engines`): the [`Engine`] trait and its types, the three engines and
/// the [`Backend`] choice. The kernels' building blocks stay inside that crate.
pub mod engines {
    pub use hsm_engines::backend;
    pub use hsm_engines::engine;
    pub use hsm_engines::fast::FastEngine;
    pub use hsm_engines::gpu::{list_adapters, AdapterDescription, GpuEngine, GpuOptions};
}

// The model.
pub use hsm_model::accuracy::{EafMethod, GeafResult, PoseStatus};
pub use hsm_model::design::{Design, ErrorBudget, Problem, Var};
pub use hsm_model::error::{AnalysisError, DesignError, EngineError, TableError};
pub use hsm_model::geometry::Geometry;
pub use hsm_model::kinematics::Pose;
pub use hsm_model::montecarlo::McReport;
pub use hsm_model::tolerance::allocation::{allocate_problem, Allocation};
pub use hsm_model::tolerance::{Mode as ToleranceMode, Target as ToleranceTarget};

// The engines.
pub use hsm_engines::backend::{select, Backend, Selection};
pub use hsm_engines::engine::{Assessment, EafValue, Engine, Precision, ReferenceEngine};
pub use hsm_engines::fast::FastEngine;
pub use hsm_engines::gpu::{GpuEngine, GpuOptions};

// The jobs.
pub use hsm_jobs::optimise::{optimise, OptimiseOptions, OptimiseResult};
pub use hsm_jobs::pareto::{pareto, ParetoOptions, ParetoResult};
pub use hsm_jobs::workspace::{compute as workspace, WorkspaceResult, WorkspaceSpec};

/// The engine for `backend` in double precision, as the command line's `--backend` chooses it
/// (`auto`: a hardware GPU if there is one, else the fast CPU path; a GPU that fails later
/// hands its work to the CPU). The switch is not reported; use [`select`] to hear of it.
///
/// ```
/// let e = hsm_gpu::engine(hsm_gpu::Backend::Cpu).unwrap();
/// assert_eq!(e.name(), "cpu");
/// ```
pub fn engine(backend: Backend) -> Result<Box<dyn Engine>, EngineError> {
    Ok(select(backend, Precision::F64, Box::new(|_| {}))?.engine)
}

/// The paper's two designs, by name: the initial design and the optimum (Table 1).
///
/// ```
/// let [(a, _), (b, _)] = hsm_gpu::paper_designs();
/// assert_eq!((a, b), ("initial", "optimum"));
/// ```
pub fn paper_designs() -> [(&'static str, Design); 2] {
    hsm_model::paper::designs()
}
