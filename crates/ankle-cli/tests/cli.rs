//! The `ankle` binary on good and bad inputs: simulate (forward, excitation, prescribed Euler,
//! .mot), batch (bad file, resume, thread-count invariance, atomic output, manifests, Ctrl-C),
//! error locations and --json lines.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;
use tempfile::TempDir;

fn ankle() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ankle"))
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/examples/cli")
}

fn example(name: &str) -> PathBuf {
    examples().join(name)
}

/// A result CSV as (header, rows).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

fn col(t: &(Vec<String>, Vec<Vec<f64>>), name: &str) -> Vec<f64> {
    let c =
        t.0.iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"));
    t.1.iter().map(|r| r[c]).collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

fn no_tmp_left(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.ends_with(".tmp"), "temporary file left: {n}");
    }
}

/// A batch directory: the shipped examples plus one file with a bad number on line 3.
fn batch_dir(tmp: &Path) -> PathBuf {
    let d = tmp.join("in");
    fs::create_dir(&d).unwrap();
    for f in [
        "moment_step.csv",
        "excitation.csv",
        "euler_motion.csv",
        "ankle_motion.mot",
    ] {
        fs::copy(example(f), d.join(f)).unwrap();
    }
    write(&d, "bad.csv", "time,tib_ant\n0,0\n0.1,abc\n");
    d
}

#[test]
fn help_shows_examples() {
    ankle()
        .arg("--help")
        .assert()
        .success()
        .stdout(predicate::str::contains("Examples:").and(predicate::str::contains("ankle batch")));
    for sub in ["simulate", "batch", "kinematics", "reproduce"] {
        ankle()
            .args([sub, "--help"])
            .assert()
            .success()
            .stdout(predicate::str::contains("Example"));
    }
}

#[test]
fn forward_moment_step_dorsiflexes() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("step.csv");
    ankle()
        .arg("simulate")
        .arg(example("moment_step.csv"))
        .args(["--dt", "0.05", "-q", "-o"])
        .arg(&out)
        .assert()
        .success();
    let t = read_csv(&out);
    let time = col(&t, "time");
    assert_eq!(time.len(), 11);
    assert_eq!(time[3], 0.15);
    let qa = col(&t, "qa");
    let qa_deg = col(&t, "qa_deg");
    // +5 N·m dorsiflexing from 0.1 s: the ankle moves towards dorsiflexion.
    assert!(qa[10] > qa[2] + 0.02, "qa {qa:?}");
    for (r, d) in qa.iter().zip(&qa_deg) {
        assert!((r.to_degrees() - d).abs() < 1e-9);
    }
    assert!(t.0.iter().any(|c| c == "ATaFL.force"));
    no_tmp_left(tmp.path());
}

#[test]
fn excitation_activates_the_muscle() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("exc.sto");
    ankle()
        .arg("simulate")
        .arg(example("excitation.csv"))
        .args(["--method", "rk45", "--t-out", "0,0.2,0.4", "-q", "-o"])
        .arg(&out)
        .assert()
        .success();
    let text = fs::read_to_string(&out).unwrap();
    assert!(text.contains("inDegrees=no\n") && text.contains("endheader\n"));
    let body: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != "endheader")
        .skip(1)
        .collect();
    let head: Vec<&str> = body[0].split('\t').collect();
    let a = head
        .iter()
        .position(|h| *h == "tib_ant.activation")
        .unwrap();
    let f = head
        .iter()
        .position(|h| *h == "tib_ant.tendon_force")
        .unwrap();
    let last: Vec<f64> = body[3].split('\t').map(|v| v.parse().unwrap()).collect();
    assert!(last[a] > 0.55, "activation {}", last[a]);
    assert!(last[f] > 50.0, "tendon force {}", last[f]);
}

/// `ANKLE_SIMD` picks the vector build, which changes no output byte; a value naming no build
/// warns (naming the variable) and runs the default one.
#[test]
fn simd_build_changes_no_result_and_a_bad_value_warns() {
    let tmp = TempDir::new().unwrap();
    let run = |simd: Option<&str>, name: &str| {
        let out = tmp.path().join(name);
        let mut cmd = ankle();
        cmd.env_remove("ANKLE_SIMD");
        if let Some(v) = simd {
            cmd.env("ANKLE_SIMD", v);
        }
        let a = cmd
            .arg("simulate")
            .arg(example("excitation.csv"))
            .args(["--t-out", "0,0.1,0.2,0.4", "-q", "-o"])
            .arg(&out)
            .assert()
            .success();
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        (fs::read(&out).unwrap(), stderr)
    };
    let (default, quiet) = run(None, "default.csv");
    assert!(quiet.is_empty(), "{quiet}");
    for v in ["portable", "AVX2", "avx512"] {
        let (out, stderr) = run(Some(v), &format!("{v}.csv"));
        assert!(stderr.is_empty(), "{v}: {stderr}");
        assert!(out == default, "ANKLE_SIMD={v} changed the output");
    }
    let (out, stderr) = run(Some("sse9"), "bad.csv");
    assert!(out == default);
    assert!(
        stderr.contains("warning: ANKLE_SIMD=\"sse9\"") && stderr.contains("avx2"),
        "{stderr}"
    );
}

