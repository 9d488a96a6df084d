//! The GPU engine against the f64 reference, on whatever adapter wgpu finds (lavapipe in CI).
//! A libtest-mimic harness: without an adapter (or without f64 shaders, for the f64 checks)
//! each test that needs one shows as `ignored` in the summary, unless HSM_GPU_REQUIRE=1, when a
//! missing adapter fails.
//!
//! The checks are written once over `&dyn Engine` (`suite`) and run for GPU f32 and f64 (and
//! can run for any other engine with the tolerances of its precision).

mod common;

use common::conformance::*;
use common::*;
use hsm_engines::engine::{assess_reference, Engine, Precision, ReferenceEngine};
use hsm_model::accuracy::EafMethod;
use hsm_model::design::{Design, Problem};
use hsm_model::error::EngineError;
use hsm_model::montecarlo;
use hsm_model::philox::{philox4x32_10, seed_key, trial_counter};
use libtest_mimic::{Arguments, Trial};
use rayon::prelude::*;
use std::time::Instant;

macro_rules! suite {
    ($name:ident, $engine:expr, $tol:expr, $pairs:expr, $designs:expr) => {
        mod $name {
            use super::*;

            pub fn eaf_pairs_match_the_reference() {
                let Some(e) = $engine else { return };
                check_pairs(e, $pairs, &$tol);
            }

            pub fn eaf_grid_matches_the_reference() {
                let Some(e) = $engine else { return };
                check_grid(e, 64, 500, &$tol);
            }

            pub fn geaf_and_feasibility_match_the_reference() {
                let Some(e) = $engine else { return };
                check_assess(e, $designs, &$tol);
            }

            pub fn sweep_map_cells_match_the_reference() {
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

fn montecarlo_matches_cpu_and_analytic() {
    let Some(e) = gpu_f32() else { return };
    check_montecarlo(e, 100_000);
}

fn montecarlo_does_not_depend_on_the_chunk_size() {
    let (Some(a), Some(b)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    let p = Problem::new(Design::paper_optimum());
    let trials = 5_001;
    let (_, sa) = a.montecarlo_sums(&p, trials, 99, &|_| {}).unwrap();
    let (_, sb) = b.montecarlo_sums(&p, trials, 99, &|_| {}).unwrap();
    assert_eq!(sa, sb, "same seed, different chunk sizes");
    // Chunks of 100 blocks cut the merge's groups of 64 (469 blocks: 8 groups, 5 chunks).
    let Some(m) = gpu_mid_chunks() else { return };
    let many = 30_001;
    let (_, ma) = a.montecarlo_sums(&p, many, 7, &|_| {}).unwrap();
    let (_, mb) = m.montecarlo_sums(&p, many, 7, &|_| {}).unwrap();
    assert_eq!(ma, mb, "groups cut by chunk boundaries");
    let (_, mc) = b.montecarlo_sums(&p, many, 7, &|_| {}).unwrap();
    assert_eq!(ma, mc, "one block per chunk");
    let (_, sc) = a.montecarlo_sums(&p, trials, 99, &|_| {}).unwrap();
    assert_eq!(sa, sc, "same seed, same engine");
    let (_, sd) = a.montecarlo_sums(&p, trials, 100, &|_| {}).unwrap();
    assert_ne!(sa, sd, "another seed");
}

/// The exact Monte Carlo's double-buffered chunks (6400 trials each) fold to the same report
/// as one chunk.
fn exact_montecarlo_does_not_depend_on_the_chunk_size() {
    let (Some(a), Some(m)) = (gpu_f32(), gpu_mid_chunks()) else {
        return;
    };
    let mut p = Problem::new(Design::paper_optimum());
    // One orientation: the 9 positions of the region.
    p.region.levels = 1;
    let trials = 13_001;
    let ra = a.montecarlo_exact(&p, trials, 3, 1.0, &|_| {}).unwrap();
    let rm = m.montecarlo_exact(&p, trials, 3, 1.0, &|_| {}).unwrap();
    assert_eq!(
        format!("{ra:?}"),
        format!("{rm:?}"),
        "three chunks against one"
    );
    let rs = a.montecarlo_exact(&p, trials, 4, 1.0, &|_| {}).unwrap();
    assert_ne!(format!("{ra:?}"), format!("{rs:?}"), "another seed");
}

fn philox_words_are_bit_identical_to_the_cpu() {
    let Some(e) = gpu_f32() else { return };
    let seed = 0xDEAD_BEEF_1234_5678u64;
    let first = u32::MAX as u64 - 1000; // crosses into the high word of the trial counter
    let n = 1_000_000usize;
    let got = e.philox_blocks(seed, first, n).unwrap();
    let blocks = hsm_engines::gpu::layout::DRAW_BLOCKS as usize;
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
fn montecarlo_draw_buffer_matches_the_cpu_draws() {
    use hsm_model::error_model::columns;
    let (Some(e), Some(small)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    let b = hsm_model::design::ErrorBudget::default();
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

fn batches_larger_than_one_binding_match_one_chunk() {
    let (Some(a), Some(b)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    assert!(b.binding_limit() <= hsm_engines::gpu::MIN_BINDING_BYTES);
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

fn software_adapters_only_with_allow_software() {
    let adapters = hsm_engines::gpu::list_adapters();
    eprintln!("adapters: {adapters:?}");
    if !adapters.is_empty() && adapters.iter().all(|a| a.software) {
        let r = hsm_engines::gpu::GpuEngine::new(&Default::default());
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
fn optimiser_on_the_f32_engine_returns_a_reference_feasible_optimum() {
    let Some(e) = gpu_f32() else { return };
    let start = Problem::new(Design::paper_initial());
    let opts = hsm_jobs::optimise::OptimiseOptions {
        seed: 2,
        ..Default::default()
    };
    let r = hsm_jobs::optimise::optimise(
        &start,
        e,
        &hsm_engines::fast::FastEngine::new(),
        &opts,
        |_| {},
    )
    .unwrap();
    let check = assess_reference(&r.best, EafMethod::Svd);
    assert!(check.feasible(), "{:?}", check.violations);
    assert!(r.geaf <= 3.92e-8, "GEAF {:e}", r.geaf);
}

/// The device's region link clearances (link to rail, link to link: distance, chains, pose)
/// equal the reference `region_link_clearance` (f64: 1e-9 mm, f32: 1e-2 mm) on random designs
/// and the paper designs, and the census counts equal the reference's.
fn device_link_clearances_match_the_reference() {
    use hsm_model::collision::region_link_clearance;
    let mut r = rng(21);
    let mut designs: Vec<Design> = (0..150).map(|_| random_design(&mut r)).collect();
    designs.push(Design::paper_initial());
    designs.push(Design::paper_optimum());
    let base = Problem::new(Design::paper_initial());
    let want: Vec<_> = designs
        .par_iter()
        .map(|d| {
            region_of(d).map(|reg| {
                region_link_clearance(&hsm_model::geometry::Geometry::from_design(d), &reg)
            })
        })
        .collect();
    for (e, tol) in [(gpu_f32(), 1e-2), (gpu_f64(), 1e-9)] {
        let Some(e) = e else { continue };
        let got = e.region_census(&base, &designs).unwrap();
        let mut measured = 0;
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g.is_some(), w.is_some(), "design #{i}: region");
            let (Some((census, g)), Some(w)) = (g, w) else {
                continue;
            };
            assert_eq!(g.unreachable, w.unreachable, "design #{i}");
            assert_eq!(census.unreachable, w.unreachable, "design #{i}");
            for (what, gc, gp, wc, wp) in [
                (
                    "link-rail",
                    g.link_rail,
                    g.link_rail_pose,
                    w.link_rail,
                    w.link_rail_pose,
                ),
                (
                    "link-link",
                    g.link_link,
                    g.link_link_pose,
                    w.link_link,
                    w.link_link_pose,
                ),
            ] {
                if wc.distance.is_infinite() {
                    assert!(gc.distance.is_infinite(), "design #{i} {what}: {gc:?}");
                    continue;
                }
                measured += 1;
                let err = (gc.distance - wc.distance).abs();
                assert!(
                    err <= tol,
                    "{} design #{i} {what}: {gc:?} at pose {gp} vs reference {wc:?} at {wp} \
                     (error {err:.2e})",
                    e.device()
                );
                // Symmetric designs tie at several poses and pairs: the device may name another
                // pair or pose at the same distance (printed, not an error).
                if err <= tol && (gc.first, gc.second, gp) != (wc.first, wc.second, wp) {
                    eprintln!("design #{i} {what}: a near tie, {gc:?}@{gp} vs {wc:?}@{wp}");
                }
            }
        }
        eprintln!("{}: {measured} region clearances match", e.device());
        assert!(
            measured >= 100,
            "too few designs with a reachable region ({measured})"
        );
    }
}

/// Undecided poses (verdict left to the host) occur in a test workload and are resolved: the
/// host path ran, and the results equal the reference (the census as a whole, the samples).
fn undecided_poses_are_resolved_on_the_host() {
    for (e, tol) in [(gpu_f32(), F32_TOL), (gpu_f64(), F64_TOL)] {
        let Some(e) = e else { continue };
        let (designs, poses) = random_pairs(50_000, 31);
        let h0 = hsm_engines::gpu::host_resolved();
        let got = e.eaf_pairs(&designs, &poses).unwrap();
        let h1 = hsm_engines::gpu::host_resolved();
        let n = h1.eaf_samples - h0.eaf_samples;
        eprintln!("{}: {n} of 50000 samples resolved on the host", e.device());
        assert!(n > 0, "no undecided sample in 50000 random pairs");
        let want = reference_pairs(&designs, &poses);
        compare_samples("undecided pairs", &designs, &poses, &got, &want, &tol);
        let mut r = rng(32);
        let ds: Vec<Design> = (0..200).map(|_| random_design(&mut r)).collect();
        let base = Problem::new(Design::paper_initial());
        let h0 = hsm_engines::gpu::host_resolved();
        let got = e.assess(&base, &ds).unwrap();
        let h1 = hsm_engines::gpu::host_resolved();
        let n = h1.census_poses - h0.census_poses;
        eprintln!("{}: {n} census poses resolved on the host", e.device());
        assert!(n > 0, "no undecided census pose over 200 random designs");
        let want: Vec<_> = ds
            .par_iter()
            .map(|d| assess_reference(&base.with_design(*d), EafMethod::Determinant))
            .collect();
        let excused = compare_assessments(
            "undecided census",
            &ds,
            &got,
            &want,
            base.limits.link_clearance,
            &tol,
        );
        assert!(excused * 50 <= ds.len());
    }
}

/// The designs the device generates from a level table (a grid over all six variables,
/// corners included, and a list of random designs) against the host's: the geometry of
/// `Geometry::from_design`, the region centre of `z_limits` / `centre_height`, the platform
/// length, and the static verdicts of `static_violations` (with their values) wherever the
/// device decides them; the few designs it leaves to the host are counted.
fn check_generated_designs(e: &hsm_engines::gpu::GpuEngine, tol: f64) {
    use hsm_engines::engine::LevelTable;
    use hsm_engines::gpu::layout::{self, GEN_HAS_REGION, GEN_REGION_UNSURE, GEN_STATIC_HOST};
    use hsm_model::constraints::static_violations;
    use hsm_model::design::{Bounds, Var};
    use hsm_model::geometry::Geometry;
    let base = Problem::new(Design::paper_initial());
    let b = Bounds::default();
    let grid = LevelTable::grid(
        base.design,
        Var::ALL
            .iter()
            .map(|&v| {
                let [lo, hi] = b.of(v);
                (v, hsm_jobs::sweep::levels(lo, hi, 4))
            })
            .collect(),
    );
    let mut r = rng(8);
    let values: Vec<[f64; 6]> = (0..2000)
        .map(|_| random_design(&mut r).free_vector())
        .collect();
    let list = LevelTable::list(base.design, &values);
    for (what, table) in [("grid", grid), ("list", list)] {
        let n = table.len();
        let got = e.generated_designs(&base, &table, 0..n).unwrap();
        assert_eq!(got.len() as u64, n);
        let (mut host_statics, mut host_region, mut with_region, mut violated) = (0, 0, 0, 0);
        for (k, (dd, st)) in got.iter().enumerate() {
            let d = table.design(k as u64);
            let g = Geometry::from_design(&d);
            let scale = d.r_a + d.lambda_max;
            let close = |x: f64, y: f64, name: &str| {
                assert!(
                    (x - y).abs() <= tol * scale,
                    "{what} design {k} {d:?}: {name} {x} vs host {y}"
                );
            };
            for i in 0..6 {
                for c in 0..3 {
                    close(dd.geometry.a0[i][c], g.a0[i][c], "a0");
                    close(dd.geometry.a[i][c] * scale, g.a[i][c] * scale, "a");
                    close(dd.geometry.bp[i][c], g.bp[i][c], "bp");
                }
                close(dd.geometry.l[i], g.l[i], "l");
            }
            close(dd.geometry.lambda_max, g.lambda_max, "lambda_max");
            close(
                dd.platform_length,
                layout::platform_length(&g),
                "platform length",
            );
            if st.flags & GEN_REGION_UNSURE != 0 {
                host_region += 1;
                assert!(
                    !dd.region,
                    "{what} design {k}: an open region is not measured"
                );
                continue;
            }
            let z = g.z_limits();
            assert_eq!(
                st.flags & GEN_HAS_REGION != 0,
                z.is_some(),
                "{what} design {k} {d:?}: region"
            );
            assert_eq!(dd.region, z.is_some());
            if let Some(z) = z {
                with_region += 1;
                // The centre height carries the rounding of a square root of l^2 - |q_xy|^2.
                let want = hsm_model::region::centre_height(z, &base.region);
                assert!(
                    (dd.centre_z - want).abs() <= 100.0 * tol * scale,
                    "{what} design {k}: centre {} vs host {want}",
                    dd.centre_z
                );
            }
            if st.flags & GEN_STATIC_HOST != 0 {
                host_statics += 1;
                continue;
            }
            let host = static_violations(&base.with_design(d), &g);
            violated += usize::from(!host.is_empty());
            let names: Vec<String> = host.iter().map(|v| v.name()).collect();
            let mut dev = Vec::new();
            if st.flags & layout::GEN_ARCH != 0 {
                dev.push("architecture_singularity".to_string());
            }
            for bit in [layout::GEN_PAIR, layout::GEN_BETWEEN] {
                if st.flags & bit != 0 {
                    dev.push("joint_spacing".to_string());
                }
            }
            if st.flags & layout::GEN_GAP != 0 {
                dev.push("actuator_spacing".to_string());
            }
            assert_eq!(dev, names, "{what} design {k} {d:?}: static verdicts");
            close(st.r0, g.r0(), "R_0");
            let (pair, between) = hsm_model::constraints::joint_chords(&d);
            close(st.pair, pair, "pair chord");
            close(st.between, between, "between-pairs chord");
            let gap = hsm_model::collision::actuator_spacing(&g);
            close(st.gap, gap.distance, "rail gap");
        }
        eprintln!(
            "{what}: {n} designs, {with_region} with a region, {violated} violating a static \
             constraint, left to the host: {host_statics} static, {host_region} region"
        );
        assert!(
            with_region > 0 && violated > 0,
            "{what}: both kinds of design"
        );
        assert!(
            (host_statics + host_region) * 100 <= n as usize,
            "{what}: the device decides all but a few"
        );
    }
}

/// `bench --check`'s f32 comparison on the first 2,143 bench designs: GPU f32 against the fast
/// CPU engine, every design within 1e-3 of its GEAF but those excused by their conditioning,
/// and one of them (design 2142, two poses at kappa 2.3e4) really beyond 1e-3: f32 rounding,
/// which the check must not call a fault (it did before, failing `scripts/gpu-bench.sh` at
/// its 5,000 check designs).
fn f32_geaf_agrees_up_to_each_designs_conditioning() {
    use hsm_jobs::bench::{agreement_within, random_designs, F32_UNIT_ROUNDOFF, SEED};
    let Some(e) = gpu_f32() else { return };
    let base = Problem::new(Design::paper_initial());
    let designs = random_designs(&base, 2143, SEED);
    let cpu = hsm_engines::fast::FastEngine::new()
        .assess(&base, &designs)
        .unwrap();
    let gpu = e.assess(&base, &designs).unwrap();
    let g = agreement_within(&base, &designs, &gpu, &cpu, 1e-3, F32_UNIT_ROUNDOFF);
    eprintln!("f32 against the fast CPU engine: {g:?}");
    assert!(g.geaf_agrees(), "{g:?}");
    assert!(
        g.beyond_tolerance >= 1 && g.max_rel_geaf_error > 1e-3,
        "design 2142 beyond 1e-3 in f32: {g:?}"
    );
    assert_eq!(g.verdict_mismatches + g.finiteness_mismatches, 0, "{g:?}");
}

fn generated_designs_equal_host_built_ones() {
    if let Some(e) = gpu_f32() {
        check_generated_designs(e, 1e-5);
    }
    if let Some(e) = gpu_f64() {
        check_generated_designs(e, 1e-12);
    }
}

/// A level table assessed in small chunks (the grid digits carried across chunk boundaries)
/// gives what one chunk gives, and what `assess` gives on the same designs up to the f32
/// rounding of the device-built geometry.
/// A full grid reduced on the device (`summarise_levels`) against the same engine's
/// per-design path folded on the host: every count, per-level minimum and best design bit for
/// bit, the level sums within the device's rounding; from a tile-aligned start and from one
/// inside a tile, and on the engine forced to small bindings.
fn full_grid_reduced_on_the_device_matches_the_per_design_path() {
    use hsm_engines::engine::summarise_assessed;
    let engines: Vec<(&'static hsm_engines::gpu::GpuEngine, f64)> = [
        (gpu_f32(), 2e-6),
        (gpu_f64(), 1e-12),
        (gpu_small_chunks(), 2e-6),
    ]
    .into_iter()
    .filter_map(|(e, tol)| e.map(|e| (e, tol)))
    .collect();
    let mut base = Problem::new(Design::paper_optimum());
    let levels = hsm_jobs::sweep::full_levels(&base, 3);
    let table = hsm_jobs::sweep::grid::full_table(&base.design, &levels);
    for (e, tol) in engines {
        for (range, top, clearance) in [
            (0..729u64, 20usize, 50.0),
            (100..650, 7, 50.0),
            (5..6, 3, 50.0),
            // A clearance limit that many of the grid's designs violate.
            (0..729, 5, 150.0),
        ] {
            base.limits.link_clearance = clearance;
            let before = hsm_engines::gpu::host_resolved();
            let dev = e
                .summarise_levels(&base, &table, range.clone(), top)
                .unwrap();
            let after = hsm_engines::gpu::host_resolved();
            let host = summarise_assessed(e, &base, &table, range.clone(), top).unwrap();
            let what = format!("{} {:?} {range:?}", e.device(), e.precision());
            eprintln!("{what}: violations {:?}", host.violations);
            assert_eq!(dev.evaluated, range.end - range.start, "{what}");
            assert_eq!(
                (dev.evaluated, dev.feasible, dev.violations),
                (host.evaluated, host.feasible, host.violations),
                "{what}"
            );
            assert_eq!(dev.best(), host.best(), "{what}: best designs");
            for v in 0..6 {
                for (l, (a, b)) in dev.levels[v].iter().zip(&host.levels[v]).enumerate() {
                    assert_eq!(
                        (a.evaluated, a.feasible, a.min.to_bits()),
                        (b.evaluated, b.feasible, b.min.to_bits()),
                        "{what}: variable {v} level {l}"
                    );
                    let (x, y) = (a.sum.to_f64(), b.sum.to_f64());
                    assert!(
                        x == y || rel_err(x, y) <= tol,
                        "{what}: variable {v} level {l} sum {x} against {y}"
                    );
                }
            }
            if range.end - range.start > 500 {
                assert!(
                    dev.feasible > 10 && dev.feasible < dev.evaluated,
                    "{what}: a mix"
                );
            }
            // The device reduced (on the small-binding engine the tiles may not fit: it folds
            // assessments, which the comparison above covers too).
            let tiles = after.reduced_tiles - before.reduced_tiles;
            let left = after.reduce_host_designs - before.reduce_host_designs;
            eprintln!("{what}: {tiles} tiles reduced, {left} designs left to the host");
            // (The counters are the process's: tests running beside this one add to them.)
            if !std::ptr::eq(e, gpu_small_chunks().unwrap()) {
                let want = (range.end - range.start).div_ceil(256);
                assert!(
                    tiles as u64 >= want,
                    "{what}: {tiles} tiles, {want} expected"
                );
            }
        }
    }
}

/// A link clearance limit set 1e-9 (relative) above and below the design's f64 clearance: every
/// GPU path (host-built designs, designs generated on the device, the full grid's reduction)
/// gives the reference's link verdict, which the device's f32 distances alone cannot.
fn link_verdicts_at_the_limit_are_the_hosts() {
    use hsm_engines::engine::LevelTable;
    use hsm_model::collision::region_link_clearance;
    use hsm_model::constraints::ConstraintKind;
    use hsm_model::design::Var;
    use hsm_model::geometry::Geometry;
    use hsm_model::region::Region;
    let d = Design::paper_optimum();
    let g = Geometry::from_design(&d);
    let mut p = Problem::new(d);
    let c = region_link_clearance(&g, &Region::new(&g, &p.region).unwrap());
    let clearance = c.link_rail.distance.min(c.link_link.distance);
    let code = ConstraintKind::LinkInterference.code();
    let table = LevelTable::grid(d, vec![(Var::H, vec![d.h])]);
    let engines = [gpu_f32(), gpu_f64()];
    for e in engines.into_iter().flatten() {
        for delta in [1e-9, -1e-9] {
            p.limits.link_clearance = clearance * (1.0 + delta);
            let want = assess_reference(&p, EafMethod::Determinant);
            let want_link = want.violations.iter().any(|v| v.kind().code() == code);
            assert_eq!(want_link, delta > 0.0, "the reference at {delta:+e}");
            let before = hsm_engines::gpu::host_resolved().link_designs;
            let built = &e.assess(&p, &[d]).unwrap()[0];
            let generated = &e.assess_levels(&p, &table, 0..1).unwrap()[0];
            let reduced = e.summarise_levels(&p, &table, 0..1, 1).unwrap();
            let what = format!("{:?} at {delta:+e}", e.precision());
            for a in [built, generated] {
                let names: Vec<String> = a.violations.iter().map(|v| v.name()).collect();
                let wanted: Vec<String> = want.violations.iter().map(|v| v.name()).collect();
                assert_eq!(names, wanted, "{what}");
            }
            assert_eq!(
                reduced.violations[code],
                u64::from(want_link),
                "{what}: reduced"
            );
            assert_eq!(reduced.feasible, u64::from(!want_link), "{what}: reduced");
            let measured = hsm_engines::gpu::host_resolved().link_designs - before;
            assert!(
                measured >= 2,
                "{what}: the host measured the links ({measured})"
            );
        }
    }
}

/// The stroke limit set 1e-9 (relative) above and below the largest slider travel of a region
/// pose, and the lower stroke end at the smallest: the GPU's status of the pose (EAF kernels
/// and census) is the f64 reference's, which the device's f32 travel alone cannot give.
fn stroke_verdicts_at_the_limit_are_the_hosts() {
    use hsm_model::accuracy::{eaf, PoseStatus};
    use hsm_model::geometry::Geometry;
    use hsm_model::kinematics::inverse;
    use hsm_model::region::Region;
    let base = Design::paper_optimum();
    let g0 = Geometry::from_design(&base);
    let region = Region::new(&g0, &Problem::new(base).region).unwrap();
    let pose = region.poses[region.poses.len() / 3];
    let lambda = inverse(&g0, &pose).unwrap().lambda;
    let top = lambda.iter().cloned().fold(f64::MIN, f64::max);
    let engines = [gpu_f32(), gpu_f64()];
    for e in engines.into_iter().flatten() {
        for delta in [1e-9, -1e-9] {
            let mut d = base;
            d.lambda_max = top * (1.0 + delta);
            let g = Geometry::from_design(&d);
            let want = eaf(&g, &pose, EafMethod::Determinant).status;
            let in_stroke = delta > 0.0;
            assert_eq!(
                want == PoseStatus::Ok,
                in_stroke,
                "the reference at {delta:+e}"
            );
            let got = e.eaf_pairs(&[d], &[pose]).unwrap()[0].status;
            assert_eq!(got, want, "{:?} at {delta:+e}", e.precision());
        }
    }
}

fn level_tables_in_small_chunks_match_one_chunk() {
    let (Some(a), Some(b)) = (gpu_f32(), gpu_small_chunks()) else {
        return;
    };
    use hsm_engines::engine::LevelTable;
    use hsm_model::design::{Bounds, Var};
    let base = Problem::new(Design::paper_initial());
    let bounds = Bounds::default();
    let axis = |v: Var, k: usize| {
        let [lo, hi] = bounds.of(v);
        (v, hsm_jobs::sweep::levels(lo, hi, k))
    };
    let table = LevelTable::grid(
        base.design,
        vec![
            axis(Var::RB, 3),
            axis(Var::L, 9),
            axis(Var::Psi, 5),
            axis(Var::H, 7),
        ],
    );
    let n = table.len();
    let whole = a.assess_levels(&base, &table, 0..n).unwrap();
    let small = b.assess_levels(&base, &table, 0..n).unwrap();
    let designs = table.designs(0..n).unwrap();
    let host = a.assess(&base, &designs).unwrap();
    let mut differ = 0;
    for k in 0..n as usize {
        let (x, y) = (&whole[k], &small[k]);
        let names = |a: &hsm_engines::engine::Assessment| -> Vec<String> {
            a.violations.iter().map(|v| v.name()).collect()
        };
        assert_eq!(names(x), names(y), "design {k}");
        assert_eq!(
            (x.geaf.unreachable, x.geaf.out_of_stroke, x.geaf.singular),
            (y.geaf.unreachable, y.geaf.out_of_stroke, y.geaf.singular),
            "design {k}"
        );
        assert!(x.geaf.geaf == y.geaf.geaf || rel_err(x.geaf.geaf, y.geaf.geaf) <= 1e-5);
        differ += usize::from(names(x) != names(&host[k]));
    }
    assert!(
        differ * 100 <= n as usize,
        "{differ} verdicts differ from assess"
    );
}

/// Which engine a test needs: it is ignored when that engine is missing.
/// The workspace kernel (`position_statuses`, `accurate_positions`): the statuses of both paper
/// designs at two orientations on odd grids over their workspace boxes equal the fast CPU's
/// (its status kernel) point by point, on the f32 and f64 engines and on an f32 engine forced
/// to several chunks; on a smaller grid they equal the reference engine's too. At a limit that
/// cuts the workspace (the median 3 sigma of its points) the accurate bits equal the f64 host
/// verdict point by point, and the host decided some points and some accuracy verdicts (the open bands ran).
fn workspace_census_equals_the_f64_engines() {
    use hsm_engines::engine::PositionGrid;
    use hsm_engines::fast::FastEngine;
    use hsm_jobs::workspace::bounds::workspace_box;
    use hsm_model::accuracy::PoseStatus;
    use hsm_model::design::ErrorBudget;
    use hsm_model::geometry::Geometry;
    use hsm_model::math::{rotation_xyz, Vec3};
    use hsm_model::position_error::PositionAccuracy;
    let engines: Vec<(&str, &hsm_engines::gpu::GpuEngine)> = [
        ("f32", gpu_f32()),
        ("f64", gpu_f64()),
        ("f32 small chunks", gpu_small_chunks()),
    ]
    .into_iter()
    .filter_map(|(n, e)| e.map(|e| (n, e)))
    .collect();
    let fast = FastEngine::new();
    let model = PositionAccuracy::new(&ErrorBudget::default());
    let h0 = hsm_engines::gpu::host_resolved();
    for d in [Design::paper_initial(), Design::paper_optimum()] {
        let g = Geometry::from_design(&d);
        for deg in [[0.0, 0.0, 0.0], [-15.0f64, 10.0, 30.0]] {
            let angles = Vec3::from_fn(|k, _| deg[k].to_radians());
            let b = workspace_box(&g, &rotation_xyz(angles.x, angles.y, angles.z));
            let grid_of = |n: [usize; 3], first: [usize; 3]| PositionGrid {
                lo: b.lo,
                step: std::array::from_fn(|k| (b.hi[k] - b.lo[k]) / (n[k] + first[k]) as f64),
                first,
                n,
            };
            // 100 793 points: four chunks of the small-chunk engine.
            let grid = grid_of([53, 47, 41], [1, 2, 3]);
            // The limit: the median 3 sigma over the inside points (f64), which cuts the
            // workspace in half and puts a point exactly at the limit.
            let r = rotation_xyz(angles.x, angles.y, angles.z);
            let statuses = fast.position_statuses(&d, &angles, &grid).unwrap();
            let mut errors: Vec<f64> = (0..grid.len())
                .filter(|&k| statuses[k] == PoseStatus::Ok)
                .filter_map(|k| {
                    let frame = hsm_model::kinematics::Frame {
                        position: grid.point(k),
                        rotation: r,
                    };
                    model.max_three_sigma(&g, &frame)
                })
                .collect();
            errors.sort_by(f64::total_cmp);
            let limit = errors[errors.len() / 2];
            let want = fast
                .accurate_positions(&d, &angles, &grid, &model, limit)
                .unwrap();
            assert!(want.iter().map(|w| w.0).eq(statuses.iter().copied()));
            for s in [
                PoseStatus::Ok,
                PoseStatus::OutOfStroke,
                PoseStatus::Unreachable,
            ] {
                assert!(statuses.contains(&s), "{deg:?}: no {s:?} point");
            }
            let inside = statuses.iter().filter(|s| **s == PoseStatus::Ok).count();
            let accurate = want.iter().filter(|w| w.1).count();
            assert!(
                accurate > 0 && accurate < inside,
                "{deg:?}: {accurate} of {inside} inside points accurate: the limit must cut"
            );
            let small = grid_of([15, 13, 11], [0, 0, 0]);
            let reference = ReferenceEngine
                .position_statuses(&d, &angles, &small)
                .unwrap();
            for (name, e) in &engines {
                let t = Instant::now();
                let c0 = hsm_engines::gpu::host_resolved();
                let got = e.position_statuses(&d, &angles, &grid).unwrap();
                let secs = t.elapsed().as_secs_f64();
                let open = hsm_engines::gpu::host_resolved().workspace_points - c0.workspace_points;
                for (k, (a, w)) in got.iter().zip(&statuses).enumerate() {
                    assert_eq!(a, w, "{name} {deg:?} point {k} at {:?}", grid.point(k));
                }
                assert_eq!(got.len(), statuses.len());
                let c0 = hsm_engines::gpu::host_resolved();
                let got = e
                    .accurate_positions(&d, &angles, &grid, &model, limit)
                    .unwrap();
                let c1 = hsm_engines::gpu::host_resolved();
                let open_acc = c1.workspace_accuracy - c0.workspace_accuracy;
                assert_eq!(got.len(), want.len());
                for (k, (a, w)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(a, w, "{name} {deg:?} point {k} at {:?}", grid.point(k));
                }
                assert_eq!(
                    e.position_statuses(&d, &angles, &small).unwrap(),
                    reference,
                    "{name} {deg:?}: the reference engine's statuses"
                );
                eprintln!(
                    "{name} {deg:?}: {} points ({inside} inside, {accurate} within {limit:.2} um) equal, \
                     statuses in {secs:.3} s ({open} decided on the host, {open_acc} accuracy \
                     verdicts)",
                    grid.len()
                );
            }
        }
    }
    let h1 = hsm_engines::gpu::host_resolved();
    let (points, verdicts) = (
        h1.workspace_points - h0.workspace_points,
        h1.workspace_accuracy - h0.workspace_accuracy,
    );
    eprintln!("host decided {points} statuses and {verdicts} accuracy verdicts");
    assert!(points > 0 && verdicts > 0, "{points} {verdicts}");
}

#[derive(Clone, Copy)]
enum Needs {
    F32,
    F64,
    Nothing,
}

fn available(needs: Needs) -> bool {
    match needs {
        Needs::F32 => gpu_f32().is_some(),
        Needs::F64 => gpu_f64().is_some(),
        Needs::Nothing => true,
    }
}

/// (name, test, needs, ignored unless asked for with --ignored)
type Case = (&'static str, fn(), Needs, bool);

/// The device's column volumes (`room_columns`, one dispatch for the population) against the
/// host's f64 kernel: the paper's designs, the GEAF optimum and 60 random designs, with links
/// clear (50 mm) and interfering (100 mm); f64 to 1e-9 of the volume, f32 to 2e-3 (f32 roots
/// and distances move the link rule's verdict at a few cells; the volumes are continuous).
fn room_volumes_match_the_host(gpu: &'static hsm_engines::gpu::GpuEngine, tol: f64) {
    use hsm_model::room::{column_volume, VolumeSpec};
    let mut rng = common::rng(91);
    let mut designs = vec![Design::paper_initial(), Design::paper_optimum()];
    designs.extend((0..60).map(|_| common::random_design(&mut rng)));
    let pa = hsm_model::position_error::PositionAccuracy::new(&Default::default());
    let (mut nonzero, mut interfering) = (0, 0);
    for (clearance, columns) in [(50.0, 32), (100.0, 24)] {
        let spec = VolumeSpec {
            columns,
            link_clearance: clearance,
            max_error_um: None,
        };
        let got = gpu.volumes(&designs, &spec, &pa).unwrap();
        for (d, g) in designs.iter().zip(&got) {
            let want = column_volume(d, &spec, None);
            let scale = want.volume_mm3.max(1e3);
            assert!(
                (g.volume_mm3 - want.volume_mm3).abs() <= tol * scale,
                "{d:?} {clearance}: {g:?} against {want:?}"
            );
            assert!(
                (g.volume_collision_free_mm3 - want.volume_collision_free_mm3).abs() <= tol * scale,
                "{d:?} {clearance}: {g:?} against {want:?}"
            );
            nonzero += (want.volume_collision_free_mm3 > 0.0) as usize;
            interfering += (want.volume_collision_free_mm3 < 0.999 * want.volume_mm3) as usize;
        }
    }
    assert!(nonzero > 20, "{nonzero} designs with room");
    assert!(
        interfering > 3,
        "{interfering} designs whose links interfere"
    );
}

fn room_volumes_f32() {
    let Some(gpu) = common::gpu_f32() else { return };
    room_volumes_match_the_host(gpu, 2e-3);
}

fn room_volumes_f64() {
    let Some(gpu) = common::gpu_f64() else { return };
    room_volumes_match_the_host(gpu, 1e-9);
}

fn main() -> std::process::ExitCode {
    let args = Arguments::from_args();
    let tests: Vec<Case> = vec![
        (
            "gpu_f32::room_volumes_match_the_host",
            room_volumes_f32,
            Needs::F32,
            false,
        ),
        (
            "gpu_f64::room_volumes_match_the_host",
            room_volumes_f64,
            Needs::F64,
            false,
        ),
        (
            "gpu_f32::eaf_pairs_match_the_reference",
            gpu_f32::eaf_pairs_match_the_reference,
            Needs::F32,
            false,
        ),
        (
            "gpu_f32::eaf_grid_matches_the_reference",
            gpu_f32::eaf_grid_matches_the_reference,
            Needs::F32,
            false,
        ),
        (
            "gpu_f32::geaf_and_feasibility_match_the_reference",
            gpu_f32::geaf_and_feasibility_match_the_reference,
            Needs::F32,
            false,
        ),
        (
            "gpu_f32::sweep_map_cells_match_the_reference",
            gpu_f32::sweep_map_cells_match_the_reference,
            Needs::F32,
            false,
        ),
        (
            "gpu_f64::eaf_pairs_match_the_reference",
            gpu_f64::eaf_pairs_match_the_reference,
            Needs::F64,
            false,
        ),
        (
            "gpu_f64::eaf_grid_matches_the_reference",
            gpu_f64::eaf_grid_matches_the_reference,
            Needs::F64,
            false,
        ),
        (
            "gpu_f64::geaf_and_feasibility_match_the_reference",
            gpu_f64::geaf_and_feasibility_match_the_reference,
            Needs::F64,
            false,
        ),
        (
            "gpu_f64::sweep_map_cells_match_the_reference",
            gpu_f64::sweep_map_cells_match_the_reference,
            Needs::F64,
            false,
        ),
        (
            "gpu_f32::geaf_agrees_up_to_each_designs_conditioning",
            f32_geaf_agrees_up_to_each_designs_conditioning,
            Needs::F32,
            false,
        ),
        (
            "generated_designs_equal_host_built_ones",
            generated_designs_equal_host_built_ones,
            Needs::F32,
            false,
        ),
        (
            "full_grid_reduced_on_the_device_matches_the_per_design_path",
            full_grid_reduced_on_the_device_matches_the_per_design_path,
            Needs::F32,
            false,
        ),
        (
            "link_verdicts_at_the_limit_are_the_hosts",
            link_verdicts_at_the_limit_are_the_hosts,
            Needs::F32,
            false,
        ),
        (
            "stroke_verdicts_at_the_limit_are_the_hosts",
            stroke_verdicts_at_the_limit_are_the_hosts,
            Needs::F32,
            false,
        ),
        (
            "level_tables_in_small_chunks_match_one_chunk",
            level_tables_in_small_chunks_match_one_chunk,
            Needs::F32,
            false,
        ),
        (
            "montecarlo_matches_cpu_and_analytic",
            montecarlo_matches_cpu_and_analytic,
            Needs::F32,
            false,
        ),
        (
            "montecarlo_does_not_depend_on_the_chunk_size",
            montecarlo_does_not_depend_on_the_chunk_size,
            Needs::F32,
            false,
        ),
        (
            "exact_montecarlo_does_not_depend_on_the_chunk_size",
            exact_montecarlo_does_not_depend_on_the_chunk_size,
            Needs::F32,
            false,
        ),
        (
            "philox_words_are_bit_identical_to_the_cpu",
            philox_words_are_bit_identical_to_the_cpu,
            Needs::F32,
            false,
        ),
        (
            "montecarlo_draw_buffer_matches_the_cpu_draws",
            montecarlo_draw_buffer_matches_the_cpu_draws,
            Needs::F32,
            false,
        ),
        (
            "batches_larger_than_one_binding_match_one_chunk",
            batches_larger_than_one_binding_match_one_chunk,
            Needs::F32,
            false,
        ),
        (
            "bad_input_is_an_error_not_a_panic",
            bad_input_is_an_error_not_a_panic,
            Needs::F32,
            false,
        ),
        (
            "software_adapters_only_with_allow_software",
            software_adapters_only_with_allow_software,
            Needs::Nothing,
            false,
        ),
        (
            "paper_designs_reproduce_the_reference",
            paper_designs_reproduce_the_reference,
            Needs::F32,
            false,
        ),
        ("throughput_figures", throughput_figures, Needs::F32, true),
        (
            "optimiser_on_the_f32_engine_returns_a_reference_feasible_optimum",
            optimiser_on_the_f32_engine_returns_a_reference_feasible_optimum,
            Needs::F32,
            false,
        ),
        (
            "device_link_clearances_match_the_reference",
            device_link_clearances_match_the_reference,
            Needs::F32,
            false,
        ),
        (
            "workspace_census_equals_the_f64_engines",
            workspace_census_equals_the_f64_engines,
            Needs::F32,
            false,
        ),
        (
            "undecided_poses_are_resolved_on_the_host",
            undecided_poses_are_resolved_on_the_host,
            Needs::F32,
            false,
        ),
    ];
    let trials = tests
        .into_iter()
        .map(|(name, test, needs, opt_in)| {
            let missing = !available(needs);
            Trial::test(name, move || {
                test();
                Ok(())
            })
            .with_ignored_flag(opt_in || missing)
        })
        .collect();
    libtest_mimic::run(&args, trials).exit_code()
}
