//! Options shared by `ankle simulate` and `ankle batch`, and their checks (usage errors).

use std::path::PathBuf;

use clap::builder::{PossibleValuesParser, TypedValueParser};

use ankle_core::integrate::{Method, Options};

use crate::output::Format;
use crate::run::{InitSpec, JobOptions, TimeSpec};
use crate::trajectory::Mode;

/// Exit codes of `simulate` and `batch`.
pub const EXIT_FAILED: u8 = 1;
pub const EXIT_USAGE: u8 = 2;
pub const EXIT_INTERRUPTED: u8 = 130;

#[derive(clap::Args, Clone, Debug)]
pub struct RunArgs {
    /// forward: excitations and/or moments in, motion out; prescribed: motion in, required
    /// moments and tensions out. Inferred from the columns when omitted.
    #[arg(long, value_parser = mode_parser())]
    pub mode: Option<Mode>,
    /// Integrator: implicit (alias radau5, for stiff runs), rk45 (alias dopri5) or rk23 (alias
    /// bs3, the cheapest at loose tolerances, 1e-2 to 1e-4).
    #[arg(long, default_value = "implicit", value_parser = parse_method)]
    pub method: Method,
    /// Relative tolerance of the integrator.
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Absolute tolerance of the integrator.
    #[arg(long, default_value_t = 1e-8)]
    pub atol: f64,
    /// Largest number of integrator steps per trajectory (bounds a run that stalls).
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    pub max_steps: usize,
    /// Output every DT seconds from the first input time to the last (default: forward runs
    /// every 0.001 s, prescribed runs at the input's own times).
    #[arg(long, value_name = "DT", conflicts_with_all = ["t_out", "input_times"])]
    pub dt: Option<f64>,
    /// Output at these times, in seconds, comma-separated.
    #[arg(
        long,
        value_name = "T1,T2,...",
        allow_hyphen_values = true,
        conflicts_with = "input_times"
    )]
    pub t_out: Option<String>,
    /// Output at the input file's own sample times (the default of prescribed runs).
    #[arg(long)]
    pub input_times: bool,
    /// Switch gravity off (the model's gravity vector set to zero): the tissues alone, the
    /// foot's weight supported.
    #[arg(long)]
    pub no_gravity: bool,
    /// Forward mode: start at rest with the joints at these angles (degrees, ankle then
    /// subtalar; default 0,0). Write negative values as --q0-deg=-5,3.
    #[arg(
        long,
        value_name = "QA,QS",
        allow_hyphen_values = true,
        conflicts_with_all = ["equilibrium", "initial_state"]
    )]
    pub q0_deg: Option<String>,
    /// Forward mode: start at rest where the moments balance (static equilibrium).
    #[arg(long, conflicts_with = "initial_state")]
    pub equilibrium: bool,
    /// Start from a full state vector: a `state,value` file as written by
    /// `simulate --final-state`, bare numbers, or a JSON array.
    #[arg(long, value_name = "FILE")]
    pub initial_state: Option<PathBuf>,
    /// Warn about unknown input columns instead of failing.
    #[arg(long)]
    pub ignore_unknown: bool,
    /// Result file format (default: from the output file name, else csv).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Print only errors.
    #[arg(short, long)]
    pub quiet: bool,
    /// One JSON object per finished trajectory (and a final summary object) on stdout.
    #[arg(long, conflicts_with = "quiet")]
    pub json: bool,
}

/// `--mode`: the core's [`Mode`] by name, listing the names in `--help` and errors.
fn mode_parser() -> impl TypedValueParser<Value = Mode> {
    PossibleValuesParser::new(Mode::ALL.map(Mode::name))
        .map(|s| Mode::parse(&s).expect("a possible value names a mode"))
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse::<Method>().map_err(|e| e.to_string())
}

/// Comma-separated numbers; `what` names the option in errors.
pub fn parse_list(s: &str, what: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .enumerate()
        .map(|(i, f)| {
            let f = f.trim();
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "{what}: value {} \"{f}\" is not a finite number",
                    i + 1
                )),
            }
        })
        .collect()
}

pub fn parse_q0(s: &str) -> Result<[f64; 2], String> {
    match parse_list(s, "--q0-deg")?.as_slice() {
        [a, b] => Ok([*a, *b]),
        v => Err(format!(
            "--q0-deg: expected two angles QA,QS in degrees, got {} values",
            v.len()
        )),
    }
}

pub fn check_dt(dt: f64) -> Result<f64, String> {
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(format!("--dt: must be a finite step > 0 s, got {dt}"))
    }
}

pub fn check_tolerances(rtol: f64, atol: f64, max_steps: usize) -> Result<(), String> {
    Options {
        rtol,
        atol,
        max_steps,
        ..Options::default()
    }
    .validate()
    .map_err(|e| e.to_string().replace("input `", "`--"))
}

impl RunArgs {
    /// The model these flags run: `model` itself, or with gravity off (`--no-gravity`).
    pub fn model(&self, model: ankle_core::Model) -> ankle_core::Model {
        if self.no_gravity {
            model.without_gravity()
        } else {
            model
        }
    }

    /// The job options these flags give; an `Err` is a usage error.
    pub fn job_options(&self, format: Format) -> Result<JobOptions, String> {
        check_tolerances(self.rtol, self.atol, self.max_steps)?;
        let times = match (&self.dt, &self.t_out) {
            (Some(dt), _) => TimeSpec::Dt(check_dt(*dt)?),
            (None, Some(list)) => {
                let v = parse_list(list, "--t-out")?;
                if let Some(k) = (1..v.len()).find(|&k| v[k] < v[k - 1]) {
                    return Err(format!(
                        "--t-out: times must not decrease ({} after {})",
                        v[k],
                        v[k - 1]
                    ));
                }
                TimeSpec::List(v)
            }
            (None, None) if self.input_times => TimeSpec::Input,
            (None, None) => TimeSpec::Default,
        };
        let initial = if let Some(q) = &self.q0_deg {
            InitSpec::Q0Deg(parse_q0(q)?)
        } else if self.equilibrium {
            InitSpec::Equilibrium
        } else if let Some(p) = &self.initial_state {
            InitSpec::File(p.clone())
        } else {
            InitSpec::Neutral
        };
        Ok(JobOptions {
            mode: self.mode,
            method: self.method,
            rtol: self.rtol,
            atol: self.atol,
            max_steps: self.max_steps,
            times,
            initial,
            ignore_unknown: self.ignore_unknown,
            format: self.format.unwrap_or(format),
        })
    }
}