#[test]
fn prescribed_euler_reports_required_moments() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("euler.csv");
    let sum = tmp.path().join("s.json");
    ankle()
        .arg("simulate")
        .arg(example("euler_motion.csv"))
        .args(["-q", "-o"])
        .arg(&out)
        .arg("--summary")
        .arg(&sum)
        .assert()
        .success();
    let t = read_csv(&out);
    let m = col(&t, "required_moment_x");
    assert!(m.iter().any(|v| v.abs() > 1.0));
    // The Euler angles come back (the motion is reachable).
    let ex = col(&t, "euler_x_deg");
    let input = fs::read_to_string(example("euler_motion.csv")).unwrap();
    let row5: Vec<f64> = input
        .lines()
        .filter(|l| !l.starts_with('#'))
        .nth(6)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((ex[5] - row5[1]).abs() < 1e-3, "{} vs {}", ex[5], row5[1]);
    let s: serde_json::Value = serde_json::from_str(&fs::read_to_string(&sum).unwrap()).unwrap();
    let tr = &s["trajectories"][0];
    assert_eq!(tr["status"], "ok");
    assert_eq!(tr["mode"], "prescribed");
    assert!(tr["ik_residual_deg"].as_f64().unwrap() < 0.01);
    assert!(tr["peak_ligament_force_n"]["CFL"].as_f64().unwrap() > 0.0);
    assert!(tr["stats"]["steps"].as_u64().unwrap() > 0);
}

#[test]
fn opensim_mot_in_degrees() {
    let tmp = TempDir::new().unwrap();
    let out = tmp.path().join("mot.csv");
    ankle()
        .arg("simulate")
        .arg(example("ankle_motion.mot"))
        .args(["-q", "-o"])
        .arg(&out)
        .assert()
        .success();
    let t = read_csv(&out);
    let qa = col(&t, "qa_deg");
    // Row 13 (t = 0.24 s) of the file: ankle_angle_r = 15 sin(pi 0.24 / 0.5) degrees.
    let want = 15.0 * (std::f64::consts::PI * 0.24 / 0.5).sin();
    assert!((qa[12] - want).abs() < 1e-5, "{} vs {want}", qa[12]);
    assert!(t.0.iter().any(|c| c == "required_moment_z"));
}

#[test]
fn csv_errors_name_file_line_and_column() {
    let tmp = TempDir::new().unwrap();
    let d = tmp.path();
    let cases = [
        (
            "num.csv",
            "time,tib_ant\n0,0\n0.1,abc\n",
            "num.csv:3:2: not a number \"abc\"",
        ),
        (
            "unk.csv",
            "time,tib_ant,bogus\n0,0,0\n1,0,0\n",
            "unk.csv:1:3: unknown column \"bogus\"",
        ),
        (
            "dup.csv",
            "time,soleus,soleus.excitation\n0,0,0\n1,0,0\n",
            "dup.csv:1:3:",
        ),
        (
            "range.csv",
            "time,soleus\n0,0\n1,1.5\n",
            "range.csv:3:2: excitation must be in [0, 1]",
        ),
        (
            "time.csv",
            "time,moment_x\n0,0\n0,1\n",
            "time.csv:3:1: time 0 does not increase",
        ),
        (
            "short.csv",
            "time,moment_x\n0,0\n1\n",
            "short.csv:3: 1 fields",
        ),
        (
            "notime.csv",
            "t,moment_x\n0,0\n1,0\n",
            "notime.csv:1:1: unknown column \"t\"",
        ),
        (
            "both.csv",
            "time,moment_x,qa,qs\n0,0,0,0\n1,0,0,0\n",
            "--mode forward|prescribed",
        ),
        (
            "left.csv",
            "time,tib_ant_l\n0,0\n1,0\n",
            "left.csv:1:2: column \"tib_ant_l\" is a left-side",
        ),
    ];
    for (name, text, want) in cases {
        let p = write(d, name, text);
        ankle()
            .arg("simulate")
            .arg(&p)
            .arg("-o")
            .arg(d.join("o.csv"))
            .assert()
            .code(1)
            .stderr(predicate::str::contains(want));
    }
    // --ignore-unknown turns the unknown column into a warning.
    ankle()
        .arg("simulate")
        .arg(d.join("unk.csv"))
        .arg("--ignore-unknown")
        .arg("-o")
        .arg(d.join("o.csv"))
        .assert()
        .success()
        .stderr(predicate::str::contains("warning: ").and(predicate::str::contains("ignored")));
    // A .sto header error names the line too.
    let p = write(
        d,
        "bad.sto",
        "x\nendheader\ntime\tqa\tqs\n0\t0\t0\n0.1\tq\t0\n",
    );
    ankle()
        .arg("simulate")
        .arg(&p)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("bad.sto:5:2: not a number \"q\""));
    no_tmp_left(d);
}

