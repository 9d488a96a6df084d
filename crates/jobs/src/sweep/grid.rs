//! The grid: the levels of an axis across a variable's bounds, and the designs of the full N^6
//! grid by index (h most significant, alpha least), one by one or as a [`LevelTable`].

use hsm_engines::engine::LevelTable;
use hsm_model::design::{Design, Problem, Var};

/// The levels of an axis: `n` values evenly spaced over [lo, hi], both ends included.
pub fn levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                hi
            } else {
                lo + (hi - lo) * (k as f64 / (n - 1) as f64)
            }
        })
        .collect()
}

/// Level of each variable of grid index `k`.
pub fn decode_index(mut k: u64, n: usize) -> [usize; 6] {
    let mut lv = [0usize; 6];
    for v in (0..6).rev() {
        lv[v] = (k % n as u64) as usize;
        k /= n as u64;
    }
    lv
}

/// The levels of each variable across its bounds.
pub fn full_levels(base: &Problem, n: usize) -> [Vec<f64>; 6] {
    Var::ALL.map(|v| {
        let [lo, hi] = base.bounds.of(v);
        levels(lo, hi, n)
    })
}

/// The design at grid index `k`.
pub fn full_design(base: &Design, lv: &[Vec<f64>; 6], k: u64) -> Design {
    let l = decode_index(k, lv[0].len());
    let mut d = *base;
    for (v, var) in Var::ALL.iter().enumerate() {
        d.set(*var, lv[v][l[v]]);
    }
    d
}

/// The full grid as a level table: design k of it is [`full_design`] k.
pub fn full_table(base: &Design, lv: &[Vec<f64>; 6]) -> LevelTable {
    LevelTable::grid(
        *base,
        Var::ALL
            .iter()
            .map(|v| (*v, lv[v.index()].clone()))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_grid_indices() {
        assert_eq!(decode_index(2 * 27 + 9 + 2, 3), [0, 0, 2, 1, 0, 2]);
    }

    #[test]
    fn the_full_table_gives_the_full_designs() {
        let base = Problem::new(Design::paper_initial());
        let lv = full_levels(&base, 3);
        let t = full_table(&base.design, &lv);
        assert_eq!(t.len(), 729);
        for k in [0, 1, 2, 3, 100, 728] {
            assert_eq!(t.design(k), full_design(&base.design, &lv, k));
        }
    }
}
