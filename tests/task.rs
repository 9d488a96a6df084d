//! The constraint `task` ([`hsm_model::task`], design files' `[task]`): a task equal to the
//! central region gives the workspace constraint's verdicts, a task point just beyond the
//! stroke fails and one just inside passes, `max_error` against the analytic 3 sigma of the
//! Monte Carlo, and the parsing errors name the field.

mod common;

use common::{random_design, rng};
use hsm_engines::engine::{task_reports, Engine, ReferenceEngine};
use hsm_engines::fast::FastEngine;
use hsm_model::accuracy::{eaf, EafMethod, PoseStatus};
use hsm_model::constraints::{TaskReason, Violation};
use hsm_model::design::{Design, Problem, TaskShape, TaskSpace};
use hsm_model::geometry::Geometry;
use hsm_model::region::{centre_height, Region};
use hsm_model::task::{task_points, task_poses};

fn boxed(half: [f64; 3], tilt: f64, levels: usize, grid: usize) -> TaskSpace {
    TaskSpace {
        shape: TaskShape::Box {
            half_x: half[0],
            half_y: half[1],
            half_z: half[2],
        },
        offset_z: 0.0,
        tilt,
        levels,
        grid,
        max_error: None,
    }
}

fn with_task(design: Design, task: TaskSpace) -> Problem {
    Problem {
        task: Some(task),
        ..Problem::new(design)
    }
}

/// The region poses of a design that are not in the workspace (status not ok), f64 SVD.
fn failing_region_poses(p: &Problem) -> Option<Vec<usize>> {
    let g = Geometry::from_design(&p.design);
    let r = Region::new(&g, &p.region)?;
    Some(
        r.poses
            .iter()
            .enumerate()
            .filter(|(_, q)| eaf(&g, q, EafMethod::Svd).status != PoseStatus::Ok)
            .map(|(k, _)| k)
            .collect(),
    )
}

/// Designs with a region: the paper's two and random ones, some in the workspace, many not.
fn designs() -> Vec<Design> {
    let mut r = rng(31);
    let mut out = vec![Design::paper_initial(), Design::paper_optimum()];
    while out.len() < 60 {
        let d = random_design(&mut r);
        if Geometry::from_design(&d).z_limits().is_some() {
            out.push(d);
        }
    }
    out
}

#[test]
fn a_task_equal_to_the_region_gives_the_workspace_verdicts() {
    let spec = Problem::new(Design::paper_initial()).region;
    // grid 2: the 8 vertices of the region's box at its 27 orientations (the region less its
    // centre); grid 3 adds the centre and the face and edge midpoints.
    let half = [spec.half_x, spec.half_y, spec.half_z];
    let engine = FastEngine::new();
    let ds = designs();
    let (mut pass, mut fail) = (0, 0);
    for grid in [2, 3] {
        let mut base = with_task(Design::paper_initial(), boxed(half, spec.angle, 3, grid));
        // The workspace verdicts alone (the link rule is the region's too, but apart).
        base.limits.link_clearance = 0.0;
        let reports = task_reports(&engine, &base, &ds).unwrap();
        let assessed = engine.assess(&base, &ds).unwrap();
        for ((d, r), a) in ds.iter().zip(&reports).zip(&assessed) {
            let p = base.with_design(*d);
            let failing = failing_region_poses(&p).unwrap();
            let r = r.as_ref().expect("a design with a region has task poses");
            assert_eq!(r.poses, if grid == 2 { 8 * 27 } else { 27 * 27 });
            let workspace_fails =
                r.by_reason.unreachable + r.by_reason.out_of_stroke + r.by_reason.singular;
            assert_eq!(workspace_fails, r.failing, "no link or accuracy rule here");
            let region_fails = a
                .violations
                .iter()
                .any(|v| matches!(v, Violation::Workspace { .. }));
            assert_eq!(
                r.failing > 0,
                region_fails,
                "{d:?} grid {grid}: task {r:?} vs region's failing poses {failing:?}"
            );
            assert_eq!(r.failing > 0, !failing.is_empty());
            if grid == 2 {
                // The same poses fail: the region's vertex poses (index >= 27) are the task's,
                // vertex by vertex (x fastest, then y, z in both), orientation by orientation.
                let vertices: Vec<usize> = failing
                    .iter()
                    .filter(|&&k| k >= 27)
                    .map(|k| k - 27)
                    .collect();
                let task_failing = {
                    let g = Geometry::from_design(d);
                    let poses = task_poses(&p, &g).unwrap();
                    let statuses = ReferenceEngine.eaf_grid(&[*d], &poses).unwrap();
                    statuses
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| v.status != PoseStatus::Ok)
                        .map(|(k, _)| k)
                        .collect::<Vec<_>>()
                };
                assert_eq!(vertices, task_failing, "{d:?}");
                assert_eq!(r.failing, vertices.len());
                if r.failing > 0 {
                    fail += 1;
                    // The assessment stops at the workspace; the task is not evaluated.
                    assert!(!a.violations.iter().any(|v| v.name() == "task"));
                } else {
                    pass += 1;
                }
            }
        }
    }
    assert!(pass >= 2 && fail >= 10, "{pass} designs pass, {fail} fail");
}

