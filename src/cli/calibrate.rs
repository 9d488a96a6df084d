//! `hsm-gpu calibrate`: calibration pose planning (docs/model.md, Calibration): a plan of N poses
//! from a candidate table or a pool drawn in the collision-free workspace, what it identifies,
//! the predicted accuracy after calibration beside the uncalibrated one, the greedy D-optimal
//! plan, random sets and the D bound; with `--simulate` the calibration simulated through the
//! exact kinematics.

use super::montecarlo::LABELS;
use super::{bad, load_problem, print_json, write_csv, BackendArg, EngineArgs};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use hsm_jobs::report::calibrate::DEFAULT_POOL;
use hsm_model::calibration::planning::{Criterion, Planner};
use hsm_model::calibration::pool::PoolSpec;
use hsm_model::calibration::prediction::Predictor;
use hsm_model::calibration::study::{self, CalibrationReport, Source, StudySpec};
use hsm_model::calibration::Noise;
use hsm_model::error::AnalysisError;
use hsm_model::kinematics::Pose;
use hsm_model::table::{read_poses, POSE_COLUMNS};
use std::path::{Path, PathBuf};

/// Plan sizes of the accuracy-against-N figure (those up to the candidates' count, and N).
const CURVE_POSES: [usize; 11] = [7, 8, 10, 12, 15, 20, 25, 30, 40, 50, 60];

#[derive(Clone, Copy, ValueEnum, Debug, PartialEq, Eq)]
pub enum CriterionArg {
    D,
    A,
    Accuracy,
}

impl From<CriterionArg> for Criterion {
    fn from(c: CriterionArg) -> Criterion {
        match c {
            CriterionArg::D => Criterion::D,
            CriterionArg::A => Criterion::A,
            CriterionArg::Accuracy => Criterion::Accuracy,
        }
    }
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Design file (TOML); its [budget] sets the errors' sizes, [limits] link_clearance the
    /// pool's collision rule.
    #[arg(long)]
    design: PathBuf,
    /// Candidate poses: a pose table (CSV x,y,z,theta,psi,phi; mm and degrees).
    #[arg(long, conflicts_with = "pool")]
    candidates: Option<PathBuf>,
    /// Draw this many candidates in the collision-free workspace (default 1500 when no
    /// --candidates).
    #[arg(long)]
    pool: Option<usize>,
    /// Pool: the largest |angle| per axis, degrees.
    #[arg(long, default_value_t = 10.0)]
    tilt: f64,
    /// Pool: the radius of the ball of positions around the region centre, mm.
    #[arg(long, default_value_t = 250.0)]
    reach: f64,
    /// Poses to measure, N.
    #[arg(long)]
    poses: usize,
    /// Tracker noise P_UM,O_DEG: one sigma per position axis (um) and per rotation axis (deg).
    #[arg(long, default_value = "10,0.001")]
    noise: String,
    /// What the plan optimises: d (log det), a (trace), accuracy (the largest predicted
    /// 3 sigma of x, y, z over the region).
    #[arg(long, value_enum, default_value = "accuracy")]
    criterion: CriterionArg,
    /// Simulate this many calibrations through the exact kinematics of perturbed machines.
    #[arg(long)]
    simulate: Option<u64>,
    /// Write the plan as a pose table (CSV, loadable by `eaf --poses`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the candidates (the pool drawn, or the table read) as a pose table.
    #[arg(long)]
    candidates_out: Option<PathBuf>,
    /// Folder for accuracy.png (3 sigma after calibration against N) and poses.png.
    #[arg(long)]
    figures: Option<PathBuf>,
    /// Seed of the pool, the random sets and the simulation.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// Parse `P_UM,O_DEG`.
fn parse_noise(s: &str) -> Result<Noise> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [p, o] = parts[..] else {
        return Err(bad(format!(
            "--noise `{s}`: expected two numbers P_UM,O_DEG (um per position axis, degrees per \
             rotation axis), got {}",
            parts.len()
        )));
    };
    let num = |t: &str, what: &str| -> Result<f64> {
        let v: f64 = t
            .parse()
            .map_err(|_| bad(format!("--noise `{s}`: {what} `{t}` is not a number")))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!(
                "--noise `{s}`: {what} must be finite and positive, got {v}"
            )));
        }
        Ok(v)
    };
    Ok(Noise {
        position_um: num(p, "the position sigma (um)")?,
        orientation_deg: num(o, "the orientation sigma (deg)")?,
    })
}

