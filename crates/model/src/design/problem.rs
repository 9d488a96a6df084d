//! The problem around a design: the central region ([`RegionSpec`]), the error budget
//! ([`ErrorBudget`]), the bounds of the free variables ([`Bounds`]) and the other limits
//! ([`Limits`]), each with the defaults of docs/model.md and its validation.

use super::{Design, TaskSpace, Var, MAX_LENGTH_MM};
use crate::error::DesignError;
use crate::error_groups::{CostTable, ToleranceLimits};
use crate::math::Real;
use serde::{Deserialize, Serialize};

/// The central region over which GEAF is averaged (the defaults of docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegionSpec {
    /// Half-width of the box in x (mm).
    pub half_x: Real,
    /// Half-width of the box in y (mm).
    pub half_y: Real,
    /// Half-width of the box in z (mm).
    pub half_z: Real,
    /// Largest orientation angle, degrees.
    pub angle: Real,
    /// Orientation levels per axis, evenly spaced over [-angle, angle].
    pub levels: usize,
    /// Height of the centre as a fraction of the way from z_min to z_max.
    pub height_fraction: Real,
}

impl Default for RegionSpec {
    fn default() -> Self {
        RegionSpec {
            half_x: 50.0,
            half_y: 50.0,
            half_z: 50.0,
            angle: 5.0,
            levels: 3,
            height_fraction: 1.0 / 3.0,
        }
    }
}

impl RegionSpec {
    /// Number of poses: 9 points times levels^3 orientations.
    pub fn pose_count(&self) -> usize {
        9 * self.levels.pow(3)
    }

    /// The orientation levels in radians.
    pub fn angle_levels(&self) -> Vec<Real> {
        let a = self.angle.to_radians();
        if self.levels == 1 {
            return vec![0.0];
        }
        (0..self.levels)
            .map(|k| -a + 2.0 * a * k as Real / (self.levels - 1) as Real)
            .collect()
    }

    fn validate(&self) -> Result<(), DesignError> {
        let bad = |field: &str, value: Real, reason: &str| DesignError::Invalid {
            field: format!("region.{field}"),
            value,
            reason: reason.to_string(),
        };
        for (n, v) in [
            ("half_x", self.half_x),
            ("half_y", self.half_y),
            ("half_z", self.half_z),
            ("angle", self.angle),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(bad(n, v, "must be a finite, non-negative number"));
            }
            if n != "angle" && v > MAX_LENGTH_MM {
                return Err(bad(
                    n,
                    v,
                    &format!("must be at most {MAX_LENGTH_MM:e} mm (the length limit)"),
                ));
            }
        }
        if self.angle >= 90.0 {
            return Err(bad("angle", self.angle, "must be below 90 degrees"));
        }
        if self.levels == 0 || self.levels > 64 {
            return Err(bad(
                "levels",
                self.levels as Real,
                "must be between 1 and 64",
            ));
        }
        if !(self.height_fraction.is_finite() && (0.0..=1.0).contains(&self.height_fraction)) {
            return Err(bad(
                "height_fraction",
                self.height_fraction,
                "must be in [0, 1]",
            ));
        }
        Ok(())
    }
}

/// Largest error size of a `[budget]` entry (um; 1 m): far beyond any tolerance, and small
/// enough that variances and their sums stay finite in f64 and in the GPU's f32.
pub const MAX_ERROR_UM: Real = 1e6;

/// Bytes a Monte Carlo run holds per region pose (its 6 x 48 error matrix, 2,304 bytes, and
/// the per-pose sums of the workers, rounded up).
pub const MC_BYTES_PER_POSE: u64 = 4096;

/// Most memory a Monte Carlo run may hold for its region poses (bytes; 2 GiB): about 524,000
/// poses, `[region] levels` up to 38.
pub const MC_MEMORY_LIMIT: u64 = 2 << 30;

/// Structural error budget of the paper's Table 2 (micrometres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ErrorBudget {
    /// Half-width of the uniform actuator error dLambda_i.
    pub actuator: Real,
    /// Half-width of the uniform link-length error dl_i.
    pub link: Real,
    /// Radius of the ball of the platform-joint error dCB'_i.
    pub platform_joint: Real,
    /// Radius of the ball of the base-joint error dOA_i,0.
    pub base_joint: Real,
    /// Radius of the ball of the rail-alignment error lambda_i da_i.
    pub rail_alignment: Real,
}

