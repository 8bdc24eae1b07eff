"""Plotting helpers (optional extra: ``pip install ".[plot]"`` from the repository root;
matplotlib is imported on the first call, not with :mod:`ankle`, and a missing matplotlib is an
``ImportError`` naming the extra).

Each function takes a :class:`ankle.SimulationResult` or a :class:`ankle.BatchResult` (then
one line per trajectory, or the ones listed in ``trajectories``), draws on ``ax`` (a new
figure when ``None``) and returns the Axes. Angles are shown in degrees, moments in N·m,
tensions in N; every axis label carries its unit.

>>> import matplotlib; matplotlib.use("Agg")
>>> r = ankle.simulate(ankle.Model.default(), np.linspace(0, 0.5, 51))
>>> ax = ankle.plot.euler_angles(r); ax.get_ylabel()
'angle (deg)'
"""

from __future__ import annotations

from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .batch import BatchResult
from .simulation import SimulationResult

__all__ = ["euler_angles", "moments", "tensions", "moment_angle"]

Result = Union[SimulationResult, BatchResult]

_AXES = {"x": "dorsiflexion+", "y": "inversion+", "z": "adduction+"}
_EULER_LABELS = {"x": "X (dorsiflexion +)", "y": "Y (inversion +)", "z": "Z (adduction +)"}


#: Twelve distinct colours (the default model has 12 ligaments and 12 muscles): matplotlib's
#: ten "tab" colours, black and light orange, as the figures of ``ankle reproduce``.
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
           "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#000000", "#ffbb78")

_NO_MATPLOTLIB = (
    'ankle.plot needs matplotlib, which is not installed: pip install ".[plot]" from the '
    "repository root (the package's `plot` extra), or pip install matplotlib"
)


def _pyplot() -> Any:
    """``matplotlib.pyplot``, or an ImportError saying which extra installs it."""
    try:
        import matplotlib.pyplot as plt
    except ModuleNotFoundError as e:
        if e.name is not None and e.name.split(".")[0] != "matplotlib":
            raise
        raise ModuleNotFoundError(_NO_MATPLOTLIB, name="matplotlib") from None
    return plt


def _axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    _fig, new = _pyplot().subplots()
    return new


def _series(
    result: Result, column: str, trajectories: Optional[Sequence[int]]
) -> List[Tuple[Optional[int], NDArray[np.float64], NDArray[np.float64]]]:
    """(trajectory or None, time, values) for every line to draw."""
    if isinstance(result, BatchResult):
        idx = range(len(result)) if trajectories is None else trajectories
        t = result.time
        col = result[column]
        return [(int(i), t, col[i]) for i in idx]
    return [(None, result.time, result[column])]


