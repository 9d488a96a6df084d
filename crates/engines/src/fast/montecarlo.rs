//! The fast CPU engine's Monte Carlo (docs/model.md, Monte Carlo): the same trials as
//! [`hsm_model::montecarlo::simulate`] (the same Philox draws, blocks and order of blocks), mapped
//! through each region pose by a fused kernel instead of a product with the 6 x 48 E.
//!
//! E = J K with K = [I6 M N1 N2] ([`hsm_model::error_model::source_matrix`]): each row i of K
//! touches chain i only, with 8 nonzero entries (1 for dLambda_i, 1/c_i for dl_i, and three each
//! for dCB'_i and dOA_i,0 + dA_i). So per trial and pose
//!
//! `u_i = dLambda_i + k_i dl_i + p_i . dCB'_i + b_i . dA_i` (8 products, 6 chains), then
//! `dX = J u` (36 products),
//!
//! 84 multiply-adds instead of E's 288. Eight trials run side by side in [`F8`] lanes; the
//! trials of a block are taken [`SUB_BLOCK`] at a time (their 48 x 64 errors stay in the L1
//! cache) and, per pose, the sums, sums of squares and largest |dX| are kept per lane in
//! registers across them, then added over the lanes in lane order when the block ends. Lanes
//! past the block's last trial hold zero errors, so their dX is exactly zero and adds nothing.
//!
//! The sums equal those of the E product to rounding (the terms are grouped differently; the
//! tests hold them to 1e-12 relative) and do not depend on the thread count (fixed blocks,
//! fixed order). Built three times like the pose kernel ([`Kernel`]); the AVX2 and AVX-512
//! builds fuse the multiply-adds ([`F8::mul_add`]), so their sums differ from the portable
//! build's by rounding.

use super::kernel::Kernel;
use super::lanes::{F8, WIDTH};
use hsm_model::design::{ErrorBudget, Problem};
use hsm_model::error::AnalysisError;
use hsm_model::error_model::columns;
use hsm_model::math::{Mat6x48, Real, CHAINS, ERROR_SOURCES};
use hsm_model::montecarlo::{
    draw_errors_generic, report_from_sums, simulate_blocks, McReport, McSums, DRAWS_PER_TRIAL,
};
use hsm_model::philox::{self, philox4x32_10_lanes};

/// Trials per pass over the poses: 8 lane batches, whose 48 error values (24 KiB) stay in L1.
pub const SUB_BLOCK: usize = 8 * WIDTH;

/// What one pose contributes to dX = J K d_eps: J and the nonzero entries of K's rows.
#[derive(Debug, Clone, Copy)]
pub struct PoseFactors {
    /// J = (diag(1/c) G)^-1, row-major.
    pub j: [[Real; CHAINS]; 6],
    /// 1 / c_i: the dl_i entry of row i of K.
    pub link: [Real; CHAINS],
    /// -(R^T n_i) / c_i: the dCB'_i entries.
    pub platform: [[Real; 3]; CHAINS],
    /// n_i / c_i: the dOA_i,0 + dA_i entries.
    pub base: [[Real; 3]; CHAINS],
}

impl PoseFactors {
    /// The factors of E = J K from J and K (the dLambda_i entry of K is 1).
    pub fn new(j: &hsm_model::math::Mat6, k: &Mat6x48) -> PoseFactors {
        PoseFactors {
            j: std::array::from_fn(|r| std::array::from_fn(|c| j[(r, c)])),
            link: std::array::from_fn(|i| k[(i, columns::LINK + i)]),
            platform: std::array::from_fn(|i| {
                std::array::from_fn(|m| k[(i, columns::PLATFORM_JOINT + 3 * i + m)])
            }),
            base: std::array::from_fn(|i| {
                std::array::from_fn(|m| k[(i, columns::BASE_JOINT + 3 * i + m)])
            }),
        }
    }
}

