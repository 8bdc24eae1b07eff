//! In-process A/B (`bench/ab/run.sh`): the criterion case-b setting (and one RHS) on two
//! builds of ankle-core, interleaved call by call so the shared machine's speed swings hit both
//! alike.
use std::hint::black_box;
use std::time::Instant;

macro_rules! side {
    ($name:ident, $krate:ident) => {
        mod $name {
            use $krate::inputs::Inputs;
            use $krate::integrate::{Method, OdeSystem, Options};
            use $krate::simulate::{rest_state, simulate, InitialState, SimulationOptions};
            use $krate::system::AnkleSystem;
            use $krate::Model;
            pub struct Case {
                m: Model,
                inputs: Inputs,
                t: Vec<f64>,
                o: SimulationOptions,
                x: Vec<f64>,
            }
            pub fn setup(osim: bool) -> Case {
                let m = if osim {
                    Model::from_osim(
                        std::path::Path::new(concat!(
                            env!("CARGO_MANIFEST_DIR"),
                            "/../../data/sources/gait2392_thelen2003muscle.osim"
                        )),
                        0.0,
                    )
                    .unwrap()
                } else {
                    Model::default_model()
                };
                let mut e = vec![if osim { 0.01 } else { 0.0 }; m.n_muscles()];
                e[m.muscle_index("tib_ant").unwrap()] = 0.5;
                let inputs = Inputs::constant(&e, [0.0; 3]);
                let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
                let o = SimulationOptions {
                    method: Method::Implicit,
                    integrator: Options {
                        rtol: 1e-5,
                        atol: 1e-5,
                        ..Options::default()
                    },
                    initial: InitialState::Equilibrium {
                        q: Some([0.0, 0.0]),
                    },
                    ..SimulationOptions::default()
                };
                let mut x = rest_state(&m, &inputs, 0.0, [0.1, 0.05]).unwrap();
                x[2] = 0.3;
                x[3] = -0.2;
                Case { m, inputs, t, o, x }
            }
            pub fn run(c: &Case) {
                super::black_box(simulate(&c.m, &c.inputs, &c.t, &c.o).unwrap());
            }
            pub fn rhs(c: &mut Case, n: usize) {
                let mut sys = AnkleSystem::new(&c.m, &c.inputs);
                let mut dx = vec![0.0; c.x.len()];
                for k in 0..n {
                    c.x[2] = if k % 2 == 0 { 0.3 } else { 0.3 + 1e-9 };
                    sys.rhs(super::black_box(0.1), super::black_box(&c.x), &mut dx);
                    super::black_box(&dx);
                }
            }
        }
    };
}
side!(a, base);
side!(b, new);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let osim = args.iter().any(|a| a == "osim");
    let warm = args.iter().any(|a| a == "warm");
    let (ca, cb) = (a::setup(osim), b::setup(osim));
    let (mut ra, mut rb) = (a::setup(osim), b::setup(osim));
    let (mut ta, mut tb, mut ratio, mut rha, mut rhb, mut rr) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for _ in 0..3 {
        a::run(&ca);
        b::run(&cb);
    }
    for k in 0..rounds {
        let first_a = k % 2 == 0;
        // `warm`: each timed call follows an untimed one of the same side (caches and
        // predictors warm, as in criterion's loop); else right after the other side's.
        let time = |f: &dyn Fn()| {
            if warm {
                f();
            }
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        };
        let (x, y) = if first_a {
            let x = time(&|| a::run(&ca));
            (x, time(&|| b::run(&cb)))
        } else {
            let y = time(&|| b::run(&cb));
            (time(&|| a::run(&ca)), y)
        };
        ta.push(x);
        tb.push(y);
        ratio.push(y / x);
        let per_call = |t0: Instant| t0.elapsed().as_secs_f64() * 1e6 / 2000.0;
        let (mut x, mut y) = (0.0, 0.0);
        for side_a in [first_a, !first_a] {
            let t0 = Instant::now();
            if side_a {
                a::rhs(&mut ra, 2000);
                x = per_call(t0);
            } else {
                b::rhs(&mut rb, 2000);
                y = per_call(t0);
            }
        }
        rha.push(x);
        rhb.push(y);
        rr.push(y / x);
    }
    println!(
        "case b: base {:.3} ms, new {:.3} ms, new/base median of pairs {:.4}",
        median(ta),
        median(tb),
        median(ratio)
    );
    println!(
        "rhs:    base {:.3} us, new {:.3} us, new/base median of pairs {:.4}",
        median(rha),
        median(rhb),
        median(rr)
    );
}
