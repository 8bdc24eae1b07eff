//! Assessing a trajectory against limits: per ligament the peak tension and strain and when
//! they occur, the fraction of its limit over time and every interval where it is exceeded;
//! the peak moment about each anatomical axis against the robot's limit.

use super::limits::Limits;
use crate::error::{AnkleError, Result};
use crate::inputs::Inputs;
use crate::kinematics::pose;
use crate::model::Model;
use crate::path;
use crate::simulate::{prescribe, simulate, Motion, SimulationOptions, SimulationResult};

/// A time interval (s) where a limit is exceeded; the ends are the linearly interpolated
/// crossings between output samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub start: f64,
    pub end: f64,
}

/// One ligament along one trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct LigamentAssessment {
    pub name: String,
    pub force_limit: Option<f64>,
    pub strain_limit: Option<f64>,
    /// Peak tension (N) and its time (s).
    pub peak_force: f64,
    pub peak_force_time: f64,
    /// Peak strain (l − L0)/L0 (negative: slack throughout) and its time.
    pub peak_strain: f64,
    pub peak_strain_time: f64,
    /// Largest fraction of the limit (1 = at the limit) and its time.
    pub peak_fraction: f64,
    pub peak_fraction_time: f64,
    /// Fraction of the limit at every output time.
    pub fraction: Vec<f64>,
    pub exceeded: Vec<Interval>,
}

/// The moment about each anatomical axis (x DF+, y inv+, z add+) the robot applies.
#[derive(Debug, Clone, PartialEq)]
pub struct MomentAssessment {
    /// Largest |moment| per axis (N·m) and its time (s).
    pub peak: [f64; 3],
    pub peak_time: [f64; 3],
    pub limit: Option<f64>,
    /// Largest |moment| over the axes at each output time, over the limit (0 without one).
    pub fraction: Vec<f64>,
    pub exceeded: Vec<Interval>,
}

/// One trajectory against its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    pub times: Vec<f64>,
    pub ligaments: Vec<LigamentAssessment>,
    pub moments: Option<MomentAssessment>,
}

impl Assessment {
    /// Whether every limit holds at every output time.
    pub fn passes(&self) -> bool {
        self.ligaments.iter().all(|l| l.exceeded.is_empty())
            && self.moments.as_ref().is_none_or(|m| m.exceeded.is_empty())
    }

    /// What comes closest to (or furthest past) its limit: its name ("moment" for the robot's
    /// limit) and the largest fraction reached.
    pub fn worst(&self) -> (String, f64) {
        let mut worst = (String::from("none"), 0.0f64);
        for l in &self.ligaments {
            if l.peak_fraction > worst.1 {
                worst = (l.name.clone(), l.peak_fraction);
            }
        }
        if let Some(m) = &self.moments {
            let f = m.fraction.iter().copied().fold(0.0, f64::max);
            if f > worst.1 {
                worst = ("moment".into(), f);
            }
        }
        worst
    }

    /// The smallest margin, 1 − the largest fraction of a limit (negative: exceeded).
    pub fn margin(&self) -> f64 {
        1.0 - self.worst().1
    }
}

/// Where `values` (sampled at `times`) exceed 1, the crossings interpolated linearly.
pub fn exceeded_intervals(times: &[f64], values: &[f64]) -> Vec<Interval> {
    let cross = |k: usize| -> f64 {
        let (a, b) = (values[k - 1], values[k]);
        let w = if b != a { (1.0 - a) / (b - a) } else { 0.0 };
        times[k - 1] + w.clamp(0.0, 1.0) * (times[k] - times[k - 1])
    };
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (k, v) in values.iter().enumerate() {
        let over = *v > 1.0;
        match (over, start) {
            (true, None) => start = Some(if k == 0 { times[0] } else { cross(k) }),
            (false, Some(s)) => {
                out.push(Interval {
                    start: s,
                    end: cross(k),
                });
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&end)) = (start, times.last()) {
        out.push(Interval { start: s, end });
    }
    out
}

/// The peak of `v` and the time of its first occurrence.
fn peak(times: &[f64], v: &[f64]) -> (f64, f64) {
    let mut best = (f64::NEG_INFINITY, f64::NAN);
    for (t, x) in times.iter().zip(v) {
        if *x > best.0 {
            best = (*x, *t);
        }
    }
    best
}

fn column(columns: &[String], data: &[f64], name: &str) -> Option<Vec<f64>> {
    let c = columns.iter().position(|n| n == name)?;
    Some(data.chunks_exact(columns.len()).map(|r| r[c]).collect())
}

fn need(columns: &[String], data: &[f64], name: &str) -> Result<Vec<f64>> {
    let v = column(columns, data, name)
        .ok_or_else(|| AnkleError::input(name, "the result has no such column"))?;
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(AnkleError::input(format!("{name}[{k}]"), "not finite"));
    }
    Ok(v)
}

