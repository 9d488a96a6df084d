//! The exact-kinematics Monte Carlo (docs/model.md): the perturbed machine's forward kinematics
//! solves its loop equations, zero errors give zero offsets, the linear model is its limit for
//! small errors (the linearisation ratio shrinks in proportion with the scale), and the fast CPU
//! engine equals the f64 reference on the same draws, bit-identically across thread counts.

use hsm_engines::engine::{Engine, ReferenceEngine};
use hsm_engines::fast::FastEngine;
use hsm_model::design::{Design, Problem};
use hsm_model::exact::machine::{loop_residuals, perturbed_geometry, STEP_TOLERANCE_MM};
use hsm_model::exact::{montecarlo, NominalPose, Perturbation};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{forward, ForwardOptions};
use hsm_model::montecarlo::draw_errors;
use hsm_model::region::Region;

fn region_poses(d: &Design) -> (Geometry, Vec<NominalPose>) {
    let p = Problem::new(*d);
    let g = Geometry::from_design(d);
    let region = Region::new(&g, &p.region).unwrap();
    let noms = region
        .poses
        .iter()
        .map(|pose| NominalPose::new(&g, pose).unwrap())
        .collect();
    (g, noms)
}

fn scaled(eps: [f64; 48], s: f64) -> [f64; 48] {
    eps.map(|e| e * s)
}

#[test]
fn the_solution_satisfies_the_perturbed_loop_equations() {
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let p = Problem::new(d);
        let (g, noms) = region_poses(&d);
        for scale in [1.0, 100.0, 1000.0] {
            let mut worst = 0.0f64;
            let mut worst_fk = 0.0f64;
            for t in 0..8u64 {
                let pert = Perturbation::from_errors(&scaled(draw_errors(&p.budget, 3, t), scale));
                for nom in noms.iter().step_by(17) {
                    let sol = nom.solve(&pert);
                    assert!(sol.converged, "scale {scale} trial {t}: {sol:?}");
                    let (pg, lambda) = perturbed_geometry(&g, nom, &pert);
                    let f = nom.frame(&sol.offset);
                    for r in loop_residuals(&pg, &lambda, &f) {
                        worst = worst.max(r.abs());
                    }
                    // The same machine solved in absolute coordinates by the kinematics module.
                    let fk = forward(
                        &pg,
                        &lambda,
                        &nom.frame(&[0.0; 6]),
                        &ForwardOptions::default(),
                    )
                    .unwrap();
                    worst_fk = worst_fk.max((fk.position - f.position).amax());
                    worst_fk =
                        worst_fk.max((fk.rotation - f.rotation).amax() * nom.platform_length);
                }
            }
            eprintln!(
                "scale {scale}: loop residual {worst:.2e} mm, vs forward() {worst_fk:.2e} mm"
            );
            assert!(
                worst < STEP_TOLERANCE_MM,
                "scale {scale}: residual {worst:e} mm"
            );
            assert!(
                worst_fk < 1e-8,
                "scale {scale}: {worst_fk:e} mm from forward()"
            );
        }
    }
}

#[test]
fn the_analytic_jacobian_is_the_derivative_of_the_residuals() {
    let d = Design::paper_optimum();
    let p = Problem::new(d);
    let (_, noms) = region_poses(&d);
    let pert = Perturbation::from_errors(&scaled(draw_errors(&p.budget, 5, 1), 300.0));
    let nom = &noms[40];
    let x = [0.3, -0.2, 0.1, 2e-4, -1e-4, 3e-4];
    let j = nom.jacobian(&pert, &x);
    for k in 0..6 {
        let h = if k < 3 { 1e-5 } else { 1e-8 };
        let mut xp = x;
        let mut xm = x;
        xp[k] += h;
        xm[k] -= h;
        let (rp, rm) = (nom.residuals(&pert, &xp), nom.residuals(&pert, &xm));
        for i in 0..6 {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let scale = if k < 3 { 1.0 } else { nom.platform_length };
            assert!(
                (fd - j[(i, k)]).abs() <= 1e-6 * scale,
                "d g_{i} / d x_{k}: fd {fd} vs analytic {}",
                j[(i, k)]
            );
        }
    }
}

#[test]
fn zero_errors_give_zero_offset() {
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let (_, noms) = region_poses(&d);
        for nom in &noms {
            let sol = nom.solve(&Perturbation::zero());
            assert!(sol.converged);
            for v in sol.offset {
                assert!(v.abs() <= 1e-15, "{:?}", sol.offset);
            }
        }
        // A Monte Carlo at scale 0 would report 0/0 ratios: it is refused as input.
        let p = Problem::new(d);
        for e in [&ReferenceEngine as &dyn Engine, &FastEngine::new()] {
            let r = e.montecarlo_exact(&p, 8, 1, 0.0, &|_| {});
            assert!(
                matches!(r, Err(hsm_model::error::EngineError::Analysis(_))),
                "{}",
                e.name()
            );
        }
    }
}

