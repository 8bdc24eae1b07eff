"""Many trajectories in one call: parallel over trajectories in Rust, the GIL released.

Every argument is validated first (errors name the argument and the index, e.g.
``excitation[3, 17, 2]``); then the whole batch runs without the GIL on all cores (or a local
pool of ``threads``). The results are one contiguous ``(N, T, C)`` array. A trajectory that
fails (the integrator gives up, a parameter variant is invalid, an internal error) is reported
in :attr:`BatchResult.status` and :attr:`BatchResult.errors`, its rows NaN; the others are
returned.

>>> import numpy as np, ankle
>>> m = ankle.Model.default(); t = np.linspace(0, 0.2, 21)
>>> mom = np.zeros((4, 21, 3)); mom[:, :, 0] = [[1.0], [2.0], [3.0], [4.0]]
>>> r = ankle.simulate_batch(m, t, moment=mom, method="rk45")
>>> r.data.shape[:2], r.ok.all()
((4, 21), np.True_)

A long batch reports progress (``progress=True``: a line on stderr; or a callable
``f(finished, total)``, called every 0.1 s and at the end) and stops on Ctrl-C within 0.1 s:
the trajectories not yet started are skipped, the running ones stop at their next step, and
``KeyboardInterrupt`` is raised.
"""

from __future__ import annotations

import numbers
from typing import Any, Dict, Iterator, List, Mapping, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ankle
from .errors import InputError
from .progress import Progress, watch
from .simulation import Excitation, SimulationResult, _excitation, _gravity, _real_array

__all__ = [
    "BatchResult",
    "simulate_batch",
    "prescribe_batch",
    "STATUS_OK",
    "STATUS_INTEGRATION_ERROR",
    "STATUS_NUMERICAL_ERROR",
    "STATUS_INVALID",
    "STATUS_PANIC",
]

#: Trajectory finished.
STATUS_OK: int = _ankle.BATCH_OK
#: The integrator gave up (step-size underflow, too many steps, non-finite state).
STATUS_INTEGRATION_ERROR: int = _ankle.BATCH_INTEGRATION_ERROR
#: A numerical search failed (initial fibre equilibrium, inverse kinematics).
STATUS_NUMERICAL_ERROR: int = _ankle.BATCH_NUMERICAL_ERROR
#: The trajectory's parameters are invalid (e.g. a variant factor makes a value out of range).
STATUS_INVALID: int = _ankle.BATCH_INVALID
#: An internal error (a Rust panic) was caught; please report it.
STATUS_PANIC: int = _ankle.BATCH_PANIC

_STATUS_NAMES = {
    STATUS_OK: "ok",
    STATUS_INTEGRATION_ERROR: "integration error",
    STATUS_NUMERICAL_ERROR: "numerical error",
    STATUS_INVALID: "invalid",
    STATUS_PANIC: "internal error",
}


