//! The accumulated state of a full sweep: a [`LevelSummary`] of the designs done so far
//! (counts, the best designs, the per-variable, per-level statistics with exact sums), added to
//! chunk by chunk, merged across shards, and restored from a result or checkpoint.

use super::full::FullResult;
use hsm_engines::engine::LevelSummary;
use hsm_model::constraints::ConstraintKind;
use hsm_model::design::Var;
use hsm_model::exact_sum::ExactSum;

/// The accumulated state of a full sweep.
#[derive(Debug, Clone)]
pub(super) struct FullState {
    pub(super) summary: LevelSummary,
}

impl FullState {
    pub(super) fn new(n: usize, top_k: usize) -> FullState {
        FullState {
            summary: LevelSummary::with_levels([n; 6], top_k),
        }
    }

    /// Add design `k` by its cell.
    #[cfg(test)]
    pub(super) fn add(&mut self, k: u64, c: &super::cell::Cell) {
        let lv = super::grid::decode_index(k, self.summary.levels[0].len());
        self.summary
            .add_cell(k, lv, c.violations, c.feasible(), c.geaf);
    }

    /// Add a chunk's summary.
    pub(super) fn absorb(&mut self, s: &LevelSummary) {
        self.summary.merge(s);
    }

    pub(super) fn merge(&mut self, o: &FullState) {
        self.summary.merge(&o.summary);
    }

    pub(super) fn from_result(r: &FullResult) -> Result<FullState, String> {
        let n = r.grid;
        let mut st = FullState::new(n, r.top_k);
        let s = &mut st.summary;
        s.evaluated = r.evaluated;
        s.feasible = r.feasible;
        for (name, &count) in &r.violations {
            let kind = ConstraintKind::from_name(name)
                .ok_or_else(|| format!("unknown constraint `{name}`"))?;
            s.violations[kind.code()] = count;
        }
        for t in &r.best {
            if !(t.geaf.is_finite() && t.geaf > 0.0) {
                return Err(format!("best design {} has GEAF {}", t.index, t.geaf));
            }
            s.push_best(t.geaf, t.index);
        }
        if r.marginals.len() != 6 {
            return Err("marginals must list the six variables".into());
        }
        for (v, m) in r.marginals.iter().enumerate() {
            if m.var != Var::ALL[v].name() || m.levels.len() != n {
                return Err(format!("marginals of `{}` do not match the grid", m.var));
            }
            for (l, stat) in m.levels.iter().enumerate() {
                let a = &mut s.levels[v][l];
                a.evaluated = stat.evaluated;
                a.feasible = stat.feasible;
                a.min = stat.min_geaf.unwrap_or(f64::INFINITY);
                a.sum = ExactSum::from_hex(&stat.sum_geaf_exact)
                    .ok_or_else(|| format!("bad exact sum of `{}` level {l}", m.var))?;
            }
        }
        Ok(st)
    }
}
