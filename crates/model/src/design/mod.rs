//! The design of a HexaSlide: its eight architecture variables ([`Design`], radians inside;
//! [`DesignValues`], the file-unit form with degrees), the six free variables ([`Var`]), and the
//! problem around a design ([`Problem`]: region, error budget, bounds, limits) as read from and
//! written to a design file ([`DesignFile`]).
//!
//! * `mod.rs`: [`Design`] and [`Var`] (the paper's two designs are in [`crate::paper`]).
//! * `values.rs`: [`DesignValues`], with conversions both ways.
//! * `problem.rs`: [`Problem`] and its tables, with their validation.
//! * `task.rs`: [`TaskSpace`], the optional `[task]` table, with its validation.
//! * `file.rs`: the design file (TOML) layout, reading and writing.

mod file;
mod problem;
mod task;
mod values;

pub use file::DesignFile;
pub use problem::{
    Bounds, BoundsTable, ErrorBudget, Limits, Problem, RegionSpec, DEFAULT_BOUNDS_MACHINE,
    MAX_ERROR_UM, MC_BYTES_PER_POSE, MC_MEMORY_LIMIT,
};
pub use task::{
    circle_points, TaskShape, TaskSpace, DEFAULT_TASK_GRID, DEFAULT_TASK_LEVELS,
    MAX_ERROR_COMPONENTS, MAX_TASK_POSES, TASK_GRID_RANGE, TASK_LEVELS_RANGE,
};
pub use values::DesignValues;

use crate::error::DesignError;
use crate::math::Real;

/// Largest length a design, a bound, a limit or a region may give (mm; 1 km): far beyond any
/// machine, and small enough that no product or square of lengths overflows, in f64 or in the
/// GPU's f32.
pub const MAX_LENGTH_MM: Real = 1e6;

/// Smallest length a design may give (mm; 1 nm): below it the geometry's products of lengths
/// lose every significant digit against the others (a platform radius of 1e-200 mm made the
/// kinematics spin forever), and no machine is that small.
pub const MIN_LENGTH_MM: Real = 1e-6;

/// An interval of valid values, each end open or closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidRange {
    pub lo: Real,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    pub hi: Real,
    /// Whether `hi` itself is excluded.
    pub hi_open: bool,
}

impl ValidRange {
    /// Whether `v` lies in the range (false for NaN).
    pub fn contains(&self, v: Real) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        above && below
    }
}

impl std::fmt::Display for ValidRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (l, r) = (
            if self.lo_open { '(' } else { '[' },
            if self.hi_open { ')' } else { ']' },
        );
        if self.hi.is_infinite() {
            write!(f, "{l}{}, infinity)", self.lo)
        } else {
            write!(f, "{l}{}, {}{r}", self.lo, self.hi)
        }
    }
}

/// The eight architecture variables of docs/model.md. Lengths in mm, angles in radians.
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

    /// The range of values that describe a buildable HexaSlide (file units), given the design's
    /// `r_a` (mm; `h` must stay below the diameter 2 r_a). Design files and `[bounds]` are
    /// checked against it.
    pub fn valid_range(self, r_a: Real) -> ValidRange {
        let open = |lo: Real, hi: Real| ValidRange {
            lo,
            lo_open: true,
            hi,
            hi_open: true,
        };
        let length = |hi: Real| ValidRange {
            lo: MIN_LENGTH_MM,
            lo_open: false,
            hi,
            hi_open: hi < MAX_LENGTH_MM,
        };
        match self {
            Var::H => length(2.0 * r_a),
            Var::Beta => ValidRange {
                hi_open: false,
                ..open(0.0, 90.0)
            },
            Var::Psi => open(0.0, 120.0),
            Var::L | Var::RB => length(MAX_LENGTH_MM),
            Var::Alpha => open(-90.0, 90.0),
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
            if v < MIN_LENGTH_MM {
                return Err(file(
                    name,
                    v,
                    &format!("must be at least {MIN_LENGTH_MM:e} mm (the smallest length)"),
                ));
            }
            if v > MAX_LENGTH_MM {
                return Err(file(
                    name,
                    v,
                    &format!("must be at most {MAX_LENGTH_MM:e} mm (the length limit)"),
                ));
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
        // The limits are compared in radians, converted as the file's degrees are: a file's
        // `psi = 120` becomes exactly 120_f64.to_radians() and is refused (its round trip to
        // degrees, 119.99999999999999, would pass).
        let deg = |r: Real| r.to_degrees();
        let rad = |d: Real| d.to_radians();
        if !(self.beta > 0.0 && self.beta <= rad(90.0)) {
            return Err(file("beta", deg(self.beta), "must be in (0, 90] degrees"));
        }
        if !(self.psi > 0.0 && self.psi < rad(120.0)) {
            return Err(file(
                "psi",
                deg(self.psi),
                "must be in (0, 120) degrees (the pairs are 120 degrees apart)",
            ));
        }
        if !(self.alpha > rad(-90.0) && self.alpha < rad(90.0)) {
            return Err(file(
                "alpha",
                deg(self.alpha),
                "must be in (-90, 90) degrees",
            ));
        }
        Ok(())
    }
}
