//! `ankle assess`: candidate trajectories against ligament (and robot) limits: a table per
//! trajectory, a ranking (worst margin first), optionally JSON, CSV and margin figures.
//! Exit code 0 when every limit holds, 1 when one is exceeded, 2 for bad input.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ankle_core::rehab::{assess, parse_injuries, Assessment, Candidate, Limits};
use ankle_core::simulate::{Motion, SimulationOptions};
use ankle_core::Model;
use serde_json::{json, Value};

use crate::args::{check_dt, EXIT_FAILED, EXIT_USAGE};
use crate::io_csv::display;
use crate::output::write_atomic;
use crate::paths::resolved;
use crate::reproduce::plot::{figure, Panel, Series};
use crate::trajectory::{from_table, read_table, MotionSpec, Trajectory};
use crate::{read_input, ModelArgs};

#[derive(clap::Args, Clone, Debug)]
pub struct AssessArgs {
    /// Trajectories: CSV or .mot/.sto, foot Euler or joint angles (prescribed motion) or
    /// robot moments (forward); excitation columns allowed (muscles relaxed otherwise).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    #[command(flatten)]
    pub limits: LimitArgs,
    /// Assess every DT seconds (default: at the trajectory's own times).
    #[arg(long, value_name = "DT")]
    pub dt: Option<f64>,
    /// Write assessment.json, ranking.csv and one <stem>_margin.svg per trajectory here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the assessment as JSON on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
    /// No progress lines on stderr.
    #[arg(short, long)]
    pub quiet: bool,
    /// Warn about unknown input columns instead of failing.
    #[arg(long)]
    pub ignore_unknown: bool,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// The limits options `assess` and `plan` share.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct LimitArgs {
    /// Limits file (JSON: safety_factor, max_moment, ligaments.NAME.force/strain); default:
    /// the cited failure loads / 4 (docs/rehab.md).
    #[arg(long, value_name = "FILE")]
    pub limits: Option<PathBuf>,
    /// Injured ligaments keep this fraction of their strength: NAME=FRACTION,…
    #[arg(long, value_name = "NAME=FRACTION,...")]
    pub injured: Option<String>,
    /// The robot's largest moment about each anatomical axis (N·m).
    #[arg(long, value_name = "NM")]
    pub max_moment: Option<f64>,
}

impl LimitArgs {
    pub fn load(&self, model: &Model) -> Result<Limits, String> {
        let mut limits = match &self.limits {
            Some(p) => {
                let text = read_input(p)?;
                Limits::from_json(model, &text).map_err(|e| format!("{}: {e}", display(p)))?
            }
            None => Limits::default_for(model),
        };
        if let Some(text) = &self.injured {
            for (name, f) in parse_injuries(text).map_err(|e| format!("--injured: {e}"))? {
                limits
                    .injure(&name, f)
                    .map_err(|e| format!("--injured: {e}"))?;
            }
        }
        if let Some(m) = self.max_moment {
            if !(m.is_finite() && m > 0.0) {
                return Err(format!(
                    "--max-moment: must be a finite moment > 0 N·m, got {m}"
                ));
            }
            limits.max_moment = Some(m);
        }
        Ok(limits)
    }
}

fn usage(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_USAGE)
}

/// One trajectory's run and assessment.
fn assess_one(
    model: &Model,
    path: &Path,
    args: &AssessArgs,
    limits: &Limits,
) -> Result<(Assessment, Vec<String>), String> {
    let table = read_table(path)?;
    let tr = from_table(&table, model, None, args.ignore_unknown)?;
    let candidate = candidate_of(model, &tr)?;
    let t_out = match args.dt {
        None => tr.times.clone(),
        Some(dt) => {
            let (t0, t1) = (tr.times[0], *tr.times.last().unwrap_or(&tr.times[0]));
            let n = ((t1 - t0) / dt).floor() as usize;
            if n > 10_000_000 {
                return Err(format!("--dt {dt}: more than 10 million output times"));
            }
            (0..=n).map(|k| t0 + k as f64 * dt).collect()
        }
    };
    let opts = SimulationOptions::default();
    let (_, a) = assess(model, &candidate, &tr.inputs, &t_out, &opts, limits)
        .map_err(|e| format!("{}: {e}", tr.source))?;
    Ok((a, tr.warnings))
}

