//! One trajectory, start to finish: read, map the columns, simulate or prescribe, write the
//! result atomically, and record what happened.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{
    prescribe, simulate, InitialState, Motion, RowCount, SimulationOptions, SimulationResult,
};
use ankle_core::system::StateLayout;
use ankle_core::{AnkleError, Model};

use crate::io_csv::{display, fmt_num, is_skippable, parse_num};
use crate::output::{save_result, Format};
use crate::summary::{Peaks, Record, Status};
use crate::trajectory::{from_table, read_table, Mode, MotionSpec, Trajectory};

/// The output step of a forward run when none is given: 1 ms (a 4-row step input still gives
/// its response; prescribed runs default to the motion's own sample times).
pub const DEFAULT_FORWARD_DT: f64 = 1e-3;

/// Output times.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeSpec {
    /// Forward runs every [`DEFAULT_FORWARD_DT`], prescribed runs at the input's times.
    Default,
    /// The input file's sample times.
    Input,
    /// Every `dt` seconds from the first input time up to the last.
    Dt(f64),
    /// Given times.
    List(Vec<f64>),
}

/// How a forward run starts.
#[derive(Debug, Clone, PartialEq)]
pub enum InitSpec {
    /// At rest at neutral (qa = qs = 0).
    Neutral,
    /// At rest at the given angles (degrees).
    Q0Deg([f64; 2]),
    /// At rest where the moments balance.
    Equilibrium,
    /// A full state vector from a file.
    File(PathBuf),
}

/// Everything a trajectory needs besides the model.
#[derive(Debug, Clone, PartialEq)]
pub struct JobOptions {
    pub mode: Option<Mode>,
    pub method: Method,
    pub rtol: f64,
    pub atol: f64,
    pub max_steps: usize,
    pub times: TimeSpec,
    pub initial: InitSpec,
    pub ignore_unknown: bool,
    pub format: Format,
}

/// One trajectory to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    pub opts: JobOptions,
}

/// The outcome of a job: its record and, on success, the final state.
pub struct Outcome {
    pub record: Record,
    pub final_state: Option<Vec<f64>>,
}

/// What another thread can read of a running job: the output rows written so far and how
/// many there will be (0 until the trajectory has been read).
#[derive(Debug, Default)]
pub struct JobWatch {
    pub rows: RowCount,
    pub total: AtomicUsize,
}

impl JobWatch {
    /// A watch whose row count counts.
    pub fn new() -> Self {
        Self {
            rows: RowCount::new(),
            total: AtomicUsize::new(0),
        }
    }

    /// (rows written, rows in all).
    pub fn progress(&self) -> (usize, usize) {
        (self.rows.get(), self.total.load(Ordering::Relaxed))
    }
}

/// Run one job. Never panics on bad input: every failure becomes an error record.
pub fn run_job(model: &Model, job: &Job) -> Outcome {
    run_job_watched(model, job, &JobWatch::default())
}

/// [`run_job`], counting its output rows in `watch`.
pub fn run_job_watched(model: &Model, job: &Job, watch: &JobWatch) -> Outcome {
    let start = Instant::now();
    let mut record = Record::new(
        display(&job.input),
        display(&job.output),
        Status::Ok,
        String::new(),
    );
    let final_state = match run_inner(model, job, &mut record, watch) {
        Ok(x) => Some(x),
        Err(e) => {
            record.status = Status::Error;
            record.message = e;
            None
        }
    };
    record.wall_time_s = Some(start.elapsed().as_secs_f64());
    Outcome {
        record,
        final_state,
    }
}

