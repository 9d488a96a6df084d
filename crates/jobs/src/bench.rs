//! The fixed, seeded benchmark workload of `hsm-gpu bench` and `benches/`: GEAF of random
//! designs drawn across the bounds, each over its own 243 region poses, on every engine.

use hsm_engines::engine::{Engine, LevelTable};
use hsm_model::design::{Design, Problem, Var};
use hsm_model::error::EngineError;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::time::Instant;

/// Seed of the benchmark workload.
pub const SEED: u64 = 20_011;
/// Designs in the full workload.
pub const DESIGNS: usize = 10_000;

/// `n` designs uniform in the bounds of `base` (R_A and stroke from `base`), seeded.
pub fn random_designs(base: &Problem, n: usize, seed: u64) -> Vec<Design> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut d = base.design;
            for v in Var::ALL {
                let [lo, hi] = base.bounds.of(v);
                d.set(v, rng.random_range(lo..=hi));
            }
            d
        })
        .collect()
}

/// One engine's figures.
#[derive(Debug, Clone, Serialize)]
pub struct EngineFigures {
    pub name: String,
    pub device: String,
    pub precision: hsm_engines::engine::Precision,
    /// Designs assessed and EAF evaluations made.
    pub designs: usize,
    pub evaluations: usize,
    /// Best of the timed repetitions (s).
    pub seconds: f64,
    pub eaf_per_second: f64,
    /// Median of the timed repetitions (s) and its EAF/s.
    pub median_seconds: f64,
    pub median_eaf_per_second: f64,
    /// Device time of the kernels (timestamp queries) of the median repetition, where the
    /// engine reports it; its EAF/s and the host's share of the end-to-end time.
    pub kernel_seconds: Option<f64>,
    pub kernel_eaf_per_second: Option<f64>,
    pub host_share: Option<f64>,
    /// Against the reference engine's EAF/s (when it ran).
    pub speedup_vs_reference: Option<f64>,
    /// Monte Carlo trial-poses per second (trials x region poses / time).
    pub mc_trial_poses_per_second: Option<f64>,
    pub mc_trials: u64,
    /// The Monte Carlo's device kernel time and trial-poses/s from it, where reported.
    pub mc_kernel_seconds: Option<f64>,
    pub mc_kernel_trial_poses_per_second: Option<f64>,
    /// Largest |3 sigma MC / 3 sigma analytic - 1| over the six components (a sampled sigma
    /// has a relative standard error of about 1 / sqrt(2 trials): 0.7 % for 1e4 trials).
    pub mc_vs_analytic: Option<f64>,
    /// Collision-free column volumes per second ([`Engine::volumes`] at the default
    /// resolution) over the workload's feasible designs, at most [`VOLUME_DESIGNS`] of them.
    pub volumes_per_second: Option<f64>,
    pub volume_designs: usize,
}

/// Most feasible workload designs whose volumes `bench` times.
pub const VOLUME_DESIGNS: usize = 256;

/// Agreement of one engine's assessments with another's on the same designs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Agreement {
    pub designs: usize,
    /// Largest |GEAF_a / GEAF_b - 1| over the designs where both are finite.
    pub max_rel_geaf_error: f64,
    /// Designs whose GEAF error is above the tolerance ([`agreement_within`]).
    pub beyond_tolerance: usize,
    /// Of those, the designs whose error is within their [`conditioning_bound`]: what rounding
    /// at the engine's precision does to a design with ill-conditioned poses, not a fault.
    pub excused_by_conditioning: usize,
    /// Largest GEAF error of a design beyond the tolerance and not excused (0 if none).
    pub max_unexcused_rel_geaf_error: f64,
    /// Designs where one GEAF is finite and the other not.
    pub finiteness_mismatches: usize,
    /// Designs whose feasibility verdicts differ.
    pub verdict_mismatches: usize,
}

impl Agreement {
    /// Whether every design beyond the tolerance is excused by its conditioning.
    pub fn geaf_agrees(&self) -> bool {
        self.beyond_tolerance == self.excused_by_conditioning
    }
}

