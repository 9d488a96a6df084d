"""The Python side of the overhead bench: `hsm_gpu.eaf` on the paper's initial design at 1e5
poses (an (N, 6) float64 array read in place, four arrays and a (N, 6) one handed back), timed
as its Rust twin `cargo bench -p hsm-gpu-python --bench eaf_overhead` times the same library
calls: median and least of 15 runs after 2 warm-up runs.

    python crates/python/bench/eaf_overhead.py [--backend cpu|auto|reference]
        [--rust target/release/deps/eaf_overhead-HASH] [--rounds 5]

With --rust (the bench binary `cargo bench -p hsm-gpu-python --bench eaf_overhead --no-run`
names), rounds of the two alternate, so that both see the same load on a shared machine, and
the ratio of their least times is printed.
"""

import argparse
import re
import subprocess
import time
from pathlib import Path

import numpy as np

import hsm_gpu as hsm

POSES = 100_000
ROOT = Path(__file__).resolve().parents[3]


def rows(n=POSES):
    """The bench's poses (the same formula as the Rust bench's)."""
    t = np.arange(n, dtype=np.float64)
    return np.column_stack(
        [
            200.0 * np.sin(0.37 * t),
            200.0 * np.cos(0.73 * t),
            950.0 + 150.0 * np.sin(0.11 * t),
            8.0 * np.sin(0.13 * t),
            8.0 * np.sin(0.17 * t),
            8.0 * np.sin(0.19 * t),
        ]
    )


def python_times(backend, runs):
    d = hsm.Design.load(ROOT / "data" / "paper_initial.toml")
    poses = rows()
    times = []
    for run in range(runs + 2):
        t0 = time.perf_counter()
        r = hsm.eaf(d, poses, backend=backend)
        dt = time.perf_counter() - t0
        if run >= 2:
            times.append(dt)
    return sorted(times), r


def main():
    ap = argparse.ArgumentParser(description="hsm_gpu.eaf over 1e5 poses, against Rust")
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--rust", help="the Rust bench binary, run in alternating rounds")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=15)
    a = ap.parse_args()
    least = {"python": [], "rust": []}
    for _ in range(a.rounds if a.rust else 1):
        if a.rust:
            out = subprocess.run([a.rust, a.backend, str(a.runs)], capture_output=True, text=True, check=True).stdout
            print(out.strip())
            least["rust"].append(float(re.search(r"least ([0-9.]+) ms", out).group(1)))
        times, r = python_times(a.backend, a.runs)
        e = r["engine"]
        print(
            f"python eaf, {POSES} poses, {e['name']} engine on {e['device']}: median "
            f"{1e3 * times[len(times) // 2]:.2f} ms, least {1e3 * times[0]:.2f} ms over {len(times)} runs "
            f"({int(np.isfinite(r['eaf']).sum())} finite)"
        )
        least["python"].append(1e3 * times[0])
    if a.rust:
        p, q = min(least["python"]), min(least["rust"])
        print(f"least over {a.rounds} rounds: python {p:.2f} ms, rust {q:.2f} ms, python / rust {p / q:.3f}")


if __name__ == "__main__":
    main()
