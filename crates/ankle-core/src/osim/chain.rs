//! The foot's joint chain of an OpenSim model: its joints by child body, the knee coordinate,
//! the coordinate values of the import pose and the bodies' poses in `tibia_r` there.

use std::collections::HashMap;

use roxmltree::Node;

use super::{err, message_of, name_of, parse_joint, set_objects, ImportOptions, ImportReport};
use super::{Joint, Xf};
use crate::error::{AnkleError, Result};

/// The four joints the import reads, each the parent joint of one body.
pub(super) struct Chain<'j> {
    pub(super) ankle: &'j Joint,
    pub(super) subtalar: &'j Joint,
    pub(super) mtp: &'j Joint,
    pub(super) knee: &'j Joint,
}

/// Every joint of the file that parses, by child body; the others are reasons in `report`.
pub(super) fn read_joints(
    model: Node,
    report: &mut ImportReport,
) -> (HashMap<String, Joint>, Vec<String>) {
    let mut joints = HashMap::new();
    let mut unread = Vec::new();
    for j in set_objects(model, "JointSet") {
        match parse_joint(j) {
            Ok(jt) => {
                joints.insert(jt.child_body.clone(), jt);
            }
            Err(e) => {
                let why = format!("joint {} not read: {}", name_of(j), message_of(e));
                report.notes.push(why.clone());
                unread.push(why);
            }
        }
    }
    (joints, unread)
}

impl<'j> Chain<'j> {
    /// The parent joints of talus_r, calcn_r, toes_r and tibia_r, with the expected parents.
    pub(super) fn find(joints: &'j HashMap<String, Joint>, unread: &[String]) -> Result<Self> {
        let joint_of = |body: &str| -> Result<&'j Joint> {
            joints.get(body).ok_or_else(|| {
                let why = if unread.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", unread.join("; "))
                };
                err(format!("no joint has body {body} as its child{why}"))
            })
        };
        let chain = Chain {
            ankle: joint_of("talus_r")?,
            subtalar: joint_of("calcn_r")?,
            mtp: joint_of("toes_r")?,
            knee: joint_of("tibia_r")?,
        };
        for (j, parent) in [
            (chain.ankle, "tibia_r"),
            (chain.subtalar, "talus_r"),
            (chain.mtp, "calcn_r"),
            (chain.knee, "femur_r"),
        ] {
            if j.parent_body != parent {
                return Err(err(format!(
                    "joint {}: parent body {} (expected {parent})",
                    j.name, j.parent_body
                )));
            }
        }
        Ok(chain)
    }

    /// The names of the ankle's, subtalar's and mtp's coordinates.
    pub(super) fn foot_coordinates(&self) -> Vec<String> {
        [self.ankle, self.subtalar, self.mtp]
            .iter()
            .flat_map(|j| j.coordinates.iter().map(|c| c.name.clone()))
            .collect()
    }
}

/// The knee's free coordinate (the first one if all are locked) and its value at the import
/// pose (OpenSim's knee_angle_r = −knee flexion), checked against the coordinate's range.
pub(super) fn knee_coordinate(knee: &Joint, opts: &ImportOptions) -> Result<(Option<String>, f64)> {
    let coord = knee
        .coordinates
        .iter()
        .find(|c| !c.locked)
        .or(knee.coordinates.first());
    let knee_q = -opts.knee_deg.to_radians();
    if let Some(c) = coord {
        if knee_q < c.range[0] - 1e-12 || knee_q > c.range[1] + 1e-12 {
            return Err(AnkleError::input(
                "knee_deg",
                format!(
                    "{} deg is outside {}'s range [{:.4}, {:.4}] rad",
                    opts.knee_deg, c.name, c.range[0], c.range[1]
                ),
            ));
        }
    }
    Ok((coord.map(|c| c.name.clone()), knee_q))
}

/// Coordinate values at the import pose: ankle, subtalar and mtp 0, the knee at `knee_q`,
/// every other coordinate at its default (a non-welded mtp joint is noted in `report`).
pub(super) fn import_pose_values(
    joints: &HashMap<String, Joint>,
    chain: &Chain,
    foot_coords: [&str; 2],
    knee: (Option<&String>, f64),
    report: &mut ImportReport,
) -> HashMap<String, f64> {
    if chain.mtp.class != "WeldJoint" {
        report.notes.push(format!(
            "joint {} welded at its coordinates = 0 (toes rigid with the foot)",
            chain.mtp.name
        ));
    }
    let mut value: HashMap<String, f64> = joints
        .values()
        .flat_map(|j| {
            j.coordinates
                .iter()
                .map(|c| (c.name.clone(), c.default_value))
        })
        .collect();
    for c in foot_coords {
        value.insert(c.to_string(), 0.0);
    }
    for c in &chain.mtp.coordinates {
        value.insert(c.name.clone(), 0.0);
    }
    if let (Some(kc), q) = knee {
        value.insert(kc.clone(), q);
    }
    value
}

/// Each body of the chain in `tibia_r` at the coordinate values `q`.
pub(super) fn body_poses(chain: &Chain, q: &dyn Fn(&str) -> f64) -> HashMap<&'static str, Xf> {
    let x_talus = chain.ankle.x_pb(q);
    let x_calcn = x_talus.compose(&chain.subtalar.x_pb(q));
    HashMap::from([
        ("tibia_r", Xf::identity()),
        ("talus_r", x_talus),
        ("calcn_r", x_calcn),
        ("toes_r", x_calcn.compose(&chain.mtp.x_pb(q))),
        ("femur_r", chain.knee.x_pb(q).inverse()),
    ])
}
