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
