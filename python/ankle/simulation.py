"""Forward and prescribed-motion simulation with NumPy arrays in and out.

A run computes without the GIL; Ctrl-C stops it within 0.1 s (``KeyboardInterrupt``).
"""

from __future__ import annotations

import os
from collections import abc
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ankle
from .errors import InputError
from .progress import Progress, watch

__all__ = ["SimulationResult", "simulate", "prescribe", "Excitation"]

#: Excitations as an array ``(T, n_muscles)`` (batches: ``(N, T, n_muscles)``), or by muscle
#: name: ``{"tib_ant": 0.5, "soleus": ramp}`` with a number or a ``(T,)`` array per muscle
#: (batches also ``(N, T)``, and ``(N,)`` or ``(N, 1)``: one constant level per trajectory; a
#: 1-d array as long as ``t`` is read as a time course, so when N = T give ``(N, 1)``); the
#: muscles not named stay at 0.
Excitation = Union[ArrayLike, Mapping[str, ArrayLike]]


class _Columns:
    """``data`` (rows × columns) under the names ``columns``; ``self[name]`` is one column.
    ``where`` starts the message of a missing name (e.g. the file)."""

    def __init__(self, columns: List[str], data: NDArray[np.float64], where: str = "") -> None:
        self.columns = list(columns)
        self.data = data
        self._where = where
        self._index = dict(zip(self.columns, range(len(self.columns))))

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        try:
            return self.data[:, self._index[name]]
        except KeyError:
            raise KeyError(f"{self._where}no column {name!r}; columns are {self.columns}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._index


class SimulationResult(_Columns):
    """Results at the requested times.

    ``data`` is a ``(n_times, n_columns)`` array; ``columns`` names its columns; ``r[name]`` is
    one column. Column families and units (anatomical axes: x dorsiflexion+, y inversion+,
    z adduction+):

    - ``time``: s
    - ``qa``, ``qs`` (ankle and subtalar joint angles), ``euler_x/y/z`` (foot XYZ Euler
      angles): rad; the same again in degrees: ``qa_deg``, ``qs_deg``, ``euler_x_deg``,
      ``euler_y_deg``, ``euler_z_deg`` (the columns of ``ankle simulate``'s result files)
    - ``qa_dot``, ``qs_dot``: rad/s
    - ``element_torque_ankle``, ``element_torque_subtalar`` (net joint torque of ligaments and
      muscles): N·m
    - ``element_moment_x/y/z`` (their net moment on the foot about the reference point): N·m
    - prescribed runs only: ``required_torque_ankle``, ``required_torque_subtalar``,
      ``required_moment_x/y/z`` (what the motion requires): N·m
    - ``<ligament>.force``: N (tension, >= 0)
    - ``<muscle>.tendon_force``: N
    - ``<muscle>.fiber_length``: m
    - ``<muscle>.activation``: 1 (dimensionless, in [0, 1])

    ``stats`` holds the solver statistics (counts, dimensionless): ``steps`` (attempted),
    ``accepted``, ``rejected``, ``rhs_evals``, ``jacobian_evals``, ``lu_decompositions``,
    ``newton_iterations``, ``newton_failures``. ``final_state`` is the state vector at the last
    time (layout of ``Model.state_names``: rad, rad/s, m for Maxwell branches and fibres, 1 for
    activations).

    >>> r = ankle.simulate(ankle.Model.default(), np.linspace(0, 0.1, 11))
    >>> r["qa"].shape
    (11,)
    """

    def __init__(
        self,
        columns: List[str],
        data: NDArray[np.float64],
        stats: Dict[str, int],
        final_state: NDArray[np.float64],
    ) -> None:
        super().__init__(columns, data)
        self.stats = stats
        self.final_state = final_state

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the table as ``ankle simulate -o path`` does: the angles repeated in degrees
        (``qa_deg``, ..., ``euler_z_deg``), CSV, or OpenSim Storage for ``.sto``/``.mot`` (for
        OpenSim's plotter), in shortest round-trip decimals, atomically.
        :func:`ankle.read_table` reads it back."""
        _ankle._save_result(os.fspath(path), self.columns, self.data)

    @property
    def time(self) -> NDArray[np.float64]:
        return self["time"]

    def to_pandas(self) -> Any:
        """The table as a pandas DataFrame indexed by time (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=self.columns).set_index("time")

    def __repr__(self) -> str:
        return f"SimulationResult({self.data.shape[0]} times × {len(self.columns)} columns, stats={self.stats})"


def _real_array(x: Optional[ArrayLike], name: str) -> Optional[NDArray[np.float64]]:
    """Any real array-like as a C-contiguous float64 array; InputError naming ``name``."""
    if x is None:
        return None
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:  # ragged nested lists
        raise InputError(f"input `{name}`: not an array of numbers ({e})") from None
    if a.dtype.kind not in "biuf":
        # Complex values would lose their imaginary part, strings and objects their meaning.
        raise InputError(f"input `{name}`: must hold real numbers, got dtype {a.dtype}")
    # order="C" keeps 0-d input 0-d (np.ascontiguousarray would make it 1-d).
    return np.asarray(a, dtype=np.float64, order="C")


def _times(t: ArrayLike) -> NDArray[np.float64]:
    """The output times ``t`` as a 1-d float64 array; ``None`` is an InputError saying what
    is accepted."""
    if t is None:
        raise InputError(
            "input `t`: required, got None; give the output times (s) as a 1-d array of "
            "increasing numbers, e.g. np.linspace(0, 1, 101)"
        )
    tt = _f64(t, 1, "time")
    assert tt is not None
    return tt


def _f64(x: Optional[ArrayLike], ndim: int, name: str = "array") -> Optional[NDArray[np.float64]]:
    """``_real_array``; with ``ndim`` 1 a number becomes one sample, and more than one axis is
    an error (as in the batches), since flattening (T, 2) would read as 2T samples."""
    a = _real_array(x, name)
    if a is None or ndim != 1:
        return a
    if a.ndim > 1:
        got = f"(shape {a.shape}), got {a.ndim} dimensions"
        raise InputError(f"input `{name}`: must be one-dimensional {got}")
    return a.reshape(-1)


def _excitation(
    model: _ankle.Model, excitation: Optional[Excitation], n_times: int, batch: bool = False
) -> Optional[ArrayLike]:
    """An :data:`Excitation` mapping as the array the core reads; anything else as it is."""
    if not isinstance(excitation, abc.Mapping):
        return excitation
    names = list(model.muscle_names)
    columns: Dict[int, NDArray[np.float64]] = {}
    for key, value in excitation.items():
        label = f'excitation["{key}"]'
        if key not in names:
            listed = ", ".join(names)
            raise InputError(f"input `{label}`: unknown muscle {key!r} (the model has {listed})")
        a = _real_array(value, label)
        assert a is not None
        # A batch's (N,) (N != T) or (N, 1): one level per trajectory, held over time.
        per_trajectory = batch and (
            (a.ndim == 1 and a.shape[0] != n_times) or (a.ndim == 2 and a.shape[1] == 1 != n_times)
        )
        if not per_trajectory and (
            a.ndim > (2 if batch else 1) or (a.ndim > 0 and a.shape[-1] != n_times)
        ):
            want = (
                "a number, (T,) over time, (N,) or (N, 1) one level per trajectory, or (N, T)"
                if batch
                else "a number or (T,) (for one level per trajectory use ankle.simulate_batch)"
            )
            got = f"has shape {a.shape}, expected {want} with T = {n_times}"
            raise InputError(f"input `{label}`: {got}")
        bad = ~np.isfinite(a) | (a < 0.0) | (a > 1.0)
        if bad.any():
            idx = np.unravel_index(int(np.flatnonzero(bad.ravel())[0]), a.shape)
            where = "".join(f"[{int(i)}]" for i in idx)
            raise InputError(f"input `{label}{where}`: must be in [0, 1] (got {a[idx]})")
        if per_trajectory:
            a = np.broadcast_to(a.reshape(-1, 1), (a.shape[0], n_times))
        columns[names.index(key)] = a
    try:
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in columns.values() if a.ndim))
    except ValueError:
        counts = sorted({a.shape[0] for a in columns.values() if a.ndim == 2})
        got = f"the muscles give different trajectory counts {counts}"
        raise InputError(f"input `excitation`: {got}") from None
    out = np.zeros(lead + (n_times, len(names)))
    for j, a in columns.items():
        out[..., j] = a
    return out


