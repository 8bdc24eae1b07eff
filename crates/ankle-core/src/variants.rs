//! Parameter sweeps: per-trajectory model variants, and batches that write every trajectory
//! into its slice of one preallocated buffer.
//!
//! A [`Variant`] scales one parameter path of the compiled [`Model`] by a factor per
//! trajectory. Paths (`*` in a name matches any run of characters, so `*` alone is every
//! element and `*_gas` both gastrocnemius heads):
//!
//! | path | scales |
//! |---|---|
//! | `gravity` | the gravity vector |
//! | `bodies.<talus\|foot\|*>.mass`, `bodies.<…>.inertia` | a body's mass or its inertia tensor |
//! | `ligaments.<name>.<field>` | a [`LigamentParams`] field: `resting_length`, `elastic_a`, `elastic_b`, `relaxation_g1`, `relaxation_tau1`, `max_force` |
//! | `muscles.<name>.<field>` | a [`MuscleParams`] field: `max_isometric_force`, `optimal_fiber_length`, `tendon_slack_length`, `pennation_at_optimal` (alias `pennation_at_optimal_deg`), `max_contraction_velocity`, `activation_time_constant`, `deactivation_time_constant`, `tendon_strain_at_max_force`, `passive_strain_at_max_force`, `passive_shape` |
//!
//! Variants change the compiled fields only: `model.spec` (and so `to_json`) still describes
//! the unscaled model. A scaled value is validated like a model-file value; an invalid one is
//! an [`AnkleError::Input`] naming the variant path.
//!
//! The batch runner that applies them ([`run_batch_into`], [`ForwardBatch`], [`PrescribedBatch`])
//! lives in [`crate::batch`] and is re-exported here.

pub use crate::batch::{
    run_batch_into, run_batch_watched, BatchJob, BatchProgress, ForwardBatch, Outcome,
    PrescribedBatch, Table, TrajectoryError,
};
use crate::error::{AnkleError, Result};
use crate::force::{LigamentParams, MuscleParams};
use crate::model::Model;

/// One swept parameter: `factors[i]` scales `path` in trajectory `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    pub path: String,
    pub factors: Vec<f64>,
}

const LIGAMENT_FIELDS: &[&str] = &[
    "resting_length",
    "elastic_a",
    "elastic_b",
    "relaxation_g1",
    "relaxation_tau1",
    "max_force",
];

const MUSCLE_FIELDS: &[&str] = &[
    "max_isometric_force",
    "optimal_fiber_length",
    "tendon_slack_length",
    "pennation_at_optimal",
    "max_contraction_velocity",
    "activation_time_constant",
    "deactivation_time_constant",
    "tendon_strain_at_max_force",
    "passive_strain_at_max_force",
    "passive_shape",
];

fn ligament_field<'a>(p: &'a mut LigamentParams, field: &str) -> Option<&'a mut f64> {
    Some(match field {
        "resting_length" => &mut p.resting_length,
        "elastic_a" => &mut p.elastic_a,
        "elastic_b" => &mut p.elastic_b,
        "relaxation_g1" => &mut p.relaxation_g1,
        "relaxation_tau1" => &mut p.relaxation_tau1,
        "max_force" => &mut p.max_force,
        _ => return None,
    })
}

fn muscle_field<'a>(p: &'a mut MuscleParams, field: &str) -> Option<&'a mut f64> {
    Some(match field {
        "max_isometric_force" => &mut p.max_isometric_force,
        "optimal_fiber_length" => &mut p.optimal_fiber_length,
        "tendon_slack_length" => &mut p.tendon_slack_length,
        "pennation_at_optimal" | "pennation_at_optimal_deg" => &mut p.pennation_at_optimal,
        "max_contraction_velocity" => &mut p.max_contraction_velocity,
        "activation_time_constant" => &mut p.activation_time_constant,
        "deactivation_time_constant" => &mut p.deactivation_time_constant,
        "tendon_strain_at_max_force" => &mut p.tendon_strain_at_max_force,
        "passive_strain_at_max_force" => &mut p.passive_strain_at_max_force,
        "passive_shape" => &mut p.passive_shape,
        _ => return None,
    })
}

