//! Fingerprints: hashes of everything an output depends on (base problem, grid, engine), so a
//! resumed run or a merge only combines outputs of the same parameters.

use hsm_engines::engine::Engine;
use hsm_model::design::Problem;
use serde::{Deserialize, Serialize};

/// Which engine produced a result (part of the fingerprints).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EngineTag {
    pub name: String,
    pub precision: String,
}

impl EngineTag {
    pub fn of(e: &dyn Engine) -> EngineTag {
        EngineTag {
            name: e.name().to_string(),
            precision: format!("{:?}", e.precision()).to_lowercase(),
        }
    }
}

/// 64-bit FNV-1a (a stable hash for fingerprints).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

pub(super) fn fingerprint(text: &str) -> String {
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// The run identity of a map sweep's folder: its base problem, grid and engine (the maps of
/// any pairs of one such run may share a folder).
pub fn maps_folder_fingerprint(base: &Problem, grid: usize, e: &EngineTag) -> String {
    fingerprint(&format!(
        "hsm-gpu sweep maps folder v1\n{}\ngrid={grid}\nengine={}/{}\n",
        base.to_toml(),
        e.name,
        e.precision
    ))
}
