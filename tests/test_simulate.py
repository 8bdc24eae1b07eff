"""Forward simulation and prescribed motion: result table, physics, integrators, SciPy, errors."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import ankle
from conftest import LIGAMENTS, inputs

T1 = np.linspace(0.0, 1.0, 51)


def run(model, t=T1, moment=(0.0, 0.0, 0.0), muscles=None, **kw):
    exc, mom = inputs(model, t, moment, muscles)
    return ankle.simulate(model, t, excitation=exc, moment=mom, **kw)


@pytest.fixture(scope="module")
def runs(model):
    """One-second runs from neutral rest under constant inputs (shank vertical, gravity on)."""
    return {
        "rest": run(model),
        "df_moment": run(model, moment=(5.0, 0.0, 0.0)),
        "pf_moment": run(model, moment=(-5.0, 0.0, 0.0)),
        "inv_moment": run(model, moment=(0.0, 5.0, 0.0)),
        "ev_moment": run(model, moment=(0.0, -5.0, 0.0)),
        "tib_ant": run(model, muscles={"tib_ant": 0.5}),
        "soleus": run(model, muscles={"soleus": 0.5}),
    }


# --------------------------------------------------------------------------- result table
def test_columns_shapes_and_stats(model, runs):
    r = runs["tib_ant"]
    base = ["time", "qa", "qs", "euler_x", "euler_y", "euler_z"]
    per_element = [f"{l}.force" for l in model.ligament_names] + [
        f"{m}.{q}" for m in model.muscle_names for q in ("tendon_force", "fiber_length", "activation")
    ]
    for c in base + per_element:
        assert c in r, c
        assert r[c].shape == (len(T1),)
        assert np.all(np.isfinite(r[c]))
    assert len(set(r.columns)) == len(r.columns)
    assert r.data.shape == (len(T1), len(r.columns))
    np.testing.assert_array_equal(r.time, T1)
    np.testing.assert_array_equal(r["time"], T1)
    for key in ("steps", "accepted", "rejected", "rhs_evals", "jacobian_evals", "lu_decompositions"):
        assert isinstance(r.stats[key], int) and r.stats[key] >= 0, key
    assert r.stats["accepted"] + r.stats["rejected"] == r.stats["steps"]
    assert r.stats["accepted"] > 0 and r.stats["rhs_evals"] > r.stats["accepted"]
    assert r.final_state.shape == (model.n_states,)
    # the final state is the last row
    assert r.final_state[0] == pytest.approx(r["qa"][-1], abs=1e-12)
    assert r.final_state[1] == pytest.approx(r["qs"][-1], abs=1e-12)
    # euler columns are the kinematics of the joint columns
    np.testing.assert_allclose(np.stack([r["euler_x"], r["euler_y"], r["euler_z"]], 1),
                               model.euler_xyz(r["qa"], r["qs"]), atol=1e-12)
    with pytest.raises(KeyError, match="nope"):
        r["nope"]
    assert "nope" not in r
    assert "SimulationResult" in repr(r)


def test_to_pandas(runs):
    pd = pytest.importorskip("pandas")
    r = runs["rest"]
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "time"
    assert list(df.columns) == r.columns[1:]
    np.testing.assert_array_equal(df["qa"].to_numpy(), r["qa"])


def test_single_time_is_the_initial_state(model):
    r = ankle.simulate(model, np.array([0.0]))
    assert r.data.shape[0] == 1
    assert r.stats["steps"] == 0
    assert r["qa"][0] == 0.0 and r["qs"][0] == 0.0
    assert np.all(r.final_state[2:16] == 0.0)  # at rest, Maxwell branches relaxed


# -------------------------------------------------------------------------------- physics
def test_rest_sags_into_plantarflexion_under_gravity(runs):
    r = runs["rest"]
    assert r["euler_x"][-1] < -0.05  # the foot's weight plantarflexes an unloaded ankle
    assert np.all(r["euler_x"] <= 1e-12)


def test_moments_move_the_foot_their_way(runs):
    rest = runs["rest"]
    x, y = "euler_x", "euler_y"
    assert runs["df_moment"][x][-1] > 0.05
    assert runs["pf_moment"][x][-1] < rest[x][-1] - 0.1 < 0
    assert runs["inv_moment"][y][-1] > 0.0 and runs["inv_moment"][y][-1] > rest[y][-1]
    assert runs["ev_moment"][y][-1] < 0.0
    # the dorsiflexing moment moves the foot dorsally from the start (until it overshoots, ~0.1 s)
    assert np.all(np.diff(runs["df_moment"][x][:5]) > 0)


def test_muscles_move_the_foot_their_way(runs):
    rest = runs["rest"]
    assert runs["tib_ant"]["euler_x"][-1] > 0.05  # dorsiflexor
    assert runs["soleus"]["euler_x"][-1] < rest["euler_x"][-1] - 0.1  # plantarflexor
    assert runs["tib_ant"]["tib_ant.tendon_force"][-1] > 10.0
    # The excited soleus pulls hard (peak ~2.5 kN), then its short fibres (Rajagopal's 44 mm) fall
    # down the ascending limb as the foot plantarflexes: it settles at ~35 N on the default model,
    # where the relaxed one is slack.
    assert runs["soleus"]["soleus.tendon_force"].max() > 1000.0
    assert runs["soleus"]["soleus.tendon_force"][-1] > rest["soleus.tendon_force"][-1] + 20.0


def test_element_values_are_physical(model, runs):
    for name, r in runs.items():
        F = np.stack([r[f"{l}.force"] for l in LIGAMENTS])
        assert np.all(F >= 0.0) and np.all(F <= 700.0), name
        A = np.stack([r[f"{m}.activation"] for m in model.muscle_names])
        assert np.all(A >= 0.0) and np.all(A <= 1.0), name
        T = np.stack([r[f"{m}.tendon_force"] for m in model.muscle_names])
        assert np.all(T >= 0.0), name
        L = np.stack([r[f"{m}.fiber_length"] for m in model.muscle_names])
        assert np.all(L > 0.0), name
        # 5 N·m and half-activated muscles keep the joints within ~10 deg of their range of motion
        # at the end; the plantarflexing step overshoots its end angle by ~14 deg on the way (light
        # damping, and the model's known compliance past 40 deg PF: docs/reproduce.md).
        rom = np.asarray(model.range_of_motion)
        assert rom[0, 0] - 0.2 < r["qa"][-1] < rom[0, 1] + 0.2, name
        assert np.all(r["qa"] > rom[0, 0] - 0.3) and np.all(r["qa"] < rom[0, 1] + 0.2), name
        assert np.all(r["qs"] > rom[1, 0] - 0.2) and np.all(r["qs"] < rom[1, 1] + 0.2), name


def test_activation_follows_the_excitation(model, runs):
    a = runs["tib_ant"]["tib_ant.activation"]
    assert a[0] == pytest.approx(0.5)  # starts at rest: activation = excitation at t[0]
    assert a[-1] == pytest.approx(0.5, abs=1e-6)
    others = [m for m in model.muscle_names if m != "tib_ant"]
    assert all(np.all(runs["tib_ant"][f"{m}.activation"] == 0.0) for m in others)


def test_activation_filter_time_constants(model):
    """A step from 0 to 1 at t = 0.1 s: activation rises with τ ≈ 10 ms, falls slower (≈ 40 ms)."""
    t = np.array([0.0, 0.1, 0.1 + 1e-6, 0.3, 0.3 + 1e-6, 0.6])
    exc = np.zeros((len(t), len(model.muscle_names)))
    exc[2:4, 0] = 1.0
    tt = np.linspace(0, 0.6, 601)
    u = np.interp(tt, t, exc[:, 0])
    e = np.zeros((len(tt), len(model.muscle_names)))
    e[:, 0] = u
    r = ankle.simulate(model, tt, excitation=e)
    a = r["tib_ant.activation"]
    # Steps cross continuous input knots (docs/decisions.md): the output at the knot itself is
    # interpolated within the run's tolerance (rtol 1e-6), no longer exactly the left value.
    assert a[100] == pytest.approx(0.0, abs=1e-6)
    assert 0.5 < a[115] < 0.95  # ~ 1.5 τ_act after the step
    assert a[299] > 0.99
    assert 0.2 < a[340] < 0.6  # ~ 1 τ_deact after the release
    assert np.all(np.diff(a[100:300]) >= -1e-12) and np.all(np.diff(a[301:]) <= 1e-12)


def test_equilibrium_start_is_static(model):
    r = ankle.simulate(model, np.linspace(0, 0.5, 11), equilibrium=True)
    assert np.abs(r["qa_dot"]).max() < 1e-8
    assert np.abs(r["qa"] - r["qa"][0]).max() < 1e-8
    assert r["qa"][0] < -0.05  # gravity plantarflexes the resting foot
    start = ankle.simulate(model, np.array([0.0]), equilibrium=True).final_state
    assert np.abs(model.rhs(0.0, start)[2:4]).max() < 1e-9  # no joint acceleration at the start
    assert np.abs(r.final_state - start).max() < 1e-9  # and the whole state stays put


def test_q0_and_initial_state(model):
    t = np.linspace(0, 0.2, 5)
    r = ankle.simulate(model, t, q0=[0.1, -0.05])
    assert (r["qa"][0], r["qs"][0]) == (0.1, -0.05)
    r2 = ankle.simulate(model, t, initial_state=r.final_state)
    np.testing.assert_allclose(r2["qa"][0], r["qa"][-1])
    np.testing.assert_array_equal(r2.data[0, 1:5], r.final_state[:4])


def test_left_foot_behaves_like_the_right(model, left):
    t = np.linspace(0, 0.5, 11)
    r = run(model, t, moment=(2.0, 1.0, 0.5), muscles={"tib_ant": 0.3})
    l = run(left, t, moment=(2.0, 1.0, 0.5), muscles={"tib_ant": 0.3})
    assert r.columns == l.columns
    np.testing.assert_allclose(l.data, r.data, rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------------ integrators agree
def test_rk45_and_implicit_agree(model):
    t = np.linspace(0, 0.5, 26)
    kw = dict(moment=(2.0, 1.0, 0.0), muscles={"tib_ant": 0.3}, rtol=1e-8, atol=1e-10)
    ri = run(model, t, method="implicit", **kw)
    rk = run(model, t, method="rk45", **kw)
    dqa = np.abs(ri["qa"] - rk["qa"]).max()
    dqs = np.abs(ri["qs"] - rk["qs"]).max()
    # measured: ~5e-8 (qa), ~1.1e-7 (qs)
    assert dqa < 1e-6 and dqs < 1e-6, (dqa, dqs)
    assert ri["euler_x"][-1] > 0.0  # the run does move
    assert np.abs(ri["qa"]).max() > 0.05
    # aliases
    ra = run(model, t, method="radau5", **kw)
    np.testing.assert_array_equal(ra.data, ri.data)
    rd = run(model, t, method="dopri5", **kw)
    np.testing.assert_array_equal(rd.data, rk.data)


def test_tighter_tolerance_converges(model):
    t = np.linspace(0, 0.3, 7)
    kw = dict(moment=(-3.0, 0.0, 0.0), muscles={"soleus": 0.2})
    ref = run(model, t, rtol=1e-11, atol=1e-13, **kw)
    errs = [np.abs(run(model, t, rtol=tol, atol=tol * 1e-2, **kw)["qa"] - ref["qa"]).max() for tol in (1e-5, 1e-8)]
    assert errs[1] < errs[0]
    assert errs[1] < 1e-6


def test_matches_scipy_radau(model):
    integrate = pytest.importorskip("scipy.integrate")
    t = np.linspace(0.0, 0.5, 26)
    exc, mom = inputs(model, t, (2.0, 1.0, 0.0), {"tib_ant": 0.3})
    # the core's own rest start for these inputs (activation = excitation at t[0], fibre equilibrium)
    x0 = ankle.simulate(model, t[:1], excitation=exc[:1], moment=mom[:1]).final_state
    assert x0.shape == (model.n_states,)

    def f(tt, x):
        return model.rhs(tt, np.ascontiguousarray(x), exc[0], mom[0])

    sol = integrate.solve_ivp(f, (t[0], t[-1]), x0, method="Radau", rtol=1e-10, atol=1e-12, t_eval=t)
    assert sol.success
    r = ankle.simulate(model, t, excitation=exc, moment=mom, rtol=1e-10, atol=1e-12, initial_state=x0)
    dqa = np.abs(sol.y[0] - r["qa"]).max()
    dqs = np.abs(sol.y[1] - r["qs"]).max()
    # measured: 7.5e-9 (qa), 5.5e-9 (qs); full final state within 4e-10
    assert dqa < 1e-6 and dqs < 1e-6, (dqa, dqs)
    np.testing.assert_allclose(sol.y[:, -1], r.final_state, atol=1e-6)


def test_rk23_converges_to_scipy_radau(model):
    """Bogacki–Shampine against SciPy's Radau at 1e-10: the error falls with the tolerance
    at about third order and is under 1e-6 rad at 1e-8."""
    integrate = pytest.importorskip("scipy.integrate")
    t = np.linspace(0.0, 0.5, 26)
    exc, mom = inputs(model, t, (2.0, 1.0, 0.0), {"tib_ant": 0.3})
    x0 = ankle.simulate(model, t[:1], excitation=exc[:1], moment=mom[:1]).final_state

    def f(tt, x):
        return model.rhs(tt, np.ascontiguousarray(x), exc[0], mom[0])

    sol = integrate.solve_ivp(f, (t[0], t[-1]), x0, method="Radau", rtol=1e-10, atol=1e-12, t_eval=t)
    assert sol.success
    errs, rhs = [], []
    for tol in (1e-4, 1e-6, 1e-8):
        r = ankle.simulate(
            model, t, excitation=exc, moment=mom, method="rk23", rtol=tol, atol=tol, initial_state=x0
        )
        errs.append(max(np.abs(sol.y[0] - r["qa"]).max(), np.abs(sol.y[1] - r["qs"]).max()))
        rhs.append(r.stats["rhs_evals"])
    assert errs[2] < errs[1] < errs[0], errs
    assert errs[2] < 1e-6, errs
    # third order: 100× tighter costs about 100^(1/3) = 4.6× the evaluations (not 100^(1/5))
    assert 2.5 < rhs[2] / rhs[1] < 10.0, rhs


def test_rhs(model):
    x0 = ankle.simulate(model, np.array([0.0])).final_state
    dx = model.rhs(0.0, x0)
    assert dx.shape == (model.n_states,)
    np.testing.assert_array_equal(dx[:2], x0[2:4])  # q' = q_dot
    assert dx[2] < 0.0  # gravity plantarflexes
    dx5 = model.rhs(0.0, x0, None, np.array([5.0, 0.0, 0.0]))
    assert dx5[2] > dx[2]  # a dorsiflexing moment accelerates dorsally
    with pytest.raises(ankle.InputError, match="x"):
        model.rhs(0.0, np.zeros(3))
    with pytest.raises(ankle.InputError, match="excitation"):
        model.rhs(0.0, x0, np.zeros(3))
    with pytest.raises(ankle.InputError, match="excitation"):
        model.rhs(0.0, x0, np.full(12, 2.0))


def test_rhs_accepts_non_contiguous_state(model):
    """SciPy's num_jac passes column slices: the binding must accept strided arrays."""
    x0 = ankle.simulate(model, np.array([0.0])).final_state
    X = np.repeat(x0[:, None], 2, axis=1)
    np.testing.assert_array_equal(model.rhs(0.0, X[:, 0]), model.rhs(0.0, x0))


