//! The design optimiser on the paper's problem: always feasible, at or below the paper's optimum.

use hsm_engines::engine::assess_reference;
use hsm_engines::fast::FastEngine;
use hsm_jobs::optimise::{active, optimise, OptimiseOptions};
use hsm_model::accuracy::EafMethod;
use hsm_model::design::{Design, Problem, Var};

/// GEAF of the paper's optimum design in this model (vectors.json).
const PAPER_OPTIMUM_GEAF: f64 = 3.9190246323828585e-08;

#[test]
fn paper_problem_reaches_the_paper_optimum_for_five_seeds() {
    let start = Problem::new(Design::paper_initial());
    let engine = FastEngine::new();
    for seed in 1..=5 {
        let r = optimise(
            &start,
            &engine,
            &engine,
            &OptimiseOptions {
                seed,
                ..Default::default()
            },
            |_| {},
        )
        .unwrap();
        let check = assess_reference(&r.best, EafMethod::Svd);
        assert!(check.feasible(), "seed {seed}: {:?}", check.violations);
        assert!(r.feasible);
        assert!((check.geaf.geaf - r.geaf).abs() <= 1e-12 * r.geaf);
        assert!(
            r.geaf <= PAPER_OPTIMUM_GEAF,
            "seed {seed}: GEAF {:e} above the paper's optimum {PAPER_OPTIMUM_GEAF:e}",
            r.geaf
        );
        // The optimum of this model lies on bounds (h, beta, r_b, alpha) and on the stroke
        // limit; they must be reported as active.
        let act = active(&r.margins);
        assert!(
            act.iter().any(|a| a.starts_with("bound")),
            "seed {seed}: {act:?}"
        );
        for v in Var::ALL {
            let [lo, hi] = start.bounds.of(v);
            let x = r.best.design.get(v);
            assert!(
                (lo..=hi).contains(&x),
                "seed {seed}: {} = {x} outside [{lo}, {hi}]",
                v.name()
            );
        }
        // The log is monotone in best GEAF and ends at the result.
        let mut last = f64::INFINITY;
        for row in &r.log {
            assert!(row.best_geaf <= last);
            last = row.best_geaf;
        }
        assert!((last - r.geaf).abs() <= 1e-9 * r.geaf);
    }
}

#[test]
fn tighter_limits_are_respected_and_reported_active() {
    let mut start = Problem::new(Design::paper_initial());
    // Joint spacing of 250 mm: binding for this problem's unconstrained optimum.
    start.limits.joint_spacing = 250.0;
    start.bounds.r_b = [100.0, 400.0];
    let r = optimise(
        &start,
        &FastEngine::new(),
        &FastEngine::new(),
        &OptimiseOptions {
            seed: 3,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let check = assess_reference(&r.best, EafMethod::Svd);
    assert!(check.feasible(), "{:?}", check.violations);
    assert!(r.best.design.r_b <= 400.0 + 1e-9);
    let act = active(&r.margins);
    assert!(!act.is_empty(), "{:?}", r.margins);
}

#[test]
fn an_infeasible_start_still_returns_a_feasible_design() {
    let mut d = Design::paper_initial();
    d.l = 700.0; // links too short: the region is out of stroke
    let start = Problem::new(d);
    assert!(!assess_reference(&start, EafMethod::Svd).feasible());
    let r = optimise(
        &start,
        &FastEngine::new(),
        &FastEngine::new(),
        &OptimiseOptions {
            seed: 2,
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    assert!(assess_reference(&r.best, EafMethod::Svd).feasible());
}
