"""The viewer and the picker in a real browser: headless Chromium (Debian's `chromium`), driven
over the DevTools protocol. Skipped, saying so, where no Chromium is installed (.ci/run
installs it)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import ankle
from ankle.viewer import find_chromium

REPO = Path(__file__).resolve().parent.parent
GEOMETRY = REPO / "data" / "sources" / "geometry"
LANDMARKS = REPO / "data" / "default_model.landmarks.json"
ELEMENTS = REPO / "data" / "default_model.elements.json"
CHROMIUM = find_chromium()

pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium installed (apt-get install -y chromium, or set ANKLE_CHROMIUM): browser tests skipped",
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _cdp import Browser, decode_png  # noqa: E402


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    downloads = tmp_path_factory.mktemp("downloads")
    b = Browser(CHROMIUM, 1024, 768, downloads=str(downloads))
    b.downloads = downloads
    yield b
    b.close()


@pytest.fixture(scope="module")
def step_result():
    # 0.4 s of a dorsiflexing moment step: the foot moves, the tensions change.
    t = np.linspace(0.0, 0.4, 41)
    return ankle.simulate(ankle.Model.default(), t, moment=np.column_stack(
        [np.where(t > 0.05, 5.0, 0.0), np.zeros_like(t), np.zeros_like(t)]))


def status(b: Browser) -> dict:
    return json.loads(b.eval("document.getElementById('status').textContent"))


def non_white_fraction(img: np.ndarray) -> float:
    return float(np.mean(np.any(img[..., :3] < 235, axis=-1)))


def test_the_view_opens_without_errors_and_draws_every_element(browser, step_result, tmp_path):
    page = ankle.view(ankle.Model.default(), step_result, tmp_path / "step.html")
    browser.open(page.as_uri())
    s = status(browser)
    assert browser.console_errors() == []
    assert s["ok"] and s["mode"] == "view" and s["frames"] == 41
    model = ankle.Model.default()
    n = len(model.ligament_names) + len(model.muscle_names)
    assert s["elements"] == n and s["drawn"] == n
    img = browser.screenshot()
    assert non_white_fraction(img) > 0.05, "the screenshot is blank"
    assert len(np.unique(img[..., :3].reshape(-1, 3), axis=0)) > 200


def _overlays_blank(b: Browser, img: np.ndarray, scale: float) -> np.ndarray:
    """The picture with the page's panels (legend, colour bars, slider) painted white."""
    out = img.copy()
    for el in ("legend", "bar", "panel"):
        r = b.eval(f"(() => {{ const r = document.getElementById('{el}').getBoundingClientRect();"
                   " return [r.x, r.y, r.width, r.height]; })()")
        x0, y0 = int(r[0] * scale) - 2, int(r[1] * scale) - 2
        out[max(y0, 0):int((r[1] + r[3]) * scale) + 3, max(x0, 0):int((r[0] + r[2]) * scale) + 3] = 255
    return out


def test_every_element_line_is_on_the_screenshot(browser, step_result, tmp_path):
    """Bones hidden, one element drawn at a time: each of the model's elements puts its own
    line on the screenshot."""
    page = ankle.view(ankle.Model.default(), step_result, tmp_path / "step.html")
    browser.open(page.as_uri() + "#bones=0&frame=40")
    n = browser.eval("JSON.parse(document.getElementById('scene-data').textContent).elements.length")
    browser.eval("ankleView.only(-1)")
    empty = _overlays_blank(browser, browser.screenshot(), 0.5)
    assert non_white_fraction(empty) == 0.0, "something is drawn with no element shown"
    drawn = []
    for e in range(n):
        browser.eval(f"ankleView.only({e})")
        img = _overlays_blank(browser, browser.screenshot(), 0.5)
        drawn.append(int(np.sum(np.any(img[..., :3] < 200, axis=-1))))
    assert min(drawn) >= 10, drawn
    assert len(drawn) == 24


def test_the_slider_moves_the_foot_and_hover_names_the_element(browser, step_result, tmp_path):
    page = ankle.view(ankle.Model.default(), step_result, tmp_path / "step.html")
    browser.open(page.as_uri())
    first = browser.screenshot()
    browser.eval("ankleView.setFrame(40)")
    assert status(browser)["frame"] == 40
    last = browser.screenshot()
    assert np.mean(np.any(first != last, axis=-1)) > 0.001, "the last frame looks like the first"
    # hover the middle of tibialis anterior's first segment
    x, y = browser.eval("""(() => { const d = JSON.parse(document.getElementById('scene-data').textContent);
        const e = d.elements.findIndex(e => e.name === 'tib_ant'), p = d.frames[40].points[e];
        const a = ankleView.screenOf([p[0], p[1], p[2]]), b = ankleView.screenOf([p[3], p[4], p[5]]);
        const t = 0.8; return [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]; })()""")
    browser.move(x, y)
    tip = browser.eval("document.getElementById('tip').textContent")
    force = step_result["tib_ant.tendon_force"][40]
    assert "tib_ant" in tip and f"{force:.1f} N" in tip, tip


def test_a_model_alone_shows_the_neutral_pose(browser, tmp_path):
    page = ankle.view(ankle.Model.default(), None, tmp_path / "neutral.html")
    browser.open(page.as_uri())
    s = status(browser)
    assert browser.console_errors() == [] and s["frames"] == 1 and s["drawn"] == 24
    assert "neutral pose" in browser.eval("document.getElementById('legend').textContent")