class BatchResult:
    """Results of ``N`` trajectories at the same ``T`` times.

    Attributes:

    - ``data``: ``(N, T, C)`` float64, C-contiguous; ``columns`` names the last axis, with the
      units of :class:`ankle.SimulationResult` (time s; qa, qs, euler_* rad; *_dot rad/s;
      torques and moments N·m in anatomical axes x dorsiflexion+, y inversion+, z adduction+;
      ``<ligament>.force`` and ``<muscle>.tendon_force`` N; ``<muscle>.fiber_length`` m;
      ``<muscle>.activation`` 1). Rows of failed trajectories are NaN.
    - ``status``: ``(N,)`` int8, ``0`` ok; otherwise one of ``STATUS_INTEGRATION_ERROR`` (1),
      ``STATUS_NUMERICAL_ERROR`` (2), ``STATUS_INVALID`` (3), ``STATUS_PANIC`` (4).
    - ``errors``: ``{trajectory index: message}`` for every failed trajectory.
    - ``stats``: solver statistics, ``{name: (N,) int64}`` (steps, accepted, rejected,
      rhs_evals, jacobian_evals, lu_decompositions, newton_iterations, newton_failures);
      zero for failed trajectories.
    - ``final_state``: ``(N, n_states)`` (NaN for failed trajectories).

    >>> r = ankle.simulate_batch(ankle.Model.default(), np.linspace(0, 0.1, 11), n=3)
    >>> r["qa"].shape, len(r)
    ((3, 11), 3)
    """

    def __init__(
        self,
        columns: List[str],
        data: NDArray[np.float64],
        status: NDArray[np.int8],
        errors: Mapping[int, str],
        stats: Mapping[str, NDArray[np.int64]],
        final_state: NDArray[np.float64],
        times: Optional[NDArray[np.float64]] = None,
    ) -> None:
        self.columns = list(columns)
        self.data = data
        self._times = None if times is None else np.asarray(times, dtype=np.float64)
        self.status = status
        self.errors: Dict[int, str] = {int(k): str(v) for k, v in errors.items()}
        self.stats: Dict[str, NDArray[np.int64]] = dict(stats)
        self.final_state = final_state
        self._index = dict(zip(self.columns, range(len(self.columns))))

    @property
    def ok(self) -> NDArray[np.bool_]:
        """``(N,)`` bool: which trajectories finished."""
        return self.status == STATUS_OK

    @property
    def time(self) -> NDArray[np.float64]:
        """The output times ``(T,)`` (s)."""
        return self._time()

    def _time(self) -> NDArray[np.float64]:
        if self._times is not None:
            return self._times
        good = np.flatnonzero(self.ok)
        if good.size == 0:
            return np.full(self.data.shape[1], np.nan)
        return self.data[good[0], :, 0]

    def __len__(self) -> int:
        return int(self.data.shape[0])

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """Column ``name`` of every trajectory, ``(N, T)``."""
        try:
            return self.data[:, :, self._index[name]]
        except KeyError:
            raise KeyError(f"no column {name!r}; columns are {self.columns}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def trajectory(self, i: int) -> SimulationResult:
        """Trajectory ``i`` as a :class:`SimulationResult` (a view of :attr:`data`)."""
        if not 0 <= i < len(self):
            raise IndexError(f"trajectory {i} out of range (N = {len(self)})")
        stats = {k: int(v[i]) for k, v in self.stats.items()}
        return SimulationResult(self.columns, self.data[i], stats, self.final_state[i])

    def __iter__(self) -> Iterator[SimulationResult]:
        return (self.trajectory(i) for i in range(len(self)))

    def raise_for_status(self) -> "BatchResult":
        """Raise if any trajectory failed, else return ``self`` (for chaining).

        The exception class follows the first failure's status (:class:`ankle.IntegrationError`,
        :class:`ankle.NumericalError`, :class:`ankle.InputError`, or :class:`ankle.AnkleError`
        for an internal error); the message lists the first failures.
        """
        if not self.errors:
            return self
        from . import errors as E

        first = sorted(self.errors)
        cls = {
            STATUS_INTEGRATION_ERROR: E.IntegrationError,
            STATUS_NUMERICAL_ERROR: E.NumericalError,
            STATUS_INVALID: E.InputError,
        }.get(int(self.status[first[0]]), E.AnkleError)
        shown = "; ".join(f"[{i}] {self.errors[i]}" for i in first[:3])
        more = f" (and {len(first) - 3} more)" if len(first) > 3 else ""
        raise cls(f"{len(first)} of {len(self)} trajectories failed: {shown}{more}")

    def to_pandas(self) -> Any:
        """Long table: a DataFrame indexed by (trajectory, time) with one column per quantity
        and a ``status`` column (needs pandas)."""
        import pandas as pd

        n, t, c = self.data.shape
        flat = self.data.reshape(n * t, c)
        df = pd.DataFrame(flat[:, 1:], columns=self.columns[1:])
        df.insert(0, "status", np.repeat(self.status, t))
        idx = pd.MultiIndex.from_arrays(
            [np.repeat(np.arange(n), t), np.tile(self._time(), n)], names=["trajectory", "time"]
        )
        df.index = idx
        return df

    def __repr__(self) -> str:
        n, t, c = self.data.shape
        bad = len(self) - int(self.ok.sum())
        return f"BatchResult({n} trajectories × {t} times × {c} columns, {bad} failed)"


# ------------------------------------------------------------------------------ validation
def _times(t: ArrayLike) -> NDArray[np.float64]:
    a = _real_array(t, "t")
    if a is None:
        raise InputError("input `t`: the output times are required")
    return a


def _threads(threads: Optional[int]) -> Optional[int]:
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral):
        raise InputError(f"input `threads`: must be a positive integer or None, got {threads!r}")
    if threads < 1:
        raise InputError(f"input `threads`: must be at least 1 (or None: all cores), got {threads}")
    return int(threads)


