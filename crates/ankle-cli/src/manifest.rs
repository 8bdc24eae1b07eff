//! What a batch runs: every `.csv`/`.mot`/`.sto` of a directory, or the entries of a
//! manifest (a text file with one path per line, or a CSV with an `input` column and
//! per-file options). Paths in a manifest are relative to the manifest's directory.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use ankle_core::integrate::Method;

use crate::args::{check_dt, check_tolerances};
use crate::io_csv::{check_unique, display, is_skippable, parse_num, split_line};
use crate::paths::{plain_relative, resolved};
use crate::run::{InitSpec, Job, JobOptions};
use crate::summary::{Record, Status};
use crate::trajectory::Mode;

/// A job to run, or one that failed before it could start (bad manifest entry).
#[derive(Debug, Clone)]
pub enum Planned {
    Run(Job),
    Fail(Record),
}

const INPUT_EXTS: [&str; 3] = ["csv", "mot", "sto"];

/// The columns a CSV manifest may have.
pub const MANIFEST_COLUMNS: [&str; 12] = [
    "input",
    "output",
    "mode",
    "method",
    "rtol",
    "atol",
    "max_steps",
    "dt",
    "qa0_deg",
    "qs0_deg",
    "equilibrium",
    "initial_state",
];

fn output_for(input: &Path, out: &Path, opts: &JobOptions) -> PathBuf {
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "trajectory".into());
    out.join(format!("{stem}.{}", opts.format.ext()))
}

/// Plan a batch; `Err` is a usage error (nothing can run).
pub fn plan(inputs: &Path, out: &Path, base: &JobOptions) -> Result<Vec<Planned>, String> {
    let src = display(inputs);
    let planned = if inputs.is_dir() {
        let same = std::fs::canonicalize(inputs).ok() == std::fs::canonicalize(out).ok();
        if same {
            return Err(format!(
                "{src}: the output directory must not be the input directory; give another \
                 --out, such as --out runs/batch"
            ));
        }
        let mut files: Vec<PathBuf> = std::fs::read_dir(inputs)
            .map_err(|e| format!("{src}: cannot list: {e}"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && has_input_ext(p) && !is_hidden(p))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(format!("{src}: no .csv, .mot or .sto files"));
        }
        files
            .into_iter()
            .map(|p| {
                Planned::Run(Job {
                    output: output_for(&p, out, base),
                    input: p,
                    opts: base.clone(),
                })
            })
            .collect()
    } else {
        let text = crate::read_input(inputs)?;
        let dir = inputs.parent().unwrap_or(Path::new("."));
        let is_csv = inputs
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        let v = if is_csv {
            csv_manifest(&text, &src, dir, out, base)?
        } else {
            list_manifest(&text, &src, dir, out, base)
        };
        if v.is_empty() {
            return Err(format!("{src}: the manifest lists no inputs"));
        }
        v
    };
    check_collisions(&planned)?;
    Ok(planned)
}

fn has_input_ext(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| INPUT_EXTS.contains(&e.to_ascii_lowercase().as_str()))
}

fn is_hidden(p: &Path) -> bool {
    p.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with('.'))
}

/// Two jobs whose outputs resolve to one file are a usage error (a hash map: linear time).
fn check_collisions(planned: &[Planned]) -> Result<(), String> {
    let mut seen: HashMap<PathBuf, &Job> = HashMap::new();
    for p in planned {
        let Planned::Run(a) = p else { continue };
        if let Some(b) = seen.insert(resolved(&a.output), a) {
            return Err(format!(
                "{} and {} would both write {}; rename one (or give `output` in a CSV manifest)",
                display(&b.input),
                display(&a.input),
                display(&a.output)
            ));
        }
    }
    Ok(())
}

fn resolve(dir: &Path, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}

fn missing(input: &Path, out: &Path, at: &str) -> Option<Planned> {
    (!input.is_file()).then(|| {
        Planned::Fail(Record::new(
            display(input),
            display(out),
            Status::Error,
            format!("{at}: {}: no such file", display(input)),
        ))
    })
}

pub(crate) fn list_manifest(
    text: &str,
    src: &str,
    dir: &Path,
    out: &Path,
    base: &JobOptions,
) -> Vec<Planned> {
    let mut v = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if is_skippable(l) {
            continue;
        }
        let input = resolve(dir, l.trim());
        let output = output_for(&input, out, base);
        let at = format!("{src}:{}", i + 1);
        v.push(missing(&input, &output, &at).unwrap_or(Planned::Run(Job {
            input,
            output,
            opts: base.clone(),
        })));
    }
    v
}