# ---------------------------------------------------------------------------------- errors
def test_input_errors(model):
    t = np.linspace(0, 0.5, 11)
    n = len(model.muscle_names)
    with pytest.raises(ankle.InputError, match="excitation"):
        ankle.simulate(model, t, excitation=np.zeros((11, 5)))
    with pytest.raises(ankle.InputError, match="excitation"):
        ankle.simulate(model, t, excitation=np.zeros((5, n)))
    e = np.zeros((11, n))
    e[3, 2] = 1.5
    with pytest.raises(ankle.InputError, match=r"excitation\[3, 2\]") as ei:
        ankle.simulate(model, t, excitation=e)
    assert "1.5" in str(ei.value)
    e[3, 2] = -0.1
    with pytest.raises(ankle.InputError, match=r"excitation\[3, 2\]"):
        ankle.simulate(model, t, excitation=e)
    with pytest.raises(ankle.InputError, match="moment"):
        ankle.simulate(model, t, moment=np.zeros((11, 2)))
    m = np.zeros((11, 3))
    m[4, 1] = np.nan
    with pytest.raises(ankle.InputError, match=r"moment\[4, 1\]"):
        ankle.simulate(model, t, moment=m)
    with pytest.raises(ankle.InputError, match=r"time\[1\]"):
        ankle.simulate(model, [0.0, np.nan, 1.0])
    with pytest.raises(ankle.InputError, match=r"time\[2\].*increase"):
        ankle.simulate(model, [0.0, 0.5, 0.2])
    with pytest.raises(ankle.InputError, match="increase"):
        ankle.simulate(model, [0.0, 0.5, 0.5])
    with pytest.raises(ankle.InputError, match="time"):
        ankle.simulate(model, [])
    # More than one axis is refused, not flattened (as in the batches): (T, 1) and (2, 2) alike.
    for bad_t in (t[:, None], np.zeros((2, 2))):
        with pytest.raises(ankle.InputError, match=r"`time`: must be one-dimensional") as ei:
            ankle.simulate(model, bad_t)
        assert str(bad_t.shape) in str(ei.value)
    assert ankle.simulate(model, 0.0).data.shape[0] == 1  # a number is one output time
    # Complex numbers would lose their imaginary part: refused, naming the input and dtype.
    with pytest.raises(ankle.InputError, match=r"`time`: must hold real numbers.*complex"):
        ankle.simulate(model, t * (1 + 0j))
    with pytest.raises(ankle.InputError, match=r"`moment`: must hold real numbers"):
        ankle.simulate(model, t, moment=np.zeros((11, 3), dtype=complex))
    with pytest.raises(ankle.InputError, match="euler") as ei:
        ankle.simulate(model, t, method="euler")
    assert "rk45" in str(ei.value) and "implicit" in str(ei.value)  # says what is accepted
    with pytest.raises(ankle.InputError, match="initial_state") as ei:
        ankle.simulate(model, t, initial_state=np.zeros(5))
    assert "40" in str(ei.value)
    with pytest.raises(ankle.InputError, match="rtol"):
        ankle.simulate(model, t, rtol=-1.0)
    with pytest.raises(ankle.InputError, match="atol"):
        ankle.simulate(model, t, atol=0.0)
    with pytest.raises(ankle.InputError, match="q0"):
        ankle.simulate(model, t, q0=[0.0])
    with pytest.raises(ankle.InputError, match="moment"):
        ankle.simulate(model, t, moment="abc")


