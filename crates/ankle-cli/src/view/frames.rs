//! The frames of a view: times, joint angles and element tensions from a result's columns.

use ankle_core::table::Table;
use ankle_core::Model;

/// What the viewer animates: one pose per frame and, when known, every element's tension (N).
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    pub times: Vec<f64>,
    pub qa: Vec<f64>,
    pub qs: Vec<f64>,
    /// `forces[frame][element]`, elements in the model's order (ligaments, then muscles).
    pub forces: Option<Vec<Vec<f64>>>,
}

impl Frames {
    /// The neutral pose alone (a model without a result).
    pub fn neutral() -> Frames {
        Frames {
            times: vec![0.0],
            qa: vec![0.0],
            qs: vec![0.0],
            forces: None,
        }
    }
}

/// The tension column of each element: `<ligament>.force`, `<muscle>.tendon_force`.
fn force_columns(model: &Model) -> Vec<String> {
    let l = model.ligaments.iter().map(|l| format!("{}.force", l.name));
    l.chain(
        model
            .muscles
            .iter()
            .map(|m| format!("{}.tendon_force", m.name)),
    )
    .collect()
}

/// Frames from a result table's columns (`time`, `qa`/`qs` in rad or `qa_deg`/`qs_deg`, the
/// tension columns), every `every`-th row; errors name the column or row.
pub fn frames_from_columns(
    model: &Model,
    source: &str,
    names: &[String],
    column: &dyn Fn(usize) -> Vec<f64>,
    every: usize,
) -> Result<Frames, String> {
    if every == 0 {
        return Err("--every must be at least 1".into());
    }
    let find = |n: &str| names.iter().position(|c| c == n);
    let take = |i: usize| -> Vec<f64> { column(i).into_iter().step_by(every).collect() };
    let angle = |rad: &str, deg: &str| -> Result<Vec<f64>, String> {
        match (find(rad), find(deg)) {
            (Some(i), _) => Ok(take(i)),
            (None, Some(i)) => Ok(take(i).into_iter().map(f64::to_radians).collect()),
            _ => Err(format!(
                "{source}: no column {rad} (or {deg}): not a result of ankle simulate?"
            )),
        }
    };
    let times = match find("time") {
        Some(i) => take(i),
        None => return Err(format!("{source}: no column time")),
    };
    let (qa, qs) = (angle("qa", "qa_deg")?, angle("qs", "qs_deg")?);
    let wanted = force_columns(model);
    let present: Vec<Option<usize>> = wanted.iter().map(|w| find(w)).collect();
    let forces = if present.iter().all(Option::is_none) {
        None
    } else {
        if let Some(k) = present.iter().position(Option::is_none) {
            return Err(format!(
                "{source}: no column {} (the result is of another model? pass --model)",
                wanted[k]
            ));
        }
        let cols: Vec<Vec<f64>> = present.iter().map(|i| take(i.unwrap_or(0))).collect();
        Some(
            (0..times.len())
                .map(|k| cols.iter().map(|c| c[k]).collect())
                .collect(),
        )
    };
    let frames = Frames {
        times,
        qa,
        qs,
        forces,
    };
    check_finite(&frames, source, every)?;
    Ok(frames)
}

fn check_finite(f: &Frames, source: &str, every: usize) -> Result<(), String> {
    for k in 0..f.times.len() {
        let bad_force = f
            .forces
            .as_ref()
            .is_some_and(|fs| fs[k].iter().any(|v| !v.is_finite()));
        if !f.times[k].is_finite() || !f.qa[k].is_finite() || !f.qs[k].is_finite() || bad_force {
            return Err(format!(
                "{source}: data row {}: a time, angle or tension is not a finite number",
                k * every + 1
            ));
        }
    }
    if f.times.is_empty() {
        return Err(format!("{source}: no data rows"));
    }
    Ok(())
}

/// Frames from a result table read by [`crate::tables::read_table`].
pub fn frames_from_table(model: &Model, table: &Table, every: usize) -> Result<Frames, String> {
    let column = |i: usize| table.rows.iter().map(|r| r[i]).collect();
    frames_from_columns(model, &table.source, &table.columns, &column, every)
}
