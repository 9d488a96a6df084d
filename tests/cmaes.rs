//! Integration tests of the CMA-ES module.

use hsm_model::cmaes::{
    default_popsize, minimize, Cmaes, CmaesError, CmaesOptions, Evaluation, RestartFrom, StopReason,
};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn ellipsoid(x: &[f64]) -> f64 {
    let n = x.len();
    x.iter()
        .enumerate()
        .map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v)
        .sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
            .sum::<f64>()
}

fn batch(f: fn(&[f64]) -> f64) -> impl FnMut(&[Vec<f64>]) -> Vec<Evaluation> {
    move |xs: &[Vec<f64>]| xs.iter().map(|x| Evaluation::feasible(f(x))).collect()
}

fn median(v: &mut [usize]) -> f64 {
    v.sort_unstable();
    let m = v.len();
    if m % 2 == 1 {
        v[m / 2] as f64
    } else {
        (v[m / 2 - 1] + v[m / 2]) as f64 / 2.0
    }
}

/// Runs 20 seeds with the ask/tell interface; returns (successes, median evals of
/// the successful runs).
fn bench(f: fn(&[f64]) -> f64, x0: &[f64], sigma0: f64) -> (usize, f64) {
    let mut evals = Vec::new();
    for seed in 0..20u64 {
        let opts = CmaesOptions {
            sigma0,
            seed,
            ftarget: Some(1e-8),
            max_evals: 100_000,
            ..Default::default()
        };
        let mut es = Cmaes::new(x0, &opts).unwrap();
        while es.stop().is_none() {
            let xs = es.ask();
            let fs: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            es.tell(&fs).unwrap();
        }
        if es.stop() == Some(StopReason::FTarget) {
            assert!(es.best().unwrap().f <= 1e-8);
            evals.push(es.evaluations());
        }
    }
    let successes = evals.len();
    (successes, median(&mut evals))
}

