//! Criterion benches: one right-hand side, and one simulated second of the cases.
//! `cargo bench -p ankle-core --bench ankle`

use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, OdeSystem, Options};
use ankle_core::simulate::{rest_state, simulate, InitialState, SimulationOptions};
use ankle_core::system::AnkleSystem;
use ankle_core::Model;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn ta(m: &Model, u: f64) -> Inputs {
    let mut e = vec![0.0; m.n_muscles()];
    e[m.muscle_index("tib_ant").unwrap()] = u;
    Inputs::constant(&e, [0.0; 3])
}

fn bench_rhs(c: &mut Criterion) {
    let m = Model::default_model();
    let inputs = ta(&m, 0.5);
    let mut x = rest_state(&m, &inputs, 0.0, [0.1, 0.05]).unwrap();
    x[2] = 0.3;
    x[3] = -0.2;
    let mut sys = AnkleSystem::new(&m, &inputs);
    let mut dx = vec![0.0; x.len()];
    // Alternate between two states: the system reuses its last evaluation for the same (t, x).
    let mut flip = false;
    c.bench_function("rhs", |b| {
        b.iter(|| {
            flip = !flip;
            x[2] = if flip { 0.3 } else { 0.3 + 1e-9 };
            sys.rhs(black_box(0.1), black_box(&x), &mut dx);
            black_box(&dx);
        })
    });
}

fn bench_second(c: &mut Criterion) {
    let m = Model::default_model();
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let cases = [
        (
            "passive_release_30pf",
            Inputs::none(m.n_muscles()),
            [(-30f64).to_radians(), 0.0],
        ),
        ("tib_ant_0.5", ta(&m, 0.5), [0.0, 0.0]),
    ];
    let mut g = c.benchmark_group("one_second");
    g.sample_size(20);
    // rtol 1e-5 with atol 1e-7, and with atol = rtol as in the OpenSim comparison (bench/).
    for (name, inputs, q0) in &cases {
        for (method, atol) in [
            (Method::Implicit, 1e-7),
            (Method::Rk45, 1e-7),
            (Method::Implicit, 1e-5),
        ] {
            let o = SimulationOptions {
                method,
                integrator: Options {
                    rtol: 1e-5,
                    atol,
                    ..Options::default()
                },
                initial: InitialState::Equilibrium { q: Some(*q0) },
                ..SimulationOptions::default()
            };
            g.bench_function(format!("{name}/{method}/atol{atol:e}"), |b| {
                b.iter(|| black_box(simulate(&m, inputs, &t, &o).unwrap()))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_rhs, bench_second);
criterion_main!(benches);
