//! Tolerance analysis and allocation (docs/model.md, "Tolerance allocation").
//!
//! With independent sources the variance of pose component k at region pose p is
//! `sum_s w_pks t_s^2`, a sum over the error sources s (the five groups of Table 2, or each
//! group of each chain), so
//! * [`contributions()`]: each source's share of that variance, at each component's worst pose and
//!   averaged over the region;
//! * [`allocation`]: the tolerances minimising `sum c_s / t_s` under a 3-sigma target at every
//!   region pose and component, a second-order cone program (RSS) or a linear program (worst-case
//!   stack) solved by Clarabel, with its duality gap as certificate;
//! * [`tradeoff`]: the optimal cost against the target scaled from 0.5x to 2x;
//! * [`check`]: Monte Carlo with per-chain tolerances, to confirm an allocation.
//!
//! Units: tolerances in um; pose components in report units (x, y, z in um, angles in degrees).

pub mod allocation;
pub mod check;
pub mod contributions;
pub mod sensitivity;
pub mod tradeoff;

pub use allocation::{allocate, allocate_problem, allocation_cost, Active, Allocation};
pub use contributions::{contributions, Contributions};
pub use sensitivity::{Sensitivities, Source};

use crate::error::AnalysisError;
use crate::math::Real;
use thiserror::Error;

/// Names of the six pose components as in reports.
pub const COMPONENTS: [&str; 6] = ["x", "y", "z", "theta_x", "theta_y", "theta_z"];
/// Units of the six pose components.
pub const COMPONENT_UNITS: [&str; 6] = ["um", "um", "um", "deg", "deg", "deg"];

/// How the errors of the sources add up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// 3 sqrt(sum_s w_pks t_s^2) <= T_k: a second-order cone per (pose, component).
    #[default]
    Rss,
    /// sum_j |E_pkj| t_g(j) (intervals) + sum_blocks ||E_pk,block|| t_g (balls) <= T_k: linear.
    Worst,
}

impl Mode {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Rss => "rss",
            Mode::Worst => "worst",
        }
    }
}

/// Targets of the six pose components (3 sigma in RSS mode, the bound in worst-case mode):
/// x, y, z in um, theta_x, theta_y, theta_z in degrees.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Target(pub [Real; 6]);

/// The range of a position target (um): from 1 nm to the budget's error-size limit
/// ([`crate::design::MAX_ERROR_UM`]), beyond which no allocation could be written as a budget.
pub const TARGET_POSITION_UM: [Real; 2] = [1e-3, crate::design::MAX_ERROR_UM];
/// The range of an orientation target (deg): from 1e-7 deg (about 1 nm over a metre) to 10 deg.
pub const TARGET_ANGLE_DEG: [Real; 2] = [1e-7, 10.0];

impl Target {
    /// A target whose position values lie in [`TARGET_POSITION_UM`] and whose orientation
    /// values lie in [`TARGET_ANGLE_DEG`] (a target of 1e155 um or 1e-100 um is refused here,
    /// not met by tolerances of 0 or by a solver that cannot converge).
    pub fn new(values: [Real; 6]) -> Result<Target, ToleranceError> {
        for (k, &v) in values.iter().enumerate() {
            let (range, unit) = if k < 3 {
                (TARGET_POSITION_UM, "um")
            } else {
                (TARGET_ANGLE_DEG, "deg")
            };
            if !(range[0]..=range[1]).contains(&v) {
                return Err(ToleranceError::BadTarget {
                    component: COMPONENTS[k],
                    value: v,
                    range,
                    unit,
                });
            }
        }
        Ok(Target(values))
    }

    /// The target with every value multiplied by `f`.
    pub fn scaled(&self, f: Real) -> Target {
        Target(self.0.map(|v| v * f))
    }
}

/// Why a tolerance analysis or allocation failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ToleranceError {
    /// The region or a region pose cannot be used by the error model.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A target value outside its range.
    #[error(
        "target for {component} = {}: must be in [{}, {}] {unit}",
        crate::error::Shown(*value),
        crate::error::Shown(range[0]),
        crate::error::Shown(range[1])
    )]
    BadTarget {
        component: &'static str,
        value: Real,
        range: [Real; 2],
        unit: &'static str,
    },
    /// Even at the lower tolerance limits the target is missed.
    #[error(
        "target {target} {unit} for {component} cannot be met: at the lower tolerance limits it \
         is already {achieved:.6} {unit} (region pose {pose}); loosen the target or lower \
         [tolerance_limits]"
    )]
    Infeasible {
        component: &'static str,
        unit: &'static str,
        target: Real,
        achieved: Real,
        pose: usize,
    },
    /// A source that no pose component sees has no finite optimal tolerance.
    #[error("{source_name} does not move the platform in any region pose: its tolerance is unbounded (give it an upper limit in [tolerance_limits])")]
    Unbounded { source_name: String },
    /// The conic solver did not reach an optimum.
    #[error(
        "the conic solver (Clarabel) stopped with status {status} on the allocation for target \
         {target:?} (um, deg): the target, [cost] or [tolerance_limits] span too many orders of \
         magnitude"
    )]
    Solver { status: String, target: [Real; 6] },
}
