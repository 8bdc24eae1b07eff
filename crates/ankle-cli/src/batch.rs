//! `ankle batch`: many trajectories in parallel (rayon), each sequential and independent, so
//! results do not depend on the thread count. A failing trajectory does not stop the others;
//! Ctrl-C stops scheduling, lets the trajectories in flight finish and still writes the summary.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use ankle_core::Model;
use rayon::prelude::*;
use serde_json::json;

use crate::args::{RunArgs, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE};
use crate::io_csv::display;
use crate::manifest::{plan, Planned};
use crate::output::{write_atomic, Format};
use crate::paths::{make_dirs_inside, resolved};
use crate::progress::{LogMode, Reporter};
use crate::run::{output_times, result_columns, run_job, InitSpec, Job};
use crate::summary::{self, Peaks, Record, Status};
use crate::trajectory::{from_table, read_table};
use crate::ModelArgs;

#[derive(clap::Args, Clone, Debug)]
pub struct BatchArgs {
    /// A directory (every .csv, .mot and .sto file in it) or a manifest: a text file with one
    /// input path per line, or a .csv with an `input` column and per-file options.
    pub inputs: PathBuf,
    /// Output directory (created if missing): one result file per trajectory, named after the
    /// input, and the summary.
    #[arg(short, long, default_value = "ankle-batch")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Skip trajectories whose result file already exists.
    #[arg(long)]
    pub resume: bool,
    /// Summary file: .json for JSON, anything else CSV (default: OUT/summary.csv).
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn usage(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_USAGE)
}

/// A record for an existing result (`--resume`), peaks read back from it, if it is the
/// complete result of this job: a regular file (not a symlink) that parses, with the columns of
/// the job's mode and one row per output time, at those times. `Err` says why not.
fn skipped(model: &Model, job: &Job) -> Result<Record, String> {
    let meta = std::fs::symlink_metadata(&job.output).map_err(|e| e.to_string())?;
    if !meta.file_type().is_file() {
        return Err("not a regular file (a symlink or a special file)".into());
    }
    let input = read_table(&job.input)?;
    let o = &job.opts;
    let tr = from_table(&input, model, o.mode, o.ignore_unknown)?;
    let want = result_columns(model, tr.mode);
    let t_out = output_times(&tr, &o.times, want.len())?;
    let t = read_table(&job.output)?;
    if t.columns != want {
        return Err(format!(
            "its columns are not those of a {} result of this model",
            tr.mode.name()
        ));
    }
    if t.rows.len() != t_out.len() {
        return Err(format!("{} rows, expected {}", t.rows.len(), t_out.len()));
    }
    if let Some(k) = (0..t_out.len()).find(|&k| t.rows[k][0] != t_out[k]) {
        return Err(format!(
            "row {} is at t = {} s, expected {} s",
            k + 1,
            t.rows[k][0],
            t_out[k]
        ));
    }
    let mut r = Record::new(
        display(&job.input),
        display(&job.output),
        Status::Skipped,
        "result exists (--resume)".into(),
    );
    r.mode = Some(tr.mode);
    r.n_times = t.rows.len();
    r.peaks = Some(Peaks::of(
        model,
        &t.columns,
        t.rows.iter().map(Vec::as_slice),
    ));
    Ok(r)
}

/// `--resume`: the existing result if it is complete, else the job run (`run`), with a
/// warning when a result was there but not reused.
fn resumed(model: &Model, job: &Job, run: impl FnOnce() -> Record) -> Record {
    if std::fs::symlink_metadata(&job.output).is_err() {
        return run();
    }
    skipped(model, job).unwrap_or_else(|why| {
        let mut rec = run();
        rec.warnings.push(format!(
            "{}: existing result not reused ({why}); run again",
            display(&job.output)
        ));
        rec
    })
}

/// Files a batch reads: the inputs, their initial states and the model.
fn inputs_of<'a>(args: &'a BatchArgs, planned: &'a [Planned]) -> Vec<&'a Path> {
    let mut v: Vec<&Path> = planned
        .iter()
        .filter_map(|p| match p {
            Planned::Run(j) => Some(j),
            Planned::Fail(_) => None,
        })
        .flat_map(|j| {
            let state = match &j.opts.initial {
                InitSpec::File(p) => Some(p.as_path()),
                _ => None,
            };
            std::iter::once(j.input.as_path()).chain(state)
        })
        .collect();
    v.extend(args.model.model.as_deref());
    v
}

/// Usage errors of where a batch writes: the summary onto a result, or either onto a file the
/// batch reads; a result whose directory inside `--out` is not a plain directory.
fn check_writes(args: &BatchArgs, planned: &[Planned], summary: &Path) -> Result<(), String> {
    let read: HashMap<PathBuf, &Path> = inputs_of(args, planned)
        .into_iter()
        .map(|p| (resolved(p), p))
        .collect();
    let s = resolved(summary);
    if let Some(p) = read.get(&s) {
        return Err(format!(
            "--summary {}: would overwrite {}, which the batch reads",
            display(summary),
            display(p)
        ));
    }
    for p in planned {
        let Planned::Run(j) = p else { continue };
        let o = resolved(&j.output);
        if o == s {
            return Err(format!(
                "{}: the result of {} would be overwritten by the summary; rename one",
                display(&j.output),
                display(&j.input)
            ));
        }
        if let Some(p) = read.get(&o) {
            return Err(format!(
                "{}: the result of {} would overwrite {}, which the batch reads",
                display(&j.output),
                display(&j.input),
                display(p)
            ));
        }
        make_dirs_inside(&args.out, &j.output)?;
    }
    Ok(())
}