/// An analysis error as bad input naming its flag.
fn as_bad_input(e: AnalysisError) -> anyhow::Error {
    match e {
        AnalysisError::Input { field, reason } => bad(format!("--{field}: {reason}")),
        other => bad(format!("--design: {other}")),
    }
}

pub fn run(a: &CalibrateArgs) -> Result<()> {
    let p = load_problem(&a.design)?;
    let noise = parse_noise(&a.noise)?;
    if a.engine.backend == BackendArg::Gpu {
        eprintln!("note: calibrate runs on the CPU (rayon); there is no GPU path yet");
    }
    if let Some(t) = a.simulate {
        if t < 2 {
            return Err(bad(format!(
                "--simulate must be at least 2 trials, got {t}"
            )));
        }
    }
    let source = match (&a.candidates, a.pool) {
        (Some(path), _) => Source::Poses(read_poses(path)?.1),
        (None, pool) => Source::Pool(PoolSpec {
            count: pool.unwrap_or(DEFAULT_POOL),
            tilt_deg: a.tilt,
            reach_mm: a.reach,
            seed: a.seed,
        }),
    };
    let spec = StudySpec {
        source,
        poses: a.poses,
        noise,
        criterion: a.criterion.into(),
        seed: a.seed,
        simulate: a.simulate,
    };
    let r = study::run(&p, &spec).map_err(as_bad_input)?;
    if let Some(out) = &a.out {
        write_plan(out, &r.plan_poses).with_context(|| format!("writing {}", out.display()))?;
    }
    if let Some(out) = &a.candidates_out {
        write_plan(out, &r.candidate_poses)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    if let Some(dir) = &a.figures {
        figures(dir, &p, &spec, &r)?;
    }
    if a.json {
        return print_json(&hsm_jobs::report::calibrate::json(&r));
    }
    print_report(&r)?;
    Ok(())
}

/// The plan as a pose table (mm, degrees).
fn write_plan(path: &Path, poses: &[Pose]) -> Result<()> {
    let header: Vec<String> = POSE_COLUMNS.iter().map(|s| s.to_string()).collect();
    let rows: Vec<Vec<String>> = poses
        .iter()
        .map(|q| {
            let mut v: Vec<f64> = q.position.iter().copied().collect();
            v.extend(q.angles.iter().map(|x| x.to_degrees()));
            v.iter().map(|x| format!("{x}")).collect()
        })
        .collect();
    write_csv(path, &header, &rows)
}

fn figures(
    dir: &Path,
    p: &hsm_model::Problem,
    spec: &StudySpec,
    r: &CalibrationReport,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let pred = Predictor::new(p).map_err(as_bad_input)?;
    let cands = study::candidates(p, &spec.source).map_err(as_bad_input)?;
    let blocks = study::scaled_blocks(&cands, p, &spec.noise);
    let planner = Planner::new(&blocks, &pred.region, &pred.scaling.kappa);
    let mut ns: Vec<usize> = CURVE_POSES.to_vec();
    ns.push(spec.poses);
    ns.sort_unstable();
    ns.dedup();
    let curve = study::curve(&blocks, &pred, &planner, &ns, spec.criterion, spec.seed);
    let path = dir.join("accuracy.png");
    hsm_plot::calibration::accuracy_png(
        &path,
        &curve,
        &r.three_sigma_before,
        spec.criterion.name(),
    )
    .with_context(|| format!("writing {}", path.display()))?;
    let path = dir.join("poses.png");
    let g = hsm_model::geometry::Geometry::from_design(&p.design);
    let region = hsm_model::region::Region::new(&g, &p.region)
        .ok_or_else(|| as_bad_input(AnalysisError::NoRegion))?;
    let half = hsm_model::math::Vec3::new(p.region.half_x, p.region.half_y, p.region.half_z);
    let corners = (region.centre - half, region.centre + half);
    hsm_plot::calibration::poses_png(&path, &g, corners, &r.candidate_poses, &r.plan_poses)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn print_report(r: &CalibrationReport) -> anyhow::Result<()> {
    outln!(
        "plan of {} poses from {} candidates, criterion {}, noise {} um and {} deg",
        r.poses,
        r.candidates,
        r.criterion.name(),
        r.noise.position_um,
        r.noise.orientation_deg
    );
    outln!(
        "identifiable: {} of 48 errors (the candidates together: {})",
        r.identifiable,
        r.identifiable_candidates
    );
    for u in &r.unidentifiable {
        outln!("  not identifiable: {u}");
    }
    let i = &r.indices;
    outln!(
        "indices: O1 {:.4e}  O2 {:.4e}  O3 {:.4e}  O4 {:.4e}  O5 {:.4e}",
        i.o1,
        i.o2,
        i.o3,
        i.o4,
        i.o5
    );
    outln!(
        "{:<12} {:>10} {:>10} {:>10} {:>10}{}",
        "3 sigma",
        "before",
        "after",
        "greedy D",
        "random",
        if r.three_sigma_after_simulated.is_some() {
            format!(" {:>10}", "simulated")
        } else {
            String::new()
        }
    );
    for (j, label) in LABELS.iter().enumerate() {
        let f = |v: f64| {
            if j < 3 {
                format!("{v:>10.3}")
            } else {
                format!("{v:>10.6}")
            }
        };
        outln!(
            "{:<12} {} {} {} {}{}",
            label,
            f(r.three_sigma_before[j]),
            f(r.three_sigma_after[j]),
            f(r.three_sigma_after_greedy_d[j]),
            f(r.random_median_after[j]),
            r.three_sigma_after_simulated
                .map(|s| format!(" {}", f(s[j])))
                .unwrap_or_default()
        );
    }
    match (r.d_bound, r.d_efficiency_at_least) {
        (Some(b), Some(e)) => outln!(
            "D: log det {:.3}, bound {:.3} (D efficiency at least {:.3})",
            r.d_log_det,
            b,
            e
        ),
        _ => outln!("D: log det {:.3}", r.d_log_det),
    }
    Ok(())
}

/// `reproduce`'s calibration line: the paper's optimum planned with 30 poses (criterion
/// accuracy) from a pool of [`DEFAULT_POOL`] candidates within 250 mm and 10 deg of the
/// region centre, default tracker noise.
pub fn paper_optimum_study(seed: u64) -> Result<CalibrationReport> {
    let p = hsm_model::Problem::new(hsm_model::Design::paper_optimum());
    let spec = StudySpec {
        source: Source::Pool(PoolSpec {
            count: DEFAULT_POOL,
            tilt_deg: 10.0,
            reach_mm: 250.0,
            seed,
        }),
        poses: 30,
        noise: Noise::default(),
        criterion: Criterion::Accuracy,
        seed,
        simulate: None,
    };
    study::run(&p, &spec).map_err(as_bad_input)
}

/// The calibration study as `reproduce --json` reports it.
pub fn study_json(r: &CalibrationReport) -> serde_json::Value {
    serde_json::json!({
        "poses": r.poses,
        "candidates": r.candidates,
        "criterion": r.criterion,
        "identifiable": r.identifiable,
        "three_sigma_before": r.three_sigma_before,
        "three_sigma_after": r.three_sigma_after,
        "three_sigma_after_greedy_d": r.three_sigma_after_greedy_d,
        "random_median_after": r.random_median_after,
    })
}

/// The calibration study as `reproduce` prints it.
pub fn study_line(r: &CalibrationReport) -> String {
    let xyz = |v: &[f64; 6]| format!("{:.1}, {:.1}, {:.1}", v[0], v[1], v[2]);
    format!(
        "Calibration of the paper optimum ({} planned poses of {} drawn within 250 mm and 10 deg, \
         tracker 10 um and 0.001 deg; {} of 48 errors identifiable): x, y, z 3 sigma {} um \
         before, {} after ({} with {} random poses, median)",
        r.poses,
        r.candidates,
        r.identifiable,
        xyz(&r.three_sigma_before),
        xyz(&r.three_sigma_after),
        xyz(&r.random_median_after),
        r.poses
    )
}
