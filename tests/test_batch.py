"""Batches: shapes and dtypes, argument errors, GIL release, progress and Ctrl-C, equality
with serial runs, per-trajectory failures (integration, invalid variant, panic), parameter
sweeps."""
from __future__ import annotations

import json
import pickle
import threading
import time

import numpy as np
import pytest

import ankle
from ankle.batch import (
    STATUS_INTEGRATION_ERROR,
    STATUS_INVALID,
    STATUS_OK,
    STATUS_PANIC,
)

T = np.linspace(0.0, 0.2, 21)
NT = len(T)


@pytest.fixture(scope="module")
def nm(model):
    return len(model.muscle_names)


@pytest.fixture(scope="module")
def inputs3(model, nm):
    """Four trajectories of distinct excitations, moments and initial angles."""
    rng = np.random.default_rng(0)
    exc = rng.uniform(0.0, 0.3, size=(4, NT, nm))
    mom = np.zeros((4, NT, 3))
    mom[:, :, 0] = np.array([-3.0, 0.0, 2.0, 4.0])[:, None]
    mom[:, :, 1] = np.linspace(0.0, 2.0, NT)[None, :]
    q0 = np.array([[0.0, 0.0], [0.1, 0.0], [-0.1, 0.05], [0.05, -0.05]])
    return exc, mom, q0


# ------------------------------------------------------------------------------ shapes
def test_shapes_and_dtypes(model, inputs3):
    exc, mom, q0 = inputs3
    r = ankle.simulate_batch(model, T, exc, mom, q0=q0, method="rk45")
    single = ankle.simulate(model, T, method="rk45")
    assert isinstance(r, ankle.BatchResult)
    assert r.data.shape == (4, NT, len(single.columns))
    assert r.data.dtype == np.float64 and r.data.flags["C_CONTIGUOUS"]
    assert r.columns == single.columns
    assert r.status.dtype == np.int8 and r.status.shape == (4,)
    assert r.ok.all() and r.errors == {}
    assert r.final_state.shape == (4, model.n_states)
    for k in ("steps", "accepted", "rejected", "rhs_evals", "jacobian_evals", "lu_decompositions",
              "newton_iterations", "newton_failures"):
        assert r.stats[k].shape == (4,) and r.stats[k].dtype == np.int64
    assert (r.stats["steps"] > 0).all()
    assert r["qa"].shape == (4, NT)
    np.testing.assert_array_equal(r.time, T)
    assert "qa" in r and "nope" not in r
    with pytest.raises(KeyError, match="nope"):
        r["nope"]
    assert len(r) == 4 and "4 trajectories" in repr(r)
    tr = r.trajectory(2)
    assert isinstance(tr, ankle.SimulationResult)
    np.testing.assert_array_equal(tr.data, r.data[2])
    assert tr.stats["steps"] == r.stats["steps"][2]
    assert [x.data.shape for x in r] == [(NT, len(r.columns))] * 4
    with pytest.raises(IndexError):
        r.trajectory(4)


def test_zero_trajectories(model):
    r = ankle.simulate_batch(model, T, n=0)
    assert r.data.shape[0] == 0 and r.status.shape == (0,) and len(r) == 0


def test_any_real_dtype_is_accepted(model):
    mom = np.zeros((2, NT, 3), dtype=np.int32)
    mom[1, :, 0] = 3
    a = ankle.simulate_batch(model, T, moment=mom, method="rk45")
    b = ankle.simulate_batch(model, T, moment=mom.astype(np.float64), method="rk45")
    c = ankle.simulate_batch(model, list(T), moment=mom.tolist(), method="rk45")
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.data, c.data)
    # non-contiguous views are fine too
    big = np.zeros((4, NT, 6))
    big[:, :, 0] = 1.0
    d = ankle.simulate_batch(model, T, moment=big[::2, :, ::2], method="rk45")
    e = ankle.simulate_batch(model, T, moment=np.ascontiguousarray(big[::2, :, ::2]), method="rk45")
    np.testing.assert_array_equal(d.data, e.data)


