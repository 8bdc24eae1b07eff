//! A trajectory file → the core's inputs: column names mapped to excitations, moments or a
//! prescribed motion; the mode inferred from the columns; every error located in the file.

use ankle_core::inputs::Inputs;
use ankle_core::spec::Side;
use ankle_core::Model;

use crate::io_csv::Table;
pub use crate::tables::{is_storage, read_table};

/// Forward (inputs → motion) or prescribed motion (motion → required moments).
pub use ankle_core::output::Mode;

/// The prescribed foot motion, in radians.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionSpec {
    Joints { qa: Vec<f64>, qs: Vec<f64> },
    Euler(Vec<[f64; 3]>),
}

/// A parsed trajectory, ready for the core.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub source: String,
    pub mode: Mode,
    pub times: Vec<f64>,
    /// 1-based file line of each sample.
    pub lines: Vec<usize>,
    pub inputs: Inputs,
    pub motion: Option<MotionSpec>,
    pub warnings: Vec<String>,
}

impl Trajectory {
    /// `file:line` of the last sample at or before `t`.
    pub fn line_at_time(&self, t: f64) -> String {
        let k = self.times.partition_point(|&x| x <= t).max(1) - 1;
        format!("{}:{}", self.source, self.lines[k])
    }
    /// `file:line` of sample `k`.
    pub fn line_of(&self, k: usize) -> String {
        match self.lines.get(k) {
            Some(l) => format!("{}:{l}", self.source),
            None => self.source.clone(),
        }
    }
}

/// What one column means. `scale` converts the file's unit to radians.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Time,
    Excitation(usize),
    Moment(usize),
    Qa(f64),
    Qs(f64),
    Euler(usize, f64),
}

impl Role {
    fn is_motion(self) -> bool {
        matches!(self, Role::Qa(_) | Role::Qs(_) | Role::Euler(..))
    }
    fn describe(self, model: &Model) -> String {
        match self {
            Role::Time => "the time".into(),
            Role::Excitation(m) => format!("the excitation of {}", model.muscles[m].name),
            Role::Moment(i) => format!("moment {}", ["x", "y", "z"][i]),
            Role::Qa(_) => "the ankle angle".into(),
            Role::Qs(_) => "the subtalar angle".into(),
            Role::Euler(i, _) => format!("Euler angle {}", ["x", "y", "z"][i]),
        }
    }
}

/// Check an OpenSim side suffix (`_r`, `_l`); `Err` names a side that is not the model's.
fn strip_side(name: &str, side: Side) -> Result<(), String> {
    for (suffix, s) in [("_r", Side::Right), ("_l", Side::Left)] {
        if name.ends_with(suffix) {
            if s != side {
                let (this, model) = match s {
                    Side::Right => ("right", "left (use the right-foot model)"),
                    Side::Left => ("left", "right (use --left)"),
                };
                return Err(format!(
                    "is a {this}-side name but the model is the {model}"
                ));
            }
            return Ok(());
        }
    }
    Ok(())
}

/// Classify one column label; `Ok(None)`: unknown.
fn classify(label: &str, model: &Model, in_degrees: bool) -> Result<Option<Role>, String> {
    let mut n = label.trim().to_ascii_lowercase();
    if n == "time" {
        return Ok(Some(Role::Time));
    }
    if let Some(rest) = n.strip_prefix("/forceset/") {
        n = rest.replace('/', ".");
    }
    let (base, deg) = match n.strip_suffix("_deg") {
        Some(b) => (b.to_string(), true),
        None => (n.clone(), in_degrees),
    };
    let angle_scale = if deg { 1f64.to_radians() } else { 1.0 };
    match base.as_str() {
        "qa" => return Ok(Some(Role::Qa(angle_scale))),
        "qs" => return Ok(Some(Role::Qs(angle_scale))),
        "euler_x" => return Ok(Some(Role::Euler(0, angle_scale))),
        "euler_y" => return Ok(Some(Role::Euler(1, angle_scale))),
        "euler_z" => return Ok(Some(Role::Euler(2, angle_scale))),
        _ => {}
    }
    for (coord, qa) in [("ankle_angle", true), ("subtalar_angle", false)] {
        if let Some(side) = base.strip_prefix(coord) {
            if side == "_r" || side == "_l" {
                strip_side(&base, model.side)?;
                return Ok(Some(if qa {
                    Role::Qa(angle_scale)
                } else {
                    Role::Qs(angle_scale)
                }));
            }
        }
    }
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        if n == format!("moment_{axis}") {
            return Ok(Some(Role::Moment(i)));
        }
    }
    let muscle = n.strip_suffix(".excitation").unwrap_or(&n);
    let find = |name: &str| {
        model
            .muscles
            .iter()
            .position(|m| m.name.eq_ignore_ascii_case(name))
    };
    if let Some(m) = find(muscle) {
        return Ok(Some(Role::Excitation(m)));
    }
    if muscle.len() > 2 && (muscle.ends_with("_r") || muscle.ends_with("_l")) {
        if let Some(m) = find(&muscle[..muscle.len() - 2]) {
            strip_side(muscle, model.side)?;
            return Ok(Some(Role::Excitation(m)));
        }
    }
    Ok(None)
}