/// Glob match where `*` matches any (possibly empty) run of characters.
fn glob(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || !name.ends_with(last) || name.len() < first.len() + last.len() {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(k) => rest = &rest[k + mid.len()..],
            None => return false,
        }
    }
    true
}

/// Indices of the names matching `pattern`; an error (naming `path`) when none does.
fn matching<'a>(
    path: &str,
    kind: &str,
    pattern: &str,
    names: impl Iterator<Item = &'a str> + Clone,
) -> Result<Vec<usize>> {
    let idx: Vec<usize> = names
        .clone()
        .enumerate()
        .filter(|(_, n)| glob(pattern, n))
        .map(|(i, _)| i)
        .collect();
    if idx.is_empty() {
        let have: Vec<&str> = names.collect();
        return Err(AnkleError::input(
            path,
            format!("no {kind} matches \"{pattern}\" (have {})", have.join(", ")),
        ));
    }
    Ok(idx)
}

/// Scale one parameter path of `model` in place (see the module docs for the paths).
pub fn scale_in_place(model: &mut Model, path: &str, factor: f64) -> Result<()> {
    if !factor.is_finite() {
        return Err(AnkleError::input(
            path,
            format!("scale factor must be finite (got {factor})"),
        ));
    }
    let parts: Vec<&str> = path.split('.').collect();
    let invalid = |e: AnkleError| AnkleError::input(path, format!("scaled by {factor}: {e}"));
    match parts.as_slice() {
        ["gravity"] => {
            model.gravity *= factor;
            Ok(())
        }
        ["bodies", pattern, field] => {
            let names = ["talus", "foot"];
            let idx = matching(path, "body", pattern, names.iter().copied())?;
            if *field != "mass" && *field != "inertia" {
                return Err(AnkleError::input(
                    path,
                    format!("unknown body parameter \"{field}\" (have mass, inertia)"),
                ));
            }
            if factor <= 0.0 {
                return Err(AnkleError::input(
                    path,
                    format!("a body {field} must stay > 0 (factor {factor})"),
                ));
            }
            for i in idx {
                let body = if i == 0 {
                    &mut model.talus
                } else {
                    &mut model.foot
                };
                if *field == "mass" {
                    body.mass *= factor;
                } else {
                    body.inertia *= factor;
                }
            }
            Ok(())
        }
        ["ligaments", pattern, field] => {
            let idx = matching(
                path,
                "ligament",
                pattern,
                model.ligaments.iter().map(|l| l.name.as_str()),
            )?;
            for i in idx {
                let lig = &mut model.ligaments[i];
                let (name, p) = (&lig.name, &mut lig.params);
                let Some(v) = ligament_field(p, field) else {
                    return Err(AnkleError::input(
                        path,
                        format!(
                            "unknown ligament parameter \"{field}\" (have {})",
                            LIGAMENT_FIELDS.join(", ")
                        ),
                    ));
                };
                *v *= factor;
                p.validate(&format!("ligaments.{name}")).map_err(invalid)?;
            }
            Ok(())
        }
        ["muscles", pattern, field] => {
            let idx = matching(
                path,
                "muscle",
                pattern,
                model.muscles.iter().map(|m| m.name.as_str()),
            )?;
            for i in idx {
                let mus = &mut model.muscles[i];
                let (name, p) = (&mus.name, &mut mus.params);
                let Some(v) = muscle_field(p, field) else {
                    return Err(AnkleError::input(
                        path,
                        format!(
                            "unknown muscle parameter \"{field}\" (have {})",
                            MUSCLE_FIELDS.join(", ")
                        ),
                    ));
                };
                *v *= factor;
                p.validate(&format!("muscles.{name}")).map_err(invalid)?;
            }
            Ok(())
        }
        _ => Err(AnkleError::input(
            path,
            "unknown parameter path (expected gravity, bodies.<body>.<mass|inertia>, \
             ligaments.<name>.<field> or muscles.<name>.<field>; `*` matches any name)",
        )),
    }
}