def _gravity(model: _ankle.Model, gravity: bool) -> _ankle.Model:
    """``model``, or a copy with gravity off for ``gravity=False``."""
    if not isinstance(gravity, (bool, np.bool_)):
        raise InputError(f"input `gravity`: must be True or False, got {gravity!r}")
    return model if gravity else model.without_gravity()


def _vec(x: Optional[Sequence[float]], name: str, n: Optional[int] = None) -> Optional[List[float]]:
    """A list of floats for the core; InputError (naming ``name``) for anything else."""
    if x is None:
        return None
    a = _f64(x, 2, name)
    assert a is not None
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "one-dimensional"
        raise InputError(f"input `{name}`: has shape {a.shape}, expected {want}")
    return a.tolist()  # Python floats, at C speed


def simulate(
    model: _ankle.Model,
    t: ArrayLike,
    excitation: Optional[Excitation] = None,
    moment: Optional[ArrayLike] = None,
    method: str = "implicit",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    initial_state: Optional[Sequence[float]] = None,
    q0: Optional[Sequence[float]] = None,
    equilibrium: bool = False,
    progress: Progress = None,
    gravity: bool = True,
) -> SimulationResult:
    """Forward simulation from ``t[0]`` to ``t[-1]``, reporting at every ``t``.

    ``excitation``: ``(len(t), n_muscles)`` in [0, 1] in ``model.muscle_names`` order, or by
    name, ``{"tib_ant": 0.5}`` (a number or a ``(len(t),)`` array per muscle, the others at 0);
    ``moment``: ``(len(t), 3)`` N·m on the foot (anatomical axes). Both are piecewise linear in
    time. The run starts at rest at joint angles ``q0`` (rad, default neutral), or at the
    angles where moments balance (``equilibrium=True``), or from a full ``initial_state``.
    ``method``: ``"implicit"`` (Radau IIA order 5), ``"rk45"`` (Dormand–Prince 5(4)) or
    ``"rk23"`` (Bogacki–Shampine 3(2), the cheapest at rtol 1e-2 to 1e-4); ``rtol``,
    ``atol``: integrator tolerances. Returns a :class:`SimulationResult` (its docstring lists
    every column and unit: angles rad, rates rad/s, moments N·m, tensions N, lengths m,
    activations 1; ``stats``: solver counts). ``progress``: ``True`` writes a progress line to
    stderr, a callable ``f(written, total)`` gets the output times written so far, at the start,
    every 0.1 s and at the end (an exception it raises stops the run as Ctrl-C does, and is
    raised). Ctrl-C stops the run at its next step and raises ``KeyboardInterrupt``. For many
    trajectories at once use :func:`ankle.simulate_batch`. ``gravity=False`` runs the model with
    gravity off (:meth:`ankle.Model.without_gravity`: the tissues alone, the foot's weight
    supported). The result's columns are those of ``ankle simulate``'s result files, the
    angles also in degrees (``euler_x_deg``, ...).

    >>> m = ankle.Model.default()
    >>> r = ankle.simulate(m, np.linspace(0, 1, 101), moment=np.tile([5.0, 0, 0], (101, 1)))
    >>> bool(r["euler_x"][-1] > 0)
    True
    """
    tt = _times(t)
    model = _gravity(model, gravity)
    exc = _f64(_excitation(model, excitation, tt.size), 2, "excitation")
    mom = _f64(moment, 2, "moment")
    x0, q = _vec(initial_state, "initial_state"), _vec(q0, "q0", 2)
    with watch(progress, "simulate", "output times") as cb:
        cols, data, stats, final = _ankle._simulate(
            model, tt, exc, mom, method, float(rtol), float(atol), x0, q, bool(equilibrium), cb
        )
    return SimulationResult(cols, data, stats, final)