#[test]
fn integration_failure_names_line_and_time() {
    let tmp = TempDir::new().unwrap();
    let p = write(
        tmp.path(),
        "huge.csv",
        "time,moment_x\n0,0\n0.01,1e7\n0.5,1e7\n",
    );
    ankle()
        .arg("simulate")
        .arg(&p)
        .args(["--max-steps", "300", "-o"])
        .arg(tmp.path().join("o.csv"))
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "huge.csv:2: integration failed at t = ",
        ));
    assert!(!tmp.path().join("o.csv").exists());
}

#[test]
fn usage_errors_exit_2() {
    let ex = example("moment_step.csv");
    for args in [
        vec!["--q0-deg", "1,2,3"],
        vec!["--method", "euler"],
        vec!["--rtol", "-1"],
        vec!["--dt", "0"],
        vec!["--t-out", "0.2,0.1"],
    ] {
        ankle()
            .arg("simulate")
            .arg(&ex)
            .args(&args)
            .assert()
            .code(2);
    }
    ankle().args(["batch", "/nonexistent/dir"]).assert().code(2);
}

#[test]
fn json_lines_parse() {
    let tmp = TempDir::new().unwrap();
    let d = batch_dir(tmp.path());
    let out = tmp.path().join("out");
    let a = ankle()
        .arg("batch")
        .arg(&d)
        .arg("--out")
        .arg(&out)
        .arg("--json")
        .assert()
        .code(1);
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(lines.len(), 6);
    let traj: Vec<_> = lines
        .iter()
        .filter(|v| v["event"] == "trajectory")
        .collect();
    assert_eq!(traj.len(), 5);
    assert_eq!(traj.iter().filter(|v| v["status"] == "error").count(), 1);
    let last = lines.last().unwrap();
    assert_eq!(last["event"], "summary");
    assert_eq!(last["ok"], 4);
    assert_eq!(last["failed"], 1);
}

#[test]
fn batch_with_a_bad_file_completes_the_others() {
    let tmp = TempDir::new().unwrap();
    let d = batch_dir(tmp.path());
    let out = tmp.path().join("out");
    ankle()
        .arg("batch")
        .arg(&d)
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "bad.csv:3:2: not a number \"abc\"",
        ));
    for f in ["moment_step", "excitation", "euler_motion", "ankle_motion"] {
        assert!(out.join(format!("{f}.csv")).is_file(), "{f}");
    }
    assert!(!out.join("bad.csv").exists());
    let summary = fs::read_to_string(out.join("summary.csv")).unwrap();
    let bad = summary.lines().find(|l| l.contains("bad.csv")).unwrap();
    assert!(
        bad.contains(",error,") && bad.contains("bad.csv:3:2: not a number"),
        "{bad}"
    );
    assert_eq!(summary.matches(",ok,").count(), 4);
    assert!(summary.lines().next().unwrap().contains("peak_CFL.force"));
    no_tmp_left(&out);
}