/// Map a table to a trajectory. `mode`: forced, or inferred from the columns.
pub fn from_table(
    table: &Table,
    model: &Model,
    mode: Option<Mode>,
    ignore_unknown: bool,
) -> Result<Trajectory, String> {
    let mut warnings = Vec::new();
    let mut roles = column_roles(table, model, ignore_unknown, &mut warnings)?;
    let Some(tc) = roles.iter().position(|r| *r == Some(Role::Time)) else {
        return Err(format!(
            "{}:{}: no \"time\" column",
            table.source, table.header_line
        ));
    };
    let mode = choose_mode(table, &mut roles, mode, &mut warnings)?;
    let times = increasing_times(table, tc)?;
    let nm = model.n_muscles();
    let v = read_columns(table, &roles, nm)?;
    let motion = match mode {
        Mode::Forward => None,
        Mode::Prescribed => Some(motion_of(table, v.qa, v.qs, v.euler)?),
    };
    Ok(Trajectory {
        source: table.source.clone(),
        mode,
        times,
        lines: table.lines.clone(),
        inputs: Inputs {
            times: table.rows.iter().map(|r| r[tc]).collect(),
            n_muscles: nm,
            excitation: v.excitation,
            moment: v.moment,
        },
        motion,
        warnings,
    })
}

/// Each column's role (`None`: unknown and ignored, with a warning, when `ignore_unknown`);
/// a column that gives what an earlier one gave is an error.
fn column_roles(
    table: &Table,
    model: &Model,
    ignore_unknown: bool,
    warnings: &mut Vec<String>,
) -> Result<Vec<Option<Role>>, String> {
    let in_deg = table.in_degrees.unwrap_or(false);
    let mut roles: Vec<Option<Role>> = Vec::new();
    for (c, label) in table.columns.iter().enumerate() {
        let role = classify(label, model, in_deg)
            .map_err(|e| table.at_header(c, format!("column \"{label}\" {e}")))?;
        if role.is_none() {
            let msg = format!(
                "unknown column \"{label}\" (expected time, a muscle name such as {}, \
                 moment_x/y/z, qa/qs[_deg] or euler_x/y/z[_deg])",
                model.muscles.first().map_or("tib_ant", |m| m.name.as_str())
            );
            if !ignore_unknown {
                return Err(table.at_header(c, format!("{msg}; --ignore-unknown skips it")));
            }
            warnings.push(table.at_header(c, format!("{msg}: ignored")));
        }
        if let Some(r) = role {
            let key = std::mem::discriminant(&r);
            let same = |o: &Role| match (o, &r) {
                (Role::Excitation(a), Role::Excitation(b)) => a == b,
                (Role::Moment(a), Role::Moment(b)) => a == b,
                (Role::Euler(a, _), Role::Euler(b, _)) => a == b,
                (o, _) => std::mem::discriminant(o) == key,
            };
            if let Some(first) = roles.iter().position(|o| o.as_ref().is_some_and(same)) {
                return Err(table.at_header(
                    c,
                    format!(
                        "column \"{label}\" gives {} again (already column {} \"{}\")",
                        r.describe(model),
                        first + 1,
                        table.columns[first]
                    ),
                ));
            }
        }
        roles.push(role);
    }
    Ok(roles)
}

