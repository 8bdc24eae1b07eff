//! Runs through the public API: prescribed motion, errors naming the field, batches equal to
//! serial runs, input knots, a raised cancel flag and the row count.

use ankle_core::inputs::Inputs;
use ankle_core::integrate::Method;
use ankle_core::simulate::{
    prescribe, simulate, CancelFlag, InitialState, Motion, RowCount, SimulationOptions,
};
use ankle_core::{AnkleError, IntegrationFailure, Model};

use crate::common::*;
use crate::{opts, ta_excitation, times};

#[test]
fn prescribed_motion_reports_the_moments_it_needs() {
    // Without gravity, so the required torque balances the elements alone.
    let mut m0 = model().clone();
    m0.gravity = nalgebra::Vector3::zeros();
    let m = &m0;
    let tt = times(2.0, 20);
    let motion = Motion {
        qa: tt.iter().map(|t| deg(15.0) * t / 2.0).collect(),
        qs: vec![0.0; tt.len()],
        times: tt.clone(),
    };
    let inputs = Inputs::none(m.n_muscles());
    let r = prescribe(m, &motion, &inputs, &tt, &SimulationOptions::default()).unwrap();
    let mx = r.column("required_moment_x").unwrap();
    let ta = r.column("required_torque_ankle").unwrap();
    // Holding the foot dorsiflexed against passive tissue takes a dorsiflexing moment.
    assert!(
        *mx.last().unwrap() > 0.0 && *ta.last().unwrap() > 0.0,
        "{mx:?}"
    );
    // The required torque balances the element torque quasi-statically (slow motion).
    let et = r.column("element_torque_ankle").unwrap();
    let k = tt.len() - 1;
    assert!(
        (ta[k] + et[k]).abs() < 0.5,
        "required {} vs elements {}",
        ta[k],
        et[k]
    );
    // Same answer through Euler angles and inverse kinematics.
    let euler: Vec<[f64; 3]> = tt
        .iter()
        .enumerate()
        .map(|(i, _)| ankle_core::kinematics::euler_xyz(m, motion.qa[i], 0.0))
        .collect();
    let (motion2, residual) = Motion::from_euler(m, &tt, &euler).unwrap();
    assert!(residual < 1e-9);
    let r2 = prescribe(m, &motion2, &inputs, &tt, &SimulationOptions::default()).unwrap();
    let mx2 = r2.column("required_moment_x").unwrap();
    for i in 0..mx.len() {
        assert!((mx[i] - mx2[i]).abs() < 1e-6);
    }
}

#[test]
fn bad_inputs_give_errors_naming_the_field() {
    let m = model();
    let t = times(0.1, 2);
    let mut inputs = Inputs::constant(&ta_excitation(m, 0.5), [0.0; 3]);
    inputs.excitation[3] = 1.5;
    let err = simulate(m, &inputs, &t, &SimulationOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("excitation[0, 3]"), "{err}");
    let err = simulate(
        m,
        &Inputs::none(m.n_muscles()),
        &[0.0, 0.2, 0.1],
        &SimulationOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("t_out[2]"), "{err}");
    let bad = opts(
        Method::Implicit,
        -1.0,
        1e-8,
        InitialState::Equilibrium { q: None },
    );
    let err = simulate(m, &Inputs::none(m.n_muscles()), &t, &bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("rtol"), "{err}");
    let err = simulate(
        m,
        &Inputs::none(m.n_muscles()),
        &t,
        &opts(
            Method::Implicit,
            1e-6,
            1e-8,
            InitialState::Given(vec![0.0; 3]),
        ),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("initial_state"), "{err}");
}

#[test]
fn batch_equals_serial_bit_for_bit_for_any_thread_count() {
    let m = model();
    let t = times(0.3, 6);
    let jobs: Vec<Inputs> = (0..6)
        .map(|k| {
            Inputs::constant(
                &ta_excitation(m, 0.1 * k as f64),
                [0.5 * k as f64, 0.0, 0.0],
            )
        })
        .collect();
    let o = SimulationOptions::default();
    let serial: Vec<_> = jobs
        .iter()
        .map(|j| simulate(m, j, &t, &o).unwrap())
        .collect();
    for threads in [Some(1), Some(2), None] {
        let batch = ankle_core::batch::simulate_batch(m, &jobs, &t, &o, threads).unwrap();
        for (a, b) in serial.iter().zip(batch) {
            let b = b.unwrap();
            assert_eq!(a.data, b.data, "threads {threads:?}");
            assert_eq!(a.stats, b.stats);
        }
    }
    // A failing trajectory reports its own error and loses no other result.
    let mut bad = jobs.clone();
    bad[2].excitation[0] = f64::NAN;
    let out = ankle_core::batch::simulate_batch(m, &bad, &t, &o, Some(2)).unwrap();
    assert!(out[2].is_err() && out.iter().enumerate().all(|(i, r)| i == 2 || r.is_ok()));
}

