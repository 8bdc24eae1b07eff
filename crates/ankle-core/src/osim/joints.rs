//! OpenSim CustomJoints: transform axes, frames, and the joint transform at given coordinates.

use super::*;

#[derive(Debug, Clone)]
pub(super) struct TransformAxis {
    pub(super) axis: Vector3<f64>,
    pub(super) coordinate: Option<String>,
    pub(super) func: Func,
}

#[derive(Debug, Clone)]
pub(super) struct Joint {
    pub(super) name: String,
    pub(super) class: String,
    pub(super) parent_body: String,
    pub(super) child_body: String,
    /// Parent offset frame in the parent body.
    pub(super) x_pf: Xf,
    /// Child offset frame in the child body.
    pub(super) x_bm: Xf,
    pub(super) rotations: Vec<TransformAxis>,
    pub(super) translations: Vec<TransformAxis>,
    pub(super) coordinates: Vec<Coordinate>,
}

/// One of a joint's generalised coordinates, as the file declares it.
#[derive(Debug, Clone)]
pub(super) struct Coordinate {
    pub(super) name: String,
    /// `<range>` (rad or m); unbounded when the file gives none.
    pub(super) range: [f64; 2],
    pub(super) default_value: f64,
    pub(super) locked: bool,
}

impl Joint {
    /// Child offset frame M in the parent offset frame F at the coordinate values.
    pub(super) fn x_fm(&self, q: &dyn Fn(&str) -> f64) -> Xf {
        let val = |ta: &TransformAxis| match &ta.coordinate {
            Some(c) => ta.func.eval(q(c)),
            None => ta.func.eval(0.0),
        };
        let mut r = Matrix3::identity();
        for ta in &self.rotations {
            r *= rot_about(&ta.axis, val(ta));
        }
        let mut t = Vector3::zeros();
        for ta in &self.translations {
            t += ta.axis * val(ta);
        }
        Xf { r, t }
    }

    /// Child body in the parent body.
    pub(super) fn x_pb(&self, q: &dyn Fn(&str) -> f64) -> Xf {
        self.x_pf
            .compose(&self.x_fm(q))
            .compose(&self.x_bm.inverse())
    }

    /// The single revolute axis (in F) of a one-coordinate joint with slope-1 rotation and no
    /// translation; an error otherwise.
    pub(super) fn revolute_axis(&self) -> Result<(Vector3<f64>, String)> {
        let mut found = None;
        for ta in &self.rotations {
            match (&ta.coordinate, &ta.func) {
                (None, f) if f.is_zero_constant() => {}
                (Some(c), Func::Linear(a, b)) if *a == 1.0 && *b == 0.0 && found.is_none() => {
                    let norm = ta.axis.norm();
                    if norm <= 1e-12 {
                        return Err(err(format!(
                            "joint {}: the rotation axis of coordinate {c} is zero (<axis> \
                             {} {} {})",
                            self.name, ta.axis.x, ta.axis.y, ta.axis.z
                        )));
                    }
                    found = Some((ta.axis / norm, c.clone()));
                }
                _ => {
                    return Err(err(format!(
                        "joint {}: only one rotation with a slope-1 linear function of its \
                         coordinate (all other axes constant 0) can become a revolute joint",
                        self.name
                    )))
                }
            }
        }
        for ta in &self.translations {
            if ta.coordinate.is_some() || !ta.func.is_zero_constant() {
                return Err(err(format!(
                    "joint {}: translations must be constant 0 for a revolute joint",
                    self.name
                )));
            }
        }
        found.ok_or_else(|| err(format!("joint {}: no rotational coordinate", self.name)))
    }
}

pub(super) fn parse_frame(f: Node) -> Result<(String, String, Xf)> {
    let t = vec3_of(f, "translation").unwrap_or_else(|_| Vector3::zeros());
    let o = vec3_of(f, "orientation").unwrap_or_else(|_| Vector3::zeros());
    let parent = text(f, "socket_parent")
        .map(|s| last(s).to_string())
        .unwrap_or_default();
    Ok((
        name_of(f),
        parent,
        Xf {
            r: body_fixed_xyz(&o),
            t,
        },
    ))
}

