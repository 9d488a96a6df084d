//! Monte Carlo with per-source tolerances, to confirm an allocation: the draws of
//! [`crate::montecarlo::draw_errors`] (same Philox stream, same order) with each chain's part of
//! each group at its own size, so a per-chain allocation can be checked as well; with one
//! tolerance per group it reproduces `montecarlo::simulate` exactly.

use super::Source;
use crate::error_groups::ErrorGroup;
use crate::math::columns::{ACTUATOR, BASE_JOINT, LINK, PLATFORM_JOINT};
use crate::math::{Mat6x48, Real, ERROR_SOURCES};
use crate::montecarlo::{
    ball_point, block_sums_drawn, max_over_poses, simulate_blocks, stack, to_report_units, McSums,
};
use crate::philox::TrialStream;

/// Per (group, chain) tolerances from per-source ones.
pub fn per_chain_table(sources: &[Source], t: &[Real]) -> [[Real; 6]; 5] {
    let mut out = [[0.0; 6]; 5];
    for (s, &v) in sources.iter().zip(t) {
        for i in s.chains() {
            out[s.group.index()][i] = v;
        }
    }
    out
}

/// One trial's error vector (um) with per-chain sizes `t[group][chain]`.
pub fn draw_errors_per_chain(t: &[[Real; 6]; 5], seed: u64, trial: u64) -> [Real; ERROR_SOURCES] {
    let mut s = TrialStream::new(seed, trial);
    let mut e = [0.0; ERROR_SOURCES];
    let (act, link) = (ErrorGroup::Actuator.index(), ErrorGroup::Link.index());
    for i in 0..6 {
        e[ACTUATOR + i] = t[act][i] * (2.0 * s.next_unit() - 1.0);
    }
    for i in 0..6 {
        e[LINK + i] = t[link][i] * (2.0 * s.next_unit() - 1.0);
    }
    let mut ball = |r: Real| {
        let (a, b, c) = (s.next_unit(), s.next_unit(), s.next_unit());
        ball_point(r, a, b, c)
    };
    for i in 0..6 {
        let p = ball(t[ErrorGroup::PlatformJoint.index()][i]);
        e[PLATFORM_JOINT + 3 * i..PLATFORM_JOINT + 3 * i + 3].copy_from_slice(&p);
    }
    for i in 0..6 {
        let p = ball(t[ErrorGroup::BaseJoint.index()][i]);
        e[BASE_JOINT + 3 * i..BASE_JOINT + 3 * i + 3].copy_from_slice(&p);
    }
    for i in 0..6 {
        let p = ball(t[ErrorGroup::RailAlignment.index()][i]);
        for k in 0..3 {
            e[BASE_JOINT + 3 * i + k] += p[k];
        }
    }
    e
}

/// Monte Carlo sums of `trials` trials under per-chain sizes: the Monte Carlo's block loop
/// ([`simulate_blocks`]) and block sums with these draws.
pub fn simulate_per_chain(es: &[Mat6x48], t: &[[Real; 6]; 5], seed: u64, trials: u64) -> McSums {
    let stacked = stack(es);
    simulate_blocks(es.len(), trials, &|_| {}, |first, count| {
        block_sums_drawn(&stacked, first, count, |trial| {
            draw_errors_per_chain(t, seed, trial)
        })
    })
}

/// What a Monte Carlo says of an allocation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct McCheck {
    pub trials: u64,
    pub seed: u64,
    /// Max over region poses of 3 sigma over trials (um, deg).
    pub three_sigma: [Real; 6],
    /// Largest |dX| over trials and poses (um, deg).
    pub max_abs: [Real; 6],
}

/// Monte Carlo of the region with per-source tolerances `t` (um).
pub fn monte_carlo(
    es: &[Mat6x48],
    sources: &[Source],
    t: &[Real],
    seed: u64,
    trials: u64,
) -> McCheck {
    let table = per_chain_table(sources, t);
    let sums = simulate_per_chain(es, &table, seed, trials.max(2));
    McCheck {
        trials: sums.trials,
        seed,
        three_sigma: max_over_poses(sums.three_sigma()),
        max_abs: max_over_poses(
            sums.max_abs
                .iter()
                .map(|m| std::array::from_fn(|j| to_report_units(j, m[j]))),
        ),
    }
}

/// Relative statistical error (one standard error) of a sample standard deviation from `trials`
/// draws: about 1 / sqrt(2 (N - 1)) (for near-normal data; the sums of uniforms here are).
pub fn relative_standard_error(trials: u64) -> Real {
    1.0 / (2.0 * (trials.max(2) - 1) as Real).sqrt()
}
