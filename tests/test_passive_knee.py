"""The passive ankle moment against Riener & Edrich (1999) at knee angles the default model files
do not cover: models built by tools/build_model.py at those angles, swept by `ankle reproduce`.
Nothing in the model is fitted to Riener & Edrich, so every knee angle is a validation."""
from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

import pytest

import ankle
from ankle import _ankle

REPO = Path(__file__).resolve().parent.parent


def _builder():
    spec = importlib.util.spec_from_file_location("build_model", REPO / "tools" / "build_model.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def riener_edrich_dorsiflexing(dorsiflexion_deg: float, knee_deg: float) -> float:
    """Riener & Edrich (1999) passive ankle moment, both signs flipped to dorsiflexion +
    (their formula: phi_A > 0 plantarflexion, M > 0 plantarflexing; degrees in, N m out)."""
    phi = -dorsiflexion_deg
    m = math.exp(2.1016 - 0.0843 * phi - 0.0176 * knee_deg) - math.exp(-7.9763 + 0.1949 * phi + 0.0008 * knee_deg) - 1.792
    return -m


@pytest.mark.parametrize("knee_deg", [15.0, 30.0, 45.0, 90.0])
def test_riener_edrich_rmse_at_other_knee_angles(tmp_path, knee_deg):
    bm = _builder()
    model_file = tmp_path / f"knee{knee_deg:g}.json"
    model_file.write_text(bm.dumps(bm.build(knee_deg=knee_deg)[0]))
    assert ankle.Model.from_file(model_file).name.endswith(f"knee{knee_deg:g}")
    out = tmp_path / "out"
    _ankle._reproduce(out, str(model_file), quiet=True)
    rows = [r for r in csv.DictReader((out / "passive_moment_angle.csv").open()) if r["sweep"] == "ankle"]
    pts = [(float(r["qa_deg"]), float(r["torque_ankle"])) for r in rows]
    pts = [(qa, t) for qa, t in pts if -40.0 <= qa <= 20.0]
    assert len(pts) == 61
    # The CSV's own reference column is the same formula, computed in Rust.
    for r in rows:
        qa = float(r["qa_deg"])
        assert float(r["riener_edrich_dorsiflexing"]) == pytest.approx(riener_edrich_dorsiflexing(qa, knee_deg), abs=1e-4)
    rmse = math.sqrt(sum((t - riener_edrich_dorsiflexing(qa, knee_deg)) ** 2 for qa, t in pts) / len(pts))
    assert rmse <= 5.0, f"knee {knee_deg}: RMSE {rmse:.2f} N m"
