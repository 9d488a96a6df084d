//! Shared helpers of the engine test suites: random designs and poses, the f64 boundary
//! distances that excuse a status mismatch, and the shared GPU engines.
#![allow(dead_code)]

pub mod conformance;

use hsm_engines::engine::Precision;
use hsm_engines::gpu::{GpuEngine, GpuOptions};
use hsm_model::design::{Bounds, Design};
use hsm_model::error::EngineError;
use hsm_model::error_model::{plucker_matrix, scaled_condition_number};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse, Pose};
use hsm_model::region::{centre_height, Region};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::OnceLock;

pub fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// A design uniform over `Bounds::default()` (r_a 1000, lambda_max 800).
pub fn random_design(r: &mut impl Rng) -> Design {
    let b = Bounds::default();
    let u = |r: &mut dyn rand::RngCore, [lo, hi]: [f64; 2]| lo + (hi - lo) * r.random::<f64>();
    Design::from_degrees(
        1000.0,
        800.0,
        u(r, b.h),
        u(r, b.beta),
        u(r, b.psi),
        u(r, b.l),
        u(r, b.r_b),
        u(r, b.alpha),
    )
}

/// A random design with a region, and a pose within +-100 mm and +-10 deg of its centre.
pub fn random_pair(r: &mut impl Rng) -> (Design, Pose) {
    loop {
        let d = random_design(r);
        let g = Geometry::from_design(&d);
        let Some(z) = g.z_limits() else { continue };
        let zc = centre_height(z, &Default::default());
        let mut c = |a: f64| a * (2.0 * r.random::<f64>() - 1.0);
        let pose = Pose::from_degrees(c(100.0), c(100.0), zc + c(100.0), c(10.0), c(10.0), c(10.0));
        return (d, pose);
    }
}

/// How close a (design, pose) sits to a status boundary, in f64.
#[derive(Debug, Clone, Copy)]
pub struct Boundary {
    /// min over chains |disc| / l^2 (discriminant of the loop equation).
    pub disc: f64,
    /// min over reachable chains of min(|lambda|, |lambda - lambda_max|) (mm).
    pub stroke: f64,
    /// Condition number of G with its moment columns divided by the platform length (f64 SVD,
    /// the reference's singularity measure; 1 when unreachable).
    pub kappa: f64,
    /// min |c_i| (1 when unreachable).
    pub min_c: f64,
}

pub fn boundary(d: &Design, p: &Pose) -> Boundary {
    let g = Geometry::from_design(d);
    let r = p.rotation();
    let mut out = Boundary {
        disc: f64::INFINITY,
        stroke: f64::INFINITY,
        kappa: 1.0,
        min_c: 1.0,
    };
    for i in 0..6 {
        let b = p.position + r * g.bp[i];
        let dd = b - g.a0[i];
        let ad = g.a[i].dot(&dd);
        let disc = ad * ad - dd.norm_squared() + g.l[i] * g.l[i];
        out.disc = out.disc.min(disc.abs() / (g.l[i] * g.l[i]));
        if disc >= 0.0 {
            let lambda = ad - disc.sqrt();
            out.stroke = out
                .stroke
                .min(lambda.abs())
                .min((lambda - g.lambda_max).abs());
        }
    }
    if let Ok(sol) = inverse(&g, p) {
        let gm = plucker_matrix(&sol, &p.position);
        out.kappa = scaled_condition_number(&sol, &gm);
        out.min_c = sol.c.iter().fold(f64::INFINITY, |m, c| m.min(c.abs()));
    }
    out
}

/// The f64 region poses of a design (None without a region).
pub fn region_of(d: &Design) -> Option<Region> {
    Region::new(&Geometry::from_design(d), &Default::default())
}

pub fn required() -> bool {
    std::env::var("HSM_GPU_REQUIRE").is_ok_and(|v| v == "1")
}

