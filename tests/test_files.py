"""Table files: results saved as the CLI writes them and read back exactly; OpenSim motion
files read with their header; errors name the file (and line and column)."""
from __future__ import annotations

import pathlib

import numpy as np
import pytest

import ankle

DATA = pathlib.Path(__file__).resolve().parent.parent / "data" / "examples" / "cli"


@pytest.fixture(scope="module")
def run(model):
    t = np.linspace(0.0, 0.2, 21)
    return ankle.simulate(model, t, excitation={"tib_ant": 0.4}, moment=np.tile([2.0, 0, 0], (21, 1)))


@pytest.mark.parametrize("suffix, in_degrees", [(".csv", None), (".sto", False), (".mot", False)])
def test_saved_results_read_back_exactly(run, tmp_path, suffix, in_degrees):
    path = tmp_path / f"result{suffix}"
    run.save(path)
    table = ankle.read_table(path)
    assert table.in_degrees is in_degrees and len(table) == 21
    # The CLI's layout, which the result has too: the angles repeated in degrees after euler_z.
    k = run.columns.index("euler_z") + 1
    deg = ["qa_deg", "qs_deg", "euler_x_deg", "euler_y_deg", "euler_z_deg"]
    assert run.columns[k:k + 5] == deg
    assert table.columns == run.columns
    for name in run.columns:  # shortest round-trip decimals: bit for bit
        assert np.array_equal(table[name], run[name]), name
    for name in deg:
        np.testing.assert_allclose(table[name], np.degrees(run[name[:-4]]), rtol=1e-15, atol=0)
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, nothing left behind


def test_storage_header_names_the_file(run, tmp_path):
    run.save(tmp_path / "trial_07.sto")
    head = (tmp_path / "trial_07.sto").read_text().splitlines()[:7]
    assert head[0] == "trial_07" and head[-1] == "endheader"
    assert "nRows=21" in head and "nColumns=66" in head and "inDegrees=no" in head


def test_opensim_motion_drives_a_prescribed_run(model):
    mot = ankle.read_table(DATA / "ankle_motion.mot")
    assert mot.in_degrees is True
    assert mot.columns == ["time", "ankle_angle_r", "subtalar_angle_r"] and len(mot) == 26
    r = ankle.prescribe(model, mot["time"], qa=np.radians(mot["ankle_angle_r"]),
                        qs=np.radians(mot["subtalar_angle_r"]))
    assert np.allclose(r["qa"], np.radians(mot["ankle_angle_r"]))
    csv = ankle.read_table(DATA / "moment_step.csv")  # '#' comment lines are skipped
    assert csv.in_degrees is None and csv.columns[0] == "time" and "moment_x" in csv
    with pytest.raises(KeyError, match="moment_step.csv.*no column 'qa'"):
        csv["qa"]


def test_file_errors(tmp_path, run):
    with pytest.raises(ankle.AnkleIOError, match="nope.csv") as ei:
        ankle.read_table(tmp_path / "nope.csv")
    assert isinstance(ei.value, OSError)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,moment_x\n0,1\n0.1,abc\n")
    with pytest.raises(ankle.InputError, match=r'bad.csv:3:2: not a number "abc"'):
        ankle.read_table(bad)
    semi = tmp_path / "semi.csv"
    semi.write_text("time;moment_x\n0;1\n")
    with pytest.raises(ankle.InputError, match="separated by commas"):
        ankle.read_table(semi)
    binary = tmp_path / "bin.sto"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ankle.InputError, match="not UTF-8"):
        ankle.read_table(binary)
    with pytest.raises(ankle.AnkleIOError, match="cannot write"):
        run.save(tmp_path / "no such dir" / "r.csv")
    with pytest.raises(ankle.InputError, match="2 columns for 3 names"):
        ankle._ankle._save_result(str(tmp_path / "x.csv"), ["a", "b", "c"], np.zeros((4, 2)))
