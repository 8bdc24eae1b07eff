//! Result files: the core's columns (SI, and the angles again in degrees), as CSV or Storage, written
//! atomically (a temporary file in the same directory, then a rename).

use std::io::Write;
use std::path::Path;

use crate::io_csv::{display, to_csv};
use crate::io_sto::to_sto;

/// Result file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Csv,
    Sto,
}

impl Format {
    pub fn ext(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Sto => "sto",
        }
    }
    /// From a file name: `.sto`/`.mot` → Storage, anything else CSV.
    pub fn of_path(p: &Path) -> Format {
        if crate::tables::is_storage(p) {
            Format::Sto
        } else {
            Format::Csv
        }
    }
}

/// Write a run's table (`columns` over row-major `data`, the core's columns with their degree
/// columns) to `path` as every result file is written: in `format` (Storage named by the file
/// stem), atomically.
pub fn save_result(
    path: &Path,
    format: Format,
    columns: &[String],
    data: &[f64],
) -> Result<(), String> {
    if columns.is_empty() || data.len() % columns.len() != 0 {
        return Err(format!(
            "{}: {} values do not fill rows of {} columns",
            display(path),
            data.len(),
            columns.len()
        ));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    write_atomic(path, &render(format, &name, columns, data))
}

/// The text of a result file.
pub fn render(format: Format, name: &str, columns: &[String], data: &[f64]) -> String {
    match format {
        Format::Csv => to_csv(columns, data),
        Format::Sto => to_sto(name, columns, data),
    }
}

/// Write `text` to `path` atomically: readers see the old file or the whole new one. The
/// temporary file is created next to it (same directory, so the rename is atomic) with an
/// unpredictable name and `O_EXCL`, so nothing planted in advance (a symlink) is followed;
/// the rename replaces a symlink at `path` itself, never its target.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("{}: cannot write: {e}", display(path));
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(fail)?;
    tmp.write_all(text.as_bytes()).map_err(fail)?;
    tmp.as_file().sync_all().map_err(fail)?;
    // On failure the temporary file is removed when the error drops it.
    tmp.persist(path).map_err(|e| fail(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn save_result_refuses_ragged_data_and_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        let e =
            save_result(&p, Format::Csv, &names(&["time", "qa"]), &[0.0, 1.0, 2.0]).unwrap_err();
        assert!(e.contains("r.csv") && e.contains("3 values"), "{e}");
        assert!(!p.exists());
        save_result(&p, Format::Csv, &names(&["time", "qa"]), &[0.0, 1.0]).unwrap();
        assert!(std::fs::read_to_string(&p)
            .unwrap()
            .starts_with("time,qa\n0,1\n"));
    }
}

#[cfg(all(test, unix))]
mod symlink_tests {
    use super::*;

    /// A symlink at the result's name is replaced, and its target left as it was.
    #[test]
    fn writes_replace_a_symlink_not_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("precious.txt");
        std::fs::write(&target, "keep").unwrap();
        let out = dir.path().join("r.csv");
        std::os::unix::fs::symlink(&target, &out).unwrap();
        write_atomic(&out, "new\n").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
        assert!(!std::fs::symlink_metadata(&out)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new\n");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 2, "no temporary file left");
    }
}
