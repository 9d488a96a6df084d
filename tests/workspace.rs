//! The constant-orientation workspace (`hsm_jobs::workspace`, `hsm-gpu workspace`): the box
//! contains it, the grid volume agrees with a Monte Carlo estimate on the reference path and
//! converges from N to 2N, the fast CPU and GPU engines agree away from the boundary, the
//! analytic 3 sigma shortcut equals the full E S E^T, and bad input exits with 2.

mod common;

use assert_cmd::Command;
use hsm_engines::engine::Engine;
use hsm_engines::fast::FastEngine;
use hsm_jobs::workspace::accuracy::PositionAccuracy;
use hsm_jobs::workspace::bounds::workspace_box;
use hsm_jobs::workspace::grid::{flag, PointJob};
use hsm_jobs::workspace::{compute, WorkspaceResult, WorkspaceSpec};
use hsm_model::accuracy::{eaf_svd, PoseStatus};
use hsm_model::design::{Design, ErrorBudget, Problem};
use hsm_model::error_model::error_matrix;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse_frame, Frame, Pose};
use hsm_model::math::{rotation_xyz, Vec3};
use hsm_model::montecarlo::analytic_three_sigma;
use rand::Rng;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn paper() -> [(&'static str, Design); 2] {
    [
        ("initial", Design::paper_initial()),
        ("optimum", Design::paper_optimum()),
    ]
}

fn spec(grid: usize, orientation_deg: [f64; 3]) -> WorkspaceSpec {
    WorkspaceSpec {
        grid,
        orientation_deg,
        section_cells: 40,
        ..Default::default()
    }
}

fn workspace(e: &dyn Engine, d: &Design, s: &WorkspaceSpec) -> WorkspaceResult {
    compute(e, &Problem::new(*d), s).unwrap()
}

fn job<'a>(e: &'a dyn Engine, d: &Design, deg: [f64; 3]) -> PointJob<'a> {
    let angles = Vec3::from_fn(|k, _| deg[k].to_radians());
    PointJob {
        engine: e,
        design: *d,
        geometry: Geometry::from_design(d),
        angles,
        rotation: rotation_xyz(angles.x, angles.y, angles.z),
        accuracy: PositionAccuracy::new(&ErrorBudget::default()),
        max_error_um: None,
        link_clearance: 50.0,
    }
}

const ORIENTATIONS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [5.0, -5.0, 10.0], [-15.0, 10.0, 30.0]];

#[test]
fn points_outside_the_box_are_never_in_the_workspace() {
    let mut rng = common::rng(11);
    for (_, d) in paper() {
        let g = Geometry::from_design(&d);
        for deg in ORIENTATIONS {
            let r = rotation_xyz(
                deg[0].to_radians(),
                deg[1].to_radians(),
                deg[2].to_radians(),
            );
            let b = workspace_box(&g, &r);
            assert!(!b.is_empty(), "{d:?} at {deg:?}: empty box {b:?}");
            let size = b.size();
            let mut outside = 0;
            let mut reachable_outside = 0;
            while outside < 4000 {
                // points in the box grown by its own size on every side
                let p =
                    Vec3::from_fn(|k, _| b.lo[k] - size[k] + 3.0 * size[k] * rng.random::<f64>());
                if b.contains(&p) {
                    continue;
                }
                outside += 1;
                let pose = Pose {
                    position: p,
                    angles: Vec3::from_fn(|k, _| deg[k].to_radians()),
                };
                let s = eaf_svd(&g, &pose);
                assert_ne!(
                    s.status,
                    PoseStatus::Ok,
                    "{p:?} outside {b:?} is in the workspace"
                );
                reachable_outside += s.status.reachable() as usize;
            }
            // the test is not empty: reachable (out-of-stroke) points exist outside the box
            assert!(reachable_outside > 0, "{deg:?}");
        }
    }
}

