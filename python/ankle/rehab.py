"""Rehabilitation: assess a trajectory against ligament and robot limits, plan the largest
safe range (docs/rehab.md).

Limits default to the cited failure loads divided by a safety factor of 4 (Noyes et al. 1984:
daily activities load a ligament to about a quarter of its failure load). ``limits`` takes a
mapping of the limits-file format (``{"safety_factor": 4, "max_moment": 15, "ligaments":
{"ATaFL": {"force": 30}, "CFL": {"strain": 0.08}}}``) or a path to such a JSON file;
``injured={"ATaFL": 0.5}`` leaves a ligament that fraction of its strength.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ankle
from .errors import InputError
from .progress import Progress, watch
from .simulation import SimulationResult, _f64

__all__ = ["Assessment", "LigamentAssessment", "Plan", "assess", "plan"]

#: ``limits=``: a mapping in the limits-file format, a path to a limits file, or None.
LimitsLike = Union[None, Mapping[str, Any], str, "os.PathLike[str]"]


@dataclass(frozen=True)
class LigamentAssessment:
    """One ligament along a trajectory: peak tension (N) and strain (1) and their times (s),
    the fraction of its limit over time (1 = at the limit) and the intervals ``(start, end)``
    (s) where it is exceeded."""

    name: str
    force_limit: Optional[float]
    strain_limit: Optional[float]
    peak_force: float
    peak_force_time: float
    peak_strain: float
    peak_strain_time: float
    peak_fraction: float
    peak_fraction_time: float
    fraction: NDArray[np.float64]
    exceeded: List[Tuple[float, float]]


class Assessment:
    """A trajectory against its limits. ``ligaments``: a :class:`LigamentAssessment` per
    ligament (model order); ``moments``: peak |moment| per axis (N·m) and its times, the robot's
    limit and its exceedances, or None when no moments are known; ``passes``: every limit
    holds; ``margin``: 1 − the largest fraction of a limit; ``worst``: what comes closest."""

    def __init__(self, raw: Dict[str, Any]) -> None:
        self.time: NDArray[np.float64] = raw["time"]
        self.ligaments = [LigamentAssessment(**x) for x in raw["ligaments"]]
        self.moments: Optional[Dict[str, Any]] = raw["moments"]
        self.passes: bool = raw["passes"]
        self.worst: str = raw["worst"]
        self.margin: float = 1.0 - raw["worst_fraction"]

    def __getitem__(self, name: str) -> LigamentAssessment:
        for x in self.ligaments:
            if x.name == name:
                return x
        raise KeyError(f"no ligament {name!r}; ligaments are {[x.name for x in self.ligaments]}")

    def plot(self, ax: Any = None) -> Any:
        """Margin (1 − fraction of the limit) over time per ligament; below 0 a limit is
        exceeded (needs matplotlib). Returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(9, 5))
        for x in self.ligaments:
            ax.plot(self.time, 1.0 - x.fraction, label=x.name)
        if self.moments is not None and self.moments["limit"] is not None:
            ax.plot(self.time, 1.0 - self.moments["fraction"], "--", label="moment")
        ax.axhline(0.0, color="k", lw=1, ls=":")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("margin (1 − fraction of limit)")
        ax.set_title(f"margin {self.margin:+.3f} (worst: {self.worst})")
        ax.legend(fontsize=7, ncol=2)
        return ax

    def __repr__(self) -> str:
        verdict = "passes" if self.passes else "exceeds a limit"
        return f"Assessment({verdict}, margin {self.margin:+.3f}, worst {self.worst})"


def _limits_text(limits: LimitsLike) -> Optional[str]:
    if limits is None:
        return None
    if isinstance(limits, Mapping):
        return json.dumps(dict(limits))
    if isinstance(limits, (str, os.PathLike)):
        with open(os.fspath(limits), encoding="utf-8") as f:
            return f.read()
    raise InputError(f"input `limits`: expected a mapping or a path, got {type(limits).__name__}")


def _injured(injured: Optional[Mapping[str, float]]) -> Optional[List[Tuple[str, float]]]:
    if injured is None:
        return None
    if not isinstance(injured, Mapping):
        raise InputError("input `injured`: expected a mapping {name: remaining fraction}")
    return [(str(k), float(v)) for k, v in injured.items()]


