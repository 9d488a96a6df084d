//! The Python module `hsm_gpu._native` (re-exported by the package `hsm_gpu`): the commands of
//! `hsm-gpu` as functions that take a [`Design`](PyDesign) and numpy arrays and return the
//! dicts of the commands' `--json` (through [`hsm_gpu::report`], the functions the command line
//! prints), with per-row columns as numpy arrays. Every engine call runs with the GIL released.
//!
//! Errors follow the command line's exit codes: what it calls bad input (exit 2) raises
//! `ValueError` with its message, every other failure `RuntimeError`.

mod convert;
mod engines;
mod errors;

use convert::{json_to_py, py_to_json};
use engines::{select, EngineChoice};
use errors::{bad, message, runtime, to_py_err, Fail};

// The library's paths, through the facade crate hsm_gpu, in one place.
use hsm_gpu::jobs::optimise::{optimise as run_optimise, Objective, OptimiseOptions};
use hsm_gpu::jobs::pareto::{pareto as run_pareto, Method, ParetoOptions};
use hsm_gpu::jobs::workspace::{self as ws, WorkspaceError, WorkspaceSpec};
use hsm_gpu::model::calibration::planning::Criterion;
use hsm_gpu::model::calibration::pool::PoolSpec;
use hsm_gpu::model::calibration::study::{self, Source, StudySpec};
use hsm_gpu::model::calibration::Noise;
use hsm_gpu::model::design::{Design, DesignValues, Problem, Var};
use hsm_gpu::model::error::AnalysisError;
use hsm_gpu::model::error::DesignError;
use hsm_gpu::model::kinematics::Pose;
use hsm_gpu::model::room::columns::DEFAULT_COLUMNS;
use hsm_gpu::model::tolerance::{Mode, Target, ToleranceError};
use hsm_gpu::report::calibrate::{self as cal_report, DEFAULT_POOL};
use hsm_gpu::report::eaf::{eaf_batch, pose_from_row, status_names};
use hsm_gpu::report::geaf::{assess_table, geaf as geaf_report, violation_strings};
use hsm_gpu::report::optimise::{optimise_objective, RunError};
use hsm_gpu::report::pareto::{check_max_error, check_search, result_json, PaperComparison};
use hsm_gpu::report::tolerance::Analysis;
use hsm_gpu::report::{engine_json, montecarlo as mc_report, tolerance as tol_report};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A design and its problem (region, budget, bounds, limits, cost, task), validated as the
/// command line validates a design file.
#[pyclass(name = "Design", module = "hsm_gpu", frozen)]
pub struct PyDesign {
    problem: Problem,
    /// The file it came from, or how it was built (names it in messages and reports).
    origin: String,
}

impl PyDesign {
    /// Parse a design file's table (as a JSON object) as the command line parses the file.
    fn from_json(table: &serde_json::Value, origin: &str) -> PyResult<PyDesign> {
        let text = toml::to_string(table).map_err(|e| {
            bad(format!(
                "{origin}: cannot be written as a design table: {e}"
            ))
        })?;
        let problem = Problem::from_toml_str(&text, origin).map_err(|e| match e {
            // The TOML text is ours, not the caller's: the parser's message without the line
            // it quotes.
            DesignError::Parse { file, error } => match field_at(&text, error.span()) {
                Some(f) => bad(format!("{file}: field `{f}`: {}", error.message())),
                None => bad(format!("{file}: {}", error.message())),
            },
            e => to_py_err(e),
        })?;
        Ok(PyDesign {
            problem,
            origin: origin.to_string(),
        })
    }
}

