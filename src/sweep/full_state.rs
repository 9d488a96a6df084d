//! The accumulated state of a full sweep: counts, the best designs (a bounded heap) and the
//! per-variable, per-level statistics with exact sums; added to design by design, merged across
//! shards, and restored from a result or checkpoint.

use super::cell::Cell;
use super::exact_sum::ExactSum;
use super::full::FullResult;
use super::grid::decode_index;
use crate::constraints::ConstraintKind;
use crate::design::Var;
use std::collections::BinaryHeap;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct TopKey {
    pub(super) geaf_bits: u64,
    pub(super) index: u64,
}

#[derive(Debug, Clone, Default)]
pub(super) struct LevelAcc {
    pub(super) evaluated: u64,
    pub(super) feasible: u64,
    pub(super) min: f64,
    pub(super) sum: ExactSum,
}

/// The accumulated state of a full sweep.
#[derive(Debug, Clone)]
pub(super) struct FullState {
    n: usize,
    top_k: usize,
    pub(super) evaluated: u64,
    pub(super) feasible: u64,
    pub(super) violations: [u64; ConstraintKind::COUNT],
    pub(super) top: BinaryHeap<TopKey>,
    /// Per variable, per level.
    pub(super) acc: Vec<Vec<LevelAcc>>,
}

impl FullState {
    pub(super) fn new(n: usize, top_k: usize) -> FullState {
        FullState {
            n,
            top_k,
            evaluated: 0,
            feasible: 0,
            violations: [0; ConstraintKind::COUNT],
            top: BinaryHeap::new(),
            acc: vec![
                vec![
                    LevelAcc {
                        min: f64::INFINITY,
                        ..LevelAcc::default()
                    };
                    n
                ];
                6
            ],
        }
    }

    fn push_top(&mut self, key: TopKey) {
        if self.top_k == 0 {
            return;
        }
        if self.top.len() < self.top_k {
            self.top.push(key);
        } else if self.top.peek().is_some_and(|w| key < *w) {
            self.top.pop();
            self.top.push(key);
        }
    }

    pub(super) fn add(&mut self, k: u64, c: &Cell) {
        let lv = decode_index(k, self.n);
        self.evaluated += 1;
        for (code, count) in self.violations.iter_mut().enumerate() {
            *count += ((c.violations >> code) & 1) as u64;
        }
        let feasible = c.feasible();
        for (v, &l) in lv.iter().enumerate() {
            let a = &mut self.acc[v][l];
            a.evaluated += 1;
            if feasible {
                a.feasible += 1;
                a.min = a.min.min(c.geaf);
                a.sum.add(c.geaf);
            }
        }
        if feasible {
            self.feasible += 1;
            self.push_top(TopKey {
                geaf_bits: c.geaf.to_bits(),
                index: k,
            });
        }
    }

    pub(super) fn merge(&mut self, o: &FullState) {
        self.evaluated += o.evaluated;
        self.feasible += o.feasible;
        for (a, b) in self.violations.iter_mut().zip(&o.violations) {
            *a += b;
        }
        for (va, vb) in self.acc.iter_mut().zip(&o.acc) {
            for (a, b) in va.iter_mut().zip(vb) {
                a.evaluated += b.evaluated;
                a.feasible += b.feasible;
                a.min = a.min.min(b.min);
                a.sum.add_sum(&b.sum);
            }
        }
        for &key in &o.top {
            self.push_top(key);
        }
    }

    pub(super) fn from_result(r: &FullResult) -> Result<FullState, String> {
        let n = r.grid;
        let mut s = FullState::new(n, r.top_k);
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
            s.push_top(TopKey {
                geaf_bits: t.geaf.to_bits(),
                index: t.index,
            });
        }
        if r.marginals.len() != 6 {
            return Err("marginals must list the six variables".into());
        }
        for (v, m) in r.marginals.iter().enumerate() {
            if m.var != Var::ALL[v].name() || m.levels.len() != n {
                return Err(format!("marginals of `{}` do not match the grid", m.var));
            }
            for (l, st) in m.levels.iter().enumerate() {
                let a = &mut s.acc[v][l];
                a.evaluated = st.evaluated;
                a.feasible = st.feasible;
                a.min = st.min_geaf.unwrap_or(f64::INFINITY);
                a.sum = ExactSum::from_hex(&st.sum_geaf_exact)
                    .ok_or_else(|| format!("bad exact sum of `{}` level {l}", m.var))?;
            }
        }
        Ok(s)
    }
}
