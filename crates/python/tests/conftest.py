"""Shared fixtures: the repository's data files and the built `hsm-gpu` binary, whose `--json`
the package must reproduce."""

import json
import math
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "data"
PAPER = {"initial": DATA / "paper_initial.toml", "optimum": DATA / "paper_optimum.toml"}
# Keys whose values are timings: they differ between any two runs.
TIMINGS = {"seconds", "grid_seconds", "points_per_second"}


def binary() -> Path:
    b = Path(os.environ.get("HSM_GPU_BIN", ROOT / "target" / "release" / "hsm-gpu"))
    if not b.exists():
        pytest.fail(f"{b} is missing: build it with `cargo build --release` (or set HSM_GPU_BIN)")
    return b


def cli(*args: str, expect: int = 0) -> subprocess.CompletedProcess:
    """Run the binary; check its exit code."""
    r = subprocess.run([str(binary()), *args], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == expect, f"hsm-gpu {' '.join(args)}: exit {r.returncode}\n{r.stderr}"
    return r


def cli_json(*args: str) -> dict:
    """The `--json` object of a command."""
    return json.loads(cli(*args, "--json").stdout)


def plain(x):
    """numpy arrays and scalars as the lists and numbers of JSON."""
    if hasattr(x, "tolist"):
        return x.tolist()
    return x


def assert_same(py, js, rel=1e-12, path="$"):
    """`py` (a result of the package) equals `js` (the CLI's JSON): the same keys, equal
    strings and booleans, numbers within `rel` (relative, absolute below 1e-300), timings
    skipped."""
    py = plain(py)
    if isinstance(js, dict):
        assert isinstance(py, dict), f"{path}: {type(py).__name__}, CLI has an object"
        assert set(py) == set(js), f"{path}: keys {sorted(set(py) ^ set(js))} differ"
        for k in js:
            if k not in TIMINGS:
                assert_same(py[k], js[k], rel, f"{path}.{k}")
    elif isinstance(js, list):
        assert isinstance(py, (list, tuple)), f"{path}: {type(py).__name__}, CLI has a list"
        assert len(py) == len(js), f"{path}: {len(py)} items, CLI has {len(js)}"
        for i, (a, b) in enumerate(zip(py, js)):
            assert_same(a, b, rel, f"{path}[{i}]")
    elif isinstance(js, bool) or js is None or isinstance(js, str):
        assert py == js, f"{path}: {py!r} != CLI {js!r}"
    else:
        assert isinstance(py, (int, float)) and not isinstance(py, bool), f"{path}: {py!r}"
        assert math.isclose(py, js, rel_tol=rel, abs_tol=1e-300), f"{path}: {py!r} != CLI {js!r}"


@pytest.fixture(scope="session")
def vectors() -> dict:
    return json.loads((DATA / "reference" / "vectors.json").read_text())