impl Default for ErrorBudget {
    fn default() -> Self {
        ErrorBudget {
            actuator: 1.0,
            link: 10.0,
            platform_joint: 10.0,
            base_joint: 10.0,
            rail_alignment: 10.0,
        }
    }
}

impl ErrorBudget {
    fn validate(&self) -> Result<(), DesignError> {
        for (n, v) in [
            ("actuator", self.actuator),
            ("link", self.link),
            ("platform_joint", self.platform_joint),
            ("base_joint", self.base_joint),
            ("rail_alignment", self.rail_alignment),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(DesignError::Invalid {
                    field: format!("budget.{n}"),
                    value: v,
                    reason: "must be a finite, non-negative error size (um)".into(),
                });
            }
            if v > MAX_ERROR_UM {
                return Err(DesignError::Invalid {
                    field: format!("budget.{n}"),
                    value: v,
                    reason: format!("must be at most {MAX_ERROR_UM:e} um (the error-size limit)"),
                });
            }
        }
        if self
            .link
            .max(self.actuator)
            .max(self.platform_joint)
            .max(self.base_joint)
            .max(self.rail_alignment)
            == 0.0
        {
            return Err(DesignError::Invalid {
                field: "budget".into(),
                value: 0.0,
                reason: "every error size is 0: there is no error to propagate (give at least one positive size, um)".into(),
            });
        }
        Ok(())
    }

    /// Variance of each of the 48 error sources (um^2), in the column order of E:
    /// U(-a, a) has a^2/3; each component of a ball of radius r has r^2/5.
    pub fn variances(&self) -> [Real; 48] {
        use crate::math::columns::{ACTUATOR, BASE_JOINT, LINK, PLATFORM_JOINT};
        let mut s = [0.0; 48];
        let ball = |r: Real| r * r / 5.0;
        for i in 0..6 {
            s[ACTUATOR + i] = self.actuator * self.actuator / 3.0;
            s[LINK + i] = self.link * self.link / 3.0;
        }
        for k in 0..18 {
            s[PLATFORM_JOINT + k] = ball(self.platform_joint);
            s[BASE_JOINT + k] = ball(self.base_joint) + ball(self.rail_alignment);
        }
        s
    }
}

/// Bounds of the six free variables, file units (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bounds {
    #[serde(deserialize_with = "crate::pair::two_numbers")]
    pub h: [Real; 2],
    #[serde(deserialize_with = "crate::pair::two_numbers")]
    pub beta: [Real; 2],
    #[serde(deserialize_with = "crate::pair::two_numbers")]
    pub psi: [Real; 2],
    #[serde(deserialize_with = "crate::pair::two_numbers")]
    pub l: [Real; 2],
    #[serde(deserialize_with = "crate::pair::two_numbers")]
    pub r_b: [Real; 2],
    #[serde(deserialize_with = "crate::pair::two_numbers")]
    pub alpha: [Real; 2],
}

/// `[bounds]` as a file gives it: the variables it names; the others take the machine's
/// defaults ([`Bounds::for_machine`]) when the problem is built.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoundsTable {
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub h: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub beta: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub psi: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub l: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub r_b: Option<[Real; 2]>,
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::pair::optional_two_numbers"
    )]
    pub alpha: Option<[Real; 2]>,
}

impl BoundsTable {
    /// The bounds of a machine: the table's, and the machine's defaults for the rest.
    pub fn resolve(&self, r_a: Real, lambda_max: Real) -> Bounds {
        let d = Bounds::for_machine(r_a, lambda_max);
        Bounds {
            h: self.h.unwrap_or(d.h),
            beta: self.beta.unwrap_or(d.beta),
            psi: self.psi.unwrap_or(d.psi),
            l: self.l.unwrap_or(d.l),
            r_b: self.r_b.unwrap_or(d.r_b),
            alpha: self.alpha.unwrap_or(d.alpha),
        }
    }
}

