//! The GPU engine against the f64 reference, on whatever adapter wgpu finds (lavapipe in CI).
//! Without an adapter every test prints "skipped: no GPU adapter" and passes, unless
//! HSM_GPU_REQUIRE=1, when a missing adapter fails.
//!
//! The checks are written once over `&dyn Engine` (`suite`) and run for GPU f32 and f64 (and
//! can run for any other engine with the tolerances of its precision).

mod common;

use common::*;
use hsm_gpu::accuracy::{eaf_determinant, EafMethod, PoseStatus};
use hsm_gpu::design::{Design, Problem};
use hsm_gpu::engine::{assess_reference, Assessment, EafValue, Engine, Precision, ReferenceEngine};
use hsm_gpu::error::EngineError;
use hsm_gpu::geometry::Geometry;
use hsm_gpu::kinematics::Pose;
use hsm_gpu::montecarlo;
use hsm_gpu::philox::{philox4x32_10, seed_key, trial_counter};
use rayon::prelude::*;
use std::time::Instant;

/// Tolerances of an engine's precision.
#[derive(Debug, Clone, Copy)]
pub struct Tol {
    /// EAF / GEAF relative error.
    pub rel: f64,
    /// Fraction of reachable pairs that must be within `rel`.
    pub within: f64,
    /// A pair beyond `rel` must have a Hadamard ratio below this (near-singular).
    pub near_singular: f64,
    /// Status may differ when |disc| / l^2 is below this ...
    pub disc: f64,
    /// ... or a slider is within this of 0 or lambda_max (mm) ...
    pub stroke: f64,
    /// ... or the Hadamard ratio is below this.
    pub ratio: f64,
    /// Stroke excess (mm).
    pub excess: f64,
}

pub const F32_TOL: Tol = Tol {
    rel: 1e-3,
    within: 0.999,
    near_singular: 1e-6,
    disc: 1e-5,
    stroke: 1e-2,
    ratio: 1e-4,
    excess: 1e-2,
};

pub const F64_TOL: Tol = Tol {
    rel: 1e-9,
    within: 1.0,
    near_singular: 1e-6,
    disc: 1e-12,
    stroke: 1e-8,
    ratio: 1e-10,
    excess: 1e-8,
};

fn near_boundary(b: &Boundary, t: &Tol) -> bool {
    b.disc <= t.disc || b.stroke <= t.stroke || b.ratio <= t.ratio || b.min_c <= 1e-6
}

