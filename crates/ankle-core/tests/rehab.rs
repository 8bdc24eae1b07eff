//! Rehabilitation: limits, assessing trajectories against them, planning the largest safe
//! range (docs/rehab.md).

use ankle_core::experiments::literature::failure_load;
use ankle_core::inputs::Inputs;
use ankle_core::rehab::assess::exceeded_intervals;
use ankle_core::rehab::{
    assess, plan, rosette, Candidate, Direction, Limits, PlanOptions, DEFAULT_SAFETY_FACTOR,
};
use ankle_core::simulate::{Motion, SimulationOptions};
use ankle_core::{AnkleError, Model};

fn field_of(e: AnkleError) -> String {
    match e {
        AnkleError::Input { field, .. } => field,
        other => panic!("expected an input error, got {other}"),
    }
}

#[test]
fn default_limits_are_the_failure_loads_over_the_safety_factor() {
    let m = Model::default_model();
    let l = Limits::default_for(&m);
    for (lim, lig) in l.ligaments.iter().zip(&m.ligaments) {
        let (f, est) = failure_load(&lig.name);
        assert_eq!(lim.force, Some(f / DEFAULT_SAFETY_FACTOR));
        assert_eq!(lim.estimate, est);
        assert_eq!(lim.strain, None);
    }
    let atafl = l.ligaments.iter().find(|x| x.name == "ATaFL").unwrap();
    assert!((atafl.force.unwrap() - 138.9 / 4.0).abs() < 1e-12);
}

