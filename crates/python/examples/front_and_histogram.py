"""The accuracy-room front and a Monte Carlo histogram, drawn with matplotlib.

front.png: the front of GEAF against the collision-free workspace volume (`hsm_gpu.pareto`,
as `hsm-gpu pareto`), with the paper's optimum and the front's best design with at least its
room. montecarlo.png: how the Monte Carlo 3 sigma of x scatters around the analytic value
(`hsm_gpu.montecarlo` over many seeds) for the paper's two designs.

    pip install matplotlib          # the package's optional dependency (hsm-gpu[plot])
    python crates/python/examples/front_and_histogram.py --out out/python
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hsm_gpu as hsm  # noqa: E402

DATA = Path(__file__).resolve().parents[3] / "data"


def draw_front(out: Path, evals: int, points: int, backend: str) -> Path:
    r = hsm.pareto(hsm.Design.load(DATA / "paper_initial.toml"), points=points, evals=evals, backend=backend)
    v = np.array([f["volume_m3"] for f in r["front"]])
    g = np.array([f["geaf"] for f in r["front"]])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.step(v, g, where="post", color="tab:blue", lw=1.2, label=f"front ({len(v)} designs)")
    ax.plot(v, g, "o", ms=3, color="tab:blue")
    best = r["dominates_paper_optimum"]
    if best is not None:
        ax.plot(best["paper_optimum_room_m3"], best["paper_optimum_geaf"], "s", color="tab:red", label="paper optimum")
        ax.plot(best["room_m3"], best["geaf"], "*", ms=11, color="tab:green",
                label=f"front, at least its room ({best['geaf_ratio']:.2f}x its GEAF)")
    ax.set_yscale("log")
    ax.set_xlabel("collision-free workspace volume V (m$^3$)")
    ax.set_ylabel("GEAF")
    ax.set_title(f"accuracy-room front: hypervolume {r['hypervolume']:.3f}, {r['evaluations']} evaluations")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left")
    path = out / "front.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def draw_histogram(out: Path, seeds: int, trials: int, backend: str) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, color in [("paper_initial", "tab:blue"), ("paper_optimum", "tab:orange")]:
        d = hsm.Design.load(DATA / f"{name}.toml")
        runs = [hsm.montecarlo(d, trials=trials, seed=s, backend=backend) for s in range(1, seeds + 1)]
        x = np.array([r["three_sigma_mc"][0] for r in runs])
        analytic = runs[0]["three_sigma_analytic"][0]
        ax.hist(x, bins=20, color=color, alpha=0.6, label=f"{name}: Monte Carlo, {seeds} seeds")
        ax.axvline(analytic, color=color, ls="--", lw=1.5, label=f"{name}: analytic {analytic:.2f} um")
    ax.set_xlabel(f"3 sigma of x, max over region poses (um), {trials} trials per seed")
    ax.set_ylabel("seeds")
    ax.set_title("Monte Carlo 3 sigma around the analytic value")
    ax.legend(loc="upper center", fontsize=8)
    path = out / "montecarlo.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/python"))
    ap.add_argument("--evals", type=int, default=3000, help="designs the front's search evaluates")
    ap.add_argument("--points", type=int, default=20, help="volume levels of the front")
    ap.add_argument("--seeds", type=int, default=100, help="Monte Carlo runs per design")
    ap.add_argument("--trials", type=int, default=1000, help="trials per Monte Carlo run")
    ap.add_argument("--backend", default="auto")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    print("wrote", draw_front(a.out, a.evals, a.points, a.backend))
    print("wrote", draw_histogram(a.out, a.seeds, a.trials, a.backend))


if __name__ == "__main__":
    main()
