//! Each error source's share of the variance of each pose component under the design's budget:
//! at the component's worst region pose (largest 3 sigma) and averaged over the region poses.

use super::{Mode, Sensitivities, Source};
use crate::design::ErrorBudget;
use crate::math::Real;

/// Variance shares of the sources (in [`Sensitivities::sources`] order).
#[derive(Debug, Clone, PartialEq)]
pub struct Contributions {
    pub sources: Vec<Source>,
    /// Per component: the region pose with the largest 3 sigma.
    pub worst_pose: [usize; 6],
    /// Per component: that 3 sigma (um or deg), the maximum over region poses.
    pub three_sigma: [Real; 6],
    /// `at_worst[k][s]`: share of source s in var(dX_k) at component k's worst pose.
    pub at_worst: [Vec<Real>; 6],
    /// `mean[k][s]`: the share averaged over region poses.
    pub mean: [Vec<Real>; 6],
}

/// Shares of one (pose, component): w_pks t_s^2 / sum_s w_pks t_s^2 (zeros when it has none).
fn shares(w: &[Real], t: &[Real]) -> Vec<Real> {
    let parts: Vec<Real> = w.iter().zip(t).map(|(w, t)| w * t * t).collect();
    let total: Real = parts.iter().sum();
    if total > 0.0 {
        parts.iter().map(|v| v / total).collect()
    } else {
        vec![0.0; parts.len()]
    }
}

/// The contributions of every source under `budget`.
pub fn contributions(sens: &Sensitivities, budget: &ErrorBudget) -> Contributions {
    let t = sens.tolerances_of(budget);
    let worst = sens.worst_over_poses(Mode::Rss, &t);
    let n = sens.n();
    let at_worst = std::array::from_fn(|k| shares(sens.row(Mode::Rss, worst[k].1, k), &t));
    let mean = std::array::from_fn(|k| {
        let mut m = vec![0.0; n];
        for p in 0..sens.poses {
            for (a, s) in m.iter_mut().zip(shares(sens.row(Mode::Rss, p, k), &t)) {
                *a += s / sens.poses as Real;
            }
        }
        m
    });
    Contributions {
        sources: sens.sources.clone(),
        worst_pose: worst.map(|w| w.1),
        three_sigma: worst.map(|w| w.0),
        at_worst,
        mean,
    }
}

impl Contributions {
    /// Shares summed per group (the same as the per-group analysis), `[k][group]`.
    pub fn per_group(shares: &[Real], sources: &[Source]) -> [Real; 5] {
        let mut out = [0.0; 5];
        for (s, v) in sources.iter().zip(shares) {
            out[s.group.index()] += v;
        }
        out
    }
}
