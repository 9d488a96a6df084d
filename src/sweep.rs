//! Design-space sweeps.
//!
//! * **Maps**: for a pair of the six free variables, an N x N grid across their bounds with the
//!   other variables at the base design; GEAF, feasibility and the violated constraints of every
//!   cell ([`compute_map`], [`run_maps`]), written as CSV and PNG per map with a `summary.json`
//!   and an overview image.
//! * **Full grid**: all six variables at N levels each (N^6 designs), evaluated in chunks with
//!   bounded memory, keeping the best K feasible designs and per-variable, per-level marginal
//!   statistics ([`run_full`]). The chunks can be split into shards ([`Shard`]) that run as
//!   independent jobs; [`merge_full`] combines their outputs into the same result as one run.
//!   Sums are kept exactly ([`ExactSum`]), so the merged JSON is bit-identical to that of an
//!   unsharded (or interrupted and resumed) run.
//!
//! Every output file is written atomically ([`crate::io::write_atomic`]). Maps already complete
//! in the output folder with a matching parameter fingerprint are skipped on `resume`; the full
//! grid writes a checkpoint (chunks done and the accumulated state) every so often.

use crate::constraints::{ConstraintKind, Violation};
use crate::design::{Design, Problem, Var};
use crate::engine::{Assessment, Engine};
use crate::error::EngineError;
use crate::io::write_atomic;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BinaryHeap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Levels per variable of `--grid coarse`.
pub const COARSE: usize = 64;
/// Levels per variable of `--grid dense`.
pub const DENSE: usize = 256;
/// Designs per engine call (and, for the full grid, per chunk) unless told otherwise.
pub const DEFAULT_CHUNK: usize = 16384;
/// Largest number of levels of a map axis.
pub const MAX_MAP_LEVELS: usize = 4096;

/// What can go wrong in a sweep.
#[derive(Debug, Error)]
pub enum SweepError {
    /// Bad parameters or input files (the CLI exits with 2).
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// The engine failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// A plot could not be drawn.
    #[error("drawing {path}: {message}")]
    Plot { path: String, message: String },
}