/// A task of one point on the axis at R = I, `dz` above the stroke's end `end` (0: z_min,
/// 1: z_max) of the paper optimum.
fn stroke_end_task(end: usize, dz: f64) -> Problem {
    let d = Design::paper_optimum();
    let mut p = with_task(d, boxed([0.0; 3], 0.0, 1, 2));
    p.limits.link_clearance = 0.0;
    let z = Geometry::from_design(&d).z_limits().unwrap();
    let zc = centre_height(z, &p.region);
    let target = if end == 0 { z.0 } else { z.1 };
    p.task.as_mut().unwrap().offset_z = target + dz - zc;
    p
}

#[test]
fn a_task_point_beyond_the_stroke_fails_and_one_inside_passes() {
    let engines: [&dyn Engine; 2] = [&ReferenceEngine, &FastEngine::new()];
    for e in engines {
        for (end, outward) in [(0, -1.0), (1, 1.0)] {
            let outside = stroke_end_task(end, 0.1 * outward);
            let inside = stroke_end_task(end, -0.1 * outward);
            let ro = task_reports(e, &outside, &[outside.design]).unwrap()[0].unwrap();
            let ri = task_reports(e, &inside, &[inside.design]).unwrap()[0].unwrap();
            assert_eq!(ro.poses, 1);
            assert!(ri.passes(), "{} end {end}: {ri:?}", e.name());
            let w = ro.worst.expect("the point beyond the stroke fails");
            assert_eq!(w.reason, TaskReason::OutOfStroke, "{} end {end}", e.name());
            // The sliders move about as far as the platform here (0.1 mm of z is a fraction
            // of a millimetre of travel).
            assert!(w.margin < 0.0 && w.margin > -0.5, "margin {}", w.margin);
            assert_eq!(w.unit, "mm");
            // And through the assessment: only the task fails.
            let a = e.assess(&outside, &[outside.design]).unwrap().remove(0);
            let names: Vec<String> = a.violations.iter().map(|v| v.name()).collect();
            assert_eq!(names, ["task"], "{}", e.name());
            assert!(a.violation_amount() > 0.0);
            let a = e.assess(&inside, &[inside.design]).unwrap().remove(0);
            assert!(a.feasible(), "{:?}", a.violations);
        }
    }
}

#[test]
fn max_error_against_the_analytic_three_sigma_of_montecarlo() {
    // A region of one point (the centre, 27 orientations) and a task of the same poses: the
    // Monte Carlo's analytic 3 sigma is the largest over them.
    let d = Design::paper_optimum();
    let mut p = with_task(d, boxed([0.0; 3], 5.0, 3, 2));
    p.region.half_x = 0.0;
    p.region.half_y = 0.0;
    p.region.half_z = 0.0;
    let mc = hsm_model::montecarlo::run(&p, 100, 1, &|_| {}).unwrap();
    let s = mc.three_sigma_analytic;
    assert!(s.iter().all(|v| *v > 0.0));
    let e = FastEngine::new();
    let above: [f64; 6] = std::array::from_fn(|j| s[j] * (1.0 + 1e-6));
    p.task.as_mut().unwrap().max_error = Some(above);
    let r = task_reports(&e, &p, &[d]).unwrap()[0].unwrap();
    assert!(r.passes(), "{r:?}");
    assert_eq!(r.poses, 27);
    assert!(e.assess(&p, &[d]).unwrap()[0].feasible());
    let names = ["x", "y", "z", "theta_x", "theta_y", "theta_z"];
    for j in 0..6 {
        let mut below = above;
        below[j] = s[j] * (1.0 - 1e-6);
        p.task.as_mut().unwrap().max_error = Some(below);
        let r = task_reports(&e, &p, &[d]).unwrap()[0].unwrap();
        let w = r.worst.expect("a limit just below the 3 sigma fails");
        assert_eq!(w.reason, TaskReason::Accuracy);
        assert_eq!(w.component, Some(names[j]));
        assert_eq!(w.unit, if j < 3 { "um" } else { "deg" });
        let rel = -w.margin / s[j];
        assert!(
            rel > 0.0 && rel < 2e-6,
            "component {j}: margin {}",
            w.margin
        );
        assert!(r.failing >= 1);
        let a = e.assess(&p, &[d]).unwrap().remove(0);
        assert_eq!(a.violations.len(), 1);
        assert_eq!(a.violations[0].name(), "task");
    }
}

