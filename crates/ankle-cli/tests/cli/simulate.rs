//! `ankle simulate`: help, each input format and mode, SIMD builds, states, the progress bar.

use std::fs;
use std::path::Path;

use predicates::prelude::*;
use tempfile::TempDir;

use super::{ankle, col, example, no_tmp_left, read_csv, write};

#[test]
fn help_shows_examples() {
    ankle()
        .arg("--help")
        .assert()
        .success()
        .stdout(predicate::str::contains("Examples:").and(predicate::str::contains("ankle batch")));
    for sub in [
        &["simulate"][..],
        &["batch"],
        &["kinematics"],
        &["reproduce"],
        &["model"],
        &["model", "show"],
        &["model", "validate"],
        &["model", "export"],
        &["model", "import-osim"],
        &["assess"],
        &["plan"],
        &["fit"],
        &["fit", "kinematics"],
    ] {
        ankle()
            .args(sub)
            .arg("--help")
            .assert()
            .success()
            // An example of this very command (not of a neighbour's attributes).
            .stdout(
                predicate::str::contains("Example").and(predicate::str::contains(format!(
                    "  ankle {}",
                    sub.join(" ")
                ))),
            );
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
            "'{}' simulate '{}' -o '{}' --input-times --method rk45 --rtol 1e-9 --atol 1e-11",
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
            "--input-times",
        ])
        .args(["--method", "rk45", "--rtol", "1e-9", "--atol", "1e-11"])
        .assert()
        .success()
        .stderr(predicate::str::contains("output times").not());
    assert_eq!(fs::read(&on_tty).unwrap(), fs::read(&plain).unwrap());
}

/// A forward run of a four-row file reports every 1 ms by default; `--input-times` gives the
/// file's rows, `--dt` its own step; a prescribed run defaults to the motion's times.
#[test]
fn forward_runs_report_every_millisecond_by_default() {
    let tmp = TempDir::new().unwrap();
    let run = |input: &str, extra: &[&str], name: &str| {
        let out = tmp.path().join(name);
        ankle()
            .arg("simulate")
            .arg(example(input))
            .args(extra)
            .args(["-q", "-o"])
            .arg(&out)
            .assert()
            .success();
        col(&read_csv(&out), "time")
    };
    let t = run("moment_step.csv", &[], "default.csv");
    assert_eq!(t.len(), 501);
    assert_eq!((t[0], t[100], t[101], t[500]), (0.0, 0.1, 0.101, 0.5));
    assert_eq!(
        run("moment_step.csv", &["--input-times"], "rows.csv"),
        [0.0, 0.1, 0.101, 0.5]
    );
    assert_eq!(run("moment_step.csv", &["--dt", "0.1"], "dt.csv").len(), 6);
    let motion = run("euler_motion.csv", &[], "motion.csv");
    assert_eq!(motion.len(), 26, "the motion's own rows");
    assert!(motion.windows(2).all(|w| w[1] > w[0]));
    ankle()
        .arg("simulate")
        .arg(example("moment_step.csv"))
        .args(["--dt", "0.1", "--input-times"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--input-times"));
}

/// `--no-gravity`: the foot's weight no longer plantarflexes it, so under the same dorsiflexing
/// moment it ends further dorsiflexed; both runs start from the same rest state.
#[test]
fn no_gravity_removes_the_foot_weight() {
    let tmp = TempDir::new().unwrap();
    let end = |extra: &[&str], name: &str| {
        let out = tmp.path().join(name);
        ankle()
            .arg("simulate")
            .arg(example("moment_step.csv"))
            .args(extra)
            .args(["--dt", "0.05", "-q", "-o"])
            .arg(&out)
            .assert()
            .success();
        let t = read_csv(&out);
        col(&t, "euler_x_deg")
    };
    let with = end(&[], "g.csv");
    let without = end(&["--no-gravity"], "n.csv");
    assert_eq!(with[0], without[0]);
    assert!(without[10] > with[10] + 0.1, "{with:?} vs {without:?}");
}