#[test]
fn grid_volume_agrees_with_a_monte_carlo_estimate_on_the_reference_path() {
    let fast = FastEngine::new();
    let mut rng = common::rng(5);
    for (name, d) in paper() {
        for deg in [ORIENTATIONS[0], ORIENTATIONS[1]] {
            let w = workspace(&fast, &d, &spec(128, deg));
            let g = Geometry::from_design(&d);
            let angles = Vec3::from_fn(|k, _| deg[k].to_radians());
            let m = 40_000;
            let hits = (0..m)
                .filter(|_| {
                    let p = Vec3::from_fn(|k, _| {
                        w.bounds.lo[k] + (w.bounds.hi[k] - w.bounds.lo[k]) * rng.random::<f64>()
                    });
                    eaf_svd(
                        &g,
                        &Pose {
                            position: p,
                            angles,
                        },
                    )
                    .status
                        == PoseStatus::Ok
                })
                .count();
            let share = hits as f64 / m as f64;
            let estimate = share * w.bounds.volume();
            let se = w.bounds.volume() * (share * (1.0 - share) / m as f64).sqrt();
            eprintln!(
                "{name} {deg:?}: grid {:.6e} (bound {:.2e}), Monte Carlo {estimate:.6e} +- {se:.2e}",
                w.volume_mm3, w.discretisation_bound_mm3
            );
            assert!(share > 0.01, "{name}: the box is mostly empty");
            assert!(
                (w.volume_mm3 - estimate).abs() <= 4.0 * se,
                "{name} {deg:?}: grid {} vs Monte Carlo {estimate} +- {se}",
                w.volume_mm3
            );
        }
    }
}

#[test]
fn the_volume_converges_from_n_to_2n_within_the_boundary_bound() {
    let fast = FastEngine::new();
    for (name, d) in paper() {
        let coarse = workspace(&fast, &d, &spec(48, [0.0; 3]));
        let fine = workspace(&fast, &d, &spec(96, [0.0; 3]));
        let diff = (coarse.volume_mm3 - fine.volume_mm3).abs();
        eprintln!(
            "{name}: V48 {:.6e} (bound {:.2e}), V96 {:.6e} (bound {:.2e}), |diff| {diff:.2e}",
            coarse.volume_mm3,
            coarse.discretisation_bound_mm3,
            fine.volume_mm3,
            fine.discretisation_bound_mm3
        );
        assert!(diff <= coarse.discretisation_bound_mm3, "{name}");
        // the bound shrinks like the boundary band, about by half
        let ratio = fine.discretisation_bound_mm3 / coarse.discretisation_bound_mm3;
        assert!((0.4..0.6).contains(&ratio), "{name}: bound ratio {ratio}");
        assert!(diff / fine.volume_mm3 < 0.005, "{name}: {diff}");
    }
}

#[test]
fn paper_designs_have_a_workspace_around_the_central_region() {
    let fast = FastEngine::new();
    for (name, d) in paper() {
        let w = workspace(&fast, &d, &spec(64, [0.0; 3]));
        assert!(w.volume_mm3 > 0.0 && w.inside > 0, "{name}");
        assert_eq!(w.points, 64 * 64 * 64);
        let c = &w.counts;
        assert_eq!(
            c.ok + c.out_of_stroke + c.unreachable + c.singular,
            w.points
        );
        assert_eq!(c.ok, w.inside);
        assert!(w.volume_mm3 < w.bounds.volume());
        let centre = w.region_centre.unwrap();
        let [z0, z1] = w.z_range.unwrap();
        assert!(
            z0 < centre[2] && centre[2] < z1,
            "{name}: {z0} {z1} {centre:?}"
        );
        // level and centred, the stroke limits are the z limits of docs/model.md
        let (lo, hi) = Geometry::from_design(&d).z_limits().unwrap();
        assert!(
            (z0 - lo).abs() < 1e-3 && (z1 - hi).abs() < 1e-3,
            "{name}: {z0} {z1} vs {lo} {hi}"
        );
        // the region's 9 points are inside at R = I
        let g = Geometry::from_design(&d);
        for p in hsm_model::region::region_points(Vec3::from(centre), &Default::default()) {
            assert!(w.bounds.contains(&p));
            let pose = Pose {
                position: p,
                angles: Vec3::zeros(),
            };
            assert_eq!(eaf_svd(&g, &pose).status, PoseStatus::Ok);
        }
        // the hook is not wired yet: nothing interferes
        assert_eq!(c.interfering, 0);
        assert_eq!(w.volume_collision_free_mm3, w.volume_mm3);
    }
}

#[test]
fn a_tilted_orientation_shrinks_the_workspace() {
    let fast = FastEngine::new();
    for (name, d) in paper() {
        let level = workspace(&fast, &d, &spec(48, [0.0; 3]));
        let tilted = workspace(&fast, &d, &spec(48, [15.0, -10.0, 20.0]));
        assert!(tilted.volume_mm3 < level.volume_mm3, "{name}");
        assert!(tilted.volume_mm3 > 0.0, "{name}");
    }
}

