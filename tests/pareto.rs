//! The accuracy-room front (`hsm_jobs::pareto`, `hsm-gpu pareto`) and the volume constraint of
//! `optimise --min-volume`: the hypervolume against exact areas and a brute-force count, the
//! front's designs re-checked by the reference engine, the figures on the paper's
//! problem, reproducibility from the seed, and bad input.

use assert_cmd::Command;
use hsm_engines::engine::assess_reference;
use hsm_engines::fast::FastEngine;
use hsm_jobs::optimise::{active, optimise, OptimiseOptions};
use hsm_jobs::pareto::{hypervolume, pareto, Method, ParetoOptions, ParetoResult};
use hsm_model::accuracy::EafMethod;
use hsm_model::design::{Design, Problem};
use hsm_model::room::{column_volume, VolumeSpec};
use rand::{Rng, SeedableRng};

/// GEAF of the paper's optimum in this model, and of the GEAF optimum under every
/// constraint (vectors.json; `reproduce`).
const PAPER_OPTIMUM_GEAF: f64 = 3.9190246323828585e-08;
const GEAF_OPTIMUM: f64 = 1.9339e-8;
/// The paper optimum's collision-free volume (m^3, 128 columns).
const PAPER_OPTIMUM_ROOM: f64 = 0.472;

#[test]
fn the_hypervolume_is_the_area_of_the_union_of_rectangles() {
    assert_eq!(hypervolume(&[]), 0.0);
    assert!((hypervolume(&[(-7.0, 1.0)]) - 2.0).abs() < 1e-15);
    // Two overlapping rectangles: 2 + 2 - 1.
    assert!((hypervolume(&[(-7.0, 1.0), (-6.0, 2.0)]) - 3.0).abs() < 1e-15);
    // A dominated point adds nothing; points beyond the reference point count for nothing.
    assert!(
        (hypervolume(&[(-7.0, 1.0), (-6.5, 0.5), (-4.0, 9.0), (-8.0, -1.0)]) - 2.0).abs() < 1e-15
    );
    // Random sets against a count on a fine lattice of the plane.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    for _ in 0..5 {
        let pts: Vec<(f64, f64)> = (0..12)
            .map(|_| (rng.random_range(-8.0..-4.5), rng.random_range(-0.5..3.0)))
            .collect();
        let n = 1000;
        let (fx, vy) = (3.0 / n as f64, 3.0 / n as f64);
        let mut count = 0;
        for i in 0..n {
            for j in 0..n {
                let (f, v) = (-8.0 + (i as f64 + 0.5) * fx, (j as f64 + 0.5) * vy);
                if f <= -5.0 && pts.iter().any(|&(pf, pv)| pf <= f && pv >= v) {
                    count += 1;
                }
            }
        }
        let brute = count as f64 * fx * vy;
        let hv = hypervolume(&pts);
        assert!((hv - brute).abs() < 0.01, "{hv} against {brute}");
    }
}

fn front(method: Method, evals: usize, seed: u64) -> ParetoResult {
    let start = Problem::new(Design::paper_initial());
    let opts = ParetoOptions {
        method,
        evals,
        points: 12,
        seed,
        ..Default::default()
    };
    pareto(&start, &FastEngine::new(), &opts, |_| {}).unwrap()
}

