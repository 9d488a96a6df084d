//! Calibration (docs/model.md, "Calibration: identifying the errors of a built machine"): the
//! identification's structure, its predicted accuracy against independent computations and
//! repeated noisy identifications, the D bound against brute force, reproducible plans, the
//! simulated calibration through the exact kinematics, and `hsm-gpu calibrate` on the paper's
//! optimum with the candidate table of data/.

// The checks compare component k of several arrays at once.
#![allow(clippy::needless_range_loop)]

use assert_cmd::Command;
use hsm_model::calibration::continuous::d_bound;
use hsm_model::calibration::identifiability::{Identifiability, RANK_TOLERANCE};
use hsm_model::calibration::jacobian::{scaled_block, stack_blocks, Noise, Scaling};
use hsm_model::calibration::planning::{Criterion, Planner};
use hsm_model::calibration::pool::{self, PoolSpec};
use hsm_model::calibration::prediction::Predictor;
use hsm_model::calibration::simulate::simulate;
use hsm_model::calibration::study::{self, Source, StudySpec};
use hsm_model::design::Problem;
use hsm_model::error_model::columns::{ACTUATOR, BASE_JOINT};
use hsm_model::geometry::Geometry;
use hsm_model::math::{Mat6x48, CHAINS, ERROR_SOURCES};
use hsm_model::montecarlo::{draw_errors, region_error_matrices, ANGLE_TO_DEG};
use hsm_model::philox::TrialStream;
use hsm_model::region::Region;
use hsm_model::table::read_poses;
use nalgebra::{DMatrix, DVector};
use std::path::Path;

fn optimum() -> Problem {
    Problem::load(Path::new("data/paper_optimum.toml")).unwrap()
}

fn blocks_of(p: &Problem, errors: &[Mat6x48], noise: &Noise) -> Vec<Mat6x48> {
    let s = Scaling::new(&p.budget);
    errors.iter().map(|e| scaled_block(e, noise, &s)).collect()
}

fn phi_of(blocks: &[Mat6x48], chosen: &[usize]) -> DMatrix<f64> {
    stack_blocks(
        chosen
            .iter()
            .map(|&k| &blocks[k])
            .collect::<Vec<_>>()
            .into_iter(),
    )
}

