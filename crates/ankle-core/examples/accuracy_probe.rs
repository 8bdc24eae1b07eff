//! Work and global error (largest |qa − reference| on a 0.1 s grid, reference: Radau5 at
//! 1e-11) of one simulated second of case (b), TA 0.5 from rest, with both integrators:
//! `cargo run --release -p ankle-core --example accuracy_probe [rtol] [atol]`; with `OSIM=1`
//! on the imported gait2392 ankle (others at 0.01) instead of the default model.
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{simulate, InitialState, SimulationOptions};
use ankle_core::Model;
fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (rtol, atol) = (
        a.first().copied().unwrap_or(1e-5),
        a.get(1).copied().unwrap_or(1e-5),
    );
    let osim = std::env::var_os("OSIM").is_some();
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
    let mut u = rest.clone();
    u[m.muscle_index("tib_ant").unwrap()] = 0.5;
    let inp = Inputs::constant(&u, [0.0; 3]);
    let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
    let run = |method, rtol, atol| {
        simulate(
            &m,
            &inp,
            &t,
            &SimulationOptions {
                method,
                integrator: Options {
                    rtol,
                    atol,
                    ..Default::default()
                },
                initial: InitialState::Given(x0.clone()),
            },
        )
        .unwrap()
    };
    let reference = run(Method::Implicit, 1e-11, 1e-11);
    let qa_ref = reference.column("qa").unwrap();
    for method in [Method::Implicit, Method::Rk45] {
        let r = run(method, rtol, atol);
        let qa = r.column("qa").unwrap();
        let err = qa
            .iter()
            .zip(&qa_ref)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!("{method}: max |qa - ref| = {err:.2e} rad; {:?}", r.stats);
    }
}
