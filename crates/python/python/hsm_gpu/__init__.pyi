from ._native import (
    STATUS_NAMES as STATUS_NAMES,
    Design as Design,
    __version__ as __version__,
    assess as assess,
    calibrate as calibrate,
    eaf as eaf,
    geaf as geaf,
    montecarlo as montecarlo,
    optimise as optimise,
    pareto as pareto,
    tolerance as tolerance,
    workspace as workspace,
)

optimize = optimise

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
    "optimize",
    "pareto",
    "tolerance",
    "workspace",
]
