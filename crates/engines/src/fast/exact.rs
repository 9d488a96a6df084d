//! The fast CPU exact-kinematics Monte Carlo: the perturbed machine's forward kinematics by the
//! chord method with the nominal Plucker matrix G of each region pose (inverted once per pose,
//! shared by every trial), in flat f64 arrays, rayon over blocks of trials.
//!
//! Chord iteration (see [`hsm_model::exact::machine`]): x <- x - G^-1 g(x). Its first step from 0
//! is E d_eps exactly (the linear model), so the linear sample comes for free; each further
//! step shrinks the error by about the linearisation ratio (~1e-4 at Table 2's budget), so two
//! more steps reach the 1e-9 mm tolerance there. A run that has not converged after
//! [`CHORD_ITERATIONS`] steps (large scales, non-finite values) is solved again by the
//! reference's full Newton ([`NominalPose::solve`]) and counts the iterations of both.
//!
//! Same Philox draws as the reference, same blocks of [`hsm_model::montecarlo::TRIAL_BLOCK`] trials merged in block
//! order ([`simulate_blocks`]): bit-identical across thread counts, and within the chord's
//! remaining error (about the ratio times the last step, < 1e-12 mm at the budget) of the
//! reference's Newton.

use hsm_model::design::Problem;
use hsm_model::error::AnalysisError;
use hsm_model::exact::machine::{exp_coefficients, NominalPose, Perturbation, STEP_TOLERANCE_MM};
use hsm_model::exact::montecarlo::{
    check_arguments, prepare, report_from_sums, scaled_problem, simulate_blocks, ExactReport,
    ExactSums, TO_E_UNITS,
};
use hsm_model::math::{Real, CHAINS};
use hsm_model::montecarlo::draw_errors;

/// Chord steps before the full Newton takes over.
pub const CHORD_ITERATIONS: u32 = 60;

use super::{cross, dot, V3};

/// A region pose's nominal quantities as flat arrays.
#[derive(Debug, Clone, Copy)]
pub struct FlatNominal {
    n: [V3; CHAINS],
    b: [V3; CHAINS],
    a: [V3; CHAINS],
    /// 1 / (2 l_i).
    half_inv_l: [f64; CHAINS],
    /// Rows of R.
    r: [V3; 3],
    g_inv: [[f64; 6]; 6],
    platform_length: f64,
}

impl FlatNominal {
    /// From the model's nominal pose.
    pub fn new(nom: &NominalPose) -> FlatNominal {
        let v = |x: &hsm_model::math::Vec3| [x.x, x.y, x.z];
        FlatNominal {
            n: nom.n.each_ref().map(v),
            b: nom.b.each_ref().map(v),
            a: nom.a.each_ref().map(v),
            half_inv_l: nom.l.map(|l| 0.5 / l),
            r: std::array::from_fn(|k| [0, 1, 2].map(|m| nom.rotation[(k, m)])),
            g_inv: std::array::from_fn(|k| std::array::from_fn(|m| nom.g_inv[(k, m)])),
            platform_length: nom.platform_length,
        }
    }
}

/// One trial's errors in mm as flat arrays.
#[derive(Debug, Clone, Copy)]
struct FlatErrors {
    d_lambda: [f64; CHAINS],
    d_link: [f64; CHAINS],
    d_platform: [V3; CHAINS],
    d_base: [V3; CHAINS],
}

impl FlatErrors {
    fn new(p: &Perturbation) -> FlatErrors {
        let v = |x: &hsm_model::math::Vec3| [x.x, x.y, x.z];
        FlatErrors {
            d_lambda: p.d_lambda,
            d_link: p.d_link,
            d_platform: p.d_platform.each_ref().map(v),
            d_base: p.d_base.each_ref().map(v),
        }
    }
}

#[inline(always)]
fn mul6(m: &[[f64; 6]; 6], v: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| {
        let r = &m[k];
        (r[0] * v[0] + r[1] * v[1]) + (r[2] * v[2] + r[3] * v[3]) + (r[4] * v[4] + r[5] * v[5])
    })
}

/// The outcome of one chord run: the linear offset and dX_exact (mm, rad).
#[derive(Debug, Clone, Copy)]
pub struct ChordRun {
    pub linear: [f64; 6],
    pub exact: [f64; 6],
    pub iterations: u32,
    pub converged: bool,
}