/// Slope of log y against log x by least squares.
fn log_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let lx: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

#[test]
fn the_linear_model_is_the_limit_of_small_errors() {
    let fast = FastEngine::new();
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let p = Problem::new(d);
        let scales = [1e-3, 1e-2, 1e-1, 1.0];
        let reports: Vec<_> = scales
            .iter()
            .map(|s| fast.montecarlo_exact(&p, 256, 2, *s, &|_| {}).unwrap())
            .collect();
        for j in 0..6 {
            let ratios: Vec<f64> = reports.iter().map(|r| r.linearisation_ratio[j]).collect();
            let slope = log_slope(&scales, &ratios);
            eprintln!("component {j}: ratios {ratios:?}, slope {slope:.4}");
            assert!((slope - 1.0).abs() < 0.02, "component {j}: slope {slope}");
            for r in &reports {
                // dX_exact / dX_lin -> 1: the 3 sigma agree to within the ratio.
                let q = r.three_sigma_exact[j] / r.linear.three_sigma_mc[j];
                assert!(
                    (q - 1.0).abs() <= r.linearisation_ratio[j],
                    "{q} at {}",
                    r.scale
                );
                assert_eq!(r.convergence.failed, 0);
            }
        }
        // At the smallest scale the linear model and the exact kinematics agree to ~1e-7.
        assert!(reports[0].max_linearisation_ratio() < 1e-6);
    }
}

#[test]
fn the_fast_engine_equals_the_reference_on_the_same_draws() {
    let fast = FastEngine::new();
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let p = Problem::new(d);
        for scale in [1.0, 100.0] {
            let a = ReferenceEngine
                .montecarlo_exact(&p, 64, 4, scale, &|_| {})
                .unwrap();
            let b = fast.montecarlo_exact(&p, 64, 4, scale, &|_| {}).unwrap();
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
            for j in 0..6 {
                let e3 = rel(b.three_sigma_exact[j], a.three_sigma_exact[j]);
                let el = rel(b.linear.three_sigma_mc[j], a.linear.three_sigma_mc[j]);
                let ed = rel(b.linearisation_error[j], a.linearisation_error[j]);
                let er = rel(b.linearisation_ratio[j], a.linearisation_ratio[j]);
                eprintln!("scale {scale} component {j}: 3 sigma exact {e3:.1e}, linear {el:.1e}, lin. error {ed:.1e}, ratio {er:.1e}");
                // The linear sample agrees to rounding; dX_exact to the chord's remaining error
                // after its last step (about the linearisation ratio times < 1e-9 mm).
                assert!(e3 <= 1e-11 && el <= 1e-12, "component {j}: {e3:e} {el:e}");
                assert!(ed <= 1e-6 && er <= 1e-6, "component {j}: {ed:e} {er:e}");
            }
            assert_eq!(a.linear.three_sigma_analytic, b.linear.three_sigma_analytic);
            assert_eq!(a.convergence.failed, 0);
            assert_eq!(b.convergence.failed, 0);
        }
    }
}

#[test]
fn the_fast_engine_is_bit_identical_across_thread_counts() {
    let p = Problem::new(Design::paper_optimum());
    let runs: Vec<_> = [1, 2, 3]
        .into_iter()
        .map(|t| {
            FastEngine::with_threads(t)
                .unwrap()
                .montecarlo_exact(&p, 600, 9, 10.0, &|_| {})
                .unwrap()
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
}

#[test]
fn bad_arguments_are_input_errors() {
    let p = Problem::new(Design::paper_initial());
    assert!(montecarlo::run(&p, 1, 1, 1.0, &|_| {}).is_err());
    assert!(montecarlo::run(&p, 10, 1, -1.0, &|_| {}).is_err());
    assert!(montecarlo::run(&p, 10, 1, f64::NAN, &|_| {}).is_err());
}

/// The linear model's error is second order: the exact pose error differs from E d_eps by
/// O(|d_eps|^2), so the relative gap grows in proportion to the error scale. Over scales 1, 10
/// and 100 it grows by 10 per decade (within a factor 2, for the statistical noise of 400
/// trials), on both paper designs, with no Newton failure.
#[test]
fn the_linearisation_gap_grows_in_proportion_to_the_error_scale() {
    let fast = FastEngine::new();
    for (name, d) in [
        ("initial", Design::paper_initial()),
        ("optimum", Design::paper_optimum()),
    ] {
        let p = Problem::new(d);
        let gaps: Vec<f64> = [1.0, 10.0, 100.0]
            .iter()
            .map(|&s| {
                let r = fast.montecarlo_exact(&p, 400, 1, s, &|_| {}).unwrap();
                assert_eq!(r.convergence.failed, 0, "{name} x{s}");
                r.max_relative_gap()
            })
            .collect();
        for w in gaps.windows(2) {
            let growth = w[1] / w[0];
            assert!(
                (5.0..20.0).contains(&growth),
                "{name}: gaps {gaps:?} grow by {growth} per decade, not about 10"
            );
        }
    }
}