/// Whether cell `k` of a flag grid has a face neighbour of another status.
fn near_boundary(flags: &[u8], n: usize, k: usize) -> bool {
    let (ix, iy, iz) = (k % n, (k / n) % n, k / (n * n));
    let me = flags[k] & flag::STATUS;
    let mut nb = Vec::new();
    if ix > 0 {
        nb.push(k - 1);
    }
    if ix + 1 < n {
        nb.push(k + 1);
    }
    if iy > 0 {
        nb.push(k - n);
    }
    if iy + 1 < n {
        nb.push(k + n);
    }
    if iz > 0 {
        nb.push(k - n * n);
    }
    if iz + 1 < n {
        nb.push(k + n * n);
    }
    nb.iter().any(|&j| flags[j] & flag::STATUS != me)
}

fn compare_engines(a: &dyn Engine, b: &dyn Engine) {
    let n = 48;
    for (name, d) in paper() {
        for deg in [ORIENTATIONS[0], ORIENTATIONS[2]] {
            let ja = job(a, &d, deg);
            let jb = job(b, &d, deg);
            let bounds = workspace_box(&ja.geometry, &ja.rotation);
            let fa = ja.grid_flags(&bounds, n).unwrap();
            let fb = jb.grid_flags(&bounds, n).unwrap();
            let mismatches: Vec<usize> = (0..fa.len()).filter(|&k| fa[k] != fb[k]).collect();
            for &k in &mismatches {
                assert!(
                    near_boundary(&fa, n, k),
                    "{name} {deg:?}: cell {k} is {} on {} and {} on {}, away from any boundary",
                    fa[k],
                    a.name(),
                    fb[k],
                    b.name()
                );
            }
            eprintln!(
                "{name} {deg:?}: {} of {} cells differ between {} and {}, all at the boundary",
                mismatches.len(),
                fa.len(),
                a.name(),
                b.name()
            );
            assert!(
                mismatches.len() * 1000 < fa.len(),
                "{name}: too many differ"
            );
        }
    }
}

#[test]
fn the_fast_cpu_and_reference_engines_agree_except_at_the_boundary() {
    compare_engines(&FastEngine::new(), &hsm_engines::engine::ReferenceEngine);
}

#[test]
fn the_fast_cpu_and_gpu_engines_agree_except_at_the_boundary() {
    let Some(gpu) = common::gpu_f32() else {
        return;
    };
    compare_engines(&FastEngine::new(), gpu);
}

/// The whole computation on the fast CPU engine (its status kernel, the block-wise link rule)
/// and on the reference engine (eaf_grid with the SVD verdict, per point): the same counts
/// and volumes, also at a link limit where points interfere.
#[test]
fn the_fast_workspace_counts_equal_the_reference_engine() {
    let fast = FastEngine::new();
    for (name, d) in paper() {
        for deg in ORIENTATIONS {
            for clearance in [50.0, 200.0] {
                let s = WorkspaceSpec {
                    link_clearance: clearance,
                    ..spec(20, deg)
                };
                let a = workspace(&fast, &d, &s);
                let b = workspace(&hsm_engines::engine::ReferenceEngine, &d, &s);
                assert_eq!(a.counts, b.counts, "{name} {deg:?} {clearance}");
                assert_eq!(a.volume_mm3, b.volume_mm3);
                assert_eq!(a.volume_collision_free_mm3, b.volume_collision_free_mm3);
                assert_eq!(a.volume_half_grid_mm3, b.volume_half_grid_mm3);
                assert_eq!(a.boundary_cells, b.boundary_cells);
                eprintln!("{name} {deg:?} limit {clearance}: {:?}", a.counts);
                if clearance > 100.0 {
                    assert!(a.counts.interfering > 0, "{name} {deg:?}: {:?}", a.counts);
                }
            }
        }
    }
}

