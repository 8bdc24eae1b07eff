//! What a simulation costs besides integrating: medians over 2000 calls of one simulated
//! second of case (b) (the criterion setting) and of the same call with a single output time
//! (set-up only), with the rest state found from given angles, given outright, or by the
//! free equilibrium initialiser: `cargo run --release -p ankle-core --example setup_cost`.
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{simulate, InitialState, SimulationOptions};
use ankle_core::Model;
use std::time::Instant;
fn main() {
    let m = Model::default_model();
    let mut u = vec![0.0; m.n_muscles()];
    u[m.muscle_index("tib_ant").unwrap()] = 0.5;
    let inp = Inputs::constant(&u, [0.0; 3]);
    let o = SimulationOptions {
        method: Method::Implicit,
        integrator: Options {
            rtol: 1e-5,
            atol: 1e-5,
            ..Default::default()
        },
        initial: InitialState::Equilibrium {
            q: Some([0.0, 0.0]),
        },
        ..SimulationOptions::default()
    };
    let full: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let tiny = vec![0.0];
    let two = vec![0.0, 1.0];
    let given = SimulationOptions {
        initial: InitialState::Given(simulate(&m, &inp, &tiny, &o).unwrap().final_state),
        ..o.clone()
    };
    let free = SimulationOptions {
        initial: InitialState::Equilibrium { q: None },
        ..o.clone()
    };
    for (name, t, oo) in [
        ("full", &full, &o),
        ("setup t=[0]", &tiny, &o),
        ("two outputs", &two, &o),
        ("full, given x0", &full, &given),
        ("given t=[0]", &tiny, &given),
        ("q None t=[0]", &tiny, &free),
    ] {
        let mut v = vec![];
        for _ in 0..2000 {
            let t0 = Instant::now();
            let r = simulate(&m, &inp, t, oo).unwrap();
            std::hint::black_box(r);
            v.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!("{name}: median {:.1} us", v[v.len() / 2]);
    }
}
