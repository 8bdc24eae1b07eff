"""Model loading, serialisation, mirroring and validation errors (the exception tree)."""
from __future__ import annotations

import copy
import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import ankle
from conftest import LIGAMENTS, set_value

MUSCLES = {
    "tib_ant", "ext_dig", "ext_hal", "per_tert", "per_brev", "per_long",
    "tib_post", "flex_dig", "flex_hal", "soleus", "med_gas", "lat_gas",
}


# ------------------------------------------------------------------------------------ loading
@pytest.mark.parametrize("factory", [ankle.Model.default, ankle.Model.default_knee60])
def test_default_models_load_with_the_papers_elements(factory):
    m = factory()
    assert m.side == "right"
    assert m.ligament_names == LIGAMENTS
    assert len(m.muscle_names) == 12
    assert set(m.muscle_names) == MUSCLES  # 11 muscles, gastrocnemius as two heads
    # [qa, qs, qa_dot, qs_dot, 12 Maxwell stretches, 12 fibre lengths, 12 activations]
    assert m.n_states == 4 + 12 + 12 + 12 == len(m.state_names)
    assert m.state_names[:4] == ["qa", "qs", "qa_dot", "qs_dot"]
    assert m.state_names[4:16] == [f"{n}.branch_stretch" for n in LIGAMENTS]
    rom = np.asarray(m.range_of_motion)
    assert rom.shape == (2, 2)
    assert np.all(rom[:, 0] < 0) and np.all(rom[:, 1] > 0)
    # ROM norms of the model file (DF 20, PF 50 deg; the subtalar range in rad, < 60 deg)
    np.testing.assert_allclose(rom[0], np.radians([-50.0, 20.0]))
    assert np.all(np.abs(rom) < np.radians(60))


def test_knee60_differs_only_where_it_should(model):
    k = ankle.Model.default_knee60()
    assert k != model
    assert k.ligament_names == model.ligament_names
    assert k.muscle_names == model.muscle_names
    dk, dm = json.loads(k.to_json()), json.loads(model.to_json())
    assert dk["ligaments"] == dm["ligaments"]
    assert dk["kinematics"] == dm["kinematics"]
    changed = [a["name"] for a, b in zip(dk["muscles"], dm["muscles"]) if a != b]
    assert set(changed) <= {"med_gas", "lat_gas"} and changed


# ---------------------------------------------------------------------------- serialisation
@pytest.mark.parametrize("factory", [ankle.Model.default, ankle.Model.default_knee60])
def test_json_round_trip_is_lossless(factory):
    m = factory()
    text = m.to_json()
    m2 = ankle.Model.from_json(text)
    assert m2 == m
    assert m2.to_json() == text
    assert json.loads(text)["schema_version"] == 1


def test_file_round_trip(model, tmp_path):
    p = tmp_path / "sub dir" / "model ä.json"
    p.parent.mkdir()
    model.to_file(p)  # PathLike
    assert ankle.Model.from_file(p) == model
    assert ankle.Model.from_file(str(p)) == model  # str
    assert json.loads(p.read_text(encoding="utf-8")) == json.loads(model.to_json())


def test_pickle_round_trip(model, left):
    for m in (model, left, ankle.Model.default_knee60()):
        m2 = pickle.loads(pickle.dumps(m))
        assert m2 == m
        assert m2.side == m.side
        np.testing.assert_array_equal(m2.euler_xyz(0.2, -0.1), m.euler_xyz(0.2, -0.1))


def test_bare_numbers_are_accepted(model_doc, model):
    """A user's edit may drop the sources: {"value": x, "source": s} -> x means the same model."""
    lig = model_doc["ligaments"][0]
    lig["resting_length"] = lig["resting_length"]["value"]
    m = ankle.Model.from_json(json.dumps(model_doc))
    np.testing.assert_array_equal(
        ankle.curves.ligament_force(m, "ATaFL", [0.05, 0.1]),
        ankle.curves.ligament_force(model, "ATaFL", [0.05, 0.1]),
    )
    assert json.loads(m.to_json())["ligaments"][0]["resting_length"] == lig["resting_length"]