fn input(msg: impl Into<String>) -> SweepError {
    SweepError::Input(msg.into())
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    write_atomic(path, bytes).map_err(|e| io_err(path, e))
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<(), SweepError> {
    let mut text = serde_json::to_string_pretty(v).map_err(|e| io_err(path, e))?;
    text.push('\n');
    write_file(path, text.as_bytes())
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SweepError> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    serde_json::from_str(&text).map_err(|e| input(format!("{}: {e}", path.display())))
}

// ---------------------------------------------------------------------------------------------
// Parameters

/// Parse `--grid`: `coarse` (64), `dense` (256) or a number of levels N >= 2.
pub fn parse_grid(s: &str) -> Result<usize, SweepError> {
    let n = match s.trim() {
        "coarse" => COARSE,
        "dense" => DENSE,
        t => t.parse::<usize>().map_err(|_| {
            input(format!(
                "--grid must be coarse, dense or a number of levels N >= 2, got `{s}`"
            ))
        })?,
    };
    check_map_levels(n)?;
    Ok(n)
}

/// Check the levels of a map axis.
pub fn check_map_levels(n: usize) -> Result<(), SweepError> {
    if n < 2 {
        return Err(input(format!("--grid needs N >= 2 levels, got {n}")));
    }
    if n > MAX_MAP_LEVELS {
        return Err(input(format!(
            "--grid allows at most {MAX_MAP_LEVELS} levels, got {n}"
        )));
    }
    Ok(())
}

/// Check the levels of the full grid: N >= 2 and N^6 designs countable.
pub fn check_full_levels(n: usize) -> Result<u64, SweepError> {
    if n < 2 {
        return Err(input(format!("--full needs N >= 2 levels, got {n}")));
    }
    (n as u64)
        .checked_pow(6)
        .ok_or_else(|| input(format!("--full {n}: {n}^6 designs is too many to count")))
}

/// Parse one variable name.
pub fn parse_var(name: &str) -> Result<Var, SweepError> {
    Var::from_name(name.trim()).ok_or_else(|| {
        input(format!(
            "unknown variable `{}` (expected one of {})",
            name.trim(),
            Var::ALL.map(|v| v.name()).join(", ")
        ))
    })
}

/// All pairs (x before y in [`Var::ALL`] order) of a set of variables.
pub fn all_pairs(vars: &[Var]) -> Vec<(Var, Var)> {
    let mut v: Vec<Var> = vars.to_vec();
    v.sort();
    v.dedup();
    let mut out = Vec::new();
    for (a, &x) in v.iter().enumerate() {
        for &y in &v[a + 1..] {
            out.push((x, y));
        }
    }
    out
}

/// Parse `--vars`. Two forms:
/// * a list of variables, `h,beta,psi`: every pair of them is mapped (`h,beta` is one map);
/// * a list of pairs, `h:beta,l:r_b`: exactly those maps.
///
/// Pairs are ordered with x before y in the file order h, beta, psi, l, r_b, alpha.
pub fn parse_vars(s: &str) -> Result<Vec<(Var, Var)>, SweepError> {
    let items: Vec<&str> = s
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect();
    if items.is_empty() {
        return Err(input(
            "--vars is empty: give variables like h,beta or pairs like h:beta",
        ));
    }
    if items.iter().any(|t| t.contains(':')) {
        let mut pairs = Vec::new();
        for t in &items {
            let parts: Vec<&str> = t.split(':').collect();
            if parts.len() != 2 {
                return Err(input(format!(
                    "--vars: `{t}` is not a pair like h:beta (do not mix variables and pairs)"
                )));
            }
            let (a, b) = (parse_var(parts[0])?, parse_var(parts[1])?);
            if a == b {
                return Err(input(format!(
                    "--vars: the pair `{t}` names the same variable twice"
                )));
            }
            let p = if a < b { (a, b) } else { (b, a) };
            if !pairs.contains(&p) {
                pairs.push(p);
            }
        }
        pairs.sort();
        return Ok(pairs);
    }
    let mut vars = Vec::new();
    for t in &items {
        let v = parse_var(t)?;
        if vars.contains(&v) {
            return Err(input(format!("--vars names `{t}` twice")));
        }
        vars.push(v);
    }
    if vars.len() < 2 {
        return Err(input(format!(
            "--vars needs at least two variables (a pair to map), got `{s}`"
        )));
    }
    Ok(all_pairs(&vars))
}

/// Shard `index` of `count` (1-based): the chunks c with c mod count = index - 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole grid.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parse `i/n` with 1 <= i <= n.
    pub fn parse(s: &str) -> Result<Shard, SweepError> {
        let msg = || {
            input(format!(
                "--shard must be i/n with 1 <= i <= n (e.g. 1/4 .. 4/4), got `{s}`"
            ))
        };
        let (a, b) = s.trim().split_once('/').ok_or_else(msg)?;
        let index: u64 = a.trim().parse().map_err(|_| msg())?;
        let count: u64 = b.trim().parse().map_err(|_| msg())?;
        if count == 0 || index == 0 || index > count {
            return Err(msg());
        }
        Ok(Shard { index, count })
    }

    /// Whether this is the whole grid.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// Number of the `total` chunks that belong to this shard.
    pub fn chunks(&self, total: u64) -> u64 {
        let first = self.index - 1;
        if first >= total {
            0
        } else {
            (total - first).div_ceil(self.count)
        }
    }

    /// The global index of this shard's `j`-th chunk.
    pub fn chunk(&self, j: u64) -> u64 {
        self.index - 1 + j * self.count
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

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

fn fingerprint(text: &str) -> String {
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

pub use crate::design::DesignValues;

// ---------------------------------------------------------------------------------------------
// Cells

/// Constraint names as in [`Violation::name`], in code order.
pub const CONSTRAINTS: [&str; ConstraintKind::COUNT] = {
    let mut names = [""; ConstraintKind::COUNT];
    let mut k = 0;
    while k < ConstraintKind::COUNT {
        names[k] = ConstraintKind::ALL[k].name();
        k += 1;
    }
    names
};

/// The code (index in [`CONSTRAINTS`]) of a violation.
pub fn constraint_code(v: &Violation) -> usize {
    v.kind().code()
}

/// The result of one design, compactly: GEAF and the violated constraints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// GEAF; +infinity where undefined.
    pub geaf: f64,
    /// Bit k set when constraint [`CONSTRAINTS`]\[k\] is violated.
    pub violations: u16,
    /// Code of the first violated constraint ([`Cell::FEASIBLE`] when none).
    pub first: u8,
}

impl Cell {
    /// `first` of a feasible cell.
    pub const FEASIBLE: u8 = u8::MAX;

    /// Compress an assessment.
    pub fn from_assessment(a: &Assessment) -> Cell {
        let mut violations = 0u16;
        for v in &a.violations {
            violations |= 1 << constraint_code(v);
        }
        let first = a
            .violations
            .first()
            .map_or(Cell::FEASIBLE, |v| constraint_code(v) as u8);
        let geaf = if a.geaf.geaf.is_finite() {
            a.geaf.geaf
        } else {
            f64::INFINITY
        };
        Cell {
            geaf,
            violations,
            first,
        }
    }

    /// Whether every constraint holds (and so GEAF is finite).
    pub fn feasible(&self) -> bool {
        self.violations == 0 && self.geaf.is_finite()
    }

    /// The first violated constraint's code.
    pub fn first_violation(&self) -> Option<usize> {
        (self.first != Cell::FEASIBLE).then_some(self.first as usize)
    }

    /// The violated constraints, `;`-separated: the first one, then the others in code order.
    pub fn violation_names(&self, out: &mut String) {
        if let Some(f) = self.first_violation() {
            out.push_str(CONSTRAINTS[f]);
            for (k, name) in CONSTRAINTS.iter().enumerate() {
                if k != f && self.violations & (1 << k) != 0 {
                    out.push(';');
                    out.push_str(name);
                }
            }
        }
    }

    fn parse_violations(text: &str) -> Option<(u16, u8)> {
        let mut mask = 0u16;
        let mut first = Cell::FEASIBLE;
        for (k, name) in text.split(';').filter(|t| !t.is_empty()).enumerate() {
            let code = CONSTRAINTS.iter().position(|c| *c == name)?;
            if k == 0 {
                first = code as u8;
            }
            mask |= 1 << code;
        }
        Some((mask, first))
    }
}

// ---------------------------------------------------------------------------------------------
// Maps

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

    /// The CSV table: `<x>,<y>,geaf,feasible,violations`, y slowest (values printed so that
    /// they read back exactly; geaf empty where undefined).
    pub fn to_csv(&self) -> String {
        let n = self.n();
        let mut s = String::with_capacity(self.cells.len() * 48 + 64);
        let _ = writeln!(
            s,
            "{},{},geaf,feasible,violations",
            self.x.name(),
            self.y.name()
        );
        for (j, y) in self.ys.iter().enumerate() {
            for (i, x) in self.xs.iter().enumerate() {
                let c = &self.cells[j * n + i];
                let _ = write!(s, "{x},{y},");
                if c.geaf.is_finite() {
                    let _ = write!(s, "{:e}", c.geaf);
                }
                s.push_str(if c.feasible() { ",true," } else { ",false," });
                c.violation_names(&mut s);
                s.push('\n');
            }
        }
        s
    }

    /// Read a map back from its CSV table.
    pub fn from_csv(text: &str, origin: &str) -> Result<MapResult, SweepError> {
        let bad = |row: usize, why: &str| input(format!("{origin}: row {row}: {why}"));
        let mut lines = text.lines();
        let header = lines.next().ok_or_else(|| bad(0, "empty file"))?;
        let cols: Vec<&str> = header.split(',').collect();
        if cols.len() != 5 || cols[2..] != ["geaf", "feasible", "violations"] {
            return Err(bad(0, "not a sweep map table"));
        }
        let x = parse_var(cols[0])?;
        let y = parse_var(cols[1])?;
        let mut xs = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        let mut cells = Vec::new();
        for (k, line) in lines.enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 5 {
                return Err(bad(k + 1, "expected 5 fields"));
            }
            let num = |t: &str| t.parse::<f64>().map_err(|_| bad(k + 1, "bad number"));
            let (xv, yv) = (num(f[0])?, num(f[1])?);
            if ys.last() != Some(&yv) {
                ys.push(yv);
            }
            if ys.len() == 1 {
                xs.push(xv);
            }
            let geaf = if f[2].is_empty() {
                f64::INFINITY
            } else {
                num(f[2])?
            };
            let (violations, first) =
                Cell::parse_violations(f[4]).ok_or_else(|| bad(k + 1, "unknown constraint"))?;
            cells.push(Cell {
                geaf,
                violations,
                first,
            });
        }
        let n = xs.len();
        if n < 2 || ys.len() != n || cells.len() != n * n {
            return Err(bad(0, "the table is not a complete square grid"));
        }
        Ok(MapResult {
            x,
            y,
            xs,
            ys,
            cells,
        })
    }

    /// The summary of this map.
    pub fn summary(&self, base: &Problem, fingerprint: String, png: bool) -> MapSummary {
        let mut violations = BTreeMap::new();
        let mut first = BTreeMap::new();
        for (k, name) in CONSTRAINTS.iter().enumerate() {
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
    let mut cells = Vec::with_capacity(total);
    let mut designs = Vec::with_capacity(chunk.min(total));
    let mut start = 0;
    while start < total {
        let end = (start + chunk).min(total);
        designs.clear();
        designs.extend((start..end).map(|k| {
            let mut d = base.design;
            d.set(x, xs[k % n]);
            d.set(y, ys[k / n]);
            d
        }));
        let results = engine.assess(base, &designs)?;
        if results.len() != designs.len() {
            return Err(SweepError::Engine(EngineError::Device(format!(
                "the {} engine returned {} assessments for {} designs",
                engine.name(),
                results.len(),
                designs.len()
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

/// Options of [`run_maps`].
#[derive(Debug, Clone)]
pub struct MapsOptions {
    /// Levels per axis.
    pub grid: usize,
    /// The maps (x, y).
    pub pairs: Vec<(Var, Var)>,
    /// Designs per engine call.
    pub chunk: usize,
    /// Skip maps already complete in the folder with a matching fingerprint.
    pub resume: bool,
    /// Draw the PNG images.
    pub plots: bool,
}

/// `summary.json` of a map sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapsSummary {
    pub format: String,
    pub grid: usize,
    pub base: DesignValues,
    pub engine: EngineTag,
    /// The overview image, when plots were drawn.
    pub overview: Option<String>,
    pub maps: Vec<MapSummary>,
}

/// What [`run_maps`] did.
#[derive(Debug, Clone)]
pub struct MapsReport {
    pub summary: MapsSummary,
    /// Maps computed by this run.
    pub computed: usize,
    /// Maps found complete (resume) and skipped.
    pub skipped: usize,
    /// Designs evaluated by this run.
    pub designs: u64,
    /// Region poses per design.
    pub poses: usize,
}

/// Name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";
/// Name of the overview image.
pub const OVERVIEW_FILE: &str = "overview.png";

/// Total cells of a map sweep (for a progress bar).
pub fn maps_cells(opts: &MapsOptions) -> u64 {
    (opts.grid * opts.grid * opts.pairs.len()) as u64
}

fn load_complete_map(
    dir: &Path,
    x: Var,
    y: Var,
    fp: &str,
    plots: bool,
) -> Option<(MapResult, MapSummary)> {
    let stem = map_stem(x, y);
    let meta: MapSummary = read_json(&dir.join(format!("{stem}.json"))).ok()?;
    if meta.fingerprint != fp || (plots && meta.png.is_none()) {
        return None;
    }
    if plots && !dir.join(format!("{stem}.png")).is_file() {
        return None;
    }
    let csv = dir.join(&meta.csv);
    let text = std::fs::read_to_string(&csv).ok()?;
    let map = MapResult::from_csv(&text, &csv.display().to_string()).ok()?;
    (map.x == x && map.y == y && map.n() == meta.grid).then_some((map, meta))
}

/// Run a map sweep into `dir`: per map `<x>-<y>.csv`, `<x>-<y>.png` and `<x>-<y>.json` (its
/// summary, written last: the completion mark), then `summary.json` and `overview.png`.
pub fn run_maps(
    engine: &dyn Engine,
    base: &Problem,
    dir: &Path,
    opts: &MapsOptions,
    progress: &dyn Fn(u64),
) -> Result<MapsReport, SweepError> {
    check_map_levels(opts.grid)?;
    if opts.pairs.is_empty() {
        return Err(input("no maps to draw"));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let tag = EngineTag::of(engine);
    let n = opts.grid;
    let mut maps = Vec::with_capacity(opts.pairs.len());
    let mut summaries = Vec::with_capacity(opts.pairs.len());
    let (mut computed, mut skipped) = (0, 0);
    for &(x, y) in &opts.pairs {
        let fp = map_fingerprint(base, n, x, y, &tag);
        if opts.resume {
            if let Some((map, meta)) = load_complete_map(dir, x, y, &fp, opts.plots) {
                progress((n * n) as u64);
                maps.push(map);
                summaries.push(meta);
                skipped += 1;
                continue;
            }
        }
        let map = compute_map(engine, base, x, y, n, opts.chunk, progress)?;
        let stem = map_stem(x, y);
        write_file(&dir.join(format!("{stem}.csv")), map.to_csv().as_bytes())?;
        if opts.plots {
            crate::plot::map_png(&dir.join(format!("{stem}.png")), &map, base)?;
        }
        let meta = map.summary(base, fp, opts.plots);
        write_json(&dir.join(format!("{stem}.json")), &meta)?;
        maps.push(map);
        summaries.push(meta);
        computed += 1;
    }
    if opts.plots {
        crate::plot::overview_png(&dir.join(OVERVIEW_FILE), &maps, base)?;
    }
    let summary = MapsSummary {
        format: "hsm-gpu sweep maps 1".into(),
        grid: n,
        base: DesignValues::from(&base.design),
        engine: tag,
        overview: opts.plots.then(|| OVERVIEW_FILE.to_string()),
        maps: summaries,
    };
    write_json(&dir.join(SUMMARY_FILE), &summary)?;
    Ok(MapsReport {
        summary,
        computed,
        skipped,
        designs: (computed * n * n) as u64,
        poses: base.region.pose_count(),
    })
}

// ---------------------------------------------------------------------------------------------
// Exact sums

const LIMBS: usize = 36;

/// An exact sum of non-negative finite f64 values (a fixed-point superaccumulator covering the
/// whole f64 range): the result does not depend on the order of the additions, so shards and
/// resumed runs give bit-identical means.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExactSum([u64; LIMBS]);

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum([0; LIMBS])
    }
}

fn ldexp(x: f64, mut e: i32) -> f64 {
    let mut x = x;
    while e > 1000 {
        x *= f64::from_bits(((1000 + 1023) as u64) << 52);
        e -= 1000;
    }
    while e < -1000 {
        x *= f64::from_bits(((-1000 + 1023) as u64) << 52);
        e += 1000;
    }
    x * f64::from_bits(((e + 1023) as u64) << 52)
}

impl ExactSum {
    fn add_at(&mut self, mut k: usize, v: u64) {
        let (s, mut carry) = self.0[k].overflowing_add(v);
        self.0[k] = s;
        while carry {
            k += 1;
            let (s, c) = self.0[k].overflowing_add(1);
            self.0[k] = s;
            carry = c;
        }
    }

    /// Add a non-negative finite value (others are ignored).
    pub fn add(&mut self, x: f64) {
        if !(x.is_finite() && x > 0.0) {
            return;
        }
        let bits = x.to_bits();
        let e = ((bits >> 52) & 0x7ff) as usize;
        let frac = bits & ((1u64 << 52) - 1);
        // x = m * 2^(shift - 1074)
        let (m, shift) = if e == 0 {
            (frac, 0)
        } else {
            (frac | (1u64 << 52), e - 1)
        };
        let (k, off) = (shift / 64, shift % 64);
        self.add_at(k, m << off);
        if off > 0 {
            let hi = m >> (64 - off);
            if hi != 0 {
                self.add_at(k + 1, hi);
            }
        }
    }

    /// Add another sum.
    pub fn add_sum(&mut self, o: &ExactSum) {
        let mut carry = 0u64;
        for k in 0..LIMBS {
            let (s1, c1) = self.0[k].overflowing_add(o.0[k]);
            let (s2, c2) = s1.overflowing_add(carry);
            self.0[k] = s2;
            carry = (c1 as u64) + (c2 as u64);
        }
    }

    /// The sum, rounded to f64.
    pub fn to_f64(&self) -> f64 {
        let Some(t) = (0..LIMBS).rev().find(|&k| self.0[k] != 0) else {
            return 0.0;
        };
        if t == 0 {
            return ldexp(self.0[0] as f64, -1074);
        }
        let mut u = ((self.0[t] as u128) << 64) | self.0[t - 1] as u128;
        if self.0[..t - 1].iter().any(|&l| l != 0) {
            u |= 1; // sticky bit: below the f64 rounding position
        }
        ldexp(u as f64, (t as i32 - 1) * 64 - 1074)
    }

    /// Exact text: `HEXpE`, the hexadecimal integer HEX times 2^E (`0` for zero).
    pub fn to_hex(&self) -> String {
        let Some(t) = (0..LIMBS).rev().find(|&k| self.0[k] != 0) else {
            return "0".into();
        };
        let mut s = format!("{:x}", self.0[t]);
        for k in (0..t).rev() {
            let _ = write!(s, "{:016x}", self.0[k]);
        }
        let digits = s.trim_end_matches('0').len();
        let zeros = s.len() - digits;
        s.truncate(digits);
        let _ = write!(s, "p{}", 4 * zeros as i64 - 1074);
        s
    }

    /// Parse [`ExactSum::to_hex`].
    pub fn from_hex(s: &str) -> Option<ExactSum> {
        let s = s.trim();
        if s == "0" {
            return Some(ExactSum::default());
        }
        let (digits, exp) = s.split_once('p')?;
        let shift = exp.parse::<i64>().ok()? + 1074;
        if digits.is_empty()
            || !digits.bytes().all(|b| b.is_ascii_hexdigit())
            || shift < 0
            || shift % 4 != 0
            || digits.len() as i64 + shift / 4 > (LIMBS * 16) as i64
        {
            return None;
        }
        let mut full = digits.to_string();
        full.extend(std::iter::repeat_n('0', (shift / 4) as usize));
        let mut out = ExactSum::default();
        let bytes = full.as_bytes();
        let mut end = bytes.len();
        let mut k = 0;
        while end > 0 {
            let start = end.saturating_sub(16);
            let part = std::str::from_utf8(&bytes[start..end]).ok()?;
            out.0[k] = u64::from_str_radix(part, 16).ok()?;
            k += 1;
            end = start;
        }
        Some(out)
    }
}

// ---------------------------------------------------------------------------------------------
// Full grid

/// One of the best designs of a full sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopDesign {
    /// Index in the N^6 grid (h most significant, alpha least).
    pub index: u64,
    /// Level of each variable (h, beta, psi, l, r_b, alpha).
    pub levels: [usize; 6],
    /// The design (file units).
    pub design: DesignValues,
    pub geaf: f64,
}

/// Statistics of one level of one variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelStats {
    pub level: usize,
    /// The variable's value at this level (file units).
    pub value: f64,
    /// Designs evaluated with the variable at this level.
    pub evaluated: u64,
    /// ... of which feasible.
    pub feasible: u64,
    /// Least GEAF over the feasible ones (null when none).
    pub min_geaf: Option<f64>,
    /// Mean GEAF over the feasible ones (null when none).
    pub mean_geaf: Option<f64>,
    /// The exact sum of their GEAF, `HEXpE` = HEX x 2^E (for merging shards bit-exactly).
    pub sum_geaf_exact: String,
}

/// The marginal statistics of one variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VarMarginal {
    pub var: String,
    pub unit: String,
    pub levels: Vec<LevelStats>,
}

/// The output (and checkpoint) of a full sweep or of one shard of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FullResult {
    pub format: String,
    /// Hash of everything the result depends on except the shard.
    pub fingerprint: String,
    /// Levels per variable.
    pub grid: usize,
    /// Best designs kept.
    pub top_k: usize,
    /// Designs per chunk.
    pub chunk: u64,
    pub base: DesignValues,
    pub engine: EngineTag,
    pub shard: Shard,
    /// N^6.
    pub designs_total: u64,
    /// Chunks of the whole grid.
    pub chunks_total: u64,
    /// Chunks of this shard.
    pub shard_chunks: u64,
    /// Chunks of this shard done (the first ones, in order).
    pub chunks_done: u64,
    pub complete: bool,
    pub evaluated: u64,
    pub feasible: u64,
    /// Designs violating each constraint.
    pub violations: BTreeMap<String, u64>,
    /// The best feasible designs, least GEAF first (ties: lowest index).
    pub best: Vec<TopDesign>,
    pub marginals: Vec<VarMarginal>,
}

/// Parameters of a full sweep.
#[derive(Debug, Clone)]
pub struct FullOptions {
    /// Levels per variable.
    pub grid: usize,
    /// Best designs to keep.
    pub top: usize,
    /// Designs per chunk (one engine call each).
    pub chunk: u64,
    pub shard: Shard,
    /// Continue from a checkpoint (or a complete result) in the folder.
    pub resume: bool,
    /// Stop (with a checkpoint) after this many chunks of this run.
    pub max_chunks: Option<u64>,
    /// Write a checkpoint at least this often.
    pub checkpoint_every: Duration,
}

impl FullOptions {
    /// Defaults for `grid` levels: top 20, [`DEFAULT_CHUNK`], whole grid, checkpoint every 30 s.
    pub fn new(grid: usize) -> FullOptions {
        FullOptions {
            grid,
            top: 20,
            chunk: DEFAULT_CHUNK as u64,
            shard: Shard::WHOLE,
            resume: false,
            max_chunks: None,
            checkpoint_every: Duration::from_secs(30),
        }
    }
}

/// The result file of a full sweep (or shard) in its folder.
pub fn full_file(shard: Shard) -> String {
    if shard.is_whole() {
        "full.json".into()
    } else {
        format!("full-shard-{}-of-{}.json", shard.index, shard.count)
    }
}

/// The checkpoint file of a full sweep (or shard).
pub fn checkpoint_file(shard: Shard) -> String {
    full_file(shard).replace(".json", ".checkpoint.json")
}

/// The fingerprint of a full sweep (all shards share it).
pub fn full_fingerprint(
    base: &Problem,
    grid: usize,
    top: usize,
    chunk: u64,
    e: &EngineTag,
) -> String {
    fingerprint(&format!(
        "hsm-gpu sweep full v1\n{}\ngrid={grid}\ntop={top}\nchunk={chunk}\nengine={}/{}\n",
        base.to_toml(),
        e.name,
        e.precision
    ))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct TopKey {
    geaf_bits: u64,
    index: u64,
}

#[derive(Debug, Clone, Default)]
struct LevelAcc {
    evaluated: u64,
    feasible: u64,
    min: f64,
    sum: ExactSum,
}

/// The accumulated state of a full sweep.
#[derive(Debug, Clone)]
struct FullState {
    n: usize,
    top_k: usize,
    evaluated: u64,
    feasible: u64,
    violations: [u64; CONSTRAINTS.len()],
    top: BinaryHeap<TopKey>,
    /// Per variable, per level.
    acc: Vec<Vec<LevelAcc>>,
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

impl FullState {
    fn new(n: usize, top_k: usize) -> FullState {
        FullState {
            n,
            top_k,
            evaluated: 0,
            feasible: 0,
            violations: [0; CONSTRAINTS.len()],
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

    fn add(&mut self, k: u64, c: &Cell) {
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

    fn merge(&mut self, o: &FullState) {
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

    fn from_result(r: &FullResult) -> Result<FullState, String> {
        let n = r.grid;
        let mut s = FullState::new(n, r.top_k);
        s.evaluated = r.evaluated;
        s.feasible = r.feasible;
        for (name, &count) in &r.violations {
            let code = CONSTRAINTS
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| format!("unknown constraint `{name}`"))?;
            s.violations[code] = count;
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

/// The fixed parts of a result: everything but the accumulated state.
#[derive(Debug, Clone)]
struct FullHeader {
    fingerprint: String,
    grid: usize,
    top_k: usize,
    chunk: u64,
    /// The base design (its r_a and lambda_max are kept in every design).
    base: Design,
    /// The level values of each variable.
    levels: [Vec<f64>; 6],
    engine: EngineTag,
    designs_total: u64,
    chunks_total: u64,
}

impl FullHeader {
    fn result(&self, s: &FullState, shard: Shard, done: u64) -> FullResult {
        let lv = &self.levels;
        let mut keys: Vec<TopKey> = s.top.iter().copied().collect();
        keys.sort();
        let best = keys
            .iter()
            .map(|k| TopDesign {
                index: k.index,
                levels: decode_index(k.index, self.grid),
                design: DesignValues::from(&full_design(&self.base, lv, k.index)),
                geaf: f64::from_bits(k.geaf_bits),
            })
            .collect();
        let marginals = Var::ALL
            .iter()
            .enumerate()
            .map(|(v, var)| VarMarginal {
                var: var.name().into(),
                unit: var.unit().into(),
                levels: s.acc[v]
                    .iter()
                    .enumerate()
                    .map(|(l, a)| LevelStats {
                        level: l,
                        value: lv[v][l],
                        evaluated: a.evaluated,
                        feasible: a.feasible,
                        min_geaf: (a.feasible > 0).then_some(a.min),
                        mean_geaf: (a.feasible > 0).then(|| a.sum.to_f64() / a.feasible as f64),
                        sum_geaf_exact: a.sum.to_hex(),
                    })
                    .collect(),
            })
            .collect();
        let shard_chunks = shard.chunks(self.chunks_total);
        FullResult {
            format: "hsm-gpu sweep full 1".into(),
            fingerprint: self.fingerprint.clone(),
            grid: self.grid,
            top_k: self.top_k,
            chunk: self.chunk,
            base: DesignValues::from(&self.base),
            engine: self.engine.clone(),
            shard,
            designs_total: self.designs_total,
            chunks_total: self.chunks_total,
            shard_chunks,
            chunks_done: done,
            complete: done == shard_chunks,
            evaluated: s.evaluated,
            feasible: s.feasible,
            violations: CONSTRAINTS
                .iter()
                .zip(&s.violations)
                .filter(|(_, &c)| c > 0)
                .map(|(n, &c)| (n.to_string(), c))
                .collect(),
            best,
            marginals,
        }
    }
}

/// Designs of this shard (for a progress bar).
pub fn full_shard_designs(opts: &FullOptions) -> Result<u64, SweepError> {
    let total = check_full_levels(opts.grid)?;
    let chunk = opts.chunk.max(1);
    let chunks = total.div_ceil(chunk);
    let mine = opts.shard.chunks(chunks);
    let mut designs = mine * chunk;
    // the last chunk of the grid may be short
    if mine > 0 && opts.shard.chunk(mine - 1) == chunks - 1 {
        designs -= chunks * chunk - total;
    }
    Ok(designs)
}

/// The CSV of the best designs.
pub fn top_csv(r: &FullResult) -> String {
    let mut s = String::from("rank,index,h,beta,psi,l,r_b,alpha,geaf\n");
    for (k, t) in r.best.iter().enumerate() {
        let d = &t.design;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{:e}",
            k + 1,
            t.index,
            d.h,
            d.beta,
            d.psi,
            d.l,
            d.r_b,
            d.alpha,
            t.geaf
        );
    }
    s
}

/// The CSV of the marginal statistics.
pub fn marginals_csv(r: &FullResult) -> String {
    let mut s =
        String::from("var,level,value,evaluated,feasible,share_feasible,min_geaf,mean_geaf\n");
    let opt = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for m in &r.marginals {
        for l in &m.levels {
            let share = if l.evaluated > 0 {
                l.feasible as f64 / l.evaluated as f64
            } else {
                0.0
            };
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{}",
                m.var,
                l.level,
                l.value,
                l.evaluated,
                l.feasible,
                share,
                opt(l.min_geaf),
                opt(l.mean_geaf)
            );
        }
    }
    s
}

fn write_full_outputs(dir: &Path, r: &FullResult) -> Result<(), SweepError> {
    let stem = full_file(r.shard).trim_end_matches(".json").to_string();
    write_file(&dir.join(format!("{stem}-top.csv")), top_csv(r).as_bytes())?;
    write_file(
        &dir.join(format!("{stem}-marginals.csv")),
        marginals_csv(r).as_bytes(),
    )?;
    write_json(&dir.join(full_file(r.shard)), r)
}

/// What [`run_full`] did.
#[derive(Debug, Clone)]
pub struct FullReport {
    pub result: FullResult,
    /// Designs evaluated by this run.
    pub designs: u64,
    pub poses: usize,
    /// Chunks found done (resume).
    pub resumed_chunks: u64,
}

/// Run a full sweep (or one shard of it) into `dir`. Outputs: `full.json` (or
/// `full-shard-I-of-N.json`) with `-top.csv` and `-marginals.csv` beside it; while running, a
/// checkpoint `*.checkpoint.json`, removed at the end.
pub fn run_full(
    engine: &dyn Engine,
    base: &Problem,
    dir: &Path,
    opts: &FullOptions,
    progress: &dyn Fn(u64),
) -> Result<FullReport, SweepError> {
    let designs_total = check_full_levels(opts.grid)?;
    if opts.chunk == 0 {
        return Err(input("--chunk must be at least 1"));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let tag = EngineTag::of(engine);
    let n = opts.grid;
    let header = FullHeader {
        fingerprint: full_fingerprint(base, n, opts.top, opts.chunk, &tag),
        grid: n,
        top_k: opts.top,
        chunk: opts.chunk,
        base: base.design,
        levels: full_levels(base, n),
        engine: tag,
        designs_total,
        chunks_total: designs_total.div_ceil(opts.chunk),
    };
    let shard = opts.shard;
    let out = dir.join(full_file(shard));
    let ckpt = dir.join(checkpoint_file(shard));
    let mut state = FullState::new(n, opts.top);
    let mut done = 0u64;
    let mut resumed = 0u64;
    if opts.resume {
        let matches = |r: &FullResult| r.fingerprint == header.fingerprint && r.shard == shard;
        if out.is_file() {
            if let Ok(r) = read_json::<FullResult>(&out) {
                if matches(&r) && r.complete {
                    progress(full_shard_designs(opts)?);
                    return Ok(FullReport {
                        designs: 0,
                        poses: base.region.pose_count(),
                        resumed_chunks: r.chunks_done,
                        result: r,
                    });
                }
            }
        }
        if ckpt.is_file() {
            let r: FullResult = read_json(&ckpt)?;
            if !matches(&r) {
                return Err(input(format!(
                    "{}: the checkpoint is for other parameters (fingerprint {}, shard {}); \
                     run without --resume to start again",
                    ckpt.display(),
                    r.fingerprint,
                    r.shard
                )));
            }
            state = FullState::from_result(&r)
                .map_err(|e| input(format!("{}: {e}", ckpt.display())))?;
            done = r.chunks_done;
            resumed = done;
            progress(r.evaluated);
        }
    }
    let lv = &header.levels;
    let shard_chunks = shard.chunks(header.chunks_total);
    let mut designs = Vec::with_capacity(opts.chunk.min(designs_total) as usize);
    let mut last_ckpt = Instant::now();
    let mut this_run = 0u64;
    let mut evaluated = 0u64;
    while done < shard_chunks {
        if opts.max_chunks.is_some_and(|m| this_run >= m) {
            break;
        }
        let c = shard.chunk(done);
        let start = c * opts.chunk;
        let end = (start + opts.chunk).min(designs_total);
        designs.clear();
        designs.extend((start..end).map(|k| full_design(&base.design, lv, k)));
        let results = engine.assess(base, &designs)?;
        if results.len() != designs.len() {
            return Err(SweepError::Engine(EngineError::Device(format!(
                "the {} engine returned {} assessments for {} designs",
                engine.name(),
                results.len(),
                designs.len()
            ))));
        }
        for (k, a) in (start..end).zip(&results) {
            state.add(k, &Cell::from_assessment(a));
        }
        evaluated += end - start;
        progress(end - start);
        done += 1;
        this_run += 1;
        if done < shard_chunks && last_ckpt.elapsed() >= opts.checkpoint_every {
            write_json(&ckpt, &header.result(&state, shard, done))?;
            last_ckpt = Instant::now();
        }
    }
    let result = header.result(&state, shard, done);
    if result.complete {
        write_full_outputs(dir, &result)?;
        if ckpt.exists() {
            std::fs::remove_file(&ckpt).map_err(|e| io_err(&ckpt, e))?;
        }
    } else {
        write_json(&ckpt, &result)?;
    }
    Ok(FullReport {
        result,
        designs: evaluated,
        poses: base.region.pose_count(),
        resumed_chunks: resumed,
    })
}

/// The shard result files among `inputs` (files, or folders searched for `full*.json`).
pub fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, SweepError> {
    let mut files = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| io_err(p, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
                    name.is_some_and(|n| {
                        (n == "full.json" || (n.starts_with("full-shard-") && n.ends_with(".json")))
                            && !n.ends_with(".checkpoint.json")
                    })
                })
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(input(format!(
                    "{}: no full-sweep results (full-shard-I-of-N.json) in this folder",
                    p.display()
                )));
            }
            files.extend(found);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(input(format!("{}: no such file or folder", p.display())));
        }
    }
    Ok(files)
}

/// Merge shard results into the result of the whole grid (identical to an unsharded run).
pub fn merge_results(parts: &[(String, FullResult)]) -> Result<FullResult, SweepError> {
    let Some((first_name, first)) = parts.first() else {
        return Err(input("merge needs at least one shard result"));
    };
    let count = first.shard.count;
    let mut seen: BTreeMap<u64, &str> = BTreeMap::new();
    let mut state: Option<FullState> = None;
    for (name, r) in parts {
        if r.format != first.format || r.fingerprint != first.fingerprint {
            return Err(input(format!(
                "{name}: fingerprint {} differs from {first_name}'s {} (different base design, \
                 grid, --top, --chunk or engine)",
                r.fingerprint, first.fingerprint
            )));
        }
        if r.shard.count != count {
            return Err(input(format!(
                "{name}: shard {} does not fit {first_name}'s shard {}",
                r.shard, first.shard
            )));
        }
        if !r.complete {
            return Err(input(format!(
                "{name}: shard {} is not complete ({} of {} chunks); finish it with --resume",
                r.shard, r.chunks_done, r.shard_chunks
            )));
        }
        if let Some(other) = seen.insert(r.shard.index, name) {
            return Err(input(format!(
                "{name}: shard {} is given twice (also {other})",
                r.shard
            )));
        }
        let s = FullState::from_result(r).map_err(|e| input(format!("{name}: {e}")))?;
        match &mut state {
            None => state = Some(s),
            Some(acc) => acc.merge(&s),
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(input(format!(
            "merge: missing shard(s) {}",
            missing.join(", ")
        )));
    }
    let state = state.expect("at least one part");
    let b = &first.base;
    let levels: Vec<Vec<f64>> = first
        .marginals
        .iter()
        .map(|m| m.levels.iter().map(|l| l.value).collect())
        .collect();
    let header = FullHeader {
        fingerprint: first.fingerprint.clone(),
        grid: first.grid,
        top_k: first.top_k,
        chunk: first.chunk,
        base: Design::from_degrees(b.r_a, b.lambda_max, b.h, b.beta, b.psi, b.l, b.r_b, b.alpha),
        levels: std::array::from_fn(|v| levels[v].clone()),
        engine: first.engine.clone(),
        designs_total: first.designs_total,
        chunks_total: first.chunks_total,
    };
    let mut r = header.result(&state, Shard::WHOLE, first.chunks_total);
    // the designs as the shards computed them (from the base problem, exactly)
    let designs: BTreeMap<u64, &TopDesign> = parts
        .iter()
        .flat_map(|(_, p)| p.best.iter().map(|t| (t.index, t)))
        .collect();
    for t in &mut r.best {
        if let Some(src) = designs.get(&t.index) {
            t.design = src.design;
        }
    }
    r.base = first.base;
    Ok(r)
}

/// Merge the shard results found in `inputs` and write the whole grid's outputs into `out`.
pub fn merge_full(inputs: &[PathBuf], out: &Path) -> Result<FullResult, SweepError> {
    let files = shard_files(inputs)?;
    let mut parts = Vec::with_capacity(files.len());
    for f in &files {
        let r: FullResult = read_json(f)?;
        parts.push((f.display().to_string(), r));
    }
    let r = merge_results(&parts)?;
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    write_full_outputs(out, &r)?;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_sum_is_order_independent_and_accurate() {
        let xs: Vec<f64> = (1..2000)
            .map(|k| (k as f64).sqrt() * 10f64.powi((k % 13) - 9))
            .collect();
        let mut a = ExactSum::default();
        for &x in &xs {
            a.add(x);
        }
        let mut b = ExactSum::default();
        let mut c = ExactSum::default();
        for (k, &x) in xs.iter().rev().enumerate() {
            if k % 2 == 0 {
                b.add(x)
            } else {
                c.add(x)
            }
        }
        b.add_sum(&c);
        assert_eq!(a, b);
        let naive: f64 = xs.iter().sum();
        assert!((a.to_f64() - naive).abs() <= 1e-12 * naive);
        assert_eq!(ExactSum::from_hex(&a.to_hex()), Some(a.clone()));
        let mut t = ExactSum::default();
        t.add(0.1);
        assert_eq!(t.to_f64(), 0.1);
        t.add(f64::MIN_POSITIVE / 8.0);
        assert_eq!(ExactSum::from_hex(&t.to_hex()), Some(t));
        assert_eq!(ExactSum::default().to_f64(), 0.0);
    }

    #[test]
    fn shards_cover_the_chunks_once() {
        for total in [0u64, 1, 5, 17] {
            for count in 1..6 {
                let mut all: Vec<u64> = Vec::new();
                for index in 1..=count {
                    let s = Shard { index, count };
                    all.extend((0..s.chunks(total)).map(|j| s.chunk(j)));
                }
                all.sort();
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn parse_inputs() {
        assert_eq!(parse_grid("coarse").unwrap(), 64);
        assert_eq!(parse_grid("dense").unwrap(), 256);
        assert_eq!(parse_grid("8").unwrap(), 8);
        assert!(parse_grid("1").is_err());
        assert!(parse_grid("x").is_err());
        assert_eq!(parse_vars("h,beta").unwrap(), vec![(Var::H, Var::Beta)]);
        assert_eq!(parse_vars("beta,h").unwrap(), vec![(Var::H, Var::Beta)]);
        assert_eq!(parse_vars("h,beta,psi").unwrap().len(), 3);
        assert_eq!(
            parse_vars("r_b:l,h:alpha").unwrap(),
            vec![(Var::H, Var::Alpha), (Var::L, Var::RB)]
        );
        assert!(parse_vars("h").is_err());
        assert!(parse_vars("h,zeta").is_err());
        assert!(parse_vars("h:h").is_err());
        assert!(parse_vars("h,h").is_err());
        assert!(Shard::parse("3/2").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("0/2").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        assert_eq!(decode_index(2 * 27 + 9 + 2, 3), [0, 0, 2, 1, 0, 2]);
    }
}
