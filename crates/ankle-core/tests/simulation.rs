//! Simulations of the ankle model: method agreement, rest states, energy, prescribed motion.

mod common;

use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{
    equilibrium_angles, prescribe, rest_state, simulate, CancelFlag, InitialState, Motion,
    RowCount, SimulationOptions,
};
use ankle_core::system::{AnkleSystem, StateLayout};
use ankle_core::{AnkleError, IntegrationFailure, Model};
use common::*;

fn opts(method: Method, rtol: f64, atol: f64, initial: InitialState) -> SimulationOptions {
    SimulationOptions {
        method,
        integrator: Options {
            rtol,
            atol,
            ..Options::default()
        },
        initial,
        ..SimulationOptions::default()
    }
}

fn times(t_end: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| t_end * k as f64 / n as f64).collect()
}

fn ta_excitation(m: &Model, u: f64) -> Vec<f64> {
    let mut e = vec![0.0; m.n_muscles()];
    e[m.muscle_index("tib_ant").unwrap()] = u;
    e
}

#[test]
fn both_methods_agree_at_tight_tolerance() {
    let m = model();
    let inputs = Inputs {
        times: vec![0.0, 0.2, 0.5],
        n_muscles: m.n_muscles(),
        excitation: [
            vec![0.0; m.n_muscles()],
            ta_excitation(m, 0.5),
            ta_excitation(m, 0.5),
        ]
        .concat(),
        moment: vec![0.0, 0.0, 0.0, 2.0, 1.0, 0.0, 2.0, 1.0, 0.0],
    };
    let t = times(0.5, 50);
    let init = InitialState::Equilibrium {
        q: Some([0.0, 0.0]),
    };
    // Tolerances a hair apart give other step sequences and kink stops: at 0.95e-8 a stop
    // ending just short of a crossing once hid the next kinks and cost 1.5e-7.
    for rtol in [0.95e-8, 1e-8, 1.05e-8] {
        let a = simulate(
            m,
            &inputs,
            &t,
            &opts(Method::Implicit, rtol, 1e-10, init.clone()),
        )
        .unwrap();
        let b = simulate(
            m,
            &inputs,
            &t,
            &opts(Method::Rk45, rtol, 1e-10, init.clone()),
        )
        .unwrap();
        let mut worst = 0.0f64;
        for name in ["qa", "qs"] {
            let (x, y) = (a.column(name).unwrap(), b.column(name).unwrap());
            for k in 0..x.len() {
                let scale = 1.0 + x[k].abs();
                worst = worst.max((x[k] - y[k]).abs() / scale);
            }
        }
        eprintln!(
            "rtol {rtol:e}: implicit vs rk45 worst relative difference {worst:.3e}; stats {:?} / {:?}",
            a.stats, b.stats
        );
        assert!(
            worst < 10.0 * rtol,
            "rtol {rtol:e}: methods differ by {worst:.3e}"
        );
        // The foot moved: this was not a trivial run.
        assert!(a.column("qa").unwrap().last().unwrap().abs() > 0.05);
    }
}

#[test]
fn rest_state_found_by_the_initialiser_stays_put() {
    let m = model();
    let inputs = Inputs::constant(&ta_excitation(m, 0.2), [1.0, 0.5, 0.0]);
    let q = equilibrium_angles(m, &inputs, 0.0, [0.0, 0.0]).unwrap();
    let x0 = rest_state(m, &inputs, 0.0, q).unwrap();
    let mut sys = AnkleSystem::new(m, &inputs);
    let mut dx = vec![0.0; x0.len()];
    sys.evaluate(0.0, &x0, Some(&mut dx));
    let worst = dx.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(
        worst < 1e-6,
        "derivative at the static equilibrium: {worst:.3e}"
    );
    let t = times(1.0, 10);
    let r = simulate(
        m,
        &inputs,
        &t,
        &opts(
            Method::Implicit,
            1e-8,
            1e-10,
            InitialState::Given(x0.clone()),
        ),
    )
    .unwrap();
    let drift = (r.final_state[0] - q[0])
        .abs()
        .max((r.final_state[1] - q[1]).abs());
    assert!(drift < 1e-6, "drifted {drift:.3e} rad from equilibrium");
}

