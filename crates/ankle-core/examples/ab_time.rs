//! Median wall time of one simulated second: default model case b (implicit, rtol = atol =
//! 1e-5), imported gait2392 case b and case c (7 s sweep), 31 runs each. For a before/after
//! comparison build it in a worktree of the older commit too and run the two binaries
//! alternately (the shared machine's speed changes by up to 1.5× from minute to minute).
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{prescribe, simulate, InitialState, Motion, SimulationOptions};
use ankle_core::Model;
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}
fn time(f: &mut dyn FnMut()) -> f64 {
    f();
    median(
        (0..31)
            .map(|_| {
                let t0 = std::time::Instant::now();
                f();
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect(),
    )
}
fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/sources/gait2392_thelen2003muscle.osim"
    );
    let osim = Model::from_osim(std::path::Path::new(path), 0.0).unwrap();
    let default = Model::default_model();
    let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
    let opts = |x0: Vec<f64>| SimulationOptions {
        method: Method::Implicit,
        integrator: Options {
            rtol: 1e-5,
            atol: 1e-5,
            ..Default::default()
        },
        initial: InitialState::Given(x0),
    };
    let mut out = Vec::new();
    for (name, m, rest) in [("default b", &default, 0.0), ("osim b", &osim, 0.01)] {
        let r = vec![rest; m.n_muscles()];
        let x0 = simulate(
            m,
            &Inputs::constant(&r, [0.0; 3]),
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
        let mut u = r.clone();
        u[m.muscle_index("tib_ant").unwrap()] = 0.5;
        let inp = Inputs::constant(&u, [0.0; 3]);
        let o = opts(x0);
        out.push((
            name,
            time(&mut || {
                simulate(m, &inp, &t, &o).unwrap();
            }),
        ));
    }
    let deg = std::f64::consts::PI / 180.0;
    let times: Vec<f64> = (0..=70).map(|k| k as f64 * 0.1).collect();
    let motion = Motion {
        qa: times.iter().map(|t| (-30.0 + 10.0 * t) * deg).collect(),
        qs: vec![0.0; times.len()],
        times: times.clone(),
    };
    let inp = Inputs::constant(&vec![0.01; osim.n_muscles()], [0.0; 3]);
    let o = SimulationOptions {
        method: Method::Implicit,
        integrator: Options {
            rtol: 1e-5,
            atol: 1e-5,
            ..Default::default()
        },
        initial: InitialState::Equilibrium { q: None },
    };
    out.push((
        "osim c (per s)",
        time(&mut || {
            prescribe(&osim, &motion, &inp, &times, &o).unwrap();
        }) / 7.0,
    ));
    for (n, v) in out {
        print!("{n}: {v:.3} ms  ");
    }
    println!();
}
