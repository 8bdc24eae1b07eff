//! Many trajectories at once, in parallel over trajectories (each owns its workspace).
//!
//! [`simulate_batch`] returns one result per trajectory. [`run_batch_into`] runs trajectories in
//! parallel (rayon), each writing its rows into its own slice of one `[n, rows × width]`
//! buffer; a failing or panicking trajectory becomes that trajectory's error (its slice
//! NaN-filled) and the others complete. [`ForwardBatch`] and [`PrescribedBatch`] are the two
//! kinds of trajectory, with per-trajectory model [`Variant`]s.

use std::panic::{catch_unwind, AssertUnwindSafe};

use rayon::prelude::*;

use crate::error::{AnkleError, Result};
use crate::inputs::Inputs;
use crate::integrate::Stats;
use crate::kinematics::inverse_kinematics;
use crate::model::Model;
use crate::output::{column_count, Mode};
use crate::simulate::{
    prescribe, simulate, simulate_into, InitialState, Motion, SimulationOptions, SimulationResult,
};
use crate::variants::{apply_variants, Variant};

/// Run `simulate` for every input table; one result per trajectory, in order. A failing
/// trajectory reports its own error; the others are unaffected. `threads = None` uses all
/// cores. Results do not depend on the thread count (each run is sequential and independent).
pub fn simulate_batch(
    model: &Model,
    inputs: &[Inputs],
    t_out: &[f64],
    options: &SimulationOptions,
    threads: Option<usize>,
) -> Result<Vec<Result<SimulationResult>>> {
    let run = || {
        inputs
            .par_iter()
            .map(|inp| simulate(model, inp, t_out, options))
            .collect::<Vec<_>>()
    };
    match threads {
        None => Ok(run()),
        Some(0) => Err(AnkleError::input("threads", "must be at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| AnkleError::input("threads", e.to_string()))
            .map(|pool| pool.install(run)),
    }
}

/// Why one trajectory of a batch has no result.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectoryError {
    /// The core reported an error (integration, numerical, invalid variant).
    Failed(AnkleError),
    /// The computation panicked (a bug); the message of the panic.
    Panicked(String),
}

impl std::fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Failed(e) => write!(f, "{e}"),
            Self::Panicked(m) => write!(f, "internal error (panic): {m}"),
        }
    }
}

/// Solver statistics and final state of one trajectory, or why it failed.
pub type Outcome = std::result::Result<(Stats, Vec<f64>), TrajectoryError>;

/// Run `n` trajectories in parallel. `run(i, slice)` fills trajectory `i`'s slice
/// (`data[i * stride .. (i + 1) * stride]`). An error or a panic in one trajectory NaN-fills
/// its slice and is returned as its outcome; the others are unaffected. `threads = None`
/// uses rayon's global pool (all cores), `Some(k)` a local pool of `k` threads. Results do not
/// depend on the thread count.
pub fn run_batch_into<F>(
    n: usize,
    stride: usize,
    data: &mut [f64],
    threads: Option<usize>,
    run: F,
) -> Result<Vec<Outcome>>
where
    F: Fn(usize, &mut [f64]) -> Result<(Stats, Vec<f64>)> + Sync,
{
    if data.len() != n * stride {
        return Err(AnkleError::input(
            "output buffer",
            format!("has {} values, expected {n} × {stride}", data.len()),
        ));
    }
    if n == 0 {
        return Ok(vec![]);
    }
    if stride == 0 {
        return Err(AnkleError::input("output buffer", "rows have no values"));
    }
    let run = &run;
    let mut job = move || {
        data.par_chunks_mut(stride)
            .enumerate()
            .map(|(i, slice)| {
                let r = catch_unwind(AssertUnwindSafe(|| run(i, &mut *slice)));
                let outcome = match r {
                    Ok(Ok(v)) => Ok(v),
                    Ok(Err(e)) => Err(TrajectoryError::Failed(e)),
                    Err(payload) => Err(TrajectoryError::Panicked(panic_message(&*payload))),
                };
                if outcome.is_err() {
                    slice.fill(f64::NAN);
                }
                outcome
            })
            .collect::<Vec<_>>()
    };
    match threads {
        None => Ok(job()),
        Some(0) => Err(AnkleError::input("threads", "must be at least 1")),
        // More threads than trajectories would only idle.
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k.min(n))
            .build()
            .map_err(|e| AnkleError::input("threads", e.to_string()))
            .map(|pool| pool.install(job)),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// A per-trajectory array argument of a batch: absent, one value shared by every trajectory,
/// or one block of `stride` values per trajectory (row-major, trajectory first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Table<'a> {
    None,
    Shared(&'a [f64]),
    Each { data: &'a [f64], stride: usize },
}

impl<'a> Table<'a> {
    /// The block of trajectory `i` (`None` when absent).
    pub fn get(&self, i: usize) -> Option<&'a [f64]> {
        match *self {
            Table::None => None,
            Table::Shared(d) => Some(d),
            Table::Each { data, stride } => Some(&data[i * stride..(i + 1) * stride]),
        }
    }
}

fn model_of<'m>(
    model: &'m Model,
    variants: &[Variant],
    i: usize,
    owned: &'m mut Option<Model>,
) -> Result<&'m Model> {
    if variants.is_empty() {
        return Ok(model);
    }
    Ok(owned.insert(apply_variants(model, variants, i)?))
}

