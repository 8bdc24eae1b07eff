//! The imported joints' axes and the foot frame, written as this model's kinematics
//! (paper eq. 7 parameters in `O`) at the import pose.

use super::*;

/// A joint read as revolute: the joint, its axis in its parent offset frame, its coordinate.
pub(super) type Revolute<'a> = (&'a Joint, &'a Vector3<f64>, &'a str);

/// The kinematics section of the model file from the ankle and subtalar joints and the talus
/// and calcaneus poses in the tibia (`x_talus`, `x_calcn`), with `O` at `ankle_centre`.
pub(super) fn kinematics_spec(
    (ankle, ankle_axis_f, ankle_coord): Revolute,
    (subtalar, sub_axis_f, sub_coord): Revolute,
    x_talus: &Xf,
    x_calcn: &Xf,
    ankle_centre: &Vector3<f64>,
) -> KinematicsSpec {
    let c = c_mat();
    let ua = (c * (ankle.x_pf.r * ankle_axis_f)).normalize();
    let x_talus_f = x_talus.compose(&subtalar.x_pf);
    let us = (c * (x_talus_f.r * sub_axis_f)).normalize();
    let (ga, ba) = axis_angles(&ua);
    let ra = rz(ga) * ry(ba);
    let (gs, bs) = axis_angles(&(ra.transpose() * us));
    let sub_origin = c * (x_talus_f.t - ankle_centre);
    let t_as = ra.transpose() * sub_origin;
    let r_foot = c * x_calcn.r * c.transpose();
    let foot_euler = euler_xyz(&r_foot);
    let foot_origin = c * (x_calcn.t - ankle_centre);
    let range_deg = |j: &Joint, coord: &str| -> [f64; 2] {
        j.coordinates
            .iter()
            .find(|c| c.name == coord)
            .map(|c| [c.range[0].to_degrees(), c.range[1].to_degrees()])
            .unwrap_or([-90.0, 90.0])
    };
    KinematicsSpec {
        ankle: AnkleAxisSpec {
            gamma_deg: sn(
                ga.to_degrees(),
                format!("{} axis in O, gamma = atan2(u_y, u_x)", ankle.name),
            ),
            beta_deg: sn(
                ba.to_degrees(),
                format!("{} axis, beta = -asin(u_z)", ankle.name),
            ),
            origin: sv(
                Vector3::zeros(),
                format!("{} joint centre = origin of O", ankle.name),
            ),
            notes: None,
        },
        subtalar: SubtalarAxisSpec {
            gamma_deg: sn(
                gs.to_degrees(),
                format!("{} axis in the ankle frame", subtalar.name),
            ),
            beta_deg: sn(
                bs.to_degrees(),
                format!("{} axis in the ankle frame", subtalar.name),
            ),
            origin_in_ankle: sv(
                t_as,
                format!("{} joint centre in the ankle frame", subtalar.name),
            ),
            notes: None,
        },
        foot: FootFrameSpec {
            euler_xyz_deg: sv(
                Vector3::new(
                    foot_euler[0].to_degrees(),
                    foot_euler[1].to_degrees(),
                    foot_euler[2].to_degrees(),
                ),
                "calcn_r orientation at the neutral pose",
            ),
            origin: sv(foot_origin, "calcn_r origin at the neutral pose"),
            notes: None,
        },
        range_of_motion_deg: RangeOfMotionSpec {
            ankle: range_deg(ankle, ankle_coord),
            subtalar: range_deg(subtalar, sub_coord),
            source: Some(src(format!(
                "coordinate ranges of {ankle_coord} and {sub_coord}"
            ))),
        },
        reference_point: None,
    }
}