/// Assess a result table (`data` row-major under `columns`, as a simulation writes it).
/// The robot's moments are `applied` (per output row, anatomical axes) when given, else the
/// table's `required_moment_x/y/z` (prescribed runs), else they are not assessed.
pub fn assess_table(
    model: &Model,
    columns: &[String],
    data: &[f64],
    applied: Option<&[[f64; 3]]>,
    limits: &Limits,
) -> Result<Assessment> {
    limits.check_model(model)?;
    if columns.is_empty() || data.len() % columns.len() != 0 || data.is_empty() {
        return Err(AnkleError::input("result", "has no rows or a ragged shape"));
    }
    let times = need(columns, data, "time")?;
    let (qa, qs) = (need(columns, data, "qa")?, need(columns, data, "qs")?);
    let poses: Vec<_> = qa
        .iter()
        .zip(&qs)
        .map(|(a, s)| pose(model, *a, *s))
        .collect();
    let mut ligaments = Vec::with_capacity(model.n_ligaments());
    for (lig, limit) in model.ligaments.iter().zip(&limits.ligaments) {
        let force = need(columns, data, &format!("{}.force", lig.name))?;
        let strain: Vec<f64> = poses
            .iter()
            .map(|p| {
                lig.params
                    .strain(path::evaluate(&lig.path, p, &model.reference_point).length)
            })
            .collect();
        let fraction: Vec<f64> = force
            .iter()
            .zip(&strain)
            .map(|(f, e)| limit.fraction(*f, *e))
            .collect();
        let (peak_force, peak_force_time) = peak(&times, &force);
        let (peak_strain, peak_strain_time) = peak(&times, &strain);
        let (peak_fraction, peak_fraction_time) = peak(&times, &fraction);
        ligaments.push(LigamentAssessment {
            name: lig.name.clone(),
            force_limit: limit.force,
            strain_limit: limit.strain,
            peak_force,
            peak_force_time,
            peak_strain,
            peak_strain_time,
            peak_fraction,
            peak_fraction_time,
            exceeded: exceeded_intervals(&times, &fraction),
            fraction,
        });
    }
    let moments = moment_rows(columns, data, applied, times.len())?
        .map(|rows| assess_moments(&times, &rows, limits.max_moment));
    Ok(Assessment {
        times,
        ligaments,
        moments,
    })
}

fn moment_rows(
    columns: &[String],
    data: &[f64],
    applied: Option<&[[f64; 3]]>,
    n: usize,
) -> Result<Option<Vec<[f64; 3]>>> {
    if let Some(a) = applied {
        if a.len() != n {
            return Err(AnkleError::input(
                "moment",
                format!("has {} rows for {n} output times", a.len()),
            ));
        }
        return Ok(Some(a.to_vec()));
    }
    if !columns.iter().any(|c| c == "required_moment_x") {
        return Ok(None);
    }
    let axes = ["x", "y", "z"].map(|a| need(columns, data, &format!("required_moment_{a}")));
    let [x, y, z] = axes;
    let (x, y, z) = (x?, y?, z?);
    Ok(Some((0..n).map(|k| [x[k], y[k], z[k]]).collect()))
}

fn assess_moments(times: &[f64], rows: &[[f64; 3]], limit: Option<f64>) -> MomentAssessment {
    let mut peak_v = [0.0; 3];
    let mut peak_time = [times[0]; 3];
    for (t, r) in times.iter().zip(rows) {
        for a in 0..3 {
            if r[a].abs() > peak_v[a] {
                peak_v[a] = r[a].abs();
                peak_time[a] = *t;
            }
        }
    }
    let fraction: Vec<f64> = rows
        .iter()
        .map(|r| limit.map_or(0.0, |l| r.iter().fold(0.0f64, |m, v| m.max(v.abs())) / l))
        .collect();
    MomentAssessment {
        peak: peak_v,
        peak_time,
        limit,
        exceeded: exceeded_intervals(times, &fraction),
        fraction,
    }
}

/// A candidate trajectory: a foot motion (prescribed-motion mode) or the robot's moments
/// (forward mode, in `inputs`). Excitations come from `inputs` in both (none: relaxed).
#[derive(Debug, Clone, PartialEq)]
pub enum Candidate {
    Motion(Motion),
    Moments,
}

/// Run `candidate` at the output times `t_out` and assess it.
pub fn assess(
    model: &Model,
    candidate: &Candidate,
    inputs: &Inputs,
    t_out: &[f64],
    options: &SimulationOptions,
    limits: &Limits,
) -> Result<(SimulationResult, Assessment)> {
    let (result, applied) = match candidate {
        Candidate::Motion(m) => (prescribe(model, m, inputs, t_out, options)?, None),
        Candidate::Moments => {
            let r = simulate(model, inputs, t_out, options)?;
            let (mut u, mut m) = (vec![0.0; model.n_muscles()], [0.0; 3]);
            let rows: Vec<[f64; 3]> = t_out
                .iter()
                .map(|&t| {
                    inputs.sample(t, &mut u, &mut m);
                    m
                })
                .collect();
            (r, Some(rows))
        }
    };
    let a = assess_table(
        model,
        &result.columns,
        &result.data,
        applied.as_deref(),
        limits,
    )?;
    Ok((result, a))
}
