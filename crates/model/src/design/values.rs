//! [`DesignValues`]: the eight design values in file units (mm, degrees), the one form in which
//! a design is written out, with the conversions to and from [`Design`].

use super::{Design, Var};
use serde::{Deserialize, Serialize};

/// The eight design values in file units (lengths mm, angles degrees): the one file-unit form
/// of a [`Design`], as written in design files (TOML), in `--json` output (`best`, `design`) and
/// in sweep summaries. Field order is the file order.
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

impl DesignValues {
    /// The field names in file order.
    pub const FIELDS: [&'static str; 8] =
        ["r_a", "lambda_max", "h", "beta", "psi", "l", "r_b", "alpha"];

    /// The values in [`DesignValues::FIELDS`] order.
    pub fn to_array(&self) -> [f64; 8] {
        [
            self.r_a,
            self.lambda_max,
            self.h,
            self.beta,
            self.psi,
            self.l,
            self.r_b,
            self.alpha,
        ]
    }

    /// Inverse of [`DesignValues::to_array`].
    pub fn from_array(v: [f64; 8]) -> DesignValues {
        let [r_a, lambda_max, h, beta, psi, l, r_b, alpha] = v;
        DesignValues {
            r_a,
            lambda_max,
            h,
            beta,
            psi,
            l,
            r_b,
            alpha,
        }
    }

    /// The design in internal units (angles in radians).
    pub fn to_design(&self) -> Design {
        Design::from_degrees(
            self.r_a,
            self.lambda_max,
            self.h,
            self.beta,
            self.psi,
            self.l,
            self.r_b,
            self.alpha,
        )
    }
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

impl From<&DesignValues> for Design {
    fn from(v: &DesignValues) -> Design {
        v.to_design()
    }
}
