//! `ankle view`, `ankle model build`, `ankle model pick` (no browser; tests/test_browser.py
//! opens the pages in Chromium).

use std::fs;

use super::{ankle, example};

/// The JSON the page carries.
fn page_data(html: &str) -> serde_json::Value {
    let marker = "type=\"application/json\">";
    let start = html.find(marker).unwrap() + marker.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn a_two_second_result_at_100_hz_makes_a_page_of_reasonable_size() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("step.csv");
    // 2 s of the moment step (its table ends at 0.5 s, held), output every 10 ms: 201 rows.
    let input = dir.path().join("in.csv");
    fs::write(
        &input,
        "time,moment_x,moment_y,moment_z\n0,0,0,0\n0.1,0,0,0\n0.101,5,0,0\n2,5,0,0\n",
    )
    .unwrap();
    ankle()
        .args(["simulate"])
        .arg(&input)
        .args(["--dt", "0.01", "-o"])
        .arg(&csv)
        .assert()
        .success();
    let html_path = dir.path().join("v.html");
    ankle()
        .arg("view")
        .arg(&csv)
        .arg("-o")
        .arg(&html_path)
        .assert()
        .success();
    let html = fs::read_to_string(&html_path).unwrap();
    let size = html.len();
    assert!(size < 3 << 20, "{size} bytes");
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the page must not fetch anything"
    );
    let d = page_data(&html);
    let frames = d["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 201);
    assert_eq!(d["elements"].as_array().unwrap().len(), 24);
    assert_eq!(d["meshes"].as_array().unwrap().len(), 4);
    // Tensions are the result's, element by element.
    let text = fs::read_to_string(&csv).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let c = head
        .iter()
        .position(|h| *h == "soleus.tendon_force")
        .unwrap();
    let e = d["elements"]
        .as_array()
        .unwrap()
        .iter()
        .position(|e| e["name"] == "soleus")
        .unwrap();
    let shown = frames[200]["forces"][e].as_f64().unwrap();
    assert!(
        (shown - last[c]).abs() <= 0.005 + 1e-9,
        "{shown} vs {}",
        last[c]
    );
    eprintln!(
        "2-s result at 100 Hz: page of {:.2} MB",
        size as f64 / 1048576.0
    );
}

#[test]
fn a_model_alone_is_one_neutral_frame_without_tensions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("n.html");
    ankle()
        .args(["view", "--left", "-o"])
        .arg(&out)
        .assert()
        .success();
    let d = page_data(&fs::read_to_string(&out).unwrap());
    assert_eq!(d["frames"].as_array().unwrap().len(), 1);
    assert!(d["force_range"].is_null());
    assert_eq!(d["side"], "left");
    // The left foot's fibula is on the -x side (mirrored meshes).
    let fib = d["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "r_fibula.vtp")
        .unwrap();
    let xs: Vec<f64> = fib["vertices"]
        .as_array()
        .unwrap()
        .iter()
        .step_by(3)
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(xs.iter().sum::<f64>() / (xs.len() as f64) < 0.0);
}

#[test]
fn bad_view_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    fs::write(&bad, "time,x\n0,1\n").unwrap();
    ankle()
        .arg("view")
        .arg(&bad)
        .args(["-o"])
        .arg(dir.path().join("o.html"))
        .assert()
        .failure()
        .stderr(predicates::str::contains("no column qa"));
    // Overwriting the input is refused.
    let csv = dir.path().join("r.csv");
    ankle()
        .arg("simulate")
        .arg(example("moment_step.csv"))
        .arg("-o")
        .arg(&csv)
        .assert()
        .success();
    ankle()
        .arg("view")
        .arg(&csv)
        .arg("-o")
        .arg(&csv)
        .assert()
        .failure()
        .stderr(predicates::str::contains("would overwrite"));
    ankle()
        .arg("view")
        .arg(&csv)
        .args(["--every", "0", "-o"])
        .arg(dir.path().join("o.html"))
        .assert()
        .failure()
        .stderr(predicates::str::contains("--every"));
    ankle()
        .arg("view")
        .arg(&csv)
        .args(["--png", "p", "--png-size", "9x9", "-o"])
        .arg(dir.path().join("o.html"))
        .assert()
        .failure()
        .stderr(predicates::str::contains("--png-size"));
}

#[test]
fn build_from_the_shipped_files_writes_a_model_that_loads_and_names_its_landmarks() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.json");
    ankle()
        .args(["model", "build", "--landmarks"])
        .arg(data.join("default_model.landmarks.json"))
        .arg("--elements")
        .arg(data.join("default_model.elements.json"))
        .arg("--meshes")
        .arg(data.join("sources/geometry"))
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    let m: serde_json::Value = serde_json::from_str(&fs::read_to_string(&out).unwrap()).unwrap();
    let src = m["ligaments"][0]["path"][0]["position"]["source"]
        .as_str()
        .unwrap();
    assert!(src.contains("lat_malleolus_anterior"), "{src}");
    ankle()
        .args(["model", "validate"])
        .arg(&out)
        .assert()
        .success();
    // An element table naming an unknown landmark: the error names the field.
    let text = fs::read_to_string(data.join("default_model.elements.json"))
        .unwrap()
        .replacen(
            "\"landmark\": \"tib_ant_r-P1\"",
            "\"landmark\": \"nowhere\"",
            1,
        );
    let el = dir.path().join("el.json");
    fs::write(&el, text).unwrap();
    ankle()
        .args(["model", "build", "--landmarks"])
        .arg(data.join("default_model.landmarks.json"))
        .arg("--elements")
        .arg(&el)
        .arg("-o")
        .arg(dir.path().join("x.json"))
        .assert()
        .failure()
        .stderr(predicates::str::contains("muscles[0].path[0].landmark"));
}

#[test]
fn the_picker_lists_every_landmark_the_elements_need() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.html");
    ankle()
        .args(["model", "pick", "--meshes"])
        .arg(data.join("sources/geometry"))
        .args(["-o"])
        .arg(&out)
        .assert()
        .success();
    let d = page_data(&fs::read_to_string(&out).unwrap());
    let needed: Vec<&str> = d["needed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["name"].as_str().unwrap())
        .collect();
    // A new scan: the four axis landmarks, then the joints', then every path point's.
    assert_eq!(
        &needed[..4],
        [
            "ankle_centre",
            "knee_centre",
            "medial_malleolus",
            "lateral_malleolus"
        ]
    );
    let landmarks: serde_json::Value = serde_json::from_str(
        &fs::read_to_string(data.join("default_model.landmarks.json")).unwrap(),
    )
    .unwrap();
    for name in landmarks["landmarks"].as_object().unwrap().keys() {
        assert!(needed.contains(&name.as_str()), "{name} not listed");
    }
    assert_eq!(d["meshes"].as_array().unwrap().len(), 4);
    assert_eq!(d["units"], "mm");
}