def test_excitation_by_muscle_name_equals_the_array(model):
    t = np.linspace(0, 0.3, 31)
    names = model.muscle_names
    ta, sol = names.index("tib_ant"), names.index("soleus")
    ramp = np.clip(t / 0.2, 0.0, 1.0) * 0.6
    e = np.zeros((len(t), len(names)))
    e[:, ta], e[:, sol] = 0.5, ramp
    by_name = {"tib_ant": 0.5, "soleus": ramp}  # a number and a (T,) array
    a = ankle.simulate(model, t, excitation=e, rtol=1e-6)
    b = ankle.simulate(model, t, excitation=by_name, rtol=1e-6)
    assert np.array_equal(a.data, b.data)
    assert b["tib_ant.activation"][-1] > 0.4 and b["soleus.activation"][-1] > 0.3
    assert b["ext_dig.activation"].max() == 0.0  # a muscle not named stays unexcited
    qa = np.radians(10.0) * t / t[-1]
    p1 = ankle.prescribe(model, t, qa=qa, qs=0 * t, excitation=e)
    p2 = ankle.prescribe(model, t, qa=qa, qs=0 * t, excitation=by_name)
    assert np.array_equal(p1.data, p2.data)
    assert np.array_equal(ankle.simulate(model, t, excitation={}).data, ankle.simulate(model, t).data)


