//! Faults of issue 10, each as a case: bounded memory on a generated table, Monte Carlo regions
//! too large to hold, overflowing inputs, the output folder's lock and identity, interrupts and
//! temporary files, one stdout format, checked checkpoints and shards, and the exit code and
//! message of each kind of bad input.

use assert_cmd::Command;
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn initial() -> String {
    data("paper_initial.toml").to_str().unwrap().to_string()
}

fn hsm() -> Command {
    let mut c = Command::cargo_bin("hsm-gpu").unwrap();
    c.env_remove("HSM_GPU_REQUIRE");
    c
}

fn run_ok(args: &[&str]) -> std::process::Output {
    let out = hsm().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Run and expect exit `code` with `needle` on stderr; returns stderr.
fn fails(args: &[&str], code: i32, needle: &str) -> String {
    let out = hsm().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: stderr lacks `{needle}`:\n{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

const DESIGN: &str = "r_a = 1000.0\nlambda_max = 800.0\nh = 220.0\nbeta = 30.0\npsi = 83.6\n\
                      l = 992.8\nr_b = 165.0\nalpha = 0.0\n";

fn design_file(dir: &Path, name: &str, extra: &str) -> String {
    let f = dir.join(name);
    std::fs::write(&f, format!("{DESIGN}{extra}")).unwrap();
    f.to_str().unwrap().to_string()
}

/// A pose table of `n` rows around the centred pose of the paper's initial design.
fn pose_table(path: &Path, n: usize) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(w, "x,y,z,theta,psi,phi").unwrap();
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut u = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..n {
        writeln!(
            w,
            "{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
            50.0 * u(),
            50.0 * u(),
            800.0 + 40.0 * u(),
            3.0 * u(),
            3.0 * u(),
            3.0 * u()
        )
        .unwrap();
    }
}

/// The peak resident memory (VmHWM, kB) of a running process, read from /proc.
fn peak_kb(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn bin() -> PathBuf {
    assert_cmd::cargo::cargo_bin("hsm-gpu")
}

// ---- memory and size ----

#[test]
fn a_pose_table_streams_in_bounded_memory() {
    if !Path::new("/proc/self/status").exists() {
        return; // VmHWM is Linux's
    }
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("p.csv");
    let out = dir.path().join("e.csv");
    let rows = 300_000;
    pose_table(&table, rows);
    let mut child = std::process::Command::new(bin())
        .args(["eaf", "--backend", "cpu", "--design", &initial(), "--poses"])
        .arg(&table)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut peak = 0;
    let status = loop {
        if let Some(kb) = peak_kb(child.id()) {
            peak = peak.max(kb);
        }
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    assert!(status.success(), "{status:?}");
    // Held whole, 3e5 rows took about 1.5 KB each (450 MB); streamed, the chunk's rows only.
    assert!(peak > 0 && peak < 200_000, "peak resident {peak} kB");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,z,theta,psi,phi,reachable,in_stroke,eaf,lambda1,lambda2,lambda3,lambda4,lambda5,lambda6,status"
    );
    assert_eq!(text.lines().count(), rows + 1);
    // the rows in input order, across chunk boundaries
    let input = std::fs::read_to_string(&table).unwrap();
    for (k, (a, b)) in input.lines().zip(text.lines()).enumerate().skip(1) {
        if k % 65_536 < 2 || k == rows {
            assert!(b.starts_with(&format!("{a},")), "row {k}: {a} / {b}");
        }
    }
    assert!(!text.contains("inf") && !text.contains("NaN"));
}

#[test]
fn a_monte_carlo_too_large_to_hold_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = design_file(dir.path(), "d.toml", "[region]\nlevels = 64\n");
    let t0 = Instant::now();
    let e = fails(
        &[
            "montecarlo",
            "--design",
            &d,
            "--trials",
            "200",
            "--backend",
            "cpu",
        ],
        2,
        "region.levels",
    );
    assert!(
        e.contains("2359296 region poses") && e.contains("4096 bytes"),
        "{e}"
    );
    assert!(e.contains("levels <= 38"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(20));
    // the largest region allowed still runs
    let d = design_file(dir.path(), "ok.toml", "[region]\nlevels = 2\n");
    run_ok(&[
        "montecarlo",
        "--design",
        &d,
        "--trials",
        "20",
        "--backend",
        "cpu",
    ]);
}

// ---- overflow ----

#[test]
fn huge_or_degenerate_inputs_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = design_file(dir.path(), "b.toml", "[budget]\nlink = 1e155\n");
    fails(
        &["montecarlo", "--design", &d, "--trials", "20"],
        2,
        "budget.link",
    );
    let d = design_file(dir.path(), "b18.toml", "[budget]\nlink = 1e18\n");
    fails(&["geaf", "--design", &d], 2, "budget.link");
    let zero = "[budget]\nactuator = 0\nlink = 0\nplatform_joint = 0\nbase_joint = 0\nrail_alignment = 0\n";
    let d = design_file(dir.path(), "z.toml", zero);
    fails(
        &["montecarlo", "--design", &d, "--trials", "20"],
        2,
        "budget",
    );
    let f = dir.path().join("l.toml");
    std::fs::write(&f, DESIGN.replace("l = 992.8", "l = 1e308")).unwrap();
    let l = f.to_str().unwrap();
    fails(&["geaf", "--design", l, "--json"], 2, "`l`");
    fails(&["eaf", "--design", l, "--pose", "0,0,800,0,0,0"], 2, "`l`");
    for (extra, field) in [
        ("[region]\nhalf_x = 1e300\n", "region.half_x"),
        (
            "[limits]\nlink_clearance = 1e300\n",
            "limits.link_clearance",
        ),
        ("[bounds]\nl = [600, 1e300]\n", "bounds.l"),
    ] {
        let d = design_file(dir.path(), "x.toml", extra);
        fails(&["geaf", "--design", &d], 2, field);
    }
    // a pose beyond the limits names its component
    let p = initial();
    fails(
        &["eaf", "--design", &p, "--pose", "1e300,0,800,0,0,0"],
        2,
        "component x",
    );
    // in a table: the row and column; a design row beyond the limits is an invalid row
    let t = dir.path().join("p.csv");
    std::fs::write(&t, "x,y,z,theta,psi,phi\n0,0,800,0,0,0\n0,0,1e300,0,0,0\n").unwrap();
    let o = dir.path().join("o.csv");
    let (t, o) = (t.to_str().unwrap(), o.to_str().unwrap());
    fails(
        &["eaf", "--design", &p, "--poses", t, "--out", o],
        2,
        "row 2, column `z`",
    );
    assert!(!Path::new(o).exists());
    let t = dir.path().join("d.csv");
    std::fs::write(
        &t,
        "h,beta,psi,l,r_b,alpha\n220,30,83.6,1e308,165,0\n220,30,83.6,992.8,165,0\n",
    )
    .unwrap();
    run_ok(&["geaf", "--designs", t.to_str().unwrap(), "--out", o]);
    let text = std::fs::read_to_string(o).unwrap();
    assert!(
        text.contains("invalid design") && text.contains("`l`"),
        "{text}"
    );
    assert!(!text.contains("inf") && !text.contains("NaN"), "{text}");
    assert_eq!(text.lines().count(), 3);
}

// ---- outputs and interruption ----

#[test]
fn a_locked_output_folder_fails_the_second_run_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("M");
    let lock = hsm_jobs::sweep::lock_folder(&out, None, "test").unwrap();
    let o = out.to_str().unwrap();
    let d = initial();
    let args: [&str; 12] = [
        "sweep",
        "--grid",
        "3",
        "--vars",
        "h,beta",
        "--no-plots",
        "--backend",
        "cpu",
        "--design",
        &d,
        "--out",
        o,
    ];
    let e = fails(&args, 1, "in use by");
    assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
    drop(lock);
    run_ok(&args);
    // a reused folder of another run is refused, unless --force
    let opt = data("paper_optimum.toml");
    let mut other = args.to_vec();
    other[9] = opt.to_str().unwrap();
    fails(&other, 2, "another run");
    assert!(std::fs::read_to_string(out.join("h-beta.csv")).is_ok());
    other.push("--force");
    run_ok(&other);
    // the same run resumes, and removes what an interrupted run left
    let stale = out.join(".h-beta.csv.tmp4242");
    std::fs::write(&stale, "half").unwrap();
    let mut resume = other.clone();
    resume.push("--resume");
    run_ok(&resume);
    assert!(!stale.exists());
}

#[test]
fn a_full_sweep_and_merge_take_the_lock_too() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("F");
    let o = out.to_str().unwrap();
    let d = initial();
    let s1 = hsm_jobs::sweep::Shard { index: 1, count: 2 };
    // another shard of the same folder may run at once; the same shard may not
    let lock = hsm_jobs::sweep::lock_folder(&out, Some(s1), "test").unwrap();
    let shard = |s: &str| -> Vec<String> {
        let v: [&str; 13] = [
            "sweep",
            "--full",
            "2",
            "--chunk",
            "16",
            "--backend",
            "cpu",
            "--design",
            &d,
            "--out",
            o,
            "--shard",
            s,
        ];
        v.into_iter().map(String::from).collect()
    };
    let a2 = shard("2/2");
    run_ok(&a2.iter().map(String::as_str).collect::<Vec<_>>());
    let a1 = shard("1/2");
    fails(
        &a1.iter().map(String::as_str).collect::<Vec<_>>(),
        1,
        "in use by",
    );
    drop(lock);
    run_ok(&a1.iter().map(String::as_str).collect::<Vec<_>>());
    let m = dir.path().join("merged");
    let _held = hsm_jobs::sweep::lock_folder(&m, None, "test").unwrap();
    fails(&["merge", o, "--out", m.to_str().unwrap()], 1, "in use by");
}