fn run_inner(
    model: &Model,
    job: &Job,
    rec: &mut Record,
    watch: &JobWatch,
) -> Result<Vec<f64>, String> {
    let o = &job.opts;
    let table = read_table(&job.input)?;
    let tr = from_table(&table, model, o.mode, o.ignore_unknown)?;
    rec.mode = Some(tr.mode);
    rec.warnings.extend(tr.warnings.iter().cloned());
    let t_out = output_times(&tr, &o.times, result_width(model, tr.mode))?;
    watch.total.store(t_out.len(), Ordering::Relaxed);
    let initial = match &o.initial {
        InitSpec::Neutral => InitialState::Equilibrium {
            q: Some([0.0, 0.0]),
        },
        InitSpec::Q0Deg(q) => InitialState::Equilibrium {
            q: Some([q[0].to_radians(), q[1].to_radians()]),
        },
        InitSpec::Equilibrium => InitialState::Equilibrium { q: None },
        InitSpec::File(p) => InitialState::Given(read_state(model, p)?),
    };
    if tr.mode == Mode::Prescribed
        && matches!(o.initial, InitSpec::Q0Deg(_) | InitSpec::Equilibrium)
    {
        rec.warnings.push(format!(
            "{}: --q0-deg/--equilibrium ignored in prescribed mode (the motion sets the joints)",
            tr.source
        ));
    }
    let options = SimulationOptions {
        method: o.method,
        integrator: Options {
            rtol: o.rtol,
            atol: o.atol,
            max_steps: o.max_steps,
            ..Options::default()
        },
        initial,
        rows: watch.rows.clone(),
        ..SimulationOptions::default()
    };
    let result = match &tr.motion {
        None => simulate(model, &tr.inputs, &t_out, &options),
        Some(spec) => {
            let motion = match spec {
                MotionSpec::Joints { qa, qs } => Motion {
                    times: tr.times.clone(),
                    qa: qa.clone(),
                    qs: qs.clone(),
                },
                MotionSpec::Euler(e) => {
                    let (m, worst) =
                        Motion::from_euler(model, &tr.times, e).map_err(|err| locate(&tr, &err))?;
                    let deg = worst.to_degrees();
                    rec.ik_residual_deg = Some(deg);
                    if deg > 0.5 {
                        rec.warnings.push(format!(
                            "{}: the two joints reach the Euler angles only approximately \
                             (largest inverse-kinematics residual {deg:.3}°)",
                            tr.source
                        ));
                    }
                    m
                }
            };
            prescribe(model, &motion, &tr.inputs, &t_out, &options)
        }
    }
    .map_err(|e| locate(&tr, &e))?;
    write_result(model, job, &result, rec)?;
    Ok(result.final_state)
}

fn write_result(
    model: &Model,
    job: &Job,
    result: &SimulationResult,
    rec: &mut Record,
) -> Result<(), String> {
    save_result(&job.output, job.opts.format, &result.columns, &result.data)?;
    rec.n_times = result.n_times;
    rec.stats = Some(result.stats);
    rec.peaks = Some(Peaks::of(
        model,
        &result.columns,
        result.data.chunks(result.columns.len()),
    ));
    Ok(())
}

/// An error of the core, located in the input file where it can be.
fn locate(tr: &Trajectory, e: &AnkleError) -> String {
    match e {
        AnkleError::Integration { time, .. } => format!("{}: {e}", tr.line_at_time(*time)),
        AnkleError::Input { field, .. } => {
            let per_row = ["time[", "excitation[", "moment[", "euler[", "motion."]
                .iter()
                .any(|p| field.starts_with(p));
            let k = field
                .split_once('[')
                .and_then(|(_, r)| r.split(|c: char| !c.is_ascii_digit()).next())
                .and_then(|d| d.parse::<usize>().ok());
            match (per_row, k) {
                (true, Some(k)) => format!("{}: {e}", tr.line_of(k)),
                _ => format!("{}: {e}", tr.source),
            }
        }
        _ => format!("{}: {e}", tr.source),
    }
}

/// The columns of a result file of `mode` (the core's, degree columns included).
pub fn result_columns(model: &Model, mode: Mode) -> Vec<String> {
    let core = match mode {
        Mode::Forward => ankle_core::output::Mode::Forward,
        Mode::Prescribed => ankle_core::output::Mode::Prescribed,
    };
    ankle_core::output::columns(model, core)
}

fn result_width(model: &Model, mode: Mode) -> usize {
    result_columns(model, mode).len()
}