#[test]
fn a_cylinder_has_its_lattice_disc_and_its_side() {
    let t = TaskSpace {
        shape: TaskShape::Cylinder {
            radius: 100.0,
            height: 50.0,
        },
        ..boxed([0.0; 3], 0.0, 3, 9)
    };
    let pts = task_points(&t);
    // 49 lattice points of the 9 x 9 grid inside the disc (i^2 + j^2 <= 16), 26 circle points
    // less the 2 on the lattice (at 0 and 180 deg; 90 deg is not among k 360/26), at 9
    // heights.
    assert_eq!(pts.len(), 9 * (49 + 24));
    for q in &pts {
        assert!(q.x.hypot(q.y) <= 100.0 * (1.0 + 1e-9) && q.z.abs() <= 25.0 + 1e-9);
    }
    let side = pts
        .iter()
        .filter(|q| (q.x.hypot(q.y) - 100.0).abs() < 1e-9)
        .count();
    // On the circle: the 24 side points and the lattice's (+-4, 0), (0, +-4).
    assert_eq!(side, 9 * 28);
    // tilt 0: one orientation whatever the levels.
    assert_eq!(t.orientation_count(), 1);
    assert_eq!(
        TaskSpace {
            tilt: 3.0,
            levels: 2,
            ..t
        }
        .orientation_count(),
        8
    );
}

const PAPER: &str = "r_a = 1000.0\nlambda_max = 800.0\nh = 188.9\nbeta = 56.4\npsi = 105.6\n\
                     l = 927.9\nr_b = 630.1\nalpha = 26.88\n";

fn parse(task: &str) -> Result<Problem, String> {
    Problem::from_toml_str(&format!("{PAPER}\n[task]\n{task}\n"), "t.toml")
        .map_err(|e| e.to_string())
}

#[test]
fn task_tables_are_read_and_written() {
    let p = parse("shape = \"cylinder\"\nradius = 150.0\nheight = 200.0").unwrap();
    let t = p.task.unwrap();
    assert_eq!(
        t.shape,
        TaskShape::Cylinder {
            radius: 150.0,
            height: 200.0
        }
    );
    assert_eq!(
        (t.offset_z, t.tilt, t.levels, t.grid, t.max_error),
        (0.0, 0.0, 3, 9, None)
    );
    // (The design's angles go through radians and back: compared apart.)
    let back = Problem::from_toml_str(&p.to_toml(), "again").unwrap();
    assert_eq!(back.task, p.task);
    let ex = Problem::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/task_example.toml"
    )))
    .unwrap();
    assert!(ex.task.unwrap().max_error.is_some());
    assert_eq!(
        Problem::from_toml_str(&ex.to_toml(), "again").unwrap().task,
        ex.task
    );
    // Without [task] nothing is written.
    assert!(!Problem::new(Design::paper_optimum())
        .to_toml()
        .contains("task"));
}

