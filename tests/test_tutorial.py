"""``docs/tutorial.md`` runs as written: its ``sh`` and ``python`` blocks, in order, in a scratch
folder holding the repository's ``data/`` (the ``sh install`` block is what scripts/test does
before pytest: build the CLI, install the package). The shell blocks call ``ankle``: the newest
cargo build in target/ (or $ANKLE_CLI, or PATH), put first on PATH."""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path
from typing import List, Tuple

import pytest

from test_examples import _cli

ROOT = Path(__file__).resolve().parent.parent
TUTORIAL = ROOT / "docs" / "tutorial.md"

FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```\s*$", re.S | re.M)


def blocks(text: str) -> List[Tuple[str, str]]:
    """(info string, body) of every fenced block, in order."""
    return [(m.group(1).strip(), m.group(2)) for m in FENCE.finditer(text)]


def test_blocks_are_found_and_tagged() -> None:
    found = blocks(TUTORIAL.read_text())
    tags = [t for t, _ in found]
    assert tags.count("sh install") == 1
    assert tags.count("sh") >= 6 and tags.count("python") >= 4
    assert set(tags) <= {"sh", "sh install", "python"}, tags
    # The steps the issue asks for are all there.
    text = "".join(body for _, body in found)
    for step in ["ankle simulate", "prescribe", "simulate_batch", "ankle.plot", "import-osim",
                 "ankle reproduce", "cargo install --locked", 'pip install ".[plot]"']:
        assert step in text, step


def test_tutorial_runs_as_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib")
    exe = _cli()
    if exe is None:
        pytest.skip("no `ankle` binary (cargo build -p ankle-cli)")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "ankle").symlink_to(Path(exe).resolve())
    work = tmp_path / "work"
    work.mkdir()
    (work / "data").symlink_to(ROOT / "data")
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(work)
    namespace: dict = {"__name__": "tutorial"}
    for k, (tag, body) in enumerate(blocks(TUTORIAL.read_text())):
        if tag == "sh":
            r = subprocess.run(["bash", "-euo", "pipefail", "-c", body], capture_output=True,
                               text=True, timeout=900)
            assert r.returncode == 0, f"block {k}:\n{body}\n{r.stdout}\n{r.stderr}"
        elif tag == "python":
            exec(compile(body, f"{TUTORIAL.name}, block {k}", "exec"), namespace)
    import matplotlib.pyplot as plt

    plt.close("all")
    runs = work / "runs"
    # What the page says the commands give.
    step = (runs / "step.csv").read_text().splitlines()
    assert len(step) == 1 + 501, "a forward run of the four-row file reports every 1 ms"
    assert "euler_x_deg" in step[0].split(",")
    assert len((runs / "euler.csv").read_text().splitlines()) == 1 + 26, "the motion's own times"
    assert json.loads((runs / "euler.json").read_text())["trajectories"][0]["status"] == "ok"
    assert (runs / "sweep.png").stat().st_size > 1000
    assert sorted(p.name for p in (runs / "batch").iterdir()) == [
        "ankle_motion.csv", "euler_motion.csv", "excitation.csv", "moment_step.csv", "summary.csv"]
    assert json.loads((runs / "gait2392.json").read_text())["ligaments"], "with the 12 ligaments"
    assert "checks pass" in (runs / "report" / "report.md").read_text()
    b = namespace["b"]
    levels = namespace["levels"]
    assert b["euler_x_deg"].shape == (len(levels), 251)
    # More tibialis anterior dorsiflexes the foot more: the sweep is monotone in the level.
    final = b["euler_x_deg"][:, -1]
    assert (final[1:] > final[:-1]).all(), final
    # Gravity off: under the same moment the foot dorsiflexes further (its weight plantarflexes it).
    with_g = namespace["step"]["euler_x_deg"][-1]
    without = ankle_read(runs / "step_no_gravity.csv")["euler_x_deg"][-1]
    assert without > with_g


def ankle_read(path: Path):  # type: ignore[no-untyped-def]
    import ankle

    return ankle.read_table(path)