/// The key (with its table, `region.levels`) whose value `span` of `text` points into: what a
/// parse error is about.
fn field_at(text: &str, span: Option<std::ops::Range<usize>>) -> Option<String> {
    let at = span?.start.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    // A missing field points at its table, not into a value.
    if at - start <= key.len() {
        return None;
    }
    let table = text[..start]
        .lines()
        .rev()
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').to_string());
    let key = key.trim().trim_matches('"');
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

#[pymethods]
impl PyDesign {
    /// `Design(h=..., beta=..., ...)`: the keys of a design file as keyword arguments (tables
    /// such as `region` as dicts).
    #[new]
    #[pyo3(signature = (**values), text_signature = "(**values)")]
    fn new(values: Option<&Bound<'_, PyDict>>) -> PyResult<PyDesign> {
        let table = match values {
            Some(v) => py_to_json(v.as_any(), "Design")?,
            None => serde_json::json!({}),
        };
        PyDesign::from_json(&table, "Design(...)")
    }

    /// Read and validate a design file (TOML).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyDesign> {
        let problem = Problem::load(&path).map_err(to_py_err)?;
        Ok(PyDesign {
            problem,
            origin: path.display().to_string(),
        })
    }

    /// A design from a dict with the keys of a design file.
    #[staticmethod]
    fn from_dict(table: &Bound<'_, PyAny>) -> PyResult<PyDesign> {
        PyDesign::from_json(&py_to_json(table, "dict")?, "dict")
    }

    /// The design file (TOML) of this design; non-default tables are written too.
    fn to_toml(&self) -> String {
        self.problem.to_toml()
    }

    /// The design file's table as a dict (`Design.from_dict(d.to_dict())` gives `d` back).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: serde_json::Value = toml::from_str(&self.problem.to_toml())
            .map_err(|e| runtime(format!("design table: {e}")))?;
        json_to_py(py, &v)
    }

    /// The eight design values in file units (mm, degrees).
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &hsm_gpu::report::design_json(&self.problem.design))
    }

    /// Where the design came from: a file path, "dict" or "Design(...)".
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    #[getter]
    fn r_a(&self) -> f64 {
        self.problem.design.r_a
    }
    #[getter]
    fn lambda_max(&self) -> f64 {
        self.problem.design.lambda_max
    }
    #[getter]
    fn h(&self) -> f64 {
        self.problem.design.get(Var::H)
    }
    #[getter]
    fn beta(&self) -> f64 {
        self.problem.design.get(Var::Beta)
    }
    #[getter]
    fn psi(&self) -> f64 {
        self.problem.design.get(Var::Psi)
    }
    #[getter]
    fn l(&self) -> f64 {
        self.problem.design.get(Var::L)
    }
    #[getter]
    fn r_b(&self) -> f64 {
        self.problem.design.get(Var::RB)
    }
    #[getter]
    fn alpha(&self) -> f64 {
        self.problem.design.get(Var::Alpha)
    }

    fn __repr__(&self) -> String {
        let v = DesignValues::from(&self.problem.design);
        format!(
            "Design(r_a={}, lambda_max={}, h={}, beta={}, psi={}, l={}, r_b={}, alpha={})",
            v.r_a, v.lambda_max, v.h, v.beta, v.psi, v.l, v.r_b, v.alpha
        )
    }
}

/// The (N, 6) float64 array `name`, read in place (no copy).
fn rows6<'py>(
    a: &Bound<'py, PyAny>,
    name: &str,
    columns: &str,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let arr: PyReadonlyArray2<'py, f64> = a.extract().map_err(|_| {
        let got = a
            .getattr("dtype")
            .map(|d| format!("an array of dtype {d}"))
            .unwrap_or_else(|_| a.get_type().to_string());
        bad(format!(
            "{name}: expected a float64 numpy array of shape (N, 6) with columns {columns}, got {got}"
        ))
    })?;
    let shape = arr.shape();
    if shape[1] != 6 {
        return Err(bad(format!(
            "{name}: expected shape (N, 6) with columns {columns}, got ({}, {})",
            shape[0], shape[1]
        )));
    }
    Ok(arr)
}

/// EAF of `design` at every row of `poses` (N, 6): x, y, z (mm), theta, psi, phi (degrees).
#[pyfunction]
#[pyo3(signature = (design, poses, backend = "auto", precision = "f32"))]
fn eaf<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    poses: &Bound<'py, PyAny>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let rows = rows6(poses, "poses", "x, y, z, theta, psi, phi")?;
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let view = rows.as_array();
    let d = design.problem.design;
    let c = py.detach(|| {
        let poses: Vec<Pose> = view
            .outer_iter()
            .enumerate()
            .map(|(i, r)| pose_from_row([r[0], r[1], r[2], r[3], r[4], r[5]], "poses", i))
            .collect::<Result<_, _>>()
            .map_err(to_py_err)?;
        eaf_batch(sel.engine.as_ref(), &d, &poses).map_err(to_py_err)
    })?;
    let n = c.eaf.len();
    let out = PyDict::new(py);
    out.set_item("eaf", c.eaf.into_pyarray(py))?;
    out.set_item("status", c.status.into_pyarray(py))?;
    out.set_item("reachable", c.reachable.into_pyarray(py))?;
    out.set_item("in_stroke", c.in_stroke.into_pyarray(py))?;
    let lambda = Array2::from_shape_vec((n, 6), c.lambda).expect("six per pose");
    out.set_item("lambda", lambda.into_pyarray(py))?;
    out.set_item("status_names", status_names().to_vec())?;
    out.set_item("engine", json_to_py(py, &engine_json(&sel))?)?;
    Ok(out)
}