#[test]
fn limits_file_replaces_named_ligaments_and_errors_name_the_field() {
    let m = Model::default_model();
    let text = r#"{"safety_factor": 2, "max_moment": 12, "ligaments": {"CFL": {"strain": 0.08}}}"#;
    let l = Limits::from_json(&m, text).unwrap();
    assert_eq!(l.max_moment, Some(12.0));
    let cfl = l.ligaments.iter().find(|x| x.name == "CFL").unwrap();
    assert_eq!((cfl.force, cfl.strain), (None, Some(0.08)));
    let atafl = l.ligaments.iter().find(|x| x.name == "ATaFL").unwrap();
    assert_eq!(atafl.force, Some(138.9 / 2.0));
    // A fraction mixes force and strain: the larger binds.
    assert!((cfl.fraction(1e6, 0.04) - 0.5).abs() < 1e-12);
    for (bad, field) in [
        (
            r#"{"ligaments": {"XYZ": {"force": 3}}}"#,
            "limits.ligaments.XYZ",
        ),
        (
            r#"{"ligaments": {"CFL": {"force": -3}}}"#,
            "limits.ligaments.CFL.force",
        ),
        (
            r#"{"ligaments": {"CFL": {"stiffness": 3}}}"#,
            "limits.ligaments.CFL.stiffness",
        ),
        (r#"{"ligaments": {"CFL": {}}}"#, "limits.ligaments.CFL"),
        (r#"{"max_moment": "big"}"#, "limits.max_moment"),
        (r#"{"safety": 3}"#, "limits.safety"),
        ("[1, 2]", "limits"),
        ("{", "limits"),
    ] {
        assert_eq!(
            field_of(Limits::from_json(&m, bad).unwrap_err()),
            field,
            "{bad}"
        );
    }
}

#[test]
fn an_injury_scales_one_ligament_only() {
    let m = Model::default_model();
    let healthy = Limits::default_for(&m);
    let mut l = healthy.clone();
    l.injure("ATaFL", 0.5).unwrap();
    for (a, b) in l.ligaments.iter().zip(&healthy.ligaments) {
        let want = if a.name == "ATaFL" { 0.5 } else { 1.0 };
        assert_eq!(a.force.unwrap(), b.force.unwrap() * want, "{}", a.name);
    }
    assert_eq!(
        field_of(l.injure("ATaFL", 1.5).unwrap_err()),
        "injured.ATaFL"
    );
    assert_eq!(
        field_of(l.injure("ATaFL", 0.0).unwrap_err()),
        "injured.ATaFL"
    );
    assert_eq!(field_of(l.injure("nope", 0.5).unwrap_err()), "injured.nope");
}

#[test]
fn exceeded_intervals_interpolate_the_crossings() {
    // 2t on [0, 1] up, then down: above 1 from 0.5 to 1.5.
    let t: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
    let v: Vec<f64> = t.iter().map(|&t| 2.0 - 2.0 * (t - 1.0).abs()).collect();
    let iv = exceeded_intervals(&t, &v);
    assert_eq!(iv.len(), 1);
    assert!((iv[0].start - 0.5).abs() < 1e-12 && (iv[0].end - 1.5).abs() < 1e-12);
    // Over at the start and at the end: the intervals are closed by the first and last times.
    let v2 = [2.0, 0.5, 0.5, 3.0];
    let iv2 = exceeded_intervals(&t[..4], &v2);
    assert_eq!(iv2.len(), 2);
    assert_eq!(iv2[0].start, 0.0);
    assert!((iv2[0].end - 0.1 * (1.0 / 1.5)).abs() < 1e-12);
    assert_eq!(iv2[1].end, t[3]);
    assert!(exceeded_intervals(&t, &vec![0.9; t.len()]).is_empty());
}

/// Plantarflexion to 36° and back: the ATaFL (taut past 20° PF) carries most of its limit.
fn plantarflexion() -> Motion {
    rosette(&[(Direction::Pf, 36.0)], 20.0, 0.05)
}

#[test]
fn assessment_reports_peaks_fractions_and_exceedances_of_the_run() {
    let m = Model::default_model();
    let motion = plantarflexion();
    let inputs = Inputs::none(m.n_muscles());
    let opts = SimulationOptions::default();
    let limits = Limits::default_for(&m);
    let cand = Candidate::Motion(motion.clone());
    let (r, a) = assess(&m, &cand, &inputs, &motion.times, &opts, &limits).unwrap();
    let i = m.ligament_index("ATaFL").unwrap();
    let f = r.column("ATaFL.force").unwrap();
    let peak = f.iter().copied().fold(0.0, f64::max);
    let la = &a.ligaments[i];
    assert_eq!(la.peak_force, peak);
    assert!(
        peak > 1.0,
        "the ATaFL is loaded in plantarflexion ({peak} N)"
    );
    // The peak is near the petal's tip (half its duration) and strain positive there.
    let tip = motion.times.last().unwrap() / 2.0;
    assert!(
        (la.peak_force_time - tip).abs() < 0.2 * tip,
        "{}",
        la.peak_force_time
    );
    assert!(la.peak_strain > 0.0);
    assert!((la.peak_fraction - peak / la.force_limit.unwrap()).abs() < 1e-12);
    // Required moments are assessed in prescribed mode.
    let mx = r.column("required_moment_x").unwrap();
    let mx_peak = mx.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert_eq!(a.moments.as_ref().unwrap().peak[0], mx_peak);
    // Halving the ATaFL's limit below the peak force makes it exceeded, around the tip.
    let mut tight = limits.clone();
    tight
        .injure(
            "ATaFL",
            0.5 * la.force_limit.unwrap().min(peak) / la.force_limit.unwrap(),
        )
        .unwrap();
    let (_, b) = assess(&m, &cand, &inputs, &motion.times, &opts, &tight).unwrap();
    let lb = &b.ligaments[i];
    assert!(!b.passes() && lb.exceeded.len() == 1, "{:?}", lb.exceeded);
    assert!(lb.exceeded[0].start < tip && lb.exceeded[0].end > tip);
    assert_eq!(b.worst().0, "ATaFL");
    // A robot limit below the required moment is exceeded too.
    let mut robot = limits.clone();
    robot.max_moment = Some(0.5 * mx_peak);
    let (_, c) = assess(&m, &cand, &inputs, &motion.times, &opts, &robot).unwrap();
    assert!(!c.moments.unwrap().exceeded.is_empty());
}

#[test]
fn forward_mode_assesses_the_applied_moments() {
    let m = Model::default_model();
    let times = vec![0.0, 1.0, 2.0];
    let inputs = Inputs {
        times: times.clone(),
        n_muscles: m.n_muscles(),
        excitation: vec![],
        moment: vec![0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 3.0, 0.0],
    };
    let t_out: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
    let limits = Limits::default_for(&m);
    let (r, a) = assess(
        &m,
        &Candidate::Moments,
        &inputs,
        &t_out,
        &SimulationOptions::default(),
        &limits,
    )
    .unwrap();
    let mo = a.moments.unwrap();
    assert_eq!(mo.peak, [0.0, 3.0, 0.0]);
    assert!((mo.peak_time[1] - 1.0).abs() < 1e-12);
    // An inverting moment loads the lateral ligaments.
    let cfl = r.column("CFL.force").unwrap();
    let i = m.ligament_index("CFL").unwrap();
    assert_eq!(
        a.ligaments[i].peak_force,
        cfl.iter().copied().fold(0.0, f64::max)
    );
}

fn amplitude(p: &ankle_core::rehab::Plan, d: Direction) -> f64 {
    p.directions
        .iter()
        .find(|x| x.direction == d)
        .unwrap()
        .amplitude_deg
}

fn limited_by(p: &ankle_core::rehab::Plan, d: Direction) -> &str {
    &p.directions
        .iter()
        .find(|x| x.direction == d)
        .unwrap()
        .limited_by
}

/// The relative shrinkage of every direction from plan `p` to plan `q`.
fn shrinkage(p: &ankle_core::rehab::Plan, q: &ankle_core::rehab::Plan) -> Vec<(Direction, f64)> {
    p.directions
        .iter()
        .map(|d| {
            let s = 1.0 - amplitude(q, d.direction) / d.amplitude_deg;
            eprintln!(
                "{:7} {:6.2}° ({:6}) -> {:6.2}° ({:6}) shrinks {s:.3}",
                d.direction.name(),
                d.amplitude_deg,
                d.limited_by,
                amplitude(q, d.direction),
                limited_by(q, d.direction),
            );
            (d.direction, s)
        })
        .collect()
}

/// The plan passes `assess` with every limit; weakening a ligament shrinks the direction it
/// limits and barely any other. The ATaFL spans only the ankle hinge (its length is a function
/// of qa alone), so it limits plantarflexion; PF-inversion is limited by the subtalar LTaCL.
#[test]
fn planned_range_passes_assess_and_weakening_a_ligament_shrinks_its_direction() {
    let m = Model::default_model();
    let opts = PlanOptions {
        directions: vec![
            Direction::Df,
            Direction::Pf,
            Direction::Inv,
            Direction::Ev,
            Direction::PfInv,
        ],
        tolerance_deg: 0.25,
        dt: 0.05,
        ..PlanOptions::default()
    };
    let healthy = Limits::default_for(&m);
    let p = plan(&m, &healthy, &opts, &|_, _| {}).unwrap();
    let inputs = Inputs::none(m.n_muscles());
    let sim = SimulationOptions::default();
    let passes = |plan: &ankle_core::rehab::Plan, limits: &Limits| {
        let cand = Candidate::Motion(plan.motion.clone());
        let (_, a) = assess(&m, &cand, &inputs, &plan.motion.times, &sim, limits).unwrap();
        assert!(a.passes(), "the plan exceeds {:?}", a.worst());
        assert!(
            a.margin() < 0.1,
            "the plan leaves margin {} unused",
            a.margin()
        );
    };
    passes(&p, &healthy);
    assert_eq!(limited_by(&p, Direction::Pf), "ATaFL");
    assert_eq!(limited_by(&p, Direction::PfInv), "LTaCL");
    for (name, direction) in [("ATaFL", Direction::Pf), ("LTaCL", Direction::PfInv)] {
        let mut injured = healthy.clone();
        injured.injure(name, 0.5).unwrap();
        let q = plan(&m, &injured, &opts, &|_, _| {}).unwrap();
        passes(&q, &injured);
        let shrink = shrinkage(&p, &q);
        let own = shrink.iter().find(|s| s.0 == direction).unwrap().1;
        assert!(
            own > 0.1,
            "{name}: {} shrinks by {own:.3}",
            direction.name()
        );
        for (d, s) in shrink.iter().filter(|s| s.0 != direction) {
            assert!(*s < 0.25 * own, "{name}: {} shrinks {s:.3}", d.name());
        }
    }
}

#[test]
fn plan_rejects_limits_exceeded_at_neutral_and_bad_options() {
    let m = Model::default_model();
    let mut l = Limits::default_for(&m);
    let opts = PlanOptions::default();
    for lig in &mut l.ligaments {
        lig.strain = Some(1e-9);
        lig.force = Some(1e-9);
    }
    // Some ligaments are taut at neutral: no range is safe.
    let e = plan(&m, &l, &opts, &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("neutral"), "{e}");
    let healthy = Limits::default_for(&m);
    let bad = PlanOptions {
        speed_deg_s: 0.0,
        ..PlanOptions::default()
    };
    assert_eq!(
        field_of(plan(&m, &healthy, &bad, &|_, _| {}).unwrap_err()),
        "speed"
    );
    let none = PlanOptions {
        directions: vec![],
        ..PlanOptions::default()
    };
    assert_eq!(
        field_of(plan(&m, &healthy, &none, &|_, _| {}).unwrap_err()),
        "directions"
    );
    assert!(Direction::parse("inv+pf").unwrap() == Direction::PfInv);
    assert_eq!(field_of(Direction::parse("up").unwrap_err()), "directions");
}
