//! Design-space sweeps: cells against the reference engine, shards merged against one run,
//! resumed sweeps against uninterrupted ones, and the `sweep` / `merge` command lines.

use assert_cmd::Command;
use hsm_engines::engine::{assess_reference, Engine, ReferenceEngine};
use hsm_engines::fast::FastEngine;
use hsm_jobs::sweep::{
    self, compute_map, run_full, run_maps, Cell, FullOptions, FullResult, MapResult, MapsOptions,
    NoPlots, Shard,
};
use hsm_model::design::{Design, Problem, Var};
use hsm_model::EafMethod;
use hsm_plot::PngMaps;
use std::path::Path;

fn base() -> Problem {
    Problem::new(Design::paper_optimum())
}

/// A small deterministic generator (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn names(a: &hsm_engines::engine::Assessment) -> String {
    let mut s = String::new();
    Cell::from_assessment(a).violation_names(&mut s);
    s
}

/// The cell must equal the reference assessment of its design (GEAF within 1e-10 relative).
fn check_cell(p: &Problem, d: &Design, c: &Cell, what: &str) {
    let r = assess_reference(&p.with_design(*d), EafMethod::Svd);
    let rc = Cell::from_assessment(&r);
    assert_eq!(c.feasible(), r.feasible(), "{what}: feasibility");
    assert_eq!(
        c.violations,
        rc.violations,
        "{what}: violations {}",
        names(&r)
    );
    assert_eq!(c.first, rc.first, "{what}: first violation");
    if r.geaf.geaf.is_finite() {
        let rel = (c.geaf - r.geaf.geaf).abs() / r.geaf.geaf;
        assert!(
            rel <= 1e-10,
            "{what}: GEAF {} vs reference {} (rel {rel:e})",
            c.geaf,
            r.geaf.geaf
        );
    } else {
        assert!(c.geaf.is_infinite(), "{what}: GEAF {} vs undefined", c.geaf);
    }
}

#[test]
fn map_cells_equal_the_reference() {
    let p = base();
    let e = FastEngine::new();
    let mut rng = Rng(7);
    for (x, y) in [
        (Var::H, Var::Beta),
        (Var::RB, Var::Alpha),
        (Var::Psi, Var::L),
    ] {
        let n = 12;
        let map = compute_map(&e, &p, x, y, n, 50, &|_| {}).unwrap();
        assert_eq!(map.cells.len(), n * n);
        assert_eq!(map.xs[0], p.bounds.of(x)[0]);
        assert_eq!(map.xs[n - 1], p.bounds.of(x)[1]);
        // both feasible and infeasible cells occur on these maps
        assert!(map.feasible_count() > 0 && map.feasible_count() < n * n);
        for _ in 0..8 {
            let (i, j) = (rng.below(n), rng.below(n));
            let d = map.design(&p.design, i, j);
            // angles go through radians: equal to rounding
            assert!((d.get(x) - map.xs[i]).abs() <= 1e-12 * map.xs[i].abs().max(1.0));
            assert!((d.get(y) - map.ys[j]).abs() <= 1e-12 * map.ys[j].abs().max(1.0));
            for v in Var::ALL.into_iter().filter(|v| *v != x && *v != y) {
                assert_eq!(
                    d.get(v),
                    p.design.get(v),
                    "other variables at the base design"
                );
            }
            check_cell(
                &p,
                &d,
                map.cell(i, j),
                &format!("{}-{} ({i},{j})", x.name(), y.name()),
            );
        }
        // the best cell is the least feasible GEAF
        let best = map.best().unwrap();
        let min = map
            .cells
            .iter()
            .filter(|c| c.feasible())
            .map(|c| c.geaf)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(best.geaf, min);
    }
}