impl From<Bounds> for BoundsTable {
    fn from(b: Bounds) -> BoundsTable {
        BoundsTable {
            h: Some(b.h),
            beta: Some(b.beta),
            psi: Some(b.psi),
            l: Some(b.l),
            r_b: Some(b.r_b),
            alpha: Some(b.alpha),
        }
    }
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            h: [150.0, 400.0],
            beta: [10.0, 70.0],
            psi: [20.0, 110.0],
            l: [600.0, 1400.0],
            r_b: [100.0, 700.0],
            alpha: [-40.0, 40.0],
        }
    }
}

/// The machine the default bounds ([`Bounds::default`]) were drawn for, the paper's: base
/// radius r_a = 1000 mm and stroke lambda_max = 800 mm.
pub const DEFAULT_BOUNDS_MACHINE: [Real; 2] = [1000.0, 800.0];

impl Bounds {
    /// The default bounds of a machine of base radius `r_a` and stroke `lambda_max` (mm): those
    /// of [`Bounds::default`] with h and r_b in proportion to r_a (so r_b <= 0.7 r_a), l in
    /// proportion to r_a + lambda_max, both against [`DEFAULT_BOUNDS_MACHINE`], and the angles
    /// as they are. The paper's machine gets the defaults themselves.
    pub fn for_machine(r_a: Real, lambda_max: Real) -> Bounds {
        let d = Bounds::default();
        let [ra0, lm0] = DEFAULT_BOUNDS_MACHINE;
        let radial = r_a / ra0;
        let reach = (r_a + lambda_max) / (ra0 + lm0);
        Bounds {
            h: d.h.map(|v| v * radial),
            r_b: d.r_b.map(|v| v * radial),
            l: d.l.map(|v| v * reach),
            ..d
        }
    }

    /// The [lo, hi] of a variable.
    pub fn of(&self, v: Var) -> [Real; 2] {
        match v {
            Var::H => self.h,
            Var::Beta => self.beta,
            Var::Psi => self.psi,
            Var::L => self.l,
            Var::RB => self.r_b,
            Var::Alpha => self.alpha,
        }
    }

    /// Lower bounds in [`Var::ALL`] order.
    pub fn lower(&self) -> [Real; 6] {
        Var::ALL.map(|v| self.of(v)[0])
    }

    /// Upper bounds in [`Var::ALL`] order.
    pub fn upper(&self) -> [Real; 6] {
        Var::ALL.map(|v| self.of(v)[1])
    }

    /// Every interval finite, lo < hi, and inside its variable's valid range
    /// ([`Var::valid_range`], `r_a` of the design), so that nothing the optimiser or a sweep
    /// picks inside the bounds is refused when read back.
    fn validate(&self, r_a: Real) -> Result<(), DesignError> {
        for v in Var::ALL {
            let [lo, hi] = self.of(v);
            let field = format!("bounds.{}", v.name());
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DesignError::Invalid {
                    field,
                    value: if lo.is_finite() { hi } else { lo },
                    reason: format!("must be finite with lo < hi, got [{lo}, {hi}]"),
                });
            }
            if v.unit() == "mm" && hi > MAX_LENGTH_MM {
                return Err(DesignError::Invalid {
                    field,
                    value: hi,
                    reason: format!(
                        "the upper bound must be at most {MAX_LENGTH_MM:e} mm (the length limit)"
                    ),
                });
            }
            let range = v.valid_range(r_a);
            for (end, value) in [("lower", lo), ("upper", hi)] {
                if !range.contains(value) {
                    return Err(DesignError::Invalid {
                        field: field.clone(),
                        value,
                        reason: format!(
                            "the {end} bound must lie in {}'s valid range {range} ({})",
                            v.name(),
                            v.unit()
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Other design limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Smallest allowed chord between neighbouring spherical joints (mm).
    pub joint_spacing: Real,
    /// Smallest allowed distance between neighbouring rails, the width of a prismatic actuator
    /// (mm; the `actuator_spacing` constraint).
    pub actuator_width: Real,
    /// Smallest allowed distance of a link from another chain's rail or link at every region
    /// pose (mm; the `link_interference` constraint).
    pub link_clearance: Real,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            joint_spacing: 100.0,
            actuator_width: 100.0,
            link_clearance: 50.0,
        }
    }
}

impl Limits {
    fn validate(&self) -> Result<(), DesignError> {
        for (name, value) in [
            ("joint_spacing", self.joint_spacing),
            ("actuator_width", self.actuator_width),
            ("link_clearance", self.link_clearance),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(DesignError::Invalid {
                    field: format!("limits.{name}"),
                    value,
                    reason: "must be a finite, non-negative length (mm)".into(),
                });
            }
            if value > MAX_LENGTH_MM {
                return Err(DesignError::Invalid {
                    field: format!("limits.{name}"),
                    value,
                    reason: format!("must be at most {MAX_LENGTH_MM:e} mm (the length limit)"),
                });
            }
        }
        Ok(())
    }
}

/// A design with the problem around it: what a design file holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem {
    pub design: Design,
    pub region: RegionSpec,
    pub budget: ErrorBudget,
    pub bounds: Bounds,
    pub limits: Limits,
    /// `[cost]`: coefficients of the tolerance cost ([`crate::tolerance`]).
    pub cost: CostTable,
    /// `[tolerance_limits]`: process limits of the tolerance allocation.
    pub tolerance_limits: ToleranceLimits,
    /// `[task]`: the task space every design must serve (the constraint `task`); None: no
    /// such constraint.
    pub task: Option<TaskSpace>,
}

impl Problem {
    /// A problem with the defaults of docs/model.md around `design`.
    pub fn new(design: Design) -> Problem {
        Problem {
            design,
            region: RegionSpec::default(),
            budget: ErrorBudget::default(),
            bounds: Bounds::for_machine(design.r_a, design.lambda_max),
            limits: Limits::default(),
            cost: CostTable::default(),
            tolerance_limits: ToleranceLimits::default(),
            task: None,
        }
    }

