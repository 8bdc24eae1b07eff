//! Located CSV errors, integration failure, usage errors (exit 2), --json lines.

use predicates::prelude::*;
use tempfile::TempDir;

use super::{ankle, batch_dir, example, no_tmp_left, write};

// Long: a table of malformed CSV inputs, each with the location its error must name.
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

/// A million columns are checked for duplicates in linear time (a quadratic check took 19 s
/// for 10⁵): the duplicate at the end is found, in a CSV and in a Storage file.
#[test]
fn a_million_columns_are_read_in_linear_time() {
    let tmp = TempDir::new().unwrap();
    let names: Vec<String> = (0..1_000_000).map(|i| format!("c{i}")).collect();
    let files = [
        ("wide.csv", format!("time,{},c7\n", names.join(",")), 1),
        (
            "wide.sto",
            format!("x\nendheader\ntime\t{}\tc7\n", names.join("\t")),
            3,
        ),
    ];
    for (name, text, line) in files {
        let p = write(tmp.path(), name, &text);
        ankle()
            .arg("simulate")
            .arg(&p)
            .arg("-o")
            .arg(tmp.path().join("r.csv"))
            .assert()
            .code(1)
            .stderr(predicate::str::contains(format!(
                "{name}:{line}:1000002: duplicate column \"c7\" (also column 9)"
            )));
    }
}