#[test]
fn map_csv_cells_equal_the_reference() {
    let p = base();
    let dir = tempfile::tempdir().unwrap();
    let opts = MapsOptions {
        grid: 6,
        pairs: vec![(Var::Beta, Var::RB)],
        chunk: 7,
        resume: false,
    };
    let rep = run_maps(&FastEngine::new(), &p, dir.path(), &opts, &NoPlots, &|_| {}).unwrap();
    assert_eq!(rep.computed, 1);
    let text = std::fs::read_to_string(dir.path().join("beta-r_b.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "beta,r_b,geaf,feasible,violations");
    let mut rng = Rng(3);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 36);
    for _ in 0..6 {
        let f: Vec<&str> = rows[rng.below(rows.len())].split(',').collect();
        let mut d = p.design;
        d.set(Var::Beta, f[0].parse().unwrap());
        d.set(Var::RB, f[1].parse().unwrap());
        let geaf = if f[2].is_empty() {
            f64::INFINITY
        } else {
            f[2].parse().unwrap()
        };
        let r = assess_reference(&p.with_design(d), EafMethod::Svd);
        assert_eq!(f[3] == "true", r.feasible());
        assert_eq!(f[4], names(&r));
        if let Some(g) = r.geaf_value() {
            assert!((geaf - g).abs() <= 1e-10 * g, "{geaf} vs {g}");
        } else {
            assert!(geaf.is_infinite());
        }
    }
    // the table reads back to the same map
    let back = MapResult::from_csv(&text, "beta-r_b.csv").unwrap();
    let again = compute_map(&FastEngine::new(), &p, Var::Beta, Var::RB, 6, 100, &|_| {}).unwrap();
    assert_eq!(back, again);
}

#[test]
fn the_reference_engine_gives_the_same_map_within_1e10() {
    let p = base();
    let fast = compute_map(&FastEngine::new(), &p, Var::H, Var::Alpha, 4, 5, &|_| {}).unwrap();
    let reference = compute_map(&ReferenceEngine, &p, Var::H, Var::Alpha, 4, 16, &|_| {}).unwrap();
    for (a, b) in fast.cells.iter().zip(&reference.cells) {
        assert_eq!(a.violations, b.violations);
        assert!(a.geaf == b.geaf || (a.geaf - b.geaf).abs() <= 1e-10 * b.geaf);
    }
}

fn full_opts(n: usize, chunk: u64, shard: Shard) -> FullOptions {
    FullOptions {
        top: 25,
        chunk,
        shard,
        ..FullOptions::new(n)
    }
}

#[test]
fn full_sweep_cells_and_marginals_equal_the_reference() {
    let p = base();
    let dir = tempfile::tempdir().unwrap();
    let n = 3;
    let opts = FullOptions {
        top: 729,
        ..full_opts(n, 100, Shard::WHOLE)
    };
    let rep = run_full(&FastEngine::new(), &p, dir.path(), &opts, &|_| {}).unwrap();
    let r = &rep.result;
    assert!(r.complete);
    assert_eq!(r.evaluated, 729);
    assert_eq!(rep.designs, 729);
    assert_eq!(r.best.len() as u64, r.feasible);
    assert!(r.feasible > 0, "some designs of the 3^6 grid are feasible");
    // the best list is sorted, and random entries equal the reference
    assert!(r.best.windows(2).all(|w| w[0].geaf <= w[1].geaf));
    let levels = sweep::full_levels(&p, n);
    let mut rng = Rng(11);
    for _ in 0..5 {
        let t = &r.best[rng.below(r.best.len())];
        let d = sweep::full_design(&p.design, &levels, t.index);
        assert_eq!(sweep::decode_index(t.index, n), t.levels);
        let cell = Cell {
            geaf: t.geaf,
            violations: 0,
            first: Cell::FEASIBLE,
        };
        check_cell(&p, &d, &cell, &format!("full #{}", t.index));
    }
    // marginals: every variable's levels count all designs; means agree with a naive sum
    for m in &r.marginals {
        assert_eq!(m.levels.iter().map(|l| l.evaluated).sum::<u64>(), 729);
        assert_eq!(m.levels.iter().map(|l| l.feasible).sum::<u64>(), r.feasible);
        let v = Var::from_name(&m.var).unwrap().index();
        for l in &m.levels {
            let g: Vec<f64> = r
                .best
                .iter()
                .filter(|t| t.levels[v] == l.level)
                .map(|t| t.geaf)
                .collect();
            assert_eq!(g.len() as u64, l.feasible);
            if g.is_empty() {
                assert_eq!(l.mean_geaf, None);
                assert_eq!(l.min_geaf, None);
            } else {
                let mean = g.iter().sum::<f64>() / g.len() as f64;
                assert!((l.mean_geaf.unwrap() - mean).abs() <= 1e-12 * mean);
                assert_eq!(
                    l.min_geaf.unwrap(),
                    g.iter().copied().fold(f64::INFINITY, f64::min)
                );
            }
        }
    }
    assert!(dir.path().join("full-top.csv").is_file());
    assert!(dir.path().join("full-marginals.csv").is_file());
    assert!(!dir.path().join("full.checkpoint.json").exists());
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Assert two files are byte-identical, naming the first differing line of text files.
fn same_file(a: &Path, b: &Path) {
    let (x, y) = (read(a), read(b));
    if x == y {
        return;
    }
    let (sx, sy) = (String::from_utf8_lossy(&x), String::from_utf8_lossy(&y));
    let line = sx
        .lines()
        .zip(sy.lines())
        .enumerate()
        .find(|(_, (p, q))| p != q)
        .map(|(k, (p, q))| format!("line {}: `{p}` vs `{q}`", k + 1))
        .unwrap_or_else(|| format!("lengths {} vs {}", x.len(), y.len()));
    panic!("{} and {} differ: {line}", a.display(), b.display());
}

#[test]
fn shards_merged_equal_the_unsharded_result() {
    let p = base();
    let e = FastEngine::new();
    let one = tempfile::tempdir().unwrap();
    let shards = tempfile::tempdir().unwrap();
    let merged = tempfile::tempdir().unwrap();
    run_full(&e, &p, one.path(), &full_opts(3, 37, Shard::WHOLE), &|_| {}).unwrap();
    let count = 4;
    let mut evaluated = 0;
    for index in 1..=count {
        let s = Shard { index, count };
        let r = run_full(&e, &p, shards.path(), &full_opts(3, 37, s), &|_| {}).unwrap();
        assert!(r.result.complete);
        evaluated += r.result.evaluated;
    }
    assert_eq!(evaluated, 729);
    let r = sweep::merge_full(&[shards.path().to_path_buf()], merged.path()).unwrap();
    assert_eq!(r.evaluated, 729);
    for f in ["full.json", "full-top.csv", "full-marginals.csv"] {
        same_file(&one.path().join(f), &merged.path().join(f));
    }
    // a missing shard, a shard given twice and a foreign shard are refused
    let two = shards.path().join("full-shard-2-of-4.json");
    let err = sweep::merge_full(std::slice::from_ref(&two), merged.path()).unwrap_err();
    assert!(matches!(err, sweep::SweepError::Input(_)), "{err}");
    assert!(err.to_string().contains("missing shard"), "{err}");
    let err =
        sweep::merge_full(&[shards.path().to_path_buf(), two.clone()], merged.path()).unwrap_err();
    assert!(err.to_string().contains("twice"), "{err}");
    let other = tempfile::tempdir().unwrap();
    run_full(
        &e,
        &p,
        other.path(),
        &full_opts(3, 36, Shard { index: 2, count: 4 }),
        &|_| {},
    )
    .unwrap();
    let parts = [
        shards.path().join("full-shard-1-of-4.json"),
        other.path().join("full-shard-2-of-4.json"),
        shards.path().join("full-shard-3-of-4.json"),
        shards.path().join("full-shard-4-of-4.json"),
    ];
    let err = sweep::merge_full(&parts, merged.path()).unwrap_err();
    assert!(err.to_string().contains("fingerprint"), "{err}");
}

#[test]
fn a_resumed_full_sweep_equals_an_uninterrupted_one() {
    let p = base();
    let e = FastEngine::new();
    let whole = tempfile::tempdir().unwrap();
    let parts = tempfile::tempdir().unwrap();
    run_full(
        &e,
        &p,
        whole.path(),
        &full_opts(3, 40, Shard::WHOLE),
        &|_| {},
    )
    .unwrap();
    // interrupted twice, after 5 and then 4 more chunks (of 19)
    for limit in [5, 4] {
        let opts = FullOptions {
            max_chunks: Some(limit),
            resume: true,
            ..full_opts(3, 40, Shard::WHOLE)
        };
        let r = run_full(&e, &p, parts.path(), &opts, &|_| {}).unwrap();
        assert!(!r.result.complete);
        assert!(parts.path().join("full.checkpoint.json").is_file());
        assert!(!parts.path().join("full.json").exists());
    }
    let ckpt: FullResult =
        serde_json::from_slice(&read(&parts.path().join("full.checkpoint.json"))).unwrap();
    assert_eq!(ckpt.chunks_done, 9);
    assert_eq!(ckpt.evaluated, 9 * 40);
    let opts = FullOptions {
        resume: true,
        ..full_opts(3, 40, Shard::WHOLE)
    };
    let r = run_full(&e, &p, parts.path(), &opts, &|_| {}).unwrap();
    assert_eq!(r.resumed_chunks, 9);
    assert_eq!(r.designs, 729 - 9 * 40);
    for f in ["full.json", "full-top.csv", "full-marginals.csv"] {
        same_file(&whole.path().join(f), &parts.path().join(f));
    }
    assert!(!parts.path().join("full.checkpoint.json").exists());
    // resuming a complete sweep evaluates nothing
    let r = run_full(&e, &p, parts.path(), &opts, &|_| {}).unwrap();
    assert_eq!(r.designs, 0);
    // a checkpoint of other parameters is refused
    let stop = FullOptions {
        max_chunks: Some(1),
        ..full_opts(3, 40, Shard::WHOLE)
    };
    run_full(&e, &p, parts.path(), &stop, &|_| {}).unwrap();
    let other = FullOptions {
        resume: true,
        top: 3,
        ..full_opts(3, 40, Shard::WHOLE)
    };
    let err = run_full(&e, &p, parts.path(), &other, &|_| {}).unwrap_err();
    assert!(matches!(err, sweep::SweepError::Input(_)), "{err}");
}

#[test]
fn a_resumed_map_sweep_equals_an_uninterrupted_one() {
    let p = base();
    let e = FastEngine::new();
    let all = vec![(Var::H, Var::Beta), (Var::H, Var::L), (Var::Beta, Var::L)];
    let opts = |pairs: Vec<(Var, Var)>, resume: bool| MapsOptions {
        grid: 7,
        pairs,
        chunk: 20,
        resume,
    };
    let whole = tempfile::tempdir().unwrap();
    let parts = tempfile::tempdir().unwrap();
    let r = run_maps(
        &e,
        &p,
        whole.path(),
        &opts(all.clone(), false),
        &PngMaps,
        &|_| {},
    )
    .unwrap();
    assert_eq!((r.computed, r.skipped), (3, 0));
    // "interrupted" after the first map
    run_maps(
        &e,
        &p,
        parts.path(),
        &opts(vec![(Var::H, Var::Beta)], false),
        &PngMaps,
        &|_| {},
    )
    .unwrap();
    // a map with another fingerprint (other grid) in the folder is recomputed
    let stale = tempfile::tempdir().unwrap();
    run_maps(
        &e,
        &p,
        stale.path(),
        &MapsOptions {
            grid: 5,
            ..opts(vec![(Var::H, Var::L)], false)
        },
        &PngMaps,
        &|_| {},
    )
    .unwrap();
    for f in ["h-l.csv", "h-l.json", "h-l.png"] {
        std::fs::copy(stale.path().join(f), parts.path().join(f)).unwrap();
    }
    let done = std::sync::atomic::AtomicU64::new(0);
    let r = run_maps(&e, &p, parts.path(), &opts(all, true), &PngMaps, &|k| {
        done.fetch_add(k, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!((r.computed, r.skipped), (2, 1));
    assert_eq!(r.designs, 2 * 49);
    assert_eq!(done.into_inner(), 3 * 49);
    for f in [
        "h-beta.csv",
        "h-l.csv",
        "beta-l.csv",
        "h-beta.json",
        "h-l.json",
        "beta-l.json",
        "summary.json",
        "h-beta.png",
        "h-l.png",
        "overview.png",
    ] {
        same_file(&whole.path().join(f), &parts.path().join(f));
    }
    let s: sweep::MapsSummary =
        serde_json::from_slice(&read(&whole.path().join("summary.json"))).unwrap();
    assert_eq!(s.maps.len(), 3);
    for m in &s.maps {
        assert_eq!(m.cells, 49);
        assert!((0.0..=1.0).contains(&m.share_feasible));
        if let Some(b) = &m.best {
            assert!(b.geaf > 0.0);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Command line

fn cli() -> Command {
    Command::cargo_bin("hsm-gpu").unwrap()
}

const DESIGN: &str = "data/paper_optimum.toml";

#[test]
fn cli_sweep_maps() {
    let dir = tempfile::tempdir().unwrap();
    let out = cli()
        .args([
            "sweep",
            "--grid",
            "8",
            "--vars",
            "h,beta",
            "--design",
            DESIGN,
            "--backend",
            "cpu",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["mode"], "maps");
    assert_eq!(v["maps"], 1);
    assert_eq!(v["designs"], 64);
    assert!(v["eaf_per_second"].as_f64().unwrap() > 0.0);
    for f in [
        "h-beta.csv",
        "h-beta.png",
        "h-beta.json",
        "summary.json",
        "overview.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.path().join("h-beta.csv")).unwrap();
    assert_eq!(csv.lines().count(), 65);
    let s: serde_json::Value =
        serde_json::from_slice(&read(&dir.path().join("summary.json"))).unwrap();
    let m = &s["maps"][0];
    assert_eq!(
        (m["x"].as_str(), m["y"].as_str()),
        (Some("h"), Some("beta"))
    );
    assert!(m["best"]["geaf"].as_f64().unwrap() > 0.0);
    assert!(m["share_feasible"].as_f64().is_some());
    // --resume keeps the complete map
    let out = cli()
        .args([
            "sweep",
            "--grid",
            "8",
            "--vars",
            "h:beta",
            "--design",
            DESIGN,
            "--backend",
            "cpu",
            "--json",
            "--resume",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(
        (v["computed"].as_u64(), v["skipped"].as_u64()),
        (Some(0), Some(1))
    );
}

fn full_run(dir: &Path, extra: &[&str]) {
    cli()
        .args([
            "sweep",
            "--full",
            "3",
            "--top",
            "5",
            "--chunk",
            "50",
            "--design",
            DESIGN,
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(dir)
        .args(extra)
        .assert()
        .success();
}

#[test]
fn cli_full_shards_merge_and_resume() {
    let one = tempfile::tempdir().unwrap();
    let shards = tempfile::tempdir().unwrap();
    let merged = tempfile::tempdir().unwrap();
    let resumed = tempfile::tempdir().unwrap();
    full_run(one.path(), &[]);
    full_run(shards.path(), &["--shard", "1/2"]);
    full_run(shards.path(), &["--shard", "2/2"]);
    let out = cli()
        .args(["merge", "--json", "--out"])
        .arg(merged.path())
        .arg(shards.path().join("full-shard-1-of-2.json"))
        .arg(shards.path().join("full-shard-2-of-2.json"))
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["evaluated"], 729);
    same_file(
        &one.path().join("full.json"),
        &merged.path().join("full.json"),
    );
    // interrupted after 4 chunks, then resumed
    full_run(resumed.path(), &["--max-chunks", "4"]);
    assert!(resumed.path().join("full.checkpoint.json").is_file());
    full_run(resumed.path(), &["--resume"]);
    same_file(
        &one.path().join("full.json"),
        &resumed.path().join("full.json"),
    );
    // merging an incomplete set is bad input
    cli()
        .args(["merge", "--out"])
        .arg(merged.path())
        .arg(shards.path().join("full-shard-2-of-2.json"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("missing shard(s) 1/2"));
}

#[test]
fn cli_bad_inputs_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--grid", "8", "--vars", "h,zeta"],
            "unknown variable `zeta`",
        ),
        (&["--grid", "8", "--vars", "h"], "at least two variables"),
        (&["--grid", "8", "--vars", "h:h"], "same variable"),
        (&["--grid", "1"], "N >= 2"),
        (&["--grid", "fine"], "coarse, dense"),
        (&["--full", "1"], "N >= 2"),
        (&["--full", "3", "--shard", "3/2"], "--shard"),
        (&["--full", "3", "--shard", "0/0"], "--shard"),
        (&["--full", "3", "--shard", "1"], "--shard"),
        (&["--grid", "8", "--full", "3"], "cannot be used"),
        (&["--grid", "8", "--shard", "1/2"], "--full"),
        (&[], "--grid"),
    ];
    for (args, msg) in cases {
        cli()
            .args(["sweep", "--design", DESIGN, "--backend", "cpu", "--out", d])
            .args(*args)
            .assert()
            .code(2)
            .stderr(predicates::str::contains(*msg));
    }
    cli()
        .args([
            "sweep",
            "--grid",
            "4",
            "--design",
            "no/such.toml",
            "--out",
            d,
        ])
        .assert()
        .code(2);
    cli()
        .args(["merge", "--out", d, "no/such/dir"])
        .assert()
        .code(2);
}

#[test]
fn engine_batches_are_large() {
    // the sweep hands the engine whole chunks, not single designs
    struct Counting(FastEngine, std::sync::Mutex<Vec<usize>>);
    impl Engine for Counting {
        fn name(&self) -> &'static str {
            "cpu"
        }
        fn device(&self) -> String {
            self.0.device()
        }
        fn precision(&self) -> hsm_engines::engine::Precision {
            self.0.precision()
        }
        fn eaf_pairs(
            &self,
            d: &[Design],
            p: &[hsm_model::Pose],
        ) -> Result<Vec<hsm_engines::engine::EafValue>, hsm_model::error::EngineError> {
            self.0.eaf_pairs(d, p)
        }
        fn eaf_grid(
            &self,
            d: &[Design],
            p: &[hsm_model::Pose],
        ) -> Result<Vec<hsm_engines::engine::EafValue>, hsm_model::error::EngineError> {
            self.0.eaf_grid(d, p)
        }
        fn assess(
            &self,
            b: &Problem,
            d: &[Design],
        ) -> Result<Vec<hsm_engines::engine::Assessment>, hsm_model::error::EngineError> {
            self.1.lock().unwrap().push(d.len());
            self.0.assess(b, d)
        }
        fn montecarlo(
            &self,
            p: &Problem,
            t: u64,
            s: u64,
            f: &(dyn Fn(u64) + Sync),
        ) -> Result<hsm_model::montecarlo::McReport, hsm_model::error::EngineError> {
            self.0.montecarlo(p, t, s, f)
        }
    }
    let e = Counting(FastEngine::new(), Default::default());
    compute_map(&e, &base(), Var::H, Var::Beta, 20, 150, &|_| {}).unwrap();
    assert_eq!(*e.1.lock().unwrap(), vec![150, 150, 100]);
}
