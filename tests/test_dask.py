"""Batches over a real dask.distributed cluster equal the local batch bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

import ankle

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


def test_dask_batch_equals_local(client, model):
    t = np.linspace(0.0, 0.2, 21)
    n = 23
    rng = np.random.default_rng(1)
    mom = np.zeros((n, len(t), 3))
    mom[:, :, 0] = rng.uniform(-4.0, 4.0, size=(n, 1))
    mom[5, :, 0] = 1e6  # one failure (runs out of steps) to check status and errors reassemble
    variants = {"ligaments.*.elastic_a": rng.uniform(0.5, 2.0, size=n), "gravity": 1.0}
    kw = dict(moment=mom, variants=variants, method="rk45", max_steps=3000)
    local = ankle.simulate_batch(model, t, **kw)
    remote = ankle.dask.simulate_batch(client, model, t, chunk_size=5, **kw)
    assert remote.data.shape == local.data.shape
    assert np.array_equal(remote.data, local.data, equal_nan=True)
    assert np.array_equal(remote.status, local.status)
    assert remote.status[5] != 0 and remote.errors.keys() == local.errors.keys() == {5}
    assert remote.errors == local.errors
    assert np.array_equal(remote.final_state, local.final_state, equal_nan=True)
    for k in local.stats:
        assert np.array_equal(remote.stats[k], local.stats[k]), k
    assert remote.columns == local.columns


def test_dask_prescribe_equals_local(client, model):
    t = np.linspace(0.0, 0.4, 21)
    qa = np.radians([2.0, 4.0, 6.0, 8.0, 10.0])[:, None] * t
    local = ankle.prescribe_batch(model, t, qa=qa, qs=0 * t, method="rk45")
    remote = ankle.dask.prescribe_batch(client, model, t, qa=qa, qs=0 * t, method="rk45",
                                        chunk_size=2)
    assert np.array_equal(remote.data, local.data) and np.array_equal(remote.status, local.status)


def test_dask_excitation_by_name_equals_local(client, model):
    t = np.linspace(0.0, 0.2, 21)
    by_name = {"tib_ant": np.array([0.1, 0.3, 0.5, 0.7])[:, None] * np.ones(len(t))}
    local = ankle.simulate_batch(model, t, excitation=by_name, method="rk45")
    remote = ankle.dask.simulate_batch(client, model, t, excitation=by_name, method="rk45",
                                       chunk_size=3)
    assert remote.data.shape[0] == 4 and np.array_equal(remote.data, local.data)


def test_dask_validates_before_submitting(client, model):
    t = np.linspace(0.0, 0.2, 21)
    exc = np.zeros((6, len(t), len(model.muscle_names)))
    exc[4, 3, 2] = 1.5  # in the second chunk: the index must still be the global one
    with pytest.raises(ankle.InputError, match=r"excitation\[4, 3, 2\]"):
        ankle.dask.simulate_batch(client, model, t, exc, chunk_size=3)
    with pytest.raises(ankle.InputError, match="chunk_size"):
        ankle.dask.simulate_batch(client, model, t, n=2, chunk_size=0)
    with pytest.raises(ankle.InputError, match="unknown parameter path"):
        ankle.dask.simulate_batch(client, model, t, n=2, variants={"nope": 1.0})
    with pytest.raises(ankle.InputError, match="method"):
        ankle.dask.simulate_batch(client, model, t, n=2, method="nope")
    empty = ankle.dask.simulate_batch(client, model, t, n=0)
    assert empty.data.shape[0] == 0


def test_dask_takes_gravity_and_one_level_per_trajectory(client, model):
    """`gravity=False` and by-name (N,) excitations reach the chunks as in the local call."""
    t = np.linspace(0.0, 0.2, 21)
    levels = np.linspace(0.0, 1.0, 7)
    kw = dict(excitation={"tib_ant": levels}, gravity=False, method="rk45")
    local = ankle.simulate_batch(model, t, **kw)
    remote = ankle.dask.simulate_batch(client, model, t, chunk_size=3, **kw)
    assert np.array_equal(remote.data, local.data)
    assert not np.array_equal(local.data, ankle.simulate_batch(model, t, **{**kw, "gravity": True}).data)
