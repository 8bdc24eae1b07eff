//! `ankle_core::build`: landmarks + element table → model file.

use std::path::PathBuf;

use ankle_core::build::{
    build_model, check_on_meshes, AxesSpec, LandmarkFile, DEFAULT_ELEMENTS_JSON,
    DEFAULT_LANDMARKS_JSON,
};
use ankle_core::mesh::Mesh;
use ankle_core::model::DEFAULT_MODEL_JSON;
use ankle_core::spec::{ModelSpec, Side};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;
use serde_json::Value;

fn default_landmarks() -> LandmarkFile {
    LandmarkFile::from_json(DEFAULT_LANDMARKS_JSON).unwrap()
}

/// Every difference of two model documents: numbers beyond `rtol` (or `atol`), other values.
fn differences(a: &Value, b: &Value, rtol: f64, atol: f64, at: &str, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let (kx, ky): (Vec<_>, Vec<_>) = (x.keys().collect(), y.keys().collect());
            if kx != ky {
                out.push(format!("{at}: keys {kx:?} != {ky:?}"));
                return;
            }
            for k in x.keys() {
                differences(&x[k], &y[k], rtol, atol, &format!("{at}.{k}"), out);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differences(u, v, rtol, atol, &format!("{at}[{i}]"), out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() > atol + rtol * y.abs() {
                out.push(format!("{at}: {x} != {y}"));
            }
        }
        _ if a != b => out.push(format!("{at}: {a} != {b}")),
        _ => {}
    }
}

fn assert_same(built: &ModelSpec, expected: &ModelSpec, rtol: f64, atol: f64) {
    let (a, b) = (
        serde_json::to_value(built).unwrap(),
        serde_json::to_value(expected).unwrap(),
    );
    let mut bad = Vec::new();
    differences(&a, &b, rtol, atol, "", &mut bad);
    assert!(
        bad.is_empty(),
        "{} differences:\n{}",
        bad.len(),
        bad[..bad.len().min(12)].join("\n")
    );
}

#[test]
fn the_default_landmarks_and_elements_rebuild_the_default_model() {
    let built = build_model(&default_landmarks(), DEFAULT_ELEMENTS_JSON).unwrap();
    let expected = ModelSpec::from_json(DEFAULT_MODEL_JSON).unwrap();
    // The model file holds 9 significant digits and the builder rounds the same way; a slack
    // length is computed on the file's (rounded) axes here and on the .osim's by
    // tools/build_model.py, ~1e-10 apart, which can move the 9th digit by one (1e-8 relative).
    assert_same(&built, &expected, 1.01e-8, 1e-15);
}

#[test]
fn every_position_source_names_its_landmark() {
    let lm = default_landmarks();
    let built = build_model(&lm, DEFAULT_ELEMENTS_JSON).unwrap();
    let elements: Value = serde_json::from_str(DEFAULT_ELEMENTS_JSON).unwrap();
    for kind in ["ligaments", "muscles"] {
        for (i, el) in elements[kind].as_array().unwrap().iter().enumerate() {
            for (j, pt) in el["path"].as_array().unwrap().iter().enumerate() {
                let name = pt["landmark"].as_str().unwrap();
                let spec_pt = if kind == "ligaments" {
                    &built.ligaments[i].path[j]
                } else {
                    &built.muscles[i].path[j]
                };
                let src = spec_pt.position.source.as_deref().unwrap();
                assert!(
                    src.contains(name),
                    "{kind}[{i}].path[{j}]: {src:?} lacks {name}"
                );
            }
        }
    }
}

#[test]
fn a_mirrored_scan_of_a_left_foot_builds_the_left_model() {
    let mut lm = default_landmarks();
    lm.side = Side::Left;
    for l in lm.landmarks.values_mut() {
        l.position[0] = -l.position[0];
    }
    let built = build_model(&lm, DEFAULT_ELEMENTS_JSON).unwrap();
    let mut expected = ModelSpec::from_json(DEFAULT_MODEL_JSON).unwrap();
    expected.side = Side::Left;
    assert_same(&built, &expected, 1.01e-8, 1e-15);
}