/// The grid's interference bits (decided block by block) against the hook at every inside
/// point, on a grid whose slabs are partly filled (N not a multiple of the slab depth).
#[test]
fn the_grid_link_rule_equals_the_hook_at_every_inside_point() {
    let fast = FastEngine::new();
    for (name, d) in paper() {
        for deg in [ORIENTATIONS[0], ORIENTATIONS[2]] {
            for clearance in [50.0, 120.0, 200.0] {
                let j = PointJob {
                    link_clearance: clearance,
                    ..job(&fast, &d, deg)
                };
                let b = workspace_box(&j.geometry, &j.rotation);
                let n = 30;
                let f = j.grid_flags(&b, n).unwrap();
                let h = hsm_jobs::workspace::grid::cell_size(&b, n);
                let mut interfering = 0;
                for (k, &fl) in f.iter().enumerate() {
                    let inside = fl & flag::STATUS == PoseStatus::Ok.code() as u8;
                    let p = hsm_jobs::workspace::grid::centre(
                        &b,
                        &h,
                        [k % n, (k / n) % n, k / (n * n)],
                    );
                    let frame = Frame {
                        position: p,
                        rotation: j.rotation,
                    };
                    let want =
                        inside && hsm_jobs::workspace::interferes(&j.geometry, &frame, clearance);
                    assert_eq!(
                        fl & flag::INTERFERING != 0,
                        want,
                        "{name} {deg:?} {clearance} cell {k}"
                    );
                    interfering += want as usize;
                }
                eprintln!("{name} {deg:?} limit {clearance}: {interfering} interfering cells");
            }
        }
    }
}

#[test]
fn the_three_sigma_shortcut_equals_the_full_covariance() {
    let mut rng = common::rng(3);
    let budget = ErrorBudget {
        actuator: 2.0,
        link: 7.0,
        platform_joint: 12.0,
        base_joint: 5.0,
        rail_alignment: 9.0,
    };
    let model = PositionAccuracy::new(&budget);
    for (_, d) in paper() {
        let g = Geometry::from_design(&d);
        let (lo, hi) = g.z_limits().unwrap();
        let mut checked = 0;
        while checked < 200 {
            let p = Vec3::new(
                rng.random_range(-300.0..300.0),
                rng.random_range(-300.0..300.0),
                rng.random_range(lo..hi),
            );
            let r = rotation_xyz(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.4..0.4),
            );
            let f = Frame {
                position: p,
                rotation: r,
            };
            let Ok(sol) = inverse_frame(&g, &f) else {
                continue;
            };
            let Some(e) = error_matrix(&sol, &p, &r) else {
                continue;
            };
            let want = analytic_three_sigma(&e, &budget);
            let got = model.three_sigma_of(&sol, &f).unwrap();
            for k in 0..3 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-9 * want[k],
                    "{k}: {} vs {}",
                    got[k],
                    want[k]
                );
            }
            let max = model.max_three_sigma(&g, &f).unwrap();
            assert_eq!(max, got[0].max(got[1]).max(got[2]));
            checked += 1;
        }
    }
}

#[test]
fn the_accuracy_constrained_workspace_grows_with_the_limit() {
    let fast = FastEngine::new();
    let d = Design::paper_initial();
    let at = |x: f64| {
        let s = WorkspaceSpec {
            max_error_um: Some(x),
            ..spec(40, [0.0; 3])
        };
        workspace(&fast, &d, &s)
    };
    let (tight, loose, all) = (at(40.0), at(80.0), at(1e9));
    let v = |w: &WorkspaceResult| w.accuracy.unwrap().volume_mm3;
    assert!(v(&tight) > 0.0);
    assert!(v(&tight) < v(&loose) && v(&loose) < all.volume_mm3);
    assert_eq!(v(&all), all.volume_mm3);
    // the region centre meets the docs/model.md 3 sigma (about 40 um there)
    let g = Geometry::from_design(&d);
    let c = tight.region_centre.unwrap();
    let f = Frame {
        position: Vec3::from(c),
        rotation: rotation_xyz(0.0, 0.0, 0.0),
    };
    let e = PositionAccuracy::new(&ErrorBudget::default())
        .max_three_sigma(&g, &f)
        .unwrap();
    assert!(e > 10.0 && e < 60.0, "{e}");
}

#[test]
fn the_comparison_picture_draws_both_designs_on_one_scale() {
    let fast = FastEngine::new();
    let s = WorkspaceSpec {
        section_cells: 120,
        ..spec(24, [0.0; 3])
    };
    let a = workspace(&fast, &Design::paper_initial(), &s);
    let b = workspace(&fast, &Design::paper_optimum(), &s);
    let dir = tempfile::tempdir().unwrap();
    let path = match std::env::var_os("HSM_WORKSPACE_PNG") {
        Some(p) => PathBuf::from(p),
        None => dir.path().join("workspace.png"),
    };
    hsm_plot::workspace::workspace_comparison_png(&path, &[("initial", &a), ("optimum", &b)])
        .unwrap();
    let png = std::fs::read(&path).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let (w, h) = hsm_plot::workspace::comparison_size(2);
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), w);
    assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), h);
}