def test_shared_inputs_broadcast(model, nm):
    exc = np.full((NT, nm), 0.1)
    a = ankle.simulate_batch(model, T, excitation=exc, n=3, method="rk45")
    b = ankle.simulate_batch(model, T, excitation=np.broadcast_to(exc, (3, NT, nm)), method="rk45")
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.data[0], a.data[2])


# ------------------------------------------------------------------------------ errors
def _err(match, *args, fn=ankle.simulate_batch, exc=ankle.InputError, **kw):
    with pytest.raises(exc, match=match):
        fn(*args, **kw)


def test_errors_t(model):
    _err(r"input `t`: must be one-dimensional", model, T[None, :], n=1)
    _err(r"input `t`: needs at least 1", model, np.array([]), n=1)
    _err(r"input `t\[3\]`: not finite", model, np.where(np.arange(NT) == 3, np.nan, T), n=1)
    _err(r"input `t\[5\]`: times must increase", model, np.where(np.arange(NT) == 5, 0.0, T), n=1)
    _err(r"input `t`: must hold real numbers", model, T.astype(complex), n=1)
    _err(r"input `t`: not an array of numbers", model, [[0.0, 1.0], [2.0]], n=1)


def test_errors_excitation(model, nm):
    ok = np.zeros((3, NT, nm))
    _err(r"input `excitation`: has 1 dimensions", model, T, np.zeros(nm))
    _err(r"input `excitation`: has 4 dimensions", model, T, ok[None])
    _err(r"input `excitation`: has shape \(3, 20, %d\)" % nm, model, T, ok[:, :-1])
    _err(r"input `excitation`: has shape \(3, 21, %d\)" % (nm - 1), model, T, ok[:, :, :-1])
    bad = ok.copy()
    bad[2, 7, 1] = np.nan
    _err(r"input `excitation\[2, 7, 1\]`: not finite", model, T, bad)
    bad = ok.copy()
    bad[1, 17, 2] = 1.5
    _err(r"input `excitation\[1, 17, 2\]`: must be in \[0, 1\] \(got 1.5\)", model, T, bad)
    bad[1, 17, 2] = -0.01
    _err(r"input `excitation\[1, 17, 2\]`: must be in \[0, 1\]", model, T, bad)
    shared = np.zeros((NT, nm))
    shared[4, 3] = 2.0
    _err(r"input `excitation\[4, 3\]`: must be in \[0, 1\]", model, T, shared, n=2)
    _err(r"input `excitation`: must hold real numbers", model, T, ok.astype(str))
    _err(r"input `excitation`: must hold real numbers", model, T, ok.astype(complex))


def test_errors_moment_q0_and_counts(model, nm):
    _err(r"input `moment`: has shape \(2, 21, 2\)", model, T, moment=np.zeros((2, NT, 2)))
    bad = np.zeros((2, NT, 3))
    bad[1, 0, 2] = np.inf
    _err(r"input `moment\[1, 0, 2\]`: not finite", model, T, moment=bad)
    _err(r"input `q0`: has shape \(2, 3\)", model, T, q0=np.zeros((2, 3)))
    _err(r"input `q0`: has 3 dimensions", model, T, q0=np.zeros((2, 3, 2)))
    _err(r"input `q0\[1, 0\]`: not finite", model, T, q0=[[0.0, 0.0], [np.nan, 0.0]])
    _err(r"input `moment`: has 3 trajectories .* but excitation has 2", model, T,
         np.zeros((2, NT, nm)), np.zeros((3, NT, 3)))
    _err(r"input `q0`: has 2 trajectories .* but n is 5", model, T, q0=np.zeros((2, 2)), n=5)
    _err(r"input `n`: cannot tell the number of trajectories", model, T)
    _err(r"input `n`: must be a non-negative integer", model, T, n=-1)


