//! Element paths: length, analytic ∂l/∂q, and the moment an element's tension exerts
//! (DESIGN "Force elements", paper eqs. 24-25).
//!
//! For a point distal to joint j, `∂p/∂q_j = ω̂_j × (p − c_j)`; the length of a polyline is
//! `Σ ‖p_{i+1} − p_i‖`, so `∂l/∂q_j = Σ e_i · (∂p_{i+1}/∂q_j − ∂p_i/∂q_j)` with unit
//! segment directions `e_i`. Nothing here allocates.

use nalgebra::Vector3;

use crate::kinematics::{transform_point, Pose};
use crate::model::Path;
use crate::spec::Frame;

/// Geometry of one element at one pose.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathKinematics {
    pub length: f64,
    /// `∂l/∂(qa, qs)`; the moment arms are `−∂l/∂q`.
    pub dl_dq: [f64; 2],
    /// Moment about the reference point, per newton of tension, that the element exerts on
    /// the bodies distal to the tibia (talus and foot), in `O`.
    pub moment_per_newton: Vector3<f64>,
}

impl PathKinematics {
    /// `r = −∂l/∂q` (m): positive for the ankle means a dorsiflexor, for the subtalar an invertor.
    pub fn moment_arms(&self) -> [f64; 2] {
        [-self.dl_dq[0], -self.dl_dq[1]]
    }
    pub fn lengthening_speed(&self, qdot: [f64; 2]) -> f64 {
        self.dl_dq[0] * qdot[0] + self.dl_dq[1] * qdot[1]
    }
}

/// Velocity coefficients `(∂p/∂qa, ∂p/∂qs)` of a point at current position `p` on `frame`.
#[inline]
fn point_partials(pose: &Pose, frame: Frame, p: &Vector3<f64>) -> [Vector3<f64>; 2] {
    match frame {
        Frame::Tibia => [Vector3::zeros(), Vector3::zeros()],
        Frame::Talus => [
            pose.ankle_axis.cross(&(p - pose.ankle_origin)),
            Vector3::zeros(),
        ],
        Frame::Foot => [
            pose.ankle_axis.cross(&(p - pose.ankle_origin)),
            pose.subtalar_axis.cross(&(p - pose.subtalar_origin)),
        ],
    }
}

/// Length, ∂l/∂q and unit moment of `path` at `pose`, about `reference_point`.
/// Only segments that cross a joint are evaluated; same-body segments add a constant length.
pub fn evaluate(path: &Path, pose: &Pose, reference_point: &Vector3<f64>) -> PathKinematics {
    let mut out = PathKinematics {
        length: path.fixed_length,
        ..PathKinematics::default()
    };
    for (a, b) in &path.crossings {
        let pa = transform_point(pose, a.frame, &a.position);
        let pb = transform_point(pose, b.frame, &b.position);
        let seg = pb - pa;
        let len = seg.norm();
        let e = seg / len;
        out.length += len;
        let da = point_partials(pose, a.frame, &pa);
        let db = point_partials(pose, b.frame, &pb);
        for j in 0..2 {
            out.dl_dq[j] += e.dot(&(db[j] - da[j]));
        }
        // Tension pulls `a` towards `b` and `b` towards `a`; only distal bodies count.
        if a.frame != Frame::Tibia {
            out.moment_per_newton += (pa - reference_point).cross(&e);
        }
        if b.frame != Frame::Tibia {
            out.moment_per_newton -= (pb - reference_point).cross(&e);
        }
    }
    out
}

/// Current positions of all points (for plots and exports; allocates).
pub fn points(path: &Path, pose: &Pose) -> Vec<Vector3<f64>> {
    path.points
        .iter()
        .map(|p| transform_point(pose, p.frame, &p.position))
        .collect()
}

/// Which bodies a joint-crossing segment connects (proximal end first).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Span {
    TibiaTalus,
    TibiaFoot,
    TalusFoot,
}

/// One joint-crossing segment of one element, proximal end first.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Crossing {
    span: Span,
    proximal: Vector3<f64>,
    distal: Vector3<f64>,
}