    /// The same problem around another design.
    pub fn with_design(&self, design: Design) -> Problem {
        Problem { design, ..*self }
    }

    /// Bytes a Monte Carlo run over this problem's region would hold
    /// ([`MC_BYTES_PER_POSE`] per region pose).
    pub fn montecarlo_bytes(&self) -> u64 {
        self.region.pose_count() as u64 * MC_BYTES_PER_POSE
    }

    /// Refuse a region whose Monte Carlo would hold more than [`MC_MEMORY_LIMIT`] (checked
    /// before any work, so that the run never aborts on an allocation).
    pub fn check_montecarlo_memory(&self) -> Result<(), DesignError> {
        let bytes = self.montecarlo_bytes();
        if bytes <= MC_MEMORY_LIMIT {
            return Ok(());
        }
        let poses = self.region.pose_count();
        let most = (1..=64usize)
            .take_while(|&n| (9 * n.pow(3)) as u64 * MC_BYTES_PER_POSE <= MC_MEMORY_LIMIT)
            .last()
            .unwrap_or(1);
        Err(DesignError::Invalid {
            field: "region.levels".into(),
            value: self.region.levels as Real,
            reason: format!(
                "a Monte Carlo over its {poses} region poses would hold {} MiB ({poses} poses x \
                 {MC_BYTES_PER_POSE} bytes), above the limit of {} MiB: use levels <= {most}",
                bytes >> 20,
                MC_MEMORY_LIMIT >> 20
            ),
        })
    }

    /// The design lies inside its bounds (to rounding of the degrees' round trip): checked where
    /// it is a search's start (optimise, pareto, sweep), which moves it only inside them, so a
    /// start outside is a mistake in the file. Analyses of one design (geaf, eaf, ...) take any.
    pub fn design_within_bounds(&self) -> Result<(), DesignError> {
        for v in Var::ALL {
            let x = self.design.get(v);
            let [lo, hi] = self.bounds.of(v);
            let slack = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
            if !(x >= lo - slack && x <= hi + slack) {
                return Err(DesignError::Invalid {
                    field: v.name().to_string(),
                    value: x,
                    reason: format!(
                        "the start design lies outside its bounds [{lo}, {hi}] {} (`[bounds]`, \
                         or the defaults for r_a and lambda_max): widen the bounds or move the \
                         design inside",
                        v.unit()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Validate the design and every table.
    pub fn validate(&self) -> Result<(), DesignError> {
        self.design.validate()?;
        self.region.validate()?;
        self.budget.validate()?;
        self.bounds.validate(self.design.r_a)?;
        self.cost.validate()?;
        self.tolerance_limits.validate()?;
        if let Some(t) = &self.task {
            t.validate()?;
        }
        self.limits.validate()
    }
}