/// How far the assessments `a` of an engine working at unit roundoff `unit_roundoff` (of
/// `designs` on `base`) are from the f64 assessments `b` of the same designs, GEAF held to
/// `tolerance` relative: a design beyond it is excused where its error is within its
/// [`conditioning_bound`] (computed for those designs only, by the reference model).
pub fn agreement_within(
    base: &Problem,
    designs: &[Design],
    a: &[hsm_engines::engine::Assessment],
    b: &[hsm_engines::engine::Assessment],
    tolerance: f64,
    unit_roundoff: f64,
) -> Agreement {
    let mut out = Agreement {
        designs: a.len().min(b.len()),
        max_rel_geaf_error: 0.0,
        beyond_tolerance: 0,
        excused_by_conditioning: 0,
        max_unexcused_rel_geaf_error: 0.0,
        finiteness_mismatches: 0,
        verdict_mismatches: 0,
    };
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        match (x.geaf_value(), y.geaf_value()) {
            (Some(p), Some(q)) => {
                let e = (p / q - 1.0).abs();
                out.max_rel_geaf_error = out.max_rel_geaf_error.max(e);
                // A NaN error is beyond any tolerance and never excused.
                if !(e <= tolerance) {
                    out.beyond_tolerance += 1;
                    if conditioning_bound(base, &designs[k], unit_roundoff).is_some_and(|m| e <= m)
                    {
                        out.excused_by_conditioning += 1;
                    } else {
                        out.max_unexcused_rel_geaf_error = out.max_unexcused_rel_geaf_error.max(e);
                    }
                }
            }
            (None, None) => {}
            _ => out.finiteness_mismatches += 1,
        }
        out.verdict_mismatches += usize::from(x.feasible() != y.feasible());
    }
    out
}

/// Unit roundoff of f32 arithmetic (2^-24).
pub const F32_UNIT_ROUNDOFF: f64 = 5.960_464_477_539_063e-8;

/// Unit roundoff of f64 arithmetic (2^-53).
pub const F64_UNIT_ROUNDOFF: f64 = 1.110_223_024_625_156_5e-16;

/// Multiple of kappa u that [`conditioning_bound`] allows a pose's EAF. An engine forms each
/// entry of G from the pose in a few dozen operations, each rounded to u relative, and det G
/// moves by up to about kappa times their relative error (kappa: G's condition number). The
/// worst bench design seen (1.9e-3 in f32 at two poses of kappa 2.3e4) moved by 1.4 kappa u.
pub const CONDITION_FACTOR: f64 = 10.0;

/// How far rounding at unit roundoff `u` may move the GEAF of design `d` (on `base`'s
/// region), relative: [`CONDITION_FACTOR`] u sum_p kappa_p EAF_p / sum_p EAF_p over its region
/// poses, with kappa_p the condition number of G scaled by the platform length (the
/// singularity verdict's measure, by SVD) and EAF_p the reference's (SVD). None where the
/// design has no region or some pose is unreachable or singular (an infinite GEAF has no
/// relative error). For most designs it is far below f32's 1e-3 (kappa ~ 1e1..1e3); a design
/// with poses near a singularity (kappa ~ 1e4..5e5) has an f32 GEAF that no f32 engine can
/// give more closely.
pub fn conditioning_bound(base: &Problem, d: &Design, u: f64) -> Option<f64> {
    use hsm_model::error_model::{plucker_matrix, scaled_condition_number};
    let g = hsm_model::geometry::Geometry::from_design(d);
    let region = hsm_model::region::Region::new(&g, &base.region)?;
    let (mut weighted, mut sum) = (0.0, 0.0);
    for pose in &region.poses {
        let sol = hsm_model::kinematics::inverse(&g, pose).ok()?;
        let kappa = scaled_condition_number(&sol, &plucker_matrix(&sol, &pose.position));
        // A second inverse kinematics inside: cheap beside the SVD of E, on the few designs
        // beyond the tolerance.
        let eaf = hsm_model::accuracy::eaf_svd(&g, pose).eaf;
        if !(eaf.is_finite() && kappa.is_finite()) {
            return None;
        }
        weighted += kappa * eaf;
        sum += eaf;
    }
    let m = CONDITION_FACTOR * u * weighted / sum;
    m.is_finite().then_some(m)
}

