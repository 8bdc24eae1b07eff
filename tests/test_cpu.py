"""The pre-import CPU check (ankle/_cpu.py): what the module was compiled to use, against the
CPU's flags, and the error a CPU without them gets instead of an illegal instruction."""

from __future__ import annotations

import importlib.util
import platform

import pytest

from ankle import _cpu

X86 = platform.machine().lower() in ("x86_64", "amd64")
ORIGIN = importlib.util.find_spec("ankle._ankle").origin


@pytest.mark.skipif(not X86, reason="the list exists only on x86-64")
def test_the_compiled_list_is_read_and_this_cpu_has_all_of_it():
    compiled = _cpu.compiled_features(ORIGIN)
    # The workspace's default level (x86-64-v3) in Rust's names; the CPU running the tests
    # was the one it was checked against at import, so nothing is missing.
    for name in compiled:
        assert name in {
            "cmpxchg16b", "popcnt", "sse3", "ssse3", "sse4.1", "sse4.2", "avx", "avx2",
            "bmi1", "bmi2", "f16c", "fma", "lzcnt", "movbe", "xsave",
        }, name
    flags = _cpu.cpu_flags()
    if flags is not None:
        assert _cpu.missing_features(compiled, flags) == []
    _cpu.check()


def test_cpuinfo_names_are_mapped_and_missing_ones_reported():
    flags = {"pni", "sse4_1", "sse4_2", "cx16", "abm", "avx", "fma", "popcnt"}
    compiled = ["sse3", "sse4.1", "sse4.2", "cmpxchg16b", "lzcnt", "avx", "avx2", "fma", "bmi2"]
    assert _cpu.missing_features(compiled, flags) == ["avx2", "bmi2"]
    assert _cpu.missing_features([], set()) == []


@pytest.mark.skipif(not X86, reason="the check applies on x86-64")
def test_a_cpu_without_the_level_gets_an_import_error_naming_what_is_missing():
    flags = _cpu.cpu_flags() or set(_cpu.compiled_features(ORIGIN))
    with pytest.raises(ImportError) as info:
        _cpu.check(flags - {"avx2", "fma"})
    message = str(info.value)
    assert "avx2" in message and "fma" in message
    assert "target-cpu=x86-64" in message


def test_cpuinfo_without_a_flags_line_or_file_reads_as_unknown(tmp_path):
    assert _cpu.cpu_flags(str(tmp_path / "absent")) is None
    f = tmp_path / "cpuinfo"
    f.write_text("processor\t: 0\nmodel name\t: x\n")
    assert _cpu.cpu_flags(str(f)) is None
    f.write_text("processor\t: 0\nflags\t\t: fpu avx2 fma\n\nflags\t: other\n")
    assert _cpu.cpu_flags(str(f)) == {"fpu", "avx2", "fma"}