#[test]
fn knots_are_only_where_inputs_bend() {
    let m = model();
    let nm = m.n_muscles();
    // Constant excitation sampled at many times: no kink at all.
    let t = times(1.0, 10);
    let flat = Inputs {
        times: t.clone(),
        n_muscles: nm,
        excitation: (0..t.len()).flat_map(|_| ta_excitation(m, 0.3)).collect(),
        moment: vec![],
    };
    assert!(flat.knots().is_empty());
    // A step-like ramp bends at 0.2 and 0.3 only.
    let ramp = Inputs {
        times: t.clone(),
        n_muscles: nm,
        excitation: vec![],
        moment: t
            .iter()
            .flat_map(|&s| [((s - 0.2) / 0.1).clamp(0.0, 1.0) * 5.0, 0.0, 0.0])
            .collect(),
    };
    let k = ramp.knots();
    assert_eq!(k.len(), 2, "{k:?}");
    assert!((k[0] - 0.2).abs() < 1e-12 && (k[1] - 0.3).abs() < 1e-12);
}

#[test]
fn a_raised_cancel_flag_stops_forward_and_prescribed_runs() {
    let m = Model::default_model();
    let t = times(1.0, 11);
    let inputs = Inputs::constant(&ta_excitation(&m, 0.5), [0.0; 3]);
    let motion = Motion {
        times: t.clone(),
        qa: t.iter().map(|s| 0.2 * s).collect(),
        qs: vec![0.0; t.len()],
    };
    for method in [Method::Rk45, Method::Implicit] {
        let cancel = CancelFlag::new();
        let o = SimulationOptions {
            cancel: cancel.clone(),
            ..opts(method, 1e-6, 1e-8, InitialState::Equilibrium { q: None })
        };
        assert!(
            simulate(&m, &inputs, &t, &o).is_ok(),
            "an unraised flag changes nothing"
        );
        cancel.cancel();
        let forward = simulate(&m, &inputs, &t, &o).unwrap_err();
        let prescribed = prescribe(&m, &motion, &inputs, &t, &o).unwrap_err();
        for e in [forward, prescribed] {
            assert!(
                matches!(
                    e,
                    AnkleError::Integration {
                        reason: IntegrationFailure::Cancelled,
                        time: 0.0,
                        ..
                    }
                ),
                "{method}: {e:?}"
            );
        }
    }
}

/// Another thread reading a run's row count sees it rise one row at a time to the number of
/// output times, in forward and prescribed runs alike, without changing a result bit.
#[test]
fn the_row_count_follows_a_running_simulation() {
    let m = Model::default_model();
    let t = times(2.0, 400);
    let inputs = Inputs::constant(&ta_excitation(&m, 0.5), [0.0; 3]);
    let motion = Motion {
        times: t.clone(),
        qa: t.iter().map(|s| 0.2 * (3.0 * s).sin()).collect(),
        qs: t.iter().map(|s| 0.1 * (2.0 * s).sin()).collect(),
    };
    let plain = opts(
        Method::Implicit,
        1e-8,
        1e-10,
        InitialState::Equilibrium { q: None },
    );
    assert_eq!(plain.rows.get(), 0, "the default counts nothing");
    for prescribed in [false, true] {
        let run = |o: &SimulationOptions| {
            if prescribed {
                prescribe(&m, &motion, &inputs, &t, o).unwrap()
            } else {
                simulate(&m, &inputs, &t, o).unwrap()
            }
        };
        let counted = SimulationOptions {
            rows: RowCount::new(),
            ..plain.clone()
        };
        let mut seen = vec![];
        let result = std::thread::scope(|s| {
            let worker = s.spawn(|| run(&counted));
            while !worker.is_finished() {
                seen.push(counted.rows.get());
            }
            worker.join().unwrap()
        });
        assert!(seen.windows(2).all(|w| w[0] <= w[1]), "never goes back");
        assert!(seen.iter().all(|&k| k <= t.len()));
        assert_eq!(counted.rows.get(), t.len(), "prescribed {prescribed}");
        assert_eq!(result, run(&plain), "counting changes no result");
    }
}
