//! Table files as the CLI reads and writes them: CSV and OpenSim Storage (`.sto`, `.mot`).

use std::path::PathBuf;

use ankle_cli::io_csv::{display, parse_csv, Table};
use ankle_cli::io_sto::parse_sto;
use ankle_cli::output::save_result;
use ankle_cli::tables::is_storage;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::py_error;

/// Why a table could not be had: the file system's or the text's fault.
enum Failure {
    Io(String),
    Text(String),
}

fn read(path: &std::path::Path) -> Result<Table, Failure> {
    let source = display(path);
    let bytes =
        std::fs::read(path).map_err(|e| Failure::Io(format!("{source}: cannot read: {e}")))?;
    let text =
        String::from_utf8(bytes).map_err(|_| Failure::Text(format!("{source}: not UTF-8 text")))?;
    if is_storage(path) {
        parse_sto(&text, &source).map_err(Failure::Text)
    } else {
        parse_csv(&text, &source).map_err(Failure::Text)
    }
}

/// A table for Python: column names, the rows × columns values, the Storage `inDegrees`.
type PyTable<'py> = (Vec<String>, Bound<'py, PyArray2<f64>>, Option<bool>);

/// `(columns, data (rows × columns), in_degrees)` of a CSV or Storage file, as the CLI reads
/// it (`#` comments and blank lines skipped; `in_degrees` from a Storage header, else None).
#[pyfunction]
fn _read_table<'py>(py: Python<'py>, path: PathBuf) -> PyResult<PyTable<'py>> {
    let table = py.detach(|| read(&path)).map_err(|f| match f {
        Failure::Io(m) => py_error(py, "AnkleIOError", m),
        Failure::Text(m) => py_error(py, "InputError", m),
    })?;
    let (rows, width) = (table.rows.len(), table.columns.len());
    let flat: Vec<f64> = table.rows.into_iter().flatten().collect();
    let data = PyArray1::from_vec(py, flat).reshape([rows, width])?;
    Ok((table.columns, data, table.in_degrees))
}

/// Write a result table as `ankle simulate -o path` does (degree columns added; CSV, or
/// Storage for `.sto`/`.mot`; atomically).
#[pyfunction]
fn _save_result(
    py: Python<'_>,
    path: PathBuf,
    columns: Vec<String>,
    data: PyReadonlyArray2<'_, f64>,
) -> PyResult<()> {
    let shape = data.shape();
    if shape[1] != columns.len() {
        let msg = format!(
            "input `data`: has {} columns for {} names",
            shape[1],
            columns.len()
        );
        return Err(py_error(py, "InputError", msg));
    }
    let values: Vec<f64> = data.as_array().iter().copied().collect();
    py.detach(|| save_result(&path, &columns, &values))
        .map_err(|m| py_error(py, "AnkleIOError", m))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_read_table, m)?)?;
    m.add_function(wrap_pyfunction!(_save_result, m)?)?;
    Ok(())
}