/// GEAF and the constraint report of `design` (the keys of `geaf --json`).
#[pyfunction]
#[pyo3(signature = (design, backend = "auto", precision = "f32"))]
fn geaf<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let p = &design.problem;
    let v = py.detach(|| {
        geaf_report(sel.engine.as_ref(), p)
            .map(|r| r.json(p, engine_json(&sel)))
            .map_err(to_py_err)
    })?;
    json_to_py(py, &v)
}

/// GEAF and constraints of every row of `designs` (M, 6): h, beta, psi, l, r_b, alpha (mm,
/// degrees), with `design`'s r_a, lambda_max, region, bounds and limits (`geaf --designs`).
#[pyfunction]
#[pyo3(signature = (design, designs, backend = "auto", precision = "f32"))]
fn assess<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    designs: &Bound<'py, PyAny>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let rows = rows6(designs, "designs", "h, beta, psi, l, r_b, alpha")?;
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let view = rows.as_array();
    let base = &design.problem;
    let results = py.detach(|| {
        let ds: Vec<Design> = view
            .outer_iter()
            .map(|r| {
                let b = &base.design;
                Design::from_degrees(b.r_a, b.lambda_max, r[0], r[1], r[2], r[3], r[4], r[5])
            })
            .collect();
        assess_table(sel.engine.as_ref(), base, &ds).map_err(to_py_err)
    })?;
    let (mut g, mut feasible, mut violations) = (Vec::new(), Vec::new(), Vec::new());
    for r in &results {
        match r {
            Ok(a) => {
                g.push(a.geaf_value().unwrap_or(f64::NAN));
                feasible.push(a.feasible());
                violations.push(violation_strings(a));
            }
            Err(e) => {
                g.push(f64::NAN);
                feasible.push(false);
                violations.push(vec![format!("invalid design: {e}")]);
            }
        }
    }
    let out = PyDict::new(py);
    out.set_item("geaf", g.into_pyarray(py))?;
    out.set_item("feasible", feasible.into_pyarray(py))?;
    out.set_item("violations", violations)?;
    out.set_item("engine", json_to_py(py, &engine_json(&sel))?)?;
    Ok(out)
}

/// Monte Carlo error propagation beside the analytic 3 sigma (`montecarlo --json`); with
/// `exact=True` also through the exact kinematics, every error times `scale`; with `scales`
/// the linearity table (one exact run per scale, `--scales`).
#[pyfunction]
#[pyo3(signature = (design, trials = 5000, seed = 1, exact = false, scale = 1.0, scales = None, backend = "auto", precision = "f32"))]
#[allow(clippy::too_many_arguments)]
fn montecarlo<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    trials: u64,
    seed: u64,
    exact: bool,
    scale: f64,
    scales: Option<Vec<f64>>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let p = &design.problem;
    p.check_montecarlo_memory().map_err(to_py_err)?;
    if trials < 2 {
        return Err(bad(format!("trials must be at least 2, got {trials}")));
    }
    if scales.is_some() && scale != 1.0 {
        return Err(bad("scales: not with scale (give one of the two)"));
    }
    for s in scales.iter().flatten().chain([&scale]) {
        if !(s.is_finite() && *s >= 0.0) {
            return Err(bad(format!(
                "scale/scales must be finite and non-negative, got {s}"
            )));
        }
    }
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let v = py.detach(|| {
        let e = sel.engine.as_ref();
        if let Some(scales) = &scales {
            scales
                .iter()
                .map(|s| e.montecarlo_exact(p, trials, seed, *s, &|_| {}))
                .collect::<Result<Vec<_>, _>>()
                .map(|r| mc_report::linearity_json(trials, seed, &r, engine_json(&sel)))
        } else if exact {
            e.montecarlo_exact(p, trials, seed, scale, &|_| {})
                .map(|r| mc_report::exact_json(&r, engine_json(&sel)))
        } else {
            e.montecarlo(p, trials, seed, &|_| {})
                .map(|r| mc_report::json(&r, engine_json(&sel)))
        }
        .map_err(to_py_err)
    })?;
    json_to_py(py, &v)
}