/// Every element's joint-crossing segments in one flat table, for the right-hand side.
///
/// Gives the same [`PathKinematics`] as [`evaluate`] with less work per segment: with `d` the
/// unit pull on a distal point `p` and `w_j = ω̂_j × (r − c_j)` (r the reference point),
/// `d·(ω̂_j × (p − c_j)) = ω̂_j·((p − r) × d) + d·w_j`, so one cross product per point gives
/// both the moment and ∂l/∂q = −(ω̂_j·Σ(p − r) × d + w_j·Σd) over the points distal to j.
#[derive(Debug, Clone, PartialEq)]
pub struct PathTable {
    crossings: Vec<Crossing>,
    /// Per element: its crossings `[start, end)` and its constant same-body length.
    elements: Vec<(usize, usize, f64)>,
}

impl PathTable {
    /// The table of `paths`, in order (one element per path).
    pub fn new<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Self {
        let (mut crossings, mut elements) = (Vec::new(), Vec::new());
        for path in paths {
            let start = crossings.len();
            for (a, b) in &path.crossings {
                let (p, d) = if a.frame <= b.frame { (a, b) } else { (b, a) };
                let span = match (p.frame, d.frame) {
                    (Frame::Tibia, Frame::Talus) => Span::TibiaTalus,
                    (Frame::Tibia, Frame::Foot) => Span::TibiaFoot,
                    (Frame::Talus, Frame::Foot) => Span::TalusFoot,
                    _ => unreachable!("a crossing joins two different bodies"),
                };
                crossings.push(Crossing {
                    span,
                    proximal: p.position,
                    distal: d.position,
                });
            }
            elements.push((start, crossings.len(), path.fixed_length));
        }
        Self {
            crossings,
            elements,
        }
    }

    pub fn len(&self) -> usize {
        self.elements.len()
    }

    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }

    /// Kinematics of every element at `pose` about `reference_point`, into `out` (one per
    /// element, in table order).
    pub fn evaluate(
        &self,
        pose: &Pose,
        reference_point: &Vector3<f64>,
        out: &mut [PathKinematics],
    ) {
        let r = *reference_point;
        let (ra, ta) = (pose.talus.rotation.matrix(), pose.talus.translation.vector);
        let (rf, tf) = (pose.foot.rotation.matrix(), pose.foot.translation.vector);
        let (ua, us) = (pose.ankle_axis, pose.subtalar_axis);
        let wa = ua.cross(&(r - pose.ankle_origin));
        let ws = us.cross(&(r - pose.subtalar_origin));
        for (&(start, end, fixed), o) in self.elements.iter().zip(out.iter_mut()) {
            let mut length = fixed;
            // Σ (p − r) × d and Σ d over talus points and over foot points.
            let (mut m_talus, mut d_talus) = (Vector3::zeros(), Vector3::zeros());
            let (mut m_foot, mut d_foot) = (Vector3::zeros(), Vector3::zeros());
            for c in &self.crossings[start..end] {
                let (pa, pb) = match c.span {
                    Span::TibiaTalus => (c.proximal, ra * c.distal + ta),
                    Span::TibiaFoot => (c.proximal, rf * c.distal + tf),
                    Span::TalusFoot => (ra * c.proximal + ta, rf * c.distal + tf),
                };
                let seg = pb - pa;
                let len = seg.norm();
                let e = seg * len.recip();
                length += len;
                // The tension pulls the distal end back along −e.
                let mb = (pb - r).cross(&e);
                match c.span {
                    Span::TibiaTalus => {
                        m_talus -= mb;
                        d_talus -= e;
                    }
                    Span::TibiaFoot => {
                        m_foot -= mb;
                        d_foot -= e;
                    }
                    Span::TalusFoot => {
                        m_foot -= mb;
                        d_foot -= e;
                        m_talus += (pa - r).cross(&e);
                        d_talus += e;
                    }
                }
            }
            let (m_all, d_all) = (m_talus + m_foot, d_talus + d_foot);
            *o = PathKinematics {
                length,
                dl_dq: [
                    -(ua.dot(&m_all) + wa.dot(&d_all)),
                    -(us.dot(&m_foot) + ws.dot(&d_foot)),
                ],
                moment_per_newton: m_all,
            };
        }
    }
}
