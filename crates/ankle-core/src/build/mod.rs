//! The model builder: a landmarks file (named points in a scan's coordinates) and an element
//! table (the model file with landmark names where positions go) become a model file in `O`,
//! every position's `source` naming its landmark (docs/model-builder.md).

use nalgebra::{Matrix3, Vector3};
use serde_json::{json, Map, Value};

use crate::error::{AnkleError, Result};
use crate::kinematics::pose;
use crate::mesh::Mesh;
use crate::model::{axis_frame_rotation, Model};
use crate::path::evaluate;
use crate::spec::ModelSpec;

mod landmarks;
mod surface;

pub use landmarks::{AxesSpec, Landmark, LandmarkFile, MeshPlacement, ToModel, LANDMARKS_FORMAT};
pub use surface::distance_to_mesh;

/// The default model's landmarks (gait2392 axes and muscle points, ligament sites on its meshes).
pub const DEFAULT_LANDMARKS_JSON: &str =
    include_str!("../../../../data/default_model.landmarks.json");
/// The default model's element table.
pub const DEFAULT_ELEMENTS_JSON: &str =
    include_str!("../../../../data/default_model.elements.json");

/// Largest distance (m) from a landmark to the surface of the mesh it names.
pub const ON_SURFACE_TOLERANCE: f64 = 1e-3;

/// Round to 9 significant digits, as the model files are written (no negative zero).
pub fn round9(x: f64) -> f64 {
    let y: f64 = format!("{x:.8e}").parse().unwrap_or(x);
    if y == 0.0 {
        0.0
    } else {
        y
    }
}

fn round3(v: [f64; 3]) -> [f64; 3] {
    v.map(round9)
}

/// The source of a value read from landmark `name`: its own source, naming it.
fn landmark_source(name: &str, lm: &Landmark) -> String {
    match &lm.source {
        Some(s) if s.contains(name) => s.clone(),
        Some(s) => format!("{s} (landmark {name})"),
        None => format!("landmark {name}"),
    }
}

struct Ctx<'a> {
    file: &'a LandmarkFile,
    to_model: ToModel,
}

impl Ctx<'_> {
    /// A landmark in model-file coordinates, and its source.
    fn point(&self, name: &str, used_by: &str) -> Result<(Vector3<f64>, String)> {
        let p = self.file.position(name, used_by)?;
        let lm = &self.file.landmarks[name];
        Ok((
            Vector3::from(self.to_model.apply(&p)),
            landmark_source(name, lm),
        ))
    }

    fn name_at<'v>(&self, v: &'v Value, path: &str) -> Result<&'v str> {
        v.as_str()
            .ok_or_else(|| AnkleError::model(path, "expected a landmark name"))
    }
}

fn sourced(value: Value, source: String) -> Value {
    json!({"value": value, "source": source})
}

fn obj_mut<'v>(v: &'v mut Value, path: &str) -> Result<&'v mut Map<String, Value>> {
    v.as_object_mut()
        .ok_or_else(|| AnkleError::model(path, "expected an object"))
}

/// γ, β (degrees) with Rz(γ) Ry(β) e_x = u.
fn axis_angles_deg(u: &Vector3<f64>) -> (f64, f64) {
    (
        u.y.atan2(u.x).to_degrees(),
        (-(u.z.clamp(-1.0, 1.0)).asin()).to_degrees(),
    )
}

/// A joint's unit axis from its two landmarks.
fn axis(ctx: &Ctx, joint: &Value, path: &str) -> Result<(Vector3<f64>, String, String)> {
    let names = joint
        .get("axis")
        .and_then(Value::as_array)
        .filter(|a| a.len() == 2)
        .ok_or_else(|| {
            AnkleError::model(
                format!("{path}.axis"),
                "expected two landmark names [from, to]",
            )
        })?;
    let a = ctx.name_at(&names[0], &format!("{path}.axis[0]"))?;
    let b = ctx.name_at(&names[1], &format!("{path}.axis[1]"))?;
    let d =
        ctx.point(b, &format!("{path}.axis[1]"))?.0 - ctx.point(a, &format!("{path}.axis[0]"))?.0;
    if d.norm() == 0.0 {
        return Err(AnkleError::model(
            format!("{path}.axis"),
            format!("landmarks {a} and {b} coincide"),
        ));
    }
    Ok((d.normalize(), a.to_string(), b.to_string()))
}

fn text(joint: &Value, key: &str, path: &str) -> Result<String> {
    joint
        .get(key)
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| AnkleError::model(format!("{path}.{key}"), "expected a string"))
}

