//! Experiment 1 (passive moments): its CSV files, figure and report section.

use std::fmt::Write as _;

use super::*;

use ankle_core::experiments::literature::riener_edrich_dorsiflexing_moment as re;

/// Experiment 1's CSV files, figure and report section.
pub(super) fn write_passive(
    out: &Path,
    p: &passive::PassiveResult,
    md: &mut String,
) -> Result<(), AnkleError> {
    write_sweeps_csv(out, p)?;
    write_ramps_csv(out, p)?;
    write_figure(out, p)?;
    write_method(md, p);
    check_table(md, &p.checks);
    write_demers_details(md, &p.demers);
    write_findings(md, p);
    Ok(())
}

/// `passive_moment_angle.csv`: the quasi-static sweeps, with Riener & Edrich's moment.
fn write_sweeps_csv(out: &Path, p: &passive::PassiveResult) -> Result<(), AnkleError> {
    let header = h(&[
        "sweep",
        "knee_deg",
        "qa_deg",
        "qs_deg",
        "euler_x_deg",
        "euler_y_deg",
        "euler_z_deg",
        "torque_ankle",
        "torque_subtalar",
        "ligament_torque_ankle",
        "ligament_torque_subtalar",
        "muscle_torque_ankle",
        "muscle_torque_subtalar",
        "moment_x",
        "moment_y",
        "moment_z",
        "ligament_moment_x",
        "ligament_moment_y",
        "ligament_moment_z",
        "riener_edrich_dorsiflexing",
    ]);
    let mut text = header.join(",") + "\n";
    let sweeps: Vec<(&str, &passive::MomentAngleCurve)> = [
        ("ankle", Some(&p.ankle_sweep)),
        ("subtalar", Some(&p.subtalar_sweep)),
        ("ankle", p.ankle_sweep_knee60.as_ref()),
    ]
    .into_iter()
    .filter_map(|(n, c)| c.map(|c| (n, c)))
    .collect();
    for (name, c) in &sweeps {
        for q in &c.points {
            let e = q.euler.map(f64::to_degrees);
            let r = if *name == "ankle" {
                re(q.qa.to_degrees(), c.knee_angle_deg)
            } else {
                f64::NAN
            };
            let _ = writeln!(
                text,
                "{name},{:.0},{:.3},{:.3},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{}",
                c.knee_angle_deg, q.qa.to_degrees(), q.qs.to_degrees(), e[0], e[1], e[2],
                q.torque[0], q.torque[1], q.ligament_torque[0], q.ligament_torque[1],
                q.muscle_torque[0], q.muscle_torque[1], q.moment[0], q.moment[1], q.moment[2],
                q.ligament_moment[0], q.ligament_moment[1], q.ligament_moment[2],
                if r.is_finite() { format!("{r:.5}") } else { String::new() }
            );
        }
    }
    write(&out.join("passive_moment_angle.csv"), &text)
}

/// `passive_ramps.csv`: the slow moment ramps.
fn write_ramps_csv(out: &Path, p: &passive::PassiveResult) -> Result<(), AnkleError> {
    let header = h(&[
        "ramp",
        "time",
        "applied_moment",
        "qa_deg",
        "qs_deg",
        "euler_x_deg",
        "euler_y_deg",
        "euler_z_deg",
    ]);
    let mut text = header.join(",") + "\n";
    for r in &p.ramps {
        for k in 0..r.time.len() {
            let e = r.euler[k].map(f64::to_degrees);
            let _ = writeln!(
                text,
                "{},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                r.label.replace(',', ";"),
                r.time[k],
                r.moment[k],
                r.qa[k].to_degrees(),
                r.qs[k].to_degrees(),
                e[0],
                e[1],
                e[2]
            );
        }
    }
    write(&out.join("passive_ramps.csv"), &text)
}

/// `passive_moment_angle.svg`: sweeps against Riener & Edrich, and the ramps.
fn write_figure(out: &Path, p: &passive::PassiveResult) -> Result<(), AnkleError> {
    let [pc, pd] = ramp_panels(p);
    svg(
        &out.join("passive_moment_angle.svg"),
        "Experiment 1: passive moment-displacement (paper Fig. 3b)",
        &[ankle_panel(p), subtalar_panel(p), pc, pd],
        2,
        (720, 520),
    )
}