fn rel_err(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// Compare samples with the f64 reference; panics with index, both values and the error.
fn compare_samples(
    what: &str,
    designs: &[Design],
    poses: &[Pose],
    got: &[EafValue],
    want: &[EafValue],
    t: &Tol,
) {
    assert_eq!(got.len(), want.len());
    let mut reachable = 0usize;
    let mut within = 0usize;
    let mut status_excused = 0usize;
    let mut worst_ok = 0.0f64;
    let mut beyond: Vec<(usize, f64, Boundary)> = Vec::new();
    for i in 0..got.len() {
        let (g, w) = (got[i], want[i]);
        let (d, p) = (&designs[i], &poses[i]);
        if g.status != w.status {
            let b = boundary(d, p);
            assert!(
                near_boundary(&b, t),
                "{what} #{i}: status {:?} vs reference {:?} away from any boundary ({b:?}); eaf {} vs {}",
                g.status, w.status, g.eaf, w.eaf
            );
            status_excused += 1;
            continue;
        }
        match w.status {
            PoseStatus::Unreachable | PoseStatus::Singular => {
                assert!(
                    g.eaf == f64::INFINITY,
                    "{what} #{i}: {:?} with eaf {}",
                    w.status,
                    g.eaf
                );
            }
            _ => {
                reachable += 1;
                let e = rel_err(g.eaf, w.eaf);
                if e <= t.rel {
                    within += 1;
                    worst_ok = worst_ok.max(e);
                } else {
                    beyond.push((i, e, boundary(d, p)));
                }
            }
        }
    }
    let frac = within as f64 / reachable.max(1) as f64;
    let max_ratio = beyond.iter().map(|b| b.2.ratio).fold(0.0, f64::max);
    eprintln!(
        "{what}: {} samples, {reachable} reachable with equal status, {within} within {:e} \
         ({:.5}%), worst within {worst_ok:.2e}; {} beyond, largest Hadamard ratio among them \
         {max_ratio:.2e}; {status_excused} status differences at a boundary",
        got.len(),
        t.rel,
        100.0 * frac,
        beyond.len()
    );
    for (i, e, b) in beyond.iter().take(5) {
        eprintln!(
            "  beyond #{i}: eaf {} vs {}, error {e:.2e}, {b:?}",
            got[*i].eaf, want[*i].eaf
        );
    }
    assert!(
        frac >= t.within,
        "{what}: only {:.5}% within {:e}",
        100.0 * frac,
        t.rel
    );
    for (i, e, b) in &beyond {
        assert!(
            b.ratio <= t.near_singular,
            "{what} #{i}: eaf {} vs reference {}, error {e:.2e}, not near-singular ({b:?})",
            got[*i].eaf,
            want[*i].eaf
        );
    }
    assert!(
        status_excused * 1000 <= got.len().max(1000),
        "{what}: too many status differences ({status_excused})"
    );
}

fn reference_pairs(designs: &[Design], poses: &[Pose]) -> Vec<EafValue> {
    designs
        .par_iter()
        .zip(poses)
        .map(|(d, p)| {
            let s = eaf_determinant(&Geometry::from_design(d), p);
            EafValue {
                status: s.status,
                eaf: s.eaf,
            }
        })
        .collect()
}

fn random_pairs(n: usize, seed: u64) -> (Vec<Design>, Vec<Pose>) {
    let mut r = rng(seed);
    (0..n).map(|_| random_pair(&mut r)).unzip()
}

/// EAF of random pairs against the reference determinant path.
pub fn check_pairs(e: &dyn Engine, n: usize, t: &Tol) {
    let (designs, poses) = random_pairs(n, 1);
    let t0 = Instant::now();
    let got = e.eaf_pairs(&designs, &poses).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "{} eaf_pairs: {n} pairs in {dt:.3} s ({:.3e} EAF/s, upload included)",
        e.name(),
        n as f64 / dt
    );
    let want = reference_pairs(&designs, &poses);
    compare_samples(
        &format!("{} {:?} pairs", e.name(), e.precision()),
        &designs,
        &poses,
        &got,
        &want,
        t,
    );
}

/// EAF over a designs x poses grid (design-major) against the reference.
pub fn check_grid(e: &dyn Engine, nd: usize, np: usize, t: &Tol) {
    let (designs, _) = random_pairs(nd, 2);
    let (_, poses) = random_pairs(np, 3);
    let t0 = Instant::now();
    let got = e.eaf_grid(&designs, &poses).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "{} eaf_grid: {nd} x {np} in {dt:.3} s ({:.3e} EAF/s)",
        e.name(),
        (nd * np) as f64 / dt
    );
    let (dd, pp): (Vec<Design>, Vec<Pose>) = designs
        .iter()
        .flat_map(|d| poses.iter().map(move |p| (*d, *p)))
        .unzip();
    let want = reference_pairs(&dd, &pp);
    compare_samples(
        &format!("{} {:?} grid", e.name(), e.precision()),
        &dd,
        &pp,
        &got,
        &want,
        t,
    );
}

/// Whether a census difference is excused by a region pose at a boundary.
fn design_near_boundary(d: &Design, t: &Tol) -> bool {
    match region_of(d) {
        None => false,
        Some(r) => r.poses.iter().any(|p| near_boundary(&boundary(d, p), t)),
    }
}

