//! `ankle simulate`: one trajectory file in, one result file out (and optionally a summary
//! and the final state).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;

use crate::args::{RunArgs, EXIT_FAILED, EXIT_USAGE};
use crate::io_csv::display;
use crate::output::{write_atomic, Format};
use crate::paths::resolved;
use crate::progress::{run_one, LogMode, Reporter};
use crate::run::{state_text, Job};
use crate::summary::{self, Status};
use crate::ModelArgs;

#[derive(clap::Args, Clone, Debug)]
pub struct SimulateArgs {
    /// The trajectory: CSV with a header, or an OpenSim Storage file (.mot, .sto).
    pub input: PathBuf,
    /// Result file (default: INPUT-STEM_result.csv, or .sto with --format sto, in the current
    /// directory). Its extension picks the format unless --format is given.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write a summary (peaks, solver statistics): .json for JSON, anything else CSV.
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Write the final state (`state,value` lines; reusable with --initial-state).
    #[arg(long, value_name = "FILE")]
    pub final_state: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn usage(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_USAGE)
}

/// Usage errors of where the command writes: two of its files onto one, or one onto a file
/// it reads (the input, the model, the initial state).
fn check_writes(args: &SimulateArgs, output: &Path) -> Result<(), String> {
    let mut read: Vec<(&str, &Path)> = vec![("the input", args.input.as_path())];
    read.extend(args.model.model.as_deref().map(|p| ("the model file", p)));
    read.extend(
        args.run
            .initial_state
            .as_deref()
            .map(|p| ("the initial state", p)),
    );
    let mut written: Vec<(&str, &Path)> = vec![("the output", output)];
    written.extend(args.summary.as_deref().map(|p| ("--summary", p)));
    written.extend(args.final_state.as_deref().map(|p| ("--final-state", p)));
    for (i, (what, p)) in written.iter().enumerate() {
        let r = resolved(p);
        let clash = read
            .iter()
            .chain(&written[..i])
            .find(|(_, q)| resolved(q) == r);
        if let Some((other, _)) = clash {
            return Err(format!(
                "{}: {what} would overwrite {other}; give another file name",
                display(p)
            ));
        }
    }
    Ok(())
}

pub fn run(args: &SimulateArgs) -> ExitCode {
    let model = match args.model.load() {
        Ok(m) => args.run.model(m),
        Err(e) => return usage(e),
    };
    let format = args
        .run
        .format
        .or(args.output.as_deref().map(Format::of_path))
        .unwrap_or(Format::Csv);
    let opts = match args.run.job_options(format) {
        Ok(o) => o,
        Err(e) => return usage(e),
    };
    let output = args.output.clone().unwrap_or_else(|| {
        let stem = args
            .input
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "trajectory".into());
        PathBuf::from(format!("{stem}_result.{}", format.ext()))
    });
    if let Err(e) = check_writes(args, &output) {
        return usage(e);
    }
    let job = Job {
        input: args.input.clone(),
        output,
        opts,
    };
    let log = Reporter::new(LogMode::of(args.run.quiet, args.run.json), 1, false);
    let outcome = run_one(&model, &job, log.mode());
    let rec = &outcome.record;
    log.finished(&model, rec, 1, 1);
    let mut failed = rec.status == Status::Error;
    if let (Some(p), Some(x)) = (&args.final_state, &outcome.final_state) {
        if let Err(e) = write_atomic(p, &state_text(&model, x)) {
            log.note("error", &e);
            failed = true;
        }
    }
    if let Some(p) = &args.summary {
        let records = std::slice::from_ref(rec);
        let text = if p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            summary::to_json(&model, records, false)
        } else {
            summary::to_csv(&model, records)
        };
        if let Err(e) = write_atomic(p, &text) {
            log.note("error", &e);
            failed = true;
        }
    }
    if log.mode() == LogMode::Json {
        log.done(
            json!({"total": 1, "ok": usize::from(!failed), "failed": usize::from(failed)}),
            "",
        );
    }
    if failed {
        ExitCode::from(EXIT_FAILED)
    } else {
        ExitCode::SUCCESS
    }
}
