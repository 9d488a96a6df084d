"""Type stubs of the native module hsm_gpu._native (see the package docstring)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "STATUS_NAMES",
    "Design",
    "__version__",
    "assess",
    "calibrate",
    "eaf",
    "geaf",
    "montecarlo",
    "optimise",
    "pareto",
    "tolerance",
    "workspace",
]

_Backend = Literal["auto", "gpu", "cpu", "reference"]
_Precision = Literal["f32", "f64"]
_Mode = Literal["rss", "worst"]

__version__: str
#: The names of the status codes of ``eaf(...)["status"]``, by code.
STATUS_NAMES: List[str]

@final
class Design:
    """A design and its problem (region, budget, bounds, limits, cost, task), validated as
    the command line validates a design file."""

    def __new__(cls, **values: Any) -> "Design":
        """The keys of a design file as keyword arguments (tables such as ``region`` as dicts)."""
    @staticmethod
    def load(path: Union[str, "PathLike[str]"]) -> "Design":
        """Read and validate a design file (TOML)."""
    @staticmethod
    def from_dict(table: Mapping[str, Any]) -> "Design":
        """A design from a dict with the keys of a design file."""
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def values(self) -> Dict[str, float]:
        """The eight design values in file units (mm, degrees)."""
    @property
    def origin(self) -> str: ...
    @property
    def r_a(self) -> float: ...
    @property
    def lambda_max(self) -> float: ...
    @property
    def h(self) -> float: ...
    @property
    def beta(self) -> float: ...
    @property
    def psi(self) -> float: ...
    @property
    def l(self) -> float: ...
    @property
    def r_b(self) -> float: ...
    @property
    def alpha(self) -> float: ...

def eaf(
    design: Design,
    poses: npt.NDArray[np.float64],
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """EAF at every row of ``poses`` (N, 6): x, y, z (mm), theta, psi, phi (deg).

    Returns ``eaf`` (N,) float64 (inf where unreachable or singular), ``status`` (N,) uint32
    (codes into ``STATUS_NAMES``), ``reachable`` and ``in_stroke`` (N,) bool, ``lambda``
    (N, 6) float64 (mm, NaN where unreachable), ``status_names`` and ``engine``."""

def geaf(design: Design, backend: _Backend = "auto", precision: _Precision = "f32") -> Dict[str, Any]:
    """As ``hsm-gpu geaf --json``: geaf, feasible, violations, poses, z_limits, task, engine."""

def assess(
    design: Design,
    designs: npt.NDArray[np.float64],
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """GEAF and constraints of every row of ``designs`` (M, 6): h, beta, psi, l, r_b, alpha.

    Returns ``geaf`` (M,) float64 (NaN where undefined), ``feasible`` (M,) bool,
    ``violations`` (a list of M lists of strings) and ``engine``."""

def montecarlo(
    design: Design,
    trials: int = 5000,
    seed: int = 1,
    exact: bool = False,
    scale: float = 1.0,
    scales: Optional[Sequence[float]] = None,
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """As ``hsm-gpu montecarlo --json``: trials, seed, three_sigma_mc, three_sigma_analytic;
    with ``exact=True`` (``--exact --scale``) also three_sigma_exact, linearisation_error; with
    ``scales`` (``--scales``) one exact report per scale under ``scales``."""

def optimise(
    design: Optional[Design] = None,
    seed: int = 1,
    max_evals: int = 40000,
    restarts: int = 1,
    objective: Literal["geaf", "tolerance-cost"] = "geaf",
    target: Optional[Sequence[float]] = None,
    mode: _Mode = "rss",
    min_volume: Optional[float] = None,
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """As ``hsm-gpu optimise --json``: best (a design table), geaf, feasible, evaluations."""

def workspace(
    design: Design,
    grid: Optional[int] = None,
    orientation: Optional[Tuple[float, float, float]] = None,
    max_error: Optional[float] = None,
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """As ``hsm-gpu workspace --json``: volume_mm3, volume_collision_free_mm3, z_range.
    ``grid`` None: the CLI's default (128); ``orientation`` None: (0, 0, 0) degrees."""

def tolerance(
    design: Design,
    target: Optional[Sequence[float]] = None,
    mode: _Mode = "rss",
    per_chain: bool = False,
    trials: int = 5000,
    seed: int = 1,
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """As ``hsm-gpu tolerance --json``: contributions, three_sigma and, with a target,
    allocation, cost, uniform_cost, cost_reduction."""

def pareto(
    design: Optional[Design] = None,
    max_error: Optional[Sequence[float]] = None,
    points: int = 40,
    evals: int = 10000,
    seed: int = 1,
    method: Literal["hybrid", "eps-cmaes", "nsga2"] = "hybrid",
    columns: Optional[int] = None,
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """As ``hsm-gpu pareto --json``: front, hypervolume, reference_point, evaluations.
    ``columns`` None: the CLI's default (32)."""

def calibrate(
    design: Design,
    poses: int,
    candidates: Optional[npt.NDArray[np.float64]] = None,
    pool: Optional[int] = None,
    tilt: float = 10.0,
    reach: float = 250.0,
    noise: Optional[Tuple[float, float]] = None,
    criterion: Literal["d", "a", "accuracy"] = "accuracy",
    simulate: Optional[int] = None,
    seed: int = 1,
    backend: _Backend = "auto",
    precision: _Precision = "f32",
) -> Dict[str, Any]:
    """As ``hsm-gpu calibrate --json``: identifiable, unidentifiable, indices, chosen,
    three_sigma_before, three_sigma_after, random_median_after, d_bound (and with ``simulate``
    three_sigma_after_simulated). ``candidates`` (M, 6) poses, or a pool of ``pool`` (1500)
    drawn within ``tilt`` deg and ``reach`` mm; ``noise`` None: (10 um, 0.001 deg); runs on
    the CPU whatever ``backend`` says."""