fn compare_assessments(
    what: &str,
    designs: &[Design],
    got: &[Assessment],
    want: &[Assessment],
    t: &Tol,
) -> usize {
    let mut excused = 0;
    for i in 0..designs.len() {
        let (g, w) = (&got[i], &want[i]);
        let (gc, wc) = (&g.geaf, &w.geaf);
        let names = |a: &Assessment| a.violations.iter().map(|v| v.name()).collect::<Vec<_>>();
        let same_census = gc.poses == wc.poses
            && gc.unreachable == wc.unreachable
            && gc.out_of_stroke == wc.out_of_stroke
            && gc.singular == wc.singular;
        if !same_census || names(g) != names(w) {
            assert!(
                design_near_boundary(&designs[i], t),
                "{what} design #{i} {:?}: census {gc:?} vs reference {wc:?}, violations {:?} vs {:?}",
                designs[i], names(g), names(w)
            );
            excused += 1;
            continue;
        }
        assert_eq!(g.feasible(), w.feasible(), "{what} design #{i}");
        assert!(
            (gc.stroke_excess - wc.stroke_excess).abs() <= t.excess,
            "{what} design #{i}: stroke excess {} vs {}",
            gc.stroke_excess,
            wc.stroke_excess
        );
        if wc.geaf.is_finite() {
            let e = rel_err(gc.geaf, wc.geaf);
            assert!(
                e <= t.rel,
                "{what} design #{i}: geaf {} vs reference {}, error {e:.2e}",
                gc.geaf,
                wc.geaf
            );
        } else {
            assert!(
                gc.geaf == f64::INFINITY,
                "{what} design #{i}: geaf {} vs inf",
                gc.geaf
            );
        }
        // Static violations are computed by the same host code: identical.
        assert_eq!(g.violations.len(), w.violations.len());
    }
    excused
}

/// GEAF and feasibility of random designs against the reference.
pub fn check_assess(e: &dyn Engine, n: usize, t: &Tol) {
    let mut r = rng(4);
    let mut designs: Vec<Design> = (0..n).map(|_| random_design(&mut r)).collect();
    designs.push(Design::paper_initial());
    designs.push(Design::paper_optimum());
    let base = Problem::new(Design::paper_initial());
    let t0 = Instant::now();
    let got = e.assess(&base, &designs).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let want: Vec<Assessment> = designs
        .par_iter()
        .map(|d| assess_reference(&base.with_design(*d), EafMethod::Determinant))
        .collect();
    let feasible = want.iter().filter(|a| a.feasible()).count();
    let excused = compare_assessments(
        &format!("{} {:?} assess", e.name(), e.precision()),
        &designs,
        &got,
        &want,
        t,
    );
    eprintln!(
        "{} assess: {} designs in {dt:.3} s, {feasible} feasible, {excused} census differences at a boundary",
        e.name(),
        designs.len()
    );
    assert!(excused * 100 <= designs.len());
    // The SVD reference engine itself on a few designs.
    let few = &designs[designs.len() - 12..];
    let svd = ReferenceEngine.assess(&base, few).unwrap();
    compare_assessments("vs SVD reference", few, &got[designs.len() - 12..], &svd, t);
}

/// A design-space map computed on the engine, cell by cell against the reference
/// (the assessment of each cell's design): same verdict and GEAF within the tolerance, except
/// for designs with a region pose within the stated epsilon of a boundary.
pub fn check_sweep_map(e: &dyn Engine, t: &Tol) {
    use hsm_gpu::design::Var;
    let base = Problem::new(Design::paper_optimum());
    for (x, y) in [(Var::L, Var::RB), (Var::Beta, Var::Alpha)] {
        let n = 16;
        let map = hsm_gpu::sweep::compute_map(e, &base, x, y, n, 100, &|_| {}).unwrap();
        let designs: Vec<Design> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| map.design(&base.design, i, j))
            .collect();
        let cells: Vec<_> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| *map.cell(i, j))
            .collect();
        let mut excused = 0;
        for (k, (d, c)) in designs.iter().zip(&cells).enumerate() {
            let w = assess_reference(&base.with_design(*d), EafMethod::Determinant);
            if c.feasible() != w.feasible() {
                assert!(
                    design_near_boundary(d, t),
                    "{}-{} cell {k} {d:?}: feasible {} vs reference {}",
                    x.name(),
                    y.name(),
                    c.feasible(),
                    w.feasible()
                );
                excused += 1;
                continue;
            }
            if w.geaf.geaf.is_finite() && c.geaf.is_finite() {
                let err = rel_err(c.geaf, w.geaf.geaf);
                assert!(
                    err <= t.rel,
                    "{}-{} cell {k}: GEAF {} vs reference {}, error {err:.2e}",
                    x.name(),
                    y.name(),
                    c.geaf,
                    w.geaf.geaf
                );
            }
        }
        assert!(
            excused * 50 <= designs.len(),
            "{excused} cells differ in verdict"
        );
    }
}