def test_errors_options(model):
    _err(r"input `method`: unknown integration method `euler`", model, T, n=1, method="euler")
    _err(r"input `method`", model, T, n=1, method=3)
    for bad in (0, -1):
        _err(r"input `threads`: must be at least 1", model, T, n=1, threads=bad)
    for bad in (1.5, True, "2"):
        _err(r"input `threads`: must be a positive integer", model, T, n=1, threads=bad)
    _err(r"input `rtol`", model, T, n=1, rtol=-1.0)
    _err(r"input `rtol`", model, T, n=1, rtol="x")
    _err(r"input `atol`", model, T, n=1, atol=0.0)
    _err(r"input `max_steps`: must be at least 1", model, T, n=1, max_steps=0)


def test_errors_variants(model):
    _err(r'input `ligaments.nope.elastic_a`: no ligament matches "nope"', model, T, n=2,
         variants={"ligaments.nope.elastic_a": [1.0, 2.0]})
    _err(r'input `ligaments.\*.stiffness`: unknown ligament parameter "stiffness"', model, T,
         n=2, variants={"ligaments.*.stiffness": [1.0, 2.0]})
    _err(r'input `muscles.\*.nope`: unknown muscle parameter', model, T, n=2,
         variants={"muscles.*.nope": 1.0})
    _err(r"input `nope`: unknown parameter path", model, T, n=2, variants={"nope": 1.0})
    _err(r'input `variants\["gravity"\]`: has 3 trajectories .* but n is 2', model, T, n=2,
         variants={"gravity": [1.0, 1.0, 1.0]})
    _err(r'input `variants\["gravity"\]\[1\]`: not finite', model, T,
         variants={"gravity": [1.0, np.nan]})
    _err(r'input `variants\["gravity"\]`: must be a number or one factor', model, T,
         variants={"gravity": np.ones((2, 2))})
    _err(r"input `variants`: must be a mapping", model, T, n=1, variants=[1.0])


def test_errors_are_one_tree(model):
    with pytest.raises(ValueError):
        ankle.simulate_batch(model, T, n=1, method="nope")
    with pytest.raises(ankle.AnkleError):
        ankle.prescribe_batch(model, T, qa=0 * T)


def test_errors_prescribe(model):
    fn = ankle.prescribe_batch
    _err(r"give qa and qs", model, T, fn=fn)
    _err(r"not both", model, T, qa=0 * T, qs=0 * T, euler=np.zeros((NT, 3)), fn=fn)
    _err(r"input `t`: needs at least 2", model, T[:1], qa=[0.0], qs=[0.0], fn=fn)
    _err(r"input `qa`: has shape \(2, 20\)", model, T, qa=np.zeros((2, NT - 1)), qs=0 * T, fn=fn)
    _err(r"input `qs\[1, 4\]`: not finite", model, T, qa=0 * T,
         qs=np.where(np.arange(2 * NT).reshape(2, NT) == NT + 4, np.nan, 0.0), fn=fn)
    _err(r"input `euler`: has shape \(3, 21, 2\)", model, T, euler=np.zeros((3, NT, 2)), fn=fn)
    _err(r"input `qs`: has 3 trajectories .* but qa has 2", model, T, qa=np.zeros((2, NT)),
         qs=np.zeros((3, NT)), fn=fn)


# ------------------------------------------------------------------------------ GIL
def test_gil_released_during_batch(model):
    t = np.linspace(0.0, 1.0, 101)
    # Size the batch to take about a second on this machine (at least 0.5 s).
    start = time.perf_counter()
    ankle.simulate_batch(model, t, n=8, method="rk45")
    per = (time.perf_counter() - start) / 8
    n = int(min(5000, max(50, 1.0 / per)))
    count = 0
    stop = threading.Event()

    def spin():
        nonlocal count
        while not stop.is_set():
            count += 1
            time.sleep(0.001)

    th = threading.Thread(target=spin)
    th.start()
    try:
        time.sleep(0.02)
        before = count
        start = time.perf_counter()
        r = ankle.simulate_batch(model, t, n=n, method="rk45")
        elapsed = time.perf_counter() - start
        during = count - before
    finally:
        stop.set()
        th.join()
    assert r.ok.all()
    assert elapsed > 0.25, f"batch too short ({elapsed:.2f} s) to test the GIL"
    # With the GIL held the thread could not run during the call (a tick at most); released,
    # it ticks about once a millisecond.
    assert during >= 20, (during, elapsed)