/// The mode given, or the one the columns imply; with an explicit mode the other mode's
/// columns are dropped, with a warning.
fn choose_mode(
    table: &Table,
    roles: &mut [Option<Role>],
    mode: Option<Mode>,
    warnings: &mut Vec<String>,
) -> Result<Mode, String> {
    let has = |f: &dyn Fn(Role) -> bool| roles.iter().flatten().any(|r| f(*r));
    let has_motion = has(&|r: Role| r.is_motion());
    let has_moment = has(&|r: Role| matches!(r, Role::Moment(_)));
    let mode = match mode {
        Some(m) => m,
        None if has_motion && has_moment => {
            return Err(format!(
                "{}:{}: both moment columns (forward mode) and motion columns (prescribed mode); \
                 choose one with --mode forward|prescribed",
                table.source, table.header_line
            ))
        }
        None if has_motion => Mode::Prescribed,
        None => Mode::Forward,
    };
    for (c, r) in roles.iter_mut().enumerate() {
        let unused = match (*r, mode) {
            (Some(x), Mode::Forward) => x.is_motion(),
            (Some(Role::Moment(_)), Mode::Prescribed) => true,
            _ => false,
        };
        if unused {
            warnings.push(table.at_header(
                c,
                format!(
                    "column \"{}\" is not used in {} mode: ignored",
                    table.columns[c],
                    mode.name()
                ),
            ));
            *r = None;
        }
    }
    Ok(mode)
}

/// The time column (`tc`), at least two rows, strictly increasing.
fn increasing_times(table: &Table, tc: usize) -> Result<Vec<f64>, String> {
    let nt = table.rows.len();
    if nt < 2 {
        return Err(format!(
            "{}: needs at least two rows of data (a time and its inputs per row), found {nt}",
            table.source
        ));
    }
    let times: Vec<f64> = table.rows.iter().map(|r| r[tc]).collect();
    for k in 1..nt {
        if times[k] <= times[k - 1] {
            return Err(table.at(
                k,
                tc,
                format!(
                    "time {} does not increase (previous row: {})",
                    times[k],
                    times[k - 1]
                ),
            ));
        }
    }
    Ok(times)
}

/// The columns' values by role, in radians for angles.
#[derive(Default)]
struct ColumnValues {
    /// Row-major `[k * n_muscles + m]`; empty when no column gives an excitation.
    excitation: Vec<f64>,
    /// Row-major `[k * 3 + i]`; empty when no column gives a moment.
    moment: Vec<f64>,
    qa: Option<Vec<f64>>,
    qs: Option<Vec<f64>>,
    euler: [Option<Vec<f64>>; 3],
}

fn read_columns(table: &Table, roles: &[Option<Role>], nm: usize) -> Result<ColumnValues, String> {
    let nt = table.rows.len();
    let mut v = ColumnValues::default();
    let (excitation, moment) = (&mut v.excitation, &mut v.moment);
    for (c, r) in roles.iter().enumerate() {
        let col = || table.rows.iter().map(|row| row[c]);
        match r {
            Some(Role::Excitation(m)) => {
                if excitation.is_empty() {
                    *excitation = vec![0.0; nt * nm];
                }
                for (k, u) in col().enumerate() {
                    if !(0.0..=1.0).contains(&u) {
                        return Err(table.at(
                            k,
                            c,
                            format!("excitation must be in [0, 1], got {u}"),
                        ));
                    }
                    excitation[k * nm + m] = u;
                }
            }
            Some(Role::Moment(i)) => {
                if moment.is_empty() {
                    *moment = vec![0.0; nt * 3];
                }
                for (k, x) in col().enumerate() {
                    moment[k * 3 + i] = x;
                }
            }
            Some(Role::Qa(s)) => v.qa = Some(col().map(|x| x * s).collect()),
            Some(Role::Qs(s)) => v.qs = Some(col().map(|x| x * s).collect()),
            Some(Role::Euler(i, s)) => v.euler[*i] = Some(col().map(|x| x * s).collect()),
            _ => {}
        }
    }
    Ok(v)
}