/// Monte Carlo 3 sigma against the CPU Monte Carlo and the analytic value.
pub fn check_montecarlo(e: &dyn Engine, trials: u64) {
    let p = Problem::new(Design::paper_initial());
    let t0 = Instant::now();
    let g = e.montecarlo(&p, trials, 11, &|_| {}).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let poses = p.region.pose_count() as f64;
    eprintln!(
        "{} montecarlo: {trials} trials x {poses} poses in {dt:.3} s ({:.3e} trial-poses/s)",
        e.name(),
        trials as f64 * poses / dt
    );
    let c = montecarlo::run(&p, trials, 11, &|_| {}).unwrap();
    assert_eq!(g.trials, trials);
    for j in 0..6 {
        let (gm, cm, a) = (
            g.three_sigma_mc[j],
            c.three_sigma_mc[j],
            g.three_sigma_analytic[j],
        );
        eprintln!("  component {j}: gpu {gm:.6e} cpu {cm:.6e} analytic {a:.6e}");
        assert!(
            rel_err(gm, cm) <= 0.01,
            "component {j}: {} {gm} vs cpu {cm}",
            e.name()
        );
        assert!(
            rel_err(gm, a) <= 0.02,
            "component {j}: {} {gm} vs analytic {a}",
            e.name()
        );
        assert!(
            rel_err(cm, a) <= 0.02,
            "component {j}: cpu {cm} vs analytic {a}"
        );
        assert!(rel_err(g.three_sigma_analytic[j], c.three_sigma_analytic[j]) <= 1e-12);
        assert!(
            rel_err(g.max_abs[j], c.max_abs[j]) <= 1e-3,
            "max_abs {j}: {} vs {}",
            g.max_abs[j],
            c.max_abs[j]
        );
    }
}

macro_rules! suite {
    ($name:ident, $engine:expr, $tol:expr, $pairs:expr, $designs:expr) => {
        mod $name {
            use super::*;

            #[test]
            fn eaf_pairs_match_the_reference() {
                let Some(e) = $engine else { return };
                check_pairs(e, $pairs, &$tol);
            }

            #[test]
            fn eaf_grid_matches_the_reference() {
                let Some(e) = $engine else { return };
                check_grid(e, 64, 500, &$tol);
            }

            #[test]
            fn geaf_and_feasibility_match_the_reference() {
                let Some(e) = $engine else { return };
                check_assess(e, $designs, &$tol);
            }

            #[test]
            fn sweep_map_cells_match_the_reference() {
                let Some(e) = $engine else { return };
                check_sweep_map(e, &$tol);
            }
        }
    };
}

suite!(
    gpu_f32,
    gpu_f32().map(|e| e as &dyn Engine),
    F32_TOL,
    1_000_000,
    3000
);
suite!(
    gpu_f64,
    gpu_f64().map(|e| e as &dyn Engine),
    F64_TOL,
    100_000,
    1000
);

#[test]
fn montecarlo_matches_cpu_and_analytic() {
    let Some(e) = gpu_f32() else { return };
    check_montecarlo(e, 100_000);
}

