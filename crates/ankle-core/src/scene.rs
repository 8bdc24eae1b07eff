//! What a 3-D view of the model draws, frame by frame: every element's path points in `O`, the
//! talus and foot placements (for their meshes) and both joint axes. Drawing is left to the
//! front end (the CLI's HTML viewer); this module only computes where things are.

use nalgebra::{IsometryMatrix3, Vector3};

use crate::error::{AnkleError, Result};
use crate::kinematics::{pose, transform_point};
use crate::model::{Model, Path};

/// Most frames a scene holds (a 20-s result at 100 Hz has 2001).
pub const MAX_FRAMES: usize = 20_000;

/// The kind of an element, for its colour scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    Ligament,
    Muscle,
}

/// One element's name and kind, in the model's order (ligaments, then muscles).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneElement {
    pub name: String,
    pub full_name: String,
    pub kind: ElementKind,
}

/// A body placement as a row-major 3×4 matrix `[R | t]` (neutral `O` position → current).
pub type Placement = [f64; 12];

/// One frame: joint angles, body placements and every element's points in `O`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFrame {
    pub qa: f64,
    pub qs: f64,
    pub talus: Placement,
    pub foot: Placement,
    /// `points[e]` lists element e's path points in `O` (metres).
    pub points: Vec<Vec<[f64; 3]>>,
    /// Subtalar axis point and direction (moves with the talus).
    pub subtalar_origin: [f64; 3],
    pub subtalar_axis: [f64; 3],
}

/// The model's elements and joint axes over a sequence of poses.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub elements: Vec<SceneElement>,
    pub ankle_origin: [f64; 3],
    pub ankle_axis: [f64; 3],
    pub frames: Vec<SceneFrame>,
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn placement(iso: &IsometryMatrix3<f64>) -> Placement {
    let r = iso.rotation.matrix();
    let t = iso.translation.vector;
    [
        r[(0, 0)],
        r[(0, 1)],
        r[(0, 2)],
        t.x,
        r[(1, 0)],
        r[(1, 1)],
        r[(1, 2)],
        t.y,
        r[(2, 0)],
        r[(2, 1)],
        r[(2, 2)],
        t.z,
    ]
}

/// The scene at the given joint angles (radians; `[]` is refused, one pose is a still view).
pub fn scene(model: &Model, angles: &[(f64, f64)]) -> Result<Scene> {
    if angles.is_empty() {
        return Err(AnkleError::input("frames", "no pose to show"));
    }
    if angles.len() > MAX_FRAMES {
        return Err(AnkleError::input(
            "frames",
            format!(
                "{} frames (at most {MAX_FRAMES}; take every k-th row)",
                angles.len()
            ),
        ));
    }
    if let Some((i, _)) = angles
        .iter()
        .enumerate()
        .find(|(_, (a, s))| !a.is_finite() || !s.is_finite())
    {
        return Err(AnkleError::input(
            format!("frames[{i}]"),
            "joint angle is not a finite number",
        ));
    }
    let paths: Vec<&Path> = model
        .ligaments
        .iter()
        .map(|l| &l.path)
        .chain(model.muscles.iter().map(|m| &m.path))
        .collect();
    let mut elements: Vec<SceneElement> = model
        .ligaments
        .iter()
        .map(|l| SceneElement {
            name: l.name.clone(),
            full_name: l.full_name.clone(),
            kind: ElementKind::Ligament,
        })
        .collect();
    elements.extend(model.muscles.iter().map(|m| SceneElement {
        name: m.name.clone(),
        full_name: m.full_name.clone(),
        kind: ElementKind::Muscle,
    }));
    let frames = angles
        .iter()
        .map(|&(qa, qs)| {
            let p = pose(model, qa, qs);
            SceneFrame {
                qa,
                qs,
                talus: placement(&p.talus),
                foot: placement(&p.foot),
                points: paths
                    .iter()
                    .map(|path| {
                        path.points
                            .iter()
                            .map(|pt| arr(&transform_point(&p, pt.frame, &pt.position)))
                            .collect()
                    })
                    .collect(),
                subtalar_origin: arr(&p.subtalar_origin),
                subtalar_axis: arr(&p.subtalar_axis),
            }
        })
        .collect();
    Ok(Scene {
        elements,
        ankle_origin: arr(&model.ankle.origin),
        ankle_axis: arr(&model.ankle.axis),
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::evaluate;

    #[test]
    fn the_drawn_polylines_have_the_lengths_the_force_laws_see() {
        let m = Model::default_model();
        let s = scene(&m, &[(0.0, 0.0), (0.3, -0.2)]).unwrap();
        assert_eq!(s.elements.len(), m.n_ligaments() + m.n_muscles());
        for (f, &(qa, qs)) in s.frames.iter().zip(&[(0.0, 0.0), (0.3, -0.2)]) {
            let p = pose(&m, qa, qs);
            for (e, pts) in f.points.iter().enumerate() {
                let drawn: f64 = pts
                    .windows(2)
                    .map(|w| (Vector3::from(w[1]) - Vector3::from(w[0])).norm())
                    .sum();
                let path = if e < m.n_ligaments() {
                    &m.ligaments[e].path
                } else {
                    &m.muscles[e - m.n_ligaments()].path
                };
                let l = evaluate(path, &p, &m.reference_point).length;
                assert!((drawn - l).abs() < 1e-12, "element {e}: {drawn} vs {l}");
            }
        }
    }

    #[test]
    fn a_foot_point_placed_by_the_frame_matrix_is_where_the_path_says() {
        let m = Model::default_model();
        let s = scene(&m, &[(-0.4, 0.25)]).unwrap();
        let f = &s.frames[0];
        let last = m.muscles[0].path.points.last().unwrap();
        let r = &f.foot;
        let p = last.position;
        let moved = [
            r[0] * p.x + r[1] * p.y + r[2] * p.z + r[3],
            r[4] * p.x + r[5] * p.y + r[6] * p.z + r[7],
            r[8] * p.x + r[9] * p.y + r[10] * p.z + r[11],
        ];
        let drawn = f.points[m.n_ligaments()].last().unwrap();
        for k in 0..3 {
            assert!((moved[k] - drawn[k]).abs() < 1e-14);
        }
    }

    #[test]
    fn no_frames_too_many_frames_and_nan_angles_are_refused() {
        let m = Model::default_model();
        assert!(scene(&m, &[]).is_err());
        assert!(scene(&m, &vec![(0.0, 0.0); MAX_FRAMES + 1]).is_err());
        let e = scene(&m, &[(0.0, 0.0), (f64::NAN, 0.0)]).unwrap_err();
        assert!(e.to_string().contains("frames[1]"), "{e}");
    }
}
