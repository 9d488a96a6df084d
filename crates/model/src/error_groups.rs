//! The five error groups of the paper's Table 2 (actuator, link, platform_joint, base_joint,
//! rail_alignment) and the design file's per-group tolerance tables: `[cost]` (the coefficients
//! c_g of the tolerance cost sum c_g / t_g) and `[tolerance_limits]` (process limits [lo, hi] in
//! um). This module sits below `design` (which holds the tables) and `tolerance` (which uses them).

use crate::error::DesignError;
use crate::math::Real;
use serde::{Deserialize, Serialize};

/// One error group of Table 2. base_joint and rail_alignment share E's columns 30..47 with
/// separate tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorGroup {
    Actuator,
    Link,
    PlatformJoint,
    BaseJoint,
    RailAlignment,
}

impl ErrorGroup {
    /// Every group in file order.
    pub const ALL: [ErrorGroup; 5] = [
        ErrorGroup::Actuator,
        ErrorGroup::Link,
        ErrorGroup::PlatformJoint,
        ErrorGroup::BaseJoint,
        ErrorGroup::RailAlignment,
    ];

    /// The key used in design files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ErrorGroup::Actuator => "actuator",
            ErrorGroup::Link => "link",
            ErrorGroup::PlatformJoint => "platform_joint",
            ErrorGroup::BaseJoint => "base_joint",
            ErrorGroup::RailAlignment => "rail_alignment",
        }
    }

    /// Index in [`ErrorGroup::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the group's errors are uniform in an interval (else uniform in a ball).
    pub fn is_interval(self) -> bool {
        matches!(self, ErrorGroup::Actuator | ErrorGroup::Link)
    }

    /// Variance of one component per squared tolerance: 1/3 for U(-t, t), 1/5 per component
    /// of a ball of radius t.
    pub fn kappa(self) -> Real {
        if self.is_interval() {
            1.0 / 3.0
        } else {
            1.0 / 5.0
        }
    }
}

/// `[cost]`: the coefficient c_g of each group in the tolerance cost sum c_g / t_g (t in um).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostTable {
    pub actuator: Real,
    pub link: Real,
    pub platform_joint: Real,
    pub base_joint: Real,
    pub rail_alignment: Real,
}

impl Default for CostTable {
    fn default() -> Self {
        CostTable {
            actuator: 1.0,
            link: 1.0,
            platform_joint: 1.0,
            base_joint: 1.0,
            rail_alignment: 1.0,
        }
    }
}

impl CostTable {
    /// The coefficient of a group.
    pub fn of(&self, g: ErrorGroup) -> Real {
        match g {
            ErrorGroup::Actuator => self.actuator,
            ErrorGroup::Link => self.link,
            ErrorGroup::PlatformJoint => self.platform_joint,
            ErrorGroup::BaseJoint => self.base_joint,
            ErrorGroup::RailAlignment => self.rail_alignment,
        }
    }

    /// Every coefficient must be positive and finite (a free tolerance would be unbounded).
    pub fn validate(&self) -> Result<(), DesignError> {
        for g in ErrorGroup::ALL {
            let v = self.of(g);
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::Invalid {
                    field: format!("cost.{}", g.name()),
                    value: v,
                    reason: "must be a positive, finite cost coefficient".into(),
                });
            }
        }
        Ok(())
    }
}

/// `[tolerance_limits]`: process limits `[lo, hi]` (um) per group; a missing group is free.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ToleranceLimits {
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub actuator: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub link: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub platform_joint: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub base_joint: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub rail_alignment: Option<[Real; 2]>,
}

impl ToleranceLimits {
    /// The limits of a group as given in the file.
    pub fn get(&self, g: ErrorGroup) -> Option<[Real; 2]> {
        match g {
            ErrorGroup::Actuator => self.actuator,
            ErrorGroup::Link => self.link,
            ErrorGroup::PlatformJoint => self.platform_joint,
            ErrorGroup::BaseJoint => self.base_joint,
            ErrorGroup::RailAlignment => self.rail_alignment,
        }
    }

    /// Set the limits of a group.
    pub fn set(&mut self, g: ErrorGroup, v: Option<[Real; 2]>) {
        match g {
            ErrorGroup::Actuator => self.actuator = v,
            ErrorGroup::Link => self.link = v,
            ErrorGroup::PlatformJoint => self.platform_joint = v,
            ErrorGroup::BaseJoint => self.base_joint = v,
            ErrorGroup::RailAlignment => self.rail_alignment = v,
        }
    }

    /// The limits of a group, `[0, inf]` when free.
    pub fn of(&self, g: ErrorGroup) -> [Real; 2] {
        self.get(g).unwrap_or([0.0, Real::INFINITY])
    }

    /// Each given pair needs 0 <= lo < hi, both finite.
    pub fn validate(&self) -> Result<(), DesignError> {
        for g in ErrorGroup::ALL {
            let Some([lo, hi]) = self.get(g) else {
                continue;
            };
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
                return Err(DesignError::Invalid {
                    field: format!("tolerance_limits.{}", g.name()),
                    value: if lo.is_finite() && lo >= 0.0 { hi } else { lo },
                    reason: format!(
                        "must be [lo, hi] in um with 0 <= lo < hi, both finite, got [{lo}, {hi}]"
                    ),
                });
            }
        }
        Ok(())
    }
}
