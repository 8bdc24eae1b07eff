//! The landmarks file: named points in a scan's coordinates, the meshes they were picked on,
//! and how the scan's axes map to the model frame `O` (docs/model-builder.md).

use indexmap::IndexMap;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{AnkleError, Result};
use crate::spec::{Frame, Side};

/// The `format` value of a landmarks file.
pub const LANDMARKS_FORMAT: &str = "ankle-landmarks";

/// How the scan's coordinates relate to `O`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AxesSpec {
    /// `"model"`: the coordinates are already `O`'s (x to the subject's right, y anterior,
    /// z superior; origin at the ankle joint centre).
    Named(String),
    /// `O` from four landmarks: origin at `origin`, z towards `superior`, x along
    /// `medial → lateral` made perpendicular to z (so x is lateral in the file's convention).
    Landmarks {
        origin: String,
        superior: String,
        medial: String,
        lateral: String,
    },
}

/// Where a mesh file sits in the scan: `p_scan = rotation · p_file + translation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshPlacement {
    pub frame: Frame,
    #[serde(default = "identity3")]
    pub rotation: [[f64; 3]; 3],
    #[serde(default)]
    pub translation: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

fn identity3() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

impl MeshPlacement {
    pub fn rotation(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.rotation[i][j])
    }

    /// The mesh in the scan's coordinates.
    pub fn place(&self, mesh: &crate::mesh::Mesh) -> crate::mesh::Mesh {
        mesh.transformed(&self.rotation(), &Vector3::from(self.translation))
    }
}

/// One named point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Landmark {
    pub position: [f64; 3],
    /// The mesh file it lies on (checked by the builder when it has the meshes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkFile {
    pub format: String,
    pub version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub side: Side,
    /// `"m"` or `"mm"`: the unit of every position and mesh coordinate.
    pub units: String,
    pub axes: AxesSpec,
    #[serde(default)]
    pub meshes: IndexMap<String, MeshPlacement>,
    pub landmarks: IndexMap<String, Landmark>,
}

/// Scan coordinates → model-file coordinates (metres; the right-foot convention a left model
/// file uses too, mirrored at load time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToModel {
    pub rotation: Matrix3<f64>,
    pub origin: Vector3<f64>,
    pub scale: f64,
}

impl ToModel {
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        let v = self.rotation * (self.scale * (Vector3::from(*p) - self.origin));
        [v.x, v.y, v.z]
    }
}

impl LandmarkFile {
    /// Read and check a landmarks file (errors name the field).
    pub fn from_json(text: &str) -> Result<LandmarkFile> {
        let de = &mut serde_json::Deserializer::from_str(crate::text::strip_bom(text));
        let f: LandmarkFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            AnkleError::input(format!("landmarks {path}"), e.into_inner().to_string())
        })?;
        f.check()?;
        Ok(f)
    }

    fn check(&self) -> Result<()> {
        if self.format != LANDMARKS_FORMAT || self.version != 1 {
            return Err(AnkleError::input(
                "landmarks format",
                format!("expected \"{LANDMARKS_FORMAT}\" version 1"),
            ));
        }
        if self.units != "m" && self.units != "mm" {
            return Err(AnkleError::input(
                "landmarks units",
                format!("{:?}: expected \"m\" or \"mm\"", self.units),
            ));
        }
        for (name, l) in &self.landmarks {
            if l.position.iter().any(|c| !c.is_finite()) {
                return Err(AnkleError::input(
                    format!("landmarks.{name}.position"),
                    "not a finite number",
                ));
            }
            if let Some(m) = &l.mesh {
                if !self.meshes.is_empty() && !self.meshes.contains_key(m) {
                    return Err(AnkleError::input(
                        format!("landmarks.{name}.mesh"),
                        format!("{m:?} is not in the meshes table"),
                    ));
                }
            }
        }
        for (name, m) in &self.meshes {
            let ok = m
                .rotation
                .iter()
                .flatten()
                .chain(&m.translation)
                .all(|c| c.is_finite());
            if !ok {
                return Err(AnkleError::input(
                    format!("meshes.{name}"),
                    "not a finite number",
                ));
            }
        }
        if let AxesSpec::Named(n) = &self.axes {
            if n != "model" {
                return Err(AnkleError::input(
                    "landmarks axes",
                    format!("{n:?}: expected \"model\" or {{origin, superior, medial, lateral}}"),
                ));
            }
        }
        self.to_model().map(|_| ())
    }

    /// A landmark's position in the scan (its own units).
    pub fn position(&self, name: &str, used_by: &str) -> Result<[f64; 3]> {
        self.landmarks
            .get(name)
            .map(|l| l.position)
            .ok_or_else(|| AnkleError::model(used_by, format!("unknown landmark {name:?}")))
    }

    /// The map from scan coordinates to model-file coordinates.
    pub fn to_model(&self) -> Result<ToModel> {
        let scale = if self.units == "mm" { 1e-3 } else { 1.0 };
        let mirror = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        match &self.axes {
            AxesSpec::Named(_) => Ok(ToModel {
                // "model" coordinates are the foot's own: a left foot's are mirrored into the file.
                rotation: if self.side == Side::Left {
                    mirror
                } else {
                    Matrix3::identity()
                },
                origin: Vector3::zeros(),
                scale,
            }),
            AxesSpec::Landmarks {
                origin,
                superior,
                medial,
                lateral,
            } => {
                let at = |n: &str| self.position(n, "landmarks axes").map(Vector3::from);
                let o = at(origin)?;
                let z = at(superior)? - o;
                let lat = at(lateral)? - at(medial)?;
                let x = lat - z * (lat.dot(&z) / z.norm_squared().max(f64::MIN_POSITIVE));
                if z.norm() == 0.0 || x.norm() <= 1e-9 * lat.norm() {
                    return Err(AnkleError::input(
                        "landmarks axes",
                        "the superior and medial-lateral directions are degenerate (coincident or parallel landmarks)",
                    ));
                }
                let (z, x) = (z.normalize(), x.normalize());
                // File axes (lateral, anterior, superior): right-handed for a right foot only.
                let y = if self.side == Side::Left {
                    x.cross(&z)
                } else {
                    z.cross(&x)
                };
                Ok(ToModel {
                    rotation: Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]),
                    origin: o,
                    scale,
                })
            }
        }
    }
}
