//! The design of a HexaSlide: its eight architecture variables, and the problem around it
//! (central region, error budget, bounds, limits) as read from a design file.

use crate::error::DesignError;
use crate::error_groups::{CostTable, ToleranceLimits};
use crate::math::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The eight architecture variables of MODEL.md. Lengths in mm, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    /// Radius of the circle through the rail start points A_i,0.
    pub r_a: Real,
    /// Actuator stroke.
    pub lambda_max: Real,
    /// Chord between the two rail start points of one pair.
    pub h: Real,
    /// Rail inclination above the base plane (rad).
    pub beta: Real,
    /// Angle at the platform centre between the two B points of one pair (rad).
    pub psi: Real,
    /// Link length.
    pub l: Real,
    /// Radius of the circle through the platform points B_i.
    pub r_b: Real,
    /// Splay of the rails of a pair about the vertical (rad).
    pub alpha: Real,
}

/// The six free design variables (the ones the optimiser and sweeps move).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    H,
    Beta,
    Psi,
    L,
    RB,
    Alpha,
}

impl Var {
    /// All free variables in file order.
    pub const ALL: [Var; 6] = [Var::H, Var::Beta, Var::Psi, Var::L, Var::RB, Var::Alpha];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Var::H => "h",
            Var::Beta => "beta",
            Var::Psi => "psi",
            Var::L => "l",
            Var::RB => "r_b",
            Var::Alpha => "alpha",
        }
    }

    /// Parse a variable name as written in files.
    pub fn from_name(name: &str) -> Option<Var> {
        Var::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Whether the variable is an angle (degrees in files, radians inside).
    pub fn is_angle(self) -> bool {
        matches!(self, Var::Beta | Var::Psi | Var::Alpha)
    }

    /// Unit as shown to users.
    pub fn unit(self) -> &'static str {
        if self.is_angle() {
            "deg"
        } else {
            "mm"
        }
    }

    /// Index in [`Var::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl Design {
    /// Build from file units (lengths mm, angles degrees).
    #[allow(clippy::too_many_arguments)]
    pub fn from_degrees(
        r_a: Real,
        lambda_max: Real,
        h: Real,
        beta_deg: Real,
        psi_deg: Real,
        l: Real,
        r_b: Real,
        alpha_deg: Real,
    ) -> Design {
        Design {
            r_a,
            lambda_max,
            h,
            beta: beta_deg.to_radians(),
            psi: psi_deg.to_radians(),
            l,
            r_b,
            alpha: alpha_deg.to_radians(),
        }
    }

    /// The paper's initial design (Table 1, with the reconstructed R_A = 1000, lambda_max = 800).
    pub fn paper_initial() -> Design {
        Design::from_degrees(1000.0, 800.0, 220.0, 30.0, 83.6, 992.8, 165.0, 0.0)
    }

    /// The paper's optimum design (Table 1).
    pub fn paper_optimum() -> Design {
        Design::from_degrees(1000.0, 800.0, 188.9, 56.4, 105.6, 927.9, 630.1, 26.88)
    }

    /// Value of a free variable in file units (mm or degrees).
    pub fn get(&self, v: Var) -> Real {
        match v {
            Var::H => self.h,
            Var::Beta => self.beta.to_degrees(),
            Var::Psi => self.psi.to_degrees(),
            Var::L => self.l,
            Var::RB => self.r_b,
            Var::Alpha => self.alpha.to_degrees(),
        }
    }

    /// Set a free variable from file units (mm or degrees).
    pub fn set(&mut self, v: Var, value: Real) {
        match v {
            Var::H => self.h = value,
            Var::Beta => self.beta = value.to_radians(),
            Var::Psi => self.psi = value.to_radians(),
            Var::L => self.l = value,
            Var::RB => self.r_b = value,
            Var::Alpha => self.alpha = value.to_radians(),
        }
    }

    /// The six free variables in file units, in [`Var::ALL`] order.
    pub fn free_vector(&self) -> [Real; 6] {
        Var::ALL.map(|v| self.get(v))
    }

    /// A copy with the six free variables replaced (file units, [`Var::ALL`] order).
    pub fn with_free_vector(&self, x: &[Real]) -> Design {
        let mut d = *self;
        for (v, &value) in Var::ALL.iter().zip(x) {
            d.set(*v, value);
        }
        d
    }

    /// Check that the design describes a buildable geometry (not the optimisation bounds,
    /// which are constraints).
    pub fn validate(&self) -> Result<(), DesignError> {
        let file = |field: &str, value: Real, reason: &str| DesignError::Invalid {
            field: field.to_string(),
            value,
            reason: reason.to_string(),
        };
        let lengths = [
            ("r_a", self.r_a),
            ("lambda_max", self.lambda_max),
            ("h", self.h),
            ("l", self.l),
            ("r_b", self.r_b),
        ];
        for (name, v) in lengths {
            if !v.is_finite() {
                return Err(file(name, v, "must be a finite number"));
            }
            if v <= 0.0 {
                return Err(file(name, v, "must be a positive length (mm)"));
            }
        }
        for (name, v) in [
            ("beta", self.beta),
            ("psi", self.psi),
            ("alpha", self.alpha),
        ] {
            if !v.is_finite() {
                return Err(file(name, v.to_degrees(), "must be a finite number"));
            }
        }
        if self.r_a <= self.h / 2.0 {
            return Err(file(
                "r_a",
                self.r_a,
                &format!(
                    "must exceed h/2 = {} mm (the rail start points lie on the circle of radius r_a)",
                    self.h / 2.0
                ),
            ));
        }
        let deg = |r: Real| r.to_degrees();
        if !(self.beta > 0.0 && deg(self.beta) <= 90.0) {
            return Err(file("beta", deg(self.beta), "must be in (0, 90] degrees"));
        }
        if !(self.psi > 0.0 && deg(self.psi) < 120.0) {
            return Err(file(
                "psi",
                deg(self.psi),
                "must be in (0, 120) degrees (the pairs are 120 degrees apart)",
            ));
        }
        if !(deg(self.alpha) > -90.0 && deg(self.alpha) < 90.0) {
            return Err(file(
                "alpha",
                deg(self.alpha),
                "must be in (-90, 90) degrees",
            ));
        }
        Ok(())
    }
}