#[test]
fn montecarlo_does_not_depend_on_the_chunk_size() {
    let (Some(a), Some(b)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    let p = Problem::new(Design::paper_optimum());
    let trials = 5_001;
    let (_, sa) = a.montecarlo_sums(&p, trials, 99, &|_| {}).unwrap();
    let (_, sb) = b.montecarlo_sums(&p, trials, 99, &|_| {}).unwrap();
    assert_eq!(sa, sb, "same seed, different chunk sizes");
    let (_, sc) = a.montecarlo_sums(&p, trials, 99, &|_| {}).unwrap();
    assert_eq!(sa, sc, "same seed, same engine");
    let (_, sd) = a.montecarlo_sums(&p, trials, 100, &|_| {}).unwrap();
    assert_ne!(sa, sd, "another seed");
}

#[test]
fn philox_words_are_bit_identical_to_the_cpu() {
    let Some(e) = gpu_f32() else { return };
    let seed = 0xDEAD_BEEF_1234_5678u64;
    let first = u32::MAX as u64 - 1000; // crosses into the high word of the trial counter
    let n = 1_000_000usize;
    let got = e.philox_blocks(seed, first, n).unwrap();
    let blocks = hsm_gpu::gpu::layout::DRAW_BLOCKS as usize;
    let key = seed_key(seed);
    got.par_iter().enumerate().for_each(|(i, w)| {
        let trial = first + (i / blocks) as u64;
        let want = philox4x32_10(trial_counter(trial, (i % blocks) as u32), key);
        assert_eq!(
            *w,
            want,
            "block {i} (trial {trial}, draw block {})",
            i % blocks
        );
    });
}

/// The Monte Carlo draw buffer read back: the error vectors `mc_draw` writes against the CPU
/// draws of the same seed and trials. The kernel is f32 only: each Philox word becomes a
/// uniform through `unit_f32` (top 23 bits) and the ball arithmetic is f32, so
/// * against `draw_errors_f32_units` (the same uniforms, f64 arithmetic) the error is f32
///   rounding: within 1e-5 of the column's radius (an f32 ulp is 6e-8 of it; sin, cos and
///   pow(u, 1/3) on the device add a few ulp of their argument);
/// * against `draw_errors` (the f64 uniforms (x + 0.5) / 2^32, within 2^-24 of the f32 ones)
///   the error is that quantisation through the draw: within 1e-3 of the radius (the worst
///   case is cbrt near u = 0, where 2^-24 moves r u^(1/3) by up to 6.5e-4 r).
///
/// A chunked read-back (one block per chunk) is bit-identical to one chunk.
#[test]
fn montecarlo_draw_buffer_matches_the_cpu_draws() {
    use hsm_gpu::error_model::columns;
    let (Some(e), Some(small)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    let b = hsm_gpu::design::ErrorBudget::default();
    let seed = 0x0123_4567_89AB_CDEFu64;
    // Not a multiple of the block, crossing into the high word of the trial counter.
    let first = u32::MAX as u64 - 300;
    let n = 1000usize;
    let got = e.mc_draws(&b, seed, first, n).unwrap();
    assert_eq!(got.len(), n);
    let radius = |k: usize| {
        if k < columns::LINK {
            b.actuator
        } else if k < columns::PLATFORM_JOINT {
            b.link
        } else if k < columns::BASE_JOINT {
            b.platform_joint
        } else {
            b.base_joint + b.rail_alignment
        }
    };
    let (mut worst32, mut worst64) = (0.0f64, 0.0f64);
    for (i, g) in got.iter().enumerate() {
        let t = first + i as u64;
        let want32 = montecarlo::draw_errors_f32_units(&b, seed, t);
        let want64 = montecarlo::draw_errors(&b, seed, t);
        for k in 0..g.len() {
            let r = radius(k);
            let (e32, e64) = (
                (g[k] as f64 - want32[k]).abs() / r,
                (g[k] as f64 - want64[k]).abs() / r,
            );
            assert!(
                e32 <= 1e-5,
                "trial {t} column {k}: gpu {} vs cpu (f32 units) {}, {e32:.2e} of the radius",
                g[k],
                want32[k]
            );
            assert!(
                e64 <= 1e-3,
                "trial {t} column {k}: gpu {} vs cpu {}, {e64:.2e} of the radius",
                g[k],
                want64[k]
            );
            worst32 = worst32.max(e32);
            worst64 = worst64.max(e64);
        }
    }
    eprintln!(
        "mc_draw read-back: {n} trials, worst error / radius {worst32:.2e} against the f32-unit \
         draws, {worst64:.2e} against draw_errors"
    );
    assert!(worst32 > 0.0 || worst64 > 0.0, "suspiciously exact");
    let chunked = small.mc_draws(&b, seed, first, n).unwrap();
    assert!(
        got.iter()
            .zip(&chunked)
            .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)),
        "chunked draws differ"
    );
}