@given(st.data())
def test_excitation_by_name_is_the_array_with_those_columns(model, data):
    """Any subset of muscles, each a number, a (T,) or (batches) an (N, T) array, becomes the
    array with exactly those columns set and the others 0."""
    from ankle.simulation import _excitation

    names = model.muscle_names
    n_t, n_traj = data.draw(st.integers(1, 6)), data.draw(st.integers(1, 3))
    chosen = data.draw(st.lists(st.sampled_from(names), unique=True, max_size=len(names)))
    unit = st.floats(0.0, 1.0)
    given_ = {}
    for name in chosen:
        shape = data.draw(st.sampled_from([(), (n_t,), (n_traj, n_t)]))
        value = hnp.arrays(np.float64, shape, elements=unit) if shape else unit
        given_[name] = data.draw(value)
    out = np.asarray(_excitation(model, given_, n_t, batch=True))
    batched = any(np.ndim(v) == 2 for v in given_.values())
    assert out.shape == ((n_traj,) if batched else ()) + (n_t, len(names))
    for j, name in enumerate(names):
        want = np.broadcast_to(given_.get(name, 0.0), out.shape[:-1])
        assert np.array_equal(out[..., j], want), name


def test_excitation_by_name_errors(model):
    t = np.linspace(0, 0.3, 31)
    with pytest.raises(ankle.InputError, match=r'`excitation\["tibialis"\]`: unknown muscle') as ei:
        ankle.simulate(model, t, excitation={"tibialis": 0.5})
    assert "tib_ant" in str(ei.value)  # lists the muscles the model has
    ramp = np.linspace(0, 1.2, 31)
    with pytest.raises(ankle.InputError, match=r'`excitation\["soleus"\]\[26\]`: must be in \[0, 1\]'):
        ankle.simulate(model, t, excitation={"soleus": ramp})
    with pytest.raises(ankle.InputError, match=r'`excitation\["soleus"\]\[3\]`'):
        ankle.simulate(model, t, excitation={"soleus": np.where(np.arange(31) == 3, np.nan, 0.1)})
    with pytest.raises(ankle.InputError, match=r'`excitation\["soleus"\]`: has shape \(30,\)'):
        ankle.simulate(model, t, excitation={"soleus": np.zeros(30)})
    with pytest.raises(ankle.InputError, match=r'`excitation\["soleus"\]`: has shape \(2, 31\)'):
        ankle.simulate(model, t, excitation={"soleus": np.zeros((2, 31))})  # (N, T) is for batches
    with pytest.raises(ankle.InputError, match=r'`excitation\["soleus"\]`: must hold real numbers'):
        ankle.prescribe(model, t, qa=0 * t, qs=0 * t, excitation={"soleus": "high"})


