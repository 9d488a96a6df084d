"""Bad input raises ValueError with the command line's message; the arrays are read in place;
engine calls release the GIL."""

import threading
import time

import numpy as np
import pytest

import hsm_gpu as hsm
from conftest import PAPER, cli


@pytest.fixture(scope="module")
def d():
    return hsm.Design.load(PAPER["initial"])


ONE = np.array([[0.0, 0.0, 800.0, 0.0, 0.0, 0.0]])


@pytest.mark.parametrize(
    "poses, match",
    [
        (np.zeros((3, 5)), r"shape \(N, 6\)"),
        (np.zeros(6), "float64 numpy array of shape"),
        (np.zeros((2, 6), dtype=np.float32), "dtype float32"),
        ([[0.0, 0.0, 800.0, 0.0, 0.0, 0.0]], "float64 numpy array"),
    ],
)
def test_poses_must_be_an_n_by_6_float64_array(d, poses, match):
    with pytest.raises(ValueError, match=match):
        hsm.eaf(d, poses)


def test_a_bad_pose_names_its_row_and_column(d):
    poses = np.repeat(ONE, 5, axis=0)
    poses[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"poses: row 3, column `y`: `NaN` is not a finite number"):
        hsm.eaf(d, poses)
    poses[3, 1] = 0.0
    poses[2, 4] = 1e9
    with pytest.raises(ValueError, match=r"row 2, column `psi`: 1000000000 is beyond the limit"):
        hsm.eaf(d, poses)


def test_strided_poses_are_read_in_place(d):
    wide = np.zeros((4, 12))
    wide[:, :6] = ONE
    view = wide[:, :6]
    assert not view.flags["C_CONTIGUOUS"]
    r = hsm.eaf(d, view, backend="cpu")
    assert np.all(r["eaf"] == hsm.eaf(d, np.ascontiguousarray(view), backend="cpu")["eaf"])


def test_an_empty_batch(d):
    r = hsm.eaf(d, np.zeros((0, 6)))
    assert r["eaf"].shape == (0,) and r["lambda"].shape == (0, 6)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda d: hsm.geaf(d, backend="quantum"), "backend: expected auto, gpu, cpu or reference"),
        (lambda d: hsm.geaf(d, precision="f16"), "precision: expected f32 or f64"),
        (lambda d: hsm.montecarlo(d, trials=1), "trials must be at least 2, got 1"),
        (lambda d: hsm.montecarlo(d, scale=-1.0), "scale/scales must be finite and non-negative"),
        (lambda d: hsm.montecarlo(d, scales=[1.0, float("nan")]), "scale/scales must be finite"),
        (lambda d: hsm.montecarlo(d, scale=2.0, scales=[1.0]), "scales: not with scale"),
        (lambda d: hsm.tolerance(d, target=[1.0, 2.0]), "target needs 6 numbers"),
        (lambda d: hsm.tolerance(d, target=[30, 30, 20, 0.01, -0.01, 0.01]), "theta_y"),
        (lambda d: hsm.tolerance(d, mode="median"), "mode: expected rss or worst"),
        (lambda d: hsm.optimise(d, max_evals=0), "max_evals: must be at least 1"),
        (lambda d: hsm.optimise(d, min_volume=-1.0), "min_volume: must be a positive volume"),
        (lambda d: hsm.optimise(d, target=[30, 30, 20, 0.01, 0.01, 0.01]), "only with objective"),
        (lambda d: hsm.workspace(d, grid=1), "grid: "),
        (lambda d: hsm.pareto(d, points=1), r"points: must be in \[2, 1000\], got 1"),
        (lambda d: hsm.pareto(d, max_error=[10.0, 0.0, 10.0]), "max_error: y = 0"),
        (lambda d: hsm.pareto(d, method="grid"), "method: expected hybrid"),
        (lambda d: hsm.assess(d, np.zeros((2, 7))), r"designs: expected shape \(N, 6\)"),
        (lambda d: hsm.calibrate(d, poses=10, criterion="e"), "criterion: expected d, a or accuracy"),
        (lambda d: hsm.calibrate(d, poses=10, noise=(0.0, 0.001)), "noise: the position sigma"),
        (lambda d: hsm.calibrate(d, poses=10, simulate=1), "simulate must be at least 2 trials"),
        (lambda d: hsm.calibrate(d, poses=10, pool=100, candidates=np.zeros((3, 6))), "not with pool"),
    ],
)
def test_bad_arguments_raise_value_error(d, call, match):
    with pytest.raises(ValueError, match=match):
        call(d)


def test_a_design_the_analysis_is_undefined_for_is_bad_input_as_in_the_cli(tmp_path):
    # Rails too steep for the region: some region pose is unreachable, so the Monte Carlo
    # (which needs every region pose) is bad input, exit 2 on the command line.
    text = PAPER["initial"].read_text().replace("l = 992.8", "l = 400.0")
    path = tmp_path / "short.toml"
    path.write_text(text)
    r = cli("montecarlo", "--design", str(path), "--trials", "10", "--backend", "cpu", expect=2)
    with pytest.raises(ValueError) as e:
        hsm.montecarlo(hsm.Design.load(path), trials=10, backend="cpu")
    assert r.stderr.strip().splitlines()[-1] == f"error: {e.value}"


def test_a_start_design_outside_its_bounds_is_refused_as_in_the_cli(tmp_path):
    path = tmp_path / "outside.toml"
    path.write_text(PAPER["initial"].read_text() + "\n[bounds]\nh = [250.0, 400.0]\n")
    for command, call in [("optimise", hsm.optimise), ("pareto", hsm.pareto)]:
        r = cli(command, "--design", str(path), "--backend", "cpu", expect=2)
        with pytest.raises(ValueError) as e:
            call(hsm.Design.load(path), backend="cpu")
        assert r.stderr.strip().splitlines()[-1] == f"error: {e.value}"


def test_engine_calls_release_the_gil(d):
    poses = np.repeat(ONE, 300_000, axis=0)
    span = []
    started = threading.Event()

    def work():
        started.set()
        t0 = time.perf_counter()
        hsm.eaf(d, poses, backend="cpu")
        span.extend([t0, time.perf_counter()])

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    ran = []
    while t.is_alive():
        ran.append(time.perf_counter())
        time.sleep(0.002)
    t.join()
    t0, t1 = span
    # Held for the whole call, the GIL would keep this thread from running inside it.
    inside = [x for x in ran if t0 + 0.2 * (t1 - t0) < x < t1 - 0.2 * (t1 - t0)]
    assert len(inside) >= 3, f"the main thread ran {len(inside)} times in a {t1 - t0:.3f} s call"
