//! A batch of designs described compactly, [`LevelTable`]: the base design, a table of levels
//! per free variable and how a flat index picks one level of each ([`Indexing`]: a grid, as the
//! sweeps' maps and full grids, or a list, as an optimiser's population). Engines that build
//! the designs themselves (the GPU, on the device) take this instead of the designs
//! ([`super::Engine::assess_levels`]).

use hsm_model::design::{Design, Var};
use hsm_model::error::EngineError;
use hsm_model::math::Real;

/// How a flat index picks a level of each variable of a [`LevelTable`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Indexing {
    /// A grid over these variables, the first most significant (the last varies fastest):
    /// index k = ((l_0 n_1 + l_1) n_2 + l_2) ... for levels l_i of n_i.
    Grid(Vec<Var>),
    /// Design k takes level k of every variable that has levels (all of one length).
    List,
}

/// Designs as the base design with some free variables replaced by levels (file units, as
/// [`Design::set`] takes them); a variable without levels keeps the base's value.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelTable {
    pub base: Design,
    /// Levels of each free variable, [`Var::ALL`] order; empty: the base's value.
    pub levels: [Vec<Real>; 6],
    pub indexing: Indexing,
}

impl LevelTable {
    /// The grid over `axes` (variable and its levels), the first axis most significant.
    pub fn grid(base: Design, axes: Vec<(Var, Vec<Real>)>) -> LevelTable {
        let mut levels: [Vec<Real>; 6] = Default::default();
        let mut order = Vec::with_capacity(axes.len());
        for (v, l) in axes {
            order.push(v);
            levels[v.index()] = l;
        }
        LevelTable {
            base,
            levels,
            indexing: Indexing::Grid(order),
        }
    }

    /// The designs whose six free variables are `values[k]` (file units, [`Var::ALL`] order).
    pub fn list(base: Design, values: &[[Real; 6]]) -> LevelTable {
        LevelTable {
            base,
            levels: std::array::from_fn(|v| values.iter().map(|x| x[v]).collect()),
            indexing: Indexing::List,
        }
    }

    /// Whether the table is consistent: a grid names each variable once, with at least one
    /// level, and no other variable has levels; a list's tables have one length.
    pub fn check(&self) -> Result<(), EngineError> {
        let bad = |m: String| Err(EngineError::Input(format!("level table: {m}")));
        match &self.indexing {
            Indexing::Grid(order) => {
                for (k, v) in order.iter().enumerate() {
                    if order[..k].contains(v) {
                        return bad(format!("{} is listed twice", v.name()));
                    }
                    if self.levels[v.index()].is_empty() {
                        return bad(format!("{} has no levels", v.name()));
                    }
                }
                for v in Var::ALL {
                    if !order.contains(&v) && !self.levels[v.index()].is_empty() {
                        return bad(format!("{} has levels but is not an axis", v.name()));
                    }
                }
                let mut n = 1u64;
                for v in order {
                    n = match n.checked_mul(self.levels[v.index()].len() as u64) {
                        Some(n) => n,
                        None => return bad("more than 2^64 designs".into()),
                    };
                }
            }
            Indexing::List => {
                let mut lens = self.levels.iter().map(Vec::len).filter(|&n| n > 0);
                if let Some(n) = lens.next() {
                    if lens.any(|m| m != n) {
                        return bad("the lists have different lengths".into());
                    }
                }
            }
        }
        Ok(())
    }

    /// Number of designs (a list without levels is empty).
    pub fn len(&self) -> u64 {
        match &self.indexing {
            Indexing::Grid(order) => order
                .iter()
                .map(|v| self.levels[v.index()].len() as u64)
                .product(),
            Indexing::List => self.levels.iter().map(Vec::len).max().unwrap_or(0) as u64,
        }
    }

    /// Whether the table has no design.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The level of each variable ([`Var::ALL`] order; 0 for one without levels) of design `k`.
    pub fn level_indices(&self, k: u64) -> [usize; 6] {
        let mut at = [0usize; 6];
        match &self.indexing {
            Indexing::Grid(order) => {
                let mut rest = k;
                for v in order.iter().rev() {
                    let n = self.levels[v.index()].len() as u64;
                    at[v.index()] = (rest % n) as usize;
                    rest /= n;
                }
            }
            Indexing::List => {
                for (v, l) in self.levels.iter().enumerate() {
                    if !l.is_empty() {
                        at[v] = k as usize;
                    }
                }
            }
        }
        at
    }

    /// Design `k` (`k < len()`; the table checked).
    pub fn design(&self, k: u64) -> Design {
        let at = self.level_indices(k);
        let mut d = self.base;
        for v in Var::ALL {
            let l = &self.levels[v.index()];
            if !l.is_empty() {
                d.set(v, l[at[v.index()]]);
            }
        }
        d
    }

    /// The designs of `range`, checked against the table.
    pub fn designs(&self, range: std::ops::Range<u64>) -> Result<Vec<Design>, EngineError> {
        self.check_range(&range)?;
        Ok(range.map(|k| self.design(k)).collect())
    }

    /// [`LevelTable::check`] and `range` inside the table.
    pub fn check_range(&self, range: &std::ops::Range<u64>) -> Result<(), EngineError> {
        self.check()?;
        if range.end > self.len() || range.start > range.end {
            return Err(EngineError::Input(format!(
                "level table: designs {}..{} of {}",
                range.start,
                range.end,
                self.len()
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_indices_are_mixed_radix_with_the_last_axis_fastest() {
        let base = Design::paper_initial();
        let t = LevelTable::grid(
            base,
            vec![
                (Var::L, vec![500.0, 600.0, 700.0]),
                (Var::H, vec![10.0, 20.0]),
            ],
        );
        t.check().unwrap();
        assert_eq!(t.len(), 6);
        assert_eq!(t.level_indices(5), [1, 0, 0, 2, 0, 0]);
        let d = t.design(3);
        assert_eq!((d.l, d.h, d.beta), (600.0, 20.0, base.beta));
        assert!(t.designs(0..7).is_err());
    }

    #[test]
    fn list_entries_are_whole_designs() {
        let base = Design::paper_initial();
        let x = [[30.0, 40.0, 50.0, 600.0, 90.0, 5.0], base.free_vector()];
        let t = LevelTable::list(base, &x);
        assert_eq!(t.len(), 2);
        assert_eq!(t.design(0), base.with_free_vector(&x[0]));
        let mut bad = t.clone();
        bad.levels[2].pop();
        assert!(bad.check().is_err());
    }
}
