//! `ankle plan`: the largest-range rosette that keeps every limit, written as a trajectory
//! file (`ankle assess` and `ankle simulate` read it), a JSON report and a figure.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ankle_core::kinematics::euler_xyz;
use ankle_core::rehab::{plan, Direction, Plan, PlanOptions};
use ankle_core::Model;
use serde_json::json;

use crate::args::{EXIT_FAILED, EXIT_USAGE};
use crate::assess_cmd::{assessment_json, LimitArgs};
use crate::io_csv::display;
use crate::output::write_atomic;
use crate::paths::resolved;
use crate::reproduce::plot::{self, Panel, Series};
use crate::ModelArgs;

#[derive(clap::Args, Clone, Debug)]
pub struct PlanArgs {
    /// Directions of the petals, in order: df, pf, inv, ev and the 45° combinations
    /// df+inv, df+ev, pf+inv, pf+ev.
    #[arg(long, value_name = "D1,D2,...", default_value = "df,pf,inv,ev")]
    pub directions: String,
    #[command(flatten)]
    pub limits: LimitArgs,
    /// Peak angular speed of each petal (deg/s).
    #[arg(long, value_name = "DEG_PER_S", default_value_t = 20.0)]
    pub speed: f64,
    /// Largest amplitude searched per direction (deg in the joint-angle plane).
    #[arg(long, value_name = "DEG", default_value_t = 60.0)]
    pub max_range_deg: f64,
    /// Amplitude resolution of the search (deg).
    #[arg(long, value_name = "DEG", default_value_t = 0.25)]
    pub tolerance_deg: f64,
    /// Largest sample interval of the written trajectory (s).
    #[arg(long, value_name = "DT", default_value_t = 0.02)]
    pub dt: f64,
    /// The trajectory file (CSV: time, qa, qs in rad); FILE-stem.json and .svg go beside it.
    #[arg(short, long)]
    pub output: PathBuf,
    /// No progress on stderr.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn usage(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_USAGE)
}

fn options(args: &PlanArgs) -> Result<PlanOptions, String> {
    let directions = args
        .directions
        .split(',')
        .map(Direction::parse)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("--directions: {e}"))?;
    Ok(PlanOptions {
        directions,
        speed_deg_s: args.speed,
        max_amplitude_deg: args.max_range_deg,
        tolerance_deg: args.tolerance_deg,
        dt: args.dt,
        ..PlanOptions::default()
    })
}

/// The motion as CSV, radians written in full precision (the assessed values, bit for bit).
fn trajectory_csv(p: &Plan) -> String {
    let m = &p.motion;
    let mut s = String::from("time,qa,qs\n");
    for k in 0..m.times.len() {
        s += &format!("{},{},{}\n", m.times[k], m.qa[k], m.qs[k]);
    }
    s
}

fn plan_json(p: &Plan, name: &str) -> String {
    let dirs: Vec<_> = p
        .directions
        .iter()
        .map(|d| {
            json!({"direction": d.direction.name(), "amplitude_deg": d.amplitude_deg,
                "limited_by": d.limited_by, "tip_euler_deg": d.tip_euler_deg,
                "reached_deg": d.reached_deg, "physiological_deg": d.physiological_deg})
        })
        .collect();
    let v = json!({"trajectory": name, "directions": dirs,
        "duration_s": p.motion.times.last(), "assessment": assessment_json(name, &p.assessment)});
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

/// The planned path and the physiological range in the foot's inversion-flexion plane.
fn figure(model: &Model, p: &Plan, path: &Path) -> Result<(), String> {
    let eu: Vec<[f64; 3]> = (0..p.motion.times.len())
        .map(|k| euler_xyz(model, p.motion.qa[k], p.motion.qs[k]).map(f64::to_degrees))
        .collect();
    let [df, pf, inv, ev] = ankle_core::experiments::literature::ROM_NORMS_DEG;
    let (mut bx, mut by) = (Vec::new(), Vec::new());
    for k in 0..=96 {
        let a = k as f64 / 96.0 * std::f64::consts::TAU;
        let (c, s) = (a.cos(), a.sin());
        bx.push(c * if c > 0.0 { inv } else { ev });
        by.push(s * if s > 0.0 { df } else { pf });
    }
    let p = Panel::new(
        "",
        "inversion + / eversion - (deg)",
        "dorsiflexion + / plantarflexion - (deg)",
    )
    .with(Series::new(
        "planned (foot Euler angles)",
        eu.iter().map(|e| e[1]).collect(),
        eu.iter().map(|e| e[0]).collect(),
        0,
    ))
    .with(Series::new("physiological range (ROM norms)", bx, by, 1).dashed());
    plot::figure(
        path,
        "Planned range against the physiological range",
        &[p],
        1,
        (760, 660),
    )
}

fn report(p: &Plan) {
    eprintln!(
        "{:<8} {:>10} {:>10} {:>14}  limited by",
        "direction", "amplitude", "reached", "physiological"
    );
    for d in &p.directions {
        eprintln!(
            "{:<8} {:>9.2}° {:>9.2}° {:>13.1}°  {}",
            d.direction.name(),
            d.amplitude_deg,
            d.reached_deg,
            d.physiological_deg,
            d.limited_by
        );
    }
    eprintln!(
        "margin {:+.3} (worst: {})",
        p.assessment.margin(),
        p.assessment.worst().0
    );
}

pub fn run(args: &PlanArgs) -> ExitCode {
    let model = match args.model.load() {
        Ok(m) => m,
        Err(e) => return usage(e),
    };
    let (limits, opts) = match (args.limits.load(&model), options(args)) {
        (Ok(l), Ok(o)) => (l, o),
        (Err(e), _) | (_, Err(e)) => return usage(e),
    };
    let stem = args.output.with_extension("");
    let json_path = PathBuf::from(format!("{}.json", stem.display()));
    let svg_path = PathBuf::from(format!("{}.svg", stem.display()));
    let inputs = args.limits.limits.iter().chain(args.model.model.iter());
    if let Some(p) = inputs.into_iter().find(|p| {
        [&args.output, &json_path, &svg_path]
            .iter()
            .any(|o| resolved(o) == resolved(p))
    }) {
        return usage(format!(
            "{}: an output would overwrite this input",
            display(p)
        ));
    }
    let bar = !args.quiet && std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        if bar {
            eprint!("\rplanning: {done}/{total} trial runs");
        }
    };
    if !args.quiet {
        eprintln!(
            "planning {} directions (each a bisection of trial runs)",
            opts.directions.len()
        );
    }
    let p = match plan(&model, &limits, &opts, &progress) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_FAILED);
        }
    };
    if bar {
        eprintln!();
    }
    if !args.quiet {
        report(&p);
    }
    let name = display(&args.output);
    let written = write_atomic(&args.output, &trajectory_csv(&p))
        .and_then(|_| write_atomic(&json_path, &plan_json(&p, &name)))
        .and_then(|_| figure(&model, &p, &svg_path));
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_FAILED)
        }
    }
}