/// (a) the ankle sweep at each knee angle, its ligament share, and Riener & Edrich's curve.
fn ankle_panel(p: &passive::PassiveResult) -> Panel {
    let qa: Vec<f64> = p
        .ankle_sweep
        .points
        .iter()
        .map(|q| q.qa.to_degrees())
        .collect();
    let k0 = p.ankle_sweep.knee_angle_deg;
    let mut pa = Panel::new(
        "(a) Passive ankle torque vs ankle angle (subtalar 0°)",
        "ankle angle qa (deg, dorsiflexion +)",
        "element torque about ankle axis (N·m, dorsiflexing +)",
    )
    .with(Series::new(
        format!("model, all elements (knee {k0:.0}°)"),
        qa.clone(),
        p.ankle_sweep.points.iter().map(|q| q.torque[0]).collect(),
        0,
    ))
    .with(Series::new(
        "model, ligaments only",
        qa.clone(),
        p.ankle_sweep
            .points
            .iter()
            .map(|q| q.ligament_torque[0])
            .collect(),
        2,
    ))
    .with(
        Series::new(
            format!("Riener & Edrich 1999, knee {k0:.0}°"),
            qa.clone(),
            qa.iter().map(|d| re(*d, k0)).collect(),
            0,
        )
        .dashed(),
    );
    if let Some(c) = &p.ankle_sweep_knee60 {
        let k = c.knee_angle_deg;
        pa = pa
            .with(Series::new(
                format!("model, all elements (knee {k:.0}°)"),
                qa.clone(),
                c.points.iter().map(|q| q.torque[0]).collect(),
                1,
            ))
            .with(
                Series::new(
                    format!("Riener & Edrich 1999, knee {k:.0}°"),
                    qa.clone(),
                    qa.iter().map(|d| re(*d, k)).collect(),
                    1,
                )
                .dashed(),
            );
    }
    pa
}

/// (b) the subtalar sweep and its ligament and muscle shares.
fn subtalar_panel(p: &passive::PassiveResult) -> Panel {
    let qs: Vec<f64> = p
        .subtalar_sweep
        .points
        .iter()
        .map(|q| q.qs.to_degrees())
        .collect();
    Panel::new(
        "(b) Passive subtalar torque vs subtalar angle (ankle 0°)",
        "subtalar angle qs (deg, inversion +)",
        "element torque about subtalar axis (N·m, inverting +)",
    )
    .with(Series::new(
        "model, all elements",
        qs.clone(),
        p.subtalar_sweep
            .points
            .iter()
            .map(|q| q.torque[1])
            .collect(),
        0,
    ))
    .with(Series::new(
        "model, ligaments only",
        qs.clone(),
        p.subtalar_sweep
            .points
            .iter()
            .map(|q| q.ligament_torque[1])
            .collect(),
        2,
    ))
    .with(Series::new(
        "model, muscles only (relaxed)",
        qs,
        p.subtalar_sweep
            .points
            .iter()
            .map(|q| q.muscle_torque[1])
            .collect(),
        3,
    ))
}

/// (c), (d) the slow moment ramps about x and y.
fn ramp_panels(p: &passive::PassiveResult) -> [Panel; 2] {
    let mut pc = Panel::new(
        "(c) Slow moment ramps about x (gravity off)",
        "foot Euler X (deg, dorsiflexion +)",
        "applied moment M_x (N·m, dorsiflexing +)",
    );
    let mut pd = Panel::new(
        "(d) Slow moment ramps about y (gravity off)",
        "foot Euler Y (deg, inversion +)",
        "applied moment M_y (N·m, inverting +)",
    );
    for (i, r) in p.ramps.iter().enumerate() {
        let x: Vec<f64> = r.euler.iter().map(|e| e[r.axis].to_degrees()).collect();
        let s = Series::new(r.label.clone(), x, r.moment.clone(), i % 2);
        if r.axis == 0 {
            pc = pc.with(s)
        } else {
            pd = pd.with(s)
        }
    }
    [pc, pd]
}

/// The section's heading, method paragraph and figure link.
fn write_method(md: &mut String, p: &passive::PassiveResult) {
    let [df, pf, inv, ev] = p.ranges_deg;
    let _ = writeln!(md, "## 1. Passive moment-displacement (paper Fig. 3b)\n");
    let _ = writeln!(
        md,
        "**Method.** (a) Quasi-static curves: for each joint angle on a 1° grid (ankle −50…+25° with \
         the subtalar joint at 0; subtalar −20…+35° with the ankle at 0) the model is put at rest — \
         all muscles at zero activation, fibres in force equilibrium, ligament Maxwell branches \
         relaxed — and the generalised torque of all elements about each joint axis is evaluated; \
         the ligament and muscle shares are reported separately. Gravity is not part of the element \
         torque (it is a load on the foot, not tissue). The Riener & Edrich (1999) formula is \
         compared in its sign-flipped form (their φA > 0 is plantarflexion and M > 0 plantarflexing; \
         here qa > 0 is dorsiflexion and the torque > 0 dorsiflexing) over the range where it was \
         fitted, taken as 40° plantarflexion … 20° dorsiflexion; the knee angle is the one the \
         model's gastrocnemius is placed for (0°, and 60° with the knee-60 default model). \
         (b) Slow ramps: a copy of the model with gravity set to zero (so the curve is that of the \
         tissues alone, as in a seated subject whose foot weight is supported) starts at its passive \
         equilibrium (qa {:+.1}°, qs {:+.1}°) and an external moment rises linearly from 0 to ±10 N·m \
         over 10 s about the anatomical x axis (dorsi/plantarflexing) or y axis (inverting/everting); \
         muscles stay relaxed. The range in each direction is the Euler angle from neutral at \
         10 N·m: DF {df:.1}°, PF {pf:.1}°, inversion {inv:.1}°, eversion {ev:.1}°. ROM norms are \
         maximal ranges of motion, not ranges at a given moment, so the 50 % band is a loose test. \
         For DeMers et al. (2017) the ligament-only subtalar torque at ±20° Euler Y is compared \
         with their non-muscle bushing evaluated at the same Euler angles and projected on the \
         subtalar axis (their +θx read as inversion of a right foot: the lateral border goes down \
         under a right-handed rotation about the anterior axis).\n",
        p.equilibrium_q[0].to_degrees(),
        p.equilibrium_q[1].to_degrees()
    );
    let _ = writeln!(md, "![Experiment 1](passive_moment_angle.svg)\n");
    let _ = writeln!(
        md,
        "Data: `passive_moment_angle.csv` (sweeps), `passive_ramps.csv` (ramps).\n"
    );
}

