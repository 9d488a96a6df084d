"""hsm_gpu: accuracy analysis and optimal design of HexaSlide (6-PUS) parallel manipulators.

The commands of the ``hsm-gpu`` command line as functions: the same names, the same ``--json``
keys as dict keys, with per-row columns as numpy arrays (``eaf``, ``assess``). Every function
takes ``backend="auto"`` (``"gpu"``, ``"cpu"``, ``"reference"``) and ``precision="f32"``
(``"f64"``; the GPU shaders' arithmetic). Bad input raises ``ValueError`` with the command
line's message, a runtime failure ``RuntimeError``. Lengths are mm, angles degrees.

    import hsm_gpu as hsm
    d = hsm.Design.load("data/paper_initial.toml")
    hsm.geaf(d)["geaf"]                       # 7.0899e-06, as `hsm-gpu geaf --json`
"""

from ._native import (
    STATUS_NAMES,
    Design,
    __version__,
    assess,
    calibrate,
    eaf,
    geaf,
    montecarlo,
    optimise,
    pareto,
    tolerance,
    workspace,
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