fn motion_of(
    table: &Table,
    qa: Option<Vec<f64>>,
    qs: Option<Vec<f64>>,
    euler: [Option<Vec<f64>>; 3],
) -> Result<MotionSpec, String> {
    let at = |m: &str| format!("{}:{}: {m}", table.source, table.header_line);
    let n_euler = euler.iter().filter(|e| e.is_some()).count();
    let joints = qa.is_some() || qs.is_some();
    if joints && n_euler > 0 {
        return Err(at(
            "both joint-angle (qa/qs) and Euler-angle columns; give one description of the motion",
        ));
    }
    if joints {
        return match (qa, qs) {
            (Some(qa), Some(qs)) => Ok(MotionSpec::Joints { qa, qs }),
            (None, _) => Err(at(
                "prescribed motion needs the ankle angle too (qa, qa_deg or ankle_angle_r)",
            )),
            (_, None) => Err(at(
                "prescribed motion needs the subtalar angle too (qs, qs_deg or subtalar_angle_r)",
            )),
        };
    }
    if n_euler == 0 {
        return Err(at(
            "prescribed mode needs motion columns: qa and qs (rad, or qa_deg/qs_deg), or \
             euler_x/y/z (rad, or euler_x_deg/…)",
        ));
    }
    if n_euler < 3 {
        let missing: Vec<&str> = ["euler_x", "euler_y", "euler_z"]
            .iter()
            .zip(&euler)
            .filter(|(_, e)| e.is_none())
            .map(|(n, _)| *n)
            .collect();
        return Err(at(&format!(
            "Euler-angle motion needs all three angles; missing {}",
            missing.join(", ")
        )));
    }
    let [Some(x), Some(y), Some(z)] = euler else {
        unreachable!()
    };
    Ok(MotionSpec::Euler(
        (0..x.len()).map(|k| [x[k], y[k], z[k]]).collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io_csv::parse_csv;

    fn traj(text: &str, mode: Option<Mode>) -> Result<Trajectory, String> {
        let m = Model::default_model();
        from_table(&parse_csv(text, "f.csv").unwrap(), &m, mode, false)
    }

    #[test]
    fn infers_modes() {
        let t = traj("time,moment_x,tib_ant\n0,1,0\n1,1,0.5\n", None).unwrap();
        assert_eq!(t.mode, Mode::Forward);
        assert_eq!(t.inputs.moment, [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        assert_eq!(t.inputs.excitation[12], 0.5);
        let t = traj("time,qa_deg,qs\n0,10,0\n1,20,0.1\n", None).unwrap();
        assert_eq!(t.mode, Mode::Prescribed);
        let Some(MotionSpec::Joints { qa, .. }) = t.motion else {
            panic!()
        };
        assert!((qa[0] - 10f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn accepts_opensim_names() {
        let t = traj(
            "time,tib_ant_r.excitation,/forceset/soleus_r\n0,0.1,0.2\n1,0,0\n",
            None,
        )
        .unwrap();
        assert_eq!(t.inputs.excitation[0], 0.1);
        assert_eq!(t.inputs.excitation[9], 0.2);
        let e = traj("time,tib_ant_l\n0,0\n1,0\n", None).unwrap_err();
        assert!(e.contains("left-side"), "{e}");
    }

    #[test]
    fn column_errors_name_the_column() {
        let e = traj("time,bogus\n0,0\n1,0\n", None).unwrap_err();
        assert!(e.starts_with("f.csv:1:2: unknown column \"bogus\""), "{e}");
        let e = traj("time,tib_ant,tib_ant.excitation\n0,0,0\n1,0,0\n", None).unwrap_err();
        assert!(e.starts_with("f.csv:1:3:"), "{e}");
        let e = traj("time,tib_ant\n0,0\n1,1.5\n", None).unwrap_err();
        assert!(e.starts_with("f.csv:3:2: excitation"), "{e}");
        let e = traj("time,moment_x,qa,qs\n0,0,0,0\n1,0,0,0\n", None).unwrap_err();
        assert!(e.contains("--mode"), "{e}");
        let e = traj("time,euler_x_deg\n0,0\n1,0\n", None).unwrap_err();
        assert!(e.contains("missing euler_y, euler_z"), "{e}");
    }
}
