//! Backend selection and the run-time fallback of `--backend auto`.

use hsm_gpu::backend::{select, Backend, Fallback, FallbackEvent, FallbackReport};
use hsm_gpu::design::{Design, Problem};
use hsm_gpu::engine::{Assessment, EafValue, Engine, Precision, ReferenceEngine};
use hsm_gpu::error::EngineError;
use hsm_gpu::kinematics::Pose;
use hsm_gpu::montecarlo::McReport;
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