#[test]
fn passive_release_settles_and_never_produces_nan() {
    let m = model();
    let inputs = Inputs::none(m.n_muscles());
    let t = times(2.0, 40);
    for method in [Method::Implicit, Method::Rk45] {
        let r = simulate(
            m,
            &inputs,
            &t,
            &opts(
                method,
                1e-6,
                1e-8,
                InitialState::Equilibrium {
                    q: Some([deg(-30.0), 0.0]),
                },
            ),
        )
        .unwrap();
        assert!(r.data.iter().all(|v| v.is_finite()));
        let qd = r.column("qa_dot").unwrap();
        assert!(
            qd.last().unwrap().abs() < 0.05,
            "{method}: still moving at 2 s"
        );
        let lay = StateLayout::of(m);
        assert_eq!(r.final_state.len(), lay.dim());
        // Tension-only, capped ligaments.
        for l in &m.ligaments {
            let f = r.column(&format!("{}.force", l.name)).unwrap();
            assert!(f.iter().all(|v| (0.0..=l.params.max_force).contains(v)));
        }
    }
}

/// With no inputs, no gravity, zero activation and purely elastic ligaments, the total
/// mechanical energy (kinetic + elastic energy stored in ligaments, tendons and passive fibres)
/// never increases: the only other thing acting is the passive fibre damping.
#[test]
fn mechanical_energy_never_increases_without_inputs() {
    let mut m = model().clone();
    m.gravity = nalgebra::Vector3::zeros();
    for l in &mut m.ligaments {
        l.params.relaxation_g1 = 0.0;
    }
    let inputs = Inputs::none(m.n_muscles());
    let t = times(0.5, 100);
    let r = simulate(
        &m,
        &inputs,
        &t,
        &opts(
            Method::Rk45,
            1e-10,
            1e-12,
            InitialState::Equilibrium {
                q: Some([deg(15.0), deg(10.0)]),
            },
        ),
    )
    .unwrap();
    // Elastic energy of a force law, integrated from its slack point (Simpson, fine grid).
    fn integral(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        if b <= a {
            return 0.0;
        }
        let n = 400;
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for k in 1..n {
            s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }
    let lay = StateLayout::of(&m);
    let mut sys = AnkleSystem::new(&m, &inputs);
    let w = r.columns.len();
    let mut energies = vec![];
    for k in 0..r.n_times {
        let row = &r.data[k * w..(k + 1) * w];
        let mut x = vec![0.0; lay.dim()];
        x[..4].copy_from_slice(&row[1..5]);
        for j in 0..lay.n_muscles {
            x[lay.fiber(j)] = r
                .column(&format!("{}.fiber_length", m.muscles[j].name))
                .unwrap()[k];
        }
        sys.evaluate(row[0], &x, None);
        let e = &sys.eval;
        let qd = nalgebra::Vector2::new(x[2], x[3]);
        let mut energy = 0.5 * qd.dot(&(e.mass_matrix * qd));
        for (i, l) in m.ligaments.iter().enumerate() {
            let p = &l.params;
            energy += integral(
                |len| p.elastic_force(len),
                p.resting_length,
                e.ligament_paths()[i].length,
            );
        }
        for (j, mu) in m.muscles.iter().enumerate() {
            let p = &mu.params;
            let st = &e.muscles[j];
            energy += integral(
                |lt| {
                    p.max_isometric_force
                        * m.curves.tendon_force_strain(
                            (lt - p.tendon_slack_length) / p.tendon_slack_length,
                            p.tendon_strain_at_max_force,
                        )
                },
                p.tendon_slack_length,
                st.tendon_length,
            );
            energy += integral(
                |l| {
                    p.max_isometric_force
                        * m.curves.passive_force_length(
                            l / p.optimal_fiber_length,
                            p.passive_shape,
                            p.passive_strain_at_max_force,
                        )
                },
                p.optimal_fiber_length,
                st.fiber_length,
            );
        }
        energies.push(energy);
    }
    let e0 = energies[0];
    assert!(
        e0 > 1e-3,
        "the run must start with stored energy (got {e0})"
    );
    for k in 1..energies.len() {
        assert!(
            energies[k] <= energies[k - 1] + 1e-7 * e0,
            "energy rose at t = {}: {} -> {}",
            t[k],
            energies[k - 1],
            energies[k]
        );
    }
    assert!(
        energies.last().unwrap() < &(0.99 * e0),
        "damping dissipates energy"
    );
}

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
fn structured_jacobian_matches_full_finite_differences() {
    use ankle_core::integrate::OdeSystem;
    let m = model();
    let inputs = Inputs::constant(&ta_excitation(m, 0.4), [1.0, 0.0, 0.0]);
    let mut x = rest_state(m, &inputs, 0.0, [deg(10.0), deg(5.0)]).unwrap();
    let lay = StateLayout::of(m);
    x[2] = 0.4;
    x[3] = -0.3;
    for i in 0..lay.n_ligaments {
        x[lay.ligament(i)] = 1e-4 * (i as f64 - 5.0);
    }
    for j in 0..lay.n_muscles {
        x[lay.fiber(j)] *= 1.02;
        x[lay.activation(j)] = 0.3;
    }
    let n = lay.dim();
    let mut sys = AnkleSystem::new(m, &inputs);
    let mut f = vec![0.0; n];
    sys.rhs(0.0, &x, &mut f);
    let mut jac = nalgebra::DMatrix::zeros(n, n);
    assert!(sys.jacobian(0.0, &x, &f, &mut jac));
    let mut worst = 0.0f64;
    for c in 0..n {
        let h = 1e-6 * x[c].abs().max(1e-3);
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[c] += h;
        xm[c] -= h;
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        sys.rhs(0.0, &xp, &mut fp);
        sys.rhs(0.0, &xm, &mut fm);
        for r in 0..n {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let scale = 1.0 + fd.abs().max(jac[(r, c)].abs());
            worst = worst.max((fd - jac[(r, c)]).abs() / scale);
        }
    }
    assert!(
        worst < 1e-4,
        "structured Jacobian differs from finite differences by {worst:.3e}"
    );
}

/// The integrator's Jacobian is written without clearing the matrix: the entries written must
/// be the same at every state (then the rest stays as the integration's first zeroing left
/// it), lie inside the declared structure (the bordered LU reads only those), and be the
/// cleared form's values.
#[test]
fn structured_jacobian_writes_the_same_entries_inside_its_structure() {
    use ankle_core::integrate::OdeSystem;
    let m = model();
    let inputs = Inputs::constant(&ta_excitation(m, 0.4), [1.0, 0.0, 0.0]);
    let lay = StateLayout::of(m);
    let n = lay.dim();
    let mut sys = AnkleSystem::new(m, &inputs);
    let s = sys.structure().unwrap();
    let inside = |r: usize, c: usize| {
        s.border.contains(&r)
            || s.border.contains(&c)
            || s.blocks.iter().any(|b| b.contains(&r) && b.contains(&c))
    };
    let mut written = None;
    for (k, q) in [[0.0, 0.0], [deg(-20.0), deg(8.0)], [deg(15.0), deg(-6.0)]]
        .into_iter()
        .enumerate()
    {
        let mut x = rest_state(m, &inputs, 0.0, q).unwrap();
        (x[2], x[3]) = (0.3 * k as f64, -0.2);
        let mut f = vec![0.0; n];
        sys.rhs(0.0, &x, &mut f);
        let mut jac = nalgebra::DMatrix::from_element(n, n, f64::NAN);
        assert!(sys.jacobian(0.0, &x, &f, &mut jac));
        let mut cleared = nalgebra::DMatrix::from_element(n, n, f64::NAN);
        sys.structured_jacobian(0.0, &x, Some(&f), &mut cleared);
        let mask: Vec<bool> = jac.iter().map(|v| !v.is_nan()).collect();
        for r in 0..n {
            for c in 0..n {
                if mask[r + c * n] {
                    assert!(
                        inside(r, c),
                        "entry ({r}, {c}) written outside the structure"
                    );
                    assert_eq!(jac[(r, c)].to_bits(), cleared[(r, c)].to_bits());
                } else {
                    assert_eq!(cleared[(r, c)], 0.0, "({r}, {c}) not written but not zero");
                }
            }
        }
        assert_eq!(
            *written.get_or_insert_with(|| mask.clone()),
            mask,
            "state {k}"
        );
    }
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

/// An equilibrium start is smooth for the integrator: the unloaded slack muscles start off
/// their tendon's slack kink, so Radau's Newton iteration never fails at rest and the joints
/// stay still far below the tolerance (on the kink, round-off decided between 8 steps and
/// 22 with 8 Newton failures and a joint-velocity drift of 1e-8 rad/s).
#[test]
fn equilibrium_start_is_smooth_for_the_implicit_solver() {
    let m = model();
    let inputs = Inputs::none(m.n_muscles());
    let o = opts(
        Method::Implicit,
        1e-6,
        1e-8,
        InitialState::Equilibrium { q: None },
    );
    let r = simulate(m, &inputs, &times(0.5, 10), &o).unwrap();
    assert_eq!(r.stats.newton_failures, 0, "{:?}", r.stats);
    for name in ["qa_dot", "qs_dot"] {
        let worst = r
            .column(name)
            .unwrap()
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(worst < 1e-11, "{name} drifts to {worst:e}");
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Radau's side-by-side stage evaluation is bit for bit three single evaluations, and
    /// leaves the last stage cached as a single evaluation would; with constant inputs (sampled
    /// once) and with a table whose stages fall on a ramp and past its end.
    #[test]
    fn stage_evaluations_are_three_single_ones(
        (qa, qs) in joint_angles(),
        (wa, ws) in joint_rates(),
        spread in -0.05f64..0.05,
        fiber in 0.97f64..1.03,
        varying in proptest::bool::ANY,
    ) {
        use ankle_core::integrate::OdeSystem;
        let m = model();
        let inputs = if varying {
            Inputs {
                times: vec![0.0, 0.025],
                n_muscles: m.n_muscles(),
                excitation: [ta_excitation(m, 0.1), ta_excitation(m, 0.7)].concat(),
                moment: vec![0.0, 0.0, 0.0, 2.0, -1.5, 0.4],
            }
        } else {
            Inputs::constant(&ta_excitation(m, 0.4), [0.5, -1.0, 0.2])
        };
        let lay = StateLayout::of(m);
        let base = rest_state(m, &inputs, 0.0, [qa, qs]).unwrap();
        let states: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                let mut x = base.clone();
                let f = k as f64;
                x[0] += spread * f;
                x[1] -= 0.5 * spread * f;
                x[2] = wa * (1.0 + 0.1 * f);
                x[3] = ws;
                x[lay.fiber(0)] *= fiber;
                x[lay.activation(1)] = 0.3 + 0.1 * f;
                x
            })
            .collect();
        let t = [0.01, 0.02, 0.03];
        let mut sys = AnkleSystem::new(m, &inputs);
        let n = base.len();
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        sys.rhs_stages(t, [&states[0], &states[1], &states[2]], [&mut a, &mut b, &mut c]);
        let mut cached = vec![0.0; n];
        sys.rhs(t[2], &states[2], &mut cached);
        let mut fresh = AnkleSystem::new(m, &inputs);
        for (k, got) in [&a, &b, &c, &cached].into_iter().enumerate() {
            let mut want = vec![0.0; n];
            fresh.rhs(t[k.min(2)], &states[k.min(2)], &mut want);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            proptest::prop_assert_eq!(bits(got), bits(&want), "stage {}", k);
            // Inputs sampled at the stage's time, held: the same inputs as the table's there.
            let (mut u, mut moment) = (vec![0.0; m.n_muscles()], [0.0; 3]);
            inputs.sample(t[k.min(2)], &mut u, &mut moment);
            let held = Inputs::constant(&u, moment);
            let mut want_held = vec![0.0; n];
            AnkleSystem::new(m, &held).rhs(t[k.min(2)], &states[k.min(2)], &mut want_held);
            proptest::prop_assert_eq!(bits(got), bits(&want_held), "stage {} (held inputs)", k);
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// An output row from the row-only evaluation is bit for bit the row of a complete one
    /// (also with a fibre held at its minimum length, and for Thelen2003 muscles), and the
    /// system evaluates the same state afresh afterwards (nothing stale is reused).
    #[test]
    fn row_evaluation_fills_the_complete_row(
        (qa, qs) in joint_angles(),
        (wa, ws) in joint_rates(),
        fiber in 0.95f64..1.05,
        held in proptest::bool::ANY,
        osim in proptest::bool::ANY,
    ) {
        use ankle_core::integrate::OdeSystem;
        use ankle_core::output::{column_count, fill_row, Mode};
        let m = if osim { osim_model() } else { model() };
        let inputs = Inputs::constant(&ta_excitation(m, 0.4), [0.5, -1.0, 0.2]);
        let lay = StateLayout::of(m);
        let mut x = rest_state(m, &inputs, 0.0, [qa, qs]).unwrap();
        (x[2], x[3]) = (wa, ws);
        x[lay.fiber(0)] *= fiber;
        if held {
            x[lay.fiber(1)] = 0.0;
        }
        let a = &x[lay.activation(0)..lay.activation(0) + lay.n_muscles];
        let width = column_count(m, Mode::Forward);
        let (mut want, mut got) = (vec![0.0; width], vec![0.0; width]);
        let mut complete = AnkleSystem::new(m, &inputs);
        complete.evaluate(0.1, &x, None);
        fill_row(m, &complete.eval, 0.1, &x, a, None, &mut want);
        let mut sys = AnkleSystem::new(m, &inputs);
        let mut before = vec![0.0; x.len()];
        sys.rhs(0.1, &x, &mut before);
        sys.evaluate_row(&x);
        fill_row(m, &sys.eval, 0.1, &x, a, None, &mut got);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        proptest::prop_assert_eq!(bits(&got), bits(&want));
        let mut after = vec![0.0; x.len()];
        sys.rhs(0.1, &x, &mut after);
        proptest::prop_assert_eq!(bits(&after), bits(&before));
    }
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