/// The factors and the full E of every region pose of a problem (E for the analytic 3 sigma of
/// the report), from [`hsm_model::montecarlo::region_error_factors`] (its errors too).
pub fn region_factors(p: &Problem) -> Result<(Vec<PoseFactors>, Vec<Mat6x48>), AnalysisError> {
    Ok(hsm_model::montecarlo::region_error_factors(p)?
        .iter()
        .map(|(j, k)| (PoseFactors::new(j, k), j * k))
        .unzip())
}

/// Per pose and component, each lane's running sum, sum of squares and largest |dX|.
#[derive(Clone, Copy)]
struct Moments {
    sum: [F8; 6],
    sum_sq: [F8; 6],
    max_abs: [F8; 6],
}

impl Moments {
    const ZERO: Moments = Moments {
        sum: [F8([0.0; WIDTH]); 6],
        sum_sq: [F8([0.0; WIDTH]); 6],
        max_abs: [F8([0.0; WIDTH]); 6],
    };
}

/// The errors of one sub-block: `eps[b][k]` is source k of the trials 8 b .. 8 b + 8.
type SubBlock = [[F8; ERROR_SOURCES]; SUB_BLOCK / WIDTH];

/// Add the trials of `eps` (lane batches) to each pose's moments. Written out per chain
/// and per row with constant indices: as loops over the chains, LLVM vectorised across them
/// (gathers and scatters) instead of across the lanes.
#[inline(always)]
fn sub_block_generic<const FUSED: bool>(
    factors: &[PoseFactors],
    eps: &[[F8; ERROR_SOURCES]],
    moments: &mut [Moments],
) {
    let c = F8::splat;
    for (f, m) in factors.iter().zip(moments.iter_mut()) {
        let mut acc = *m;
        for e in eps {
            macro_rules! u {
                ($i:literal) => {{
                    let p = columns::PLATFORM_JOINT + 3 * $i;
                    let b = columns::BASE_JOINT + 3 * $i;
                    let mut v = c(f.link[$i])
                        .mul_add::<FUSED>(e[columns::LINK + $i], e[columns::ACTUATOR + $i]);
                    v = c(f.platform[$i][0]).mul_add::<FUSED>(e[p], v);
                    v = c(f.platform[$i][1]).mul_add::<FUSED>(e[p + 1], v);
                    v = c(f.platform[$i][2]).mul_add::<FUSED>(e[p + 2], v);
                    v = c(f.base[$i][0]).mul_add::<FUSED>(e[b], v);
                    v = c(f.base[$i][1]).mul_add::<FUSED>(e[b + 1], v);
                    c(f.base[$i][2]).mul_add::<FUSED>(e[b + 2], v)
                }};
            }
            let u = [u!(0), u!(1), u!(2), u!(3), u!(4), u!(5)];
            macro_rules! row {
                ($r:literal) => {{
                    let j = &f.j[$r];
                    let mut dx = c(j[0]) * u[0];
                    dx = c(j[1]).mul_add::<FUSED>(u[1], dx);
                    dx = c(j[2]).mul_add::<FUSED>(u[2], dx);
                    dx = c(j[3]).mul_add::<FUSED>(u[3], dx);
                    dx = c(j[4]).mul_add::<FUSED>(u[4], dx);
                    dx = c(j[5]).mul_add::<FUSED>(u[5], dx);
                    acc.sum[$r] = acc.sum[$r] + dx;
                    acc.sum_sq[$r] = dx.mul_add::<FUSED>(dx, acc.sum_sq[$r]);
                    acc.max_abs[$r] = acc.max_abs[$r].max(dx.abs());
                }};
            }
            row!(0);
            row!(1);
            row!(2);
            row!(3);
            row!(4);
            row!(5);
        }
        *m = acc;
    }
}

/// Philox blocks of four words per trial: [`DRAWS_PER_TRIAL`] uniforms.
const UNIT_BLOCKS: usize = DRAWS_PER_TRIAL.div_ceil(4);

