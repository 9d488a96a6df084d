//! The numbers the paper reports, for `reproduce`.

use crate::design::Design;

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

/// The paper's Table 3 (3 sigma: x, y, z um; theta_x, theta_y, theta_z deg) for the initial and
/// optimum designs. The paper's table was not available when this engine was written
/// (see MODEL.md): `None` until its values are added here.
pub const TABLE3_INITIAL: Option<[f64; 6]> = None;
/// See [`TABLE3_INITIAL`].
pub const TABLE3_OPTIMUM: Option<[f64; 6]> = None;

/// The two paper designs with their names.
pub fn designs() -> [(&'static str, Design); 2] {
    [
        ("initial", Design::paper_initial()),
        ("optimum", Design::paper_optimum()),
    ]
}
