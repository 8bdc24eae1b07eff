"""``python -m ankle``: the main job without the Rust CLI installed.

``python -m ankle reproduce --out DIR`` runs the paper's experiments on the embedded default model
(the same code as ``ankle reproduce``); any other command is forwarded to the ``ankle`` binary
when it is on PATH.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from typing import List, Optional

from . import _ankle
from .errors import AnkleError


def _reproduce(argv: List[str]) -> int:
    p = argparse.ArgumentParser(
        prog="python -m ankle reproduce",
        description="Run the paper's experiments; write CSVs, SVG figures and report.md.",
        epilog="Example: python -m ankle reproduce --out results",
    )
    p.add_argument("--out", default="results", help="output directory (created if missing)")
    p.add_argument("--model", default=None, help="model file (default: the embedded model)")
    p.add_argument("--left", action="store_true", help="use the mirror image (left foot)")
    p.add_argument("--trial", default=None, help="robot trial CSV for experiment 4")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    a = p.parse_args(argv)
    try:
        _ankle._reproduce(a.out, a.model, a.left, a.trial, a.quiet)
    except AnkleError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] == "reproduce":
        return _reproduce(args[1:])
    exe = shutil.which("ankle")
    if exe is None:
        print(
            "usage: python -m ankle reproduce [--out DIR]\n"
            "Other commands need the `ankle` binary: cargo install --locked --path crates/ankle-cli",
            file=sys.stderr,
        )
        return 2
    return subprocess.call([exe, *args])


if __name__ == "__main__":
    sys.exit(main())