def _count(n: Optional[int], name: str) -> Optional[int]:
    if n is None:
        return None
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 0:
        raise InputError(f"input `{name}`: must be a non-negative integer, got {n!r}")
    return int(n)


def _method(method: str) -> str:
    if not isinstance(method, str):
        raise InputError(f"input `method`: must be 'implicit', 'rk45' or 'rk23', got {method!r}")
    return method


def _variants(variants: Optional[Mapping[str, ArrayLike]]) -> Optional[Dict[str, NDArray[np.float64]]]:
    if variants is None:
        return None
    if not isinstance(variants, Mapping):
        raise InputError("input `variants`: must be a mapping {parameter path: factors}")
    out: Dict[str, NDArray[np.float64]] = {}
    for k, v in variants.items():
        if not isinstance(k, str):
            raise InputError(f"input `variants`: keys must be parameter paths (str), got {k!r}")
        a = _real_array(v, f'variants["{k}"]')
        assert a is not None
        out[k] = a
    return out


def _tol(x: float, name: str) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        raise InputError(f"input `{name}`: must be a number, got {x!r}") from None


def _wrap(d: Dict[str, Any], times: Optional[NDArray[np.float64]] = None) -> BatchResult:
    return BatchResult(
        d["columns"], d["data"], d["status"], d["errors"], d["stats"], d["final_state"], times
    )


# ------------------------------------------------------------------------------ entry points
def simulate_batch(
    model: _ankle.Model,
    t: ArrayLike,
    excitation: Optional[Excitation] = None,
    moment: Optional[ArrayLike] = None,
    *,
    q0: Optional[ArrayLike] = None,
    variants: Optional[Mapping[str, ArrayLike]] = None,
    n: Optional[int] = None,
    threads: Optional[int] = None,
    method: str = "implicit",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    max_steps: Optional[int] = None,
    progress: Progress = None,
    gravity: bool = True,
) -> BatchResult:
    """Forward simulations of ``N`` trajectories over the same times ``t`` (s), in parallel.

    Each trajectory is exactly what :func:`ankle.simulate` computes for the same inputs (bit for
    bit, whatever ``threads``). Per-trajectory arguments carry a leading axis of length ``N``;
    without it, one value is shared by every trajectory:

    - ``excitation``: ``(N, T, n_muscles)`` or ``(T, n_muscles)``, in [0, 1], or by muscle name,
      ``{"tib_ant": a}`` with ``a`` a number, ``(T,)`` (a time course), ``(N,)`` or ``(N, 1)``
      (one constant level per trajectory; when N = T a 1-d array reads as a time course, so
      give ``(N, 1)``) or ``(N, T)`` (the others at 0);
    - ``moment``: ``(N, T, 3)`` or ``(T, 3)``, N·m on the foot (anatomical axes);
    - ``q0``: ``(N, 2)`` or ``(2,)``, initial joint angles (rad; at rest, default neutral);
    - ``variants``: ``{parameter path: factors (N,) or a number}`` scaling model parameters per
      trajectory (a parameter sweep without building N models): ``"gravity"``,
      ``"bodies.<talus|foot|*>.<mass|inertia>"``, ``"ligaments.<name>.<field>"``,
      ``"muscles.<name>.<field>"``; ``*`` in a name matches any characters
      (``"ligaments.*.elastic_a"``, ``"muscles.*_gas.max_isometric_force"``);
    - ``n``: the number of trajectories when no argument has a trajectory axis.

    ``gravity=False`` runs every trajectory with gravity off (as :func:`ankle.simulate`).
    ``threads``: ``None`` uses every core, ``k`` a local pool of ``k`` threads. ``method``:
    ``"implicit"`` (Radau IIA), ``"rk45"`` or ``"rk23"``; ``rtol``, ``atol``: tolerances; ``max_steps``:
    the integrator's step limit per trajectory. ``progress``: ``True`` writes a progress line
    to stderr, a callable ``f(finished, total)`` is called at the start, every 0.1 s and at the
    end (an exception it raises stops the batch as Ctrl-C does, and is raised). Invalid
    arguments raise :class:`ankle.InputError` before anything runs; failures of single
    trajectories are reported in the result's ``status`` and ``errors``. Ctrl-C stops the
    batch within 0.1 s (running trajectories at their next step) and raises
    ``KeyboardInterrupt``.

    >>> m = ankle.Model.default(); t = np.linspace(0, 0.5, 51)
    >>> r = ankle.simulate_batch(m, t, moment=np.tile([2.0, 0, 0], (51, 1)),
    ...                          variants={"ligaments.*.elastic_a": [0.5, 1.0, 2.0]})
    >>> r["euler_x"].shape, r.status.tolist()
    ((3, 51), [0, 0, 0])
    """
    tt = _times(t)
    model = _gravity(model, gravity)
    with watch(progress, "simulate_batch", "trajectories") as cb:
        d = _ankle._simulate_batch(
            model,
            tt,
            _real_array(_excitation(model, excitation, tt.size, batch=True), "excitation"),
            _real_array(moment, "moment"),
            _real_array(q0, "q0"),
            _variants(variants),
            _count(n, "n"),
            _threads(threads),
            _method(method),
            _tol(rtol, "rtol"),
            _tol(atol, "atol"),
            _count(max_steps, "max_steps"),
            cb,
        )
    return _wrap(d, tt)


