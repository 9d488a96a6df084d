//! Backend selection and the run-time fallback of `--backend auto`.

use hsm_engines::backend::{select, Backend, Fallback, FallbackEvent, FallbackReport};
use hsm_engines::engine::{
    Assessment, EafValue, Engine, LevelSummary, LevelTable, PositionGrid, Precision,
    ReferenceEngine,
};
use hsm_model::accuracy::PoseStatus;
use hsm_model::design::{Design, Problem};
use hsm_model::error::EngineError;
use hsm_model::exact::ExactReport;
use hsm_model::kinematics::Pose;
use hsm_model::math::Vec3;
use hsm_model::montecarlo::McReport;
use hsm_model::position_error::PositionAccuracy;
use std::sync::{Arc, Mutex};

/// A fallback report that says nothing.
fn quiet() -> FallbackReport {
    Box::new(|_| {})
}

/// An engine whose device is lost on every call.
struct Lost;

impl Engine for Lost {
    fn name(&self) -> &'static str {
        "gpu"
    }
    fn device(&self) -> String {
        "lost".into()
    }
    fn precision(&self) -> Precision {
        Precision::F32
    }
    fn eaf_pairs(&self, _: &[Design], _: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        Err(EngineError::Device("device lost".into()))
    }
    fn eaf_grid(&self, _: &[Design], _: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        Err(EngineError::Device("device lost".into()))
    }
    fn assess(&self, _: &Problem, _: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        Err(EngineError::Device("device lost".into()))
    }
    fn montecarlo(
        &self,
        _: &Problem,
        _: u64,
        _: u64,
        _: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        Err(EngineError::Device("device lost".into()))
    }
}

#[test]
fn a_lost_device_falls_back_to_the_cpu_with_the_same_answer() {
    let p = Problem::new(Design::paper_initial());
    let events: Arc<Mutex<Vec<String>>> = Arc::default();
    let seen = events.clone();
    let f = Fallback::new(
        Box::new(Lost),
        Box::new(ReferenceEngine),
        Box::new(move |e: &FallbackEvent| seen.lock().unwrap().push(e.to_string())),
    );
    assert_eq!(f.name(), "gpu");
    let got = f.assess(&p, &[p.design]).unwrap();
    assert!(f.has_failed());
    assert_eq!(f.name(), "reference");
    assert_eq!(got, ReferenceEngine.assess(&p, &[p.design]).unwrap());
    // Reported once, with the message the command line prints after "warning: ".
    f.assess(&p, &[p.design]).unwrap();
    assert_eq!(
        *events.lock().unwrap(),
        [
            "the gpu engine failed (GPU device error: device lost); continuing on the reference \
          engine (CPU, 1 thread (f64, nalgebra SVD))"
        ]
    );
}

#[test]
fn bad_input_is_not_a_reason_to_fall_back() {
    let f = Fallback::new(
        Box::new(ReferenceEngine),
        Box::new(ReferenceEngine),
        quiet(),
    );
    let e = f.eaf_pairs(&[Design::paper_initial()], &[]).unwrap_err();
    assert!(matches!(e, EngineError::Input(_)));
    assert!(!f.has_failed());
}

#[test]
fn auto_never_fails_and_cpu_and_reference_are_always_there() {
    let s = select(Backend::Auto, Precision::F32, quiet()).unwrap();
    // Without a hardware GPU auto says why it took the CPU.
    if s.engine.name() == "cpu" {
        assert!(s.fallback.is_some());
    }
    assert_eq!(
        select(Backend::Cpu, Precision::F32, quiet())
            .unwrap()
            .engine
            .name(),
        "cpu"
    );
    assert_eq!(
        select(Backend::Reference, Precision::F64, quiet())
            .unwrap()
            .engine
            .name(),
        "reference"
    );
}

/// An engine with its own form of every method the trait gives a default, each failing with
/// its name (the required ones with "lost").
struct Own;

