"""The instruction-set check that runs before the compiled module does.

On x86-64 the extension is built for the x86-64-v3 level (AVX2, FMA, BMI2: see
docs/decisions.md), and on an older CPU its first vector instruction would kill the
interpreter. So ``import ankle`` first reads the list of features the module was compiled to
use (an exported symbol, read through ctypes without running any of its code), compares it
with the CPU's flags in ``/proc/cpuinfo`` (Linux), and raises an ImportError naming what is
missing. Elsewhere, or when a list cannot be read, it stays out of the way.
"""

from __future__ import annotations

import ctypes
import importlib.util
import platform
from collections.abc import Iterable

#: Rust's feature names where ``/proc/cpuinfo`` spells them differently.
_CPUINFO_NAME = {
    "sse3": "pni",
    "sse4.1": "sse4_1",
    "sse4.2": "sse4_2",
    "cmpxchg16b": "cx16",
    "lzcnt": "abm",
}

_SYMBOL = "ANKLE_COMPILED_X86_FEATURES"
_SYMBOL_BYTES = 160


def compiled_features(library_path: str) -> list[str]:
    """The x86-64 features the compiled module at ``library_path`` was built to use."""
    lib = ctypes.CDLL(library_path)
    raw = (ctypes.c_char * _SYMBOL_BYTES).in_dll(lib, _SYMBOL).value
    text = raw.decode("ascii")
    return text.split(",") if text else []


def cpu_flags(cpuinfo: str = "/proc/cpuinfo") -> set[str] | None:
    """The first processor's flags, or None where the file is not there (not Linux)."""
    try:
        with open(cpuinfo, encoding="ascii", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "flags":
                    return set(value.split())
    except OSError:
        return None
    return None


def missing_features(compiled: Iterable[str], flags: set[str]) -> list[str]:
    """The compiled-in features whose flag this CPU does not report."""
    return [f for f in compiled if _CPUINFO_NAME.get(f, f) not in flags]


def requirement_message(missing: list[str]) -> str:
    """The error for a CPU without ``missing`` (the Rust side's words)."""
    return (
        "this build of ankle needs the x86-64-v3 instruction set (AVX2, FMA, BMI2; Intel "
        "Haswell or AMD Excavator and later), and this CPU lacks "
        + ", ".join(missing)
        + '. Rebuild it for the baseline x86-64 level: RUSTFLAGS="-C target-cpu=x86-64" '
        "pip install . (results agree to round-off, at lower speed)"
    )


def check(flags: set[str] | None = None) -> None:
    """Raise ImportError if this CPU lacks a feature the compiled module was built to use."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    if flags is None:
        flags = cpu_flags()
    if flags is None:
        return
    spec = importlib.util.find_spec("ankle._ankle")
    if spec is None or spec.origin is None:
        return
    try:
        compiled = compiled_features(spec.origin)
    except (OSError, ValueError):
        return
    missing = missing_features(compiled, flags)
    if missing:
        raise ImportError(requirement_message(missing))
