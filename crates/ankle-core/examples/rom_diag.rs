//! Diagnostic: which elements limit the passive ROM under the 10 N·m ramps.
//! `cargo run --release -p ankle-core --example rom_diag -- [model.json]`
//! Prints, at several points of each ramp, the joint angles, each ligament's force and its
//! torque about the ankle and subtalar axes, and the muscles' total.
use ankle_core::experiments::passive;
use ankle_core::inputs::Inputs;
use ankle_core::simulate::rest_state;
use ankle_core::system::AnkleSystem;
use ankle_core::Model;

fn main() {
    let model = match std::env::args().nth(1) {
        Some(p) => Model::from_file(std::path::Path::new(&p)).unwrap(),
        None => Model::default_model(),
    };
    let cfg = passive::PassiveConfig {
        step_deg: 5.0,
        ramp_samples: 51,
        ..Default::default()
    };
    let r = passive::run(&model, None, &cfg).unwrap();
    println!("ranges DF PF INV EV: {:.2?}", r.ranges_deg);
    for c in &r.checks {
        println!(
            "  {:<45} {:>10.3} ref {:>8.3} pass {}",
            c.name, c.model_value, c.reference_value, c.passed
        );
    }
    let names: Vec<String> = model
        .spec
        .ligaments
        .iter()
        .map(|l| l.name.clone())
        .collect();
    let inputs = Inputs::none(model.n_muscles());
    for rp in &r.ramps {
        println!("\n== {}", rp.label);
        print!("{:>6} {:>7} {:>7} {:>7}", "M", "angle", "qa", "qs");
        for n in &names {
            print!(" {:>13}", n);
        }
        println!(" {:>13}", "muscles");
        for k in (0..rp.time.len()).step_by(10) {
            let q = [rp.qa[k], rp.qs[k]];
            let x = rest_state(&model, &inputs, 0.0, q).unwrap();
            let mut sys = AnkleSystem::new(&model, &inputs);
            sys.evaluate(0.0, &x, None);
            let e = &sys.eval;
            print!(
                "{:>6.1} {:>7.2} {:>7.2} {:>7.2}",
                rp.moment[k],
                rp.direction * rp.euler[k][rp.axis].to_degrees(),
                q[0].to_degrees(),
                q[1].to_degrees()
            );
            let mut lt = [0.0; 2];
            for (i, pk) in e.ligament_paths().iter().enumerate() {
                let f = e.ligament_forces[i];
                let t = [-f * pk.dl_dq[0], -f * pk.dl_dq[1]];
                lt[0] += t[0];
                lt[1] += t[1];
                print!(" {:>5.0}({:>+5.1}/{:>+5.1})", f, t[0], t[1]);
            }
            let mt = [e.element_torque[0] - lt[0], e.element_torque[1] - lt[1]];
            println!("  ({:>+5.1}/{:>+5.1})", mt[0], mt[1]);
        }
    }
}
