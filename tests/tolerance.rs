//! Tolerance analysis and allocation (docs/model.md): contributions against the exact covariance,
//! the allocation's certificate and a brute-force check, the worst-case bound's vertex, Monte
//! Carlo confirmation on the CPU and GPU engines, and clear errors for bad input.
#![allow(clippy::needless_range_loop)]

mod common;

use assert_cmd::Command;
use hsm_engines::engine::Engine;
use hsm_engines::fast::FastEngine;
use hsm_model::design::{Design, Problem};
use hsm_model::error_groups::ErrorGroup;
use hsm_model::math::Mat6x48;
use hsm_model::math::Real;
use hsm_model::montecarlo::ANGLE_TO_DEG;
use hsm_model::montecarlo::{self, analytic_three_sigma, draw_errors, region_error_matrices};
use hsm_model::tolerance::allocation::AllocationSpec;
use hsm_model::tolerance::check::{self, relative_standard_error};
use hsm_model::tolerance::sensitivity::budget_from;
use hsm_model::tolerance::{
    allocate, allocate_problem, allocation_cost, contributions, Mode, Sensitivities, Target,
    ToleranceError,
};
use std::path::{Path, PathBuf};

fn paper_target() -> Target {
    Target::new([20.0, 20.0, 20.0, 0.002, 0.002, 0.002]).unwrap()
}

fn optimum() -> Problem {
    Problem::new(Design::paper_optimum())
}