/// `kinematics` of the element table (axes and centres as landmarks) → the model file's.
fn kinematics(ctx: &Ctx, kin: &mut Value) -> Result<()> {
    let ankle = kin.get("ankle").cloned().unwrap_or(Value::Null);
    let (ua, a0, a1) = axis(ctx, &ankle, "kinematics.ankle")?;
    let src = text(&ankle, "source", "kinematics.ankle")?;
    let origin_name = ctx.name_at(
        ankle.get("origin").unwrap_or(&Value::Null),
        "kinematics.ankle.origin",
    )?;
    let (oa, oa_src) = ctx.point(origin_name, "kinematics.ankle.origin")?;
    let (ga, ba) = axis_angles_deg(&ua);
    let along = format!("axis from landmark {a0} to {a1}");
    let ankle_spec = json!({
        "gamma_deg": sourced(json!(round9(ga)), format!("{src}; {along}, gamma = atan2(u_y, u_x)")),
        "beta_deg": sourced(json!(round9(ba)), format!("{src}; {along}, beta = -asin(u_z)")),
        "origin": sourced(json!(round3(oa.into())), oa_src),
    });
    let sub = kin.get("subtalar").cloned().unwrap_or(Value::Null);
    let (us, s0, s1) = axis(ctx, &sub, "kinematics.subtalar")?;
    let src = text(&sub, "source", "kinematics.subtalar")?;
    let centre = ctx.name_at(
        sub.get("origin").unwrap_or(&Value::Null),
        "kinematics.subtalar.origin",
    )?;
    let (os, os_src) = ctx.point(centre, "kinematics.subtalar.origin")?;
    // The format gives the subtalar axis and centre in the ankle frame (docs/model-format.md).
    let ra: Matrix3<f64> = *axis_frame_rotation(ga.to_radians(), ba.to_radians()).matrix();
    let (gs, bs) = axis_angles_deg(&(ra.transpose() * us));
    let t_as = ra.transpose() * (os - oa);
    let along = format!("axis from landmark {s0} to {s1} in the ankle frame (u = R_0a^T u_s)");
    let sub_spec = json!({
        "gamma_deg": sourced(json!(round9(gs)), format!("{src}; {along}, gamma = atan2(u_y, u_x)")),
        "beta_deg": sourced(json!(round9(bs)), format!("{src}; {along}, beta = -asin(u_z)")),
        "origin_in_ankle": sourced(json!(round3(t_as.into())), format!("{os_src}, in the ankle frame: R_0a^T (p - t_0a)")),
    });
    let k = obj_mut(kin, "kinematics")?;
    k.insert("ankle".into(), ankle_spec);
    k.insert("subtalar".into(), sub_spec);
    let foot = obj_mut(
        k.get_mut("foot")
            .ok_or_else(|| AnkleError::model("kinematics.foot", "missing"))?,
        "kinematics.foot",
    )?;
    let name = foot
        .get("origin")
        .and_then(Value::as_str)
        .ok_or_else(|| AnkleError::model("kinematics.foot.origin", "expected a landmark name"))?
        .to_string();
    let (of, s) = ctx.point(&name, "kinematics.foot.origin")?;
    foot.insert("origin".into(), sourced(json!(round3(of.into())), s));
    Ok(())
}

/// Replace each path point's `landmark` by its `position` (a given `position` stays).
fn paths(ctx: &Ctx, list: &mut Value, what: &str) -> Result<()> {
    let items = list
        .as_array_mut()
        .ok_or_else(|| AnkleError::model(what, "expected a list"))?;
    for (i, el) in items.iter_mut().enumerate() {
        let Some(points) = el.get_mut("path").and_then(Value::as_array_mut) else {
            continue; // the model's own check names the missing path
        };
        for (j, pt) in points.iter_mut().enumerate() {
            let at = format!("{what}[{i}].path[{j}]");
            let o = obj_mut(pt, &at)?;
            if let Some(name) = o.remove("landmark") {
                let name = ctx.name_at(&name, &format!("{at}.landmark"))?.to_string();
                let (p, s) = ctx.point(&name, &format!("{at}.landmark"))?;
                o.insert("position".into(), sourced(json!(round3(p.into())), s));
            }
        }
    }
    Ok(())
}

/// A ligament whose slack length is its length at a pose ("taut at").
struct TautAt {
    index: usize,
    qa_deg: f64,
    qs_deg: f64,
    source: String,
}

