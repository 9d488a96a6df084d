//! Monte Carlo error propagation against the exact covariance E S E^T, and reproducibility.

use hsm_engines::engine::Engine;
use hsm_engines::fast::FastEngine;
use hsm_model::design::{Design, ErrorBudget, Problem};
use hsm_model::error_model::columns;
use hsm_model::montecarlo::{draw_errors, run};

/// 3 sigma from 20000 trials within 3% of the analytic value, every component, both designs.
/// (The relative standard error of a standard deviation from n samples is ~1/sqrt(2n) = 0.5%,
/// so 3% is six standard errors.)
#[test]
fn three_sigma_agrees_with_covariance() {
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let r = run(&Problem::new(d), 20_000, 5, &|_| {}).unwrap();
        for j in 0..6 {
            let (mc, exact) = (r.three_sigma_mc[j], r.three_sigma_analytic[j]);
            let rel = (mc - exact).abs() / exact;
            assert!(
                rel < 0.03,
                "component {j}: Monte Carlo {mc} vs analytic {exact} ({rel:.4})"
            );
        }
    }
}

#[test]
fn same_seed_is_bit_identical_with_one_and_two_threads() {
    let p = Problem::new(Design::paper_initial());
    let one = FastEngine::with_threads(1)
        .unwrap()
        .montecarlo(&p, 3000, 42, &|_| {})
        .unwrap();
    let two = FastEngine::with_threads(2)
        .unwrap()
        .montecarlo(&p, 3000, 42, &|_| {})
        .unwrap();
    assert_eq!(one, two);
    let other = FastEngine::with_threads(2)
        .unwrap()
        .montecarlo(&p, 3000, 43, &|_| {})
        .unwrap();
    assert_ne!(one.three_sigma_mc, other.three_sigma_mc);
}

#[test]
fn draws_respect_the_budget() {
    let b = ErrorBudget::default();
    for t in 0..2000 {
        let e = draw_errors(&b, 9, t);
        let (act, link) = (columns::ACTUATOR, columns::LINK);
        assert!(e[act..act + 6].iter().all(|x| x.abs() <= b.actuator));
        assert!(e[link..link + 6].iter().all(|x| x.abs() <= b.link));
        for i in 0..6 {
            let c = columns::PLATFORM_JOINT + 3 * i;
            let cb = &e[c..c + 3];
            assert!(cb.iter().map(|x| x * x).sum::<f64>().sqrt() <= b.platform_joint);
            let c = columns::BASE_JOINT + 3 * i;
            let a = &e[c..c + 3];
            assert!(a.iter().map(|x| x * x).sum::<f64>().sqrt() <= b.base_joint + b.rail_alignment);
        }
    }
    assert_eq!(draw_errors(&b, 9, 5), draw_errors(&b, 9, 5));
}

#[test]
fn bad_trial_count_is_an_error() {
    let e = run(&Problem::new(Design::paper_initial()), 1, 0, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("trials"), "{e}");
}