// ---------------------------------------------------------------------------------------------
// The command line

fn hsm() -> Command {
    let mut c = Command::cargo_bin("hsm-gpu").unwrap();
    c.env_remove("HSM_GPU_REQUIRE");
    c
}

#[test]
fn the_command_reports_the_keys_of_cli_md_and_writes_its_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let design = data("paper_optimum.toml");
    let out = hsm()
        .args([
            "workspace",
            "--design",
            design.to_str().unwrap(),
            "--grid",
            "32",
        ])
        .args(["--backend", "cpu", "--max-error", "30", "--json", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "volume_mm3",
        "volume_collision_free_mm3",
        "z_range",
        "grid",
        "points",
        "inside",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["grid"], 32);
    assert_eq!(v["points"], 32 * 32 * 32);
    assert!(v["volume_mm3"].as_f64().unwrap() > 0.0);
    assert_eq!(v["z_range"].as_array().unwrap().len(), 2);
    let acc = v["accuracy"]["volume_mm3"].as_f64().unwrap();
    assert!(acc > 0.0 && acc <= v["volume_mm3"].as_f64().unwrap());
    for f in ["workspace.png", "section_xy.csv", "section_xz.csv"] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    let csv = std::fs::read_to_string(dir.path().join("section_xz.csv")).unwrap();
    assert!(csv.starts_with("x,y,z,status,interfering,eaf,error_um\n"));
    assert!(csv.contains(",ok,"));
}

/// `hsm-gpu workspace --backend gpu` (the device's census) against `--backend cpu`: the same
/// counts, volumes, boundary cells and accuracy-constrained volume at a limit that cuts the
/// workspace; the z range (found by the EAF kernels' f32 statuses on the axis) within 0.01 mm.
#[test]
fn the_command_on_the_gpu_reports_the_cpu_counts() {
    if common::gpu_f32().is_none() {
        return;
    }
    let design = data("paper_optimum.toml");
    let run = |backend: &str| -> Value {
        let out = hsm()
            .args(["workspace", "--design", design.to_str().unwrap()])
            .args([
                "--grid",
                "33",
                "--orientation",
                "5,-5,10",
                "--max-error",
                "30",
            ])
            .args(["--json", "--backend", backend])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{backend}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (gpu, cpu) = (run("gpu"), run("cpu"));
    for key in [
        "counts",
        "inside",
        "volume_mm3",
        "volume_collision_free_mm3",
        "boundary_cells",
        "volume_half_grid_mm3",
    ] {
        assert_eq!(gpu[key], cpu[key], "{key}");
    }
    assert_eq!(gpu["accuracy"], cpu["accuracy"]);
    let inside = cpu["accuracy"]["inside"].as_u64().unwrap();
    assert!(
        inside > 0 && inside < cpu["inside"].as_u64().unwrap(),
        "{inside}"
    );
    for k in 0..2 {
        let (a, b) = (
            gpu["z_range"][k].as_f64().unwrap(),
            cpu["z_range"][k].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 0.01, "z_range[{k}]: {a} vs {b}");
    }
    eprintln!(
        "gpu {} points/s, cpu {} points/s (debug build)",
        gpu["points_per_second"], cpu["points_per_second"]
    );
}

#[test]
fn bad_input_exits_with_2_naming_the_flag() {
    let design = data("paper_initial.toml");
    let d = design.to_str().unwrap();
    for (args, needle) in [
        (vec!["--grid", "1"], "--grid"),
        (vec!["--grid", "100000"], "--grid"),
        (vec!["--orientation", "1,2"], "--orientation"),
        (vec!["--orientation", "1,x,3"], "--orientation"),
        (vec!["--orientation", "0,0,NaN"], "--orientation"),
        (vec!["--orientation", "0,0,400"], "--orientation"),
        (vec!["--max-error", "0"], "--max-error"),
        (vec!["--max-error", "-5"], "--max-error"),
    ] {
        let out = hsm()
            .args(["workspace", "--design", d, "--backend", "cpu"])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