/// The eight design values in file units (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignValues {
    pub r_a: f64,
    pub lambda_max: f64,
    pub h: f64,
    pub beta: f64,
    pub psi: f64,
    pub l: f64,
    pub r_b: f64,
    pub alpha: f64,
}

impl From<&Design> for DesignValues {
    fn from(d: &Design) -> DesignValues {
        DesignValues {
            r_a: d.r_a,
            lambda_max: d.lambda_max,
            h: d.get(Var::H),
            beta: d.get(Var::Beta),
            psi: d.get(Var::Psi),
            l: d.get(Var::L),
            r_b: d.get(Var::RB),
            alpha: d.get(Var::Alpha),
        }
    }
}

/// The central region over which GEAF is averaged (MODEL.md defaults).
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
        }
        Ok(())
    }

    /// Variance of each of the 48 error sources (um^2), in the column order of E:
    /// U(-a, a) has a^2/3; each component of a ball of radius r has r^2/5.
    pub fn variances(&self) -> [Real; 48] {
        let mut s = [0.0; 48];
        let ball = |r: Real| r * r / 5.0;
        for i in 0..6 {
            s[i] = self.actuator * self.actuator / 3.0;
            s[6 + i] = self.link * self.link / 3.0;
        }
        for k in 0..18 {
            s[12 + k] = ball(self.platform_joint);
            s[30 + k] = ball(self.base_joint) + ball(self.rail_alignment);
        }
        s
    }
}

/// Bounds of the six free variables, file units (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bounds {
    pub h: [Real; 2],
    pub beta: [Real; 2],
    pub psi: [Real; 2],
    pub l: [Real; 2],
    pub r_b: [Real; 2],
    pub alpha: [Real; 2],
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

impl Bounds {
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

    fn validate(&self) -> Result<(), DesignError> {
        for v in Var::ALL {
            let [lo, hi] = self.of(v);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DesignError::Invalid {
                    field: format!("bounds.{}", v.name()),
                    value: if lo.is_finite() { hi } else { lo },
                    reason: format!("must be finite with lo < hi, got [{lo}, {hi}]"),
                });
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
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            joint_spacing: 100.0,
        }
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
    /// `[cost]`: coefficients of the tolerance cost (crate::tolerance).
    pub cost: CostTable,
    /// `[tolerance_limits]`: process limits of the tolerance allocation.
    pub tolerance_limits: ToleranceLimits,
}

