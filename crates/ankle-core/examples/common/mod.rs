//! What the profiling examples share: the benchmark models, cases (b) and (c), and options.
#![allow(dead_code)] // each example uses a part

use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{rest_state, InitialState, Motion, SimulationOptions};
use ankle_core::Model;

/// The default model with rest excitation 0, or (`osim`) the imported gait2392 ankle of the
/// OpenSim benchmark with 0.01, OpenSim's minimum activation.
pub fn benchmark_model(osim: bool) -> (Model, f64) {
    if osim {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/sources/gait2392_thelen2003muscle.osim"
        );
        (
            Model::from_osim(std::path::Path::new(path), 0.0).unwrap(),
            0.01,
        )
    } else {
        (Model::default_model(), 0.0)
    }
}

/// Case (b): the rest state at neutral (every excitation `rest`, fibres in equilibrium) and
/// the inputs with the tibialis anterior stepped to `ta`.
pub fn case_b(m: &Model, rest: f64, ta: f64) -> (Vec<f64>, Inputs) {
    let r = vec![rest; m.n_muscles()];
    let x0 = rest_state(m, &Inputs::constant(&r, [0.0; 3]), 0.0, [0.0, 0.0]).unwrap();
    let mut u = r;
    u[m.muscle_index("tib_ant").unwrap()] = ta;
    (x0, Inputs::constant(&u, [0.0; 3]))
}

/// One simulated second reported every 0.1 s.
pub fn one_second() -> Vec<f64> {
    (0..=10).map(|k| k as f64 * 0.1).collect()
}

/// Case (c): a 10°/s ankle sweep from −30° to +40° (7 s, reported every 0.1 s).
pub fn sweep() -> Motion {
    let deg = std::f64::consts::PI / 180.0;
    let times: Vec<f64> = (0..=70).map(|k| k as f64 * 0.1).collect();
    Motion {
        qa: times.iter().map(|t| (-30.0 + 10.0 * t) * deg).collect(),
        qs: vec![0.0; times.len()],
        times,
    }
}

pub fn options(method: Method, rtol: f64, atol: f64, initial: InitialState) -> SimulationOptions {
    SimulationOptions {
        method,
        integrator: Options {
            rtol,
            atol,
            ..Default::default()
        },
        initial,
        ..SimulationOptions::default()
    }
}