def _plot_columns(
    result: Result,
    columns: Sequence[Tuple[str, str]],
    ax: Any,
    trajectories: Optional[Sequence[int]],
    scale: float,
    ylabel: str,
    title: Optional[str],
) -> Any:
    ax = _axes(ax)
    batch = isinstance(result, BatchResult)
    for k, (col, label) in enumerate(columns):
        color = PALETTE[k % len(PALETTE)]
        for j, (i, t, v) in enumerate(_series(result, col, trajectories)):
            ax.plot(t, v * scale, color=color, lw=1.0 if batch else 1.5,
                    alpha=0.5 if batch else 1.0, label=label if j == 0 else None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    if columns:
        ax.legend(fontsize="small")
    return ax


def euler_angles(
    result: Result,
    ax: Any = None,
    *,
    axes: str = "xyz",
    trajectories: Optional[Sequence[int]] = None,
) -> Any:
    """Foot XYZ Euler angles (deg) over time: X dorsiflexion+, Y inversion+, Z adduction+.

    >>> ax = ankle.plot.euler_angles(r, axes="x")   # dorsiflexion only
    """
    cols = [(f"euler_{a}", _EULER_LABELS[a]) for a in axes]
    return _plot_columns(result, cols, ax, trajectories, 180.0 / np.pi, "angle (deg)",
                         "foot orientation")


def moments(
    result: Result,
    ax: Any = None,
    *,
    kind: Optional[str] = None,
    axes: str = "xyz",
    trajectories: Optional[Sequence[int]] = None,
) -> Any:
    """Moments (N·m) in the three anatomical axes over time.

    ``kind``: ``"element"`` (the net moment of ligaments and muscles on the foot) or
    ``"required"`` (prescribed runs: the moment the motion requires); default ``"required"``
    when the result has it, else ``"element"``.

    >>> p = ankle.prescribe(ankle.Model.default(), t, qa=0.2 * t, qs=0 * t)
    >>> ax = ankle.plot.moments(p)                   # required moments
    """
    if kind is None:
        kind = "required" if "required_moment_x" in result else "element"
    if kind not in ("element", "required"):
        raise ValueError(f"kind must be 'element' or 'required', got {kind!r}")
    cols = [(f"{kind}_moment_{a}", f"{a} ({_AXES[a]})") for a in axes]
    return _plot_columns(result, cols, ax, trajectories, 1.0, "moment (N·m)", f"{kind} moment")


def _names(result: Result, suffix: str) -> List[str]:
    return [c[: -len(suffix)] for c in result.columns if c.endswith(suffix)]


def tensions(
    result: Result,
    which: str = "ligaments",
    ax: Any = None,
    *,
    names: Optional[Sequence[str]] = None,
    trajectories: Optional[Sequence[int]] = None,
) -> Any:
    """Tension (N) of every ligament (``which="ligaments"``) or muscle-tendon unit
    (``which="muscles"``, tendon force) over time; ``names`` picks some.

    >>> ax = ankle.plot.tensions(r, "muscles", names=["soleus", "tib_ant"])
    """
    if which == "ligaments":
        suffix = ".force"
    elif which == "muscles":
        suffix = ".tendon_force"
    else:
        raise ValueError(f"which must be 'ligaments' or 'muscles', got {which!r}")
    have = _names(result, suffix)
    chosen = list(names) if names is not None else have
    unknown = [c for c in chosen if c not in have]
    if unknown:
        raise KeyError(f"no {which[:-1]} {unknown}; have {have}")
    cols = [(f"{c}{suffix}", c) for c in chosen]
    return _plot_columns(result, cols, ax, trajectories, 1.0, "tension (N)", f"{which} tension")


def moment_angle(
    result_or_arrays: Union[Result, Tuple[ArrayLike, ArrayLike]],
    ax: Any = None,
    *,
    axis: str = "x",
    kind: Optional[str] = None,
    trajectories: Optional[Sequence[int]] = None,
    label: Optional[str] = None,
) -> Any:
    """Moment (N·m) against angle (deg) about one anatomical ``axis`` (paper Fig. 3b).

    Takes a result (the Euler angle ``euler_<axis>`` and the ``kind`` moment, as in
    :func:`moments`) or a pair ``(angle_rad, moment_Nm)`` of arrays.

    >>> ax = ankle.plot.moment_angle((np.radians([-20, 0, 20]), [-8.0, 0.0, 5.0]))
    """
    if axis not in _AXES:
        raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")
    ax = _axes(ax)
    if isinstance(result_or_arrays, (SimulationResult, BatchResult)):
        r = result_or_arrays
        if kind is None:
            kind = "required" if "required_moment_x" in r else "element"
        ang = _series(r, f"euler_{axis}", trajectories)
        mom = _series(r, f"{kind}_moment_{axis}", trajectories)
        for j, ((_i, _t, a), (_i2, _t2, m)) in enumerate(zip(ang, mom)):
            ax.plot(np.degrees(a), m, color="C0", alpha=0.5 if len(ang) > 1 else 1.0,
                    label=(label or kind) if j == 0 else None)
    else:
        angle, moment = result_or_arrays
        ax.plot(np.degrees(np.asarray(angle, dtype=float)), np.asarray(moment, dtype=float),
                color="C0", label=label)
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.axvline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel(f"Euler angle {axis} ({_AXES[axis]}) (deg)")
    ax.set_ylabel(f"moment about {axis} (N·m)")
    if label or isinstance(result_or_arrays, (SimulationResult, BatchResult)):
        ax.legend(fontsize="small")
    return ax
