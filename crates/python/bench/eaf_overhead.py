"""The Python side of the overhead bench: `hsm_gpu.eaf` on the paper's initial design at 1e5
poses (an (N, 6) float64 array read in place, three arrays and a (N, 6) one handed back), timed
as its Rust twin `cargo bench -p hsm-gpu-python --bench eaf_overhead` times the same library
calls: median of 15 runs after 2 warm-up runs.

    python crates/python/bench/eaf_overhead.py [cpu|auto|reference]
"""

import sys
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


def main():
    backend = sys.argv[1] if len(sys.argv) > 1 else "cpu"
    d = hsm.Design.load(ROOT / "data" / "paper_initial.toml")
    poses = rows()
    times = []
    for run in range(17):
        t0 = time.perf_counter()
        r = hsm.eaf(d, poses, backend=backend)
        dt = time.perf_counter() - t0
        if run >= 2:
            times.append(dt)
    times.sort()
    e = r["engine"]
    print(
        f"python eaf, {POSES} poses, {e['name']} engine on {e['device']}: median "
        f"{1e3 * times[len(times) // 2]:.2f} ms over {len(times)} runs "
        f"({int(np.isfinite(r['eaf']).sum())} finite)"
    )


if __name__ == "__main__":
    main()