fn make(options: GpuOptions) -> Option<GpuEngine> {
    match GpuEngine::new(&options) {
        Ok(e) => {
            eprintln!("gpu engine: {}", hsm_engines::engine::Engine::device(&e));
            Some(e)
        }
        Err(EngineError::NoAdapter(m)) => {
            if required() {
                panic!("HSM_GPU_REQUIRE=1 but there is no GPU adapter: {m}");
            }
            eprintln!("skipped: no GPU adapter ({m})");
            None
        }
        Err(EngineError::Unsupported { what, .. }) => {
            eprintln!("skipped: {what}");
            None
        }
        Err(e) => panic!("cannot create the GPU engine: {e}"),
    }
}

fn options(p: Precision) -> GpuOptions {
    GpuOptions {
        precision: p,
        allow_software: true,
        ..GpuOptions::default()
    }
}

/// The shared f32 GPU engine (None: skipped, message printed).
pub fn gpu_f32() -> Option<&'static GpuEngine> {
    static E: OnceLock<Option<GpuEngine>> = OnceLock::new();
    let e = E.get_or_init(|| make(options(Precision::F32))).as_ref();
    if e.is_none() {
        eprintln!("skipped: no GPU adapter");
    }
    e
}

/// The shared f64 GPU engine.
pub fn gpu_f64() -> Option<&'static GpuEngine> {
    static E: OnceLock<Option<GpuEngine>> = OnceLock::new();
    let e = E.get_or_init(|| make(options(Precision::F64))).as_ref();
    if e.is_none() {
        eprintln!("skipped: no GPU adapter with f64");
    }
    e
}

/// A shared f32 engine forced to tiny chunks: the smallest bindings, 256-trial Monte Carlo chunks.
pub fn gpu_small_chunks() -> Option<&'static GpuEngine> {
    static E: OnceLock<Option<GpuEngine>> = OnceLock::new();
    let e = E
        .get_or_init(|| {
            make(GpuOptions {
                max_binding_bytes: Some(4096),
                mc_trials_per_chunk: Some(256),
                ..options(Precision::F32)
            })
        })
        .as_ref();
    if e.is_none() {
        eprintln!("skipped: no GPU adapter");
    }
    e
}

/// A shared f32 engine whose Monte Carlo chunks (100 blocks of 64 trials) begin and end inside
/// the merge's groups of 64 blocks, several groups to a chunk.
pub fn gpu_mid_chunks() -> Option<&'static GpuEngine> {
    static E: OnceLock<Option<GpuEngine>> = OnceLock::new();
    let e = E
        .get_or_init(|| {
            make(GpuOptions {
                mc_trials_per_chunk: Some(100 * hsm_engines::gpu::layout::MC_BLOCK as u64),
                ..options(Precision::F32)
            })
        })
        .as_ref();
    if e.is_none() {
        eprintln!("skipped: no GPU adapter");
    }
    e
}

/// A reachable pose of `d` near its region centre where det G changes sign along a rotation
/// phi about z, bisected to the sign change: a genuinely rank-deficient G.
pub fn type2_singular_pose(d: &Design) -> Option<Pose> {
    let g = Geometry::from_design(d);
    let zc = centre_height(g.z_limits()?, &Default::default());
    let det = |phi: f64| -> Option<f64> {
        let p = Pose::new(0.0, 0.0, zc, 0.0, 0.0, phi);
        let sol = inverse(&g, &p).ok()?;
        Some(plucker_matrix(&sol, &p.position).determinant())
    };
    let steps = 400;
    let (lo_end, hi_end) = (-1.5f64, 1.5f64);
    let h = (hi_end - lo_end) / steps as f64;
    for k in 0..steps {
        let (a, b) = (lo_end + h * k as f64, lo_end + h * (k + 1) as f64);
        let (Some(da), Some(db)) = (det(a), det(b)) else {
            continue;
        };
        if da * db < 0.0 {
            let (mut lo, mut hi, mut dlo) = (a, b, da);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                let dm = det(mid)?;
                if dm * dlo <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                    dlo = dm;
                }
                if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
                    break;
                }
            }
            return Some(Pose::new(0.0, 0.0, zc, 0.0, 0.0, 0.5 * (lo + hi)));
        }
    }
    None
}