/// The output times of a trajectory; a `--dt` that asks for more rows (of `width` values)
/// than memory holds is an error saying how much they would need.
pub fn output_times(tr: &Trajectory, spec: &TimeSpec, width: usize) -> Result<Vec<f64>, String> {
    let (t0, t1) = (tr.times[0], *tr.times.last().expect("two rows"));
    Ok(match spec {
        TimeSpec::Default if tr.mode == Mode::Forward => {
            return output_times(tr, &TimeSpec::Dt(DEFAULT_FORWARD_DT), width)
        }
        TimeSpec::Input | TimeSpec::Default => tr.times.clone(),
        TimeSpec::Dt(dt) => {
            let steps = (t1 - t0) / dt + 1e-9;
            if !steps.is_finite() || steps >= u64::MAX as f64 {
                return Err(format!(
                    "{}: --dt {dt} s over [{t0}, {t1}] s gives more output times than can be \
                     counted",
                    tr.source
                ));
            }
            let n = steps.floor() as usize;
            let dims = [(n + 1, "output times"), (width + 1, "values")];
            ankle_core::memory::f64_count("--dt", &dims)
                .map_err(|e| format!("{}: {e}", tr.source))?;
            // Snapped to whole nanoseconds when that is within rounding (0.15, not
            // 0.15000000000000002).
            let snap = |t: f64| {
                let r = (t * 1e9).round() / 1e9;
                if (r - t).abs() <= 1e-12 * t.abs().max(1.0) {
                    r
                } else {
                    t
                }
            };
            (0..=n).map(|k| snap(t0 + k as f64 * dt)).collect()
        }
        TimeSpec::List(v) => {
            if v[0] < t0 {
                return Err(format!(
                    "{}: --t-out starts at {} s, before the input's first time {t0} s",
                    tr.source, v[0]
                ));
            }
            v.clone()
        }
    })
}

/// A state file: `state,value` lines as `--final-state` writes them (names checked), or bare
/// numbers separated by commas, spaces or newlines (`#` comments), or a JSON array.
pub fn read_state(model: &Model, path: &Path) -> Result<Vec<f64>, String> {
    let src = display(path);
    let text = crate::read_input(path)?;
    let lay = StateLayout::of(model);
    let names = lay.names(model);
    let values: Vec<f64> = if text.trim_start().starts_with('[') {
        serde_json::from_str(&text)
            .map_err(|e| format!("{src}:{}:{}: {e}", e.line(), e.column()))?
    } else if text.lines().find(|l| !is_skippable(l)).map(str::trim) == Some("state,value") {
        let mut v = vec![f64::NAN; names.len()];
        for (i, l) in text
            .lines()
            .enumerate()
            .skip_while(|(_, l)| is_skippable(l))
            .skip(1)
        {
            if is_skippable(l) {
                continue;
            }
            let n = i + 1;
            let (name, val) = l
                .split_once(',')
                .ok_or_else(|| format!("{src}:{n}: expected `name,value`"))?;
            let k = names
                .iter()
                .position(|x| x == name.trim())
                .ok_or_else(|| format!("{src}:{n}:1: unknown state \"{}\"", name.trim()))?;
            v[k] = parse_num(val.trim()).map_err(|e| format!("{src}:{n}:2: {e}"))?;
        }
        if let Some(k) = v.iter().position(|x| x.is_nan()) {
            return Err(format!("{src}: state \"{}\" missing", names[k]));
        }
        v
    } else {
        let mut v = Vec::new();
        for (i, l) in text.lines().enumerate() {
            if is_skippable(l) {
                continue;
            }
            for (c, f) in l
                .split([',', ' ', '\t'])
                .filter(|f| !f.is_empty())
                .enumerate()
            {
                v.push(parse_num(f).map_err(|e| format!("{src}:{}:{}: {e}", i + 1, c + 1))?);
            }
        }
        v
    };
    if values.len() != names.len() {
        return Err(format!(
            "{src}: {} values, the model has {} states ({}, …)",
            values.len(),
            names.len(),
            names[..4].join(", ")
        ));
    }
    Ok(values)
}

/// The final state as `state,value` lines (readable by `--initial-state`).
pub fn state_text(model: &Model, x: &[f64]) -> String {
    let names = StateLayout::of(model).names(model);
    let mut s = String::from("state,value\n");
    for (n, v) in names.iter().zip(x) {
        s.push_str(&format!("{n},{}\n", fmt_num(*v)));
    }
    s
}
