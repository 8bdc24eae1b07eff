"""``python -m ankle reproduce`` writes the report, figures and data of every experiment."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def test_python_m_ankle_reproduce(tmp_path: Path) -> None:
    out = tmp_path / "results"
    r = subprocess.run(
        [sys.executable, "-m", "ankle", "reproduce", "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    assert "checks pass" in report
    for name in ["passive_moment_angle", "active_motions", "supination_ligaments", "robot_trial"]:
        assert (out / f"{name}.svg").stat().st_size > 1000
        assert (out / f"{name}.csv").stat().st_size > 100
    # The figures the README shows are those of the current model, byte for byte (regenerate
    # with `ankle reproduce --out results && cp results/*.svg docs/figures/`).
    committed = sorted(FIGURES.glob("*.svg"))
    assert [p.name for p in committed] == sorted(p.name for p in out.glob("*.svg"))
    stale = [p.name for p in committed if p.read_bytes() != (out / p.name).read_bytes()]
    assert not stale, f"docs/figures differ from a fresh run: {stale}"
    # The check tables name what each measure is, and a threshold check has no reference value.
    assert "| difference (model − reference, in the unit) | relative error | log10(model / reference) |" in report
    assert "| 0.000 | 0.000 |" not in report


def test_two_runs_write_the_same_figures(tmp_path: Path) -> None:
    """The figures are deterministic: two runs give the same bytes (report.md differs only in its
    run times)."""
    for k in range(2):
        r = subprocess.run(
            [sys.executable, "-m", "ankle", "reproduce", "--out", str(tmp_path / str(k)), "-q"],
            capture_output=True, text=True, timeout=600,
        )
        assert r.returncode == 0, r.stderr
    for p in sorted((tmp_path / "0").glob("*.svg")) + sorted((tmp_path / "0").glob("*.csv")):
        assert p.read_bytes() == (tmp_path / "1" / p.name).read_bytes(), p.name


def test_bad_trial_file_is_a_clear_error(tmp_path: Path) -> None:
    bad = tmp_path / "trial.csv"
    bad.write_text("time,moment_x\n0,abc\n")
    r = subprocess.run(
        [sys.executable, "-m", "ankle", "reproduce", "--out", str(tmp_path / "o"), "--trial", str(bad), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 1
    assert "trial.csv" in r.stderr


if __name__ == "__main__":  # pragma: no cover
    pytest.main([__file__])