/// The error vectors of the trials t0 .. t0 + `n` (n <= [`WIDTH`]) as lane values (lane j:
/// trial t0 + j; lanes from n on zero): the Philox words of [`WIDTH`] trials at once
/// ([`philox4x32_10_lanes`]), then the draw formulas on lane values
/// ([`draw_errors_generic`]), so every value is bit-identical to
/// [`hsm_model::montecarlo::draw_errors`]'s.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes of several arrays side by side
fn draw_lanes(budget: &ErrorBudget, key: [u32; 2], t0: u64, n: usize) -> [F8; ERROR_SOURCES] {
    let trials: [u64; WIDTH] = std::array::from_fn(|j| t0.wrapping_add(j as u64));
    let mut units = [[0.0; WIDTH]; 4 * UNIT_BLOCKS];
    for b in 0..UNIT_BLOCKS {
        let counters: [[u32; WIDTH]; 4] = std::array::from_fn(|w| {
            std::array::from_fn(|j| philox::trial_counter(trials[j], b as u32)[w])
        });
        let words = philox4x32_10_lanes(counters, key);
        for w in 0..4 {
            for j in 0..WIDTH {
                units[4 * b + w][j] = philox::unit_f64(words[w][j]);
            }
        }
    }
    let mut d = 0;
    let mut out = draw_errors_generic(budget, || {
        d += 1;
        F8(units[d - 1])
    });
    for o in &mut out {
        for v in &mut o.0[n..] {
            *v = 0.0;
        }
    }
    out
}

/// The sums of the trials [first, first + count) at every pose (the block of
/// [`hsm_model::montecarlo::block_sums`]), in the given build.
#[inline(always)]
fn block_generic<const FUSED: bool>(
    factors: &[PoseFactors],
    budget: &ErrorBudget,
    seed: u64,
    first: u64,
    count: u64,
) -> McSums {
    let key = philox::seed_key(seed);
    let mut moments = vec![Moments::ZERO; factors.len()];
    let mut eps: Box<SubBlock> = Box::new([[F8::splat(0.0); ERROR_SOURCES]; SUB_BLOCK / WIDTH]);
    let mut t = first;
    let end = first + count;
    while t < end {
        let n = (end - t).min(SUB_BLOCK as u64) as usize;
        // Whole lane batches of zeros would add nothing: only the batches with a trial run.
        let batches = n.div_ceil(WIDTH);
        for (b, batch) in eps[..batches].iter_mut().enumerate() {
            let lanes = (n - b * WIDTH).min(WIDTH);
            *batch = draw_lanes(budget, key, t + (b * WIDTH) as u64, lanes);
        }
        sub_block_generic::<FUSED>(factors, &eps[..batches], &mut moments);
        t += n as u64;
    }
    let lanes_sum = |v: &F8| v.0.iter().fold(0.0, |a, b| a + b);
    let lanes_max = |v: &F8| v.0.iter().fold(0.0f64, |a, &b| a.max(b));
    McSums {
        trials: count,
        sum: moments
            .iter()
            .map(|m| std::array::from_fn(|r| lanes_sum(&m.sum[r])))
            .collect(),
        sum_sq: moments
            .iter()
            .map(|m| std::array::from_fn(|r| lanes_sum(&m.sum_sq[r])))
            .collect(),
        max_abs: moments
            .iter()
            .map(|m| std::array::from_fn(|r| lanes_max(&m.max_abs[r])))
            .collect(),
    }
}

super::kernel::multiversion! {
    /// The sums of the trials [first, first + count) at every pose (the block of
    /// [`hsm_model::montecarlo::block_sums`]) with the given build (the portable one where the CPU
    /// cannot run it).
    pub fn block_sums(factors: &[PoseFactors], budget: &ErrorBudget, seed: u64, first: u64, count: u64) -> McSums = block_generic::<false>, block_generic::<true>;
}

