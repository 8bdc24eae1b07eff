//! The ligament fit recovers a model ligament's A and B from noisy force-strain samples made
//! by its own law, within the reported standard errors; degenerate data is refused.

use ankle_core::fit::fit_ligament;
use ankle_core::Model;

#[test]
fn recovers_a_and_b_of_the_models_cfl_within_their_standard_errors() {
    let m = Model::default_model();
    let p = &m.ligaments[m.ligament_index("CFL").unwrap()].params;
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut noise = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 3f64.sqrt()
    };
    // A tensile test: strain -2 % (slack) to 15 %, force noise 2 N.
    let strain: Vec<f64> = (0..=60).map(|k| -0.02 + 0.17 * k as f64 / 60.0).collect();
    let force: Vec<f64> = strain
        .iter()
        .map(|e| p.elastic_force(p.resting_length * (1.0 + e)) + 2.0 * noise())
        .collect();
    let fit = fit_ligament(&strain, &force).unwrap();
    eprintln!("{fit:?} truth A {} B {}", p.elastic_a, p.elastic_b);
    assert!((fit.elastic_a - p.elastic_a).abs() < 3.0 * fit.elastic_a_se);
    assert!((fit.elastic_b - p.elastic_b).abs() < 3.0 * fit.elastic_b_se);
    assert!(fit.elastic_a_se < 0.25 * p.elastic_a && fit.elastic_b_se < 0.1 * p.elastic_b);
    assert!((fit.rms_force - 2.0).abs() < 0.6, "{}", fit.rms_force);
    assert!(fit.samples < strain.len(), "slack samples are left out");
}

#[test]
fn degenerate_samples_are_refused_naming_why() {
    let e = fit_ligament(
        &[0.05, 0.05, 0.051, 0.0505, 0.05],
        &[10.0, 11.0, 10.5, 10.2, 10.1],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("unidentifiable") && e.contains("strain range"),
        "{e}"
    );
    let e = fit_ligament(&[-0.1, 0.02, 0.04], &[0.0, 1.0, 2.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("too few taut samples"), "{e}");
    let e = fit_ligament(&[0.1, f64::NAN], &[1.0, 2.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("samples[1]"), "{e}");
}
