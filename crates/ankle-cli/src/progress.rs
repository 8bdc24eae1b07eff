//! What a run tells the user while it goes: a progress bar with rate and ETA (stderr is a
//! terminal), plain lines (stderr is not a terminal), nothing but errors (`--quiet`), or one
//! JSON object per finished trajectory on stdout (`--json`).

use std::io::{IsTerminal, Write};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use ankle_core::Model;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use crate::run::{run_job, run_job_watched, Job, JobWatch, Outcome};
use crate::summary::{record_json, Record, Status};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogMode {
    Human,
    Quiet,
    Json,
}

impl LogMode {
    pub fn of(quiet: bool, json: bool) -> LogMode {
        if json {
            LogMode::Json
        } else if quiet {
            LogMode::Quiet
        } else {
            LogMode::Human
        }
    }
}

pub struct Reporter {
    mode: LogMode,
    bar: Option<ProgressBar>,
}

impl Reporter {
    /// `total` trajectories; a bar only in human mode, with a terminal on stderr, for a batch.
    pub fn new(mode: LogMode, total: usize, want_bar: bool) -> Reporter {
        let bar =
            (mode == LogMode::Human && want_bar && std::io::stderr().is_terminal()).then(|| {
                let b =
                    ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
                b.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} trajectories  {per_sec}  elapsed {elapsed}  ETA {eta}",
                )
                .expect("valid template"),
            );
                b
            });
        Reporter { mode, bar }
    }

    pub fn mode(&self) -> LogMode {
        self.mode
    }

    /// A line for a person on stderr (above the bar if there is one).
    pub fn say(&self, line: &str) {
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    fn json_line(&self, v: serde_json::Value) {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{v}");
        let _ = out.flush();
    }

    /// A trajectory finished (or was skipped).
    pub fn finished(&self, model: &Model, r: &Record, done: usize, total: usize) {
        match self.mode {
            LogMode::Json => {
                let mut v = record_json(model, r, false);
                v["event"] = json!("trajectory");
                v["done"] = json!(done);
                v["total"] = json!(total);
                self.json_line(v);
            }
            LogMode::Quiet => {
                if r.status == Status::Error {
                    eprintln!("error: {}", r.message);
                }
            }
            LogMode::Human => {
                for w in &r.warnings {
                    self.say(&format!("warning: {w}"));
                }
                match r.status {
                    Status::Error => self.say(&format!("error: {}", r.message)),
                    _ if self.bar.is_none() => {
                        let t = r
                            .wall_time_s
                            .map(|t| format!(" ({t:.2} s)"))
                            .unwrap_or_default();
                        self.say(&format!(
                            "[{done}/{total}] {} {} -> {}{t}",
                            r.status.name(),
                            r.input,
                            r.output
                        ));
                    }
                    _ => {}
                }
                if let Some(b) = &self.bar {
                    b.inc(1);
                }
            }
        }
    }

    /// A message outside any trajectory (warnings, the final tally).
    pub fn note(&self, kind: &str, message: &str) {
        match self.mode {
            LogMode::Json => self.json_line(json!({ "event": kind, "message": message })),
            LogMode::Quiet if kind == "error" => eprintln!("error: {message}"),
            LogMode::Quiet => {}
            LogMode::Human => self.say(&format!("{kind}: {message}")),
        }
    }

    /// The run's last word: counts, summary path.
    pub fn done(&self, counts: serde_json::Value, message: &str) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        match self.mode {
            LogMode::Json => {
                let mut v = counts;
                v["event"] = json!("summary");
                v["message"] = json!(message);
                self.json_line(v);
            }
            LogMode::Quiet => {}
            LogMode::Human => eprintln!("{message}"),
        }
    }
}

/// Run one job; with a terminal on stderr and `mode` human, a bar of the output times written
/// appears once the run has taken 0.1 s (a short run draws nothing) and is cleared at the end.
pub fn run_one(model: &Model, job: &Job, mode: LogMode) -> Outcome {
    if mode != LogMode::Human || !std::io::stderr().is_terminal() {
        return run_job(model, job);
    }
    let watch = JobWatch::new();
    let (done_tx, done_rx) = mpsc::channel();
    std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let outcome = run_job_watched(model, job, &watch);
            let _ = done_tx.send(());
            outcome
        });
        let mut bar: Option<ProgressBar> = None;
        while let Err(RecvTimeoutError::Timeout) = done_rx.recv_timeout(Duration::from_millis(100))
        {
            let (rows, total) = watch.progress();
            let b = bar.get_or_insert_with(|| {
                let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
                b.set_style(
                    ProgressStyle::with_template(
                        "{bar:30} {pos}/{len} output times  elapsed {elapsed}  ETA {eta}",
                    )
                    .expect("valid template"),
                );
                b
            });
            if total > 0 {
                b.set_length(total as u64);
            }
            b.set_position(rows as u64);
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        worker.join().expect("the run catches its own failures")
    })
}