/// Forward runs sharing output times and options: trajectory `i` has its own excitation
/// (`T × n_muscles`), moment (`T × 3`), initial joint angles `q0` (2) and variant factors.
#[derive(Debug, Clone)]
pub struct ForwardBatch<'a> {
    pub model: &'a Model,
    pub variants: &'a [Variant],
    /// Output times, also the sample times of the input tables.
    pub times: &'a [f64],
    pub excitation: Table<'a>,
    pub moment: Table<'a>,
    /// Rest at these joint angles (rad); absent: neutral.
    pub q0: Table<'a>,
    /// Method and tolerances (`initial` is replaced by each trajectory's `q0`).
    pub options: SimulationOptions,
}

impl ForwardBatch<'_> {
    /// Values per trajectory in the output buffer (`times × columns`).
    pub fn stride(&self) -> usize {
        self.times.len() * column_count(self.model, Mode::Forward)
    }

    /// Trajectory `i` into `out` (`times × columns`), exactly as [`crate::simulate::simulate`]
    /// with the same inputs would compute it.
    pub fn run_one(&self, i: usize, out: &mut [f64]) -> Result<(Stats, Vec<f64>)> {
        let mut owned = None;
        let model = model_of(self.model, self.variants, i, &mut owned)?;
        let inputs = Inputs {
            times: self.times.to_vec(),
            n_muscles: model.n_muscles(),
            excitation: self
                .excitation
                .get(i)
                .map(<[f64]>::to_vec)
                .unwrap_or_default(),
            moment: self.moment.get(i).map(<[f64]>::to_vec).unwrap_or_default(),
        };
        let q = self.q0.get(i).map(|q| [q[0], q[1]]).unwrap_or([0.0, 0.0]);
        let options = SimulationOptions {
            initial: InitialState::Equilibrium { q: Some(q) },
            ..self.options.clone()
        };
        simulate_into(model, &inputs, self.times, &options, out)
    }

    /// Every trajectory into `data` (`n × stride()`); see [`run_batch_into`].
    pub fn run(&self, n: usize, threads: Option<usize>, data: &mut [f64]) -> Result<Vec<Outcome>> {
        run_batch_into(n, self.stride(), data, threads, |i, out| {
            self.run_one(i, out)
        })
    }
}

/// Prescribed-motion runs sharing output times and options: trajectory `i` follows its own
/// joint angles `qa`, `qs` (T each) or foot Euler angles `euler` (`T × 3`, through inverse
/// kinematics point by point), with its own excitation and variant factors.
#[derive(Debug, Clone)]
pub struct PrescribedBatch<'a> {
    pub model: &'a Model,
    pub variants: &'a [Variant],
    pub times: &'a [f64],
    pub qa: Table<'a>,
    pub qs: Table<'a>,
    pub euler: Table<'a>,
    pub excitation: Table<'a>,
    pub options: SimulationOptions,
}

impl PrescribedBatch<'_> {
    pub fn stride(&self) -> usize {
        self.times.len() * column_count(self.model, Mode::Prescribed)
    }

    /// Trajectory `i` into `out`, exactly as [`crate::simulate::prescribe`] computes it.
    pub fn run_one(&self, i: usize, out: &mut [f64]) -> Result<(Stats, Vec<f64>)> {
        let mut owned = None;
        let model = model_of(self.model, self.variants, i, &mut owned)?;
        let (qa, qs) = match (self.qa.get(i), self.qs.get(i), self.euler.get(i)) {
            (Some(a), Some(s), None) => (a.to_vec(), s.to_vec()),
            (None, None, Some(e)) => {
                let mut qa = Vec::with_capacity(self.times.len());
                let mut qs = Vec::with_capacity(self.times.len());
                for (k, row) in e.chunks_exact(3).enumerate() {
                    let sol = inverse_kinematics(model, [row[0], row[1], row[2]], None).map_err(
                        |err| match err {
                            AnkleError::Input { message, .. } => {
                                AnkleError::input(format!("euler[{i}, {k}]"), message)
                            }
                            other => other,
                        },
                    )?;
                    qa.push(sol.qa);
                    qs.push(sol.qs);
                }
                (qa, qs)
            }
            _ => {
                return Err(AnkleError::input(
                    "qa, qs, euler",
                    "give qa and qs, or euler (not both)",
                ))
            }
        };
        let motion = Motion {
            times: self.times.to_vec(),
            qa,
            qs,
        };
        let inputs = Inputs {
            times: self.times.to_vec(),
            n_muscles: model.n_muscles(),
            excitation: self
                .excitation
                .get(i)
                .map(<[f64]>::to_vec)
                .unwrap_or_default(),
            moment: vec![],
        };
        let r = prescribe(model, &motion, &inputs, self.times, &self.options)?;
        if r.data.len() != out.len() {
            return Err(AnkleError::input("output buffer", "has the wrong size"));
        }
        out.copy_from_slice(&r.data);
        Ok((r.stats, r.final_state))
    }

    pub fn run(&self, n: usize, threads: Option<usize>, data: &mut [f64]) -> Result<Vec<Outcome>> {
        run_batch_into(n, self.stride(), data, threads, |i, out| {
            self.run_one(i, out)
        })
    }
}