def test_errors_are_catchable_as_value_errors(model):
    with pytest.raises(ValueError):
        ankle.simulate(model, [1.0, 0.0])
    with pytest.raises(ankle.AnkleError):
        ankle.simulate(model, [0.0, 1.0], method="euler")


# -------------------------------------------------------------------------------- prescribe
def test_prescribed_ramp(model):
    t = np.linspace(0, 1, 51)
    p = ankle.prescribe(model, t, qa=np.radians(20) * t, qs=0 * t)
    for c in ("required_moment_x", "required_moment_y", "required_moment_z",
              "required_torque_ankle", "required_torque_subtalar", "ATaFL.force", "tib_ant.tendon_force"):
        assert c in p and p[c].shape == (51,)
    np.testing.assert_allclose(p["qa"], np.radians(20) * t, atol=1e-12)
    np.testing.assert_allclose(p["qs"], 0.0, atol=1e-12)
    # passive tissue stiffens with dorsiflexion: the moment needed keeps rising
    assert np.all(np.diff(p["required_moment_x"]) > 0)
    assert p["required_moment_x"][-1] > 5.0


@pytest.mark.parametrize("deg, sign", [(15.0, +1), (-30.0, -1)])
def test_holding_the_foot_needs_a_moment_against_the_tissue(model, deg, sign):
    """Held dorsiflexed, the tissue pulls back into plantarflexion, so one must push dorsally
    (M_x > 0); held plantarflexed (beyond where gravity balances), one must push plantarly."""
    t = np.linspace(0, 0.5, 11)
    q = np.full_like(t, np.radians(deg))
    p = ankle.prescribe(model, t, qa=q, qs=0 * t)
    assert np.all(sign * p["required_moment_x"] > 1.0)
    assert np.all(sign * p["required_torque_ankle"] > 1.0)
    assert np.sign(p["euler_x"][0]) == sign