def _sized_batch(model, t, seconds):
    """A trajectory count for about `seconds` of rk45 batch on this machine."""
    start = time.perf_counter()
    ankle.simulate_batch(model, t, n=8, method="rk45")
    per = (time.perf_counter() - start) / 8
    return int(min(20000, max(50, seconds / per)))


def test_progress_is_reported_and_changes_no_result(model):
    t = np.linspace(0.0, 1.0, 101)
    n = _sized_batch(model, t, 0.6)
    calls = []
    r = ankle.simulate_batch(model, t, n=n, method="rk45",
                             progress=lambda done, total: calls.append((done, total)))
    plain = ankle.simulate_batch(model, t, n=n, method="rk45")
    assert np.array_equal(r.data, plain.data) and r.ok.all()
    done = [c[0] for c in calls]
    assert all(c[1] == n for c in calls)
    assert done[0] == 0 and done[-1] == n and done == sorted(done)
    assert len(calls) >= 3, calls  # start, at least one poll while running (0.1 s), end


def test_progress_true_writes_a_line_to_stderr(model, capsys):
    t = np.linspace(0.0, 0.5, 26)
    ankle.prescribe_batch(model, t, qa=np.radians(5.0) * t, qs=0.0 * t, n=3, progress=True)
    err = capsys.readouterr().err
    assert err.endswith("\n") and "prescribe_batch: 3/3 trajectories (100 %)" in err
    assert "prescribe_batch: 0/3 trajectories (0 %)" in err


def test_progress_errors(model):
    with pytest.raises(ankle.InputError, match="progress"):
        ankle.simulate_batch(model, T, n=2, progress=3)

    def fails(done, total):
        raise ValueError("from the callback")

    with pytest.raises(ValueError, match="from the callback"):
        ankle.simulate_batch(model, T, n=2, progress=fails)


def test_ctrl_c_stops_a_running_batch(model):
    """SIGINT during a batch (sent from the progress callback, so its timing is known)
    raises KeyboardInterrupt; the callback exception path cancels the same way."""
    import os
    import signal

    t = np.linspace(0.0, 1.0, 101)
    n = _sized_batch(model, t, 2.0)
    calls = []

    def interrupt(done, total):
        calls.append(done)
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        ankle.simulate_batch(model, t, n=n, method="rk45", progress=interrupt)
    assert calls[1] < n, (calls, n)  # the signal came while the batch ran
    assert len(calls) == 2, "no poll after the interrupt"

    # The process and the module are fine afterwards.
    assert ankle.simulate_batch(model, T, n=2).ok.all()


# ------------------------------------------------------------------------------ batch == serial
@pytest.mark.parametrize("method", ["rk45", "implicit"])
def test_batch_equals_serial_bit_for_bit(model, inputs3, method):
    exc, mom, q0 = inputs3
    r = ankle.simulate_batch(model, T, exc, mom, q0=q0, method=method, rtol=1e-5, atol=1e-7)
    for i in range(4):
        s = ankle.simulate(model, T, exc[i], mom[i], q0=q0[i], method=method, rtol=1e-5,
                           atol=1e-7)
        assert np.array_equal(r.data[i], s.data), i
        assert np.array_equal(r.final_state[i], s.final_state)
        assert r.stats["steps"][i] == s.stats["steps"]
    one = ankle.simulate_batch(model, T, exc, mom, q0=q0, method=method, rtol=1e-5, atol=1e-7,
                               threads=1)
    two = ankle.simulate_batch(model, T, exc, mom, q0=q0, method=method, rtol=1e-5, atol=1e-7,
                               threads=2)
    assert np.array_equal(one.data, r.data) and np.array_equal(two.data, r.data)