/// The Monte Carlo report of a problem on the fast kernel (the blocks on rayon's current pool).
pub fn run(
    kernel: Kernel,
    p: &Problem,
    trials: u64,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<McReport, AnalysisError> {
    hsm_model::montecarlo::check_trials(trials)?;
    let (factors, es) = region_factors(p)?;
    let sums = simulate_blocks(factors.len(), trials, progress, |first, count| {
        block_sums(kernel, &factors, &p.budget, seed, first, count)
    });
    Ok(report_from_sums(p, &es, &sums, seed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsm_model::design::Design;

    /// The fused kernel's sums against the E product's ([`hsm_model::montecarlo::simulate`]) on
    /// the same draws, every build, with a partial last block and a partial last lane batch.
    #[test]
    fn sums_equal_the_error_matrix_product() {
        for d in [Design::paper_initial(), Design::paper_optimum()] {
            let p = Problem::new(d);
            let (factors, es) = region_factors(&p).unwrap();
            let trials = 2 * hsm_model::montecarlo::TRIAL_BLOCK + 77;
            let want = hsm_model::montecarlo::simulate(&es, &p.budget, 5, trials, &|_| {});
            for kernel in Kernel::available_kernels() {
                let got = simulate_blocks(factors.len(), trials, &|_| {}, |first, count| {
                    block_sums(kernel, &factors, &p.budget, 5, first, count)
                });
                assert_eq!(got.trials, want.trials);
                for pose in 0..es.len() {
                    for r in 0..6 {
                        let close = |a: f64, b: f64, what: &str| {
                            assert!(
                                (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                                "{} pose {pose} row {r} {what}: {a} vs {b}",
                                kernel.name()
                            )
                        };
                        close(got.sum_sq[pose][r], want.sum_sq[pose][r], "sum_sq");
                        close(got.max_abs[pose][r], want.max_abs[pose][r], "max_abs");
                        // A sum of signed terms: relative to the terms' size.
                        let scale = (want.sum_sq[pose][r] * trials as f64).sqrt();
                        assert!(
                            (got.sum[pose][r] - want.sum[pose][r]).abs() <= 1e-12 * scale,
                            "{} pose {pose} row {r} sum: {} vs {}",
                            kernel.name(),
                            got.sum[pose][r],
                            want.sum[pose][r]
                        );
                    }
                }
            }
        }
    }

    /// The lane draws are [`hsm_model::montecarlo::draw_errors`]'s, bit for bit, and lanes past
    /// `n` are zero.
    #[test]
    fn lane_draws_are_the_trial_draws() {
        let budget = ErrorBudget::default();
        for (seed, t0, n) in [
            (1u64, 0u64, WIDTH),
            (7, 1000, 5),
            (u64::MAX, u32::MAX as u64 - 3, WIDTH),
        ] {
            let got = draw_lanes(&budget, philox::seed_key(seed), t0, n);
            for j in 0..WIDTH {
                let want = if j < n {
                    hsm_model::montecarlo::draw_errors(&budget, seed, t0 + j as u64)
                } else {
                    [0.0; ERROR_SOURCES]
                };
                for k in 0..ERROR_SOURCES {
                    assert_eq!(
                        got[k].0[j].to_bits(),
                        want[k].to_bits(),
                        "seed {seed} lane {j} source {k}"
                    );
                }
            }
        }
    }

    /// E = J K rebuilt from the factors is the reference's E.
    #[test]
    fn factors_rebuild_the_error_matrix() {
        let p = Problem::new(Design::paper_optimum());
        let (factors, es) = region_factors(&p).unwrap();
        for (f, e) in factors.iter().zip(&es) {
            for r in 0..6 {
                for i in 0..CHAINS {
                    let k = |col: usize, v: Real| (col, f.j[r][i] * v);
                    let mut entries = vec![
                        k(columns::ACTUATOR + i, 1.0),
                        k(columns::LINK + i, f.link[i]),
                    ];
                    for m in 0..3 {
                        entries.push(k(columns::PLATFORM_JOINT + 3 * i + m, f.platform[i][m]));
                        entries.push(k(columns::BASE_JOINT + 3 * i + m, f.base[i][m]));
                    }
                    for (col, v) in entries {
                        let want = e[(r, col)];
                        assert!(
                            (v - want).abs() <= 1e-12 * e.row(r).amax(),
                            "row {r} column {col}: {v} vs {want}"
                        );
                    }
                }
            }
        }
    }
}
