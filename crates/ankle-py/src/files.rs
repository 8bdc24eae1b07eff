//! Table files as the CLI reads and writes them: CSV and OpenSim Storage (`.sto`, `.mot`).

use std::path::PathBuf;

use ankle_cli::io_csv::display;
use ankle_cli::output::{save_result, Format};
use ankle_cli::tables::parse_table;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::py_error;

/// A table for Python: column names, the rows × columns values, the Storage `inDegrees`.
type PyTable<'py> = (Vec<String>, Bound<'py, PyArray2<f64>>, Option<bool>);

/// `(columns, data (rows × columns), in_degrees)` of a CSV or Storage file, as the CLI reads
/// it (`#` comments and blank lines skipped; `in_degrees` from a Storage header, else None).
#[pyfunction]
fn _read_table<'py>(py: Python<'py>, path: PathBuf) -> PyResult<PyTable<'py>> {
    // The file system's trouble is an I/O error, the text's an input error.
    let bytes = py.detach(|| std::fs::read(&path)).map_err(|e| {
        py_error(
            py,
            "AnkleIOError",
            format!("{}: cannot read: {e}", display(&path)),
        )
    })?;
    let table = py
        .detach(|| parse_table(&path, bytes))
        .map_err(|m| py_error(py, "InputError", m))?;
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
    py.detach(|| save_result(&path, Format::of_path(&path), &columns, &values))
        .map_err(|m| py_error(py, "AnkleIOError", m))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_read_table, m)?)?;
    m.add_function(wrap_pyfunction!(_save_result, m)?)?;
    Ok(())
}