def test_prescribe_batch_equals_serial(model, nm):
    t = np.linspace(0.0, 0.5, 26)
    qa = np.radians([5.0, 10.0, -10.0])[:, None] * np.sin(np.pi * t)[None, :]
    qs = np.radians(3.0) * np.sin(2 * np.pi * t)
    exc = np.full((len(t), nm), 0.05)
    r = ankle.prescribe_batch(model, t, qa=qa, qs=qs, excitation=exc, method="rk45")
    assert r.ok.all() and r.data.shape == (3, len(t), len(r.columns))
    assert "required_moment_x" in r
    for i in range(3):
        s = ankle.prescribe(model, t, qa=qa[i], qs=qs, excitation=exc, method="rk45")
        assert s.columns == r.columns
        assert np.array_equal(r.data[i], s.data), i
    eu = np.stack([model.euler_xyz(qa[i], qs) for i in range(3)])
    e = ankle.prescribe_batch(model, t, euler=eu, method="rk45")
    for i in range(3):
        s = ankle.prescribe(model, t, euler=eu[i], method="rk45")
        assert np.array_equal(e.data[i], s.data), i


# ------------------------------------------------------------------------------ failures
def test_excitation_by_muscle_name_equals_the_array(model, nm):
    names = model.muscle_names
    ta, sol = names.index("tib_ant"), names.index("soleus")
    levels = np.array([0.1, 0.4, 0.7])
    e = np.zeros((3, NT, nm))
    e[:, :, ta] = levels[:, None]  # (N, T) by name
    e[:, :, sol] = np.linspace(0, 0.3, NT)  # (T,) shared
    by_name = {"tib_ant": levels[:, None] * np.ones(NT), "soleus": np.linspace(0, 0.3, NT)}
    a = ankle.simulate_batch(model, T, excitation=e)
    b = ankle.simulate_batch(model, T, excitation=by_name)
    assert np.array_equal(a.data, b.data) and b.data.shape[0] == 3
    qa = np.radians(5.0) * T
    pa = ankle.prescribe_batch(model, T, qa=qa, qs=0 * T, excitation=e)
    pb = ankle.prescribe_batch(model, T, qa=qa, qs=0 * T, excitation=by_name)
    assert np.array_equal(pa.data, pb.data)
    # A number for every muscle named: shared by the trajectories, so n says how many.
    c = ankle.simulate_batch(model, T, excitation={"tib_ant": 0.4}, n=2)
    single = ankle.simulate(model, T, excitation={"tib_ant": 0.4})
    assert np.array_equal(c.data[0], single.data) and np.array_equal(c.data[1], single.data)
    with pytest.raises(ankle.InputError, match="different trajectory counts"):
        ankle.simulate_batch(model, T, excitation={"tib_ant": np.zeros((2, NT)),
                                                   "soleus": np.zeros((3, NT))})


def test_failing_trajectory_is_reported_and_others_returned(model):
    t = np.linspace(0.0, 0.5, 51)
    mom = np.zeros((4, len(t), 3))
    mom[:, :, 0] = 2.0
    mom[1, :, 0] = 1e6  # spins the foot: the integrator runs out of steps
    r = ankle.simulate_batch(model, t, moment=mom, method="rk45", max_steps=5000,
                             variants={"ligaments.*.relaxation_g1": [1.0, 1.0, 1e6, 1.0]})
    assert r.status.tolist() == [STATUS_OK, STATUS_INTEGRATION_ERROR, STATUS_INVALID, STATUS_OK]
    assert r.ok.tolist() == [True, False, False, True]
    assert sorted(r.errors) == [1, 2]
    assert "maximum number of steps" in r.errors[1]
    assert "relaxation_g1" in r.errors[2] and "must be in [0, 1)" in r.errors[2]
    assert np.isnan(r.data[[1, 2]]).all() and np.isnan(r.final_state[[1, 2]]).all()
    assert np.isfinite(r.data[[0, 3]]).all()
    np.testing.assert_array_equal(r.time, t)
    all_bad = ankle.simulate_batch(model, t, moment=mom[[1]], method="rk45", max_steps=100)
    assert not all_bad.ok.any()
    np.testing.assert_array_equal(all_bad.time, t)  # still known when every row is NaN
    good = ankle.simulate(model, t, moment=mom[0], method="rk45")
    assert np.array_equal(r.data[0], good.data) and np.array_equal(r.data[3], good.data)
    with pytest.raises(ankle.IntegrationError, match="2 of 4 trajectories failed"):
        r.raise_for_status()
    ok = ankle.simulate_batch(model, t, moment=mom[[0, 3]], method="rk45")
    assert ok.raise_for_status() is ok