/// An independent prediction: the unscaled, noise-weighted Jacobian J_w (rows over sigma, no
/// column scaling), the pseudo-inverse of J_w^T J_w by its eigen-decomposition, and at each
/// region pose E_p (J_w^T J_w)^+ E_p^T. The region's rows lie in J_w's row space (the
/// structural null space is E_p's too), so this is the same covariance as the scaled
/// formula's whatever the generalised inverse; returns the max over region poses of 3 sigma.
fn independent_after(p: &Problem, errors: &[Mat6x48], noise: &Noise) -> [f64; 6] {
    let sig = noise.sigmas();
    let n = errors.len();
    let jw = DMatrix::from_fn(6 * n, ERROR_SOURCES, |r, c| {
        errors[r / 6][(r % 6, c)] / sig[r % 6]
    });
    let g = jw.transpose() * &jw;
    let eig = g.symmetric_eigen();
    let lmax = eig.eigenvalues.max();
    let mut pinv = DMatrix::zeros(ERROR_SOURCES, ERROR_SOURCES);
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        // s^2 over s_max^2 above the rank tolerance squared (the scaling differs, so a looser cut
        // than the identification's own: the structural zeros are at ~1e-20 relative).
        if l > 1e-12 * lmax {
            let v = eig.eigenvectors.column(k);
            pinv += v * v.transpose() / l;
        }
    }
    let mut out = [0.0f64; 6];
    for e in region_error_matrices(p).unwrap() {
        let ed = DMatrix::from_fn(6, ERROR_SOURCES, |j, k| e[(j, k)]);
        let c = &ed * &pinv * ed.transpose();
        for j in 0..6 {
            let s = 3.0 * c[(j, j)].sqrt();
            out[j] = out[j].max(if j < 3 { s } else { s * ANGLE_TO_DEG });
        }
    }
    out
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// The 243 region poses as measurements: 42 of 48 identifiable, the six missing combinations
/// the analytic rail-actuator pairs (Phi u = 0, and the null projector is theirs), and the
/// independent figures of docs/model.md (27.3, 27.3, 16.4 um before; 8.3, 8.2, 6.0 after).
#[test]
fn region_poses_identify_42_errors_with_the_independent_figures() {
    let p = optimum();
    let noise = Noise::default();
    let errors = region_error_matrices(&p).unwrap();
    let blocks = blocks_of(&p, &errors, &noise);
    let all: Vec<usize> = (0..blocks.len()).collect();
    let phi = phi_of(&blocks, &all);
    let id = Identifiability::of_phi(&phi, blocks.len());
    assert_eq!(id.rank, 42);
    let g = Geometry::from_design(&p.design);
    let s = Scaling::new(&p.budget);
    let names = id.unidentifiable(&g, &s);
    let want: Vec<String> = (1..=6)
        .map(|i| format!("rail {i}'s start along its rail = actuator {i}'s offset"))
        .collect();
    assert_eq!(names, want);
    // The analytic pairs: dLambda_i = 1 um with dA_i = -a_i um, in scaled units.
    let mut pairs = DMatrix::zeros(ERROR_SOURCES, CHAINS);
    for i in 0..CHAINS {
        pairs[(ACTUATOR + i, i)] = 1.0 / s.t[ACTUATOR + i];
        for c in 0..3 {
            pairs[(BASE_JOINT + 3 * i + c, i)] = -g.a[i][c] / s.t[BASE_JOINT + 3 * i];
        }
        let u = pairs.column(i).normalize();
        assert!(
            (&phi * &u).norm() <= 1e-12 * id.singular_values[0],
            "chain {i}"
        );
    }
    let q = pairs.clone().qr().q();
    let analytic = &q * q.transpose();
    assert!((id.null_projector() - analytic).norm() < 1e-8);
    assert!(id.singular_values[42] <= RANK_TOLERANCE * id.singular_values[0] * 1e-4);

    let pred = Predictor::new(&p).unwrap();
    let before = pred.three_sigma_before();
    let after = pred.three_sigma_after(&id);
    for (j, want) in [27.3, 27.3, 16.4].into_iter().enumerate() {
        assert!(
            (before[j] - want).abs() <= 0.05,
            "before {j}: {}",
            before[j]
        );
    }
    for (j, want) in [8.3, 8.2, 6.0].into_iter().enumerate() {
        assert!((after[j] - want).abs() <= 0.05, "after {j}: {}", after[j]);
    }
    let ind = independent_after(&p, &errors, &noise);
    for j in 0..6 {
        assert!(
            close(after[j], ind[j], 1e-6),
            "{j}: {} vs {}",
            after[j],
            ind[j]
        );
    }
    println!("243 region poses: before {before:?}, after {after:?}");
}

/// Ten random poses do worse than no calibration (docs/model.md, Calibration): the median over 100 random sets
/// of 10 candidates is above the uncalibrated 3 sigma in x, y and z; thirty do better.
#[test]
fn ten_random_poses_are_worse_than_none() {
    let p = optimum();
    let noise = Noise::default();
    let (_, poses) = read_poses(Path::new("data/calibration_candidates.csv")).unwrap();
    let c = pool::from_poses(&p, &poses).unwrap();
    let blocks = blocks_of(&p, &c.errors, &noise);
    let pred = Predictor::new(&p).unwrap();
    let before = pred.three_sigma_before();
    let ten = study::random_median(&blocks, 10, 100, 1, &pred);
    let thirty = study::random_median(&blocks, 30, 100, 1, &pred);
    for j in 0..3 {
        assert!(ten[j] > before[j], "{j}: {} vs {}", ten[j], before[j]);
        assert!(thirty[j] < before[j], "{j}: {} vs {}", thirty[j], before[j]);
    }
    println!("random median: 10 poses {ten:?}, 30 poses {thirty:?}");
}

