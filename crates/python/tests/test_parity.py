"""Every function against the command line's `--json` (the same engine, `--backend cpu`) on the
paper's designs: the same keys, numbers within 1e-12."""

import csv
import os

import numpy as np
import pytest

import hsm_gpu as hsm
from conftest import DATA, PAPER, assert_same, cli, cli_json

DESIGNS = {**PAPER, "task": DATA / "task_example.toml"}
CPU = ("--backend", "cpu")


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_geaf(name):
    path = DESIGNS[name]
    assert_same(hsm.geaf(hsm.Design.load(path), backend="cpu"), cli_json("geaf", "--design", str(path), *CPU))


POSES = [
    (0.0, 0.0, 800.0, 0.0, 0.0, 0.0),
    (30.0, -20.0, 820.0, 2.0, -3.0, 4.0),
    (0.0, 0.0, 1000.0, 0.0, 0.0, 0.0),
    (-40.0, 25.0, 980.0, -4.0, 1.0, 3.0),
]


@pytest.mark.parametrize("name", sorted(PAPER))
def test_eaf_at_each_pose_is_the_single_pose_json(name):
    d = hsm.Design.load(PAPER[name])
    r = hsm.eaf(d, np.array(POSES), backend="cpu")
    for i, p in enumerate(POSES):
        js = cli_json("eaf", "--design", str(PAPER[name]), "--pose=" + ",".join(map(str, p)), *CPU)
        row = {
            "reachable": r["reachable"][i],
            "in_stroke": r["in_stroke"][i],
            "status": r["status_names"][r["status"][i]],
            "eaf": r["eaf"][i] if np.isfinite(r["eaf"][i]) else None,
            "lambda": None if np.isnan(r["lambda"][i]).any() else r["lambda"][i],
            "engine": r["engine"],
        }
        assert_same(row, js)


def random_poses(n, seed=3):
    """Poses around the region of the paper's designs, some unreachable or out of stroke."""
    rng = np.random.default_rng(seed)
    lo = np.array([-300, -300, 500, -20, -20, -20])
    hi = np.array([300, 300, 1400, 20, 20, 20])
    return lo + (hi - lo) * rng.random((n, 6))


def test_a_batch_of_1e5_poses_is_the_pose_table(tmp_path):
    poses = random_poses(100_000)
    table = tmp_path / "poses.csv"
    np.savetxt(table, poses, delimiter=",", header="x,y,z,theta,psi,phi", comments="", fmt="%.17g")
    out = tmp_path / "out.csv"
    cli("eaf", "--design", str(PAPER["initial"]), "--poses", str(table), "--out", str(out), *CPU)
    r = hsm.eaf(hsm.Design.load(PAPER["initial"]), poses, backend="cpu")
    assert r["eaf"].shape == (100_000,) and r["eaf"].dtype == np.float64
    assert r["lambda"].shape == (100_000, 6) and r["status"].dtype == np.uint32
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 100_000
    eaf = np.array([float(x["eaf"]) if x["eaf"] else np.inf for x in rows])
    lam = np.array([[float(x[f"lambda{k}"]) if x[f"lambda{k}"] else np.nan for k in range(1, 7)] for x in rows])
    status = [x["status"] for x in rows]
    np.testing.assert_array_equal(r["eaf"], eaf)
    np.testing.assert_array_equal(r["lambda"], lam)
    assert [hsm.STATUS_NAMES[s] for s in r["status"]] == status
    np.testing.assert_array_equal(r["reachable"], [x["reachable"] == "true" for x in rows])
    np.testing.assert_array_equal(r["in_stroke"], [x["in_stroke"] == "true" for x in rows])
    # The batch has every kind of pose.
    assert set(status) >= {"ok", "out_of_stroke", "unreachable"}


def test_assess_is_the_design_table(tmp_path):
    rows = np.loadtxt(DATA / "sample_designs.csv", delimiter=",", skiprows=1)
    rows = np.vstack([rows, [-5.0, 30.0, 83.6, 992.8, 165.0, 0.0]])  # an invalid design
    table = tmp_path / "designs.csv"
    np.savetxt(table, rows, delimiter=",", header="h,beta,psi,l,r_b,alpha", comments="", fmt="%.17g")
    out = tmp_path / "out.csv"
    cli("geaf", "--design", str(PAPER["initial"]), "--designs", str(table), "--out", str(out), *CPU)
    r = hsm.assess(hsm.Design.load(PAPER["initial"]), rows, backend="cpu")
    with out.open() as f:
        want = list(csv.DictReader(f))
    assert len(want) == len(rows) == len(r["geaf"])
    for i, w in enumerate(want):
        assert r["feasible"][i] == (w["feasible"] == "true")
        assert ";".join(r["violations"][i]) == w["violations"]
        if w["geaf"]:
            assert r["geaf"][i] == float(w["geaf"])
        else:
            assert np.isnan(r["geaf"][i])
    assert r["violations"][-1][0].startswith("invalid design: ")


@pytest.mark.parametrize("name", sorted(PAPER))
def test_montecarlo(name):
    d = hsm.Design.load(PAPER[name])
    got = hsm.montecarlo(d, trials=2000, seed=7, backend="cpu")
    assert_same(got, cli_json("montecarlo", "--design", str(PAPER[name]), "--trials", "2000", "--seed", "7", *CPU))