#[test]
fn task_errors_name_the_field() {
    let cases = [
        ("shape = \"cylinder\"\nheight = 200.0", "task.radius"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0", "task.half_z"),
        ("shape = \"box\"\nradius = 1.0\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0", "task.radius"),
        ("shape = \"cylinder\"\nradius = 1.0\nheight = 1.0\nhalf_z = 1.0", "task.half_z"),
        ("shape = \"sphere\"\nradius = 1.0", "task.shape"),
        ("radius = 1.0\nheight = 1.0", "shape"),
        ("shape = \"cylinder\"\nradius = 1.0\nheight = 1.0\nwidth = 3.0", "width"),
        ("shape = \"cylinder\"\nradius = -1.0\nheight = 1.0", "task.radius"),
        ("shape = \"cylinder\"\nradius = 1.0\nheight = nan", "task.height"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 2e6", "task.half_z"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\ngrid = 1", "task.grid"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\ngrid = 65", "task.grid"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\ntilt = 90.0", "task.tilt"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\ntilt = -1.0", "task.tilt"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\nlevels = 0", "task.levels"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\nlevels = 10", "task.levels"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\noffset_z = inf", "task.offset_z"),
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\nmax_error = [1.0, 2.0]", "task.max_error"),
        (
            "shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\nmax_error = [1, 1, 1, 0.1, 0.0, 0.1]",
            "task.max_error",
        ),
        // 40^3 positions x 27 orientations: beyond the pose guard.
        ("shape = \"box\"\nhalf_x = 1.0\nhalf_y = 1.0\nhalf_z = 1.0\ngrid = 40\ntilt = 1.0", "task.grid"),
    ];
    for (text, field) in cases {
        let e = parse(text).expect_err(text);
        assert!(e.contains(field), "{text:?}: {e}");
        assert!(e.contains("t.toml"), "{e}");
    }
    // Zero extents are a plane, a line or a point; levels 1 with a tilt is R = I.
    assert!(parse(
        "shape = \"box\"\nhalf_x = 0.0\nhalf_y = 0.0\nhalf_z = 0.0\nlevels = 1\ntilt = 3.0"
    )
    .is_ok());
}

fn hsm() -> assert_cmd::Command {
    let mut c = assert_cmd::Command::cargo_bin("hsm-gpu").unwrap();
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("HSM_GPU_REQUIRE");
    c
}

fn geaf_json(design: &str) -> serde_json::Value {
    let out = hsm()
        .args(["geaf", "--design", design, "--backend", "cpu", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn geaf_reports_the_task() {
    let v = geaf_json("data/task_example.toml");
    assert_eq!(v["feasible"], true);
    let t = &v["task"];
    assert_eq!(t["poses"], 17739);
    assert_eq!(t["failing"], 0);
    assert_eq!(t["passes"], true);
    assert!(t["worst"].is_null());
    assert_eq!(t["accuracy"]["component"], "y");
    // A tighter y limit: the task fails on accuracy, by the margin reported.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tight.toml");
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/task_example.toml"),
    )
    .unwrap()
    .replace("max_error = [35.0, 35.0,", "max_error = [35.0, 30.0,");
    std::fs::write(&path, text).unwrap();
    let v = geaf_json(path.to_str().unwrap());
    assert_eq!(v["feasible"], false);
    let t = &v["task"];
    let failing = t["failing"].as_u64().unwrap();
    assert!(failing > 0 && failing == t["by_reason"]["accuracy"].as_u64().unwrap());
    let w = &t["worst"];
    assert_eq!(w["reason"], "accuracy");
    assert_eq!(w["component"], "y");
    assert_eq!(w["unit"], "um");
    let margin = w["margin"].as_f64().unwrap();
    let largest = t["accuracy"]["value"].as_f64().unwrap();
    assert!(
        (margin - (30.0 - largest)).abs() < 1e-9,
        "{margin} vs {largest}"
    );
    assert_eq!(w["pose"].as_array().unwrap().len(), 6);
    let names: Vec<String> = v["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    assert!(
        names.len() == 1 && names[0].starts_with("task: ") && names[0].contains("accuracy (y)"),
        "{names:?}"
    );
    // Without a [task], no task object.
    assert!(geaf_json("data/paper_optimum.toml")["task"].is_null());
}

#[test]
fn optimise_lists_the_task_margins() {
    use hsm_jobs::optimise::margins;
    let p = Problem::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/task_example.toml"
    )))
    .unwrap();
    let m = margins(&p);
    let task: Vec<_> = m
        .iter()
        .filter(|m| m.constraint.starts_with("task"))
        .collect();
    let names: Vec<&str> = task.iter().map(|m| m.constraint.as_str()).collect();
    assert_eq!(
        names,
        [
            "task lambda >= 0",
            "task lambda <= lambda_max",
            "task link clearance >= 50",
            "task 3 sigma y <= 35"
        ]
    );
    assert!(task.iter().all(|m| m.margin > 0.0));
    let y = task[3];
    assert_eq!(y.unit, "um");
    assert!((y.margin - (35.0 - 31.4353)).abs() < 1e-3, "{}", y.margin);
    // No task: no task margins.
    let q = Problem { task: None, ..p };
    assert!(!margins(&q).iter().any(|m| m.constraint.starts_with("task")));
}

#[test]
fn a_task_violation_fits_a_semicolon_separated_list() {
    // `geaf --designs` joins a design's violations with ';'.
    let e = FastEngine::new();
    let p = stroke_end_task(1, 0.1);
    let a = e.assess(&p, &[p.design]).unwrap().remove(0);
    let text = a.violations[0].to_string();
    assert!(
        text.starts_with("task: 1 of 1 task poses fail") && !text.contains(';'),
        "{text}"
    );
}