/// A copy of `model` with `path` scaled by `factor`.
///
/// ```
/// # use ankle_core::{Model, variants::apply_scale};
/// let m = Model::default_model();
/// let stiff = apply_scale(&m, "ligaments.*.elastic_a", 2.0).unwrap();
/// assert_eq!(stiff.ligaments[0].params.elastic_a, 2.0 * m.ligaments[0].params.elastic_a);
/// assert!(apply_scale(&m, "ligaments.nope.elastic_a", 2.0).is_err());
/// ```
pub fn apply_scale(model: &Model, path: &str, factor: f64) -> Result<Model> {
    let mut m = model.clone();
    scale_in_place(&mut m, path, factor)?;
    Ok(m)
}

/// The model of trajectory `i`: every variant's factor applied in order.
pub fn apply_variants(model: &Model, variants: &[Variant], i: usize) -> Result<Model> {
    let mut m = model.clone();
    for v in variants {
        let f = *v.factors.get(i).ok_or_else(|| {
            AnkleError::input(
                v.path.as_str(),
                format!(
                    "has {} factors, no factor for trajectory {i}",
                    v.factors.len()
                ),
            )
        })?;
        scale_in_place(&mut m, &v.path, f)?;
    }
    Ok(m)
}

/// Check the paths and factors of `variants` for an `n`-trajectory batch (the paths resolve,
/// one finite factor per trajectory). Whether each scaled model is valid is checked per
/// trajectory when it runs.
pub fn check_variants(model: &Model, variants: &[Variant], n: usize) -> Result<()> {
    let mut probe = model.clone();
    for v in variants {
        scale_in_place(&mut probe, &v.path, 1.0)?;
        if v.factors.len() != n {
            return Err(AnkleError::input(
                format!("variants[\"{}\"]", v.path),
                format!("has {} factors for {n} trajectories", v.factors.len()),
            ));
        }
        if let Some(i) = v.factors.iter().position(|f| !f.is_finite()) {
            return Err(AnkleError::input(
                format!("variants[\"{}\"][{i}]", v.path),
                format!("not finite (got {})", v.factors[i]),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::Inputs;
    use crate::integrate::{Method, Stats};
    use crate::simulate::{simulate, SimulationOptions};

    #[test]
    fn glob_matches() {
        assert!(glob("*", "ATaFL"));
        assert!(glob("gas_*", "gas_med"));
        assert!(glob("*_med", "gas_med"));
        assert!(glob("g*s*d", "gas_med"));
        assert!(!glob("gas_*", "soleus"));
        assert!(!glob("ab*ba", "aba"));
        assert!(glob("soleus", "soleus"));
        assert!(!glob("sol", "soleus"));
    }

    #[test]
    fn scales_and_errors() {
        let m = Model::default_model();
        let s = apply_scale(&m, "ligaments.*.elastic_a", 3.0).unwrap();
        for (a, b) in s.ligaments.iter().zip(&m.ligaments) {
            assert_eq!(a.params.elastic_a, 3.0 * b.params.elastic_a);
        }
        let name = m.muscles[0].name.clone();
        let s = apply_scale(&m, &format!("muscles.{name}.max_isometric_force"), 0.5).unwrap();
        assert_eq!(
            s.muscles[0].params.max_isometric_force,
            0.5 * m.muscles[0].params.max_isometric_force
        );
        assert_eq!(s.muscles[1].params, m.muscles[1].params);
        let s = apply_scale(&m, "gravity", 0.0).unwrap();
        assert_eq!(s.gravity.norm(), 0.0);
        let s = apply_scale(&m, "bodies.*.mass", 2.0).unwrap();
        assert_eq!(s.foot.mass, 2.0 * m.foot.mass);
        assert_eq!(s.talus.mass, 2.0 * m.talus.mass);
        for bad in [
            "ligaments.nope.elastic_a",
            "ligaments.*.nope",
            "muscles.*.nope",
            "bodies.tibia.mass",
            "bodies.foot.volume",
            "nope",
            "ligaments.elastic_a",
        ] {
            match apply_scale(&m, bad, 1.0) {
                Err(AnkleError::Input { field, .. }) => assert_eq!(field, bad),
                other => panic!("{bad}: {other:?}"),
            }
        }
        // Scaled values are validated (g1 < 1, masses > 0, factors finite).
        assert!(apply_scale(&m, "ligaments.*.relaxation_g1", 1e6).is_err());
        assert!(apply_scale(&m, "bodies.foot.mass", -1.0).is_err());
        assert!(apply_scale(&m, "gravity", f64::NAN).is_err());
    }

    #[test]
    fn check_variants_counts_and_finiteness() {
        let m = Model::default_model();
        let v = |f: Vec<f64>| {
            vec![Variant {
                path: "gravity".into(),
                factors: f,
            }]
        };
        assert!(check_variants(&m, &v(vec![1.0, 2.0]), 2).is_ok());
        assert!(check_variants(&m, &v(vec![1.0]), 2).is_err());
        assert!(check_variants(&m, &v(vec![1.0, f64::NAN]), 2).is_err());
    }

    #[test]
    fn batch_equals_serial_and_isolates_failures() {
        let m = Model::default_model();
        let times: Vec<f64> = (0..11).map(|k| 0.01 * k as f64).collect();
        let factors = vec![1.0, 2.0, 1e6, 0.5];
        let variants = vec![Variant {
            path: "ligaments.*.relaxation_g1".into(),
            factors: factors.clone(),
        }];
        let options = SimulationOptions {
            method: Method::Rk45,
            ..SimulationOptions::default()
        };
        let job = ForwardBatch {
            model: &m,
            variants: &variants,
            times: &times,
            excitation: Table::None,
            moment: Table::Shared(&[]),
            q0: Table::None,
            options: options.clone(),
        };
        let n = factors.len();
        let mut data = vec![0.0; n * job.stride()];
        let out = job.run(n, Some(2), &mut data).unwrap();
        assert!(out[2].is_err());
        assert!(data[2 * job.stride()..3 * job.stride()]
            .iter()
            .all(|v| v.is_nan()));
        for i in [0, 1, 3] {
            let mi = apply_scale(&m, "ligaments.*.relaxation_g1", factors[i]).unwrap();
            let inputs = Inputs {
                times: times.clone(),
                n_muscles: mi.n_muscles(),
                excitation: vec![],
                moment: vec![],
            };
            let r = simulate(&mi, &inputs, &times, &options).unwrap();
            assert_eq!(&data[i * job.stride()..(i + 1) * job.stride()], &r.data[..]);
            assert_eq!(out[i].as_ref().unwrap().1, r.final_state);
        }
    }

    #[test]
    fn panics_become_trajectory_errors() {
        let mut data = vec![0.0; 4 * 2];
        let out = run_batch_into(4, 2, &mut data, Some(2), |i, s| {
            if i == 1 {
                panic!("boom");
            }
            s.fill(i as f64);
            Ok((Stats::default(), vec![]))
        })
        .unwrap();
        assert!(matches!(&out[1], Err(TrajectoryError::Panicked(m)) if m == "boom"));
        assert!(out[0].is_ok() && out[2].is_ok() && out[3].is_ok());
        assert_eq!(data[6], 3.0);
        assert!(data[2].is_nan() && data[3].is_nan());
    }

    /// Trajectory 2 cancels the batch: on one thread (left to right) exactly 0-2 run; on two
    /// (where how many others had started depends on timing), each trajectory either ran and
    /// counts as finished or was skipped with a NaN slice.
    #[test]
    fn a_cancelled_batch_skips_what_has_not_started() {
        let n = 40;
        for threads in [1, 2] {
            let progress = BatchProgress::default();
            let mut data = vec![0.0; n * 2];
            let out = run_batch_watched(n, 2, &mut data, Some(threads), &progress, |i, s| {
                if i == 2 {
                    progress.cancel();
                }
                s.fill(i as f64);
                Ok((Stats::default(), vec![]))
            })
            .unwrap();
            assert!(progress.is_cancelled());
            let ran: Vec<usize> = (0..n).filter(|&i| out[i].is_ok()).collect();
            assert_eq!(progress.finished(), ran.len());
            assert!(ran.contains(&2));
            for (i, o) in out.iter().enumerate() {
                let slice = &data[2 * i..2 * i + 2];
                match o {
                    Ok(_) => assert_eq!(slice, [i as f64; 2]),
                    Err(e) => {
                        assert_eq!(e, &TrajectoryError::Cancelled);
                        assert!(slice.iter().all(|v| v.is_nan()));
                    }
                }
            }
            if threads == 1 {
                assert_eq!(ran, [0, 1, 2]);
            }
        }
    }

    /// A running trajectory stopped by the batch's flag is `Cancelled`, not a failure; the
    /// same error without a cancelled batch stays a failure.
    #[test]
    fn a_trajectory_stopped_by_the_batch_flag_is_cancelled() {
        let stopped = || {
            Err(AnkleError::Integration {
                time: 0.5,
                state: vec![],
                reason: crate::error::IntegrationFailure::Cancelled,
            })
        };
        let progress = BatchProgress::default();
        let mut data = vec![0.0; 2];
        let out = run_batch_watched(2, 1, &mut data, Some(1), &progress, |i, _| match i {
            0 => Ok((Stats::default(), vec![])),
            _ => stopped(),
        })
        .unwrap();
        assert!(matches!(&out[1], Err(TrajectoryError::Failed(_))));
        let cancelled = BatchProgress::default();
        let out = run_batch_watched(1, 1, &mut data[..1], Some(1), &cancelled, |_, _| {
            cancelled.cancel();
            stopped()
        })
        .unwrap();
        assert_eq!(out[0], Err(TrajectoryError::Cancelled));
        assert!(data[0].is_nan());
    }

    /// A forward batch cancelled before it starts runs nothing.
    #[test]
    fn a_batch_job_given_a_raised_flag_runs_nothing() {
        let m = Model::default_model();
        let times = [0.0, 0.1];
        let job = ForwardBatch {
            model: &m,
            variants: &[],
            times: &times,
            excitation: Table::None,
            moment: Table::None,
            q0: Table::None,
            options: SimulationOptions::default(),
        };
        let progress = BatchProgress::default();
        progress.cancel();
        let mut data = vec![0.0; 3 * job.stride()];
        let out = job.run_watched(3, Some(1), &progress, &mut data).unwrap();
        assert!(out.iter().all(|o| o == &Err(TrajectoryError::Cancelled)));
        assert_eq!(progress.finished(), 0);
    }

    #[test]
    fn progress_counts_every_finished_trajectory_failed_or_not() {
        let progress = BatchProgress::default();
        let mut data = vec![0.0; 5];
        let out = run_batch_watched(5, 1, &mut data, None, &progress, |i, _| {
            if i == 3 {
                return Err(AnkleError::input("x", "bad"));
            }
            Ok((Stats::default(), vec![]))
        })
        .unwrap();
        assert_eq!(progress.finished(), 5);
        assert!(!progress.is_cancelled());
        assert_eq!(out.iter().filter(|o| o.is_err()).count(), 1);
    }
}
