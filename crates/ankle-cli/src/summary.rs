//! One record per trajectory (status, error, peaks, solver statistics, wall time) and the
//! batch summary file (`summary.csv` or `summary.json`).

use ankle_core::integrate::Stats;
use ankle_core::Model;
use serde_json::{json, Value};

use crate::io_csv::{fmt_num, quote};
use crate::trajectory::Mode;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Error,
    /// `--resume`: the result file already existed.
    Skipped,
    /// Ctrl-C came before the trajectory started.
    NotRun,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Error => "error",
            Status::Skipped => "skipped",
            Status::NotRun => "not_run",
        }
    }
}

/// Peak values of one result table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Peaks {
    /// Largest force of each ligament (N), in model order.
    pub ligaments: Vec<f64>,
    /// Largest tendon force of each muscle (N), in model order.
    pub tendons: Vec<f64>,
    /// Largest |element moment| per anatomical axis (N·m).
    pub element_moment: [f64; 3],
    /// Largest |required moment| per axis (prescribed mode only).
    pub required_moment: Option<[f64; 3]>,
}

impl Peaks {
    /// From a result table (column names, rows).
    pub fn of<'a>(
        model: &Model,
        columns: &[String],
        rows: impl Iterator<Item = &'a [f64]>,
    ) -> Peaks {
        let idx = |name: &str| columns.iter().position(|c| c == name);
        let lig: Vec<Option<usize>> = model
            .ligaments
            .iter()
            .map(|l| idx(&format!("{}.force", l.name)))
            .collect();
        let ten: Vec<Option<usize>> = model
            .muscles
            .iter()
            .map(|m| idx(&format!("{}.tendon_force", m.name)))
            .collect();
        let em: Vec<Option<usize>> = ["x", "y", "z"]
            .iter()
            .map(|a| idx(&format!("element_moment_{a}")))
            .collect();
        let rm: Vec<Option<usize>> = ["x", "y", "z"]
            .iter()
            .map(|a| idx(&format!("required_moment_{a}")))
            .collect();
        let mut p = Peaks {
            ligaments: vec![0.0; lig.len()],
            tendons: vec![0.0; ten.len()],
            element_moment: [0.0; 3],
            required_moment: rm.iter().all(Option::is_some).then_some([0.0; 3]),
        };
        let upd = |acc: &mut f64, row: &[f64], c: Option<usize>| {
            if let Some(v) = c.and_then(|c| row.get(c)) {
                *acc = acc.max(v.abs());
            }
        };
        for row in rows {
            for (a, c) in p.ligaments.iter_mut().zip(&lig) {
                upd(a, row, *c);
            }
            for (a, c) in p.tendons.iter_mut().zip(&ten) {
                upd(a, row, *c);
            }
            for i in 0..3 {
                upd(&mut p.element_moment[i], row, em[i]);
                if let Some(r) = p.required_moment.as_mut() {
                    upd(&mut r[i], row, rm[i]);
                }
            }
        }
        p
    }
}

/// What happened to one trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub input: String,
    pub output: String,
    pub mode: Option<Mode>,
    pub status: Status,
    /// The error (`file:line: reason`) or, for skipped runs, why.
    pub message: String,
    pub n_times: usize,
    pub wall_time_s: Option<f64>,
    pub stats: Option<Stats>,
    pub peaks: Option<Peaks>,
    /// Largest inverse-kinematics residual of an Euler-angle motion (degrees).
    pub ik_residual_deg: Option<f64>,
    pub warnings: Vec<String>,
}

impl Record {
    pub fn new(input: String, output: String, status: Status, message: String) -> Record {
        Record {
            input,
            output,
            mode: None,
            status,
            message,
            n_times: 0,
            wall_time_s: None,
            stats: None,
            peaks: None,
            ik_residual_deg: None,
            warnings: Vec::new(),
        }
    }
}

