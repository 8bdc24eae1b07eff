//! A table file read by its extension: CSV (`.csv`, `.txt`, anything else) or OpenSim
//! Storage (`.sto`, `.mot`).

use std::path::Path;

use crate::io_csv::{display, parse_csv, Table};
use crate::io_sto::parse_sto;

/// Read a CSV (`.csv`, `.txt`, anything else) or Storage (`.sto`, `.mot`) file.
pub fn read_table(path: &Path) -> Result<Table, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", display(path)))?;
    parse_table(path, bytes)
}

/// The table in a file's `bytes`, read by the file's extension (errors name `path`).
pub fn parse_table(path: &Path, bytes: Vec<u8>) -> Result<Table, String> {
    let source = display(path);
    let text = String::from_utf8(bytes).map_err(|_| format!("{source}: not UTF-8 text"))?;
    if is_storage(path) {
        parse_sto(&text, &source)
    } else {
        parse_csv(&text, &source)
    }
}

/// Whether `path` names an OpenSim Storage file (`.sto`, `.mot`, any case).
pub fn is_storage(path: &Path) -> bool {
    matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("sto" | "mot")
    )
}