# ---------------------------------------------------------------------------------- mirroring
def test_mirrored_twice_is_the_original(model, left):
    assert left.side == "left"
    assert left != model
    assert left.mirrored() == model
    assert left.mirrored().side == "right"
    assert left.ligament_names == model.ligament_names
    assert left.muscle_names == model.muscle_names
    assert ankle.Model.from_json(left.to_json()) == left


def test_mirror_is_the_reflection_x_to_minus_x(model, left):
    S = np.diag([-1.0, 1.0, 1.0, 1.0])
    for qa, qs in [(0.0, 0.0), (0.3, -0.2), (-0.6, 0.4)]:
        np.testing.assert_allclose(left.foot_pose(qa, qs), S @ model.foot_pose(qa, qs) @ S, atol=1e-14)
    np.testing.assert_allclose(left.range_of_motion, model.range_of_motion)


# ------------------------------------------------------------------------- exception tree
def test_exception_tree():
    for cls in (ankle.ModelError, ankle.InputError, ankle.IntegrationError, ankle.NumericalError, ankle.AnkleIOError):
        assert issubclass(cls, ankle.AnkleError)
    assert issubclass(ankle.ModelError, ValueError)
    assert issubclass(ankle.InputError, ValueError)
    assert issubclass(ankle.IntegrationError, RuntimeError)
    assert issubclass(ankle.NumericalError, RuntimeError)
    assert issubclass(ankle.AnkleIOError, OSError)


def _load_error(doc) -> ankle.ModelError:
    with pytest.raises(ankle.ModelError) as ei:
        ankle.Model.from_json(json.dumps(doc))
    assert isinstance(ei.value, ValueError) and isinstance(ei.value, ankle.AnkleError)
    return ei.value


@pytest.mark.parametrize(
    "path, value, words",
    [
        (["ligaments", 1, "resting_length"], -0.01, ["ligaments[1].resting_length", "-0.01"]),
        (["ligaments", 1, "resting_length"], 0.0, ["ligaments[1].resting_length"]),
        (["ligaments", 1, "resting_length"], "abc", ["ligaments[1].resting_length"]),
        (["ligaments", 0, "max_force"], -5.0, ["ligaments[0].max_force"]),
        (["muscles", 3, "max_isometric_force"], -5.0, ["muscles[3].max_isometric_force"]),
        (["ligaments", 1, "path", 0, "frame"], "calcn", ["ligaments[1].path[0].frame", "calcn"]),
        (["muscles", 0, "path", 1, "frame"], "calcn", ["muscles[0].path[1].frame", "calcn"]),
        (["ligaments", 1, "path", 0, "position"], [1.0, 2.0], ["ligaments[1].path[0].position"]),
        (["kinematics", "ankle", "gamma_deg"], None, ["kinematics.ankle.gamma_deg"]),
        (["schema_version"], 2, ["schema_version", "2"]),
        (["schema_version"], "one", ["schema_version"]),
        (["side"], "up", ["side"]),
    ],
)
def test_invalid_field_is_named(model_doc, path, value, words):
    err = _load_error(set_value(model_doc, path, value))
    for w in words:
        assert w in str(err), (w, str(err))


def test_duplicate_names_are_rejected(model_doc):
    doc = copy.deepcopy(model_doc)
    doc["ligaments"][2]["name"] = "ATaFL"
    err = _load_error(doc)
    assert "ligaments[2].name" in str(err) and "duplicate" in str(err) and "ATaFL" in str(err)
    doc = copy.deepcopy(model_doc)
    doc["muscles"][2]["name"] = "tib_ant"
    err = _load_error(doc)
    assert "muscles[2].name" in str(err) and "tib_ant" in str(err)


def test_paths_need_two_points(model_doc):
    model_doc["ligaments"][4]["path"] = model_doc["ligaments"][4]["path"][:1]
    assert "ligaments[4].path" in str(_load_error(model_doc))


def test_missing_section_is_named(model_doc):
    del model_doc["muscles"]
    assert "muscles" in str(_load_error(model_doc))


GAIT2392 = Path(__file__).resolve().parents[1] / "data" / "sources" / "gait2392_thelen2003muscle.osim"