/// The six 3 sigma targets x, y, z (um), theta_x, theta_y, theta_z (deg).
fn target_of(t: Vec<f64>) -> PyResult<Target> {
    let v: [f64; 6] = t.try_into().map_err(|t: Vec<f64>| {
        bad(format!(
            "target needs 6 numbers x,y,z,theta_x,theta_y,theta_z (um, deg), got {}",
            t.len()
        ))
    })?;
    Target::new(v).map_err(|e| bad(message(&e)))
}

fn mode_of(mode: &str) -> PyResult<Mode> {
    match mode {
        "rss" => Ok(Mode::Rss),
        "worst" => Ok(Mode::Worst),
        m => Err(bad(format!("mode: expected rss or worst, got `{m}`"))),
    }
}

/// Minimise GEAF (or the tolerance cost of `target`) from `design` (default: the paper's
/// initial design), as `optimise --json`.
#[pyfunction]
#[pyo3(signature = (design = None, seed = 1, max_evals = 40000, restarts = 1, objective = "geaf", target = None, mode = "rss", min_volume = None, backend = "auto", precision = "f32"))]
#[allow(clippy::too_many_arguments)]
fn optimise<'py>(
    py: Python<'py>,
    design: Option<PyRef<'py, PyDesign>>,
    seed: u64,
    max_evals: usize,
    restarts: usize,
    objective: &str,
    target: Option<Vec<f64>>,
    mode: &str,
    min_volume: Option<f64>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let start = design
        .map(|d| d.problem)
        .unwrap_or_else(|| Problem::new(Design::paper_initial()));
    start.design_within_bounds().map_err(to_py_err)?;
    if max_evals == 0 {
        return Err(bad("max_evals: must be at least 1"));
    }
    let objective = match (objective, target) {
        ("geaf", None) => Objective::Geaf,
        ("geaf", Some(_)) => return Err(bad("target: only with objective=\"tolerance-cost\"")),
        ("tolerance-cost", Some(t)) => Objective::ToleranceCost {
            target: target_of(t)?,
            mode: mode_of(mode)?,
        },
        ("tolerance-cost", None) => return Err(bad("objective=\"tolerance-cost\" needs a target")),
        (o, _) => {
            return Err(bad(format!(
                "objective: expected geaf or tolerance-cost, got `{o}`"
            )))
        }
    };
    if let Some(v) = min_volume {
        let max = hsm_gpu::report::optimise::MAX_MIN_VOLUME_M3;
        if !(v.is_finite() && v > 0.0 && v <= max) {
            return Err(bad(format!(
                "min_volume: must be a positive volume in m^3, at most {max:e}, got {v}"
            )));
        }
    }
    let opts = OptimiseOptions {
        objective,
        seed,
        max_evals,
        restarts,
        min_volume_m3: min_volume,
        ..OptimiseOptions::default()
    };
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let polish = hsm_gpu::FastEngine::new();
    let v = py.detach(|| {
        let (run, ()) = optimise_objective(&start, &opts, |p, o| {
            run_optimise(p, sel.engine.as_ref(), &polish, o, |_| {}).map(|r| (r, ()))
        })
        .map_err(|e| match e {
            RunError::Search(e) => runtime(message(&e)),
            RunError::Allocation(e) => runtime(format!(
                "allocating tolerances at the GEAF optimum: {}",
                message(&e)
            )),
        })?;
        Ok::<_, PyErr>(run.json(&start, &objective, min_volume, engine_json(&sel)))
    })?;
    json_to_py(py, &v)
}

/// The constant-orientation workspace of `design` (`workspace --json`).
/// `grid` None: the CLI's default (128); `orientation` None: (0, 0, 0).
#[pyfunction]
#[pyo3(signature = (design, grid = None, orientation = None, max_error = None, backend = "auto", precision = "f32"))]
fn workspace<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    grid: Option<usize>,
    orientation: Option<[f64; 3]>,
    max_error: Option<f64>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let p = &design.problem;
    let spec = WorkspaceSpec {
        grid: grid.unwrap_or(ws::DEFAULT_GRID),
        orientation_deg: orientation.unwrap_or([0.0; 3]),
        max_error_um: max_error,
        link_clearance: p.limits.link_clearance,
        ..Default::default()
    };
    spec.validate().map_err(|e| {
        let name = match e {
            WorkspaceError::Grid(_) => "grid",
            WorkspaceError::Orientation(_) => "orientation",
            WorkspaceError::MaxError(_) => "max_error",
            _ => "design",
        };
        bad(format!("{name}: {e}"))
    })?;
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let v = py.detach(|| match ws::compute(sel.engine.as_ref(), p, &spec) {
        Ok(r) => Ok(hsm_gpu::report::workspace::json(&r, engine_json(&sel))),
        Err(WorkspaceError::Engine(e)) => Err(runtime(format!(
            "workspace evaluation failed: {}",
            message(&e)
        ))),
        Err(e) => Err(bad(message(&e))),
    })?;
    json_to_py(py, &v)
}

