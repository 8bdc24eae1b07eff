//! The paper's experiments (Jamwal et al. 2017, Figs 3-6) as pure computations.
//!
//! Each experiment takes a [`Model`](crate::Model) and returns plain data — the curves and time
//! series a figure shows — together with a list of [`Check`]s against literature values.
//! Nothing here reads or writes files or prints; the `ankle reproduce` command of the CLI
//! turns the results into CSV files, SVG figures and a report.
//!
//! - [`passive`]: passive moment-displacement (Fig. 3b): quasi-static moment-angle curves and
//!   slow external-moment ramps, against Riener & Edrich (1999), DeMers et al. (2017) and ROM
//!   norms.
//! - [`active`]: six muscle-activation cases A-F (Fig. 4).
//! - [`supination`]: ligament tensions along a prescribed supination (Fig. 5).
//! - [`ligament_loads`]: peak ligament tensions under moment ramps against failure loads, Bahr
//!   et al.'s talar tilt test, the ATaFL's recruitment angle, de Asla et al.'s lengths.
//! - [`robot_trial`]: measured moments applied to the model, Euler angles compared (Fig. 6),
//!   with a synthetic trial generator and a CSV reader.
//!
//! The literature constants used by the checks live in [`literature`], each with its source.

pub mod active;
pub mod ligament_loads;
pub mod literature;
pub mod passive;
pub mod robot_trial;
pub mod supination;

use crate::integrate::{Method, Options};
use crate::simulate::{InitialState, SimulationOptions};

/// What a check's reference is to the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CheckKind {
    /// Data the model was not built from.
    #[default]
    Validation,
    /// Data a model value was set or fitted from: the check confirms the build, it cannot fail
    /// on its own account.
    Calibration,
    /// The model against itself (groups chosen from its own moment arms, trials it made).
    Consistency,
}

impl CheckKind {
    pub fn label(self) -> &'static str {
        match self {
            CheckKind::Validation => "validated",
            CheckKind::Calibration => "calibrated",
            CheckKind::Consistency => "consistency",
        }
    }
}

/// How a check compares the model with its reference (what `error` and `tolerance` mean).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Comparison {
    /// `error = |model − reference|` in the check's unit, `≤ tolerance`.
    #[default]
    Absolute,
    /// `error = (model − reference) / |reference|` (a fraction), `|error| ≤ tolerance`.
    Relative,
    /// `model > reference` (a threshold): `error` is the margin, no tolerance.
    Greater,
    /// `model < reference` (a threshold): `error` is the margin, no tolerance.
    Less,
    /// `error = log10(|model| / |reference|)`, `|error| ≤ tolerance` (orders of magnitude).
    OrderOfMagnitude,
}

/// One comparison of a model value with a reference value.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Short identifier, stable across runs (tests refer to it).
    pub name: String,
    pub model_value: f64,
    pub reference_value: f64,
    /// How far the model is from the reference, in the sense `tolerance` bounds
    /// (absolute, relative or a margin; `note` says which).
    pub error: f64,
    pub tolerance: f64,
    pub unit: String,
    pub passed: bool,
    /// What is compared, how, and where the reference comes from.
    pub note: String,
    pub kind: CheckKind,
    /// What `error` and `tolerance` mean.
    pub comparison: Comparison,
}

impl Check {
    /// `|model − reference| ≤ tolerance` (absolute error).
    pub fn absolute(
        name: &str,
        model: f64,
        reference: f64,
        tolerance: f64,
        unit: &str,
        note: impl Into<String>,
    ) -> Check {
        let error = (model - reference).abs();
        Check {
            name: name.into(),
            model_value: model,
            reference_value: reference,
            error,
            tolerance,
            unit: unit.into(),
            passed: error.is_finite() && error <= tolerance,
            note: note.into(),
            kind: CheckKind::Validation,
            comparison: Comparison::Absolute,
        }
    }