#[test]
fn batches_larger_than_one_binding_match_one_chunk() {
    let (Some(a), Some(b)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    assert!(b.binding_limit() <= hsm_gpu::gpu::MIN_BINDING_BYTES);
    let (designs, poses) = random_pairs(3000, 5);
    assert_eq!(
        a.eaf_pairs(&designs, &poses).unwrap(),
        b.eaf_pairs(&designs, &poses).unwrap()
    );
    let (gd, gp) = (&designs[..40], &poses[..300]);
    assert_eq!(a.eaf_grid(gd, gp).unwrap(), b.eaf_grid(gd, gp).unwrap());
    let base = Problem::new(Design::paper_initial());
    let mut r = rng(6);
    let ds: Vec<Design> = (0..300).map(|_| random_design(&mut r)).collect();
    let ga = a.assess(&base, &ds).unwrap();
    let gb = b.assess(&base, &ds).unwrap();
    for i in 0..ds.len() {
        let (x, y) = (&ga[i].geaf, &gb[i].geaf);
        assert_eq!(
            (
                x.poses,
                x.unreachable,
                x.out_of_stroke,
                x.singular,
                x.stroke_excess
            ),
            (
                y.poses,
                y.unreachable,
                y.out_of_stroke,
                y.singular,
                y.stroke_excess
            ),
            "design #{i}"
        );
        // The region is split over several chunks: the f32 partial sums group differently.
        assert!(
            x.geaf == y.geaf || rel_err(x.geaf, y.geaf) <= 1e-5,
            "design #{i}: {} vs {}",
            x.geaf,
            y.geaf
        );
        assert_eq!(ga[i].violations.len(), gb[i].violations.len());
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let Some(e) = gpu_f32() else { return };
    let d = [Design::paper_initial()];
    assert!(matches!(e.eaf_pairs(&d, &[]), Err(EngineError::Input(_))));
    let p = Problem::new(Design::paper_initial());
    assert!(matches!(
        e.montecarlo(&p, 1, 0, &|_| {}),
        Err(EngineError::Analysis(_))
    ));
    assert_eq!(e.eaf_grid(&d, &[]).unwrap(), vec![]);
    assert_eq!(e.assess(&p, &[]).unwrap(), vec![]);
    // A design without a region.
    let mut far = Design::paper_initial();
    far.l = 100.0;
    let a = e.assess(&p, &[far]).unwrap();
    assert_eq!(a, ReferenceEngine.assess(&p, &[far]).unwrap());
}

#[test]
fn software_adapters_only_with_allow_software() {
    let adapters = hsm_gpu::gpu::list_adapters();
    eprintln!("adapters: {adapters:?}");
    if !adapters.is_empty() && adapters.iter().all(|a| a.software) {
        let r = hsm_gpu::gpu::GpuEngine::new(&Default::default());
        assert!(
            matches!(r, Err(EngineError::NoAdapter(_))),
            "hardware-only request on a software-only machine"
        );
    }
    if let Some(e) = gpu_f32() {
        assert_eq!(e.name(), "gpu");
        assert_eq!(e.precision(), Precision::F32);
        assert!(!e.device().is_empty());
    }
}

#[test]
fn paper_designs_reproduce_the_reference() {
    let Some(e) = gpu_f32() else { return };
    let base = Problem::new(Design::paper_initial());
    let ds = [Design::paper_initial(), Design::paper_optimum()];
    let got = e.assess(&base, &ds).unwrap();
    let want = ReferenceEngine.assess(&base, &ds).unwrap();
    for i in 0..2 {
        assert_eq!(got[i].feasible(), want[i].feasible());
        let err = rel_err(got[i].geaf.geaf, want[i].geaf.geaf);
        eprintln!(
            "paper design {i}: geaf {} vs {} (error {err:.2e}), kernel {:?} s",
            got[i].geaf.geaf,
            want[i].geaf.geaf,
            e.last_kernel_seconds()
        );
        assert!(err <= 1e-4);
    }
    if let Some(e64) = gpu_f64() {
        let got = e64.assess(&base, &ds).unwrap();
        for i in 0..2 {
            assert!(rel_err(got[i].geaf.geaf, want[i].geaf.geaf) <= 1e-9);
        }
    }
}

/// Warm throughput figures (not a check): `cargo test --test gpu -- --ignored --nocapture`.
#[test]
#[ignore]
fn throughput_figures() {
    let Some(e) = gpu_f32() else { return };
    let (designs, _) = random_pairs(2000, 7);
    let (_, poses) = random_pairs(243, 8);
    e.eaf_grid(&designs[..10], &poses).unwrap(); // compile and warm up
    let t0 = Instant::now();
    let v = e.eaf_grid(&designs, &poses).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "eaf_grid f32: {} EAF in {dt:.3} s = {:.3e} EAF/s (wall, upload and readback included); kernel {:?} s",
        v.len(),
        v.len() as f64 / dt,
        e.last_kernel_seconds()
    );
    let base = Problem::new(Design::paper_initial());
    e.assess(&base, &designs[..10]).unwrap();
    let t0 = Instant::now();
    e.assess(&base, &designs).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "assess f32: {} designs x 243 poses in {dt:.3} s = {:.3e} EAF/s; kernel {:?} s",
        designs.len(),
        designs.len() as f64 * 243.0 / dt,
        e.last_kernel_seconds()
    );
    let p = Problem::new(Design::paper_initial());
    e.montecarlo(&p, 1000, 1, &|_| {}).unwrap();
    let t0 = Instant::now();
    e.montecarlo(&p, 100_000, 1, &|_| {}).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    eprintln!(
        "montecarlo: 1e5 trials x 243 poses in {dt:.3} s = {:.3e} trial-poses/s; kernel {:?} s",
        1e5 * 243.0 / dt,
        e.last_kernel_seconds()
    );
    if let Some(e64) = gpu_f64() {
        e64.eaf_grid(&designs[..10], &poses).unwrap();
        let t0 = Instant::now();
        let v = e64.eaf_grid(&designs, &poses).unwrap();
        let dt = t0.elapsed().as_secs_f64();
        eprintln!(
            "eaf_grid f64: {:.3e} EAF/s; kernel {:?} s",
            v.len() as f64 / dt,
            e64.last_kernel_seconds()
        );
    }
}

/// The optimiser on the f32 GPU engine: its optimum lies on the stroke limit, where f32 and f64
/// verdicts can differ, so the result is polished in f64 and must be feasible for the reference.
#[test]
fn optimiser_on_the_f32_engine_returns_a_reference_feasible_optimum() {
    let Some(e) = gpu_f32() else { return };
    let start = Problem::new(Design::paper_initial());
    let opts = hsm_gpu::optimise::OptimiseOptions {
        seed: 2,
        ..Default::default()
    };
    let r =
        hsm_gpu::optimise::optimise(&start, e, &hsm_gpu::fast::FastEngine::new(), &opts, |_| {})
            .unwrap();
    let check = assess_reference(&r.best, EafMethod::Svd);
    assert!(check.feasible(), "{:?}", check.violations);
    assert!(r.geaf <= 3.92e-8, "GEAF {:e}", r.geaf);
}