/// The numbers behind the DeMers et al. check.
fn write_demers_details(md: &mut String, d: &passive::DemersComparison) {
    let _ = writeln!(
        md,
        "DeMers comparison details: at +20° / −20° Euler Y the ligament-only subtalar torque is \
         {:.1} / {:.1} N·m (bushing, projected: {:.1} / {:.1} N·m). About the anatomical y axis alone \
         the ligament moment is {:.1} / {:.1} N·m against |Mx| = {:.1} / {:.1} N·m; that component \
         includes load the two-hinge joint carries as reaction, which is why the projected torque is \
         the measure used (by the y-axis component the model would be stiffer in inversion than \
         in eversion, ratio {:.2}).\n",
        d.model_torque[0], d.model_torque[1], d.demers_torque[0], d.demers_torque[1],
        d.model_moment_y[0], d.model_moment_y[1], d.demers_mx[0], d.demers_mx[1],
        d.model_moment_y[1] / d.model_moment_y[0]
    );
}

/// "Known deviations": each failed check explained from the model's numbers.
fn write_findings(md: &mut String, p: &passive::PassiveResult) {
    let mut findings = Vec::new();
    let at = |c: &passive::MomentAngleCurve, deg: f64| {
        c.points
            .iter()
            .min_by(|a, b| {
                (a.qa.to_degrees() - deg)
                    .abs()
                    .total_cmp(&(b.qa.to_degrees() - deg).abs())
            })
            .copied()
    };
    for (name, c) in [
        ("riener_edrich_rmse_knee0", Some(&p.ankle_sweep)),
        ("riener_edrich_rmse_knee60", p.ankle_sweep_knee60.as_ref()),
    ] {
        if let (true, Some(c)) = (failed(&p.checks, name), c) {
            if let (Some(a), Some(b)) = (at(c, 20.0), at(c, -40.0)) {
                findings.push(format!(
                    "`{name}`: at 20° dorsiflexion the model's passive torque is {:.1} N·m \
                     (ligaments {:.1}, muscles {:.1}) against {:.1} N·m from Riener & Edrich; at 40° \
                     plantarflexion {:.1} against {:.1} N·m. The model is too compliant in \
                     dorsiflexion at this knee angle (the posterior ligaments barely load and the \
                     relaxed triceps surae give most of the torque) and too stiff in deep \
                     plantarflexion.",
                    a.torque[0], a.ligament_torque[0], a.muscle_torque[0], re(20.0, c.knee_angle_deg),
                    b.torque[0], re(-40.0, c.knee_angle_deg)
                ));
            }
        }
    }
    let why = [
        "",
        "Past about 40° of plantarflexion only the stretched dorsiflexors, the ATaFL and the \
         Anderson & Pandy joint-limit torque resist; the model has no stop as stiff as the \
         in-vivo one (the posterior talar process meeting the tibia, the anterior capsule).",
        "",
        "The subtalar joint-limit torque engages only past about 25° and the medial \
         talocalcaneal bands are slack for the first 6° (their recruitment is an estimate).",
    ];
    for (k, n) in ["dorsiflexion", "plantarflexion", "inversion", "eversion"]
        .iter()
        .enumerate()
    {
        let name = format!("rom_{n}_at_10Nm_within_normal");
        if failed(&p.checks, &name) {
            findings.push(format!(
                "`{name}`: {:.1}° at 10 N·m against a normal maximal range of {:.0}°. {}",
                p.ranges_deg[k],
                [20.0, 50.0, 35.0, 15.0][k],
                why[k]
            ));
        }
    }
    if !findings.is_empty() {
        md.push_str("**Known deviations.**\n\n");
        for f in findings {
            let _ = writeln!(md, "- {f}");
        }
        md.push('\n');
    }
}
