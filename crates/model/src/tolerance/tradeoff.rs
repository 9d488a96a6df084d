//! The trade-off curve: the optimal tolerance cost, and the cost of the uniformly scaled budget,
//! against the target scaled by a factor from 0.5 to 2.

use super::allocation::{allocate, AllocationSpec};
use super::{Sensitivities, ToleranceError};
use crate::math::Real;

/// One point of the curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TradeoffPoint {
    /// Factor applied to every target value.
    pub factor: Real,
    /// Optimal cost, `None` where the scaled target cannot be met within the limits.
    pub cost: Option<Real>,
    /// Cost of the design's budget scaled to just meet the scaled target.
    pub uniform_cost: Real,
}

/// Factors from 0.5 to 2, evenly spaced on a log scale (`points` >= 2 of them).
pub fn factors(points: usize) -> Vec<Real> {
    let points = points.max(2);
    (0..points)
        .map(|i| 0.5 * 4.0_f64.powf(i as Real / (points - 1) as Real))
        .collect()
}

/// The curve over `factors`. Infeasible points are kept with `cost: None`; any other failure
/// stops the curve.
pub fn tradeoff(
    sens: &Sensitivities,
    spec: &AllocationSpec,
    factors: &[Real],
) -> Result<Vec<TradeoffPoint>, ToleranceError> {
    factors
        .iter()
        .map(|&factor| {
            let s = AllocationSpec {
                target: spec.target.scaled(factor),
                ..spec.clone()
            };
            let (uniform_scale, _) = sens.uniform_scale(spec.mode, &spec.reference, &s.target);
            let uniform_cost = spec
                .cost
                .iter()
                .zip(&spec.reference)
                .map(|(c, r)| c / (r * uniform_scale))
                .sum();
            match allocate(sens, &s) {
                Ok(a) => Ok(TradeoffPoint {
                    factor,
                    cost: Some(a.cost),
                    uniform_cost,
                }),
                Err(ToleranceError::Infeasible { .. }) => Ok(TradeoffPoint {
                    factor,
                    cost: None,
                    uniform_cost,
                }),
                Err(e) => Err(e),
            }
        })
        .collect()
}
