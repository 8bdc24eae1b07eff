//! Experiment 3 (supination): its CSV file, figure and report section.

use std::fmt::Write as _;

use super::*;

pub(super) fn write_supination(
    out: &Path,
    s: &supination::SupinationResult,
    md: &mut String,
) -> Result<(), AnkleError> {
    write_csv(out, s)?;
    write_figure(out, s)?;
    write_method(md, s);
    write_tension_table(md, s);
    check_table(md, &s.checks);
    write_findings(md, s);
    Ok(())
}

/// `supination_ligaments.csv`: target and reached orientation, joint angles, required
/// moments and every ligament's tension over time.
fn write_csv(out: &Path, s: &supination::SupinationResult) -> Result<(), AnkleError> {
    let mut header = h(&[
        "time",
        "target_x_deg",
        "target_y_deg",
        "target_z_deg",
        "euler_x_deg",
        "euler_y_deg",
        "euler_z_deg",
        "qa_deg",
        "qs_deg",
        "required_moment_x",
        "required_moment_y",
        "required_moment_z",
    ]);
    let mut cols = vec![s.time.clone()];
    for i in 0..3 {
        cols.push(s.target_euler.iter().map(|e| e[i].to_degrees()).collect());
    }
    for i in 0..3 {
        cols.push(s.euler.iter().map(|e| e[i].to_degrees()).collect());
    }
    cols.push(deg(&s.qa));
    cols.push(deg(&s.qs));
    for i in 0..3 {
        cols.push(s.required_moment.iter().map(|m| m[i]).collect());
    }
    for (n, f) in s.ligament_names.iter().zip(&s.forces) {
        header.push(format!("{n}_force"));
        cols.push(f.clone());
    }
    csv(&out.join("supination_ligaments.csv"), &header, &cols)
}

/// `supination_ligaments.svg`: (a) tensions, (b) orientation against the target.
fn write_figure(out: &Path, s: &supination::SupinationResult) -> Result<(), AnkleError> {
    let mut pa = Panel::new(
        "(a) Ligament tensions (lateral ligaments solid, others dashed)",
        "time (s)",
        "tension (N)",
    );
    for (i, (n, f)) in s.ligament_names.iter().zip(&s.forces).enumerate() {
        let ser = Series::new(n.clone(), s.time.clone(), f.clone(), i);
        pa = pa.with(if supination::LATERAL.contains(&n.as_str()) {
            ser
        } else {
            ser.dashed()
        });
    }
    let mut pb = Panel::new(
        "(b) Foot orientation: reachable target (dashed) and reached",
        "time (s)",
        "foot Euler angle (deg)",
    );
    let ax = ["X (dorsiflexion +)", "Y (inversion +)", "Z (adduction +)"];
    for i in 0..3 {
        pb = pb.with(Series::new(
            format!("reached {}", ax[i]),
            s.time.clone(),
            s.euler.iter().map(|e| e[i].to_degrees()).collect(),
            i,
        ));
        pb = pb.with(
            Series::new(
                format!("target {}", ax[i]),
                s.time.clone(),
                s.target_euler.iter().map(|e| e[i].to_degrees()).collect(),
                i,
            )
            .dashed(),
        );
    }
    svg(
        &out.join("supination_ligaments.svg"),
        "Experiment 3: ligament tensions along a supination (paper Fig. 5)",
        &[pa, pb],
        2,
        (760, 540),
    )
}

fn write_method(md: &mut String, s: &supination::SupinationResult) {
    let cfg = supination::SupinationConfig::default();
    let end = end_euler_deg(&s.euler);
    let _ = writeln!(
        md,
        "## 3. Ligament tensions along a supination (paper Fig. 5)\n"
    );
    let _ = writeln!(
        md,
        "**Method.** Prescribed motion from neutral to the supinated orientation closest to \
         the Euler angles (X, Y, Z) = ({:+.0}°, {:+.0}°, {:+.0}°) — plantarflexion, inversion, \
         adduction — that the two joints can reach: X {:+.1}°, Y {:+.1}°, Z {:+.1}° (ankle \
         {:+.1}°, subtalar {:+.1}°; the requested orientation is {:.2}° from it). The joints move \
         along a quintic smooth step over {:.0} s and hold for {:.1} s, so every sample is \
         reachable (reached at the end: X {:+.1}°, Y {:+.1}°, Z {:+.1}°). Muscles are relaxed \
         (the paper does not give its activations); the ligament Maxwell branches and muscle \
         fibres are integrated along the motion; gravity on.\n",
        cfg.target_deg[0],
        cfg.target_deg[1],
        cfg.target_deg[2],
        s.reached_target[0].to_degrees(),
        s.reached_target[1].to_degrees(),
        s.reached_target[2].to_degrees(),
        s.qa.last().copied().unwrap_or(f64::NAN).to_degrees(),
        s.qs.last().copied().unwrap_or(f64::NAN).to_degrees(),
        s.ik_residual.to_degrees(),
        cfg.duration,
        cfg.hold,
        end[0],
        end[1],
        end[2]
    );
}

/// Each ligament's group, peak tension and tension at the end.
fn write_tension_table(md: &mut String, s: &supination::SupinationResult) {
    md.push_str(
        "| ligament | group | peak tension (N) | tension at end (N) |\n|---|---|---|---|\n",
    );
    for (n, f) in s.ligament_names.iter().zip(&s.forces) {
        let g = if supination::LATERAL.contains(&n.as_str()) {
            "lateral"
        } else if supination::MEDIAL.contains(&n.as_str()) {
            "medial"
        } else {
            "other"
        };
        let _ = writeln!(
            md,
            "| {n} | {g} | {:.1} | {:.1} |",
            f.iter().cloned().fold(0.0, f64::max),
            f.last().copied().unwrap_or(f64::NAN)
        );
    }
    let _ = writeln!(
        md,
        "\n![Experiment 3](supination_ligaments.svg)\n\nData: `supination_ligaments.csv`.\n"
    );
}

/// A ligament that reaches the force cap is named.
fn write_findings(md: &mut String, s: &supination::SupinationResult) {
    let capped: Vec<&String> = s
        .ligament_names
        .iter()
        .zip(&s.forces)
        .filter(|(_, f)| f.iter().any(|v| *v >= 699.999))
        .map(|(n, _)| n)
        .collect();
    if !capped.is_empty() {
        let _ =
            writeln!(
            md,
            "**Finding.** {} reach(es) the 700 N force cap of the paper along this trajectory: \
             the ligament is strained far beyond its toe region at this supination, which is a \
             property of the model's ligament geometry and stiffness to look at.\n",
            capped.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
        );
    }
}