#[test]
fn benchmark_medians_against_pycma() {
    // (name, f, x0 value, sigma0, n, pycma 4.6 active-CMA median, required successes)
    type Case = (&'static str, fn(&[f64]) -> f64, f64, f64, usize, f64, usize);
    let cases: [Case; 6] = [
        ("sphere", sphere, 3.0, 2.0, 6, 904.0, 20),
        ("ellipsoid", ellipsoid, 3.0, 2.0, 6, 1881.0, 20),
        ("rosenbrock", rosenbrock, 0.0, 0.5, 6, 2223.0, 20),
        ("sphere", sphere, 3.0, 2.0, 10, 1470.0, 20),
        ("ellipsoid", ellipsoid, 3.0, 2.0, 10, 4140.0, 20),
        ("rosenbrock", rosenbrock, 0.0, 0.5, 10, 5190.0, 18),
    ];
    let mut failures = Vec::new();
    println!("function     n  success  median  pycma  ratio");
    for (name, f, x0v, sigma0, n, pycma, need) in cases {
        let (ok, med) = bench(f, &vec![x0v; n], sigma0);
        let ratio = med / pycma;
        println!("{name:<11} {n:>2}  {ok:>4}/20  {med:>6}  {pycma:>5}  {ratio:.3}");
        if ok < need || ratio > 1.3 {
            failures.push(format!("{name} {n}-D: {ok}/20, median {med} vs {pycma}"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

fn run_sphere(seed: u64) -> (Vec<f64>, f64, usize, Vec<f64>) {
    let opts = CmaesOptions {
        sigma0: 1.0,
        seed,
        max_evals: 600,
        ..Default::default()
    };
    let mut sigmas = Vec::new();
    let res = minimize(batch(sphere), &[1.0, -2.0, 0.5, 3.0], &opts, |g| {
        sigmas.push(g.sigma)
    })
    .unwrap();
    (res.best.x, res.best.f, res.evaluations, sigmas)
}

#[test]
fn determinism_same_seed_identical_different_seed_differs() {
    let a = run_sphere(42);
    let b = run_sphere(42);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1.to_bits(), b.1.to_bits());
    assert_eq!(a.2, b.2);
    assert_eq!(
        a.3.iter().map(|s| s.to_bits()).collect::<Vec<_>>(),
        b.3.iter().map(|s| s.to_bits()).collect::<Vec<_>>()
    );
    let c = run_sphere(43);
    assert_ne!(a.0, c.0);
    assert_ne!(a.3, c.3);

    // ask/tell: same first population for the same seed, different otherwise.
    let opts = CmaesOptions::default();
    let mut e1 = Cmaes::new(&[0.0; 3], &opts).unwrap();
    let mut e2 = Cmaes::new(&[0.0; 3], &opts).unwrap();
    assert_eq!(e1.ask(), e2.ask());
    // A repeated ask returns the pending population unchanged.
    assert_eq!(e1.ask(), e2.ask());
    let mut e3 = Cmaes::new(&[0.0; 3], &CmaesOptions { seed: 1, ..opts }).unwrap();
    assert_ne!(e1.ask(), e3.ask());
}

#[test]
fn optimum_on_bound_is_found_and_asked_points_stay_inside() {
    // Target c outside the box in some coordinates -> optimum on the bound.
    let c: [f64; 5] = [2.0, -3.0, 0.25, 10.0, -0.5];
    let lo = vec![-1.0, -1.0, -1.0, 0.0, -0.4];
    let hi = vec![1.0, 1.0, 1.0, 0.5, 3.0];
    let expected: Vec<f64> = c
        .iter()
        .zip(lo.iter().zip(&hi))
        .map(|(&ci, (&l, &h))| ci.max(l).min(h))
        .collect();
    let fstar: f64 = c.iter().zip(&expected).map(|(a, b)| (a - b).powi(2)).sum();
    for seed in 0..5 {
        let opts = CmaesOptions {
            sigma0: 0.5,
            seed,
            bounds: Some((lo.clone(), hi.clone())),
            max_evals: 20_000,
            ..Default::default()
        };
        let mut es = Cmaes::new(&[0.0, 0.0, 0.0, 0.25, 0.0], &opts).unwrap();
        while es.stop().is_none() {
            let xs = es.ask();
            for x in &xs {
                for i in 0..x.len() {
                    assert!(x[i] >= lo[i] && x[i] <= hi[i], "{x:?} outside");
                }
            }
            let fs: Vec<f64> = xs
                .iter()
                .map(|x| x.iter().zip(&c).map(|(a, b)| (a - b).powi(2)).sum())
                .collect();
            es.tell(&fs).unwrap();
        }
        let best = es.best().unwrap();
        assert_ne!(es.stop(), Some(StopReason::MaxEvals));
        for i in 0..c.len() {
            assert!(
                (best.x[i] - expected[i]).abs() < 1e-6,
                "seed {seed}: x = {:?}, expected {expected:?}",
                best.x
            );
        }
        assert!((best.f - fstar).abs() < 1e-9);
        let m = es.mean();
        assert!(m
            .iter()
            .zip(&lo)
            .zip(&hi)
            .all(|((v, l), h)| v >= l && v <= h));
    }
}

#[test]
fn one_sided_and_wide_bounds_keep_points_inside() {
    let lo = vec![0.0, f64::NEG_INFINITY, -1e-3];
    let hi = vec![f64::INFINITY, 5.0, 1e-3];
    let opts = CmaesOptions {
        sigma0: 10.0,
        bounds: Some((lo.clone(), hi.clone())),
        max_evals: 3_000,
        ..Default::default()
    };
    let res = minimize(
        |xs: &[Vec<f64>]| {
            for x in xs {
                assert!(x[0] >= 0.0 && x[1] <= 5.0 && x[2].abs() <= 1e-3, "{x:?}");
            }
            xs.iter()
                .map(|x| Evaluation::feasible((x[0] + 1.0).powi(2) + (x[1] - 7.0).powi(2) + x[2]))
                .collect()
        },
        &[1.0, 0.0, 0.0],
        &opts,
        |_| {},
    )
    .unwrap();
    assert!(res.best.x[0] < 1e-6 && (res.best.x[1] - 5.0).abs() < 1e-6);
    assert!((res.best.x[2] + 1e-3).abs() < 1e-6);
}

#[test]
fn constrained_problem_converges_to_feasible_optimum() {
    // minimise |x|^2 subject to x0 >= 1: optimum (1, 0, 0, 0).
    let constrained = |xs: &[Vec<f64>]| -> Vec<Evaluation> {
        xs.iter()
            .map(|x| Evaluation::new(sphere(x), (1.0 - x[0]).max(0.0)))
            .collect()
    };
    for seed in 0..5 {
        let opts = CmaesOptions {
            sigma0: 1.0,
            seed,
            max_evals: 20_000,
            ..Default::default()
        };
        let res = minimize(constrained, &[-2.0, 1.0, 2.0, -1.0], &opts, |_| {}).unwrap();
        assert!(res.best.is_feasible());
        assert!(res.best.x[0] >= 1.0);
        assert!((res.best.f - 1.0).abs() < 1e-6, "f = {}", res.best.f);
        assert!((res.best.x[0] - 1.0).abs() < 1e-6);
        assert!(res.best.x[1..].iter().all(|v| v.abs() < 1e-3));
    }
}

#[test]
fn best_is_feasible_even_if_infeasible_points_are_better() {
    // Infeasible points have lower f; feasible region is x0 >= 2.
    let opts = CmaesOptions {
        sigma0: 0.5,
        max_evals: 5_000,
        ..Default::default()
    };
    let res = minimize(
        |xs: &[Vec<f64>]| {
            xs.iter()
                .map(|x| Evaluation::new(x[0] + x[1].powi(2), (2.0 - x[0]).max(0.0)))
                .collect()
        },
        &[3.0, 1.0],
        &opts,
        |_| {},
    )
    .unwrap();
    assert!(res.best.is_feasible());
    assert!((res.best.f - 2.0).abs() < 1e-6);
}

#[test]
fn non_finite_values_rank_worst_without_panicking() {
    let opts = CmaesOptions {
        sigma0: 1.0,
        ftarget: Some(1e-10),
        max_evals: 20_000,
        ..Default::default()
    };
    // NaN outside the ball of radius 4, +inf on a half space, NaN violations sometimes.
    let res = minimize(
        |xs: &[Vec<f64>]| {
            xs.iter()
                .map(|x| {
                    let f = sphere(x);
                    if f > 16.0 {
                        Evaluation::feasible(f64::NAN)
                    } else if x[0] > 2.0 {
                        Evaluation::feasible(f64::INFINITY)
                    } else if x[1] > 2.5 {
                        Evaluation::new(f, f64::NAN)
                    } else {
                        Evaluation::feasible(f)
                    }
                })
                .collect()
        },
        &[1.0, 1.0, 1.0],
        &opts,
        |_| {},
    )
    .unwrap();
    assert_eq!(res.stop, StopReason::FTarget);
    assert!(res.best.f <= 1e-10);

    // All-NaN generation: tell works, nothing panics.
    let mut es = Cmaes::new(&[0.0, 0.0], &CmaesOptions::default()).unwrap();
    for _ in 0..5 {
        let xs = es.ask();
        es.tell(&vec![f64::NAN; xs.len()]).unwrap();
    }
    assert!(es.best().is_some());
}

#[test]
fn ipop_restarts_increase_population_on_rastrigin() {
    let n = 3;
    let opts = CmaesOptions {
        sigma0: 2.0,
        seed: 7,
        ftarget: Some(1e-8),
        bounds: Some((vec![-5.12; n], vec![5.12; n])),
        ipop_restarts: 6,
        max_evals: 200_000,
        tol_x: 1e-10,
        ..Default::default()
    };
    let mut gens = 0usize;
    let res = minimize(batch(rastrigin), &vec![3.0; n], &opts, |_| gens += 1).unwrap();
    assert_eq!(gens, res.log.len());
    println!(
        "IPOP rastrigin: runs {:?}, best f {:.3e}, evals {}",
        res.runs
            .iter()
            .map(|r| (r.popsize, r.evaluations, r.stop))
            .collect::<Vec<_>>(),
        res.best.f,
        res.evaluations
    );
    assert!(res.runs.len() >= 2, "expected at least one restart");
    assert_eq!(res.runs[0].popsize, default_popsize(n));
    for w in res.runs.windows(2) {
        assert_eq!(w[1].popsize, 2 * w[0].popsize);
        assert_ne!(w[0].stop, StopReason::FTarget);
    }
    assert_eq!(
        res.evaluations,
        res.runs.iter().map(|r| r.evaluations).sum::<usize>()
    );
    // The log's popsize follows the runs.
    assert!(res.log.windows(2).all(|w| w[1].popsize >= w[0].popsize));
    assert!(res
        .log
        .windows(2)
        .all(|w| w[1].evaluations > w[0].evaluations));
    // The overall best is the best of the runs.
    let best_run = res
        .runs
        .iter()
        .map(|r| r.best.f)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(res.best.f, best_run);
    assert!(
        res.best.f < 1e-8,
        "IPOP should solve 3-D Rastrigin, got {}",
        res.best.f
    );

    // Uniform restarts also work and stay inside the box.
    let opts_u = CmaesOptions {
        restart_from: RestartFrom::UniformInBounds,
        ..opts
    };
    let res_u = minimize(batch(rastrigin), &vec![3.0; n], &opts_u, |_| {}).unwrap();
    for r in &res_u.runs[1..] {
        assert!(r.x0.iter().all(|v| v.abs() <= 5.12));
        assert_ne!(r.x0, vec![3.0; n]);
    }
}

#[test]
fn max_evals_is_respected_and_shared_by_restarts() {
    let opts = CmaesOptions {
        sigma0: 2.0,
        max_evals: 1_000,
        ipop_restarts: 10,
        tol_x: 1e-3,
        ..Default::default()
    };
    let res = minimize(batch(rastrigin), &[3.0, 3.0], &opts, |_| {}).unwrap();
    assert_eq!(res.stop, StopReason::MaxEvals);
    let last_pop = res.runs.last().unwrap().popsize;
    assert!(res.evaluations >= 1_000 && res.evaluations < 1_000 + last_pop);
}

#[test]
fn tol_x_and_tol_fun_stop_runs() {
    let opts = CmaesOptions {
        sigma0: 1.0,
        tol_x: 1e-6,
        tol_fun: 0.0,
        ..Default::default()
    };
    let res = minimize(batch(sphere), &[1.0; 4], &opts, |_| {}).unwrap();
    assert_eq!(res.stop, StopReason::TolX);
    let opts = CmaesOptions {
        sigma0: 1.0,
        tol_x: 0.0,
        tol_fun: 1e-9,
        ..Default::default()
    };
    let res = minimize(batch(sphere), &[1.0; 4], &opts, |_| {}).unwrap();
    assert_eq!(res.stop, StopReason::TolFun);
}

#[test]
fn every_error_variant_is_reported() {
    let ok = CmaesOptions::default();
    let new = |x0: &[f64], o: &CmaesOptions| Cmaes::new(x0, o).err();

    assert_eq!(new(&[], &ok), Some(CmaesError::EmptyX0));
    assert!(matches!(
        new(&[0.0, f64::NAN], &ok),
        Some(CmaesError::NonFiniteX0 { index: 1, .. })
    ));
    for sigma0 in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            new(
                &[0.0],
                &CmaesOptions {
                    sigma0,
                    ..ok.clone()
                }
            ),
            Some(CmaesError::InvalidSigma { .. })
        ));
    }
    assert_eq!(
        new(
            &[0.0, 0.0],
            &CmaesOptions {
                bounds: Some((vec![0.0; 3], vec![1.0; 2])),
                ..ok.clone()
            }
        ),
        Some(CmaesError::BoundsDimensionMismatch {
            expected: 2,
            lower: 3,
            upper: 2
        })
    );
    for (l, h) in [
        (1.0, 1.0),
        (2.0, 1.0),
        (f64::NAN, 1.0),
        (f64::INFINITY, f64::INFINITY),
    ] {
        assert!(matches!(
            new(
                &[0.0, 0.0],
                &CmaesOptions {
                    bounds: Some((vec![-1.0, l], vec![1.0, h])),
                    ..ok.clone()
                }
            ),
            Some(CmaesError::InvalidBounds { index: 1, .. })
        ));
    }
    assert_eq!(
        new(
            &[0.0, 2.0],
            &CmaesOptions {
                bounds: Some((vec![-1.0; 2], vec![1.0; 2])),
                ..ok.clone()
            }
        ),
        Some(CmaesError::X0OutOfBounds {
            index: 1,
            value: 2.0,
            lower: -1.0,
            upper: 1.0
        })
    );
    assert_eq!(
        new(
            &[0.0],
            &CmaesOptions {
                popsize: Some(1),
                ..ok.clone()
            }
        ),
        Some(CmaesError::InvalidPopsize { popsize: 1 })
    );
    assert_eq!(
        new(
            &[0.0],
            &CmaesOptions {
                max_evals: 0,
                ..ok.clone()
            }
        ),
        Some(CmaesError::InvalidMaxEvals { max_evals: 0 })
    );
    assert!(matches!(
        new(
            &[0.0],
            &CmaesOptions {
                tol_fun: -1.0,
                ..ok.clone()
            }
        ),
        Some(CmaesError::InvalidTolerance {
            name: "tol_fun",
            ..
        })
    ));
    assert!(matches!(
        new(
            &[0.0],
            &CmaesOptions {
                tol_x: f64::NAN,
                ..ok.clone()
            }
        ),
        Some(CmaesError::InvalidTolerance { name: "tol_x", .. })
    ));
    assert!(matches!(
        new(
            &[0.0],
            &CmaesOptions {
                ftarget: Some(f64::NAN),
                ..ok.clone()
            }
        ),
        Some(CmaesError::InvalidFtarget { .. })
    ));
    for factor in [1.0, 0.5, f64::NAN] {
        assert!(matches!(
            new(
                &[0.0],
                &CmaesOptions {
                    ipop_factor: factor,
                    ..ok.clone()
                }
            ),
            Some(CmaesError::InvalidIpopFactor { .. })
        ));
    }

    let mut es = Cmaes::new(&[0.0, 0.0], &ok).unwrap();
    assert_eq!(es.tell(&[1.0]), Err(CmaesError::NoPendingPopulation));
    let lambda = es.ask().len();
    assert_eq!(
        es.tell(&[1.0]),
        Err(CmaesError::FitnessLengthMismatch {
            expected: lambda,
            got: 1
        })
    );
    assert_eq!(
        es.tell_constrained(&vec![1.0; lambda], &[0.0]),
        Err(CmaesError::ViolationLengthMismatch {
            expected: lambda,
            got: 1
        })
    );
    // The failed tells left the population pending: a correct tell works.
    es.tell(&vec![1.0; lambda]).unwrap();
    assert_eq!(es.generation(), 1);
    assert_eq!(es.evaluations(), lambda);

    // minimize: wrong number of evaluations, and option errors propagate.
    let err = minimize(|_| vec![Evaluation::feasible(0.0)], &[0.0; 3], &ok, |_| {}).unwrap_err();
    assert!(matches!(
        err,
        CmaesError::FitnessLengthMismatch { got: 1, .. }
    ));
    assert_eq!(
        minimize(batch(sphere), &[], &ok, |_| {}).unwrap_err(),
        CmaesError::EmptyX0
    );
    // Errors display a message.
    assert!(!CmaesError::NoPendingPopulation.to_string().is_empty());
}

#[test]
fn tell_variants_agree() {
    let opts = CmaesOptions {
        seed: 3,
        ..Default::default()
    };
    let mut a = Cmaes::new(&[1.0, 2.0, 3.0], &opts).unwrap();
    let mut b = a.clone();
    for _ in 0..30 {
        let xa = a.ask();
        let xb = b.ask();
        assert_eq!(xa, xb);
        let ev: Vec<Evaluation> = xa
            .iter()
            .map(|x| Evaluation::new(sphere(x), (0.5 - x[0]).max(0.0)))
            .collect();
        let f: Vec<f64> = ev.iter().map(|e| e.f).collect();
        let v: Vec<f64> = ev.iter().map(|e| e.violation).collect();
        a.tell_evaluations(&ev).unwrap();
        b.tell_constrained(&f, &v).unwrap();
    }
    assert_eq!(a.sigma().to_bits(), b.sigma().to_bits());
    assert_eq!(a.mean(), b.mean());
    assert_eq!(a.best(), b.best());
    assert!(a.best().unwrap().is_feasible());
    assert!(a.condition_number() >= 1.0);
}

#[test]
fn small_dimensions_populations_and_passive_cma_work() {
    for (n, popsize, active) in [
        (1, None, true),
        (1, Some(2), true),
        (2, Some(3), true),
        (3, Some(2), false),
        (5, None, false),
        (4, Some(50), true),
    ] {
        let opts = CmaesOptions {
            sigma0: 0.7,
            popsize,
            active,
            ftarget: Some(1e-10),
            max_evals: 50_000,
            ..Default::default()
        };
        let res = minimize(batch(sphere), &vec![1.5; n], &opts, |g| {
            assert!(g.sigma.is_finite() && g.sigma > 0.0)
        })
        .unwrap();
        assert_eq!(res.stop, StopReason::FTarget, "n={n} popsize={popsize:?}");
    }
}
