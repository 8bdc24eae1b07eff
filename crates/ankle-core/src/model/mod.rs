//! The validated, compiled model: what the pipeline evaluates.
//!
//! [`Model::from_spec`] (in `compile.rs`) checks every field of a [`ModelSpec`] (errors name
//! the field path), converts degrees to radians and, for a left foot, mirrors the geometry
//! (x → −x).

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Vector3};

use crate::error::Result;
use crate::force::{LigamentParams, MuscleCurves, MuscleLaw, MuscleParams};
mod compile;

use crate::spec::{Frame, ModelSpec, Side};

/// The default right-foot model (gait2392 geometry and muscles, literature ligaments).
pub const DEFAULT_MODEL_JSON: &str = include_str!("../../../../data/default_model.json");
/// The same model with the gastrocnemius origins placed for 60° knee flexion.
pub const DEFAULT_MODEL_KNEE60_JSON: &str =
    include_str!("../../../../data/default_model_knee60.json");

/// A revolute joint: unit axis and a point on it, in `O` at the neutral pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    pub axis: Vector3<f64>,
    pub origin: Vector3<f64>,
}

/// Mass properties of one moving body (`O` axes, neutral pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    pub mass: f64,
    pub center_of_mass: Vector3<f64>,
    /// About the centre of mass.
    pub inertia: Matrix3<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    pub frame: Frame,
    /// In `O` at the neutral pose.
    pub position: Vector3<f64>,
}

/// A polyline through points fixed in the tibia, talus or foot.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub points: Vec<PathPoint>,
    /// Total length of the segments whose ends ride on the same body (constant).
    pub fixed_length: f64,
    /// Segments whose ends are on different bodies: the only ones that change length or load
    /// a joint (forces along a same-body segment cancel on that body).
    pub crossings: Vec<(PathPoint, PathPoint)>,
}

impl Path {
    pub fn new(points: Vec<PathPoint>) -> Path {
        let mut fixed_length = 0.0;
        let mut crossings = Vec::new();
        for w in points.windows(2) {
            if w[0].frame == w[1].frame {
                fixed_length += (w[1].position - w[0].position).norm();
            } else {
                crossings.push((w[0], w[1]));
            }
        }
        Path {
            points,
            fixed_length,
            crossings,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Ligament {
    pub name: String,
    pub full_name: String,
    pub path: Path,
    pub params: LigamentParams,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Muscle {
    pub name: String,
    pub full_name: String,
    pub path: Path,
    pub params: MuscleParams,
    /// Curve set (the paper's, or OpenSim's Thelen2003 with its own parameters).
    pub law: MuscleLaw,
}

/// A compiled ankle-complex model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The file this model came from (kept for writing it back unchanged).
    pub spec: ModelSpec,
    pub side: Side,
    /// `T_0a,i`: the ankle frame at neutral; its x-axis is the ankle axis.
    pub ankle_frame: IsometryMatrix3<f64>,
    /// `T_0s,i`: the subtalar frame at neutral; its x-axis is the subtalar axis.
    pub subtalar_frame: IsometryMatrix3<f64>,
    /// `T_0f,i`: the neutral foot frame.
    pub foot_frame: IsometryMatrix3<f64>,
    pub ankle: Joint,
    pub subtalar: Joint,
    /// Point (fixed in `O`) about which the three-axis moments are reported.
    pub reference_point: Vector3<f64>,
    pub gravity: Vector3<f64>,
    pub talus: RigidBody,
    pub foot: RigidBody,
    pub ligaments: Vec<Ligament>,
    pub muscles: Vec<Muscle>,
    pub curves: MuscleCurves,
    /// `[[ankle_lo, ankle_hi], [subtalar_lo, subtalar_hi]]`, radians.
    pub range_of_motion: [[f64; 2]; 2],
    /// Passive joint-limit torques (capsule and bony stops), if the model has them.
    pub joint_limits: Option<crate::force::JointLimits>,
    /// Multiplies the y and z components of physical (O) moments and Euler angles to give
    /// anatomical ones: (1, 1, 1) for a right foot, (1, −1, −1) for a mirrored left foot.
    pub anatomical_sign: Vector3<f64>,
}

/// Rz(γ) Ry(β): the frame whose x-axis is the joint axis.
pub fn axis_frame_rotation(gamma: f64, beta: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), gamma)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), beta)
}

/// Intrinsic XYZ: Rx(x) Ry(y) Rz(z).
pub fn rotation_from_euler_xyz(e: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), e[0])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), e[1])
        * Rotation3::from_axis_angle(&Vector3::z_axis(), e[2])
}

/// Midpoint of the common perpendicular of two lines (a + s·u, b + t·v).
pub fn common_perpendicular_midpoint(
    a: Vector3<f64>,
    u: Vector3<f64>,
    b: Vector3<f64>,
    v: Vector3<f64>,
) -> Vector3<f64> {
    let w = a - b;
    let (uu, uv, vv) = (u.dot(&u), u.dot(&v), v.dot(&v));
    let (uw, vw) = (u.dot(&w), v.dot(&w));
    let den = uu * vv - uv * uv;
    if den.abs() < 1e-12 {
        // Parallel axes: any perpendicular; take the one through a.
        let t = vw / vv;
        return 0.5 * (a + b + v * t);
    }
    let s = (uv * vw - vv * uw) / den;
    let t = (uu * vw - uv * uw) / den;
    0.5 * (a + u * s + b + v * t)
}

impl Model {
    /// The embedded default model (right foot, knee extended).
    pub fn default_model() -> Model {
        Model::from_json(DEFAULT_MODEL_JSON).expect("the embedded default model is valid")
    }

    /// The embedded default model with the gastrocnemius placed for 60° knee flexion.
    pub fn default_knee60() -> Model {
        Model::from_json(DEFAULT_MODEL_KNEE60_JSON).expect("the embedded knee-60 model is valid")
    }

    pub fn from_json(text: &str) -> Result<Model> {
        Model::from_spec(ModelSpec::from_json(text)?)
    }

    /// Load a model file of at most [`crate::text::DEFAULT_MAX_INPUT_BYTES`].
    pub fn from_file(path: &std::path::Path) -> Result<Model> {
        Model::from_file_limited(path, crate::text::DEFAULT_MAX_INPUT_BYTES)
    }

    /// Load a model file of at most `max_bytes` bytes.
    pub fn from_file_limited(path: &std::path::Path, max_bytes: u64) -> Result<Model> {
        let text = crate::text::read_text(path, max_bytes)?;
        Model::from_json(&text).map_err(|e| e.in_file(path))
    }

    pub fn to_json(&self) -> String {
        self.spec.to_json()
    }

    /// The same model with gravity off (the tissues alone, the foot's weight supported); its
    /// model file says so too, so a copy made from it stays without gravity.
    pub fn without_gravity(&self) -> Model {
        let mut m = self.clone();
        m.gravity = Vector3::zeros();
        m.spec.gravity.value = [0.0; 3];
        m.spec.gravity.source = Some("switched off (--no-gravity, gravity=False)".into());
        m
    }

    /// The same model for the other foot.
    pub fn mirrored(&self) -> Result<Model> {
        Model::from_spec(self.spec.mirrored())
    }

    pub fn n_ligaments(&self) -> usize {
        self.ligaments.len()
    }
    pub fn n_muscles(&self) -> usize {
        self.muscles.len()
    }

    pub fn ligament_index(&self, name: &str) -> Option<usize> {
        self.ligaments.iter().position(|l| l.name == name)
    }
    pub fn muscle_index(&self, name: &str) -> Option<usize> {
        self.muscles.iter().position(|m| m.name == name)
    }
}