pub(super) fn parse_joint(j: Node) -> Result<Joint> {
    let name = name_of(j);
    let class = j.tag_name().name().to_string();
    let mut frames: HashMap<String, (String, Xf)> = HashMap::new();
    if let Some(fr) = child(j, "frames") {
        for f in fr.children().filter(|c| c.is_element()) {
            let (n, parent, x) = parse_frame(f)?;
            frames.insert(n, (parent, x));
        }
    }
    let resolve = |sock: &str| -> (String, Xf) {
        let s = last(sock).to_string();
        match frames.get(&s) {
            Some((body, x)) => (body.clone(), *x),
            None => (s, Xf::identity()),
        }
    };
    let (parent_body, x_pf) = resolve(text(j, "socket_parent_frame").unwrap_or(""));
    let (child_body, x_bm) = resolve(text(j, "socket_child_frame").unwrap_or(""));
    let coordinates = parse_coordinates(j, &name)?;
    let (rotations, translations) = transform_axes(j, &name, &class, &coordinates)?;
    Ok(Joint {
        name,
        class,
        parent_body,
        child_body,
        x_pf,
        x_bm,
        rotations,
        translations,
        coordinates,
    })
}

/// A joint's `<coordinates>` (unbounded where the file gives no range).
fn parse_coordinates(j: Node, name: &str) -> Result<Vec<Coordinate>> {
    let mut coordinates = Vec::new();
    if let Some(cs) = child(j, "coordinates") {
        for c in cs.children().filter(|c| c.is_element()) {
            let range = range_of(c)
                .map_err(|e| err(format!("joint {name}: {}", message_of(e))))?
                .unwrap_or([-1e9, 1e9]);
            coordinates.push(Coordinate {
                name: name_of(c),
                range,
                default_value: float(c, "default_value").unwrap_or(0.0),
                locked: text(c, "locked").map(|s| s == "true").unwrap_or(false),
            });
        }
    }
    Ok(coordinates)
}

/// The rotation and translation axes of a CustomJoint's SpatialTransform, a PinJoint's one
/// rotation about z, or none for a WeldJoint.
fn transform_axes(
    j: Node,
    name: &str,
    class: &str,
    coordinates: &[Coordinate],
) -> Result<(Vec<TransformAxis>, Vec<TransformAxis>)> {
    let mut rotations = Vec::new();
    let mut translations = Vec::new();
    match class {
        "CustomJoint" => {
            let st = child(j, "SpatialTransform")
                .ok_or_else(|| err(format!("CustomJoint {name}: no SpatialTransform")))?;
            for ta in st.children().filter(|c| c.is_element()) {
                let fnode = ta
                    .children()
                    .filter(|c| c.is_element())
                    .find(|c| !matches!(c.tag_name().name(), "coordinates" | "axis"));
                let func = match fnode {
                    Some(f) => parse_func(f)
                        .map_err(|e| err(format!("joint {name} {}: {e}", name_of(ta))))?,
                    None => Func::Constant(0.0),
                };
                let coord = text(ta, "coordinates")
                    .and_then(|s| s.split_whitespace().next())
                    .map(|s| s.to_string());
                let axis = TransformAxis {
                    axis: vec3_of(ta, "axis")
                        .map_err(|e| err(format!("joint {name}: {}", message_of(e))))?,
                    coordinate: coord,
                    func,
                };
                if name_of(ta).starts_with("rotation") {
                    rotations.push(axis);
                } else {
                    translations.push(axis);
                }
            }
        }
        "PinJoint" => {
            let c = coordinates
                .first()
                .map(|c| c.name.clone())
                .ok_or_else(|| err(format!("PinJoint {name}: no coordinate")))?;
            rotations.push(TransformAxis {
                axis: Vector3::z(),
                coordinate: Some(c),
                func: Func::Linear(1.0, 0.0),
            });
        }
        "WeldJoint" => {}
        other => {
            return Err(err(format!(
                "joint {name}: class {other} is not supported (CustomJoint, PinJoint, WeldJoint)"
            )))
        }
    }
    Ok((rotations, translations))
}
