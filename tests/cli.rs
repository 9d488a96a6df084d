//! The command line (README.md, docs/formats.md): every command, its --json keys, and each kind of bad input.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn hsm() -> Command {
    let mut c = Command::cargo_bin("hsm-gpu").unwrap();
    c.env_remove("HSM_GPU_REQUIRE");
    c
}

fn json(args: &[&str]) -> Value {
    let out = hsm().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn fails(args: &[&str], code: i32, needle: &str) {
    let out = hsm().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: stderr lacks `{needle}`:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn eaf_one_pose() {
    let d = data("paper_initial.toml");
    for backend in ["reference", "cpu"] {
        let v = json(&[
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--pose",
            "0,0,800,0,0,0",
            "--json",
            "--backend",
            backend,
        ]);
        assert_eq!(v["reachable"], true);
        assert_eq!(v["in_stroke"], true);
        assert!(rel(v["eaf"].as_f64().unwrap(), 6.775380219675923e-06) < 1e-9);
        let l = v["lambda"].as_array().unwrap();
        assert_eq!(l.len(), 6);
        assert!(rel(l[0].as_f64().unwrap(), 195.3821244711229) < 1e-9);
        assert_eq!(v["engine"]["name"], backend);
    }
    // Unreachable: the JSON still says so (no NaN), and the exit code is 2 with the reason.
    let out = hsm()
        .args([
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--pose=0,0,5000,0,0,0",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unreachable"));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reachable"], false);
    assert!(v["eaf"].is_null() && v["lambda"].is_null());
    let out = hsm()
        .args([
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--pose=-30,20,820,2,-3,4",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("EAF"));
}

#[test]
fn eaf_pose_table() {
    let dir = tempfile::tempdir().unwrap();
    let poses = dir.path().join("p.csv");
    std::fs::write(
        &poses,
        "x,y,z,theta,psi,phi\n0,0,800,0,0,0\n0,0,5000,0,0,0\n30,-20,820,2,-3,4\n",
    )
    .unwrap();
    let out = dir.path().join("o.csv");
    let d = data("paper_initial.toml");
    hsm()
        .args([
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    let mut r = csv::Reader::from_path(&out).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        &h[..10],
        [
            "x",
            "y",
            "z",
            "theta",
            "psi",
            "phi",
            "reachable",
            "in_stroke",
            "eaf",
            "lambda1"
        ]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    assert!(rel(rows[0][8].parse().unwrap(), 6.775380219675923e-06) < 1e-9);
    assert_eq!(&rows[1][6], "false");
    assert_eq!(&rows[1][8], "");
    assert!(rel(rows[2][8].parse().unwrap(), 6.831163225650342e-06) < 1e-9);
    // A malformed row is named by row and column, exit 2.
    std::fs::write(
        &poses,
        "x,y,z,theta,psi,phi\n0,0,800,0,0,0\n0,0,abc,0,0,0\n",
    )
    .unwrap();
    fails(
        &[
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        2,
        "row 2, column `z`",
    );
    std::fs::write(&poses, "x,y,z,theta,psi\n0,0,800,0,0\n").unwrap();
    fails(
        &[
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        2,
        "missing column `phi`",
    );
    std::fs::write(&poses, "x,y,z,theta,psi,phi\n0,0,800,0,0\n").unwrap();
    fails(
        &[
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        2,
        "row 1",
    );
}

#[test]
fn geaf_one_design() {
    let v = json(&[
        "geaf",
        "--design",
        data("paper_initial.toml").to_str().unwrap(),
        "--json",
    ]);
    assert!(rel(v["geaf"].as_f64().unwrap(), 7.089852400726349e-06) < 1e-9);
    assert_eq!(v["feasible"], true);
    assert_eq!(v["violations"].as_array().unwrap().len(), 0);
    assert_eq!(v["poses"], 243);
    let v = json(&[
        "geaf",
        "--design",
        data("paper_optimum.toml").to_str().unwrap(),
        "--json",
        "--backend",
        "reference",
    ]);
    assert!(rel(v["geaf"].as_f64().unwrap(), 3.9190246323828585e-08) < 1e-9);
}

#[test]
fn geaf_design_table() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("d.csv");
    // The paper's two designs (from hsm_model::paper), then the initial one with r_b out of
    // bounds and with an invalid link length.
    let row = |d: &hsm_model::design::DesignValues| {
        format!(
            "{},{},{},{},{},{}\n",
            d.h, d.beta, d.psi, d.l, d.r_b, d.alpha
        )
    };
    let (a, b) = (hsm_model::paper::INITIAL, hsm_model::paper::OPTIMUM);
    let text = format!(
        "h,beta,psi,l,r_b,alpha\n{}{}{}{}",
        row(&a),
        row(&b),
        row(&hsm_model::design::DesignValues { r_b: 900.0, ..a }),
        row(&hsm_model::design::DesignValues { l: -5.0, ..a }),
    );
    std::fs::write(&t, text).unwrap();
    let out = dir.path().join("o.csv");
    hsm()
        .args([
            "geaf",
            "--designs",
            t.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    let rows: Vec<csv::StringRecord> = csv::Reader::from_path(&out)
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(&rows[0][6], "true");
    assert!(rel(rows[0][7].parse().unwrap(), 7.089852400726349e-06) < 1e-9);
    assert!(rel(rows[1][7].parse().unwrap(), 3.9190246323828585e-08) < 1e-9);
    assert_eq!(&rows[2][6], "false");
    assert!(rows[2][8].contains("bound: r_b"), "{:?}", &rows[2]);
    assert_eq!(&rows[3][6], "false");
    assert!(
        rows[3][8].contains("invalid design") && rows[3][8].contains("`l`"),
        "{:?}",
        &rows[3]
    );
    std::fs::write(
        &t,
        "h,beta,psi,l,r_b,alpha,colour\n220,30,83.6,992.8,165,0,1\n",
    )
    .unwrap();
    fails(
        &[
            "geaf",
            "--designs",
            t.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        2,
        "unknown column `colour`",
    );
    std::fs::write(&t, "h,beta,psi,l,r_b,alpha\n220,30,83.6,992.8,x,0\n").unwrap();
    fails(
        &[
            "geaf",
            "--designs",
            t.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        2,
        "row 1, column `r_b`",
    );
}

#[test]
fn montecarlo_json() {
    let v = json(&[
        "montecarlo",
        "--design",
        data("paper_initial.toml").to_str().unwrap(),
        "--trials",
        "4000",
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(v["trials"], 4000);
    assert_eq!(v["seed"], 3);
    let mc = v["three_sigma_mc"].as_array().unwrap();
    let an = v["three_sigma_analytic"].as_array().unwrap();
    assert_eq!((mc.len(), an.len()), (6, 6));
    assert!(rel(an[0].as_f64().unwrap(), 39.63919479886561) < 1e-9);
    for j in 0..6 {
        assert!(rel(mc[j].as_f64().unwrap(), an[j].as_f64().unwrap()) < 0.08);
    }
    fails(
        &[
            "montecarlo",
            "--design",
            data("paper_initial.toml").to_str().unwrap(),
            "--trials",
            "1",
        ],
        2,
        "--trials",
    );
}

#[test]
fn reproduce_json_within_ten_percent_of_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let figs = dir.path().to_str().unwrap();
    let v = json(&["reproduce", "--json", "--trials", "2000", "--out-dir", figs]);
    // The figures exist and decode.
    for f in ["designs.png", "convergence.png"] {
        let file = std::fs::File::open(dir.path().join(f)).unwrap();
        let info = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        assert!(info.info().width > 100, "{f}");
    }
    // The engine's optimum under every constraint of docs/model.md (the collision rules included):
    // h = 400, beta = 70, r_b = 700 and a 100 mm rail gap active (issue 9).
    assert!(
        rel(
            v["table1"]["engine_optimum"]["geaf"].as_f64().unwrap(),
            1.9339e-8
        ) < 1e-3
    );
    // Table 3 beside the paper's numbers, with the ratios.
    for (name, paper) in [
        ("initial", hsm_model::paper::TABLE3_INITIAL),
        ("optimum", hsm_model::paper::TABLE3_OPTIMUM),
    ] {
        let t = &v["table3"][name];
        for j in 0..6 {
            assert_eq!(t["paper"][j].as_f64().unwrap(), paper[j], "{name} {j}");
            let r = t["ratio"][j].as_f64().unwrap();
            assert!(
                (r - t["mc"][j].as_f64().unwrap() / paper[j]).abs() < 1e-12
                    && (0.5..2.5).contains(&r),
                "{name} component {j}: ratio {r}"
            );
        }
    }
    assert!(v["table1"]["engine_optimum"]["geaf"].as_f64().unwrap() <= 3.92e-8);
    for (name, paper) in [("initial", 0.7287e-5), ("optimum", 0.3659e-7)] {
        let t = &v["table1"][name];
        assert_eq!(t["geaf_paper"].as_f64().unwrap(), paper);
        let g = t["geaf"].as_f64().unwrap();
        assert!(rel(g, paper) < 0.10, "{name}: {g} vs paper {paper}");
        assert_eq!(v["table3"][name]["mc"].as_array().unwrap().len(), 6);
        assert!(v["table3"][name].get("paper").is_some());
    }
    let text = hsm()
        .args(["reproduce", "--trials", "500", "--no-figures"])
        .output()
        .unwrap();
    let s = String::from_utf8_lossy(&text.stdout);
    assert!(s.contains("Table 1") && s.contains("Table 3"), "{s}");
}

#[test]
fn bench_json() {
    let v = json(&[
        "bench",
        "--json",
        "--designs",
        "40",
        "--reference-designs",
        "4",
        "--mc-trials",
        "300",
        "--repeats",
        "1",
        "--backend",
        "cpu",
    ]);
    let e = v["engines"].as_array().unwrap();
    assert!(e.len() >= 2);
    for x in e {
        assert!(x["eaf_per_second"].as_f64().unwrap() > 0.0);
        assert!(x["device"].is_string() && x["name"].is_string());
    }
    assert_eq!(e[0]["name"], "reference");
    assert_eq!(e[1]["name"], "cpu");
}

/// `--mc-trials 0` skips the Monte Carlo (as its help says); 1 is refused.
#[test]
fn bench_without_monte_carlo() {
    let v = json(&[
        "bench",
        "--json",
        "--designs",
        "16",
        "--reference-designs",
        "2",
        "--mc-trials",
        "0",
        "--repeats",
        "1",
        "--backend",
        "cpu",
    ]);
    for x in v["engines"].as_array().unwrap() {
        assert!(x["eaf_per_second"].as_f64().unwrap() > 0.0);
        assert!(x["mc_trial_poses_per_second"].is_null(), "{x}");
    }
    fails(
        &["bench", "--mc-trials", "1", "--backend", "cpu"],
        2,
        "--mc-trials",
    );
}

#[test]
fn bad_input_exits_with_code_two() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("d.toml");
    std::fs::write(&f, "r_a = 1000.0\nlambda_max = 800.0\nh = 220.0\nbeta = 30.0\npsi = 83.6\nl = 992.8\nr_b = 165.0\nalpha = 0.0\nfoo = 1\n").unwrap();
    let p = f.to_str().unwrap();
    fails(&["geaf", "--design", p], 2, "unknown field `foo`");
    std::fs::write(&f, "r_a = 1000.0\nlambda_max = 800.0\nh = 220.0\nbeta = 30.0\npsi = 83.6\nl = -992.8\nr_b = 165.0\nalpha = 0.0\n").unwrap();
    fails(&["geaf", "--design", p], 2, "`l`");
    std::fs::write(&f, "r_a = 100.0\nlambda_max = 800.0\nh = 220.0\nbeta = 30.0\npsi = 83.6\nl = 992.8\nr_b = 165.0\nalpha = 0.0\n").unwrap();
    fails(&["montecarlo", "--design", p], 2, "`r_a`");
    std::fs::write(&f, "r_a = 1000.0\nlambda_max = 800.0\nh = 220.0\nbeta = 130.0\npsi = 83.6\nl = 992.8\nr_b = 165.0\nalpha = 0.0\n").unwrap();
    fails(
        &["eaf", "--design", p, "--pose", "0,0,800,0,0,0"],
        2,
        "`beta`",
    );
    std::fs::write(&f, "r_a = 1000.0\nh = 220.0\n").unwrap();
    fails(&["geaf", "--design", p], 2, "missing field");
    fails(
        &["geaf", "--design", "/nonexistent.toml"],
        2,
        "/nonexistent.toml",
    );
    let d = data("paper_initial.toml");
    fails(
        &["eaf", "--design", d.to_str().unwrap(), "--pose", "1,2,3"],
        2,
        "six",
    );
    fails(
        &[
            "eaf",
            "--design",
            d.to_str().unwrap(),
            "--pose",
            "1,2,3,a,5,6",
        ],
        2,
        "--pose",
    );
    fails(
        &[
            "geaf",
            "--design",
            d.to_str().unwrap(),
            "--backend",
            "quantum",
        ],
        2,
        "quantum",
    );
    fails(&["frobnicate"], 2, "frobnicate");
}

#[test]
fn a_design_with_no_workspace_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("d.toml");
    // Links far too short to reach the platform from the rails.
    std::fs::write(&f, "r_a = 1000.0\nlambda_max = 800.0\nh = 220.0\nbeta = 30.0\npsi = 83.6\nl = 100.0\nr_b = 165.0\nalpha = 0.0\n").unwrap();
    let v = json(&["geaf", "--design", f.to_str().unwrap(), "--json"]);
    assert_eq!(v["feasible"], false);
    assert!(v["geaf"].is_null());
    let viol: Vec<String> = v["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    assert!(viol.iter().any(|s| s.starts_with("workspace")), "{viol:?}");
    // Monte Carlo needs the region: a clear error, exit 2.
    fails(
        &["montecarlo", "--design", f.to_str().unwrap()],
        2,
        "region",
    );
}

#[test]
fn optimise_json_and_out_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("best.toml");
    let log = dir.path().join("log.csv");
    let v = json(&[
        "optimise",
        "--seed",
        "4",
        "--json",
        "--out",
        out.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
    ]);
    for k in ["best", "geaf", "feasible", "evaluations", "seconds"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["feasible"], true);
    assert!(v["geaf"].as_f64().unwrap() <= 3.92e-8);
    for k in ["h", "beta", "psi", "l", "r_b", "alpha", "r_a", "lambda_max"] {
        assert!(v["best"][k].is_number(), "best.{k}");
    }
    // The written design is usable by every command and gives the same GEAF.
    let g = json(&[
        "geaf",
        "--design",
        out.to_str().unwrap(),
        "--json",
        "--backend",
        "reference",
    ]);
    assert_eq!(g["feasible"], true);
    assert!(rel(g["geaf"].as_f64().unwrap(), v["geaf"].as_f64().unwrap()) < 1e-9);
    let rows = csv::Reader::from_path(&log).unwrap().records().count();
    assert!(rows > 10);
}

#[test]
fn optimise_for_tolerance_cost_is_never_costlier_than_the_geaf_optimum() {
    let target = "20,20,20,0.002,0.002,0.002";
    let v = json(&[
        "optimise",
        "--objective",
        "tolerance-cost",
        "--target",
        target,
        "--max-evals",
        "600",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert_eq!(v["feasible"], true);
    assert_eq!(v["objective"], "tolerance-cost");
    let cost = v["tolerance_cost"].as_f64().unwrap();
    let geaf_cost = v["geaf_optimum"]["tolerance_cost"].as_f64().unwrap();
    assert!(cost > 0.0 && cost <= geaf_cost, "{cost} vs {geaf_cost}");
    assert!(v["geaf_optimum"]["cost_reduction"].as_f64().unwrap() >= 0.0);
    // The reported cost is the allocation of the reported design.
    let mut best = hsm_model::design::Problem::new(hsm_model::design::Design::paper_initial());
    let d: hsm_model::design::DesignValues = serde_json::from_value(v["best"].clone()).unwrap();
    best.design = d.to_design();
    let t = hsm_model::tolerance::Target::new([20.0, 20.0, 20.0, 0.002, 0.002, 0.002]).unwrap();
    let again =
        hsm_model::tolerance::allocation_cost(&best, &t, hsm_model::tolerance::Mode::Rss).unwrap();
    assert!(rel(again, cost) < 1e-6, "{again} vs {cost}");
    // Bad combinations are bad input, named.
    fails(
        &["optimise", "--objective", "tolerance-cost"],
        2,
        "--target",
    );
    fails(&["optimise", "--target", target], 2, "--target");
    fails(&["optimise", "--max-evals", "0"], 2, "--max-evals");
}

/// `montecarlo --exact` (docs/model.md, Exact Monte Carlo): the exact-kinematics 3 sigma beside
/// the linear one from the
/// same draws, within the linear model's 1e-4 at Table 2's budget, every Newton run converged;
/// `--scales` prints one row per scale, the linearisation ratio growing with the scale.
#[test]
fn montecarlo_exact_and_scales() {
    let d = data("paper_initial.toml");
    let d = d.to_str().unwrap();
    let v = json(&[
        "montecarlo",
        "--design",
        d,
        "--trials",
        "300",
        "--seed",
        "3",
        "--exact",
        "--json",
        "--backend",
        "cpu",
    ]);
    for k in 0..6 {
        let exact = v["three_sigma_exact"][k].as_f64().unwrap();
        let linear = v["three_sigma_mc"][k].as_f64().unwrap();
        assert!(
            rel(exact, linear) < 1e-3,
            "component {k}: {exact} vs {linear}"
        );
        let gap = v["linearisation_error"][k].as_f64().unwrap();
        assert!(gap > 0.0 && gap < 1e-3 * exact, "component {k}: gap {gap}");
    }
    assert_eq!(v["convergence"]["failed"], 0);
    assert_eq!(v["convergence"]["trial_poses"], 300 * 243);

    let out = hsm()
        .args([
            "montecarlo",
            "--design",
            d,
            "--trials",
            "200",
            "--seed",
            "3",
            "--scales",
            "1,100",
            "--backend",
            "cpu",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let ratio = |scale: &str| -> f64 {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(scale))
            .unwrap_or_else(|| panic!("no row for scale {scale}:\n{text}"));
        row.split_whitespace().nth(2).unwrap().parse().unwrap()
    };
    let growth = ratio("100") / ratio("1");
    assert!(
        (growth / 100.0 - 1.0).abs() < 0.1,
        "ratio grew {growth}x for 100x the errors"
    );
}

/// `bench --backend gpu` without any adapter fails (exit 1) instead of timing the reference alone.
#[test]
fn bench_gpu_without_adapter_fails() {
    let out = hsm()
        .env("WGPU_BACKEND", "dx12")
        .args(["bench", "--backend", "gpu", "--designs", "20"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no GPU engine ran"), "{err}");
}

#[test]
fn init_writes_a_file_every_command_loads() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("my_design.toml");
    let f = file.to_str().unwrap();
    hsm().args(["init", f]).assert().success();
    let text = std::fs::read_to_string(&file).unwrap();
    for table in [
        "[region]",
        "[budget]",
        "[bounds]",
        "[limits]",
        "actuator_width",
        "link_clearance",
        "[cost]",
        "[tolerance_limits]",
        "# [task]",
    ] {
        assert!(text.contains(table), "init's file lacks {table}");
    }
    // Never overwritten: exit 2 naming the file, the file unchanged.
    fails(&["init", f], 2, "my_design.toml exists");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    let cpu = ["--backend", "cpu"];
    let g = json(&[&["geaf", "--design", f, "--json"][..], &cpu].concat());
    assert_eq!(g["feasible"], true);
    let o = json(
        &[
            &["optimise", "--design", f, "--max-evals", "200", "--json"][..],
            &cpu,
        ]
        .concat(),
    );
    assert_eq!(o["feasible"], true);
    json(
        &[
            &["workspace", "--design", f, "--grid", "16", "--json"][..],
            &cpu,
        ]
        .concat(),
    );
    json(
        &[
            &[
                "tolerance",
                "--design",
                f,
                "--target",
                "40,40,40,0.02,0.02,0.02",
                "--trials",
                "0",
                "--json",
            ][..],
            &cpu,
        ]
        .concat(),
    );
    json(
        &[
            &["montecarlo", "--design", f, "--trials", "100", "--json"][..],
            &cpu,
        ]
        .concat(),
    );
}