fn own(what: &str) -> EngineError {
    EngineError::Device(format!("own {what}"))
}

impl Engine for Own {
    fn name(&self) -> &'static str {
        "gpu"
    }
    fn device(&self) -> String {
        "own".into()
    }
    fn precision(&self) -> Precision {
        Precision::F64
    }
    fn eaf_pairs(&self, _: &[Design], _: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        Err(EngineError::Device("lost".into()))
    }
    fn eaf_grid(&self, _: &[Design], _: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        Err(EngineError::Device("lost".into()))
    }
    fn assess(&self, _: &Problem, _: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        Err(EngineError::Device("lost".into()))
    }
    fn assess_levels(
        &self,
        _: &Problem,
        _: &LevelTable,
        _: std::ops::Range<u64>,
    ) -> Result<Vec<Assessment>, EngineError> {
        Err(own("assess_levels"))
    }
    fn summarise_levels(
        &self,
        _: &Problem,
        _: &LevelTable,
        _: std::ops::Range<u64>,
        _: usize,
    ) -> Result<LevelSummary, EngineError> {
        Err(own("summarise_levels"))
    }
    fn montecarlo(
        &self,
        _: &Problem,
        _: u64,
        _: u64,
        _: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        Err(EngineError::Device("lost".into()))
    }
    fn position_statuses(
        &self,
        _: &Design,
        _: &Vec3,
        _: &PositionGrid,
    ) -> Result<Vec<PoseStatus>, EngineError> {
        Err(own("position_statuses"))
    }
    fn accurate_positions(
        &self,
        _: &Design,
        _: &Vec3,
        _: &PositionGrid,
        _: &PositionAccuracy,
        _: f64,
    ) -> Result<Vec<(PoseStatus, bool)>, EngineError> {
        Err(own("accurate_positions"))
    }
    fn montecarlo_exact(
        &self,
        _: &Problem,
        _: u64,
        _: u64,
        _: f64,
        _: &(dyn Fn(u64) + Sync),
    ) -> Result<ExactReport, EngineError> {
        Err(own("montecarlo_exact"))
    }
}

/// An `Arc` of an engine reaches the engine's own form of every method, not the trait's
/// defaults (which would run on the host, through `assess` or `eaf_grid`).
#[test]
fn a_shared_engine_forwards_every_method() {
    let p = Problem::new(Design::paper_initial());
    let e: Box<dyn Engine> = Box::new(Arc::new(Own));
    let table = LevelTable::list(p.design, &[p.design.free_vector()]);
    let grid = PositionGrid {
        lo: [0.0; 3],
        step: [1.0; 3],
        first: [0; 3],
        n: [1; 3],
    };
    let angles = Vec3::zeros();
    let accuracy = PositionAccuracy::new(&p.budget);
    let message = |r: EngineError| r.to_string();
    assert_eq!(
        (e.name(), e.device(), e.precision()),
        ("gpu", "own".to_string(), Precision::F64)
    );
    let got = [
        message(e.assess_levels(&p, &table, 0..1).unwrap_err()),
        message(e.summarise_levels(&p, &table, 0..1, 3).unwrap_err()),
        message(e.position_statuses(&p.design, &angles, &grid).unwrap_err()),
        message(
            e.accurate_positions(&p.design, &angles, &grid, &accuracy, 10.0)
                .unwrap_err(),
        ),
        message(e.montecarlo_exact(&p, 10, 1, 1.0, &|_| {}).unwrap_err()),
        message(e.montecarlo(&p, 10, 1, &|_| {}).unwrap_err()),
    ];
    assert_eq!(
        got.map(|m| m.trim_start_matches("GPU device error: ").to_string()),
        [
            "own assess_levels",
            "own summarise_levels",
            "own position_statuses",
            "own accurate_positions",
            "own montecarlo_exact",
            "lost",
        ]
    );
}
