"""What a new user meets first: one table in the CLI and Python, by-name excitations with one level
per trajectory, gravity as an argument, plots in twelve colours and a clear message without
matplotlib."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ankle
from test_examples import _cli

ROOT = Path(__file__).resolve().parent.parent
STEP = ROOT / "data" / "examples" / "cli" / "moment_step.csv"


# ----------------------------------------------------------------------------- one table
def test_python_results_have_the_cli_columns(tmp_path: Path, model: ankle.Model) -> None:
    t = np.linspace(0.0, 0.5, 501)
    moment = np.zeros((t.size, 3))
    moment[:, 0] = np.interp(t, [0.0, 0.1, 0.101, 0.5], [0.0, 0.0, 5.0, 5.0])
    r = ankle.simulate(model, t, moment=moment)
    for name in ["qa", "qs", "euler_x", "euler_y", "euler_z"]:
        np.testing.assert_array_equal(r[f"{name}_deg"], np.degrees(r[name]))
    # A prescribed run and the batches carry them too.
    p = ankle.prescribe(model, t, qa=0.1 * t, qs=0.0 * t)
    np.testing.assert_array_equal(p["qa_deg"], np.degrees(0.1 * t))
    b = ankle.simulate_batch(model, t, moment=moment, n=2)
    assert b.columns == r.columns
    np.testing.assert_array_equal(b["euler_x_deg"][1], r["euler_x_deg"])
    # save() writes the table as it is: reading it back gives the same columns, no duplicates.
    r.save(tmp_path / "r.csv")
    back = ankle.read_table(tmp_path / "r.csv")
    assert back.columns == r.columns and len(set(back.columns)) == len(back.columns)
    exe = _cli()
    if exe is None:
        pytest.skip("no `ankle` binary")
    out = tmp_path / "cli.csv"
    subprocess.run([exe, "simulate", str(STEP), "-q", "-o", str(out)], check=True)
    cli = ankle.read_table(out)
    assert cli.columns == r.columns
    np.testing.assert_allclose(cli["time"], t, rtol=0, atol=1e-12)
    # The same physics through two input tables: equal within the integration tolerance.
    assert np.max(np.abs(cli["euler_x_deg"] - r["euler_x_deg"])) < 1e-3


# ------------------------------------------------------------- (N,) excitations by name
def test_by_name_excitation_takes_one_level_per_trajectory(model: ankle.Model) -> None:
    t = np.linspace(0.0, 0.2, 21)
    levels = np.array([0.0, 0.3, 0.6, 1.0])
    full = np.zeros((4, t.size, len(model.muscle_names)))
    full[:, :, model.muscle_names.index("tib_ant")] = levels[:, None]
    want = ankle.simulate_batch(model, t, excitation=full)
    for given in (levels, levels[:, None], list(levels)):
        got = ankle.simulate_batch(model, t, excitation={"tib_ant": given})
        np.testing.assert_array_equal(got.data, want.data)
    # Mixed with a time course shared by all: broadcast together.
    ramp = np.linspace(0.0, 0.5, t.size)
    mixed = ankle.simulate_batch(model, t, excitation={"tib_ant": levels, "soleus": ramp})
    np.testing.assert_array_equal(mixed["soleus.activation"][2, 0], ramp[0])
    assert mixed["tib_ant.tendon_force"].shape == (4, t.size)
    # More tibialis anterior, more dorsiflexion.
    assert (np.diff(want["euler_x"][:, -1]) > 0).all()
    # prescribe_batch reads them alike.
    p = ankle.prescribe_batch(model, t, qa=0.0 * t, qs=0.0 * t, excitation={"tib_ant": levels})
    np.testing.assert_allclose(p["tib_ant.activation"][:, 0], levels)


def test_a_1d_excitation_as_long_as_t_is_a_time_course(model: ankle.Model) -> None:
    t = np.linspace(0.0, 0.1, 4)
    course = np.array([0.0, 0.2, 0.4, 0.6])
    b = ankle.simulate_batch(model, t, excitation={"tib_ant": course}, n=4)
    # Every trajectory follows the course (not one level each).
    np.testing.assert_array_equal(b["tib_ant.activation"][0], b["tib_ant.activation"][3])
    per = ankle.simulate_batch(model, t, excitation={"tib_ant": course[:, None]})
    assert per["tib_ant.activation"][3, 0] == pytest.approx(0.6)


def test_bad_excitation_shapes_say_what_is_accepted(model: ankle.Model) -> None:
    t = np.linspace(0.0, 0.1, 5)
    with pytest.raises(ankle.InputError, match=r"\(N,\) or \(N, 1\) one level per trajectory"):
        ankle.simulate_batch(model, t, excitation={"tib_ant": np.zeros((3, 4))})
    with pytest.raises(ankle.InputError, match="simulate_batch"):
        ankle.simulate(model, t, excitation={"tib_ant": np.zeros(3)})
    with pytest.raises(ankle.InputError, match=r'excitation\["tib_ant"\]\[1\]'):
        ankle.simulate_batch(model, t, excitation={"tib_ant": np.array([0.1, 1.5, 0.2])})


# ------------------------------------------------------------------------------- gravity
def test_gravity_false_is_the_model_without_gravity(model: ankle.Model) -> None:
    t = np.linspace(0.0, 0.3, 31)
    moment = np.tile([3.0, 0.0, 0.0], (t.size, 1))
    off = ankle.simulate(model, t, moment=moment, gravity=False)
    np.testing.assert_array_equal(
        off.data, ankle.simulate(model.without_gravity(), t, moment=moment).data)
    on = ankle.simulate(model, t, moment=moment)
    # The foot's weight plantarflexes it: without it the same moment dorsiflexes it further.
    assert off["euler_x"][-1] > on["euler_x"][-1] + 1e-3
    # The batch argument and the `gravity` variant (factor 0) agree bit for bit.
    b = ankle.simulate_batch(model, t, moment=moment, n=2, gravity=False)
    v = ankle.simulate_batch(model, t, moment=moment, n=2, variants={"gravity": 0.0})
    np.testing.assert_array_equal(b.data, v.data)
    np.testing.assert_array_equal(b.data[0], off.data)
    # In a prescribed run gravity is part of the required moment; holding the foot still with
    # gravity off takes exactly the joint torques that balance the tissues'.
    p_on = ankle.prescribe(model, t, qa=0.0 * t, qs=0.0 * t)
    p_off = ankle.prescribe(model, t, qa=0.0 * t, qs=0.0 * t, gravity=False)
    assert abs(p_on["required_torque_ankle"][0] - p_off["required_torque_ankle"][0]) > 0.1
    for joint in ("ankle", "subtalar"):
        np.testing.assert_allclose(p_off[f"required_torque_{joint}"],
                                   -p_off[f"element_torque_{joint}"], rtol=1e-9, atol=1e-9)
    # The copy stays without gravity through pickling (dask sends models so).
    import pickle

    assert pickle.loads(pickle.dumps(model.without_gravity())) == model.without_gravity()
    assert model.without_gravity() != model
    with pytest.raises(ankle.InputError, match="gravity"):
        ankle.simulate(model, t, gravity="no")  # type: ignore[arg-type]


# --------------------------------------------------------------------------------- plots
def test_tensions_draws_twelve_distinct_colours(model: ankle.Model) -> None:
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = ankle.simulate(model, np.linspace(0.0, 0.1, 11))
    for which in ("ligaments", "muscles"):
        ax = ankle.plot.tensions(r, which)
        colours = [tuple(matplotlib.colors.to_rgba(l.get_color())) for l in ax.get_lines()]
        assert len(colours) == 12 and len(set(colours)) == 12, colours
    plt.close("all")


def test_plot_without_matplotlib_names_the_extra() -> None:
    code = (
        "import sys; sys.modules['matplotlib'] = None; sys.modules['matplotlib.pyplot'] = None\n"
        "import numpy as np, ankle\n"
        "r = ankle.simulate(ankle.Model.default(), np.linspace(0, 0.01, 3))\n"
        "try:\n"
        "    ankle.plot.euler_angles(r)\n"
        "except ImportError as e:\n"
        "    print(type(e).__name__, e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ModuleNotFoundError"), out.stdout
    assert 'pip install ".[plot]"' in out.stdout
