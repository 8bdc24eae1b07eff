//! `ankle model`: import-osim writes a model that validates; a broken .osim names its line.

use std::fs;
use std::path::Path;

use predicates::prelude::*;
use tempfile::TempDir;

use super::ankle;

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

/// The import's notes come one line per kind, with a count and an example, angles in degrees;
/// `--all-notes` lists each; a model without ligaments says so.
#[test]
fn import_osim_summarises_its_notes_and_says_it_has_no_ligaments() {
    let dir = TempDir::new().unwrap();
    let osim = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/sources/gait2392_thelen2003muscle.osim");
    let run = |extra: &[&str]| {
        let out = ankle()
            .args(["model", "import-osim"])
            .arg(&osim)
            .args(extra)
            .arg("-o")
            .arg(dir.path().join("g.json"))
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let short = run(&[]);
    let all = run(&["--all-notes"]);
    let count = |s: &str, p: &str| s.lines().filter(|l| l.trim_start().starts_with(p)).count();
    let every = count(&all, "note: ");
    assert!(every > 20, "gait2392 gives many notes: {all}");
    assert!(count(&short, "note") < 8, "one line per kind: {short}");
    assert!(short.contains("alike, e.g.") && short.contains(&format!("{every} notes in all")));
    // OpenSim's default maximum pennation angle, acos(0.1), in degrees first.
    assert!(
        short.contains("maximum_pennation_angle absent, OpenSim 4.6 default 84.26°"),
        "{short}"
    );
    assert!(
        short.contains("12 muscles, no ligaments (the .osim has none; --with-default-ligaments")
    );
    let with = run(&["--with-default-ligaments"]);
    assert!(
        with.contains("12 ligaments") && !with.contains("no ligaments"),
        "{with}"
    );
}
