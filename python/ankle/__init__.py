"""Musculoskeletal model of the human ankle complex (Jamwal et al. 2017), Rust core.

>>> import ankle
>>> model = ankle.Model.default()
>>> model.euler_xyz(0.1, 0.0).shape
(3,)

Submodules: :mod:`ankle.curves` (element curves), :mod:`ankle.batch` (many trajectories in
parallel: :func:`simulate_batch`, :func:`prescribe_batch`), :mod:`ankle.rehab` (:func:`assess`
a trajectory against ligament limits, :func:`plan` the largest safe range), :mod:`ankle.fit` (a subject's parameters from
measurements), :mod:`ankle.plot` (matplotlib
helpers; ``pip install ankle[plot]``) and :mod:`ankle.dask` (batches over a
``dask.distributed`` cluster; ``pip install ankle[dask]``). The optional ones are imported on
first use (``ankle.plot``) so ``import ankle`` never needs matplotlib or dask.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

from . import _cpu

_cpu.check()  # before anything loads the compiled module: name a missing CPU feature

from . import batch, curves, files, fit, rehab
from ._ankle import Model, __version__, _simd_env_error, simd_build
from .batch import BatchResult, prescribe_batch, simulate_batch
from .errors import (
    AnkleError,
    AnkleIOError,
    InputError,
    IntegrationError,
    ModelError,
    NumericalError,
)
from .files import Table, read_table
from .rehab import Assessment, Plan, assess, plan
from .simulation import SimulationResult, prescribe, simulate
from .viewer import build_model, view

__all__ = [
    "Model",
    "SimulationResult",
    "BatchResult",
    "simulate",
    "prescribe",
    "simulate_batch",
    "prescribe_batch",
    "assess",
    "plan",
    "Assessment",
    "Plan",
    "rehab",
    "fit",
    "read_table",
    "view",
    "build_model",
    "Table",
    "batch",
    "curves",
    "plot",
    "dask",
    "AnkleError",
    "ModelError",
    "InputError",
    "IntegrationError",
    "NumericalError",
    "AnkleIOError",
    "simd_build",
    "__version__",
]

if (_why := _simd_env_error()) is not None:
    # The build changes only the speed of identical results, so a typo warns, not fails.
    warnings.warn(_why, RuntimeWarning, stacklevel=2)

_LAZY = ("plot", "dask")


def __getattr__(name: str) -> Any:
    # `ankle.plot` and `ankle.dask` import matplotlib / dask only when first used.
    if name in _LAZY:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'ankle' has no attribute {name!r}")