@pytest.mark.parametrize("qa, qs", [(np.radians(15), 0.0), (np.radians(-30), 0.1), (0.1, -0.1)])
def test_prescribed_moment_holds_the_foot_in_simulation(model, qa, qs):
    """The moment prescribe says a static pose needs keeps the forward simulation at that pose."""
    t = np.linspace(0, 0.5, 11)
    p = ankle.prescribe(model, t, qa=np.full_like(t, qa), qs=np.full_like(t, qs))
    mom = np.stack([p["required_moment_x"], p["required_moment_y"], p["required_moment_z"]], 1)
    r = ankle.simulate(model, t, moment=mom, q0=[qa, qs], rtol=1e-9, atol=1e-11)
    assert np.abs(r["qa"] - qa).max() < 1e-8  # measured ~1e-14
    assert np.abs(r["qs"] - qs).max() < 1e-8


def test_prescribe_by_euler_equals_prescribe_by_joint_angles(model):
    t = np.linspace(0, 1, 41)
    qa = 0.3 * np.sin(2 * np.pi * t) - 0.1
    qs = 0.2 * t
    # Tight integration, so the comparison sees the inverse kinematics, not the solver. The
    # round-off of IK's angles (1e-16) changes the step sequence, and since steps cross the
    # motion's spline knots (docs/decisions.md) the two runs differ by their integration
    # errors: ~2e-5 N·m in the required moments at rtol 1e-8.
    tight = dict(rtol=1e-8, atol=1e-10)
    p = ankle.prescribe(model, t, qa=qa, qs=qs, **tight)
    pe = ankle.prescribe(model, t, euler=model.euler_xyz(qa, qs), **tight)
    assert pe.columns == p.columns
    np.testing.assert_allclose(pe["qa"], qa, atol=1e-9)
    np.testing.assert_allclose(pe["qs"], qs, atol=1e-9)
    np.testing.assert_allclose(pe["required_moment_x"], p["required_moment_x"], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(pe.data, p.data, rtol=1e-4, atol=1e-4)


def test_prescribe_errors(model):
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError):
        ankle.prescribe(model, t, qa=t)
    with pytest.raises(ValueError):
        ankle.prescribe(model, t, qa=t, qs=t, euler=np.zeros((11, 3)))
    with pytest.raises(ankle.InputError, match="qs"):
        ankle.prescribe(model, t, qa=t, qs=t[:3])
    with pytest.raises(ankle.InputError):
        ankle.prescribe(model, t, qa=np.full(11, np.nan), qs=0 * t)
    # A (T, 2) angle array is refused by name, not read as 2T samples.
    with pytest.raises(ankle.InputError, match=r"`qa`: must be one-dimensional \(shape \(11, 2\)\)"):
        ankle.prescribe(model, t, qa=np.zeros((11, 2)), qs=0 * t)
    with pytest.raises(ankle.InputError, match=r"`qs`: must hold real numbers"):
        ankle.prescribe(model, t, qa=t, qs=t * 1j)


