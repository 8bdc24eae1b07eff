//! Ten runs of one simulated second of benchmark case (b) (tibialis anterior excitation 0.5
//! from rest, implicit, rtol = atol = 1e-5) for load-independent instruction counts:
//! `valgrind --tool=callgrind target/release/examples/case_b_loop [osim] [spread]`
//! (`osim`: the imported gait2392 ankle of the OpenSim benchmark, others at 0.01; else the
//! default model; `spread`: TA excitations 0.3 to 0.7 instead of ten times 0.5, since an
//! adaptive step count moves by ~10 % with any small change of the problem).
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{simulate, InitialState, SimulationOptions};
use ankle_core::Model;
fn main() {
    let osim = std::env::args().any(|a| a == "osim");
    let spread = std::env::args().any(|a| a == "spread");
    let m = if osim {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/sources/gait2392_thelen2003muscle.osim"
        );
        Model::from_osim(std::path::Path::new(path), 0.0).unwrap()
    } else {
        Model::default_model()
    };
    let rest = vec![if osim { 0.01 } else { 0.0 }; m.n_muscles()];
    let x0 = simulate(
        &m,
        &Inputs::constant(&rest, [0.0; 3]),
        &[0.0],
        &SimulationOptions {
            initial: InitialState::Equilibrium {
                q: Some([0.0, 0.0]),
            },
            ..Default::default()
        },
    )
    .unwrap()
    .final_state;
    let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
    let o = SimulationOptions {
        method: Method::Implicit,
        integrator: Options {
            rtol: 1e-5,
            atol: 1e-5,
            ..Default::default()
        },
        initial: InitialState::Given(x0),
    };
    let mut stats = ankle_core::integrate::Stats::default();
    for k in 0..10 {
        let mut u = rest.clone();
        u[m.muscle_index("tib_ant").unwrap()] = if spread {
            0.3 + 0.4 * k as f64 / 9.0
        } else {
            0.5
        };
        stats += simulate(&m, &Inputs::constant(&u, [0.0; 3]), &t, &o)
            .unwrap()
            .stats;
    }
    println!("totals of ten runs: {stats:?}");
}