#[test]
fn resume_skips_existing_results() {
    let tmp = TempDir::new().unwrap();
    let d = batch_dir(tmp.path());
    fs::remove_file(d.join("bad.csv")).unwrap();
    let out = tmp.path().join("out");
    let run = |extra: &[&str]| {
        ankle()
            .arg("batch")
            .arg(&d)
            .arg("--out")
            .arg(&out)
            .args(["-q", "--summary"])
            .arg(out.join("summary.json"))
            .args(extra)
            .assert()
            .success();
        serde_json::from_str::<serde_json::Value>(
            &fs::read_to_string(out.join("summary.json")).unwrap(),
        )
        .unwrap()
    };
    run(&[]);
    let before = fs::read(out.join("excitation.csv")).unwrap();
    fs::remove_file(out.join("moment_step.csv")).unwrap();
    let s = run(&["--resume"]);
    assert_eq!(s["skipped"], 3);
    assert_eq!(s["ok"], 1);
    assert!(out.join("moment_step.csv").is_file());
    assert_eq!(fs::read(out.join("excitation.csv")).unwrap(), before);
    // Skipped runs still report their peaks, read back from the result file.
    let ex = s["trajectories"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["input"].as_str().unwrap().ends_with("excitation.csv"))
        .unwrap();
    assert_eq!(ex["status"], "skipped");
    assert!(ex["peak_tendon_force_n"]["tib_ant"].as_f64().unwrap() > 0.0);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let tmp = TempDir::new().unwrap();
    let d = batch_dir(tmp.path());
    let outs: Vec<PathBuf> = ["1", "2"]
        .iter()
        .map(|n| {
            let out = tmp.path().join(format!("out{n}"));
            ankle()
                .arg("batch")
                .arg(&d)
                .arg("--out")
                .arg(&out)
                .args(["-q", "--format", "sto", "--threads", n])
                .assert()
                .code(1);
            out
        })
        .collect();
    for f in ["moment_step", "excitation", "euler_motion", "ankle_motion"] {
        let name = format!("{f}.sto");
        let a = fs::read(outs[0].join(&name)).unwrap();
        let b = fs::read(outs[1].join(&name)).unwrap();
        assert!(a == b, "{name} differs between 1 and 2 threads");
    }
}

#[test]
fn manifests_list_inputs_and_options() {
    let tmp = TempDir::new().unwrap();
    let d = tmp.path();
    fs::copy(example("moment_step.csv"), d.join("step.csv")).unwrap();
    fs::copy(example("excitation.csv"), d.join("exc.csv")).unwrap();
    // Text manifest: one path per line, relative to the manifest; a missing file fails alone.
    write(
        d,
        "list.txt",
        "# trials\nstep.csv\n\nmissing.csv\nexc.csv\n",
    );
    ankle()
        .arg("batch")
        .arg(d.join("list.txt"))
        .arg("--out")
        .arg(d.join("o1"))
        .arg("-q")
        .assert()
        .code(1)
        .stderr(
            predicate::str::contains("list.txt:4: ").and(predicate::str::contains("missing.csv")),
        );
    assert!(d.join("o1/step.csv").is_file() && d.join("o1/exc.csv").is_file());
    // CSV manifest with per-file options; a bad option fails that row only, located.
    write(
        d,
        "runs.csv",
        "input,output,method,dt,qa0_deg\nstep.csv,step_rk.sto,rk45,0.1,5\nexc.csv,,implicit,zz,\n",
    );
    ankle()
        .arg("batch")
        .arg(d.join("runs.csv"))
        .arg("--out")
        .arg(d.join("o2"))
        .arg("-q")
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "runs.csv:3:4: not a number \"zz\"",
        ));
    let sto = fs::read_to_string(d.join("o2/step_rk.sto")).unwrap();
    assert!(sto.contains("nRows=6\n"), "{}", &sto[..200]);
    // The first row starts at rest at qa = 5°.
    let first = sto
        .lines()
        .skip_while(|l| *l != "endheader")
        .nth(2)
        .unwrap();
    let qa: f64 = first.split('\t').nth(1).unwrap().parse().unwrap();
    assert!((qa - 5f64.to_radians()).abs() < 1e-12);
    // An unknown manifest column is a usage error.
    write(d, "badcols.csv", "input,speed\nstep.csv,3\n");
    ankle()
        .arg("batch")
        .arg(d.join("badcols.csv"))
        .arg("--out")
        .arg(d.join("o3"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "badcols.csv:1:2: unknown manifest column \"speed\"",
        ));
}

#[test]
fn final_state_feeds_initial_state() {
    let tmp = TempDir::new().unwrap();
    let d = tmp.path();
    let state = d.join("state.csv");
    ankle()
        .arg("simulate")
        .arg(example("moment_step.csv"))
        .arg("-o")
        .arg(d.join("a.csv"))
        .arg("--final-state")
        .arg(&state)
        .arg("-q")
        .assert()
        .success();
    let text = fs::read_to_string(&state).unwrap();
    assert!(text.starts_with("state,value\nqa,"));
    ankle()
        .arg("simulate")
        .arg(example("moment_step.csv"))
        .arg("-o")
        .arg(d.join("b.csv"))
        .arg("--initial-state")
        .arg(&state)
        .arg("-q")
        .assert()
        .success();
    let a = read_csv(&d.join("a.csv"));
    let b = read_csv(&d.join("b.csv"));
    assert_eq!(col(&b, "qa")[0], *col(&a, "qa").last().unwrap());
    // A malformed state file names its line.
    let bad = write(d, "bad_state.txt", "0 0 0 0\n1 x\n");
    ankle()
        .arg("simulate")
        .arg(example("moment_step.csv"))
        .arg("--initial-state")
        .arg(&bad)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "bad_state.txt:2:2: not a number \"x\"",
        ));
}

