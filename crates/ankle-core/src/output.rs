//! Named output columns and how one row is filled from an [`Evaluation`].

use crate::kinematics::euler_xyz_from_rotation;
use crate::model::Model;
use crate::system::Evaluation;

/// What kind of run a table comes from (prescribed runs add the required moments).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Forward,
    Prescribed,
}

impl Mode {
    pub const ALL: [Mode; 2] = [Mode::Forward, Mode::Prescribed];

    /// Its name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Forward => "forward",
            Mode::Prescribed => "prescribed",
        }
    }

    /// The mode a name gives, in any case and with surrounding spaces.
    pub fn parse(s: &str) -> Option<Mode> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
    }
}

/// Angle columns (rad) that every result repeats in degrees, as `<name>_deg`, after `euler_z`
/// (the CLI's files and Python's results are one table).
pub const DEGREE_COLUMNS: [&str; 5] = ["qa", "qs", "euler_x", "euler_y", "euler_z"];

/// Column names with units, in order. Angles in rad (and again in degrees, the `_deg`
/// columns), moments in N·m, forces in N, lengths in m.
pub fn columns(model: &Model, mode: Mode) -> Vec<String> {
    let mut c: Vec<String> = [
        "time",
        "qa",
        "qs",
        "qa_dot",
        "qs_dot",
        "euler_x",
        "euler_y",
        "euler_z",
        "qa_deg",
        "qs_deg",
        "euler_x_deg",
        "euler_y_deg",
        "euler_z_deg",
        "element_torque_ankle",
        "element_torque_subtalar",
        "element_moment_x",
        "element_moment_y",
        "element_moment_z",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if mode == Mode::Prescribed {
        for s in [
            "required_torque_ankle",
            "required_torque_subtalar",
            "required_moment_x",
            "required_moment_y",
            "required_moment_z",
        ] {
            c.push(s.to_string());
        }
    }
    // One exact allocation per name (no formatting machinery: a simulation builds these).
    c.reserve_exact(column_count(model, mode) - c.len());
    let named = |name: &str, field: &str| [name, field].concat();
    c.extend(model.ligaments.iter().map(|l| named(&l.name, ".force")));
    for field in [".tendon_force", ".fiber_length", ".activation"] {
        c.extend(model.muscles.iter().map(|m| named(&m.name, field)));
    }
    c
}

/// `columns(model, mode).len()` without building the names (simulations need only the width).
pub fn column_count(model: &Model, mode: Mode) -> usize {
    let required = if mode == Mode::Prescribed { 5 } else { 0 };
    18 + required + model.n_ligaments() + 3 * model.n_muscles()
}

/// Unit of a column, by name.
pub fn unit_of(column: &str) -> &'static str {
    if column == "time" {
        "s"
    } else if column.ends_with("_deg") {
        "deg"
    } else if column == "qa" || column == "qs" || column.starts_with("euler_") {
        "rad"
    } else if column.ends_with("_dot") {
        "rad/s"
    } else if column.contains("torque") || column.contains("moment") {
        "N·m"
    } else if column.ends_with(".force") || column.ends_with(".tendon_force") {
        "N"
    } else if column.ends_with(".fiber_length") {
        "m"
    } else {
        "1"
    }
}

/// Fill one output row. `required` holds (`torque[2]`, `moment[3]`) in prescribed mode.
pub fn fill_row(
    model: &Model,
    e: &Evaluation,
    t: f64,
    x: &[f64],
    activations: &[f64],
    required: Option<([f64; 2], [f64; 3])>,
    row: &mut [f64],
) {
    let s = model.anatomical_sign;
    let eu = euler_xyz_from_rotation(e.pose.foot.rotation.matrix());
    let euler = [eu[0] * s.x, eu[1] * s.y, eu[2] * s.z];
    let head = [
        t,
        x[0],
        x[1],
        x[2],
        x[3],
        euler[0],
        euler[1],
        euler[2],
        x[0].to_degrees(),
        x[1].to_degrees(),
        euler[0].to_degrees(),
        euler[1].to_degrees(),
        euler[2].to_degrees(),
        e.element_torque[0],
        e.element_torque[1],
        e.element_moment.x * s.x,
        e.element_moment.y * s.y,
        e.element_moment.z * s.z,
    ];
    row[..head.len()].copy_from_slice(&head);
    let mut k = head.len();
    if let Some((tq, m)) = required {
        row[k] = tq[0];
        row[k + 1] = tq[1];
        row[k + 2] = m[0];
        row[k + 3] = m[1];
        row[k + 4] = m[2];
        k += 5;
    }
    for f in &e.ligament_forces {
        row[k] = *f;
        k += 1;
    }
    for m in &e.muscles {
        row[k] = m.tendon_force;
        k += 1;
    }
    for m in &e.muscles {
        row[k] = m.fiber_length;
        k += 1;
    }
    for a in activations {
        row[k] = *a;
        k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every result holds its angles twice, rad and degrees, the same values row by row
    /// (forward and prescribed: one table for the CLI's files and Python's results).
    #[test]
    fn degree_columns_repeat_the_angles_in_degrees() {
        use crate::inputs::Inputs;
        use crate::simulate::{prescribe, simulate, Motion, SimulationOptions};
        let m = Model::default_model();
        let t: Vec<f64> = (0..6).map(|k| 0.02 * k as f64).collect();
        let mut exc = vec![0.0; m.n_muscles()];
        exc[0] = 0.5;
        let opts = SimulationOptions::default();
        let fwd = simulate(&m, &Inputs::constant(&exc, [2.0, 1.0, 0.0]), &t, &opts).unwrap();
        let motion = Motion {
            times: t.clone(),
            qa: t.iter().map(|x| 2.0 * x).collect(),
            qs: t.iter().map(|x| -x).collect(),
        };
        let pre = prescribe(&m, &motion, &Inputs::none(m.n_muscles()), &t, &opts).unwrap();
        for r in [&fwd, &pre] {
            for name in DEGREE_COLUMNS {
                let rad = r.column(name).unwrap();
                let deg = r.column(&format!("{name}_deg")).unwrap();
                assert!(rad.iter().any(|v| *v != 0.0), "{name} moves");
                for (a, d) in rad.iter().zip(&deg) {
                    assert_eq!(a.to_degrees(), *d, "{name}");
                }
            }
            assert_eq!(unit_of("euler_x_deg"), "deg");
        }
    }

    #[test]
    fn column_count_is_the_number_of_names() {
        let mut model = Model::default_model();
        for _ in 0..3 {
            for mode in [Mode::Forward, Mode::Prescribed] {
                assert_eq!(column_count(&model, mode), columns(&model, mode).len());
                let c = columns(&model, mode);
                let z = c.iter().position(|n| n == "euler_z").unwrap();
                let deg: Vec<String> = DEGREE_COLUMNS.iter().map(|n| format!("{n}_deg")).collect();
                assert_eq!(
                    &c[z + 1..z + 6],
                    &deg[..],
                    "the degree columns follow euler_z"
                );
            }
            // Fewer elements of each kind, so each term of the count is checked.
            model.ligaments.pop();
            model.muscles.truncate(model.muscles.len() - 2);
        }
    }
}