fn candidate_of(model: &Model, tr: &Trajectory) -> Result<Candidate, String> {
    Ok(match &tr.motion {
        None => Candidate::Moments,
        Some(MotionSpec::Joints { qa, qs }) => Candidate::Motion(Motion {
            times: tr.times.clone(),
            qa: qa.clone(),
            qs: qs.clone(),
        }),
        Some(MotionSpec::Euler(e)) => Candidate::Motion(
            Motion::from_euler(model, &tr.times, e)
                .map_err(|err| format!("{}: {err}", tr.source))?
                .0,
        ),
    })
}

fn intervals_text(v: &[ankle_core::rehab::Interval]) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let s: Vec<String> = v
        .iter()
        .map(|i| format!("{:.2}-{:.2}", i.start, i.end))
        .collect();
    s.join(" ")
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.prec$}"))
}

/// The per-ligament table of one trajectory.
fn table_text(name: &str, a: &Assessment) -> String {
    let mut s = format!(
        "{name}: margin {:+.3} (worst: {})\n{:<8} {:>9} {:>8} {:>8} {:>9} {:>7} {:>9} {:>8}  exceeded (s)\n",
        a.margin(),
        a.worst().0,
        "ligament", "peak F/N", "at/s", "limit/N", "strain", "limit", "fraction", "at/s"
    );
    for l in &a.ligaments {
        s += &format!(
            "{:<8} {:>9.2} {:>8.3} {:>8} {:>9.4} {:>7} {:>9.3} {:>8.3}  {}\n",
            l.name,
            l.peak_force,
            l.peak_force_time,
            opt(l.force_limit, 1),
            l.peak_strain,
            opt(l.strain_limit, 3),
            l.peak_fraction,
            l.peak_fraction_time,
            intervals_text(&l.exceeded)
        );
    }
    if let Some(m) = &a.moments {
        s += &format!(
            "peak |moment| x {:.2}, y {:.2}, z {:.2} N·m (limit {}) exceeded: {}\n",
            m.peak[0],
            m.peak[1],
            m.peak[2],
            opt(m.limit, 1),
            intervals_text(&m.exceeded)
        );
    }
    s
}

pub fn assessment_json(name: &str, a: &Assessment) -> Value {
    let iv = |v: &[ankle_core::rehab::Interval]| -> Value {
        v.iter().map(|i| json!([i.start, i.end])).collect()
    };
    let ligaments: Vec<Value> = a
        .ligaments
        .iter()
        .map(|l| {
            json!({"name": l.name, "force_limit": l.force_limit, "strain_limit": l.strain_limit,
                "peak_force": l.peak_force, "peak_force_time": l.peak_force_time,
                "peak_strain": l.peak_strain, "peak_strain_time": l.peak_strain_time,
                "peak_fraction": l.peak_fraction, "peak_fraction_time": l.peak_fraction_time,
                "exceeded": iv(&l.exceeded)})
        })
        .collect();
    let moments = a.moments.as_ref().map(|m| {
        json!({"peak": m.peak, "peak_time": m.peak_time, "limit": m.limit,
            "exceeded": iv(&m.exceeded)})
    });
    let (worst, fraction) = a.worst();
    json!({"trajectory": name, "passes": a.passes(), "margin": a.margin(), "worst": worst,
        "worst_fraction": fraction, "ligaments": ligaments, "moments": moments})
}