def test_panic_in_one_trajectory_is_contained(model):
    d = ankle._ankle._simulate_batch(model, T, n=3, method="rk45", _panic_at=1)
    r = ankle.batch._wrap(d)
    assert r.status.tolist() == [STATUS_OK, STATUS_PANIC, STATUS_OK]
    assert "panic" in r.errors[1]
    assert np.isnan(r.data[1]).all()
    ref = ankle.simulate(model, T, method="rk45")
    assert np.array_equal(r.data[0], ref.data) and np.array_equal(r.data[2], ref.data)
    d = ankle._ankle._prescribe_batch(model, T, qa=0 * T, qs=0 * T, n=2, _panic_at=0)
    assert d["status"].tolist() == [STATUS_PANIC, STATUS_OK]
    with pytest.raises(ankle.AnkleError, match="internal error"):
        ankle.batch._wrap(d).raise_for_status()


# ------------------------------------------------------------------------------ sweeps
def _scaled_model(model, section, name, field, factor):
    doc = json.loads(model.to_json())
    for el in doc[section]:
        if name in ("*", el["name"]):
            v = el[field]
            if isinstance(v, dict):
                v["value"] = v["value"] * factor
            else:
                el[field] = v * factor
    return ankle.Model.from_json(json.dumps(doc))


def test_variants_equal_edited_models(model):
    t = np.linspace(0.0, 0.3, 31)
    f_lig = np.array([0.5, 1.0, 2.0])
    f_mus = np.array([1.5, 1.0, 0.25])
    exc = np.zeros((len(t), len(model.muscle_names)))
    exc[:, model.muscle_names.index("tib_ant")] = 0.4
    r = ankle.simulate_batch(
        model, t, excitation=exc, method="rk45",
        variants={"ligaments.*.elastic_a": f_lig, "muscles.tib_ant.max_isometric_force": f_mus},
    )
    assert r.ok.all()
    for i in range(3):
        mi = _scaled_model(model, "ligaments", "*", "elastic_a", f_lig[i])
        mi = _scaled_model(mi, "muscles", "tib_ant", "max_isometric_force", f_mus[i])
        s = ankle.simulate(mi, t, excitation=exc, method="rk45")
        assert np.array_equal(r.data[i], s.data), i
    # more force, more dorsiflexion
    assert r["euler_x"][0, -1] > r["euler_x"][2, -1]


def test_variants_gravity_and_bodies(model):
    t = np.linspace(0.0, 0.3, 31)
    r = ankle.simulate_batch(model, t, method="rk45",
                             variants={"gravity": [0.0, 1.0, 2.0], "bodies.*.mass": 1.0})
    assert r.ok.all()
    # more gravity sags further into plantarflexion
    assert r["euler_x"][2, -1] < r["euler_x"][1, -1] < r["euler_x"][0, -1]
    s = ankle.simulate_batch(model, t, method="rk45", variants={"bodies.foot.mass": [1.0, 3.0]})
    assert s.ok.all() and not np.array_equal(s.data[0], s.data[1])
    g = ankle.simulate_batch(model, t, method="rk45", variants={"muscles.*_gas.passive_shape": [1.0]})
    assert g.ok.all()


def test_batch_result_pickles_and_to_pandas(model):
    pd = pytest.importorskip("pandas")
    r = ankle.simulate_batch(model, T, n=2, method="rk45")
    r2 = pickle.loads(pickle.dumps(r))
    assert np.array_equal(r2.data, r.data) and np.array_equal(r2.status, r.status)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.names == ["trajectory", "time"]
    assert len(df) == 2 * NT and df["status"].eq(0).all()
    np.testing.assert_array_equal(df.loc[1]["qa"].to_numpy(), r["qa"][1])
