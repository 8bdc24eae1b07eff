//! Small geometry helpers of the import: rigid transforms, OpenSim's frame conversion, axis angles.

use super::*;

/// A rigid transform `p_parent = R p_child + t`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Xf {
    pub(super) r: Matrix3<f64>,
    pub(super) t: Vector3<f64>,
}

impl Xf {
    pub(super) fn identity() -> Self {
        Self {
            r: Matrix3::identity(),
            t: Vector3::zeros(),
        }
    }
    pub(super) fn compose(&self, o: &Xf) -> Xf {
        Xf {
            r: self.r * o.r,
            t: self.r * o.t + self.t,
        }
    }
    pub(super) fn inverse(&self) -> Xf {
        let rt = self.r.transpose();
        Xf {
            r: rt,
            t: -(rt * self.t),
        }
    }
    pub(super) fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.r * p + self.t
    }
}

/// OpenSim axes → ours: z → x, x → y, y → z.
pub(super) fn c_mat() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

pub(super) fn rot_about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    if angle == 0.0 {
        return Matrix3::identity();
    }
    *Rotation3::from_axis_angle(&Unit::new_normalize(*axis), angle).matrix()
}

/// OpenSim frame orientation: body-fixed X-Y-Z Euler angles.
pub(super) fn body_fixed_xyz(o: &Vector3<f64>) -> Matrix3<f64> {
    rot_about(&Vector3::x(), o.x) * rot_about(&Vector3::y(), o.y) * rot_about(&Vector3::z(), o.z)
}

/// Intrinsic XYZ Euler angles (rad) of R = Rx(a) Ry(b) Rz(c).
pub(super) fn euler_xyz(r: &Matrix3<f64>) -> [f64; 3] {
    let b = r[(0, 2)].clamp(-1.0, 1.0).asin();
    let a = (-r[(1, 2)]).atan2(r[(2, 2)]);
    let c = (-r[(0, 1)]).atan2(r[(0, 0)]);
    [a, b, c]
}

/// γ, β (rad) with Rz(γ) Ry(β) e_x = u.
pub(super) fn axis_angles(u: &Vector3<f64>) -> (f64, f64) {
    (u.y.atan2(u.x), -(u.z.clamp(-1.0, 1.0)).asin())
}

pub(super) fn rz(g: f64) -> Matrix3<f64> {
    rot_about(&Vector3::z(), g)
}
pub(super) fn ry(b: f64) -> Matrix3<f64> {
    rot_about(&Vector3::y(), b)
}