fn per_group(a: &hsm_model::tolerance::Allocation) -> [Real; 5] {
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
            let groups =
                hsm_model::tolerance::Contributions::per_group(&cc.at_worst[k], &cc.sources);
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

#[test]
fn pruning_dominated_constraints_changes_nothing() {
    let p = optimum();
    let es = region_error_matrices(&p).unwrap();
    for per_chain in [false, true] {
        let sens = Sensitivities::from_error_matrices(&es, per_chain);
        for mode in [Mode::Rss, Mode::Worst] {
            let spec = AllocationSpec::of_problem(&p, &sens, paper_target(), mode);
            let pruned = allocate(&sens, &spec).unwrap();
            let full = allocate(
                &sens,
                &AllocationSpec {
                    prune: false,
                    ..spec.clone()
                },
            )
            .unwrap();
            assert!(full.constraints == 243 * 6 && pruned.constraints < full.constraints);
            assert!(
                (pruned.cost - full.cost).abs() < 1e-8 * full.cost,
                "{mode:?} {per_chain}: {} vs {}",
                pruned.cost,
                full.cost
            );
            assert!(full.duality_gap < 1e-8 * full.cost);
            assert_eq!(pruned.active.len(), full.active.len());
        }
    }
}

/// A 2-source problem: {actuator, link} share one tolerance, the three joint groups another.
fn two_sources(sens: &Sensitivities) -> Sensitivities {
    let n = sens.n();
    let rows = sens.poses * 6;
    let mut variance = Vec::with_capacity(rows * 2);
    let mut worst = Vec::with_capacity(rows * 2);
    for r in 0..rows {
        let v = &sens.variance[r * n..(r + 1) * n];
        let a = &sens.worst[r * n..(r + 1) * n];
        variance.extend([v[0] + v[1], v[2] + v[3] + v[4]]);
        worst.extend([a[0] + a[1], a[2] + a[3] + a[4]]);
    }
    Sensitivities {
        sources: vec![sens.sources[0], sens.sources[2]],
        poses: sens.poses,
        variance,
        worst,
    }
}

/// The largest feasible t1 for a given t0 over every (pose, component).
fn t1_max(s: &Sensitivities, mode: Mode, target: &Target, t0: Real) -> Real {
    let mut best = Real::INFINITY;
    for p in 0..s.poses {
        for k in 0..6 {
            let w = s.row(mode, p, k);
            let tk = target.0[k];
            let t1 = match mode {
                Mode::Rss => ((tk * tk / 9.0 - w[0] * t0 * t0).max(0.0) / w[1]).sqrt(),
                Mode::Worst => ((tk - w[0] * t0).max(0.0)) / w[1],
            };
            best = best.min(t1);
        }
    }
    best
}

#[test]
fn allocation_agrees_with_brute_force_on_two_groups() {
    let p = Problem::new(Design::paper_initial());
    let es = region_error_matrices(&p).unwrap();
    let s = two_sources(&Sensitivities::from_error_matrices(&es, false));
    let target = Target::new([30.0, 30.0, 15.0, 0.01, 0.01, 0.008]).unwrap();
    let cost = [1.0, 2.5];
    for mode in [Mode::Rss, Mode::Worst] {
        let spec = AllocationSpec {
            mode,
            target,
            cost: cost.to_vec(),
            limits: vec![[0.0, Real::INFINITY]; 2],
            reference: vec![5.0, 10.0],
            prune: true,
        };
        let a = allocate(&s, &spec).unwrap();
        // Brute force over t0 in (0, t0max): a grid, then golden-section refinement.
        let t0max = (0..s.poses)
            .flat_map(|p| (0..6).map(move |k| (p, k)))
            .map(|(p, k)| {
                let w = s.row(mode, p, k)[0];
                match mode {
                    Mode::Rss => target.0[k] / 3.0 / w.sqrt(),
                    Mode::Worst => target.0[k] / w,
                }
            })
            .fold(Real::INFINITY, Real::min);
        let f = |t0: Real| cost[0] / t0 + cost[1] / t1_max(&s, mode, &target, t0);
        let grid = 4000;
        let (mut best_i, mut best) = (1, Real::INFINITY);
        for i in 1..grid {
            let v = f(t0max * i as Real / grid as Real);
            if v < best {
                (best_i, best) = (i, v);
            }
        }
        let (mut lo, mut hi) = (
            t0max * (best_i - 1) as Real / grid as Real,
            t0max * (best_i + 1) as Real / grid as Real,
        );
        let g = (5.0_f64.sqrt() - 1.0) / 2.0;
        for _ in 0..200 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(x1) < f(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let t0 = 0.5 * (lo + hi);
        let brute = f(t0);
        eprintln!(
            "{mode:?}: conic {} at {:?}, brute force {brute} at t0 {t0}",
            a.cost, a.tolerances
        );
        assert!(
            (a.cost - brute).abs() < 1e-7 * brute,
            "{} vs {brute}",
            a.cost
        );
        assert!(a.cost <= brute * (1.0 + 1e-9));
        assert!((a.tolerances[0] - t0).abs() < 1e-4 * t0);
        assert!(a.duality_gap < 1e-8 * a.cost);
    }
}

/// dX_k (report units) of an error vector at one pose.
fn dx(e: &Mat6x48, k: usize, eps: &[Real; 48]) -> Real {
    let v: Real = (0..48).map(|j| e[(k, j)] * eps[j]).sum();
    if k < 3 {
        v
    } else {
        v * ANGLE_TO_DEG
    }
}

#[test]
fn worst_case_bound_is_attained_by_a_vertex_of_the_error_box() {
    let p = optimum();
    let es = region_error_matrices(&p).unwrap();
    let (sens, a) = allocate_problem(&p, paper_target(), Mode::Worst, false).unwrap();
    let t = per_group(&a);
    for act in &a.active {
        let (e, k) = (&es[act.pose], act.component);
        let mut eps = [0.0; 48];
        for i in 0..6 {
            eps[i] = t[0] * e[(k, i)].signum();
            eps[6 + i] = t[1] * e[(k, 6 + i)].signum();
            for (start, size) in [(12, t[2]), (30, t[3] + t[4])] {
                let cols = start + 3 * i..start + 3 * i + 3;
                let norm: Real = cols.clone().map(|j| e[(k, j)].powi(2)).sum::<Real>().sqrt();
                for j in cols {
                    eps[j] = size * e[(k, j)] / norm;
                }
            }
        }
        let bound = sens.measure(Mode::Worst, act.pose, k, &t);
        let reached = dx(e, k, &eps);
        assert!(
            (reached - bound).abs() < 1e-12 * bound,
            "{reached} vs {bound}"
        );
        assert!((bound - paper_target().0[k]).abs() < 1e-6 * bound);
        // No draw of the error box exceeds it.
        let budget = budget_from(&t);
        for trial in 0..2000 {
            let d = draw_errors(&budget, 3, trial);
            assert!(dx(e, k, &d).abs() <= bound);
        }
    }
}

#[test]
fn per_chain_monte_carlo_reproduces_the_library_monte_carlo() {
    let p = optimum();
    let es = region_error_matrices(&p).unwrap();
    let sens = Sensitivities::from_error_matrices(&es, true);
    let t = sens.tolerances_of(&p.budget);
    let mine = check::monte_carlo(&es, &sens.sources, &t, 9, 1000);
    let sums = montecarlo::simulate(&es, &p.budget, 9, 1000, &|_| {});
    let theirs = montecarlo::max_over_poses(sums.three_sigma());
    for k in 0..6 {
        assert!((mine.three_sigma[k] - theirs[k]).abs() <= 1e-12 * theirs[k]);
    }
}

#[test]
fn monte_carlo_confirms_the_target() {
    let p = optimum();
    let target = paper_target();
    let trials = 20_000;
    let tol = 5.0 * relative_standard_error(trials);
    let check_rss = |what: &str, a: &hsm_model::tolerance::Allocation, mc: [Real; 6]| {
        for k in 0..6 {
            eprintln!("{what} k {k}: Monte Carlo {} target {}", mc[k], target.0[k]);
            assert!(mc[k] <= target.0[k] * (1.0 + tol), "{what} {k}: {}", mc[k]);
            if a.active.iter().any(|c| c.component == k) {
                assert!(mc[k] >= target.0[k] * (1.0 - tol), "{what} {k}: {}", mc[k]);
            }
        }
    };
    // Per group, on the fast CPU engine and (where there is an adapter) the GPU.
    let (_, a) = allocate_problem(&p, target, Mode::Rss, false).unwrap();
    let q = Problem {
        budget: budget_from(&per_group(&a)),
        ..p
    };
    let cpu = FastEngine::with_threads(2)
        .unwrap()
        .montecarlo(&q, trials, 21, &|_| {})
        .unwrap();
    check_rss("cpu", &a, cpu.three_sigma_mc);
    if let Some(gpu) = common::gpu_f32() {
        let r = gpu.montecarlo(&q, trials, 21, &|_| {}).unwrap();
        check_rss("gpu", &a, r.three_sigma_mc);
    }
    // Per chain, with the per-chain Monte Carlo.
    let (_, ac) = allocate_problem(&p, target, Mode::Rss, true).unwrap();
    let es = region_error_matrices(&p).unwrap();
    let r = check::monte_carlo(&es, &ac.sources, &ac.tolerances, 21, trials);
    check_rss("per chain", &ac, r.three_sigma);
    // Worst case: no sample exceeds the target.
    for per_chain in [false, true] {
        let (_, aw) = allocate_problem(&p, target, Mode::Worst, per_chain).unwrap();
        let r = check::monte_carlo(&es, &aw.sources, &aw.tolerances, 22, 5000);
        for k in 0..6 {
            assert!(r.max_abs[k] <= target.0[k]);
        }
    }
}

#[test]
fn limits_are_respected_and_cost_more() {
    let mut p = optimum();
    let (_, free) = allocate_problem(&p, paper_target(), Mode::Rss, false).unwrap();
    p.tolerance_limits.set(ErrorGroup::Link, Some([0.0, 3.0]));
    p.tolerance_limits
        .set(ErrorGroup::Actuator, Some([7.0, 50.0]));
    let (_, a) = allocate_problem(&p, paper_target(), Mode::Rss, false).unwrap();
    assert!(a.tolerances[1] <= 3.0 && (a.tolerances[1] - 3.0).abs() < 1e-6);
    assert!(a.tolerances[0] >= 7.0 && (a.tolerances[0] - 7.0).abs() < 1e-6);
    assert!(a.cost > free.cost);
    assert!(a.duality_gap < 1e-8 * a.cost);
    assert!(!a.uniform_within_limits);
}

#[test]
fn allocation_cost_is_the_allocation_and_is_fast() {
    let p = optimum();
    let t0 = std::time::Instant::now();
    let c = allocation_cost(&p, &paper_target(), Mode::Rss).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!("allocation_cost: {:.2} ms (test profile)", dt * 1e3);
    let (_, a) = allocate_problem(&p, paper_target(), Mode::Rss, false).unwrap();
    assert_eq!(c, a.cost);
}

#[test]
fn bad_targets_and_limits_are_clear_errors() {
    for (k, v) in [(0, 0.0), (3, -1.0), (5, Real::NAN)] {
        let mut t = [20.0, 20.0, 20.0, 0.002, 0.002, 0.002];
        t[k] = v;
        let e = Target::new(t).unwrap_err();
        assert!(matches!(e, ToleranceError::BadTarget { .. }));
        assert!(
            e.to_string().contains(hsm_model::tolerance::COMPONENTS[k]),
            "{e}"
        );
    }
    // Below what the lower limits allow: names the component.
    let mut p = optimum();
    p.tolerance_limits
        .set(ErrorGroup::PlatformJoint, Some([8.0, 20.0]));
    let t = Target::new([20.0, 20.0, 20.0, 0.002, 0.002, 0.0005]).unwrap();
    let e = allocate_problem(&p, t, Mode::Rss, false).unwrap_err();
    assert!(
        matches!(
            e,
            ToleranceError::Infeasible {
                component: "theta_z",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("theta_z"), "{e}");
    // Limits and costs in files.
    let base = std::fs::read_to_string(data("paper_optimum.toml")).unwrap();
    for (table, field) in [
        (
            "[tolerance_limits]\nlink = [5.0, 2.0]\n",
            "tolerance_limits.link",
        ),
        (
            "[tolerance_limits]\nactuator = [-1.0, 2.0]\n",
            "tolerance_limits.actuator",
        ),
        ("[cost]\nrail_alignment = 0.0\n", "cost.rail_alignment"),
    ] {
        let e = Problem::from_toml_str(&format!("{base}\n{table}"), "f.toml").unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
    let e =
        Problem::from_toml_str(&format!("{base}\n[cost]\nlinks = 1.0\n"), "f.toml").unwrap_err();
    assert!(e.to_string().contains("links"), "{e}");
}

#[test]
fn design_file_tables_round_trip() {
    let base = std::fs::read_to_string(data("paper_optimum.toml")).unwrap();
    let text =
        format!("{base}\n[cost]\nactuator = 4.0\n\n[tolerance_limits]\nlink = [1.0, 30.0]\n");
    let p = Problem::from_toml_str(&text, "f.toml").unwrap();
    assert_eq!(p.cost.actuator, 4.0);
    assert_eq!(p.cost.link, 1.0);
    assert_eq!(p.tolerance_limits.link, Some([1.0, 30.0]));
    assert_eq!(p.tolerance_limits.actuator, None);
    let again = Problem::from_toml_str(&p.to_toml(), "g.toml").unwrap();
    assert_eq!(again.cost, p.cost);
    assert_eq!(again.tolerance_limits, p.tolerance_limits);
    // Without the tables nothing is written.
    assert!(!optimum().to_toml().contains("cost"));
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn hsm() -> Command {
    let mut c = Command::cargo_bin("hsm-gpu").unwrap();
    c.env_remove("HSM_GPU_REQUIRE");
    c
}

#[test]
fn cli_reports_contributions_allocation_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let design = data("paper_optimum.toml");
    let out = hsm()
        .args(["tolerance", "--design"])
        .arg(&design)
        .args([
            "--target",
            "20,20,20,0.002,0.002,0.002",
            "--trials",
            "4000",
            "--backend",
            "cpu",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in 0..6 {
        let total: Real = ErrorGroup::ALL
            .iter()
            .map(|g| v["contributions"][g.name()][k].as_f64().unwrap())
            .sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
    for key in [
        "cost",
        "uniform_scale",
        "uniform_cost",
        "cost_reduction",
        "duality_gap",
    ] {
        assert!(v[key].as_f64().is_some(), "{key}");
    }
    assert!(v["allocation"]["link"].as_f64().unwrap() > 0.0);
    assert_eq!(v["three_sigma_allocated"].as_array().unwrap().len(), 6);
    assert_eq!(v["monte_carlo"]["meets_target"], true);
    let (_, a) = allocate_problem(&optimum(), paper_target(), Mode::Rss, false).unwrap();
    assert!((v["cost"].as_f64().unwrap() - a.cost).abs() < 1e-12 * a.cost);
    for f in ["contributions.png", "tradeoff.png", "allocated.toml"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    // The allocated design file is a design file whose budget is the allocation.
    let q = Problem::load(&dir.path().join("allocated.toml")).unwrap();
    assert!((q.budget.link - a.tolerances[1]).abs() < 1e-9);

    // Per chain: 6 tolerances per group.
    let out = hsm()
        .args(["tolerance", "--design"])
        .arg(&design)
        .args([
            "--target",
            "20,20,20,0.002,0.002,0.002",
            "--per-chain",
            "--trials",
            "0",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["allocation"]["base_joint"].as_array().unwrap().len(), 6);
    assert_eq!(
        v["contributions_per_chain"]["link"]
            .as_array()
            .unwrap()
            .len(),
        6
    );
}

#[test]
fn cli_bad_targets_and_limits_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let design = data("paper_optimum.toml");
    let base = std::fs::read_to_string(&design).unwrap();
    let limited = dir.path().join("limited.toml");
    std::fs::write(
        &limited,
        format!("{base}\n[tolerance_limits]\nactuator = [6.0, 9.0]\n"),
    )
    .unwrap();
    let broken = dir.path().join("broken.toml");
    std::fs::write(
        &broken,
        format!("{base}\n[tolerance_limits]\nlink = [3.0, 1.0]\n"),
    )
    .unwrap();
    let cases: Vec<(PathBuf, &str, &str)> = vec![
        (design.clone(), "1,2,3", "6 comma-separated"),
        (design.clone(), "20,20,20,0.002,0.002,0", "theta_z"),
        (design.clone(), "20,20,abc,0.002,0.002,0.002", "z = `abc`"),
        (
            limited,
            "20,20,2,0.002,0.002,0.002",
            "target 2 um for z cannot be met",
        ),
        (
            broken,
            "20,20,20,0.002,0.002,0.002",
            "tolerance_limits.link",
        ),
    ];
    for (file, target, needle) in cases {
        let out = hsm()
            .args(["tolerance", "--design"])
            .arg(&file)
            .args(["--target", target, "--trials", "0"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{target}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{target}: {err}");
    }
}
