//! Global error of both integrators at tight tolerance, rtol 1e-8 nudged by up to ±5 %
//! (other step sequences and kink stops), against a Radau run at 1e-12 (checked against an
//! RK45 run at 1e-12: "references differ"), on the
//! case of `tests/simulation.rs::both_methods_agree_at_tight_tolerance`:
//! `cargo run --release -p ankle-core --example tight_probe`. Prints (largest relative
//! error in qa, qs; its output index) per run.
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{simulate, InitialState, SimulationOptions};
use ankle_core::Model;
fn main() {
    let m = Model::default_model();
    let nm = m.n_muscles();
    let mut ta = vec![0.0; nm];
    ta[m.muscle_index("tib_ant").unwrap()] = 0.5;
    let inputs = Inputs {
        times: vec![0.0, 0.2, 0.5],
        n_muscles: nm,
        excitation: [vec![0.0; nm], ta.clone(), ta].concat(),
        moment: vec![0.0, 0.0, 0.0, 2.0, 1.0, 0.0, 2.0, 1.0, 0.0],
    };
    let t: Vec<f64> = (0..=50).map(|k| 0.5 * k as f64 / 50.0).collect();
    let run = |method, rtol: f64, atol: f64| {
        let o = SimulationOptions {
            method,
            integrator: Options {
                rtol,
                atol,
                ..Options::default()
            },
            initial: InitialState::Equilibrium {
                q: Some([0.0, 0.0]),
            },
            ..SimulationOptions::default()
        };
        simulate(&m, &inputs, &t, &o).unwrap()
    };
    let reference = run(Method::Implicit, 1e-12, 1e-14);
    let rk_ref = run(Method::Rk45, 1e-12, 1e-14);
    let err = |r: &ankle_core::simulate::SimulationResult,
               re: &ankle_core::simulate::SimulationResult| {
        let mut worst = (0.0f64, 0usize);
        for name in ["qa", "qs"] {
            let (x, y) = (r.column(name).unwrap(), re.column(name).unwrap());
            for k in 0..x.len() {
                let e = (x[k] - y[k]).abs() / (1.0 + y[k].abs());
                if e > worst.0 {
                    worst = (e, k);
                }
            }
        }
        worst
    };
    println!("references differ {:?}", err(&reference, &rk_ref));
    for f in [
        1.0, 0.999, 0.998, 0.997, 1.001, 1.002, 1.003, 0.99, 1.01, 0.95, 1.05,
    ] {
        let rtol = 1e-8 * f;
        let a = run(Method::Implicit, rtol, 1e-10);
        let b = run(Method::Rk45, rtol, 1e-10);
        println!(
            "rtol {rtol:.4e}: implicit err {:?} steps {} rej {} | rk45 err {:?} | diff {:?}",
            err(&a, &reference),
            a.stats.steps,
            a.stats.rejected,
            err(&b, &reference),
            err(&a, &b)
        );
    }
}