/// The prediction against repeated identification: errors from the prior, noisy measurements
/// y = Phi eps + noise, eps_hat = Phi^+ y; the residual's covariance mapped to region poses
/// matches E_p S (P_null S0 P_null + (Phi^T Phi)^+) S E_p^T (20,000 identifications: each
/// variance within 5 %, its standard error is 1 %). 12 poses: a plan this small leaves
/// non-structural directions weakly identified, so both terms matter.
#[test]
fn prediction_matches_repeated_noisy_identification() {
    let p = optimum();
    let noise = Noise::default();
    let c = pool::draw(
        &p,
        &PoolSpec {
            count: 12,
            tilt_deg: 10.0,
            reach_mm: 250.0,
            seed: 7,
        },
    )
    .unwrap();
    let blocks = blocks_of(&p, &c.errors, &noise);
    let all: Vec<usize> = (0..12).collect();
    let phi = phi_of(&blocks, &all);
    let id = Identifiability::of_phi(&phi, 12);
    let pinv = id.pseudo_inverse(&phi);
    let pred = Predictor::new(&p).unwrap();
    let cov = pred.residual_covariance(&id);
    let s = Scaling::new(&p.budget);
    let poses = [0usize, 40, 100, 150, 242];
    let trials = 20_000;
    let mut sum_sq = vec![[0.0f64; 6]; poses.len()];
    for t in 0..trials {
        let eps = draw_errors(&p.budget, 11, t);
        let es = DVector::from_fn(ERROR_SOURCES, |k, _| eps[k] / s.t[k]);
        let mut y = &phi * &es;
        let mut st = TrialStream::new(99, t);
        for v in y.iter_mut() {
            let (u, w) = (st.next_unit(), st.next_unit());
            *v += (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * w).cos();
        }
        let r = &es - &pinv * y;
        for (k, &q) in poses.iter().enumerate() {
            let e = &pred.region[q];
            for j in 0..6 {
                let v: f64 = (0..ERROR_SOURCES).map(|c| e[(j, c)] * r[c]).sum();
                sum_sq[k][j] += v * v;
            }
        }
    }
    for (k, &q) in poses.iter().enumerate() {
        let e = DMatrix::from_fn(6, ERROR_SOURCES, |j, c| pred.region[q][(j, c)]);
        let want = &e * &cov * e.transpose();
        for j in 0..6 {
            let got = sum_sq[k][j] / trials as f64;
            assert!(
                close(got, want[(j, j)], 0.05),
                "pose {q} component {j}: {got} vs {}",
                want[(j, j)]
            );
        }
    }
}

/// The indices against a direct SVD of Phi (no padding, no ordering by the code under test)
/// and the singular values against the eigenvalues of Phi^T Phi.
#[test]
fn indices_match_a_direct_svd() {
    let p = optimum();
    let noise = Noise::default();
    let c = pool::draw(
        &p,
        &PoolSpec {
            count: 30,
            tilt_deg: 10.0,
            reach_mm: 250.0,
            seed: 3,
        },
    )
    .unwrap();
    let blocks = blocks_of(&p, &c.errors, &noise);
    let phi = phi_of(&blocks, &(0..30).collect::<Vec<_>>());
    let id = Identifiability::of_phi(&phi, 30);
    let mut s: Vec<f64> = phi
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let s: Vec<f64> = s.iter().copied().filter(|&x| x > 1e-8 * s[0]).collect();
    assert_eq!(s.len(), 42);
    let m = s.len() as f64;
    let o1 = (s.iter().map(|x| x.ln()).sum::<f64>() / m).exp() / 30f64.sqrt();
    let (smax, smin) = (s[0], s[41]);
    let o5 = 1.0 / s.iter().map(|x| 1.0 / x).sum::<f64>();
    let ind = id.indices();
    for (got, want) in [
        (ind.o1, o1),
        (ind.o2, smin / smax),
        (ind.o3, smin),
        (ind.o4, smin * smin / smax),
        (ind.o5, o5),
    ] {
        assert!(close(got, want, 1e-10), "{got} vs {want}");
    }
    let mut eig: Vec<f64> = (phi.transpose() * &phi)
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .collect();
    eig.sort_by(|a, b| b.total_cmp(a));
    for k in 0..42 {
        assert!(close(id.singular_values[k], eig[k].sqrt(), 1e-8), "{k}");
    }
}

