//! The 48 errors of the model in the words of a report ([`crate::error_model::columns`] order).

use crate::error_model::columns::{ACTUATOR, BASE_JOINT, LINK, PLATFORM_JOINT};
use crate::math::{CHAINS, ERROR_SOURCES};

const AXES: [&str; 3] = ["x", "y", "z"];

/// The name of error `column` (0-based), with chains counted from 1: "actuator 3's offset",
/// "link 2's length", "platform joint 4's x (platform frame)", "rail 1's start z".
pub fn error_name(column: usize) -> String {
    assert!(column < ERROR_SOURCES, "error column {column} out of range");
    if column < LINK {
        format!("actuator {}'s offset", column - ACTUATOR + 1)
    } else if column < PLATFORM_JOINT {
        format!("link {}'s length", column - LINK + 1)
    } else if column < BASE_JOINT {
        let k = column - PLATFORM_JOINT;
        format!("platform joint {}'s {}", k / 3 + 1, AXES[k % 3])
    } else {
        let k = column - BASE_JOINT;
        format!("rail {}'s start {}", k / 3 + 1, AXES[k % 3])
    }
}

/// The structural combination of chain `i` (0-based) that no measurement separates: a shift of
/// the rail's start along the rail is a shift of its slider.
pub fn rail_actuator_name(i: usize) -> String {
    assert!(i < CHAINS);
    format!(
        "rail {}'s start along its rail = actuator {}'s offset",
        i + 1,
        i + 1
    )
}