def test_from_osim_imports_gait2392_with_or_without_the_default_ligaments(model):
    bare = ankle.Model.from_osim(GAIT2392)
    assert bare.ligament_names == [] and set(bare.muscle_names) >= {"tib_ant", "soleus"}
    assert bare.n_states == 4 + 2 * len(bare.muscle_names)  # joints, fibres, activations
    with_ligs = ankle.Model.from_osim(GAIT2392, knee_deg=0.0, with_default_ligaments=True)
    assert with_ligs.ligament_names == model.ligament_names
    # The ligaments are the default model's, parameter for parameter.
    ligs = lambda m: json.loads(m.to_json())["ligaments"]  # noqa: E731
    assert ligs(with_ligs) == ligs(model)
    # The muscles and joints are the import's either way; the ligaments add stiffness.
    t = np.linspace(0.0, 0.05, 6)
    for m in (bare, with_ligs):
        r = ankle.simulate(m, t, moment=np.tile([5.0, 0.0, 0.0], (6, 1)))
        assert np.all(np.isfinite(r.data))
    assert ankle.Model.from_osim(GAIT2392, knee_deg=60.0) != bare  # gastrocnemius origins move


def test_from_osim_errors(tmp_path):
    with pytest.raises(ankle.AnkleIOError, match="nope.osim"):
        ankle.Model.from_osim(tmp_path / "nope.osim")
    bad = tmp_path / "bad.osim"
    bad.write_text("<OpenSimDocument><Model></OpenSim")
    with pytest.raises(ankle.AnkleError):
        ankle.Model.from_osim(bad)
    with pytest.raises(ankle.InputError, match="knee_deg"):
        ankle.Model.from_osim(GAIT2392, knee_deg=float("nan"))


def test_missing_file_is_an_io_error(tmp_path):
    missing = tmp_path / "nope.json"
    with pytest.raises(ankle.AnkleIOError) as ei:
        ankle.Model.from_file(missing)
    assert isinstance(ei.value, OSError)
    assert "nope.json" in str(ei.value)
    with pytest.raises(ankle.AnkleIOError):
        ankle.Model.default().to_file(tmp_path / "no such dir" / "m.json")


def test_garbage_file_is_a_model_error(tmp_path):
    p = tmp_path / "garbage.json"
    p.write_bytes(b"\x00\xff\xfe garbage {")
    with pytest.raises(ankle.AnkleError):
        ankle.Model.from_file(p)


@pytest.mark.parametrize(
    "text",
    ["", "not json", "{", "[]", "{}", "null", "42", '"text"', '{"schema_version": 1}',
     '{"schema_version": 1e999}', "[" * 10000 + "]" * 10000, '{"a": ' + "1" * 100000 + "}"],
)
def test_garbage_json_never_crashes(text):
    with pytest.raises(ankle.ModelError):
        ankle.Model.from_json(text)


def test_wrong_types_are_type_errors_not_crashes(model):
    with pytest.raises(TypeError):
        ankle.Model.from_json(42)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        model.euler_xyz("a", 0.0)
    with pytest.raises((TypeError, ankle.InputError)):  # None reads as NaN
        model.foot_pose(None, 0.0)
    assert (model == "not a model") is False


def test_huge_nan_arrays_are_input_errors(model):
    big = np.full(1_000_000, np.nan)
    with pytest.raises(ankle.InputError, match=r"qa\[0\]"):
        model.euler_xyz(big, 0.0)
    with pytest.raises(ankle.InputError, match=r"qs\[0\]"):
        model.foot_pose(0.0, big)
    with pytest.raises(ankle.InputError, match="euler"):
        model.inverse_kinematics(np.full((300_000, 3), np.nan))
    with pytest.raises(ankle.InputError, match="time"):
        ankle.simulate(model, big)
    with pytest.raises(ankle.InputError, match="excitation"):
        ankle.simulate(model, np.linspace(0, 1, 11), excitation=np.full((100_000, 12), np.nan))
    # The interpreter is still fine and the model still works.
    assert model.euler_xyz(0.0, 0.0).shape == (3,)


def test_nan_in_the_middle_is_located(model):
    qa = np.zeros(10)
    qa[7] = np.inf
    with pytest.raises(ankle.InputError, match=r"qa\[7\]"):
        model.euler_xyz(qa, 0.0)
