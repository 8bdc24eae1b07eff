//! Solver statistics and wall time for cases (b) and (c) of the OpenSim benchmark on the
//! imported gait2392 ankle (Thelen2003 curve set), rtol = atol = accuracy:
//! `cargo run --release -p ankle-core --example osim_stats [accuracy] [b|c]`
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{simulate, InitialState, SimulationOptions};
use ankle_core::Model;
fn main() {
    let acc: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("accuracy"))
        .unwrap_or(1e-5);
    let case = std::env::args().nth(2).unwrap_or_default();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/sources/gait2392_thelen2003muscle.osim"
    );
    let m = Model::from_osim(std::path::Path::new(path), 0.0).unwrap();
    let rest = vec![0.01; m.n_muscles()];
    let mut u = rest.clone();
    u[m.muscle_index("tib_ant").unwrap()] = 0.5;
    let x0 = simulate(
        &m,
        &Inputs::constant(&rest, [0.0; 3]),
        &[0.0, 1e-9],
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
    for method in [Method::Implicit, Method::Rk45] {
        if case == "c" {
            break;
        }
        let o = SimulationOptions {
            method,
            integrator: Options {
                rtol: acc,
                atol: acc,
                ..Default::default()
            },
            initial: InitialState::Given(x0.clone()),
        };
        let mut best = f64::INFINITY;
        let mut r = None;
        for _ in 0..20 {
            let t0 = std::time::Instant::now();
            r = Some(simulate(&m, &Inputs::constant(&u, [0.0; 3]), &t, &o).unwrap());
            best = best.min(t0.elapsed().as_secs_f64());
        }
        println!("{method} best {:.3} ms {:?}", best * 1e3, r.unwrap().stats);
    }
    if case != "b" {
        case_c(&m, acc);
    }
}

/// Case (c): a 10°/s prescribed ankle sweep from −30° to +40° (7 s), excitations 0.01.
pub fn case_c(m: &Model, acc: f64) {
    use ankle_core::simulate::{prescribe, Motion};
    let deg = std::f64::consts::PI / 180.0;
    let times: Vec<f64> = (0..=70).map(|k| k as f64 * 0.1).collect();
    let motion = Motion {
        qa: times.iter().map(|t| (-30.0 + 10.0 * t) * deg).collect(),
        qs: vec![0.0; times.len()],
        times: times.clone(),
    };
    let rest = vec![0.01; m.n_muscles()];
    for method in [Method::Implicit, Method::Rk45] {
        let o = SimulationOptions {
            method,
            integrator: Options {
                rtol: acc,
                atol: acc,
                ..Default::default()
            },
            initial: InitialState::Equilibrium { q: None },
        };
        let t0 = std::time::Instant::now();
        let r = prescribe(m, &motion, &Inputs::constant(&rest, [0.0; 3]), &times, &o).unwrap();
        println!(
            "case c {method} {:.3} ms {:?}",
            t0.elapsed().as_secs_f64() * 1e3,
            r.stats
        );
    }
}
