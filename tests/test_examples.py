"""The tutorial script runs end to end and writes its outputs; results equal the CLI's."""
from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import ankle

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"


def test_tutorial_runs(tmp_path):
    pytest.importorskip("matplotlib")
    env = dict(os.environ, MPLBACKEND="Agg")
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, str(EXAMPLES / "tutorial.py"), "--out", str(out)],
                       env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    for name in ("forward.png", "prescribed.png", "sweep.png", "sweep.csv"):
        assert (out / name).stat().st_size > 0, name
    assert "sweep: 100 trajectories, 100 ok" in p.stdout
    rows = (out / "sweep.csv").read_text().strip().splitlines()
    assert len(rows) == 101


def _cli():
    """The `ankle` binary: $ANKLE_CLI, else the newest cargo build in target/, else PATH."""
    if os.environ.get("ANKLE_CLI"):
        return os.environ["ANKLE_CLI"]
    root = EXAMPLES.parent / "target"
    built = [p for p in (root / "debug" / "ankle", root / "release" / "ankle") if p.exists()]
    if built:
        return str(max(built, key=lambda p: p.stat().st_mtime))
    return shutil.which("ankle")


def _write_csv(path, header, columns):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for row in np.column_stack(columns):
            f.write(",".join(repr(float(v)) for v in row) + "\n")


def _read_csv(path):
    header = open(path).readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {h: data[:, k] for k, h in enumerate(header)}


def test_results_equal_cli(tmp_path, model):
    """The Python batch and `ankle simulate` give the same numbers for the same input (the CLI
    writes shortest round-trip decimals, so bit for bit)."""
    exe = _cli()
    if exe is None:
        pytest.skip("no `ankle` binary (cargo build -p ankle-cli, or set ANKLE_CLI)")
    t = np.linspace(0.0, 0.3, 31)
    nm = len(model.muscle_names)
    ia, isol = model.muscle_names.index("tib_ant"), model.muscle_names.index("soleus")
    exc = np.zeros((2, len(t), nm))
    exc[0, :, ia] = 0.3
    exc[1, :, isol] = np.linspace(0.0, 0.2, len(t))
    mom = np.zeros((2, len(t), 3))
    mom[0, :, 0] = 3.0
    mom[1, :, 1] = np.linspace(0.0, 1.0, len(t))
    batch = ankle.simulate_batch(model, t, exc, mom, method="rk45")
    qa = np.radians(15.0) * np.sin(np.pi * t)
    qs = np.radians(5.0) * t
    pres = ankle.prescribe_batch(model, t, qa=qa[None], qs=qs, method="rk45")
    cases = [
        ("fwd0", ["time", "tib_ant", "moment_x", "moment_y", "moment_z"],
         [t, exc[0, :, ia], *mom[0].T], batch.trajectory(0)),
        ("fwd1", ["time", "soleus", "moment_x", "moment_y", "moment_z"],
         [t, exc[1, :, isol], *mom[1].T], batch.trajectory(1)),
        ("pres", ["time", "qa", "qs"], [t, qa, qs], pres.trajectory(0)),
    ]
    for name, header, cols, expected in cases:
        src, out = tmp_path / f"{name}.csv", tmp_path / f"{name}_out.csv"
        _write_csv(src, header, cols)
        # At the input's rows, the output times of the Python runs (forward runs default to 1 ms).
        p = subprocess.run([exe, "simulate", str(src), "-o", str(out), "--method", "rk45", "-q",
                            "--input-times"], capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        got = _read_csv(out)
        missing = [c for c in expected.columns if c not in got]
        assert not missing, f"{name}: CLI lacks {missing}"
        differ = [c for c in expected.columns if not np.array_equal(got[c], expected[c])]
        assert not differ, (
            f"{name}: columns differ from the CLI ({exe}; rebuild it if stale): {differ[:5]}"
        )
        # SimulationResult.save writes the CLI's file byte for byte.
        mine = tmp_path / f"{name}_py.csv"
        expected.save(mine)
        assert mine.read_bytes() == out.read_bytes(), name


def test_python_docs_name_only_what_exists():
    """Every `ankle.<name>` and `m.<name>` / `r.<name>` / `b.<name>` / `t.<name>` that
    docs/python.md mentions exists on the package, Model, the results or Table."""
    import re

    text = (EXAMPLES.parent / "docs" / "python.md").read_text()
    m = ankle.Model.default()
    times = [0.0, 0.01]
    owners = {"m": m, "r": ankle.simulate(m, times), "b": ankle.simulate_batch(m, times, n=1),
              "t": ankle.read_table(EXAMPLES.parent / "data" / "examples" / "cli" / "ankle_motion.mot")}
    seen = 0
    for dotted in set(re.findall(r"`(ankle(?:\.\w+)+)", text)):
        obj = ankle
        for part in dotted.split(".")[1:]:
            assert hasattr(obj, part), f"docs/python.md names {dotted}, which does not exist"
            obj = getattr(obj, part)
        seen += 1
    for owner, name in set(re.findall(r"`(m|r|b|t)\.(\w+)", text)):
        assert hasattr(owners[owner], name), f"docs/python.md names {owner}.{name}"
        seen += 1
    assert seen > 40  # the page was read
