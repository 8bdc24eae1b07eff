//! The 3-D viewer and the landmark picker: one self-contained HTML file each (no network, works
//! from `file://`). The core computes where everything is ([`ankle_core::scene`]); this module
//! writes it as JSON into the page, whose small WebGL script (`viewer.js`) only draws.

use std::path::Path;

use ankle_core::build::{LandmarkFile, DEFAULT_LANDMARKS_JSON};
use ankle_core::mesh::Mesh;
use ankle_core::scene::{scene, ElementKind};
use ankle_core::spec::{Frame, Side};
use ankle_core::{AnkleError, Model};
use serde_json::{json, Value};

mod frames;
mod pick;

pub use frames::{frames_from_columns, frames_from_table, Frames};
pub use pick::{pick_html, PickOptions};

const TEMPLATE: &str = include_str!("template.html");
const VIEWER_JS: &str = include_str!("viewer.js");

/// The gait2392 bone meshes of the default model (data/sources/geometry, CC BY 3.0).
const DEFAULT_MESHES: [(&str, &str); 4] = [
    (
        "r_tibia.vtp",
        include_str!("../../../../data/sources/geometry/r_tibia.vtp"),
    ),
    (
        "r_fibula.vtp",
        include_str!("../../../../data/sources/geometry/r_fibula.vtp"),
    ),
    (
        "r_talus.vtp",
        include_str!("../../../../data/sources/geometry/r_talus.vtp"),
    ),
    (
        "r_foot.vtp",
        include_str!("../../../../data/sources/geometry/r_foot.vtp"),
    ),
];

/// Largest page the viewer writes (the mesh and frame data; a 2-s result at 100 Hz is ~1 MB).
pub const MAX_PAGE_BYTES: usize = 200 << 20;

/// A bone surface in the scan's coordinates and the body it rides on.
#[derive(Debug, Clone)]
pub struct BoneMesh {
    pub file: String,
    pub frame: Frame,
    /// In the landmarks file's (scan) coordinates.
    pub mesh: Mesh,
}

/// Meshes and the map from their coordinates to the model's.
#[derive(Debug, Clone)]
pub struct MeshSet {
    pub landmarks: LandmarkFile,
    pub meshes: Vec<BoneMesh>,
}

impl MeshSet {
    /// The gait2392 meshes, placed as the default landmarks file says.
    pub fn default_set() -> Result<MeshSet, AnkleError> {
        let landmarks = LandmarkFile::from_json(DEFAULT_LANDMARKS_JSON)?;
        let mut meshes = Vec::new();
        for (file, text) in DEFAULT_MESHES {
            let mesh = ankle_core::mesh::parse_vtp_text(text, file)?;
            meshes.push(BoneMesh {
                file: file.to_string(),
                frame: landmarks.meshes[file].frame,
                mesh: place(&landmarks, file, &mesh),
            });
        }
        Ok(MeshSet { landmarks, meshes })
    }

    /// The meshes a landmarks file's `meshes` table names, read from `dir`.
    pub fn from_dir(
        dir: &Path,
        landmarks: LandmarkFile,
        max_bytes: u64,
    ) -> Result<MeshSet, AnkleError> {
        if landmarks.meshes.is_empty() {
            return Err(AnkleError::input(
                "landmarks meshes",
                "the landmarks file lists no meshes (file name → frame)",
            ));
        }
        let mut meshes = Vec::new();
        for (file, placement) in &landmarks.meshes {
            let name = Path::new(file);
            if name.components().count() != 1 || name.file_name().is_none() {
                return Err(AnkleError::input(
                    format!("meshes.{file}"),
                    "a mesh is named by its file name in the mesh folder",
                ));
            }
            let mesh = Mesh::from_file(&dir.join(name), max_bytes)?;
            meshes.push(BoneMesh {
                file: file.clone(),
                frame: placement.frame,
                mesh: place(&landmarks, file, &mesh),
            });
        }
        Ok(MeshSet { landmarks, meshes })
    }

    /// Every mesh in the model's coordinates (`O` at neutral, the model's own side).
    fn in_model(&self, side: Side) -> Result<Vec<(String, Frame, Mesh)>, AnkleError> {
        let to = self.landmarks.to_model()?;
        let mirror = side == Side::Left;
        Ok(self
            .meshes
            .iter()
            .map(|b| {
                let vertices = b
                    .mesh
                    .vertices
                    .iter()
                    .map(|v| {
                        let p = to.apply(v);
                        [if mirror { -p[0] } else { p[0] }, p[1], p[2]]
                    })
                    .collect();
                let mesh = Mesh {
                    vertices,
                    triangles: b.mesh.triangles.clone(),
                };
                (b.file.clone(), b.frame, mesh)
            })
            .collect())
    }
}

fn place(landmarks: &LandmarkFile, file: &str, mesh: &Mesh) -> Mesh {
    match landmarks.meshes.get(file) {
        Some(p) => p.place(mesh),
        None => mesh.clone(),
    }
}

/// `x` rounded to `1/scale` (keeps the page small; 0.01 mm is far below what is drawn).
fn r(x: f64, scale: f64) -> Value {
    json!((x * scale).round() / scale)
}

/// A mesh as flat arrays: vertex coordinates in mm, triangle indices.
pub(crate) fn mesh_json(name: &str, frame: Frame, m: &Mesh, scale_mm: f64) -> Value {
    let v: Vec<Value> = m
        .vertices
        .iter()
        .flat_map(|p| p.iter().map(|c| r(c * scale_mm, 100.0)).collect::<Vec<_>>())
        .collect();
    let t: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    json!({"name": name, "frame": frame.name(), "vertices": v, "triangles": t})
}