def assess(
    model: _ankle.Model,
    trajectory: SimulationResult,
    limits: LimitsLike = None,
    injured: Optional[Mapping[str, float]] = None,
    max_moment: Optional[float] = None,
    moment: Optional[ArrayLike] = None,
) -> Assessment:
    """Assess a run (:func:`ankle.prescribe`: a candidate foot motion; :func:`ankle.simulate`:
    robot moments) against ligament limits and the robot's ``max_moment`` (N·m per axis).
    The moments assessed are ``moment`` (``(n_times, 3)``, N·m, what a forward run applied)
    when given, else the prescribed run's required moments.

    >>> m = ankle.Model.default()
    >>> t = np.linspace(0, 2, 41)
    >>> r = ankle.prescribe(m, t, qa=np.radians(-10 * np.sin(np.pi * t / 2)), qs=0 * t)
    >>> ankle.assess(m, r).passes
    True
    """
    if not isinstance(trajectory, SimulationResult):
        got = type(trajectory).__name__
        raise InputError(f"input `trajectory`: expected a SimulationResult, got {got}")
    mom = _f64(moment, 2, "moment")
    if mom is not None and mom.ndim != 2:
        raise InputError(f"input `moment`: has shape {mom.shape}, expected (n_times, 3)")
    mm = None if max_moment is None else float(max_moment)
    raw = _ankle._assess(
        model,
        list(trajectory.columns),
        np.ascontiguousarray(trajectory.data, dtype=np.float64),
        mom,
        _limits_text(limits),
        _injured(injured),
        mm,
    )
    return Assessment(raw)


class Plan:
    """A planned rosette: ``time`` (s), ``qa``, ``qs`` (rad) of the trajectory, per direction
    its amplitude, what limits it and the reached against the physiological range (deg), and
    the trajectory's :class:`Assessment`."""

    def __init__(self, raw: Dict[str, Any]) -> None:
        self.time: NDArray[np.float64] = raw["time"]
        self.qa: NDArray[np.float64] = raw["qa"]
        self.qs: NDArray[np.float64] = raw["qs"]
        self.directions: List[Dict[str, Any]] = raw["directions"]
        self.assessment = Assessment(raw["assessment"])

    def amplitude(self, direction: str) -> float:
        """The amplitude (deg) planned in ``direction`` (e.g. ``"pf+inv"``)."""
        for d in self.directions:
            if d["direction"] == direction:
                return float(d["amplitude_deg"])
        raise KeyError(f"no direction {direction!r} in the plan")

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the trajectory as ``ankle plan -o`` does (CSV: time, qa, qs in rad, full
        precision); ``ankle assess`` and ``ankle simulate`` read it."""
        rows = "".join(f"{t!r},{a!r},{s!r}\n" for t, a, s in zip(self.time.tolist(), self.qa.tolist(), self.qs.tolist()))
        with open(os.fspath(path), "w", encoding="utf-8") as f:
            f.write("time,qa,qs\n" + rows)

    def plot(self, model: _ankle.Model, ax: Any = None) -> Any:
        """The planned path against the physiological range in the foot's inversion-flexion
        plane (deg; needs matplotlib). Returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 6))
        e = np.degrees(model.euler_xyz(self.qa, self.qs))
        ax.plot(e[:, 1], e[:, 0], label="planned")
        a = np.linspace(0, 2 * np.pi, 97)
        c, s = np.cos(a), np.sin(a)
        ax.plot(c * np.where(c > 0, 35, 15), s * np.where(s > 0, 20, 50), "--", label="physiological")
        ax.set_xlabel("inversion + / eversion − (deg)")
        ax.set_ylabel("dorsiflexion + / plantarflexion − (deg)")
        ax.set_aspect("equal")
        ax.legend()
        return ax

    def __repr__(self) -> str:
        amps = ", ".join(f"{d['direction']} {d['amplitude_deg']:.1f}°" for d in self.directions)
        return f"Plan({amps}; {self.time[-1]:.1f} s)"


def plan(
    model: _ankle.Model,
    directions: Sequence[str] = ("df", "pf", "inv", "ev"),
    limits: LimitsLike = None,
    injured: Optional[Mapping[str, float]] = None,
    max_moment: Optional[float] = None,
    speed: float = 20.0,
    max_range_deg: float = 60.0,
    tolerance_deg: float = 0.25,
    dt: float = 0.02,
    progress: Progress = None,
) -> Plan:
    """The largest-range rosette of out-and-back petals (one per direction: ``df``, ``pf``,
    ``inv``, ``ev``, ``df+inv``, ``df+ev``, ``pf+inv``, ``pf+ev``) at peak ``speed`` (deg/s)
    that keeps every limit, as ``ankle plan`` finds it. ``progress``: ``True`` or ``f(trial
    runs done, total)``.

    >>> p = ankle.plan(ankle.Model.default(), ["df"], tolerance_deg=2.0)
    >>> ankle.assess(ankle.Model.default(), ankle.prescribe(ankle.Model.default(), p.time, qa=p.qa, qs=p.qs)).passes
    True
    """
    if isinstance(directions, str):
        directions = directions.split(",")
    mm = None if max_moment is None else float(max_moment)
    with watch(progress, "plan", "trial runs") as cb:
        raw = _ankle._plan(
            model,
            [str(d) for d in directions],
            float(speed),
            float(max_range_deg),
            float(tolerance_deg),
            float(dt),
            _limits_text(limits),
            _injured(injured),
            mm,
            cb,
        )
    return Plan(raw)