# --------------------------------------------------------------------------- vector builds
_SIMD_CHILD = """
import sys, warnings, numpy as np
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    import ankle
m = ankle.Model.default()
t = np.linspace(0.0, 0.3, 7)
exc = np.zeros((len(t), len(m.muscle_names))); exc[:, m.muscle_names.index("tib_ant")] = 0.5
r = ankle.simulate(m, t, excitation=exc)
np.save(sys.argv[1], r.data)
print(ankle.simd_build())
print(" | ".join(str(x.message) for x in w if issubclass(x.category, RuntimeWarning)))
"""


def test_simd_build_changes_no_result_and_a_bad_value_warns(tmp_path):
    """``ANKLE_SIMD`` only picks the vector build: every build gives the same bits; a value
    naming none warns at import (naming the variable) and runs the default build."""
    import os
    import subprocess
    import sys

    def child(value):
        env = {k: v for k, v in os.environ.items() if k != "ANKLE_SIMD"}
        if value is not None:
            env["ANKLE_SIMD"] = value
        out = tmp_path / f"{value}.npy"
        p = subprocess.run([sys.executable, "-c", _SIMD_CHILD, str(out)], env=env,
                           capture_output=True, text=True, check=True)
        build, warned = (p.stdout.splitlines() + [""])[:2]
        return np.load(out), build, warned

    default, build, warned = child(None)
    assert build in ("portable", "avx2", "avx512") and warned == ""
    portable, build_p, warned_p = child("portable")
    assert build_p == "portable" and warned_p == ""
    np.testing.assert_array_equal(portable, default)
    bad, build_b, warned_b = child("sse9")
    assert build_b == build
    assert "ANKLE_SIMD" in warned_b and "sse9" in warned_b
    np.testing.assert_array_equal(bad, default)


