"""3-D views of the model in the browser, PNG frames, and the model builder.

:func:`view` writes the same self-contained HTML page as ``ankle view`` (no network, works from
``file://``): the bones, both joint axes, every ligament and muscle path coloured by tension
(colour bars in N), a time slider and play button, each element's name and tension on hover. A
model without a result shows its neutral pose. The page is written by the Rust extension, so the
view needs no extra Python package; PNG frames are screenshots by a headless Chromium (no
display), found as ``$ANKLE_CHROMIUM`` or ``chromium`` on ``PATH``.

:func:`build_model` turns a landmarks file and an element table into a model
(``ankle model build``; docs/model-builder.md).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import List, Optional, Tuple, Union

import numpy as np

from . import _ankle
from ._ankle import Model
from .errors import AnkleIOError, InputError
from .files import Table
from .simulation import SimulationResult

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["view", "build_model", "find_chromium", "chromium_args"]


def find_chromium() -> Optional[str]:
    """The Chromium to drive: ``$ANKLE_CHROMIUM``, else the first usual name on ``PATH``."""
    env = os.environ.get("ANKLE_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def chromium_args(profile: str, width: int, height: int) -> List[str]:
    """Headless Chromium with software WebGL (SwiftShader): no display, GPU or network."""
    return [
        "--headless",
        "--no-sandbox",
        "--hide-scrollbars",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--ignore-gpu-blocklist",
        "--no-first-run",
        "--disable-extensions",
        "--virtual-time-budget=3000",
        f"--user-data-dir={profile}",
        f"--window-size={width},{height}",
    ]


def view(
    model: Optional[Model] = None,
    result: Union[SimulationResult, Table, None] = None,
    path: PathLike = "view.html",
    *,
    meshes: Optional[PathLike] = None,
    landmarks: Optional[PathLike] = None,
    every: int = 1,
    title: str = "",
    png: Optional[PathLike] = None,
    png_frames: int = 5,
    png_size: Tuple[int, int] = (1024, 768),
) -> Path:
    """Write the viewer page of ``result`` (or of the model's neutral pose) to ``path``.

    ``model`` defaults to :meth:`Model.default`; ``result`` is a :class:`SimulationResult` or a
    :class:`Table` read from a result file (time, qa, qs and the tension columns). ``meshes``
    is a folder of bone meshes named in the ``landmarks`` file's ``meshes`` table (default:
    gait2392's). ``every`` keeps every k-th row. With ``png`` (a folder), ``png_frames`` evenly
    spaced frames are also saved as PNG (headless Chromium). Returns the page's path.

    >>> import ankle, numpy as np
    >>> r = ankle.simulate(ankle.Model.default(), np.linspace(0, 0.1, 11))
    >>> ankle.view(result=r, path="step.html")  # doctest: +SKIP
    PosixPath('step.html')
    """
    model = model if model is not None else Model.default()
    columns = data = None
    if result is not None:
        columns = list(result.columns)
        data = np.ascontiguousarray(result.data, dtype=np.float64)
    html = _ankle._view_html(
        model,
        columns,
        data,
        every,
        None if meshes is None else os.fspath(meshes),
        None if landmarks is None else os.fspath(landmarks),
        title,
    )
    out = Path(path)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, out)
    if png is not None:
        n = 1 if data is None else len(range(0, data.shape[0], every))
        _screenshots(out, Path(png), n, png_frames, png_size)
    return out


def _screenshots(page: Path, folder: Path, n_frames: int, count: int, size: Tuple[int, int]) -> None:
    chromium = find_chromium()
    if chromium is None:
        raise InputError("input `png`: no Chromium found (install chromium, or set ANKLE_CHROMIUM)")
    if not 1 <= count <= 10_000:
        raise InputError("input `png_frames`: expected 1 to 10000")
    folder.mkdir(parents=True, exist_ok=True)
    count = min(count, n_frames)
    url = page.resolve().as_uri()
    with tempfile.TemporaryDirectory() as profile:
        for i in range(count):
            k = i * (n_frames - 1) // (count - 1) if count > 1 else 0
            shot = folder / f"frame_{k:05d}.png"
            run = subprocess.run(
                [chromium, *chromium_args(profile, *size), f"--screenshot={shot}", f"{url}#frame={k}"],
                capture_output=True,
                text=True,
                timeout=120,
            )
            if not shot.is_file():
                raise AnkleIOError(f"{shot}: Chromium wrote no screenshot ({run.returncode}): {run.stderr[-300:]}")


def build_model(landmarks: PathLike, elements: Optional[PathLike] = None) -> Model:
    """A model from a landmarks file and an element table (the default model's when omitted):
    what ``ankle model build`` writes."""
    lm = Path(landmarks).read_text(encoding="utf-8")
    el = None if elements is None else Path(elements).read_text(encoding="utf-8")
    return Model.from_json(_ankle._build_model(lm, el))
