//! Tolerance analysis and allocation (MODEL.md): contributions against the exact covariance,
//! the allocation's certificate and a brute-force check, the worst-case bound's vertex, Monte
//! Carlo confirmation on the CPU and GPU engines, and clear errors for bad input.

mod common;

use assert_cmd::Command;
use hsm_gpu::design::{Design, ErrorBudget, Problem};
use hsm_gpu::engine::Engine;
use hsm_gpu::error_groups::ErrorGroup;
use hsm_gpu::fast::FastEngine;
use hsm_gpu::math::Real;
use hsm_gpu::montecarlo::{self, analytic_three_sigma, draw_errors, region_error_matrices};
use hsm_gpu::tolerance::allocation::AllocationSpec;
use hsm_gpu::tolerance::check::{self, relative_standard_error};
use hsm_gpu::tolerance::sensitivity::budget_from;
use hsm_gpu::tolerance::{
    allocate, allocate_problem, allocation_cost, contributions, Mode, Sensitivities, Target,
    ToleranceError,
};

fn paper_target() -> Target {
    Target::new([20.0, 20.0, 20.0, 0.002, 0.002, 0.002]).unwrap()
}

fn optimum() -> Problem {
    Problem::new(Design::paper_optimum())
}

fn per_group(a: &hsm_gpu::tolerance::Allocation) -> [Real; 5] {
    std::array::from_fn(|g| a.tolerances[g])
}

#[test]
fn shares_sum_to_one_and_match_the_exact_covariance() {
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let p = Problem::new(d);
        let es = region_error_matrices(&p).unwrap();
        let sens = Sensitivities::from_error_matrices(&es, false);
        let t = sens.tolerances_of(&p.budget);
        // 3 sigma from the weights equals the one from E S E^T at every pose.
        for (i, e) in es.iter().enumerate() {
            let exact = analytic_three_sigma(e, &p.budget);
            for k in 0..6 {
                let v = sens.measure(Mode::Rss, i, k, &t);
                assert!((v - exact[k]).abs() <= 1e-12 * exact[k], "pose {i} k {k}");
            }
        }
        let c = contributions(&sens, &p.budget);
        for k in 0..6 {
            let total: Real = c.at_worst[k].iter().sum();
            assert!((total - 1.0).abs() < 1e-12);
            let mean: Real = c.mean[k].iter().sum();
            assert!((mean - 1.0).abs() < 1e-12);
            // Each share is E S_g E^T / E S E^T with S_g the budget of group g alone.
            let e = &es[c.worst_pose[k]];
            let all = analytic_three_sigma(e, &p.budget)[k].powi(2);
            for g in ErrorGroup::ALL {
                let mut only = [0.0; 5];
                only[g.index()] = t[g.index()];
                let part = analytic_three_sigma(e, &budget_from(&only))[k].powi(2);
                assert!((c.at_worst[k][g.index()] - part / all).abs() < 1e-12);
            }
            assert!((c.three_sigma[k] - all.sqrt()).abs() < 1e-12 * all.sqrt());
        }
        // Per chain: 30 shares summing to the group's.
        let sc = Sensitivities::from_error_matrices(&es, true);
        let cc = contributions(&sc, &p.budget);
        for k in 0..6 {
            let groups = hsm_gpu::tolerance::Contributions::per_group(&cc.at_worst[k], &cc.sources);
            for g in 0..5 {
                assert!((groups[g] - c.at_worst[k][g]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn allocation_is_certified_and_meets_the_target() {
    for mode in [Mode::Rss, Mode::Worst] {
        for per_chain in [false, true] {
            let t0 = std::time::Instant::now();
            let (_, a) = allocate_problem(&optimum(), paper_target(), mode, per_chain).unwrap();
            eprintln!(
                "{mode:?} per_chain {per_chain}: cost {:.6} uniform {:.6} gap {:.2e} residual {:.2e} \
                 {} constraints, {} iterations, {:.1} ms, t = {:?}",
                a.cost,
                a.uniform_cost,
                a.duality_gap,
                a.dual_residual,
                a.constraints,
                a.iterations,
                t0.elapsed().as_secs_f64() * 1e3,
                a.tolerances
            );
            assert!(a.duality_gap < 1e-8 * a.cost, "gap {}", a.duality_gap);
            assert!(a.dual_residual < 1e-8, "residual {}", a.dual_residual);
            for k in 0..6 {
                assert!(a.achieved[k] <= paper_target().0[k] * (1.0 + 1e-12));
            }
            assert!(!a.active.is_empty());
            assert!(a.cost < a.uniform_cost);
            assert!(a.cost_reduction > 0.0 && a.cost_reduction < 1.0);
        }
    }
}