def prescribe(
    model: _ankle.Model,
    t: ArrayLike,
    qa: Optional[ArrayLike] = None,
    qs: Optional[ArrayLike] = None,
    euler: Optional[ArrayLike] = None,
    excitation: Optional[Excitation] = None,
    method: str = "implicit",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    progress: Progress = None,
    gravity: bool = True,
) -> SimulationResult:
    """Prescribed motion: joint angles ``qa, qs`` (rad) or foot ``euler`` angles ``(len(t), 3)``
    (rad, through inverse kinematics) over ``t``; returns every element's tension and the
    moments the motion requires (``required_moment_*``, ``required_torque_*``). ``progress``,
    ``gravity`` and Ctrl-C as in :func:`simulate`.

    >>> m = ankle.Model.default(); t = np.linspace(0, 1, 51)
    >>> r = ankle.prescribe(m, t, qa=0.2 * t, qs=0.0 * t)
    >>> "required_moment_x" in r
    True
    """
    tt = _times(t)
    model = _gravity(model, gravity)
    if euler is not None:
        if qa is not None or qs is not None:
            raise InputError("input `euler`: give either qa and qs or euler, not both")
        eu = _f64(euler, 2, "euler")
        assert eu is not None
        qa_arr, qs_arr, _res = model.inverse_kinematics(eu)
    elif qa is None or qs is None:
        raise InputError("input `qa, qs`: give qa and qs (rad) or euler")
    else:
        qa_arr, qs_arr = qa, qs
    qa_f, qs_f = _f64(qa_arr, 1, "qa"), _f64(qs_arr, 1, "qs")
    assert qa_f is not None and qs_f is not None
    exc = _f64(_excitation(model, excitation, tt.size), 2, "excitation")
    with watch(progress, "prescribe", "output times") as cb:
        cols, data, stats, final = _ankle._prescribe(
            model, tt, qa_f, qs_f, exc, method, float(rtol), float(atol), cb
        )
    return SimulationResult(cols, data, stats, final)