/// E d_eps and the chord method's dX_exact at one pose for one trial.
#[inline]
fn chord(nom: &FlatNominal, e: &FlatErrors) -> ChordRun {
    // db_i = R dCB'_i, and the constant part of D_i: db_i - dA_i - dLambda_i a_i.
    let mut db = [[0.0; 3]; CHAINS];
    let mut d0 = [[0.0; 3]; CHAINS];
    let mut r = [0.0; 6];
    for i in 0..CHAINS {
        let p = &e.d_platform[i];
        db[i] = [dot(&nom.r[0], p), dot(&nom.r[1], p), dot(&nom.r[2], p)];
        for k in 0..3 {
            d0[i][k] = db[i][k] - e.d_base[i][k] - e.d_lambda[i] * nom.a[i][k];
        }
        // r_i = c_i dLambda_i + dl_i - n_i.db_i + n_i.dA_i = dl_i - n_i.d0_i.
        r[i] = e.d_link[i] - dot(&nom.n[i], &d0[i]);
    }
    let linear = mul6(&nom.g_inv, &r);
    let mut x = linear;
    let tol_rot = STEP_TOLERANCE_MM / nom.platform_length;
    for it in 2..=CHORD_ITERATIONS {
        let u = [x[0], x[1], x[2]];
        let w = [x[3], x[4], x[5]];
        let (s1, s2) = exp_coefficients(dot(&w, &w));
        let mut g = [0.0; 6];
        for i in 0..CHAINS {
            let v = [
                nom.b[i][0] + db[i][0],
                nom.b[i][1] + db[i][1],
                nom.b[i][2] + db[i][2],
            ];
            let wv = cross(&w, &v);
            let wwv = cross(&w, &wv);
            let d: V3 = std::array::from_fn(|k| u[k] + s1 * wv[k] + s2 * wwv[k] + d0[i][k]);
            let dl = e.d_link[i];
            g[i] = dot(&nom.n[i], &d) + (dot(&d, &d) - dl * dl) * nom.half_inv_l[i] - dl;
        }
        let step = mul6(&nom.g_inv, &g);
        let mut pos = 0.0f64;
        let mut rot = 0.0f64;
        for k in 0..3 {
            x[k] -= step[k];
            x[k + 3] -= step[k + 3];
            pos = pos.max(step[k].abs());
            rot = rot.max(step[k + 3].abs());
        }
        if pos < STEP_TOLERANCE_MM && rot < tol_rot {
            return ChordRun {
                linear,
                exact: x,
                iterations: it,
                converged: true,
            };
        }
        if !(pos.is_finite() && rot.is_finite()) {
            break;
        }
    }
    ChordRun {
        linear,
        exact: x,
        iterations: CHORD_ITERATIONS,
        converged: false,
    }
}

/// Sums of one block of trials [first, first + count): trials drawn once, then pose by pose.
pub fn block_sums(
    flat: &[FlatNominal],
    noms: &[NominalPose],
    p: &Problem,
    seed: u64,
    first: u64,
    count: u64,
) -> ExactSums {
    let mut acc = ExactSums::new(flat.len());
    acc.trials = count;
    let trials: Vec<(Perturbation, FlatErrors)> = (first..first + count)
        .map(|t| {
            let pert = Perturbation::from_errors(&draw_errors(&p.budget, seed, t));
            (pert, FlatErrors::new(&pert))
        })
        .collect();
    for (k, (nom, model)) in flat.iter().zip(noms).enumerate() {
        for (pert, e) in &trials {
            let mut run = chord(nom, e);
            let mut iterations = run.iterations;
            if !run.converged {
                let sol = model.solve(pert);
                iterations += sol.iterations;
                run.exact = sol.offset;
                run.converged = sol.converged;
            }
            acc.count_iterations(iterations);
            if !run.converged {
                acc.failed += 1;
                continue;
            }
            let lin = run.linear.map(|v| v * TO_E_UNITS);
            let diff = std::array::from_fn(|j| run.exact[j] * TO_E_UNITS - lin[j]);
            acc.add(k, &lin, &diff);
        }
    }
    acc
}

/// The exact-kinematics Monte Carlo on the calling rayon pool.
pub fn run(
    p: &Problem,
    trials: u64,
    seed: u64,
    scale: Real,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ExactReport, AnalysisError> {
    check_arguments(trials)?;
    let q = scaled_problem(p, scale)?;
    let (es, noms) = prepare(&q)?;
    let flat: Vec<FlatNominal> = noms.iter().map(FlatNominal::new).collect();
    let sums = simulate_blocks(flat.len(), trials, progress, |first, count| {
        block_sums(&flat, &noms, &q, seed, first, count)
    });
    Ok(report_from_sums(&q, &es, &sums, seed, scale))
}
