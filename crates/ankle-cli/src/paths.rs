//! Where results may be written: manifest `output` cells are plain relative names inside
//! `--out`, directories on the way are real directories (not symlinks), and paths are compared
//! as they resolve, so two names for one file are seen as one.

use std::path::{Component, Path, PathBuf};

use crate::io_csv::display;

/// A manifest `output` cell as a relative path with only plain components (`.` dropped);
/// an absolute path, a drive or `..` is refused (the message says why, without location).
pub fn plain_relative(cell: &str) -> Result<PathBuf, String> {
    let p = Path::new(cell);
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::Normal(n) => out.push(n),
            Component::CurDir => {}
            Component::ParentDir => {
                return Err(format!(
                    "output \"{cell}\" climbs out with \"..\": give a plain name inside --out"
                ))
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(format!(
                    "output \"{cell}\" is absolute: give a plain name inside --out"
                ))
            }
        }
    }
    if out.as_os_str().is_empty() || cell.ends_with('/') || cell.ends_with('\\') {
        return Err(format!(
            "output \"{cell}\" names no file: give a file name inside --out, such as trial1.csv"
        ));
    }
    Ok(out)
}

/// `p` with `.` and `..` worked out lexically, made absolute from the current directory.
fn lexical_absolute(p: &Path) -> PathBuf {
    let base = if p.is_absolute() {
        PathBuf::new()
    } else {
        std::env::current_dir().unwrap_or_default()
    };
    let mut out = PathBuf::new();
    for c in base.join(p).components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// The file `p` names, as it resolves: canonical when it exists, else its canonical directory
/// and its name, else lexically absolute.
pub fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let abs = lexical_absolute(p);
    match (abs.parent(), abs.file_name()) {
        (Some(dir), Some(name)) => std::fs::canonicalize(dir)
            .map(|d| d.join(name))
            .unwrap_or_else(|_| abs.clone()),
        _ => abs,
    }
}

/// Create the directories between `out` (existing) and the file `output` inside it, refusing
/// any that exists as something else than a real directory (a symlink could lead outside).
pub fn make_dirs_inside(out: &Path, output: &Path) -> Result<(), String> {
    let rel = output
        .strip_prefix(out)
        .map_err(|_| format!("{}: not inside --out {}", display(output), display(out)))?;
    let mut dir = out.to_path_buf();
    let parents: Vec<Component> = rel
        .parent()
        .map(|p| p.components().collect())
        .unwrap_or_default();
    for c in parents {
        dir.push(c);
        match std::fs::symlink_metadata(&dir) {
            Ok(m) if m.file_type().is_dir() => {}
            Ok(_) => {
                return Err(format!(
                    "{}: {} is not a plain directory (a symlink or a file); results stay inside \
                     --out {}",
                    display(output),
                    display(&dir),
                    display(out)
                ))
            }
            Err(_) => std::fs::create_dir(&dir)
                .map_err(|e| format!("{}: cannot create: {e}", display(&dir)))?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_cells_are_plain_relative_names() {
        assert_eq!(plain_relative("a.csv").unwrap(), PathBuf::from("a.csv"));
        assert_eq!(
            plain_relative("./s/a.csv").unwrap(),
            PathBuf::from("s/a.csv")
        );
        for bad in [
            "/etc/x.csv",
            "../x.csv",
            "s/../../x.csv",
            "s/..",
            ".",
            "",
            "s/",
        ] {
            assert!(plain_relative(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn two_names_of_one_file_resolve_alike() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("sub")).unwrap();
        let a = resolved(&d.path().join("x.csv"));
        assert_eq!(a, resolved(&d.path().join("sub/../x.csv")));
        assert_eq!(a, resolved(&d.path().join("./x.csv")));
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_directory_inside_out_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let elsewhere = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::os::unix::fs::symlink(elsewhere.path(), out.join("link")).unwrap();
        let e = make_dirs_inside(&out, &out.join("link/x.csv")).unwrap_err();
        assert!(e.contains("not a plain directory"), "{e}");
        make_dirs_inside(&out, &out.join("a/b/x.csv")).unwrap();
        assert!(out.join("a/b").is_dir());
    }
}