/// The D bound of the continuous design on 12 candidates against every plan of 8 of them
/// (495, by brute force): none exceeds the bound, the exchange finds the best, the bound is
/// within a few units of it, and the continuous design meets the equivalence theorem.
#[test]
fn d_bound_holds_against_brute_force() {
    let p = optimum();
    let noise = Noise::default();
    let c = pool::draw(
        &p,
        &PoolSpec {
            count: 12,
            tilt_deg: 10.0,
            reach_mm: 250.0,
            seed: 5,
        },
    )
    .unwrap();
    let blocks = blocks_of(&p, &c.errors, &noise);
    let pred = Predictor::new(&p).unwrap();
    let planner = Planner::new(&blocks, &pred.region, &pred.scaling.kappa);
    assert_eq!(planner.dimension(), 42);
    let log_det = |set: &[usize]| -> f64 {
        let m = planner.reduced.information(set);
        m.cholesky().map_or(f64::NEG_INFINITY, |c| {
            c.l_dirty().diagonal().iter().map(|x| 2.0 * x.ln()).sum()
        })
    };
    let mut best = f64::NEG_INFINITY;
    let k = 12usize;
    for mask in 0u32..(1 << k) {
        if mask.count_ones() == 8 {
            let set: Vec<usize> = (0..k).filter(|i| mask & (1 << i) != 0).collect();
            best = best.max(log_det(&set));
        }
    }
    let plan = planner.plan(8, Criterion::D);
    let found = log_det(&plan.chosen);
    let b = d_bound(&planner.reduced, 8, &plan.chosen).unwrap();
    assert!(
        best <= b.log_det_bound,
        "{best} > bound {}",
        b.log_det_bound
    );
    assert!(found >= best - 1e-9, "exchange {found} vs best {best}");
    assert!(
        b.equivalence_ratio <= 1.0 + 1.1e-3,
        "{}",
        b.equivalence_ratio
    );
    // The exact designs lose little against the continuous one here (D efficiency > 0.85).
    assert!(
        b.log_det_bound - best < 42.0 * (1.0 / 0.85f64).ln(),
        "{best} vs {}",
        b.log_det_bound
    );
}

/// A plan and its pool are reproducible from the seed; another seed draws another pool.
#[test]
fn plan_is_reproducible_from_its_seed() {
    let p = optimum();
    let spec = |seed| StudySpec {
        source: Source::Pool(PoolSpec {
            count: 400,
            tilt_deg: 10.0,
            reach_mm: 250.0,
            seed,
        }),
        poses: 20,
        noise: Noise::default(),
        criterion: Criterion::Accuracy,
        seed,
        simulate: None,
    };
    let a = study::run(&p, &spec(4)).unwrap();
    let b = study::run(&p, &spec(4)).unwrap();
    let c = study::run(&p, &spec(5)).unwrap();
    assert_eq!(a.chosen, b.chosen);
    assert_eq!(a.candidate_poses, b.candidate_poses);
    assert_eq!(a.three_sigma_after, b.three_sigma_after);
    assert_eq!(a.random_median_after, b.random_median_after);
    assert_ne!(a.candidate_poses, c.candidate_poses);
}

/// An independent greedy D-optimal choice: each step the candidate of largest
/// log det(M + A_k^T A_k + delta I) in all 48 scaled errors, by Cholesky.
fn independent_greedy_d(blocks: &[Mat6x48], n: usize) -> Vec<usize> {
    let mean = blocks.iter().map(|b| b.norm_squared()).sum::<f64>() / (blocks.len() * 42) as f64;
    let mut m = DMatrix::<f64>::identity(48, 48) * (1e-6 * mean);
    let mut chosen = Vec::new();
    for _ in 0..n {
        let mut best = (f64::NEG_INFINITY, 0);
        for (k, b) in blocks.iter().enumerate() {
            if chosen.contains(&k) {
                continue;
            }
            let bd = DMatrix::from_fn(6, 48, |r, c| b[(r, c)]);
            let trial = &m + bd.transpose() * &bd;
            let ld: f64 = trial
                .cholesky()
                .unwrap()
                .l_dirty()
                .diagonal()
                .iter()
                .map(|x| 2.0 * x.ln())
                .sum();
            if ld > best.0 {
                best = (ld, k);
            }
        }
        let b = &blocks[best.1];
        let bd = DMatrix::from_fn(6, 48, |r, c| b[(r, c)]);
        m += bd.transpose() * &bd;
        chosen.push(best.1);
    }
    chosen
}