    /// The same check, marked as against data a model value was set from.
    pub fn calibrated(mut self) -> Check {
        self.kind = CheckKind::Calibration;
        self
    }

    /// The same check, marked as the model against itself.
    pub fn consistency(mut self) -> Check {
        self.kind = CheckKind::Consistency;
        self
    }

    /// `|model − reference| / |reference| ≤ tolerance` (relative error; `error` is signed).
    pub fn relative(
        name: &str,
        model: f64,
        reference: f64,
        tolerance: f64,
        unit: &str,
        note: impl Into<String>,
    ) -> Check {
        let error = (model - reference) / reference.abs();
        Check {
            name: name.into(),
            model_value: model,
            reference_value: reference,
            error,
            tolerance,
            unit: unit.into(),
            passed: error.is_finite() && error.abs() <= tolerance,
            note: note.into(),
            kind: CheckKind::Validation,
            comparison: Comparison::Relative,
        }
    }

    /// `model > threshold`: `error` is the margin `model − threshold`, tolerance 0.
    pub fn greater(
        name: &str,
        model: f64,
        threshold: f64,
        unit: &str,
        note: impl Into<String>,
    ) -> Check {
        let error = model - threshold;
        Check {
            name: name.into(),
            model_value: model,
            reference_value: threshold,
            error,
            tolerance: 0.0,
            unit: unit.into(),
            passed: error.is_finite() && error > 0.0,
            note: note.into(),
            kind: CheckKind::Validation,
            comparison: Comparison::Greater,
        }
    }

    /// `model < threshold`: `error` is the margin `threshold − model`, tolerance 0.
    pub fn less(
        name: &str,
        model: f64,
        threshold: f64,
        unit: &str,
        note: impl Into<String>,
    ) -> Check {
        let error = threshold - model;
        Check {
            name: name.into(),
            model_value: model,
            reference_value: threshold,
            error,
            tolerance: 0.0,
            unit: unit.into(),
            passed: error.is_finite() && error > 0.0,
            note: note.into(),
            kind: CheckKind::Validation,
            comparison: Comparison::Less,
        }
    }

    /// Same order of magnitude: `|log10(model / reference)| ≤ tolerance` (`error` signed).
    pub fn order_of_magnitude(
        name: &str,
        model: f64,
        reference: f64,
        tolerance: f64,
        unit: &str,
        note: impl Into<String>,
    ) -> Check {
        let error = (model.abs() / reference.abs()).log10();
        Check {
            name: name.into(),
            model_value: model,
            reference_value: reference,
            error,
            tolerance,
            unit: unit.into(),
            passed: error.is_finite() && error.abs() <= tolerance,
            note: note.into(),
            kind: CheckKind::Validation,
            comparison: Comparison::OrderOfMagnitude,
        }
    }
}

/// Simulation options shared by the experiments: the integrator and its tolerances.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    pub method: Method,
    pub integrator: Options,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            method: Method::Rk45,
            integrator: Options {
                rtol: 1e-6,
                atol: 1e-8,
                ..Options::default()
            },
        }
    }
}

impl RunOptions {
    pub(crate) fn simulation(&self, initial: InitialState) -> SimulationOptions {
        SimulationOptions {
            method: self.method,
            integrator: self.integrator.clone(),
            initial,
            ..SimulationOptions::default()
        }
    }
}

/// `n` equally spaced values from `a` to `b` inclusive.
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![a];
    }
    (0..n)
        .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
        .collect()
}

/// Quintic smooth step 0 → 1 on [0, 1] (zero velocity and acceleration at both ends).
pub fn smoothstep5(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// Linear interpolation of a table (`xs` increasing), held constant outside.
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let k = xs.partition_point(|&v| v <= x) - 1;
    let w = (x - xs[k]) / (xs[k + 1] - xs[k]);
    ys[k] + w * (ys[k + 1] - ys[k])
}

/// Root-mean-square of the differences of two equally long series.
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::NAN;
    }
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt()
}
