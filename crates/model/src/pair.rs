//! A `[lo, hi]` pair as a design file gives it (`[bounds]`, `[tolerance_limits]`): exactly two
//! numbers, a longer or shorter list an error that says so.

use crate::math::Real;
use serde::Deserialize;

/// A bound is exactly two numbers `[lo, hi]`: a longer or shorter list is an error, not
/// silently cut (a fixed-size array alone would accept `[1, 2, 3]`).
pub fn two_numbers<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[Real; 2], D::Error> {
    let v = Vec::<Real>::deserialize(d)?;
    <[Real; 2]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!(
            "a bound is exactly two numbers [lo, hi], got {} ({v:?})",
            v.len()
        ))
    })
}

/// [`two_numbers`] for an optional entry (`[tolerance_limits]`).
pub fn optional_two_numbers<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<[Real; 2]>, D::Error> {
    two_numbers(d).map(Some)
}