fn element_forces_range(forces: &[Vec<f64>], kinds: &[ElementKind], kind: ElementKind) -> f64 {
    let max = forces
        .iter()
        .flat_map(|f| {
            f.iter()
                .zip(kinds)
                .filter(|(_, k)| **k == kind)
                .map(|(v, _)| *v)
        })
        .fold(0.0f64, f64::max);
    if max > 0.0 {
        max
    } else {
        1.0
    }
}

/// The viewer page for `model` over `frames` (a still, neutral view when it has one pose and
/// no forces), with `meshes` drawn on their bodies.
pub fn view_html(
    model: &Model,
    frames: &Frames,
    meshes: &MeshSet,
    title: &str,
) -> Result<String, AnkleError> {
    let angles: Vec<(f64, f64)> = frames
        .qa
        .iter()
        .copied()
        .zip(frames.qs.iter().copied())
        .collect();
    let sc = scene(model, &angles)?;
    let kinds: Vec<ElementKind> = sc.elements.iter().map(|e| e.kind).collect();
    let n_el = kinds.len();
    let points_per_frame: usize = sc.frames[0].points.iter().map(Vec::len).sum();
    let mesh_bytes: usize = meshes
        .meshes
        .iter()
        .map(|b| b.mesh.vertices.len() * 3 * 9 + b.mesh.triangles.len() * 3 * 7)
        .sum();
    let estimate = sc.frames.len() * (points_per_frame * 3 + n_el + 30) * 9 + mesh_bytes;
    if estimate > MAX_PAGE_BYTES {
        return Err(AnkleError::input(
            "frames",
            format!(
                "{} frames and the meshes would make a page of about {} MB (at most {} MB): take every k-th row (--every) or decimate the meshes",
                sc.frames.len(),
                estimate >> 20,
                MAX_PAGE_BYTES >> 20
            ),
        ));
    }
    let elements: Vec<Value> = sc
        .elements
        .iter()
        .map(|e| {
            json!({"name": e.name, "full_name": e.full_name,
                   "kind": if e.kind == ElementKind::Ligament { "ligament" } else { "muscle" }})
        })
        .collect();
    let out_frames: Vec<Value> = sc
        .frames
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let pts: Vec<Vec<Value>> = f
                .points
                .iter()
                .map(|p| p.iter().flat_map(|c| c.iter().map(|x| r(x * 1e3, 100.0))).collect())
                .collect();
            let mm = |pl: &[f64; 12]| -> Vec<Value> {
                pl.iter()
                    .enumerate()
                    .map(|(i, x)| if i % 4 == 3 { r(x * 1e3, 1000.0) } else { r(*x, 1e7) })
                    .collect()
            };
            let forces: Vec<Value> = frames
                .forces
                .as_ref()
                .map(|fs| fs[k].iter().map(|x| r(*x, 100.0)).collect())
                .unwrap_or_default();
            json!({
                "t": frames.times[k], "qa_deg": r(f.qa.to_degrees(), 1e4), "qs_deg": r(f.qs.to_degrees(), 1e4),
                "talus": mm(&f.talus), "foot": mm(&f.foot), "points": pts, "forces": forces,
                "subtalar_origin": f.subtalar_origin.iter().map(|x| r(x * 1e3, 1000.0)).collect::<Vec<_>>(),
                "subtalar_axis": f.subtalar_axis.iter().map(|x| r(*x, 1e7)).collect::<Vec<_>>(),
            })
        })
        .collect();
    let meshes_json: Vec<Value> = meshes
        .in_model(model.side)?
        .iter()
        .map(|(n, fr, m)| mesh_json(n, *fr, m, 1e3))
        .collect();
    let ranges = frames.forces.as_ref().map(|fs| {
        json!({"ligament": element_forces_range(fs, &kinds, ElementKind::Ligament),
               "muscle": element_forces_range(fs, &kinds, ElementKind::Muscle)})
    });
    let data = json!({
        "mode": "view",
        "title": title,
        "side": if model.side == Side::Left { "left" } else { "right" },
        "elements": elements,
        "ankle_axis": {"origin": sc.ankle_origin.iter().map(|x| x * 1e3).collect::<Vec<_>>(), "axis": sc.ankle_axis},
        "meshes": meshes_json,
        "frames": out_frames,
        "force_range": ranges,
    });
    Ok(page(title, &data))
}

/// The HTML page: the template with the data (as JSON) and the script inlined.
pub(crate) fn page(title: &str, data: &Value) -> String {
    // "</" inside a <script> would end it; "<\/" is the same JSON string.
    let data = serde_json::to_string(data)
        .unwrap_or_default()
        .replace("</", "<\\/");
    let title = title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    // Split at the markers of the template, so nothing in the data is taken for one.
    let mut out = String::with_capacity(TEMPLATE.len() + data.len() + VIEWER_JS.len());
    let mut rest = TEMPLATE;
    for (marker, text) in [
        ("__TITLE__", title.as_str()),
        ("__DATA__", &data),
        ("__SCRIPT__", VIEWER_JS),
    ] {
        let (head, tail) = rest.split_once(marker).unwrap_or((rest, ""));
        out.push_str(head);
        out.push_str(text);
        rest = tail;
    }
    out.push_str(rest);
    out
}