/// Margin (1 − fraction of the limit) over time, one line per ligament (and the moment).
pub fn margin_figure(path: &Path, name: &str, a: &Assessment) -> Result<(), String> {
    let margin = |fraction: &[f64]| fraction.iter().map(|f| 1.0 - f).collect();
    let mut p = Panel::new("", "time (s)", "margin (1 - fraction of limit)");
    for (i, l) in a.ligaments.iter().enumerate() {
        p = p.with(Series::new(
            l.name.clone(),
            a.times.clone(),
            margin(&l.fraction),
            i,
        ));
    }
    if let Some(m) = a.moments.as_ref().filter(|m| m.limit.is_some()) {
        p = p.with(Series::new("moment", a.times.clone(), margin(&m.fraction), 7).dashed());
    }
    let ends = vec![a.times[0], *a.times.last().unwrap_or(&a.times[0])];
    p = p.with(Series::new("limit", ends, vec![0.0, 0.0], 10).dashed());
    let title = format!("{name}: margin to each limit (below 0: exceeded)");
    figure(path, &title, &[p], 1, (900, 520))
}

fn write_outputs(
    dir: &Path,
    ranked: &[(String, Assessment)],
    inputs: &[PathBuf],
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", display(dir)))?;
    let mut csv = String::from("rank,trajectory,passes,margin,worst\n");
    let mut all = Vec::new();
    for (k, (name, a)) in ranked.iter().enumerate() {
        csv += &format!(
            "{},{name},{},{:.6},{}\n",
            k + 1,
            a.passes(),
            a.margin(),
            a.worst().0
        );
        all.push(assessment_json(name, a));
        let stem = Path::new(name)
            .file_stem()
            .map_or("trajectory".into(), |s| s.to_string_lossy());
        let svg = dir.join(format!("{stem}_margin.svg"));
        if inputs.iter().any(|p| resolved(p) == resolved(&svg)) {
            return Err(format!("{}: would overwrite an input", display(&svg)));
        }
        margin_figure(&svg, name, a)?;
    }
    write_atomic(&dir.join("ranking.csv"), &csv)?;
    let text = serde_json::to_string_pretty(&Value::Array(all)).unwrap_or_default();
    write_atomic(&dir.join("assessment.json"), &text)
}

pub fn run(args: &AssessArgs) -> ExitCode {
    let model = match args.model.load() {
        Ok(m) => m,
        Err(e) => return usage(e),
    };
    let limits = match args.limits.load(&model) {
        Ok(l) => l,
        Err(e) => return usage(e),
    };
    if let Some(dt) = args.dt {
        if let Err(e) = check_dt(dt) {
            return usage(e);
        }
    }
    let n = args.inputs.len();
    let mut ranked = Vec::with_capacity(n);
    for (k, p) in args.inputs.iter().enumerate() {
        if !args.quiet {
            eprintln!("assessing {}/{n}: {}", k + 1, display(p));
        }
        match assess_one(&model, p, args, &limits) {
            Ok((a, warnings)) => {
                warnings.iter().for_each(|w| eprintln!("warning: {w}"));
                ranked.push((display(p), a));
            }
            Err(e) => return usage(e),
        }
    }
    ranked.sort_by(|a, b| a.1.margin().total_cmp(&b.1.margin()));
    if args.json {
        let all: Vec<Value> = ranked.iter().map(|(n, a)| assessment_json(n, a)).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&Value::Array(all)).unwrap_or_default()
        );
    } else {
        for (name, a) in &ranked {
            println!("{}", table_text(name, a));
        }
        println!("ranking (worst margin first):");
        for (k, (name, a)) in ranked.iter().enumerate() {
            let verdict = if a.passes() { "ok" } else { "EXCEEDED" };
            println!(
                "{:>3}. {name}  margin {:+.3}  {verdict}  (worst: {})",
                k + 1,
                a.margin(),
                a.worst().0
            );
        }
    }
    if let Some(dir) = &args.out {
        if let Err(e) = write_outputs(dir, &ranked, &args.inputs) {
            return usage(e);
        }
    }
    if ranked.iter().all(|(_, a)| a.passes()) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_FAILED)
    }
}