/// The default landmarks as a scan would hold them: in mm, rotated and shifted, with the four
/// axis landmarks that put `O` back.
fn as_scan(rot: Rotation3<f64>, shift: Vector3<f64>, left: bool) -> LandmarkFile {
    let mut lm = default_landmarks();
    let mirror = if left { -1.0 } else { 1.0 };
    let to_scan = |p: [f64; 3]| {
        let q = rot * Vector3::new(mirror * p[0], p[1], p[2]) * 1e3 + shift;
        [q.x, q.y, q.z]
    };
    for l in lm.landmarks.values_mut() {
        l.position = to_scan(l.position);
    }
    // The malleoli differ in x alone, so medial → lateral is O's x (the foot's lateral).
    let extra = [
        ("knee_centre", [0.0, 0.0, 0.4]),
        ("medial_malleolus", [-0.03, 0.004, -0.01]),
        ("lateral_malleolus", [0.035, 0.004, -0.01]),
    ];
    for (name, p) in extra {
        let mut l = lm.landmarks["ankle_centre"].clone();
        l.position = to_scan(p);
        lm.landmarks.insert(name.to_string(), l);
    }
    lm.units = "mm".into();
    lm.side = if left { Side::Left } else { Side::Right };
    lm.axes = AxesSpec::Landmarks {
        origin: "ankle_centre".into(),
        superior: "knee_centre".into(),
        medial: "medial_malleolus".into(),
        lateral: "lateral_malleolus".into(),
    };
    lm
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// Where the scan lies, and its units, do not change the model.
    #[test]
    fn the_model_does_not_depend_on_the_scans_placement(
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in -3.0f64..3.0,
        shift in prop::array::uniform3(-500.0f64..500.0),
        left in any::<bool>(),
    ) {
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 0.1);
        let rot = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let built = build_model(&as_scan(rot, Vector3::from(shift), left), DEFAULT_ELEMENTS_JSON).unwrap();
        let mut expected = ModelSpec::from_json(DEFAULT_MODEL_JSON).unwrap();
        expected.side = if left { Side::Left } else { Side::Right };
        // Rounding of the rotated coordinates: 1e-9 m on positions, 1e-7 relative elsewhere.
        assert_same(&built, &expected, 1e-6, 1e-8);
    }
}

#[test]
fn an_unknown_landmark_is_named_with_the_element_that_uses_it() {
    let text = DEFAULT_ELEMENTS_JSON.replacen(
        "\"landmark\": \"lat_malleolus_anterior\"",
        "\"landmark\": \"no_such_point\"",
        1,
    );
    let e = build_model(&default_landmarks(), &text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ligaments[0].path[0]") && e.contains("no_such_point"),
        "{e}"
    );
}

#[test]
fn a_side_in_the_element_table_and_degenerate_axes_are_refused() {
    let text = DEFAULT_ELEMENTS_JSON.replacen('{', "{\"side\": \"right\",", 1);
    let e = build_model(&default_landmarks(), &text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("side"), "{e}");
    let mut lm = as_scan(Rotation3::identity(), Vector3::zeros(), false);
    let m = lm.landmarks["medial_malleolus"].clone();
    lm.landmarks.insert("lateral_malleolus".into(), m);
    let text = serde_json::to_string(&lm).unwrap();
    let e = LandmarkFile::from_json(&text).unwrap_err().to_string();
    assert!(e.contains("axes") && e.contains("degenerate"), "{e}");
}

#[test]
fn a_landmark_off_its_mesh_is_refused_naming_it() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/sources/geometry");
    let lm = default_landmarks();
    let meshes: Vec<(String, Mesh)> = lm
        .meshes
        .keys()
        .map(|f| (f.clone(), Mesh::from_file(&dir.join(f), 1 << 24).unwrap()))
        .collect();
    check_on_meshes(&lm, &meshes).unwrap();
    let mut off = lm.clone();
    // 10 mm lateral of the fibula's anterior border: off the bone.
    off.landmarks
        .get_mut("lat_malleolus_anterior")
        .unwrap()
        .position[0] += 0.01;
    let e = check_on_meshes(&off, &meshes).unwrap_err().to_string();
    assert!(
        e.contains("lat_malleolus_anterior") && e.contains("mm from the surface"),
        "{e}"
    );
}
