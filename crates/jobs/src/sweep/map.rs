//! One map: the N x N cells over a pair of variables with the others at the base design; its
//! best feasible cell, its summary and its fingerprint, and [`compute_map`].

use super::args::check_map_levels;
use super::cell::Cell;
use super::error::{input, SweepError};
use super::fingerprint::{fingerprint, EngineTag};
use super::grid::levels;
use hsm_engines::engine::{Engine, LevelTable};
use hsm_model::constraints::ConstraintKind;
use hsm_model::design::{Design, Problem, Var};
use hsm_model::error::EngineError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One map: the N x N cells over a pair of variables.
#[derive(Debug, Clone, PartialEq)]
pub struct MapResult {
    /// The variable along the horizontal axis.
    pub x: Var,
    /// The variable along the vertical axis.
    pub y: Var,
    /// Levels of x (file units).
    pub xs: Vec<f64>,
    /// Levels of y (file units).
    pub ys: Vec<f64>,
    /// Cell (i, j) at index j * n + i (i along x, j along y).
    pub cells: Vec<Cell>,
}

/// The best feasible cell of a map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BestCell {
    /// Index along x.
    pub i: usize,
    /// Index along y.
    pub j: usize,
    /// Its x value (file units).
    pub x: f64,
    /// Its y value (file units).
    pub y: f64,
    pub geaf: f64,
}

/// What `summary.json` says about one map (also written beside the map as its completion mark).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapSummary {
    pub x: String,
    pub y: String,
    pub x_unit: String,
    pub y_unit: String,
    pub x_range: [f64; 2],
    pub y_range: [f64; 2],
    /// Levels per axis.
    pub grid: usize,
    pub cells: usize,
    pub feasible: usize,
    pub share_feasible: f64,
    /// The feasible cell of least GEAF (ties: lowest index), if any.
    pub best: Option<BestCell>,
    /// The base design's (x, y).
    pub base: [f64; 2],
    /// Cells violating each constraint.
    pub violations: BTreeMap<String, usize>,
    /// Cells whose first violated constraint is each constraint.
    pub first_violation: BTreeMap<String, usize>,
    pub csv: String,
    pub png: Option<String>,
    /// Hash of everything the map depends on (base problem, grid, pair, engine).
    pub fingerprint: String,
}

/// File stem of a map's outputs.
pub fn map_stem(x: Var, y: Var) -> String {
    format!("{}-{}", x.name(), y.name())
}

/// The fingerprint of a map.
pub fn map_fingerprint(base: &Problem, grid: usize, x: Var, y: Var, engine: &EngineTag) -> String {
    fingerprint(&format!(
        "hsm-gpu sweep map v1\n{}\ngrid={grid}\nx={}\ny={}\nengine={}/{}\n",
        base.to_toml(),
        x.name(),
        y.name(),
        engine.name,
        engine.precision
    ))
}

impl MapResult {
    /// Levels per axis.
    pub fn n(&self) -> usize {
        self.xs.len()
    }

    /// Cell (i, j).
    pub fn cell(&self, i: usize, j: usize) -> &Cell {
        &self.cells[j * self.n() + i]
    }

    /// The design of cell (i, j).
    pub fn design(&self, base: &Design, i: usize, j: usize) -> Design {
        let mut d = *base;
        d.set(self.x, self.xs[i]);
        d.set(self.y, self.ys[j]);
        d
    }

    /// The feasible cell of least GEAF (ties: lowest index).
    pub fn best(&self) -> Option<BestCell> {
        let mut best: Option<(usize, f64)> = None;
        for (k, c) in self.cells.iter().enumerate() {
            if c.feasible() && best.is_none_or(|(_, g)| c.geaf < g) {
                best = Some((k, c.geaf));
            }
        }
        best.map(|(k, geaf)| {
            let (i, j) = (k % self.n(), k / self.n());
            BestCell {
                i,
                j,
                x: self.xs[i],
                y: self.ys[j],
                geaf,
            }
        })
    }

    /// Number of feasible cells.
    pub fn feasible_count(&self) -> usize {
        self.cells.iter().filter(|c| c.feasible()).count()
    }

    /// The summary of this map.
    pub fn summary(&self, base: &Problem, fingerprint: String, png: bool) -> MapSummary {
        let mut violations = BTreeMap::new();
        let mut first = BTreeMap::new();
        for kind in ConstraintKind::ALL {
            let (k, name) = (kind.code(), kind.name());
            let all = self
                .cells
                .iter()
                .filter(|c| c.violations & (1 << k) != 0)
                .count();
            if all > 0 {
                violations.insert(name.to_string(), all);
            }
            let f = self
                .cells
                .iter()
                .filter(|c| c.first_violation() == Some(k))
                .count();
            if f > 0 {
                first.insert(name.to_string(), f);
            }
        }
        let feasible = self.feasible_count();
        let stem = map_stem(self.x, self.y);
        MapSummary {
            x: self.x.name().into(),
            y: self.y.name().into(),
            x_unit: self.x.unit().into(),
            y_unit: self.y.unit().into(),
            x_range: base.bounds.of(self.x),
            y_range: base.bounds.of(self.y),
            grid: self.n(),
            cells: self.cells.len(),
            feasible,
            share_feasible: feasible as f64 / self.cells.len() as f64,
            best: self.best(),
            base: [base.design.get(self.x), base.design.get(self.y)],
            violations,
            first_violation: first,
            csv: format!("{stem}.csv"),
            png: png.then(|| format!("{stem}.png")),
            fingerprint,
        }
    }
}

/// Compute one map: `n` x `n` designs, `chunk` designs per engine call; `progress` receives the
/// number of cells finished by each call.
pub fn compute_map(
    engine: &dyn Engine,
    base: &Problem,
    x: Var,
    y: Var,
    n: usize,
    chunk: usize,
    progress: &dyn Fn(u64),
) -> Result<MapResult, SweepError> {
    check_map_levels(n)?;
    if x == y {
        return Err(input(format!(
            "a map needs two variables, got {} twice",
            x.name()
        )));
    }
    let [xlo, xhi] = base.bounds.of(x);
    let [ylo, yhi] = base.bounds.of(y);
    let xs = levels(xlo, xhi, n);
    let ys = levels(ylo, yhi, n);
    let total = n * n;
    let chunk = chunk.max(1);
    // Cell (i, j) is design j * n + i: y the more significant axis, x the faster.
    let table = LevelTable::grid(base.design, vec![(y, ys.clone()), (x, xs.clone())]);
    let mut cells = Vec::with_capacity(total);
    let mut start = 0;
    while start < total {
        let end = (start + chunk).min(total);
        let results = engine.assess_levels(base, &table, start as u64..end as u64)?;
        if results.len() != end - start {
            return Err(SweepError::Engine(EngineError::Device(format!(
                "the {} engine returned {} assessments for {} designs",
                engine.name(),
                results.len(),
                end - start
            ))));
        }
        cells.extend(results.iter().map(Cell::from_assessment));
        progress((end - start) as u64);
        start = end;
    }
    Ok(MapResult {
        x,
        y,
        xs,
        ys,
        cells,
    })
}