/// Every method's front: non-dominated, sorted by room, each design feasible by the reference
/// engine with the reported GEAF and the check's volume; the search's hypervolume never falls.
#[test]
fn every_front_design_is_checked_and_none_dominates_another() {
    let start = Problem::new(Design::paper_initial());
    for method in [Method::Hybrid, Method::EpsilonCmaes, Method::Nsga2] {
        let r = front(method, 1200, 7);
        assert!(r.front.len() >= 10, "{method:?}: {} designs", r.front.len());
        for w in r.front.windows(2) {
            assert!(
                w[0].volume_m3 < w[1].volume_m3,
                "{method:?}: sorted by room"
            );
            assert!(
                w[0].geaf < w[1].geaf,
                "{method:?}: more room costs accuracy"
            );
        }
        let spec = VolumeSpec {
            columns: r.check_columns,
            ..Default::default()
        };
        for d in r.front.iter().step_by(3) {
            let check = assess_reference(&start.with_design(d.design), EafMethod::Svd);
            assert!(check.feasible(), "{method:?}: {:?}", check.violations);
            assert!((check.geaf.geaf / d.geaf - 1.0).abs() < 1e-12);
            let v = column_volume(&d.design, &spec, None).volume_collision_free_mm3 / 1e9;
            assert!((v / d.volume_m3 - 1.0).abs() < 1e-12);
        }
        for w in r.history.windows(2) {
            assert!(w[1].hypervolume >= w[0].hypervolume);
            assert!(w[1].evaluations > w[0].evaluations);
        }
        let last = r.history.last().unwrap();
        assert!(last.evaluations >= 1200 && last.evaluations < 1200 + 100);
        assert_eq!(r.evaluations, last.evaluations);
        let hv = hypervolume(
            &r.front
                .iter()
                .map(|d| (d.geaf.log10(), d.volume_m3))
                .collect::<Vec<_>>(),
        );
        assert_eq!(hv, r.hypervolume);
    }
}

#[test]
fn a_front_is_reproducible_from_its_seed() {
    let a = front(Method::Hybrid, 600, 11);
    let b = front(Method::Hybrid, 600, 11);
    assert_eq!(a.front, b.front);
    assert_eq!(a.hypervolume, b.hypervolume);
    let c = front(Method::Hybrid, 600, 12);
    assert_ne!(a.front, c.front);
}

/// The figures on the paper's problem with the default options: an end within 1 % of
/// the GEAF optimum, a design with at least the paper optimum's room and less GEAF, a
/// hypervolume above 4.98, the front reaching 3 m^3.
#[test]
fn the_default_front_of_the_paper_problem() {
    let start = Problem::new(Design::paper_initial());
    let r = pareto(
        &start,
        &FastEngine::new(),
        &ParetoOptions::default(),
        |_| {},
    )
    .unwrap();
    let end = r.front[0].geaf;
    assert!((end / GEAF_OPTIMUM - 1.0).abs() < 0.01, "end {end:e}");
    let best = r.best_with_room(PAPER_OPTIMUM_ROOM).unwrap();
    assert!(best.geaf < PAPER_OPTIMUM_GEAF, "{best:?}");
    assert!(r.hypervolume > 4.98, "hypervolume {}", r.hypervolume);
    assert!(r.front.last().unwrap().volume_m3 > 2.9);
    assert!(r.front.len() >= 30);
}

/// `--min-volume`: the optimum has the room, the constraint is active, and its GEAF lies at or
/// above the least GEAF of the whole problem and below the paper optimum's at its room.
#[test]
fn optimise_with_a_minimum_volume_meets_it_as_an_active_constraint() {
    let start = Problem::new(Design::paper_initial());
    let e = FastEngine::new();
    let r = optimise(
        &start,
        &e,
        &e,
        &OptimiseOptions {
            min_volume_m3: Some(PAPER_OPTIMUM_ROOM),
            ..Default::default()
        },
        |_| {},
    )
    .unwrap();
    let v = r.volume_m3.unwrap();
    assert!(
        (PAPER_OPTIMUM_ROOM..PAPER_OPTIMUM_ROOM * 1.01).contains(&v),
        "{v}"
    );
    let spec = VolumeSpec::default();
    let again = column_volume(&r.best.design, &spec, None).volume_collision_free_mm3 / 1e9;
    assert_eq!(again, v);
    assert!(active(&r.margins)
        .iter()
        .any(|c| c.starts_with("volume >= 0.472")));
    assert!(
        r.geaf > GEAF_OPTIMUM * 0.999 && r.geaf < PAPER_OPTIMUM_GEAF,
        "{:e}",
        r.geaf
    );
    assert!(assess_reference(&r.best, EafMethod::Svd).feasible());
}

fn hsm() -> Command {
    Command::cargo_bin("hsm-gpu").unwrap()
}

