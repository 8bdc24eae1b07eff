//! What the import cannot represent and reports: elements acting on the foot that are not
//! muscles, constraints, locked coordinates.

use super::*;

/// True if `node`'s text names a foot coordinate or a foot body (talus, calcaneus, toes).
pub(super) fn mentions_foot(node: Node, foot_coords: &[String]) -> bool {
    let body_text: String = node
        .descendants()
        .filter_map(|d| d.text())
        .collect::<Vec<_>>()
        .join(" ");
    foot_coords.iter().any(|c| body_text.contains(c.as_str()))
        || ["talus_r", "calcn_r", "toes_r"]
            .iter()
            .any(|b| body_text.contains(b))
}

/// Constraints that involve the foot are not modelled: listed in the report.
pub(super) fn report_constraints(model: Node, foot_coords: &[String], report: &mut ImportReport) {
    for cst in set_objects(model, "ConstraintSet") {
        if mentions_foot(cst, foot_coords) {
            report.unsupported.push(Unsupported {
                name: name_of(cst),
                kind: cst.tag_name().name().into(),
                why: "constraints are not modelled; left out".into(),
            });
        }
    }
}

/// A coordinate locked in the file becomes a free joint: listed in the report.
pub(super) fn report_locked(j: &Joint, coord: &str, report: &mut ImportReport) {
    if let Some(cd) = j.coordinates.iter().find(|c| c.name == coord) {
        if cd.locked {
            report.unsupported.push(Unsupported {
                name: coord.to_string(),
                kind: "Coordinate".into(),
                why: "locked in the file; the imported joint is free".into(),
            });
        }
    }
}