/// Bad input for errors the user can fix; runtime failure otherwise (as the command line).
fn tolerance_err(e: ToleranceError) -> PyErr {
    match e {
        ToleranceError::Solver { .. } => runtime(message(&e)),
        e => bad(message(&e)),
    }
}

/// The error groups' contributions and, with `target`, the cost-optimal tolerances checked by
/// a Monte Carlo of `trials` (0: no check), as `tolerance --json`.
#[pyfunction]
#[pyo3(signature = (design, target = None, mode = "rss", per_chain = false, trials = 5000, seed = 1, backend = "auto", precision = "f32"))]
#[allow(clippy::too_many_arguments)]
fn tolerance<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    target: Option<Vec<f64>>,
    mode: &str,
    per_chain: bool,
    trials: u64,
    seed: u64,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let p = &design.problem;
    let target = target.map(target_of).transpose()?;
    let mode = mode_of(mode)?;
    let choice = EngineChoice::parse(backend, precision)?;
    let name = design.origin.clone();
    let v = py.detach(|| {
        let an = Analysis::new(p, per_chain).map_err(|e| bad(message(&e)))?;
        let alloc = match target {
            Some(t) => Some(an.allocate(p, t, mode).map_err(tolerance_err)?),
            None => None,
        };
        let mut mc = None;
        if let (Some((al, _)), true) = (&alloc, trials >= 2) {
            let check = tol_report::monte_carlo_check(
                p,
                &an.error_matrices,
                al,
                per_chain,
                trials,
                seed,
                || select(choice).map_err(Fail),
            );
            mc = Some(check.map_err(|Fail(e)| e)?);
        }
        Ok::<_, PyErr>(tol_report::report_json(
            &name,
            mode,
            per_chain,
            &an.contributions,
            alloc.as_ref(),
            mc.as_ref().map(|(m, _)| m),
        ))
    })?;
    json_to_py(py, &v)
}

/// The front of GEAF against the collision-free workspace volume (`pareto --json`) from
/// `design` (default: the paper's initial design); `max_error` (x, y, z in um) makes the room
/// the accuracy-constrained volume; `columns` None: the CLI's default (32).
#[pyfunction]
#[pyo3(signature = (design = None, max_error = None, points = 40, evals = 10000, seed = 1, method = "hybrid", columns = None, backend = "auto", precision = "f32"))]
#[allow(clippy::too_many_arguments)]
fn pareto<'py>(
    py: Python<'py>,
    design: Option<PyRef<'py, PyDesign>>,
    max_error: Option<Vec<f64>>,
    points: usize,
    evals: usize,
    seed: u64,
    method: &str,
    columns: Option<usize>,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let start = design
        .map(|d| d.problem)
        .unwrap_or_else(|| Problem::new(Design::paper_initial()));
    start.design_within_bounds().map_err(to_py_err)?;
    let columns = columns.unwrap_or(DEFAULT_COLUMNS);
    check_search(evals, points, columns)
        .map_err(|(option, why)| bad(format!("{option}: {why}")))?;
    let max_error_um = match max_error {
        None => None,
        Some(v) => {
            let v: [f64; 3] = v.try_into().map_err(|v: Vec<f64>| {
                bad(format!(
                    "max_error needs 3 numbers x,y,z (um), got {}",
                    v.len()
                ))
            })?;
            for (name, x) in ["x", "y", "z"].iter().zip(v) {
                check_max_error(name, x).map_err(|e| bad(format!("max_error: {e}")))?;
            }
            Some(v)
        }
    };
    let method = match method {
        "hybrid" => Method::Hybrid,
        "eps-cmaes" => Method::EpsilonCmaes,
        "nsga2" => Method::Nsga2,
        m => {
            return Err(bad(format!(
                "method: expected hybrid, eps-cmaes or nsga2, got `{m}`"
            )))
        }
    };
    let opts = ParetoOptions {
        method,
        evals,
        points,
        seed,
        max_error_um,
        columns,
        check_columns: 4 * columns,
    };
    let sel = select(EngineChoice::parse(backend, precision)?)?;
    let v = py.detach(|| {
        let r = run_pareto(&start, sel.engine.as_ref(), &opts, |_| {})
            .map_err(|e| runtime(message(&e)))?;
        let cmp = PaperComparison::of(&start, &r, opts.max_error_um);
        Ok::<_, PyErr>(result_json(&r, &cmp, Some(engine_json(&sel))))
    })?;
    json_to_py(py, &v)
}