def test_png_frames_without_a_display(step_result, tmp_path):
    ankle.view(ankle.Model.default(), step_result, tmp_path / "v.html", png=tmp_path / "png", png_frames=2)
    shots = sorted((tmp_path / "png").glob("frame_*.png"))
    assert [p.name for p in shots] == ["frame_00000.png", "frame_00040.png"]
    for p in shots:
        assert non_white_fraction(decode_png(p.read_bytes())) > 0.05


# ----------------------------------------------------------------------------- picker
def _cli() -> list:
    exe = REPO / "target" / "debug" / "ankle"
    if exe.is_file():
        return [str(exe)]
    return ["cargo", "run", "-q", "-p", "ankle-cli", "--bin", "ankle", "--"]


def _start_file(tmp_path: Path, left: bool) -> tuple[Path, dict]:
    """The default landmarks without the ligament sites (to be clicked), optionally mirrored as
    a left foot's scan; and the full file the clicks should give."""
    full = json.loads(LANDMARKS.read_text())
    if left:
        full["side"] = "left"
        for lm in full["landmarks"].values():
            lm["position"][0] = -lm["position"][0]
        for m in full["meshes"].values():
            m["rotation"][0] = [-v for v in m["rotation"][0]]
            m["translation"][0] = -m["translation"][0]
    start = json.loads(json.dumps(full))
    start["landmarks"] = {k: v for k, v in full["landmarks"].items() if "mesh" not in v}
    path = tmp_path / ("start_left.json" if left else "start.json")
    path.write_text(json.dumps(start))
    return path, full


@pytest.mark.parametrize("left", [False, True], ids=["right", "mirrored-left"])
def test_scripted_clicks_give_the_landmarks_and_the_model(browser, tmp_path, left):
    start, full = _start_file(tmp_path, left)
    page = tmp_path / "pick.html"
    subprocess.run([*_cli(), "model", "pick", "--meshes", str(GEOMETRY), "--landmarks", str(start),
                    "-o", str(page)], check=True, cwd=REPO, capture_output=True)
    browser.open(page.as_uri() + "#snap=1")
    assert browser.console_errors() == []
    todo = [k for k, v in full["landmarks"].items() if "mesh" in v]
    # A wrong click first, then the landmark redone.
    first = todo[0]
    wrong = full["landmarks"][todo[-1]]
    browser.eval(f"ankleView.select({json.dumps(first)})")
    x, y = browser.eval(f"ankleView.lookAtPoint({json.dumps(wrong['position'])}, {json.dumps(wrong['mesh'])})")
    browser.click(x, y)
    assert browser.eval(f"ankleView.picked({json.dumps(first)})") is not None
    for name in todo:
        lm = full["landmarks"][name]
        browser.eval(f"ankleView.select({json.dumps(name)})")
        x, y = browser.eval(f"ankleView.lookAtPoint({json.dumps(lm['position'])}, {json.dumps(lm['mesh'])})")
        browser.click(x, y)
        got = browser.eval(f"ankleView.picked({json.dumps(name)})")
        assert got is not None and got["mesh"] == lm["mesh"], name
        assert np.allclose(got["position"], lm["position"], rtol=0, atol=1e-12), name
    browser.eval("ankleView.showAllMeshes()")
    # Download through the page's own button.
    target = browser.downloads / "landmarks.json"
    target.unlink(missing_ok=True)
    x, y = browser.eval("(() => { const r = document.getElementById('download').getBoundingClientRect();"
                        " return [r.x + r.width / 2, r.y + r.height / 2]; })()")
    browser.click(x, y)
    for _ in range(200):
        if target.is_file() and target.stat().st_size > 0:
            break
        time.sleep(0.05)
    picked = json.loads(target.read_text())
    assert picked["side"] == ("left" if left else "right")
    assert set(picked["landmarks"]) == set(full["landmarks"])
    for name, lm in full["landmarks"].items():
        assert np.allclose(picked["landmarks"][name]["position"], lm["position"], rtol=0, atol=1e-12), name
    # Building from the download gives the model the full file gives.
    out = tmp_path / "built.json"
    kept = tmp_path / "picked.json"
    kept.write_text(json.dumps(picked))
    subprocess.run([*_cli(), "model", "build", "--landmarks", str(kept), "--elements", str(ELEMENTS),
                    "--meshes", str(GEOMETRY), "-o", str(out)], check=True, cwd=REPO, capture_output=True)
    expected_file = tmp_path / "full.json"
    expected_file.write_text(json.dumps(full))
    built = ankle.Model.from_file(str(out))
    expected = ankle.build_model(expected_file, ELEMENTS)
    assert built.side == ("left" if left else "right")
    a, b = json.loads(built.to_json()), json.loads(expected.to_json())
    for la, lb in zip(a["ligaments"], b["ligaments"]):
        for pa, pb in zip(la["path"], lb["path"]):
            assert np.allclose(pa["position"]["value"], pb["position"]["value"], rtol=0, atol=1e-9)
        assert la["resting_length"]["value"] == pytest.approx(lb["resting_length"]["value"], rel=1e-8)
    default = json.loads(ankle.Model.default().to_json())
    for la, lb in zip(a["ligaments"], default["ligaments"]):
        assert la["resting_length"]["value"] == pytest.approx(lb["resting_length"]["value"], rel=1.01e-8)