/// The "done when" on the paper's optimum with data/calibration_candidates.csv (1500
/// candidates drawn by the pool, seed 1): 42 identifiable, the predicted 3 sigma after
/// calibration within 1 % of the independent computation for the chosen poses, x and y no
/// worse than an independent greedy D-optimal choice, on average at least 10 % below the
/// median of random sets, and the simulated calibration within 5 % of the prediction.
#[test]
fn done_when_on_the_paper_optimum() {
    let p = optimum();
    let (_, poses) = read_poses(Path::new("data/calibration_candidates.csv")).unwrap();
    assert_eq!(poses.len(), 1500);
    let spec = StudySpec {
        source: Source::Poses(poses.clone()),
        poses: 30,
        noise: Noise::default(),
        criterion: Criterion::Accuracy,
        seed: 1,
        simulate: None,
    };
    let r = study::run(&p, &spec).unwrap();
    assert_eq!(r.identifiable, 42);
    assert_eq!(r.unidentifiable.len(), 6);
    let c = study::candidates(&p, &spec.source).unwrap();
    let chosen: Vec<Mat6x48> = r.chosen.iter().map(|&k| c.errors[k]).collect();
    let ind = independent_after(&p, &chosen, &spec.noise);
    for j in 0..6 {
        assert!(
            close(r.three_sigma_after[j], ind[j], 0.01),
            "{j}: {} vs {}",
            r.three_sigma_after[j],
            ind[j]
        );
    }
    let blocks = blocks_of(&p, &c.errors, &spec.noise);
    let greedy = independent_greedy_d(&blocks, 30);
    let greedy_errors: Vec<Mat6x48> = greedy.iter().map(|&k| c.errors[k]).collect();
    let g = independent_after(&p, &greedy_errors, &spec.noise);
    for j in 0..2 {
        assert!(
            r.three_sigma_after[j] <= g[j],
            "{j}: {} vs greedy D {}",
            r.three_sigma_after[j],
            g[j]
        );
    }
    let ratio: f64 = (0..6)
        .map(|j| r.three_sigma_after[j] / r.random_median_after[j])
        .sum::<f64>()
        / 6.0;
    assert!(ratio <= 0.9, "after / random median {ratio}");
    let before = r.three_sigma_before;
    let sim = simulate(&p, &r.plan_poses, &spec.noise, 4000, 1).unwrap();
    assert_eq!(sim.failed, 0);
    for j in 0..6 {
        assert!(
            close(sim.three_sigma_after[j], r.three_sigma_after[j], 0.05),
            "{j}: {} vs {}",
            sim.three_sigma_after[j],
            r.three_sigma_after[j]
        );
        assert!(
            close(sim.three_sigma_before[j], before[j], 0.05),
            "{j}: {} vs {}",
            sim.three_sigma_before[j],
            before[j]
        );
    }
    println!(
        "after {:?}\ngreedy D {:?}\nrandom {:?}\nsimulated {:?}",
        r.three_sigma_after, g, r.random_median_after, sim.three_sigma_after
    );
}

/// The region is the one the Predictor uses (243 poses of the paper's optimum).
#[test]
fn predictor_covers_the_region() {
    let p = optimum();
    let g = Geometry::from_design(&p.design);
    let region = Region::new(&g, &p.region).unwrap();
    assert_eq!(Predictor::new(&p).unwrap().region.len(), region.poses.len());
    assert_eq!(region.poses.len(), 243);
}

fn hsm() -> Command {
    Command::cargo_bin("hsm-gpu").unwrap()
}