/// The per-trajectory line of `--json` and the entries of `summary.json`.
pub fn record_json(model: &Model, r: &Record, with_peaks: bool) -> Value {
    let mut v = json!({
        "input": r.input,
        "output": r.output,
        "mode": r.mode.map(Mode::name),
        "status": r.status.name(),
        "error": if r.status == Status::Error { Some(&r.message) } else { None },
        "message": r.message,
        "n_times": r.n_times,
        "wall_time_s": r.wall_time_s,
        "ik_residual_deg": r.ik_residual_deg,
        "warnings": r.warnings,
    });
    if let Some(s) = &r.stats {
        let m: serde_json::Map<String, Value> = Stats::NAMES
            .iter()
            .zip(s.counts())
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect();
        v["stats"] = Value::Object(m);
    }
    if let (true, Some(p)) = (with_peaks, &r.peaks) {
        let lig: serde_json::Map<String, Value> = model
            .ligaments
            .iter()
            .zip(&p.ligaments)
            .map(|(l, f)| (l.name.clone(), json!(f)))
            .collect();
        let ten: serde_json::Map<String, Value> = model
            .muscles
            .iter()
            .zip(&p.tendons)
            .map(|(m, f)| (m.name.clone(), json!(f)))
            .collect();
        v["peak_ligament_force_n"] = Value::Object(lig);
        v["peak_tendon_force_n"] = Value::Object(ten);
        v["peak_element_moment_nm"] = json!(p.element_moment);
        v["peak_required_moment_nm"] = json!(p.required_moment);
    }
    v
}

/// `summary.json`: the model side, the counts and every record.
pub fn to_json(model: &Model, records: &[Record], interrupted: bool) -> String {
    let count = |s: Status| records.iter().filter(|r| r.status == s).count();
    let v = json!({
        "ankle_version": env!("CARGO_PKG_VERSION"),
        "model_side": format!("{:?}", model.side).to_lowercase(),
        "total": records.len(),
        "ok": count(Status::Ok),
        "error": count(Status::Error),
        "skipped": count(Status::Skipped),
        "not_run": count(Status::NotRun),
        "interrupted": interrupted,
        "trajectories": records.iter().map(|r| record_json(model, r, true)).collect::<Vec<_>>(),
    });
    let mut s = serde_json::to_string_pretty(&v).expect("JSON of plain values");
    s.push('\n');
    s
}

/// `summary.csv`: one row per trajectory; empty cells where a value does not apply.
pub fn to_csv(model: &Model, records: &[Record]) -> String {
    let mut head: Vec<String> = [
        "input",
        "output",
        "mode",
        "status",
        "error",
        "n_times",
        "wall_time_s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    head.extend(Stats::NAMES.iter().map(|s| s.to_string()));
    head.push("ik_residual_deg".into());
    for a in ["x", "y", "z"] {
        head.push(format!("peak_element_moment_{a}"));
    }
    for a in ["x", "y", "z"] {
        head.push(format!("peak_required_moment_{a}"));
    }
    head.extend(
        model
            .ligaments
            .iter()
            .map(|l| format!("peak_{}.force", l.name)),
    );
    head.extend(
        model
            .muscles
            .iter()
            .map(|m| format!("peak_{}.tendon_force", m.name)),
    );
    let mut s = head.iter().map(|h| quote(h)).collect::<Vec<_>>().join(",");
    s.push('\n');
    let opt = |v: Option<f64>| v.map(fmt_num).unwrap_or_default();
    for r in records {
        let mut row = vec![
            quote(&r.input),
            quote(&r.output),
            r.mode.map(Mode::name).unwrap_or_default().to_string(),
            r.status.name().to_string(),
            quote(&r.message),
            r.n_times.to_string(),
            opt(r.wall_time_s),
        ];
        match &r.stats {
            Some(st) => row.extend(st.counts().iter().map(|v| v.to_string())),
            None => row.extend(std::iter::repeat_n(String::new(), Stats::NAMES.len())),
        }
        row.push(opt(r.ik_residual_deg));
        let n_peaks = 6 + model.ligaments.len() + model.muscles.len();
        match &r.peaks {
            Some(p) => {
                row.extend(p.element_moment.iter().map(|v| fmt_num(*v)));
                match p.required_moment {
                    Some(m) => row.extend(m.iter().map(|v| fmt_num(*v))),
                    None => row.extend(std::iter::repeat_n(String::new(), 3)),
                }
                row.extend(p.ligaments.iter().map(|v| fmt_num(*v)));
                row.extend(p.tendons.iter().map(|v| fmt_num(*v)));
            }
            None => row.extend(std::iter::repeat_n(String::new(), n_peaks)),
        }
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}