pub fn run(args: &BatchArgs) -> ExitCode {
    let model = match args.model.load() {
        Ok(m) => args.run.model(m),
        Err(e) => return usage(e),
    };
    let base = match args.run.job_options(Format::Csv) {
        Ok(o) => o,
        Err(e) => return usage(e),
    };
    if args.threads == Some(0) {
        return usage("--threads: must be at least 1");
    }
    let planned = match plan(&args.inputs, &args.out, &base) {
        Ok(p) => p,
        Err(e) => return usage(e),
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return usage(format!("{}: cannot create: {e}", display(&args.out)));
    }
    let summary_path = args
        .summary
        .clone()
        .unwrap_or_else(|| args.out.join("summary.csv"));
    if let Err(e) = check_writes(args, &planned, &summary_path) {
        return usage(e);
    }
    let pool = match thread_pool(args.threads, planned.len()) {
        Ok(p) => p,
        Err(e) => return usage(format!("--threads: {e}")),
    };

    let stop = stop_on_ctrl_c();
    let log = Reporter::new(
        LogMode::of(args.run.quiet, args.run.json),
        planned.len(),
        true,
    );
    let total = planned.len();
    let done = AtomicUsize::new(0);
    let records: Vec<Record> = pool.install(|| {
        planned
            .par_iter()
            .with_max_len(1)
            .map(|p| {
                let rec = match p {
                    Planned::Fail(r) => r.clone(),
                    Planned::Run(job) => {
                        let run = || {
                            if stop.load(Ordering::SeqCst) {
                                Record::new(
                                    display(&job.input),
                                    display(&job.output),
                                    Status::NotRun,
                                    "interrupted before it started".into(),
                                )
                            } else {
                                run_job(&model, job).record
                            }
                        };
                        if args.resume {
                            resumed(&model, job, run)
                        } else {
                            run()
                        }
                    }
                };
                if rec.status != Status::NotRun {
                    let k = done.fetch_add(1, Ordering::SeqCst) + 1;
                    log.finished(&model, &rec, k, total);
                }
                rec
            })
            .collect()
    });

    finish(
        &model,
        &records,
        &summary_path,
        &log,
        stop.load(Ordering::SeqCst),
    )
}

/// A pool of the asked threads, capped: more threads than trajectories or cores would only
/// idle (and a million would not start).
fn thread_pool(asked: Option<usize>, jobs: usize) -> Result<rayon::ThreadPool, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = asked.unwrap_or(cores).min(cores).min(jobs).max(1);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())
}

/// A flag Ctrl-C raises: once, the batch finishes what is in flight and writes the summary;
/// twice, the process leaves at once.
fn stop_on_ctrl_c() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(EXIT_INTERRUPTED as i32);
            }
            eprintln!(
                "interrupted: finishing the trajectories in flight, then writing the summary \
                 (Ctrl-C again to quit now)"
            );
        });
    }
    stop
}

/// Writes the summary, reports the counts and picks the exit code.
fn finish(
    model: &Model,
    records: &[Record],
    summary_path: &std::path::Path,
    log: &Reporter,
    interrupted: bool,
) -> ExitCode {
    let is_json = summary_path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let text = if is_json {
        summary::to_json(model, records, interrupted)
    } else {
        summary::to_csv(model, records)
    };
    if let Some(dir) = summary_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        let _ = std::fs::create_dir_all(dir);
    }
    let summary_err = write_atomic(summary_path, &text).err();
    let count = |s: Status| records.iter().filter(|r| r.status == s).count();
    let (ok, failed, skipped_n, not_run) = (
        count(Status::Ok),
        count(Status::Error),
        count(Status::Skipped),
        count(Status::NotRun),
    );
    let mut msg = format!("{ok} ok, {failed} failed");
    if skipped_n > 0 {
        msg.push_str(&format!(", {skipped_n} skipped (--resume)"));
    }
    if not_run > 0 {
        msg.push_str(&format!(", {not_run} not run (interrupted)"));
    }
    msg.push_str(&format!("; summary: {}", display(summary_path)));
    if let Some(e) = &summary_err {
        log.note("error", e);
    }
    log.done(
        json!({"total": records.len(), "ok": ok, "failed": failed, "skipped": skipped_n,
               "not_run": not_run, "interrupted": interrupted,
               "summary": display(summary_path)}),
        &msg,
    );
    if interrupted {
        ExitCode::from(EXIT_INTERRUPTED)
    } else if failed > 0 || summary_err.is_some() {
        ExitCode::from(EXIT_FAILED)
    } else {
        ExitCode::SUCCESS
    }
}