def test_montecarlo_exact():
    got = hsm.montecarlo(hsm.Design.load(PAPER["optimum"]), trials=200, seed=3, exact=True, scale=10.0, backend="cpu")
    want = cli_json(
        "montecarlo", "--design", str(PAPER["optimum"]), "--trials", "200", "--seed", "3", "--exact", "--scale", "10", *CPU
    )
    assert_same(got, want)


def test_optimise():
    got = hsm.optimise(hsm.Design.load(PAPER["initial"]), seed=1, max_evals=1200, backend="cpu")
    want = cli_json("optimise", "--design", str(PAPER["initial"]), "--seed", "1", "--max-evals", "1200", *CPU)
    assert_same(got, want)
    assert got["best"].keys() == {"r_a", "lambda_max", "h", "beta", "psi", "l", "r_b", "alpha"}


@pytest.mark.parametrize("name", sorted(PAPER))
def test_workspace(name):
    d = hsm.Design.load(PAPER[name])
    got = hsm.workspace(d, grid=24, orientation=(2.0, -1.0, 3.0), max_error=40.0, backend="cpu")
    want = cli_json(
        "workspace", "--design", str(PAPER[name]), "--grid", "24", "--orientation", "2,-1,3", "--max-error", "40", *CPU
    )
    assert_same(got, want)


def test_montecarlo_linearity_table():
    got = hsm.montecarlo(hsm.Design.load(PAPER["initial"]), trials=100, seed=5, scales=[1.0, 30.0], backend="cpu")
    want = cli_json("montecarlo", "--design", str(PAPER["initial"]), "--trials", "100", "--seed", "5", "--scales", "1,30", *CPU)
    assert_same(got, want)


@pytest.mark.parametrize("per_chain", [False, True])
def test_tolerance(per_chain):
    path = str(PAPER["optimum"])
    target = [30.0, 30.0, 20.0, 0.003, 0.003, 0.003]
    got = hsm.tolerance(hsm.Design.load(path), target=target, per_chain=per_chain, trials=500, seed=2, backend="cpu")
    args = ["tolerance", "--design", path, "--target", ",".join(map(str, target)), "--trials", "500", "--seed", "2", *CPU]
    want = cli_json(*args, *(["--per-chain"] if per_chain else []))
    assert_same(got, want)


def test_tolerance_without_a_target():
    path = str(PAPER["initial"])
    assert_same(hsm.tolerance(hsm.Design.load(path), backend="cpu"), cli_json("tolerance", "--design", path, *CPU))


def test_pareto():
    path = str(PAPER["initial"])
    got = hsm.pareto(hsm.Design.load(path), points=6, evals=600, seed=2, backend="cpu")
    want = cli_json("pareto", "--design", path, "--points", "6", "--evals", "600", "--seed", "2", *CPU)
    assert_same(got, want)
    assert got["reference_point"] == [-5.0, 0.0]


def test_auto_is_the_clis_auto():
    """The default backend chooses as the CLI's default does (and says why it fell back)."""
    path = str(PAPER["optimum"])
    got = hsm.geaf(hsm.Design.load(path))
    assert_same(got, cli_json("geaf", "--design", path))


def gpu_or_skip(precision):
    """The GPU engine of `precision`; without an adapter a skip, unless HSM_GPU_REQUIRE=1 (CI),
    as tests/gpu.rs."""
    try:
        return hsm.geaf(hsm.Design.load(PAPER["initial"]), backend="gpu", precision=precision)
    except RuntimeError as e:
        if os.environ.get("HSM_GPU_REQUIRE") == "1":
            raise
        pytest.skip(f"no GPU engine ({precision}): {e}")


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_gpu(precision):
    gpu_or_skip(precision)
    gpu = ("--backend", "gpu", "--precision", precision)
    # Each CLI call opens the adapter again: two poses per design, inside its region.
    for name, poses in [("initial", POSES[:2]), ("optimum", POSES[2:])]:
        path = str(PAPER[name])
        d = hsm.Design.load(path)
        assert_same(hsm.geaf(d, backend="gpu", precision=precision), cli_json("geaf", "--design", path, *gpu))
        r = hsm.eaf(d, np.array(poses), backend="gpu", precision=precision)
        for i, p in enumerate(poses):
            js = cli_json("eaf", "--design", path, "--pose=" + ",".join(map(str, p)), *gpu)
            assert r["status_names"][r["status"][i]] == js["status"]
            assert r["eaf"][i] == (js["eaf"] if js["eaf"] is not None else np.inf)
        mc = hsm.montecarlo(d, trials=500, seed=4, backend="gpu", precision=precision)
        assert_same(mc, cli_json("montecarlo", "--design", path, "--trials", "500", "--seed", "4", *gpu))


def test_calibrate_from_a_pool():
    path = str(PAPER["optimum"])
    got = hsm.calibrate(hsm.Design.load(path), poses=12, pool=200, seed=3, simulate=20)
    want = cli_json("calibrate", "--design", path, "--pool", "200", "--poses", "12", "--seed", "3", "--simulate", "20")
    assert_same(got, want)


def test_calibrate_from_candidates(tmp_path):
    path = str(PAPER["optimum"])
    pool = tmp_path / "pool.csv"
    cli("calibrate", "--design", path, "--pool", "150", "--poses", "10", "--candidates-out", str(pool))
    candidates = np.loadtxt(pool, delimiter=",", skiprows=1)
    got = hsm.calibrate(hsm.Design.load(path), poses=10, candidates=candidates, criterion="d")
    want = cli_json("calibrate", "--design", path, "--candidates", str(pool), "--poses", "10", "--criterion", "d")
    assert_same(got, want)
