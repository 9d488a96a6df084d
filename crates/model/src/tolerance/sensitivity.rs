//! The sensitivities of every (region pose, pose component) to every error source: the variance
//! weights w_pks (var(dX_pk) = sum_s w_pks t_s^2) and the worst-case coefficients a_pks
//! (|dX_pk| <= sum_s a_pks t_s), both in report units (um, deg) per um of tolerance.

use super::{Mode, Target};
use crate::design::ErrorBudget;
use crate::error_groups::ErrorGroup;
use crate::error_model::columns as col;
use crate::math::{Mat6x48, Real};
use crate::montecarlo::ANGLE_TO_DEG;

/// One error source: a whole group (every chain shares its tolerance) or one chain's part of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Source {
    pub group: ErrorGroup,
    /// Chain 0..5, or `None` for the group over all chains.
    pub chain: Option<usize>,
}

impl Source {
    /// The five groups, or the 30 (group, chain) pairs group-major.
    pub fn all(per_chain: bool) -> Vec<Source> {
        ErrorGroup::ALL
            .iter()
            .flat_map(|&group| {
                let chains: Vec<Option<usize>> = if per_chain {
                    (0..6).map(Some).collect()
                } else {
                    vec![None]
                };
                chains.into_iter().map(move |chain| Source { group, chain })
            })
            .collect()
    }

    /// "link", or "link 3" for chain 3 (chains numbered 1 to 6).
    pub fn label(&self) -> String {
        match self.chain {
            None => self.group.name().to_string(),
            Some(i) => format!("{} {}", self.group.name(), i + 1),
        }
    }

    /// The chains this source covers.
    pub fn chains(&self) -> std::ops::Range<usize> {
        match self.chain {
            None => 0..6,
            Some(i) => i..i + 1,
        }
    }

    /// Its share of the group's cost: the cost of a group split per chain is c_g times the
    /// mean over its chains of 1 / t, so a uniform per-chain allocation costs what the group does.
    pub fn cost_weight(&self) -> Real {
        if self.chain.is_some() {
            1.0 / 6.0
        } else {
            1.0
        }
    }

    /// Its tolerance in an error budget (um).
    pub fn tolerance_in(&self, b: &ErrorBudget) -> Real {
        match self.group {
            ErrorGroup::Actuator => b.actuator,
            ErrorGroup::Link => b.link,
            ErrorGroup::PlatformJoint => b.platform_joint,
            ErrorGroup::BaseJoint => b.base_joint,
            ErrorGroup::RailAlignment => b.rail_alignment,
        }
    }
}

/// The columns of E that chain `chain`'s error of group `g` drives (base_joint and
/// rail_alignment share theirs).
pub fn columns(g: ErrorGroup, chain: usize) -> std::ops::Range<usize> {
    match g {
        ErrorGroup::Actuator => col::ACTUATOR + chain..col::ACTUATOR + chain + 1,
        ErrorGroup::Link => col::LINK + chain..col::LINK + chain + 1,
        ErrorGroup::PlatformJoint => {
            col::PLATFORM_JOINT + 3 * chain..col::PLATFORM_JOINT + 3 * chain + 3
        }
        ErrorGroup::BaseJoint | ErrorGroup::RailAlignment => {
            col::BASE_JOINT + 3 * chain..col::BASE_JOINT + 3 * chain + 3
        }
    }
}

/// An error budget with every group set from per-group tolerances (in [`ErrorGroup::ALL`] order).
pub fn budget_from(t: &[Real; 5]) -> ErrorBudget {
    ErrorBudget {
        actuator: t[0],
        link: t[1],
        platform_joint: t[2],
        base_joint: t[3],
        rail_alignment: t[4],
    }
}

/// Variance weights and worst-case coefficients over a region.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivities {
    pub sources: Vec<Source>,
    pub poses: usize,
    /// `variance[(p * 6 + k) * n + s]` = w_pks (report units^2 per um^2).
    pub variance: Vec<Real>,
    /// `worst[(p * 6 + k) * n + s]` = a_pks (report units per um).
    pub worst: Vec<Real>,
}

impl Sensitivities {
    /// From the error matrices of the region poses.
    pub fn from_error_matrices(es: &[Mat6x48], per_chain: bool) -> Sensitivities {
        let sources = Source::all(per_chain);
        let n = sources.len();
        let mut variance = vec![0.0; es.len() * 6 * n];
        let mut worst = vec![0.0; es.len() * 6 * n];
        for (p, e) in es.iter().enumerate() {
            for k in 0..6 {
                let unit = if k < 3 { 1.0 } else { ANGLE_TO_DEG };
                let row = (p * 6 + k) * n;
                for (s, src) in sources.iter().enumerate() {
                    let (mut v, mut a) = (0.0, 0.0);
                    for i in src.chains() {
                        let cols = columns(src.group, i);
                        let sq: Real = cols.clone().map(|j| (unit * e[(k, j)]).powi(2)).sum();
                        v += src.group.kappa() * sq;
                        // Intervals: |E_pkj| per scalar source; balls: the block's norm.
                        a += if src.group.is_interval() {
                            cols.map(|j| (unit * e[(k, j)]).abs()).sum()
                        } else {
                            sq.sqrt()
                        };
                    }
                    variance[row + s] = v;
                    worst[row + s] = a;
                }
            }
        }
        Sensitivities {
            sources,
            poses: es.len(),
            variance,
            worst,
        }
    }

    /// Number of sources.
    pub fn n(&self) -> usize {
        self.sources.len()
    }

    /// The weights of one (pose, component) in the given mode.
    pub fn row(&self, mode: Mode, p: usize, k: usize) -> &[Real] {
        let n = self.n();
        let at = (p * 6 + k) * n;
        match mode {
            Mode::Rss => &self.variance[at..at + n],
            Mode::Worst => &self.worst[at..at + n],
        }
    }

    /// 3 sigma (RSS) or the worst-case bound of component k at pose p under tolerances `t`.
    pub fn measure(&self, mode: Mode, p: usize, k: usize, t: &[Real]) -> Real {
        let w = self.row(mode, p, k);
        match mode {
            Mode::Rss => 3.0 * w.iter().zip(t).map(|(w, t)| w * t * t).sum::<Real>().sqrt(),
            Mode::Worst => w.iter().zip(t).map(|(w, t)| w * t).sum(),
        }
    }

    /// Per component: the maximum over poses of [`Sensitivities::measure`], and that pose.
    pub fn worst_over_poses(&self, mode: Mode, t: &[Real]) -> [(Real, usize); 6] {
        std::array::from_fn(|k| {
            (0..self.poses)
                .map(|p| (self.measure(mode, p, k, t), p))
                .fold(
                    (Real::NEG_INFINITY, 0),
                    |a, b| if b.0 > a.0 { b } else { a },
                )
        })
    }

    /// The largest factor s with `s t` meeting the target everywhere (both measures are
    /// homogeneous of degree 1 in t), and the binding component.
    pub fn uniform_scale(&self, mode: Mode, t: &[Real], target: &Target) -> (Real, usize) {
        let worst = self.worst_over_poses(mode, t);
        (0..6)
            .map(|k| (target.0[k] / worst[k].0, k))
            .fold((Real::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a })
    }

    /// The tolerances of a budget, one per source.
    pub fn tolerances_of(&self, b: &ErrorBudget) -> Vec<Real> {
        self.sources.iter().map(|s| s.tolerance_in(b)).collect()
    }
}