impl Problem {
    /// A problem with MODEL.md defaults around `design`.
    pub fn new(design: Design) -> Problem {
        Problem {
            design,
            region: RegionSpec::default(),
            budget: ErrorBudget::default(),
            bounds: Bounds::default(),
            limits: Limits::default(),
            cost: CostTable::default(),
            tolerance_limits: ToleranceLimits::default(),
        }
    }

    /// The same problem around another design.
    pub fn with_design(&self, design: Design) -> Problem {
        Problem { design, ..*self }
    }

    /// Parse a design file's text. `origin` names the file in error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Problem, DesignError> {
        let raw: DesignFile = toml::from_str(text).map_err(|e| DesignError::Parse {
            file: origin.to_string(),
            message: e.to_string(),
        })?;
        let p = raw.into_problem();
        p.validate().map_err(|e| e.in_file(origin))?;
        Ok(p)
    }

    /// Read and validate a design file.
    pub fn load(path: &Path) -> Result<Problem, DesignError> {
        let text = std::fs::read_to_string(path).map_err(|e| DesignError::Io {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Problem::from_toml_str(&text, &path.display().to_string())
    }

    /// Validate the design and every table.
    pub fn validate(&self) -> Result<(), DesignError> {
        self.design.validate()?;
        self.region.validate()?;
        self.budget.validate()?;
        self.bounds.validate()?;
        self.cost.validate()?;
        self.tolerance_limits.validate()?;
        if !(self.limits.joint_spacing.is_finite() && self.limits.joint_spacing >= 0.0) {
            return Err(DesignError::Invalid {
                field: "limits.joint_spacing".into(),
                value: self.limits.joint_spacing,
                reason: "must be a finite, non-negative length (mm)".into(),
            });
        }
        Ok(())
    }

    /// The design file text (TOML) of this problem; non-default tables are written too.
    pub fn to_toml(&self) -> String {
        let f = DesignFile::from_problem(self);
        toml::to_string(&f).expect("a design file always serialises")
    }
}

/// The on-disk layout of a design file (CLI.md).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    pub r_a: Real,
    pub lambda_max: Real,
    pub h: Real,
    pub beta: Real,
    pub psi: Real,
    pub l: Real,
    pub r_b: Real,
    pub alpha: Real,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<RegionSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget: Option<ErrorBudget>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Bounds>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<Limits>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<CostTable>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance_limits: Option<ToleranceLimits>,
}

impl DesignFile {
    fn into_problem(self) -> Problem {
        Problem {
            design: Design::from_degrees(
                self.r_a,
                self.lambda_max,
                self.h,
                self.beta,
                self.psi,
                self.l,
                self.r_b,
                self.alpha,
            ),
            region: self.region.unwrap_or_default(),
            budget: self.budget.unwrap_or_default(),
            bounds: self.bounds.unwrap_or_default(),
            limits: self.limits.unwrap_or_default(),
            cost: self.cost.unwrap_or_default(),
            tolerance_limits: self.tolerance_limits.unwrap_or_default(),
        }
    }

    fn from_problem(p: &Problem) -> DesignFile {
        let d = &p.design;
        DesignFile {
            r_a: d.r_a,
            lambda_max: d.lambda_max,
            h: d.h,
            beta: d.beta.to_degrees(),
            psi: d.psi.to_degrees(),
            l: d.l,
            r_b: d.r_b,
            alpha: d.alpha.to_degrees(),
            region: (p.region != RegionSpec::default()).then_some(p.region),
            budget: (p.budget != ErrorBudget::default()).then_some(p.budget),
            bounds: (p.bounds != Bounds::default()).then_some(p.bounds),
            limits: (p.limits != Limits::default()).then_some(p.limits),
            cost: (p.cost != CostTable::default()).then_some(p.cost),
            tolerance_limits: (p.tolerance_limits != ToleranceLimits::default())
                .then_some(p.tolerance_limits),
        }
    }
}