/// Largest |mc / analytic - 1| of a Monte Carlo report's six 3-sigma components.
pub fn mc_vs_analytic(r: &hsm_model::montecarlo::McReport) -> f64 {
    r.three_sigma_mc
        .iter()
        .zip(&r.three_sigma_analytic)
        .map(|(m, a)| (m / a - 1.0).abs())
        .fold(0.0, f64::max)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Time `engine` on the first `designs` designs of the workload, best of `repeats`, and its
/// Monte Carlo on the paper's initial design with `mc_trials` trials (0: skip).
pub fn measure(
    engine: &dyn Engine,
    base: &Problem,
    designs: &[Design],
    repeats: usize,
    mc_trials: u64,
) -> Result<EngineFigures, EngineError> {
    measure_timed(engine, base, designs, repeats, mc_trials, &|| None).map(|(f, _)| f)
}

/// [`measure`] with `kernel_seconds` read after each call (the device time of the engine's
/// last call, e.g. [`hsm_engines::gpu::GpuEngine::last_kernel_seconds`]), one untimed warm-up call
/// first when `repeats` > 1; also returns the assessments of the last repetition. The designs
/// are assessed through [`Engine::assess_levels`] as a list of their free variables on
/// `base.design` (the same designs up to the rounding of degrees and back).
pub fn measure_timed(
    engine: &dyn Engine,
    base: &Problem,
    designs: &[Design],
    repeats: usize,
    mc_trials: u64,
    kernel_seconds: &dyn Fn() -> Option<f64>,
) -> Result<(EngineFigures, Vec<hsm_engines::engine::Assessment>), EngineError> {
    let poses = base.region.pose_count();
    // The workload as a level table (six values per design): an engine that builds the
    // designs itself (the GPU, on the device) does, so the figures include that work.
    let values: Vec<[f64; 6]> = designs.iter().map(Design::free_vector).collect();
    let table = LevelTable::list(base.design, &values);
    let range = 0..designs.len() as u64;
    if repeats > 1 {
        std::hint::black_box(engine.assess_levels(base, &table, range.clone())?);
    }
    let mut times = Vec::new();
    let mut kernels = Vec::new();
    let mut last = Vec::new();
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let out = engine.assess_levels(base, &table, range.clone())?;
        times.push(t.elapsed().as_secs_f64());
        kernels.extend(kernel_seconds());
        last = std::hint::black_box(out);
    }
    let best = times.iter().copied().fold(f64::INFINITY, f64::min);
    let med = median(times.clone());
    let kernel = (kernels.len() == times.len()).then(|| median(kernels));
    let evaluations = designs.len() * poses;
    let (mut mc, mut mc_kernel, mut mc_check) = (None, None, None);
    if mc_trials > 0 {
        let t = Instant::now();
        let r = engine.montecarlo(base, mc_trials, SEED, &|_| {})?;
        let s = t.elapsed().as_secs_f64();
        mc = Some((mc_trials as f64 * poses as f64) / s);
        mc_kernel = kernel_seconds();
        mc_check = Some(mc_vs_analytic(&r));
    }
    // Volumes of the feasible designs (what a front search computes volumes for).
    let roomy: Vec<Design> = designs
        .iter()
        .zip(&last)
        .filter(|(_, a)| a.feasible())
        .map(|(d, _)| *d)
        .take(VOLUME_DESIGNS)
        .collect();
    let mut volumes_per_second = None;
    if !roomy.is_empty() {
        let spec = hsm_model::room::VolumeSpec {
            link_clearance: base.limits.link_clearance,
            ..Default::default()
        };
        let pa = hsm_model::position_error::PositionAccuracy::new(&base.budget);
        let mut best_v = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            let t = Instant::now();
            std::hint::black_box(engine.volumes(&roomy, &spec, &pa)?);
            best_v = best_v.min(t.elapsed().as_secs_f64());
        }
        volumes_per_second = Some(roomy.len() as f64 / best_v);
    }
    let per_s = |s: f64| evaluations as f64 / s;
    Ok((
        EngineFigures {
            name: engine.name().to_string(),
            device: engine.device(),
            precision: engine.precision(),
            designs: designs.len(),
            evaluations,
            seconds: best,
            eaf_per_second: per_s(best),
            median_seconds: med,
            median_eaf_per_second: per_s(med),
            kernel_seconds: kernel,
            kernel_eaf_per_second: kernel.map(per_s),
            host_share: kernel.map(|k| (1.0 - k / med).max(0.0)),
            speedup_vs_reference: None,
            mc_trial_poses_per_second: mc,
            mc_trials,
            mc_kernel_seconds: mc_kernel,
            mc_kernel_trial_poses_per_second: mc_kernel
                .map(|k| mc_trials as f64 * poses as f64 / k),
            mc_vs_analytic: mc_check,
            volumes_per_second,
            volume_designs: roomy.len(),
        },
        last,
    ))
}