/// `calibrate --json` has the keys of CLI.md, its plan is a pose table `eaf --poses` reads,
/// and bad input exits 2 naming the flag.
#[test]
fn calibrate_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.csv");
    let out = hsm()
        .args([
            "calibrate",
            "--design",
            "data/paper_optimum.toml",
            "--pool",
            "300",
            "--poses",
            "12",
            "--json",
            "--out",
        ])
        .arg(&plan)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "identifiable",
        "unidentifiable",
        "indices",
        "chosen",
        "three_sigma_before",
        "three_sigma_after",
        "random_median_after",
        "d_bound",
    ] {
        assert!(v.get(key).is_some(), "no {key}");
    }
    assert_eq!(v["chosen"].as_array().unwrap().len(), 12);
    for k in ["O1", "O2", "O3", "O4", "O5"] {
        assert!(v["indices"][k].as_f64().unwrap() > 0.0);
    }
    let eaf = hsm()
        .args(["eaf", "--design", "data/paper_optimum.toml", "--poses"])
        .arg(&plan)
        .args(["--out", "-", "--backend", "reference"])
        .output()
        .unwrap();
    assert!(
        eaf.status.success(),
        "{}",
        String::from_utf8_lossy(&eaf.stderr)
    );
    let text = String::from_utf8_lossy(&eaf.stdout);
    assert_eq!(text.lines().count(), 13);
    let bad_table = dir.path().join("bad.csv");
    std::fs::write(
        &bad_table,
        "x,y,z,theta,psi,phi\n0,0,900,0,0,0\n0,0,5000,0,0,0\n",
    )
    .unwrap();
    let o = hsm()
        .args([
            "calibrate",
            "--design",
            "data/paper_optimum.toml",
            "--poses",
            "1",
            "--candidates",
        ])
        .arg(&bad_table)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--candidates row 2") && err.contains("unreachable"),
        "{err}"
    );
    for (args, flag) in [
        (vec!["--noise", "0,0.001"], "--noise"),
        (vec!["--noise", "10"], "--noise"),
        (vec!["--poses", "0"], "--poses"),
        (vec!["--poses", "400"], "--poses"),
        (vec!["--tilt", "95"], "--tilt"),
        (vec!["--simulate", "1"], "--simulate"),
    ] {
        let mut cmd = hsm();
        cmd.args([
            "calibrate",
            "--design",
            "data/paper_optimum.toml",
            "--pool",
            "300",
        ]);
        if !args.contains(&"--poses") {
            cmd.args(["--poses", "12"]);
        }
        let o = cmd.args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(flag), "{args:?}: {err}");
    }
}

/// `--figures`: both PNGs decode at their pixel size and are drawn (not blank), and the
/// accuracy curve's planned values lie below the random medians.
#[test]
fn calibrate_figures() {
    let dir = tempfile::tempdir().unwrap();
    let figs = dir.path().join("figs");
    let out = hsm()
        .args([
            "calibrate",
            "--design",
            "data/paper_optimum.toml",
            "--pool",
            "300",
            "--poses",
            "12",
            "--figures",
        ])
        .arg(&figs)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (name, size) in [
        ("accuracy.png", hsm_plot::calibration::ACCURACY_SIZE),
        ("poses.png", hsm_plot::calibration::POSES_SIZE),
    ] {
        let path = figs.join(name);
        let file = std::fs::File::open(&path).unwrap();
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), size, "{name}");
        let ch = info.color_type.samples();
        let drawn = buf[..info.buffer_size()]
            .chunks(ch)
            .filter(|p| p[..3] != [255, 255, 255])
            .count();
        assert!(
            drawn as f64 > 0.02 * (size.0 * size.1) as f64,
            "{name}: {drawn} pixels drawn"
        );
    }
    let p = optimum();
    let c = pool::draw(
        &p,
        &PoolSpec {
            count: 300,
            tilt_deg: 10.0,
            reach_mm: 250.0,
            seed: 1,
        },
    )
    .unwrap();
    let noise = Noise::default();
    let blocks = blocks_of(&p, &c.errors, &noise);
    let pred = Predictor::new(&p).unwrap();
    let planner = Planner::new(&blocks, &pred.region, &pred.scaling.kappa);
    for point in study::curve(
        &blocks,
        &pred,
        &planner,
        &[10, 20, 30],
        Criterion::Accuracy,
        1,
    ) {
        for j in 0..3 {
            assert!(
                point.planned[j] < point.random_median[j],
                "N {} component {j}",
                point.poses
            );
        }
    }
}
