"""Batches over a ``dask.distributed`` cluster (optional extra: ``pip install ankle[dask]``).

The batch is split into chunks of ``chunk_size`` trajectories; each chunk runs as one task
(:func:`ankle.simulate_batch` on a worker, the model shipped pickled once to every worker) and
the chunks are reassembled in order. The result is the same :class:`ankle.BatchResult` the
local call returns, bit for bit: every trajectory is computed independently and
deterministically.

>>> from dask.distributed import Client, LocalCluster          # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))   # doctest: +SKIP
>>> r = ankle.dask.simulate_batch(client, ankle.Model.default(), t, moment=mom,
...                               chunk_size=100)              # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ankle
from . import batch as _batch
from .batch import BatchResult
from .errors import InputError
from .simulation import Excitation, _excitation, _real_array

__all__ = ["simulate_batch", "prescribe_batch"]


def _per_trajectory(
    arrays: Dict[str, Tuple[Optional[NDArray[np.float64]], int]], n: Optional[int]
) -> Tuple[int, Dict[str, bool]]:
    """Which arrays carry a trajectory axis (ndim == the per-trajectory ndim) and the batch size."""
    per: Dict[str, bool] = {}
    found: Optional[Tuple[str, int]] = ("n", n) if n is not None else None
    for name, (a, ndim) in arrays.items():
        per[name] = a is not None and a.ndim == ndim
        if per[name]:
            assert a is not None
            k = a.shape[0]
            if found is None:
                found = (name, k)
            elif found[1] != k:
                raise InputError(
                    f"input `{name}`: has {k} trajectories (leading axis) but {found[0]} "
                    f"{'is' if found[0] == 'n' else 'has'} {found[1]}"
                )
    if found is None:
        raise InputError(
            "input `n`: cannot tell the number of trajectories: no argument has a trajectory "
            "axis; give n"
        )
    return found[1], per


def _check_values(name: str, a: NDArray[np.float64], unit_range: bool) -> None:
    """Finite (and in [0, 1]) with the same messages, global indices, as the local call."""
    bad = ~np.isfinite(a)
    what = "not finite"
    if not bad.any() and unit_range:
        bad = (a < 0.0) | (a > 1.0)
        what = "must be in [0, 1]"
    if bad.any():
        idx = np.unravel_index(int(np.flatnonzero(bad.ravel())[0]), a.shape)
        v = a[idx]
        label = ", ".join(str(int(i)) for i in idx)
        raise InputError(f"input `{name}[{label}]`: {what} (got {v})")


def _by_name(
    model: _ankle.Model, excitation: Optional[Excitation], t: ArrayLike
) -> Optional[ArrayLike]:
    """Excitations given by muscle name as the array the chunks are cut from."""
    return _excitation(model, excitation, _batch._times(t).size, batch=True)


def _run(
    client: Any,
    kind: str,
    model: _ankle.Model,
    t: ArrayLike,
    arrays: Dict[str, Tuple[Optional[ArrayLike], int]],
    variants: Optional[Mapping[str, ArrayLike]],
    n: Optional[int],
    chunk_size: int,
    options: Dict[str, Any],
) -> BatchResult:
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise InputError(f"input `chunk_size`: must be a positive integer, got {chunk_size!r}")
    local = _batch.simulate_batch if kind == "simulate" else _batch.prescribe_batch
    arr = {k: (_real_array(a, k), nd) for k, (a, nd) in arrays.items()}
    var = _batch._variants(variants) or {}
    all_arrays: Dict[str, Tuple[Optional[NDArray[np.float64]], int]] = dict(arr)
    for k, fv in var.items():
        all_arrays[f'variants["{k}"]'] = (fv, 1)
    n_total, per = _per_trajectory(all_arrays, _batch._count(n, "n"))

    # Validate everything here, before any task is sent: shapes, options and variant paths by
    # the local call on zero trajectories, values with NumPy (global indices in messages).
    def pick(lo: int, hi: int) -> Tuple[Dict[str, Any], Dict[str, Any]]:
        a = {k: (v[lo:hi] if per[k] and v is not None else v) for k, (v, _) in arr.items()}
        vv = {k: (v[lo:hi] if per[f'variants["{k}"]'] else v) for k, v in var.items()}
        return a, vv

    a0, v0 = pick(0, 0)
    local(model, t, **a0, variants=v0 or None, n=0, **options)
    for k, (av, _) in arr.items():
        if av is not None and per[k]:
            _check_values(k, av, unit_range=(k == "excitation"))
    for k, v in var.items():
        if per[f'variants["{k}"]']:
            _check_values(f'variants["{k}"]', v, unit_range=False)

    model_f = client.scatter(model, broadcast=True)
    tt = _batch._times(t)
    futures = []
    starts = list(range(0, n_total, chunk_size))
    for lo in starts:
        hi = min(lo + chunk_size, n_total)
        a, vv = pick(lo, hi)
        futures.append(
            client.submit(
                local, model_f, tt, **a, variants=vv or None, n=hi - lo, pure=False, **options
            )
        )
    parts: List[BatchResult] = client.gather(futures)
    if not parts:
        return local(model, t, **a0, variants=v0 or None, n=0, **options)
    errors: Dict[int, str] = {}
    for lo, p in zip(starts, parts):
        errors.update({lo + i: m for i, m in p.errors.items()})
    return BatchResult(
        parts[0].columns,
        np.concatenate([p.data for p in parts], axis=0),
        np.concatenate([p.status for p in parts]),
        errors,
        {k: np.concatenate([p.stats[k] for p in parts]) for k in parts[0].stats},
        np.concatenate([p.final_state for p in parts], axis=0),
        tt,
    )


def simulate_batch(
    client: Any,
    model: _ankle.Model,
    t: ArrayLike,
    excitation: Optional[Excitation] = None,
    moment: Optional[ArrayLike] = None,
    *,
    q0: Optional[ArrayLike] = None,
    variants: Optional[Mapping[str, ArrayLike]] = None,
    n: Optional[int] = None,
    chunk_size: int = 256,
    threads: Optional[int] = 1,
    method: str = "implicit",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    max_steps: Optional[int] = None,
    gravity: bool = True,
) -> BatchResult:
    """:func:`ankle.simulate_batch` in chunks of ``chunk_size`` trajectories over ``client``
    (a ``dask.distributed.Client``). Arguments as the local call; ``threads`` is the thread
    count of each task (default 1: dask runs one task per worker thread). Arguments are
    validated here before any task is submitted.

    >>> r = ankle.dask.simulate_batch(client, m, t, moment=mom, chunk_size=64)  # doctest: +SKIP
    >>> np.array_equal(r.data, ankle.simulate_batch(m, t, moment=mom).data)     # doctest: +SKIP
    True
    """
    return _run(
        client,
        "simulate",
        model,
        t,
        {"excitation": (_by_name(model, excitation, t), 3), "moment": (moment, 3), "q0": (q0, 2)},
        variants,
        n,
        chunk_size,
        dict(threads=threads, method=method, rtol=rtol, atol=atol, max_steps=max_steps,
             gravity=gravity),
    )


def prescribe_batch(
    client: Any,
    model: _ankle.Model,
    t: ArrayLike,
    qa: Optional[ArrayLike] = None,
    qs: Optional[ArrayLike] = None,
    euler: Optional[ArrayLike] = None,
    excitation: Optional[Excitation] = None,
    *,
    variants: Optional[Mapping[str, ArrayLike]] = None,
    n: Optional[int] = None,
    chunk_size: int = 256,
    threads: Optional[int] = 1,
    method: str = "implicit",
    rtol: float = 1e-6,
    atol: float = 1e-8,
    max_steps: Optional[int] = None,
    gravity: bool = True,
) -> BatchResult:
    """:func:`ankle.prescribe_batch` in chunks over ``client``; see :func:`simulate_batch`.

    >>> r = ankle.dask.prescribe_batch(client, m, t, qa=qa, qs=0 * t)  # doctest: +SKIP
    """
    return _run(
        client,
        "prescribe",
        model,
        t,
        {
            "qa": (qa, 2),
            "qs": (qs, 2),
            "euler": (euler, 3),
            "excitation": (_by_name(model, excitation, t), 3),
        },
        variants,
        n,
        chunk_size,
        dict(threads=threads, method=method, rtol=rtol, atol=atol, max_steps=max_steps,
             gravity=gravity),
    )