def prescribe_batch(
    model: _ankle.Model,
    t: ArrayLike,
    qa: Optional[ArrayLike] = None,
    qs: Optional[ArrayLike] = None,
    euler: Optional[ArrayLike] = None,
    excitation: Optional[Excitation] = None,
    *,
    variants: Optional[Mapping[str, ArrayLike]] = None,
    n: Optional[int] = None,
    threads: Optional[int] = None,
    method: str = "implicit",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    max_steps: Optional[int] = None,
    progress: Progress = None,
    gravity: bool = True,
) -> BatchResult:
    """Prescribed motions of ``N`` trajectories over the same times ``t`` (s), in parallel.

    Give joint angles ``qa`` and ``qs`` (rad), each ``(N, T)`` or ``(T,)``, or foot Euler angles
    ``euler`` ``(N, T, 3)`` or ``(T, 3)`` (rad, XYZ anatomical; inverse kinematics point by
    point, as :func:`ankle.prescribe`). ``excitation``, ``variants``, ``n``, ``threads``,
    ``method``, ``rtol``, ``atol``, ``max_steps``, ``progress``, ``gravity`` as in
    :func:`simulate_batch`.
    The columns add the required joint torques and moments (``required_torque_*``,
    ``required_moment_*``, N·m).
    Each trajectory equals :func:`ankle.prescribe` on the same inputs bit for bit.

    >>> m = ankle.Model.default(); t = np.linspace(0, 1, 51)
    >>> qa = np.radians([5.0, 10.0, 15.0])[:, None] * t        # three ramps, (3, 51)
    >>> r = ankle.prescribe_batch(m, t, qa=qa, qs=0.0 * t)
    >>> r["required_moment_x"].shape
    (3, 51)
    """
    if euler is not None and (qa is not None or qs is not None):
        raise InputError("input `euler`: give either qa and qs or euler, not both")
    if euler is None and (qa is None or qs is None):
        raise InputError("input `qa, qs`: give qa and qs (rad) or euler")
    tt = _times(t)
    model = _gravity(model, gravity)
    with watch(progress, "prescribe_batch", "trajectories") as cb:
        d = _ankle._prescribe_batch(
            model,
            tt,
            _real_array(qa, "qa"),
            _real_array(qs, "qs"),
            _real_array(euler, "euler"),
            _real_array(_excitation(model, excitation, tt.size, batch=True), "excitation"),
            _variants(variants),
            _count(n, "n"),
            _threads(threads),
            _method(method),
            _tol(rtol, "rtol"),
            _tol(atol, "atol"),
            _count(max_steps, "max_steps"),
            cb,
        )
    return _wrap(d, tt)