#[test]
fn pareto_writes_files_that_load_again_and_json_with_the_contract_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = hsm()
        .args([
            "pareto",
            "--backend",
            "cpu",
            "--evals",
            "600",
            "--points",
            "8",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "front",
        "hypervolume",
        "reference_point",
        "evaluations",
        "seconds",
        "dominates_paper_optimum",
    ] {
        assert!(j.get(k).is_some(), "key {k}");
    }
    assert_eq!(j["reference_point"], serde_json::json!([-5.0, 0.0]));
    let f = &j["front"][0];
    assert!(f["geaf"].as_f64().unwrap() > 0.0 && f["volume_m3"].as_f64().unwrap() > 0.0);
    assert!(f["design"]["h"].as_f64().is_some());
    let file: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("front.json")).unwrap()).unwrap();
    assert_eq!(file["front"], j["front"]);
    let png = std::fs::read(dir.path().join("front.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // front.csv is a design table: `geaf --designs` reads it and gives the same GEAF.
    let csv = dir.path().join("front.csv");
    let again = dir.path().join("again.csv");
    hsm()
        .args(["geaf", "--backend", "reference", "--designs"])
        .arg(&csv)
        .arg("--out")
        .arg(&again)
        .assert()
        .success();
    let text = std::fs::read_to_string(&again).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header.iter().filter(|h| **h == "geaf").count(),
        1,
        "{header:?}"
    );
    let g = header.iter().position(|h| *h == "geaf").unwrap();
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    let geaf: f64 = first[g].parse().unwrap();
    assert!((geaf / f["geaf"].as_f64().unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn bad_pareto_and_min_volume_input_exits_2_naming_the_flag() {
    for (args, what) in [
        (vec!["pareto", "--max-error", "1,2"], "--max-error"),
        (vec!["pareto", "--max-error", "1,-2,3"], "--max-error"),
        (vec!["pareto", "--evals", "0"], "--evals"),
        (vec!["pareto", "--points", "1"], "--points"),
        (vec!["pareto", "--columns", "1"], "--columns"),
        (vec!["pareto", "--out", "-"], "--out"),
        (vec!["optimise", "--min-volume", "0"], "--min-volume"),
        (vec!["optimise", "--min-volume", "nan"], "--min-volume"),
    ] {
        let out = hsm().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(what), "{args:?}: {err}");
    }
    // A room no design has: exit 1 with the most room found.
    let out = hsm()
        .args([
            "optimise",
            "--backend",
            "cpu",
            "--min-volume",
            "50",
            "--max-evals",
            "2000",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("the most room of a feasible design"));
}

/// With an accuracy limit the room is V_T, the accurate part of V: never more than V, and
/// equal to the check's accurate column volume.
#[test]
fn with_max_error_the_room_is_the_accurate_part_of_the_volume() {
    let start = Problem::new(Design::paper_initial());
    let lim = [25.0, 25.0, 25.0];
    let opts = ParetoOptions {
        evals: 600,
        points: 8,
        max_error_um: Some(lim),
        ..Default::default()
    };
    let r = pareto(&start, &FastEngine::new(), &opts, |_| {}).unwrap();
    assert!(r.front.len() >= 3, "{} designs", r.front.len());
    let pa = hsm_model::position_error::PositionAccuracy::new(&start.budget);
    let spec = VolumeSpec {
        columns: r.check_columns,
        max_error_um: Some(lim),
        ..Default::default()
    };
    for d in &r.front {
        let vt = d.volume_accurate_m3.unwrap();
        assert!(vt > 0.0 && vt <= d.volume_m3 + 1e-12, "{d:?}");
        assert_eq!(d.room_m3(), vt);
        let again = column_volume(&d.design, &spec, Some(&pa))
            .volume_accurate_mm3
            .unwrap()
            / 1e9;
        assert!((again / vt - 1.0).abs() < 1e-12);
    }
    for w in r.front.windows(2) {
        assert!(w[0].room_m3() < w[1].room_m3() && w[0].geaf < w[1].geaf);
    }
}