fn taut_at(ligaments: &mut Value) -> Result<Vec<TautAt>> {
    let mut out = Vec::new();
    for (i, l) in ligaments.as_array_mut().into_iter().flatten().enumerate() {
        let at = format!("ligaments[{i}].resting_length");
        let Some(rl) = l.get_mut("resting_length") else {
            continue;
        };
        let Some(pose) = rl.get("taut_at_deg").cloned() else {
            continue;
        };
        let angle = |k: &str| {
            pose.get(k)
                .and_then(Value::as_f64)
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    AnkleError::model(
                        format!("{at}.taut_at_deg.{k}"),
                        "expected a number (degrees)",
                    )
                })
        };
        out.push(TautAt {
            index: i,
            qa_deg: angle("ankle")?,
            qs_deg: angle("subtalar")?,
            source: text(rl, "source", &at)?,
        });
        *rl = json!(1.0); // placeholder until the geometry is compiled
    }
    Ok(out)
}

/// Build a model from a landmarks file and an element table (JSON text).
pub fn build_model(landmarks: &LandmarkFile, elements: &str) -> Result<ModelSpec> {
    let mut doc: Value =
        serde_json::from_str(crate::text::strip_bom(elements)).map_err(|e| AnkleError::Parse {
            line: e.line(),
            column: e.column(),
            message: format!("element table: {e}"),
        })?;
    let ctx = Ctx {
        file: landmarks,
        to_model: landmarks.to_model()?,
    };
    let root = obj_mut(&mut doc, "element table")?;
    if root.contains_key("side") {
        return Err(AnkleError::model(
            "side",
            "the side comes from the landmarks file; remove it from the element table",
        ));
    }
    root.insert(
        "side".into(),
        serde_json::to_value(landmarks.side).unwrap_or_default(),
    );
    let mut kin = root.remove("kinematics").unwrap_or(Value::Null);
    kinematics(&ctx, &mut kin)?;
    root.insert("kinematics".into(), kin);
    let mut ligs = root.remove("ligaments").unwrap_or(json!([]));
    paths(&ctx, &mut ligs, "ligaments")?;
    let taut = taut_at(&mut ligs)?;
    root.insert("ligaments".into(), ligs);
    let mut muscles = root.remove("muscles").unwrap_or(json!([]));
    paths(&ctx, &mut muscles, "muscles")?;
    root.insert("muscles".into(), muscles);
    let text = serde_json::to_string(&doc).unwrap_or_default();
    let mut spec = ModelSpec::from_json(&text)?;
    let model = Model::from_spec(spec.clone())?;
    for t in taut {
        let path = &model.ligaments[t.index].path;
        let neutral = evaluate(path, &pose(&model, 0.0, 0.0), &model.reference_point).length;
        let taut_len = if t.qa_deg == 0.0 && t.qs_deg == 0.0 {
            neutral
        } else {
            let p = pose(&model, t.qa_deg.to_radians(), t.qs_deg.to_radians());
            evaluate(path, &p, &model.reference_point).length
        };
        let rl = &mut spec.ligaments[t.index].resting_length;
        rl.value = round9(taut_len);
        rl.source = Some(format!(
            "{}; neutral length {:.2} mm, neutral strain {:+.1} %",
            t.source,
            neutral * 1e3,
            100.0 * (neutral / taut_len - 1.0)
        ));
    }
    Model::from_spec(spec.clone())?;
    Ok(spec)
}

/// Check that each landmark naming a mesh lies on it (within [`ON_SURFACE_TOLERANCE`]);
/// `meshes` are the files of the landmarks' `meshes` table, in their own coordinates.
pub fn check_on_meshes(landmarks: &LandmarkFile, meshes: &[(String, Mesh)]) -> Result<()> {
    let scale = landmarks.to_model()?.scale;
    for (name, lm) in &landmarks.landmarks {
        let Some(file) = &lm.mesh else { continue };
        let Some((_, mesh)) = meshes.iter().find(|(n, _)| n == file) else {
            return Err(AnkleError::input(
                format!("landmarks.{name}.mesh"),
                format!("mesh {file:?} is not in the mesh folder"),
            ));
        };
        let placed = match landmarks.meshes.get(file) {
            Some(p) => p.place(mesh),
            None => mesh.clone(),
        };
        let d = distance_to_mesh(&placed, &lm.position) * scale;
        if d > ON_SURFACE_TOLERANCE {
            return Err(AnkleError::input(
                format!("landmarks.{name}.position"),
                format!(
                    "{:.2} mm from the surface of {file} (at most {:.1} mm)",
                    d * 1e3,
                    ON_SURFACE_TOLERANCE * 1e3
                ),
            ));
        }
    }
    Ok(())
}
