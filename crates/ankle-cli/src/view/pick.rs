//! The landmark picker page: the meshes in the scan's coordinates, the landmarks an element
//! table needs (listed, clicked on the bone, redone, downloaded as a landmarks file).

use ankle_core::build::{AxesSpec, LandmarkFile};
use ankle_core::AnkleError;
use serde_json::{json, Value};

use super::{page, MeshSet};

/// What the picker starts from.
#[derive(Debug, Clone)]
pub struct PickOptions {
    pub title: String,
}

/// Landmark names an element table refers to, in order, with a group and a description.
fn needed(elements: &Value, axes: &AxesSpec) -> Result<Vec<(String, String, String)>, AnkleError> {
    let mut out: Vec<(String, String, String)> = Vec::new();
    let mut push = |name: &Value, group: &str, what: String| -> Result<(), AnkleError> {
        let n = name
            .as_str()
            .ok_or_else(|| AnkleError::model(group, "expected a landmark name"))?;
        if !out.iter().any(|(m, _, _)| m == n) {
            out.push((n.to_string(), group.to_string(), what));
        }
        Ok(())
    };
    if let AxesSpec::Landmarks {
        origin,
        superior,
        medial,
        lateral,
    } = axes
    {
        for (n, what) in [
            (origin, "origin of O: the ankle joint centre"),
            (superior, "a point up the tibia's long axis (knee centre)"),
            (medial, "medial malleolus (tip)"),
            (lateral, "lateral malleolus (tip)"),
        ] {
            push(&json!(n), "scan axes", what.to_string())?;
        }
    }
    let kin = &elements["kinematics"];
    for joint in ["ankle", "subtalar"] {
        for (i, end) in ["from", "to"].iter().enumerate() {
            push(
                &kin[joint]["axis"][i],
                "joint axes",
                format!("{joint} axis, {end} point"),
            )?;
        }
        push(
            &kin[joint]["origin"],
            "joint axes",
            format!("{joint} joint centre"),
        )?;
    }
    push(
        &kin["foot"]["origin"],
        "joint axes",
        "foot frame origin".into(),
    )?;
    for kind in ["ligaments", "muscles"] {
        for el in elements[kind].as_array().into_iter().flatten() {
            let name = el["name"].as_str().unwrap_or("?");
            let points = el["path"].as_array().cloned().unwrap_or_default();
            for (j, pt) in points.iter().enumerate() {
                if let Some(l) = pt.get("landmark") {
                    let frame = pt["frame"].as_str().unwrap_or("?");
                    push(
                        l,
                        &format!("{kind}: {name}"),
                        format!(
                            "{name} point {} of {} (on the {frame})",
                            j + 1,
                            points.len()
                        ),
                    )?;
                }
            }
        }
    }
    Ok(out)
}

/// The picker page for `meshes` (in the scan's coordinates), listing what `elements` needs;
/// the landmarks already in `meshes.landmarks` are shown as placed.
pub fn pick_html(
    meshes: &MeshSet,
    elements: &str,
    opts: &PickOptions,
) -> Result<String, AnkleError> {
    let el: Value = serde_json::from_str(ankle_core::text::strip_bom(elements)).map_err(|e| {
        AnkleError::Parse {
            line: e.line(),
            column: e.column(),
            message: format!("element table: {e}"),
        }
    })?;
    let lm: &LandmarkFile = &meshes.landmarks;
    let needed: Vec<Value> = needed(&el, &lm.axes)?
        .into_iter()
        .map(|(name, group, what)| {
            let description = lm
                .landmarks
                .get(&name)
                .and_then(|l| l.description.clone())
                .unwrap_or(what);
            json!({"name": name, "group": group, "description": description})
        })
        .collect();
    let mesh_json: Vec<Value> = meshes
        .meshes
        .iter()
        .map(|b| {
            // Full precision: a snapped pick is the vertex itself.
            let v: Vec<f64> = b.mesh.vertices.iter().flatten().copied().collect();
            let t: Vec<u32> = b.mesh.triangles.iter().flatten().copied().collect();
            json!({"name": b.file, "frame": b.frame.name(), "vertices": v, "triangles": t})
        })
        .collect();
    let data = json!({
        "mode": "pick",
        "title": opts.title,
        "side": lm.side,
        "units": lm.units,
        "axes": lm.axes,
        "placements": lm.meshes,
        "meshes": mesh_json,
        "needed": needed,
        "initial": lm.landmarks,
    });
    Ok(page(&opts.title, &data))
}