pub(crate) fn csv_manifest(
    text: &str,
    src: &str,
    dir: &Path,
    out: &Path,
    base: &JobOptions,
) -> Result<Vec<Planned>, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !is_skippable(l));
    let Some((hl, header)) = lines.next() else {
        return Ok(Vec::new());
    };
    let header = ankle_core::text::strip_bom(header);
    let cols = split_line(header).map_err(|e| format!("{src}:{hl}: {e}"))?;
    check_unique(&cols, src, hl)?;
    for (c, name) in cols.iter().enumerate() {
        if !MANIFEST_COLUMNS.contains(&name.as_str()) {
            return Err(format!(
                "{src}:{hl}:{}: unknown manifest column \"{name}\" (known: {}); to run one \
                 trajectory file use `ankle simulate`",
                c + 1,
                MANIFEST_COLUMNS.join(", ")
            ));
        }
    }
    let oc = cols.iter().position(|c| c == "output");
    let Some(ic) = cols.iter().position(|c| c == "input") else {
        return Err(format!(
            "{src}:{hl}: a CSV manifest needs an \"input\" column; to run one trajectory file \
             use `ankle simulate`"
        ));
    };
    let mut v = Vec::new();
    for (n, l) in lines {
        let fields = split_line(l).map_err(|e| format!("{src}:{n}: {e}"))?;
        if fields.len() != cols.len() {
            return Err(format!(
                "{src}:{n}: {} fields, the header has {} columns",
                fields.len(),
                cols.len()
            ));
        }
        // Where a result goes is checked before anything runs: a usage error, located.
        if let Some(f) = oc.map(|c| &fields[c]).filter(|f| !f.is_empty()) {
            plain_relative(f).map_err(|e| format!("{src}:{n}:{}: {e}", oc.unwrap_or(0) + 1))?;
        }
        let input = resolve(dir, &fields[ic]);
        let mut output = output_for(&input, out, base);
        let mut opts = base.clone();
        let res = apply_row(&cols, &fields, src, n, dir, out, &mut opts, &mut output);
        let at = format!("{src}:{n}");
        v.push(match res {
            Err(e) => Planned::Fail(Record::new(
                display(&input),
                display(&output),
                Status::Error,
                e,
            )),
            Ok(()) => missing(&input, &output, &at).unwrap_or(Planned::Run(Job {
                input,
                output,
                opts,
            })),
        });
    }
    Ok(v)
}

#[allow(clippy::too_many_arguments)]
fn apply_row(
    cols: &[String],
    fields: &[String],
    src: &str,
    n: usize,
    dir: &Path,
    out: &Path,
    opts: &mut JobOptions,
    output: &mut PathBuf,
) -> Result<(), String> {
    let mut q0 = [None, None];
    for (c, (name, f)) in cols.iter().zip(fields).enumerate() {
        if f.is_empty() {
            continue;
        }
        let at = |m: String| format!("{src}:{n}:{}: {m}", c + 1);
        let num = || parse_num(f).map_err(at);
        match name.as_str() {
            "output" => {
                *output = out.join(plain_relative(f).map_err(at)?);
                if output
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
                {
                    opts.format = crate::output::Format::Csv;
                } else if crate::trajectory::is_storage(output) {
                    opts.format = crate::output::Format::Sto;
                }
            }
            "mode" => {
                opts.mode = Some(Mode::parse(f).ok_or_else(|| {
                    at(format!("mode must be forward or prescribed, got \"{f}\""))
                })?)
            }
            "method" => opts.method = f.parse::<Method>().map_err(|e| at(e.to_string()))?,
            "rtol" => opts.rtol = num()?,
            "atol" => opts.atol = num()?,
            "max_steps" => {
                opts.max_steps = f
                    .parse::<usize>()
                    .map_err(|_| at(format!("max_steps must be a whole number, got \"{f}\"")))?
            }
            "dt" if f.eq_ignore_ascii_case("input") => opts.times = crate::run::TimeSpec::Input,
            "dt" => {
                let dt = parse_num(f).map_err(|e| at(format!("{e} (dt: a step in s, or `input`)")));
                opts.times = crate::run::TimeSpec::Dt(check_dt(dt?).map_err(at)?)
            }
            "qa0_deg" => q0[0] = Some(num()?),
            "qs0_deg" => q0[1] = Some(num()?),
            "equilibrium" => match f.to_ascii_lowercase().as_str() {
                "yes" | "true" | "1" => opts.initial = InitSpec::Equilibrium,
                "no" | "false" | "0" => {}
                _ => return Err(at(format!("equilibrium must be yes or no, got \"{f}\""))),
            },
            "initial_state" => opts.initial = InitSpec::File(resolve(dir, f)),
            _ => {}
        }
    }
    if q0.iter().any(Option::is_some) {
        opts.initial = InitSpec::Q0Deg([q0[0].unwrap_or(0.0), q0[1].unwrap_or(0.0)]);
    }
    check_tolerances(opts.rtol, opts.atol, opts.max_steps).map_err(|e| format!("{src}:{n}: {e}"))
}