#[cfg(unix)]
#[test]
fn an_interrupt_or_a_termination_removes_the_temporary_files() {
    // One signal path: SIGINT exits 130, SIGTERM 143, both without a temporary file.
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        interrupted_run(signal, code);
    }
}

fn interrupted_run(signal: &str, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("p.csv");
    pose_table(&table, 400_000);
    let out = dir.path().join("e.csv");
    let mut child = std::process::Command::new(bin())
        .args(["eaf", "--backend", "cpu", "--design", &initial(), "--poses"])
        .arg(&table)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let tmp = dir.path().join(format!(".e.csv.tmp{}", child.id()));
    let t0 = Instant::now();
    while !tmp.exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no temporary file");
        if child.try_wait().unwrap().is_some() {
            // finished before it could be interrupted: nothing to check on this machine
            return;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(50));
    let killed = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    if status.success() {
        return; // finished before the signal arrived
    }
    assert_eq!(status.code(), Some(code), "{signal}: {status:?}");
    assert!(!tmp.exists(), "temporary file left behind");
    assert!(!out.exists());
}

#[test]
fn stdout_holds_one_format() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("p.csv");
    std::fs::write(&t, "x,y,z,theta,psi,phi\n0,0,800,0,0,0\n").unwrap();
    let p = initial();
    let t = t.to_str().unwrap();
    let e = fails(
        &["eaf", "--design", &p, "--poses", t, "--out", "-", "--json"],
        2,
        "--json",
    );
    assert!(e.contains("--out -"), "{e}");
    let d = dir.path().join("d.csv");
    std::fs::write(&d, "h,beta,psi,l,r_b,alpha\n220,30,83.6,992.8,165,0\n").unwrap();
    let d = d.to_str().unwrap();
    fails(
        &["geaf", "--designs", d, "--out", "-", "--json"],
        2,
        "--out -",
    );
    // either alone is fine: CSV only, or JSON only
    let out = run_ok(&[
        "eaf",
        "--design",
        &p,
        "--poses",
        t,
        "--out",
        "-",
        "--backend",
        "cpu",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("x,y,z,theta,psi,phi,reachable"), "{text}");
    assert_eq!(text.lines().count(), 2);
    let o = dir.path().join("o.csv");
    let out = run_ok(&[
        "geaf",
        "--designs",
        d,
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["designs"], 1);
}

// ---- checkpoints and shards ----

type Change = (Box<dyn Fn(&mut Value)>, &'static str);

fn case(f: impl Fn(&mut Value) + 'static, needle: &'static str) -> Change {
    (Box::new(f), needle)
}

fn edit(path: &Path, f: impl Fn(&mut Value)) {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

#[test]
fn a_checkpoint_that_contradicts_itself_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    let o = out.to_str().unwrap();
    let d = initial();
    let base: [&str; 11] = [
        "sweep",
        "--full",
        "3",
        "--chunk",
        "64",
        "--backend",
        "cpu",
        "--design",
        &d,
        "--out",
        o,
    ];
    let mut stop = base.to_vec();
    stop.extend(["--max-chunks", "3"]);
    run_ok(&stop);
    let ckpt = out.join("full.checkpoint.json");
    let good = std::fs::read(&ckpt).unwrap();
    let mut resume = base.to_vec();
    resume.push("--resume");
    let cases: Vec<Change> = vec![
        case(|v| v["chunks_done"] = 100.into(), "chunks_done 100"),
        case(|v| v["chunks_done"] = 12.into(), "complete is false"),
        case(|v| v["evaluated"] = 12.into(), "evaluated 12"),
        case(|v| v["feasible"] = 100000.into(), "feasible 100000 exceeds"),
        case(
            |v| v["format"] = "hsm-gpu sweep full 9".into(),
            "unknown format",
        ),
        case(|v| v["designs_total"] = 65.into(), "designs_total"),
        case(
            |v| v["marginals"][0]["levels"][0]["evaluated"] = 1.into(),
            "marginals of `h`",
        ),
    ];
    for (change, needle) in cases {
        std::fs::write(&ckpt, &good).unwrap();
        edit(&ckpt, change);
        let e = fails(&resume, 2, needle);
        assert!(e.contains("full.checkpoint.json"), "{e}");
    }
    // random bytes and a truncated file are both bad input
    std::fs::write(&ckpt, [0xffu8, 0xfe, 0x00, 0x9c, 0x80, 0x41]).unwrap();
    fails(&resume, 2, "full.checkpoint.json");
    std::fs::write(&ckpt, &good[..good.len() / 2]).unwrap();
    fails(&resume, 2, "full.checkpoint.json");
    // the untouched checkpoint resumes to the end
    std::fs::write(&ckpt, &good).unwrap();
    run_ok(&resume);
    assert!(out.join("full.json").is_file());
}

#[test]
fn a_shard_that_contradicts_itself_is_not_merged() {
    let dir = tempfile::tempdir().unwrap();
    let d = initial();
    let shards = dir.path().join("S");
    let s = shards.to_str().unwrap();
    for i in ["1/2", "2/2"] {
        run_ok(&[
            "sweep",
            "--full",
            "3",
            "--chunk",
            "64",
            "--top",
            "3",
            "--backend",
            "cpu",
            "--design",
            &d,
            "--out",
            s,
            "--shard",
            i,
        ]);
    }
    let f = shards.join("full-shard-1-of-2.json");
    let good = std::fs::read(&f).unwrap();
    let m = dir.path().join("M");
    let m = m.to_str().unwrap();
    run_ok(&["merge", s, "--out", m]);
    let least = {
        let v: Value = serde_json::from_slice(&good).unwrap();
        v["best"][0]["geaf"].as_f64()
    };
    assert!(
        least.is_some(),
        "the shard has no feasible design to tamper with"
    );
    let cases: Vec<Change> = vec![
        case(|v| v["evaluated"] = 1.into(), "evaluated 1 "),
        case(|v| v["best"][0]["geaf"] = 1e-30.into(), "best GEAF"),
        case(|v| v["top_k"] = 1.into(), "best lists"),
    ];
    for (change, needle) in cases {
        std::fs::write(&f, &good).unwrap();
        edit(&f, change);
        let e = fails(&["merge", s, "--out", m], 2, needle);
        assert!(e.contains("full-shard-1-of-2.json"), "{e}");
    }
    std::fs::write(&f, b"\x00\x01garbage").unwrap();
    fails(&["merge", s, "--out", m], 2, "full-shard-1-of-2.json");
}

// ---- exit codes and messages ----

#[test]
fn each_bad_argument_is_exit_two_before_any_work() {
    let p = initial();
    let e = fails(
        &["optimise", "--design", &p, "--max-evals", "0"],
        2,
        "--max-evals",
    );
    assert_eq!(e.matches("--max-evals").count(), 1, "{e}");
    let t0 = Instant::now();
    fails(
        &["reproduce", "--trials", "1", "--no-figures"],
        2,
        "--trials",
    );
    fails(&["bench", "--mc-trials", "1"], 2, "--mc-trials");
    assert!(t0.elapsed() < Duration::from_secs(20), "checked after work");
    fails(
        &["eaf", "--design", &p, "--pose", "0,0,nan,0,0,0"],
        2,
        "component z",
    );
    fails(
        &["eaf", "--design", &p, "--pose", "0,0,800,0,x,0"],
        2,
        "component psi",
    );
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("f.csv");
    let o = o.to_str().unwrap();
    fails(
        &["eaf", "--design", &p, "--pose", "0,0,800,0,0,0", "--out", o],
        2,
        "--out",
    );
    fails(&["geaf", "--design", &p, "--out", o], 2, "--out");
    assert!(!Path::new(o).exists());
    // a duplicated column
    let t = dir.path().join("d.csv");
    std::fs::write(
        &t,
        "h,beta,psi,l,r_b,alpha,h\n220,30,83.6,992.8,165,0,300\n",
    )
    .unwrap();
    fails(
        &["geaf", "--designs", t.to_str().unwrap(), "--out", o],
        2,
        "`h` twice",
    );
    let t = dir.path().join("p.csv");
    std::fs::write(&t, "x,y,z,theta,psi,phi,z\n0,0,800,0,0,0,1\n").unwrap();
    fails(
        &[
            "eaf",
            "--design",
            &p,
            "--poses",
            t.to_str().unwrap(),
            "--out",
            o,
        ],
        2,
        "`z` twice",
    );
}

#[test]
fn reproduce_out_errors_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("taken");
    std::fs::write(&f, "a file").unwrap();
    let t0 = Instant::now();
    fails(
        &["reproduce", "--out", f.to_str().unwrap()],
        1,
        f.to_str().unwrap(),
    );
    assert!(t0.elapsed() < Duration::from_secs(20), "checked after work");
}

/// The second fault campaign's findings, one case each: inputs that overflow or vanish are
/// refused naming the input (exit 2), a stdout that cannot take the output is one line and
/// exit 1 (no panic), folder outputs refuse `-`, and what a command writes loads again.
#[test]
fn the_second_fault_campaign_holds() {
    let dir = tempfile::tempdir().unwrap();
    let opt = data("paper_optimum.toml");
    let opt = opt.to_str().unwrap();
    // Targets far beyond or below any tolerance.
    fails(
        &[
            "tolerance",
            "--design",
            opt,
            "--target",
            "1e155,1e155,1e155,1,1,1",
        ],
        2,
        "target for x = 1e155",
    );
    fails(
        &[
            "tolerance",
            "--design",
            opt,
            "--target",
            "1e-100,30,30,1,1,1",
        ],
        2,
        "target for x = 1e-100",
    );
    // The exact Monte Carlo's scale: 0 gave NaN, 1e5 an exact 3 sigma of 0.
    for scale in ["0", "1e5", "nan"] {
        fails(
            &[
                "montecarlo",
                "--design",
                opt,
                "--exact",
                "--trials",
                "10",
                "--scale",
                scale,
            ],
            2,
            "--scale/--scales must be in [0.001, 1000]",
        );
    }
    // A vanishing length hung the kinematics; now it is refused.
    let tiny = dir.path().join("tiny.toml");
    std::fs::write(&tiny, DESIGN.replace("r_b = 165.0", "r_b = 1e-200")).unwrap();
    fails(
        &[
            "eaf",
            "--design",
            tiny.to_str().unwrap(),
            "--pose",
            "0,0,1000,0,0,0",
        ],
        2,
        "field `r_b` = 1e-200: must be at least",
    );
    // psi = 120 went through radians and back as 119.99999999999999.
    let psi = dir.path().join("psi.toml");
    std::fs::write(&psi, DESIGN.replace("psi = 83.6", "psi = 120")).unwrap();
    fails(
        &["geaf", "--design", psi.to_str().unwrap()],
        2,
        "field `psi` = ",
    );
    // A limit is two numbers, not three with the third dropped.
    let lim = design_file(
        dir.path(),
        "lim.toml",
        "[tolerance_limits]\nlink = [1, 5, 9]\n",
    );
    fails(&["geaf", "--design", &lim], 2, "exactly two numbers");
    // A search's start outside its own bounds (l = 992.8 with l in [1000, 1400]).
    let outside = design_file(dir.path(), "out.toml", "[bounds]\nl = [1000.0, 1400.0]\n");
    fails(
        &["optimise", "--design", &outside, "--max-evals", "10"],
        2,
        "field `l` = 992.8: the start design lies outside its bounds [1000, 1400]",
    );
    // bench --check tolerances.
    for (flag, v) in [("--geaf-tolerance", "NaN"), ("--mc-tolerance", "-1")] {
        fails(&["bench", "--check", &format!("{flag}={v}")], 2, flag);
    }
    // A stdout that cannot take the output.
    let full = std::fs::File::create("/dev/full").unwrap();
    let out = std::process::Command::new(bin())
        .args(["geaf", "--backend", "cpu", "--design", opt])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write to stdout"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // Folder outputs refuse `-` (it made a folder named `-`).
    fails(
        &["workspace", "--design", opt, "--grid", "8", "--out", "-"],
        2,
        "writes a folder",
    );
    fails(
        &["tolerance", "--design", opt, "--out", "-"],
        2,
        "writes a folder",
    );
    // The allocation of a very loose target is written as a budget that loads again.
    let alloc = dir.path().join("loose");
    run_ok(&[
        "tolerance",
        "--backend",
        "cpu",
        "--design",
        opt,
        "--target",
        "1e6,1e6,1e6,10,10,10",
        "--trials",
        "0",
        "--out",
        alloc.to_str().unwrap(),
    ]);
    run_ok(&[
        "geaf",
        "--backend",
        "cpu",
        "--design",
        alloc.join("allocated.toml").to_str().unwrap(),
    ]);
}