@pytest.mark.parametrize("kind", ["simulate", "prescribe"])
def test_ctrl_c_stops_a_long_single_run(model, kind):
    """SIGINT during one long run raises KeyboardInterrupt within a poll (0.1 s), not when
    the run would have ended; the module works afterwards."""
    import os
    import signal
    import threading
    import time

    def run(t_end):
        t = np.linspace(0.0, t_end, int(100 * t_end) + 1)
        wave = np.sin(2 * np.pi * t)
        if kind == "simulate":
            mom = np.zeros((len(t), 3))
            mom[:, 0] = 5.0 * wave
            return ankle.simulate(model, t, moment=mom, method="rk45", rtol=1e-9, atol=1e-11)
        return ankle.prescribe(model, t, qa=0.2 * wave, qs=0.0 * t, method="rk45", rtol=1e-9,
                               atol=1e-11)

    start = time.perf_counter()
    run(1.0)
    per_second = time.perf_counter() - start
    t_end = min(5000.0, 8.0 / per_second)  # about 8 s of work uninterrupted
    timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        run(t_end)
    elapsed = time.perf_counter() - start
    timer.join()
    # Interrupted at the first poll after 0.2 s, far from the ~8 s the run needs.
    assert elapsed < 4.0, elapsed
    assert run(0.1).data.shape[0] == 11


def _wave_run(model, kind, t_end, **kw):
    """A forward (moment) or prescribed (ankle angle) sine wave over `t_end` s, rk45 at a tight
    tolerance: slow enough per simulated second to time."""
    t = np.linspace(0.0, t_end, int(100 * t_end) + 1)
    wave = np.sin(2 * np.pi * t)
    if kind == "simulate":
        mom = np.zeros((len(t), 3))
        mom[:, 0] = 5.0 * wave
        return ankle.simulate(model, t, moment=mom, method="rk45", rtol=1e-9, atol=1e-11, **kw)
    return ankle.prescribe(model, t, qa=0.2 * wave, qs=0.0 * t, method="rk45", rtol=1e-9,
                           atol=1e-11, **kw)


@pytest.mark.parametrize("kind", ["simulate", "prescribe"])
def test_single_run_progress_counts_output_times_and_changes_no_result(model, kind):
    import time

    start = time.perf_counter()
    _wave_run(model, kind, 1.0)
    per_second = time.perf_counter() - start
    t_end = min(2000.0, 0.6 / per_second)  # about 0.6 s of work: several 0.1 s polls
    calls = []
    r = _wave_run(model, kind, t_end, progress=lambda done, total: calls.append((done, total)))
    plain = _wave_run(model, kind, t_end)
    np.testing.assert_array_equal(r.data, plain.data)
    n = r.data.shape[0]
    assert all(total == n for _, total in calls)
    done = [d for d, _ in calls]
    assert done[0] == 0 and done[-1] == n and done == sorted(done)
    assert len(calls) >= 3, calls  # start, at least one poll while running, end
    assert any(0 < d < n for d in done), done  # a poll saw the run part way


def test_single_run_progress_true_and_errors(model, capsys):
    t = np.linspace(0.0, 0.5, 26)
    ankle.prescribe(model, t, qa=np.radians(5.0) * t, qs=0.0 * t, progress=True)
    err = capsys.readouterr().err
    assert "prescribe: 0/26 output times (0 %)" in err
    assert err.endswith("\n") and "prescribe: 26/26 output times (100 %)" in err
    with pytest.raises(ankle.InputError, match="progress"):
        ankle.simulate(model, t, progress="yes")

    def fails(done, total):
        raise ValueError("from the callback")

    with pytest.raises(ValueError, match="from the callback"):
        ankle.simulate(model, t, progress=fails)
    # A run that raises after its first line still ends that line (the next output starts on
    # its own), and a finished line gets no second newline.
    from ankle.progress import watch

    with pytest.raises(ankle.IntegrationError):
        with watch(True, "simulate", "output times") as line:
            line(0, 26)
            raise ankle.IntegrationError("stands for a failing run")
    assert capsys.readouterr().err == "\rsimulate: 0/26 output times (0 %), 0.0 s\n"
    with watch(True, "simulate", "output times") as line:
        line(26, 26)
    assert capsys.readouterr().err.count("\n") == 1


@pytest.mark.parametrize("kind", ["simulate", "prescribe"])
def test_single_run_progress_callback_exception_stops_the_run(model, kind):
    """An exception from the callback while the run is going stops it at its next step."""
    import time

    start = time.perf_counter()
    _wave_run(model, kind, 1.0)
    t_end = min(5000.0, 8.0 / (time.perf_counter() - start))  # about 8 s uninterrupted
    calls = []

    def stop_soon(done, total):
        calls.append(done)
        if len(calls) == 3:
            raise RuntimeError("enough")

    start = time.perf_counter()
    with pytest.raises(RuntimeError, match="enough"):
        _wave_run(model, kind, t_end, progress=stop_soon)
    assert time.perf_counter() - start < 4.0
    assert len(calls) == 3
