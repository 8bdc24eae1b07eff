"""Progress of long runs: ``progress=True`` (a line on stderr) or a callable
``f(finished, total)``, for :func:`ankle.simulate` and :func:`ankle.prescribe` (output times
written) and the batches (trajectories finished).

The computation runs without the GIL; the calling thread calls the callback at the start,
every 0.1 s while it runs and at the end. An exception from the callback stops the run as
Ctrl-C does, and is raised.
"""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Optional, Union

from .errors import InputError

#: ``progress=``: ``True`` for a line on stderr, or ``f(finished, total)``.
Progress = Union[None, bool, Callable[[int, int], Any]]


class StderrProgress:
    """``progress=True``: one line on stderr, rewritten in place, e.g.
    ``simulate_batch: 412/1000 trajectories (41 %), 2.1 s, ~3.0 s left``; ends with a newline
    when everything has finished (or, through :meth:`close`, when the run failed)."""

    def __init__(self, label: str, unit: str = "trajectories", stream: Any = None) -> None:
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.perf_counter()
        self.width = 0
        self.open = False

    def __call__(self, finished: int, total: int) -> None:
        elapsed = time.perf_counter() - self.start
        pct = 100.0 * finished / total if total else 100.0
        line = f"\r{self.label}: {finished}/{total} {self.unit} ({pct:.0f} %), {elapsed:.1f} s"
        if 0 < finished < total:
            line += f", ~{elapsed * (total - finished) / finished:.1f} s left"
        # Blank out what is left of a longer previous line.
        self.width, pad = len(line), " " * max(0, self.width - len(line))
        self.open = finished < total
        self.stream.write(line + pad + ("" if self.open else "\n"))
        self.stream.flush()

    def close(self) -> None:
        """End an unfinished line (a run that raised), so what follows starts on its own."""
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False


@contextmanager
def watch(progress: Progress, label: str, unit: str) -> Iterator[Optional[Callable[[int, int], Any]]]:
    """The callback for ``progress=`` (``None`` for no progress) while the run lasts; a
    stderr line left unfinished by a run that raised is ended on the way out."""
    if progress is None or progress is False:
        yield None
        return
    if progress is True:
        line = StderrProgress(label, unit)
        try:
            yield line
        finally:
            line.close()
        return
    if not callable(progress):
        raise InputError(
            f"input `progress`: must be True, False, None or a callable f(finished, total), "
            f"got {progress!r}"
        )
    yield progress
