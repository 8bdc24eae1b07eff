//! Table files as the CLI reads and writes them: CSV and OpenSim Storage (`.sto`, `.mot`).

use std::path::PathBuf;

use ankle_cli::output::{save_result, Format};
use ankle_cli::tables::parse_table;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::{py_error, shielded, to_py};

/// A table for Python: column names, the rows × columns values, the Storage `inDegrees`.
type PyTable<'py> = (Vec<String>, Bound<'py, PyArray2<f64>>, Option<bool>);

/// `(columns, data (rows × columns), in_degrees)` of a CSV or Storage file of at most
/// `max_input_mb` MiB, as the CLI reads it (`#` comments and blank lines skipped; `in_degrees`
/// from a Storage header, else None).
#[pyfunction]
#[pyo3(signature = (path, max_input_mb = 256))]
fn _read_table<'py>(py: Python<'py>, path: PathBuf, max_input_mb: u64) -> PyResult<PyTable<'py>> {
    shielded(py, || {
        // The file system's trouble is an I/O error, the text's an input error.
        let limit = max_input_mb.saturating_mul(1 << 20);
        let bytes = py
            .detach(|| ankle_core::text::read_bytes(&path, limit))
            .map_err(|e| to_py(py, e))?;
        let table = py
            .detach(|| parse_table(&path, bytes))
            .map_err(|m| py_error(py, "InputError", m))?;
        let (rows, width) = (table.rows.len(), table.columns.len());
        let flat: Vec<f64> = table.rows.into_iter().flatten().collect();
        let data = PyArray1::from_vec(py, flat).reshape([rows, width])?;
        Ok((table.columns, data, table.in_degrees))
    })
}

/// Write a result table as `ankle simulate -o path` does (its columns as they are; CSV, or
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
    shielded(py, || {
        py.detach(|| save_result(&path, Format::of_path(&path), &columns, &values))
            .map_err(|m| py_error(py, "AnkleIOError", m))
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_read_table, m)?)?;
    m.add_function(wrap_pyfunction!(_save_result, m)?)?;
    Ok(())
}
