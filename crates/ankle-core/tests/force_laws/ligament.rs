//! Ligament: the elastic branch, relaxation of the Maxwell branch, validation, serde.

use super::*;

proptest! {
    #[test]
    fn ligament_never_pushes_nor_exceeds_cap(
        stretch in 0.0f64..100.0,
        branch in -1e3f64..1e3,
        a in 0.0f64..1e3,
        b in 0.1f64..200.0,
    ) {
        let p = LigamentParams { elastic_a: a, elastic_b: b, ..ligament() };
        let l = stretch * p.resting_length;
        let f = p.force(l, branch);
        prop_assert!((0.0..=p.max_force).contains(&f), "F = {}", f);
        prop_assert!(p.elastic_force(l) >= 0.0);
    }
}

#[test]
fn ligament_elastic_branch() {
    let p = ligament();
    assert_eq!(p.elastic_force(0.01), 0.0);
    assert_eq!(p.elastic_force(p.resting_length), 0.0);
    assert_eq!(p.elastic_force_d(0.019), (0.0, 0.0));
    assert_eq!(p.force(0.015, 0.0), 0.0);
    assert!((p.strain(0.022) - 0.1).abs() < 1e-14);
    let l = 1.1 * p.resting_length;
    assert!((p.elastic_force(l) - 5.0 * (3.0f64.exp() - 1.0)).abs() < 1e-12);
    let h = 1e-9;
    let fd = (p.elastic_force(l + h) - p.elastic_force(l - h)) / (2.0 * h);
    assert!((fd - p.elastic_force_d(l).1).abs() < 1e-6 * fd);
    // k1 = g1 · dFe/dx0 at 10 % strain.
    assert!((p.maxwell_stiffness() - p.relaxation_g1 * fd).abs() < 1e-6 * fd);
    // Infinite elastic force is still capped.
    assert_eq!(p.force(1e3, 0.0), p.max_force);
}

#[test]
fn ligament_relaxes_with_tau1_after_a_length_step() {
    let p = ligament();
    let l = 1.1 * p.resting_length;
    let fe = p.elastic_force(l);
    // Length jumps from L0 to 1.1 L0 at t = 0: the Maxwell spring takes the whole step.
    let mut x1 = 0.1 * p.resting_length;
    let f0 = p.force(l, x1);
    assert!(f0 < p.max_force, "fixture must stay below the cap");
    assert!((f0 - fe - p.maxwell_stiffness() * x1).abs() < 1e-9);
    let steps = 200_000;
    let dt = p.relaxation_tau1 / steps as f64;
    for _ in 0..steps {
        // Length held: l̇ = 0.
        x1 += dt * p.branch_rate(0.0, x1);
    }
    let f_tau = p.force(l, x1);
    let expected = fe + (-1.0f64).exp() * (f0 - fe);
    assert!(
        (f_tau - expected).abs() < 1e-4 * (f0 - fe),
        "F(τ1) = {f_tau}, expected {expected}"
    );
    // Stretching at constant speed: ẋ1 = l̇ at x1 = 0.
    assert_eq!(p.branch_rate(0.3, 0.0), 0.3);
}

#[test]
fn ligament_validate_names_fields() {
    ligament().validate("ligaments[0]").unwrap();
    let cases: Vec<(LigamentParams, &str)> = vec![
        (
            LigamentParams {
                resting_length: -0.01,
                ..ligament()
            },
            "resting_length",
        ),
        (
            LigamentParams {
                resting_length: f64::NAN,
                ..ligament()
            },
            "resting_length",
        ),
        (
            LigamentParams {
                elastic_a: -1.0,
                ..ligament()
            },
            "elastic_a",
        ),
        (
            LigamentParams {
                elastic_b: f64::INFINITY,
                ..ligament()
            },
            "elastic_b",
        ),
        (
            LigamentParams {
                relaxation_g1: 1.0,
                ..ligament()
            },
            "relaxation_g1",
        ),
        (
            LigamentParams {
                relaxation_tau1: 0.0,
                ..ligament()
            },
            "relaxation_tau1",
        ),
        (
            LigamentParams {
                max_force: f64::NAN,
                ..ligament()
            },
            "max_force",
        ),
    ];
    for (p, field) in cases {
        let e = p.validate("ligaments[3]").unwrap_err();
        assert!(
            e.to_string().contains(&format!("ligaments[3].{field}")),
            "{e}"
        );
        assert_eq!(model_error_path(e), format!("ligaments[3].{field}"));
    }
}

#[test]
fn ligament_serde_defaults_the_cap() {
    let json = r#"{"resting_length":0.02,"elastic_a":5.0,"elastic_b":30.0,
                   "relaxation_g1":0.4,"relaxation_tau1":0.5}"#;
    let p: LigamentParams = serde_json::from_str(json).unwrap();
    assert_eq!(p.max_force, DEFAULT_LIGAMENT_MAX_FORCE);
    assert_eq!(p, ligament());
}
