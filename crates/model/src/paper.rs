//! The paper's numbers, in one place: its two designs (Table 1, in file units), the GEAF it
//! reports for them, and the figures `reproduce` sets beside this engine's. The sample files
//! `data/paper_initial.toml` and `data/paper_optimum.toml` hold the same designs (a test checks
//! that they agree with this module).

use crate::design::{Design, DesignValues};

/// The paper's initial design (Table 1), with the reconstructed R_A = 1000 mm and
/// lambda_max = 800 mm (file units: mm, degrees).
pub const INITIAL: DesignValues = DesignValues {
    r_a: 1000.0,
    lambda_max: 800.0,
    h: 220.0,
    beta: 30.0,
    psi: 83.6,
    l: 992.8,
    r_b: 165.0,
    alpha: 0.0,
};

/// The paper's optimum design (Table 1), with the same R_A and stroke (file units).
pub const OPTIMUM: DesignValues = DesignValues {
    r_a: 1000.0,
    lambda_max: 800.0,
    h: 188.9,
    beta: 56.4,
    psi: 105.6,
    l: 927.9,
    r_b: 630.1,
    alpha: 26.88,
};

impl Design {
    /// The paper's initial design, [`INITIAL`].
    pub fn paper_initial() -> Design {
        INITIAL.to_design()
    }

    /// The paper's optimum design, [`OPTIMUM`].
    pub fn paper_optimum() -> Design {
        OPTIMUM.to_design()
    }
}

/// GEAF of the paper's Table 1.
pub const GEAF_INITIAL: f64 = 0.7287e-5;
/// GEAF of the paper's Table 1 (optimum).
pub const GEAF_OPTIMUM: f64 = 0.3659e-7;
/// The paper's stated reduction of GEAF from the initial to the optimum design (about 199x).
pub const GEAF_REDUCTION: f64 = GEAF_INITIAL / GEAF_OPTIMUM;
/// The paper's statement on Table 3: x and y errors about 40% smaller for the optimum.
pub const XY_REDUCTION: f64 = 0.40;
/// Monte Carlo trials the paper used.
pub const TRIALS: u64 = 5000;

/// The paper's Table 3, "simulated maximum pose error" (3 sigma over 5000 trials: x, y, z in um;
/// theta_x, theta_y, theta_z in deg), initial design (docs/model.md, Reproduction).
pub const TABLE3_INITIAL: [f64; 6] = [52.470, 51.650, 14.328, 7.3796e-3, 8.9670e-3, 12.936e-3];
/// The paper's Table 3 for its optimum design.
pub const TABLE3_OPTIMUM: [f64; 6] = [29.449, 27.190, 11.838, 1.4893e-3, 1.3926e-3, 1.9005e-3];

/// Why this engine's Table 3 differs from the paper's (docs/model.md, Reproduction).
pub const TABLE3_RESIDUAL: &str = "The engine/paper ratios of Table 3 lie between about 0.7 and 2 \
per component, every component smaller for the optimum as in the paper. A search over 565 \
alternative geometry conventions (angle placements, splay modes and signs, rail frames, R_A, \
lambda_max, region size and height, Table 3 readings) found none that fits Tables 1 and 3 within \
20%: the paper's theta_x and theta_y differ by 21%, which no three-fold symmetric model over a \
symmetric region reproduces. The residual is attributed to the paper's lost figures and unstated \
details; the reconstructed geometry stays.";

/// The two paper designs with their names.
pub fn designs() -> [(&'static str, Design); 2] {
    [
        ("initial", Design::paper_initial()),
        ("optimum", Design::paper_optimum()),
    ]
}
