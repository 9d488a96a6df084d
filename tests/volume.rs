//! The column volume (`hsm_jobs::workspace::columns`): the room of a design as one number.
//! Judged by the point grid of `hsm_jobs::workspace::compute` (the fast engine's statuses,
//! equal to the reference's by the conformance suite) and by point verdicts of the f64
//! inverse kinematics.

use hsm_engines::engine::{Engine, ReferenceEngine};
use hsm_engines::fast::FastEngine;
use hsm_jobs::workspace::accuracy::PositionAccuracy;
use hsm_jobs::workspace::bounds::workspace_box;
use hsm_jobs::workspace::{compute, WorkspaceResult, WorkspaceSpec};
use hsm_model::accuracy::PoseStatus;
use hsm_model::design::{Design, Problem};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::room::columns::{column_volume, ColumnModel, VolumeSpec, DEFAULT_COLUMNS};
use rand::{Rng, SeedableRng};

/// The GEAF optimum under every constraint (`reproduce`'s engine optimum, 4 decimals).
fn geaf_optimum() -> Design {
    let mut d = Design::paper_initial();
    d.h = 400.0;
    d.beta = 70f64.to_radians();
    d.psi = 101.6701f64.to_radians();
    d.l = 820.5636;
    d.r_b = 700.0;
    d.alpha = (-33.2445f64).to_radians();
    d
}

fn designs() -> [(&'static str, Design); 3] {
    [
        ("initial", Design::paper_initial()),
        ("optimum", Design::paper_optimum()),
        ("geaf optimum", geaf_optimum()),
    ]
}

fn grid(d: &Design, n: usize, clearance: f64, max_error_um: Option<f64>) -> WorkspaceResult {
    let spec = WorkspaceSpec {
        grid: n,
        link_clearance: clearance,
        max_error_um,
        section_cells: 4,
        ..Default::default()
    };
    compute(&FastEngine::new(), &Problem::new(*d), &spec).unwrap()
}

fn columns(n: usize, clearance: f64) -> VolumeSpec {
    VolumeSpec {
        columns: n,
        link_clearance: clearance,
        max_error_um: None,
    }
}

/// At the default resolution the volume is within 0.5 % of the 256^3 point grid on the paper
/// designs and the GEAF optimum (the stated discretisation error), and within 0.05 % at 256
/// columns (z is exact; the grid's own error is about 0.2 % at 256).
#[test]
fn the_default_resolution_is_within_half_a_percent_of_the_fine_point_grid() {
    for (name, d) in designs() {
        let judge = grid(&d, 256, 50.0, None);
        let want = judge.volume_collision_free_mm3;
        for (n, tol) in [(DEFAULT_COLUMNS, 5e-3), (256, 2e-3)] {
            let v = column_volume(&d, &columns(n, 50.0), None);
            let rel = (v.volume_collision_free_mm3 / want - 1.0).abs();
            assert!(rel < tol, "{name} n={n}: {v:?} against {want} ({rel:.2e})");
            let same = (v.volume_mm3 - v.volume_collision_free_mm3).abs() <= 1e-12 * v.volume_mm3;
            assert!(same, "{name}: no link interferes at 50 mm");
        }
    }
}

/// Reach and stroke by columns equal the point verdicts of the f64 inverse kinematics at
/// random points of the box (singular points aside: they are measure zero and none is drawn).
#[test]
fn the_column_sets_equal_the_point_verdicts() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    let e = ReferenceEngine;
    for (name, d) in designs() {
        let g = Geometry::from_design(&d);
        let b = workspace_box(&g, &nalgebra::Matrix3::identity());
        let model = ColumnModel::new(&d);
        let poses: Vec<Pose> = (0..4000)
            .map(|_| {
                let p: [f64; 3] = std::array::from_fn(|k| rng.random_range(b.lo[k]..b.hi[k]));
                Pose::new(p[0], p[1], p[2], 0.0, 0.0, 0.0)
            })
            .collect();
        let st = e.eaf_grid(&[d], &poses).unwrap();
        let mut inside = 0;
        for (p, v) in poses.iter().zip(&st) {
            let q = p.position;
            assert_ne!(v.status, PoseStatus::Singular, "{name}");
            let ok = v.status == PoseStatus::Ok;
            assert_eq!(
                model.contains(q.x, q.y, q.z),
                ok,
                "{name} at {q:?}: {:?}",
                v.status
            );
            inside += ok as usize;
        }
        assert!(inside > 100, "{name}: {inside} inside");
    }
}

/// With link limits at which links interfere (120 and 200 mm), the collision-free volume
/// agrees with the point grid's (the hook of `workspace::interferes` at every grid point).
#[test]
fn the_collision_free_volume_agrees_with_the_point_grid_where_links_interfere() {
    for (name, d) in designs() {
        for clearance in [60.0, 80.0, 100.0, 110.0] {
            let judge = grid(&d, 128, clearance, None);
            let v = column_volume(&d, &columns(128, clearance), None);
            let lost = judge.volume_mm3 - judge.volume_collision_free_mm3;
            let got = v.volume_mm3 - v.volume_collision_free_mm3;
            eprintln!("{name} {clearance}: lost {lost:.4e} by points, {got:.4e} by columns");
            let err = (v.volume_collision_free_mm3 - judge.volume_collision_free_mm3).abs();
            assert!(
                err < 5e-3 * judge.volume_mm3,
                "{name} {clearance}: {err:.3e}"
            );
        }
    }
}

/// The accuracy-constrained volume agrees with the point grid's at the same limit.
#[test]
fn the_accurate_volume_agrees_with_the_point_grid() {
    let pa = PositionAccuracy::new(&Default::default());
    for (name, d) in designs() {
        for lim in [20.0, 30.0, 60.0] {
            let judge = grid(&d, 96, 50.0, Some(lim));
            let want = judge.accuracy.unwrap().volume_mm3;
            let spec = VolumeSpec {
                max_error_um: Some([lim; 3]),
                ..columns(96, 50.0)
            };
            let v = column_volume(&d, &spec, Some(&pa));
            let got = v.volume_accurate_mm3.unwrap();
            eprintln!("{name} {lim}: {want:.4e} by points, {got:.4e} by columns");
            assert!(
                (got - want).abs() <= 1e-2 * judge.volume_mm3,
                "{name} {lim}"
            );
        }
    }
}

/// Half the rows by the mirror give the volume of all the rows.
#[test]
fn the_mirror_halves_the_work_not_the_volume() {
    for (name, d) in designs() {
        let full = ColumnModel::from_geometry(Geometry::from_design(&d));
        for n in [31, 32] {
            let a = ColumnModel::new(&d).volume(&columns(n, 100.0), None);
            let b = full.volume(&columns(n, 100.0), None);
            let rel = |x: f64, y: f64| (x / y - 1.0).abs();
            assert!(rel(a.volume_mm3, b.volume_mm3) < 1e-3, "{name} {n}");
            assert!(
                (a.volume_collision_free_mm3 - b.volume_collision_free_mm3).abs()
                    < 1e-3 * b.volume_mm3
            );
        }
    }
}