#[cfg(unix)]
#[test]
fn ctrl_c_finishes_in_flight_and_writes_the_summary() {
    let tmp = TempDir::new().unwrap();
    let d = tmp.path().join("in");
    fs::create_dir(&d).unwrap();
    // Many slow-ish trajectories, one thread: the interrupt comes long before the end.
    let mut text = String::from("time,tib_ant,moment_y\n");
    for k in 0..=40 {
        let t = k as f64 * 0.05;
        text.push_str(&format!(
            "{t},{},{}\n",
            0.3 + 0.3 * (k % 2) as f64,
            (k % 3) as f64
        ));
    }
    for i in 0..40 {
        fs::write(d.join(format!("t{i:02}.csv")), &text).unwrap();
    }
    let out = tmp.path().join("out");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ankle"))
        .arg("batch")
        .arg(&d)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1", "--method", "rk45", "--rtol", "1e-9", "-q"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !out.join("t00.csv").exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let pid = child.id().to_string();
    std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let summary = fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 41);
    assert!(summary.contains(",not_run,"), "nothing was left out");
    let ok = summary.matches(",ok,").count();
    let written = fs::read_dir(&out).unwrap().count() - 1;
    assert_eq!(ok, written, "every finished trajectory has its file");
    no_tmp_left(&out);
}

#[test]
fn import_osim_writes_a_valid_model_and_reports_what_it_skipped() {
    let dir = TempDir::new().unwrap();
    let osim = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/sources/gait2392_thelen2003muscle.osim");
    let out = dir.path().join("g.json");
    ankle()
        .args(["model", "import-osim"])
        .arg(&osim)
        .args(["--knee-deg", "0", "-o"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("12 muscles"));
    ankle()
        .args(["model", "validate"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("12 muscles"));
    // A broken file names its line.
    let bad = dir.path().join("bad.osim");
    fs::write(&bad, "<OpenSimDocument>\n<Model>\n</OpenSim>").unwrap();
    ankle()
        .args(["model", "import-osim"])
        .arg(&bad)
        .args(["-o"])
        .arg(dir.path().join("x.json"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("bad.osim").and(predicate::str::contains("line 3")));
}

/// With a terminal on stderr (a pseudo-terminal from util-linux's `script`), a single
/// `ankle simulate` that takes a while draws a bar of the output times written, clears it,
/// and writes the same result file as without a terminal.
#[test]
fn simulate_on_a_terminal_draws_a_progress_bar_and_writes_the_same_result() {
    let tmp = TempDir::new().unwrap();
    // 20 s of a sine moment, 2001 output times, rk45 at a tight tolerance: well over the
    // bar's 0.1 s delay.
    let mut text = String::from("time,moment_x\n");
    for k in 0..=2000 {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t},{}\n",
            5.0 * (2.0 * std::f64::consts::PI * t).sin()
        ));
    }
    let input = write(tmp.path(), "long.csv", &text);
    let (on_tty, plain) = (tmp.path().join("tty.csv"), tmp.path().join("plain.csv"));
    let args = |out: &Path| {
        format!(
            "'{}' simulate '{}' -o '{}' --method rk45 --rtol 1e-9 --atol 1e-11",
            env!("CARGO_BIN_EXE_ankle"),
            input.display(),
            out.display()
        )
    };
    let shown = std::process::Command::new("script")
        .args(["-qec", &args(&on_tty), "/dev/null"])
        .output()
        .expect("util-linux `script` runs (Debian's bsdutils)");
    assert!(shown.status.success(), "{shown:?}");
    let screen = String::from_utf8_lossy(&shown.stdout);
    assert!(
        screen.contains("/2001 output times"),
        "no bar drawn: {screen}"
    );
    assert!(screen.contains("[1/1] ok"), "{screen}");
    ankle()
        .args([
            "simulate",
            input.to_str().unwrap(),
            "-o",
            plain.to_str().unwrap(),
        ])
        .args(["--method", "rk45", "--rtol", "1e-9", "--atol", "1e-11"])
        .assert()
        .success()
        .stderr(predicate::str::contains("output times").not());
    assert_eq!(fs::read(&on_tty).unwrap(), fs::read(&plain).unwrap());
}