/// Calibration pose planning (`calibrate --json`): a plan of `poses` poses from `candidates`
/// (an (M, 6) float64 pose array) or a pool of `pool` poses (default 1500) drawn within `tilt`
/// degrees and `reach` mm of the region centre; `noise` is the tracker's sigma (um per position
/// axis, degrees per rotation axis; None: the CLI's 10 um, 0.001 deg). Runs on the CPU whatever `backend` says (as the CLI).
#[pyfunction]
#[pyo3(signature = (design, poses, candidates = None, pool = None, tilt = 10.0, reach = 250.0, noise = None, criterion = "accuracy", simulate = None, seed = 1, backend = "auto", precision = "f32"))]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    design: PyRef<'py, PyDesign>,
    poses: usize,
    candidates: Option<&Bound<'py, PyAny>>,
    pool: Option<usize>,
    tilt: f64,
    reach: f64,
    noise: Option<(f64, f64)>,
    criterion: &str,
    simulate: Option<u64>,
    seed: u64,
    backend: &str,
    precision: &str,
) -> PyResult<Bound<'py, PyAny>> {
    EngineChoice::parse(backend, precision)?;
    let noise = noise.unwrap_or((10.0, 0.001));
    let p = &design.problem;
    let criterion = match criterion {
        "d" => Criterion::D,
        "a" => Criterion::A,
        "accuracy" => Criterion::Accuracy,
        c => {
            return Err(bad(format!(
                "criterion: expected d, a or accuracy, got `{c}`"
            )))
        }
    };
    for (v, what) in [
        (noise.0, "the position sigma (um)"),
        (noise.1, "the orientation sigma (deg)"),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!(
                "noise: {what} must be finite and positive, got {v}"
            )));
        }
    }
    if let Some(t) = simulate {
        if t < 2 {
            return Err(bad(format!("simulate must be at least 2 trials, got {t}")));
        }
    }
    let rows = match (candidates, pool) {
        (Some(_), Some(_)) => return Err(bad("candidates: not with pool (give one of the two)")),
        (Some(c), None) => Some(rows6(c, "candidates", "x, y, z, theta, psi, phi")?),
        (None, _) => None,
    };
    let view = rows.as_ref().map(|r| r.as_array());
    let v = py.detach(|| {
        let source = match view {
            Some(view) => Source::Poses(
                view.outer_iter()
                    .enumerate()
                    .map(|(i, r)| {
                        pose_from_row([r[0], r[1], r[2], r[3], r[4], r[5]], "candidates", i)
                    })
                    .collect::<Result<_, _>>()
                    .map_err(to_py_err)?,
            ),
            None => Source::Pool(PoolSpec {
                count: pool.unwrap_or(DEFAULT_POOL),
                tilt_deg: tilt,
                reach_mm: reach,
                seed,
            }),
        };
        let spec = StudySpec {
            source,
            poses,
            noise: Noise {
                position_um: noise.0,
                orientation_deg: noise.1,
            },
            criterion,
            seed,
            simulate,
        };
        study::run(p, &spec)
            .map(|r| cal_report::json(&r))
            .map_err(|e| match e {
                AnalysisError::Input { field, reason } => bad(format!("{field}: {reason}")),
                other => bad(format!("design: {other}")),
            })
    })?;
    json_to_py(py, &v)
}

/// The native module; the package `hsm_gpu` re-exports it.
#[pymodule]
#[pyo3(name = "_native")]
fn hsm_gpu_native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDesign>()?;
    m.add_function(wrap_pyfunction!(eaf, m)?)?;
    m.add_function(wrap_pyfunction!(geaf, m)?)?;
    m.add_function(wrap_pyfunction!(assess, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(optimise, m)?)?;
    m.add_function(wrap_pyfunction!(workspace, m)?)?;
    m.add_function(wrap_pyfunction!(tolerance, m)?)?;
    m.add_function(wrap_pyfunction!(pareto, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add("STATUS_NAMES", status_names().to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
