//! What a full sweep keeps of a batch of grid designs, [`LevelSummary`]: the counts, the designs
//! violating each constraint, per-variable, per-level statistics and the best designs
//! ([`super::Engine::summarise_levels`]). The default folds assessments on the host
//! ([`LevelSummary::of_assessments`]); the GPU reduces on the device and reads back per-tile
//! aggregates only.

use super::{Assessment, LevelTable};
use hsm_model::constraints::{violation_bits, ConstraintKind};
use hsm_model::error::EngineError;
use hsm_model::exact_sum::ExactSum;
use hsm_model::math::Real;
use std::collections::BinaryHeap;

/// Statistics of one level of one variable.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelStat {
    /// Designs with the variable at this level.
    pub evaluated: u64,
    /// ... of which feasible.
    pub feasible: u64,
    /// Least GEAF over the feasible ones (+infinity when none).
    pub min: Real,
    /// Sum of their GEAF, exact over the values added ([`LevelSummary::add_level_sum`]).
    pub sum: ExactSum,
}

impl Default for LevelStat {
    fn default() -> LevelStat {
        LevelStat {
            evaluated: 0,
            feasible: 0,
            min: Real::INFINITY,
            sum: ExactSum::default(),
        }
    }
}

/// The statistics of a batch of designs of a [`LevelTable`].
#[derive(Debug, Clone)]
pub struct LevelSummary {
    pub evaluated: u64,
    pub feasible: u64,
    /// Designs violating each constraint, by [`ConstraintKind::code`].
    pub violations: [u64; ConstraintKind::COUNT],
    /// Per variable ([`hsm_model::design::Var::ALL`] order), per level of the table (one entry for
    /// a variable without levels).
    pub levels: [Vec<LevelStat>; 6],
    top_k: usize,
    /// The best feasible designs as (GEAF bits, index): GEAF is positive, so its bits order as
    /// the values; a max-heap of at most `top_k`.
    best: BinaryHeap<(u64, u64)>,
}

impl LevelSummary {
    /// Empty, for `table`, keeping the best `top_k` designs.
    pub fn new(table: &LevelTable, top_k: usize) -> LevelSummary {
        LevelSummary::with_levels(std::array::from_fn(|v| table.levels[v].len()), top_k)
    }

    /// Empty, for `counts[v]` levels of each variable, keeping the best `top_k` designs.
    pub fn with_levels(counts: [usize; 6], top_k: usize) -> LevelSummary {
        LevelSummary {
            evaluated: 0,
            feasible: 0,
            violations: [0; ConstraintKind::COUNT],
            levels: std::array::from_fn(|v| vec![LevelStat::default(); counts[v].max(1)]),
            top_k,
            best: BinaryHeap::new(),
        }
    }

    /// Add `o` (a summary of other designs of the same table): counts, exact sums, minima and
    /// the best designs, which then do not depend on the order of the merges.
    pub fn merge(&mut self, o: &LevelSummary) {
        self.evaluated += o.evaluated;
        self.feasible += o.feasible;
        for (a, b) in self.violations.iter_mut().zip(&o.violations) {
            *a += b;
        }
        for (va, vb) in self.levels.iter_mut().zip(&o.levels) {
            for (a, b) in va.iter_mut().zip(vb) {
                a.evaluated += b.evaluated;
                a.feasible += b.feasible;
                a.min = a.min.min(b.min);
                a.sum.add_sum(&b.sum);
            }
        }
        for &(g, k) in &o.best {
            self.push_best(Real::from_bits(g), k);
        }
    }

    /// The summary of `assessments`, those of designs `range` of `table` in index order.
    pub fn of_assessments(
        table: &LevelTable,
        range: std::ops::Range<u64>,
        top_k: usize,
        assessments: &[Assessment],
    ) -> Result<LevelSummary, EngineError> {
        if assessments.len() as u64 != range.end - range.start {
            return Err(EngineError::Device(format!(
                "{} assessments for {} designs",
                assessments.len(),
                range.end - range.start
            )));
        }
        let mut s = LevelSummary::new(table, top_k);
        for (k, a) in range.zip(assessments) {
            s.add(k, table.level_indices(k), a);
        }
        Ok(s)
    }

    /// Add design `k` (its level of each variable: `levels`) by its assessment: feasible when
    /// it violates nothing and its GEAF is finite.
    pub fn add(&mut self, k: u64, levels: [usize; 6], a: &Assessment) {
        let geaf = a.geaf.geaf;
        self.add_cell(
            k,
            levels,
            violation_bits(&a.violations),
            a.feasible() && geaf.is_finite(),
            geaf,
        );
    }

    /// Add design `k` by its violated constraints (`bits`, bit [`ConstraintKind::code`]),
    /// whether it is feasible, and its GEAF.
    pub fn add_cell(&mut self, k: u64, levels: [usize; 6], bits: u16, feasible: bool, geaf: Real) {
        self.evaluated += 1;
        for (code, count) in self.violations.iter_mut().enumerate() {
            *count += u64::from((bits >> code) & 1);
        }
        for (v, &l) in levels.iter().enumerate() {
            let s = &mut self.levels[v][l];
            s.evaluated += 1;
            if feasible {
                s.feasible += 1;
                s.min = s.min.min(geaf);
                s.sum.add(geaf);
            }
        }
        if feasible {
            self.feasible += 1;
            self.push_best(geaf, k);
        }
    }

    /// Add the sum of part of a level's GEAF values (a device partial): exactly, as one value.
    pub fn add_level_sum(&mut self, v: usize, l: usize, part: Real) {
        self.levels[v][l].sum.add(part);
    }

    /// Offer design `k` of GEAF `geaf` to the best designs.
    pub fn push_best(&mut self, geaf: Real, k: u64) {
        if self.top_k == 0 {
            return;
        }
        let key = (geaf.to_bits(), k);
        if self.best.len() < self.top_k {
            self.best.push(key);
        } else if self.best.peek().is_some_and(|w| key < *w) {
            self.best.pop();
            self.best.push(key);
        }
    }

    /// The best feasible designs as (GEAF, index), least GEAF first (ties: lowest index).
    pub fn best(&self) -> Vec<(Real, u64)> {
        let mut b: Vec<(u64, u64)> = self.best.iter().copied().collect();
        b.sort_unstable();
        b.into_iter()
            .map(|(g, k)| (Real::from_bits(g), k))
            .collect()
    }
}
