//! The viewer and builder for Python: the CLI's HTML pages and the core's model builder.

use std::path::PathBuf;

use ankle_cli::view::{frames_from_columns, view_html, Frames, MeshSet};
use ankle_core::build::{build_model, LandmarkFile, DEFAULT_ELEMENTS_JSON};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::{py_error, shielded, to_py, PyModel};

/// The viewer page (HTML text) of `model` over a result's `columns`/`data` (rows × columns),
/// every `every`-th row; the neutral pose without data. Meshes from `meshes` (a folder named
/// in the `landmarks` file's meshes table), else gait2392's.
#[pyfunction]
#[pyo3(signature = (model, columns=None, data=None, every=1, meshes=None, landmarks=None, title=None, max_input_mb=256))]
#[allow(clippy::too_many_arguments)]
fn _view_html(
    py: Python<'_>,
    model: &PyModel,
    columns: Option<Vec<String>>,
    data: Option<PyReadonlyArray2<'_, f64>>,
    every: usize,
    meshes: Option<PathBuf>,
    landmarks: Option<PathBuf>,
    title: Option<String>,
    max_input_mb: u64,
) -> PyResult<String> {
    let m = &model.inner;
    let frames = match (&columns, &data) {
        (Some(c), Some(d)) => {
            let shape = d.shape();
            if shape[1] != c.len() {
                let msg = format!(
                    "input `data`: has {} columns for {} names",
                    shape[1],
                    c.len()
                );
                return Err(py_error(py, "InputError", msg));
            }
            let arr = d.as_array();
            let column = |i: usize| arr.column(i).to_vec();
            frames_from_columns(m, "result", c, &column, every)
                .map_err(|msg| py_error(py, "InputError", msg))?
        }
        (None, None) => Frames::neutral(),
        _ => {
            return Err(py_error(
                py,
                "InputError",
                "input `data`: give both columns and data, or neither".into(),
            ))
        }
    };
    let limit = max_input_mb.saturating_mul(1 << 20);
    shielded(py, || {
        py.detach(|| {
            let set = match (&meshes, &landmarks) {
                (Some(dir), Some(lm)) => {
                    let text = ankle_core::text::read_text(lm, limit)?;
                    MeshSet::from_dir(dir, LandmarkFile::from_json(&text)?, limit)?
                }
                (None, _) => MeshSet::default_set()?,
                (Some(_), None) => {
                    return Err(ankle_core::AnkleError::input(
                        "landmarks",
                        "meshes need a landmarks file (their bodies and the scan's axes)",
                    ))
                }
            };
            let title = title
                .filter(|t| !t.is_empty())
                .unwrap_or_else(|| m.spec.name.clone());
            view_html(m, &frames, &set, &title)
        })
        .map_err(|e| to_py(py, e))
    })
}

/// A model (JSON text) from a landmarks file's text and an element table's (the default
/// model's when None).
#[pyfunction]
#[pyo3(signature = (landmarks, elements=None))]
fn _build_model(py: Python<'_>, landmarks: &str, elements: Option<&str>) -> PyResult<String> {
    shielded(py, || {
        py.detach(|| {
            let lm = LandmarkFile::from_json(landmarks)?;
            let spec = build_model(&lm, elements.unwrap_or(DEFAULT_ELEMENTS_JSON))?;
            Ok(spec.to_json())
        })
        .map_err(|e| to_py(py, e))
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_view_html, m)?)?;
    m.add_function(wrap_pyfunction!(_build_model, m)?)?;
    Ok(())
}
