//! Experiment 2 (active muscles): its CSV file, figure and report section.

use std::fmt::Write as _;

use super::*;

pub(super) fn write_active(
    out: &Path,
    a: &active::ActiveResult,
    md: &mut String,
) -> Result<(), AnkleError> {
    write_motions_csv(out, a)?;
    write_figure(out, a)?;
    write_method(md);
    write_leverage_table(md, a);
    write_groups(md, a);
    check_table(md, &a.checks);
    write_deviations(md, a);
    Ok(())
}

/// `active_motions.csv`: every case's and the baseline's Euler angles over time.
fn write_motions_csv(out: &Path, a: &active::ActiveResult) -> Result<(), AnkleError> {
    let mut header = vec!["time".to_string()];
    let mut cols = vec![a.baseline.time.clone()];
    for c in a.cases.iter().chain(std::iter::once(&a.baseline)) {
        let tag = if c.letter == "0" {
            "baseline".to_string()
        } else {
            c.letter.clone()
        };
        for (i, ax) in ["x", "y", "z"].iter().enumerate() {
            header.push(format!("{tag}_euler_{ax}_deg"));
            cols.push(c.euler.iter().map(|e| e[i].to_degrees()).collect());
        }
    }
    csv(&out.join("active_motions.csv"), &header, &cols)
}

/// `active_motions.svg`: one panel per case, against the run without excitation.
fn write_figure(out: &Path, a: &active::ActiveResult) -> Result<(), AnkleError> {
    let axes = ["X (dorsiflexion +)", "Y (inversion +)", "Z (adduction +)"];
    let panels: Vec<Panel> = a
        .cases
        .iter()
        .map(|c| {
            let mut p = Panel::new(
                format!("Case {}: {}", c.letter, c.title),
                "time (s)",
                "foot Euler angle (deg)",
            );
            for i in 0..3 {
                p = p.with(Series::new(
                    format!("Euler {}", axes[i]),
                    c.time.clone(),
                    c.euler.iter().map(|e| e[i].to_degrees()).collect(),
                    i,
                ));
            }
            for i in 0..3 {
                p = p.with(
                    Series::new(
                        if i == 0 {
                            "no excitation (X, Y, Z)".to_string()
                        } else {
                            String::new()
                        },
                        a.baseline.time.clone(),
                        a.baseline.euler.iter().map(|e| e[i].to_degrees()).collect(),
                        i,
                    )
                    .dashed(),
                );
            }
            p
        })
        .collect();
    svg(
        &out.join("active_motions.svg"),
        "Experiment 2: foot motion under muscle activation, cases A-F (paper Fig. 4)",
        &panels,
        3,
        (560, 420),
    )
}

fn write_method(md: &mut String) {
    let cfg = active::ActiveConfig::default();
    let _ = writeln!(md, "## 2. Active motions (paper Fig. 4)\n");
    let _ = writeln!(
        md,
        "**Method.** Each case steps the excitation of a muscle group from 0 to {:.1} at \
         t = {:.1} s (rise {:.0} ms, then through each muscle's first-order activation filter) and \
         simulates {:.0} s from rest at neutral with gravity on; the other muscles stay relaxed. \
         The dashed lines are the same run without excitation: gravity and the passive tissues \
         move the foot from neutral as well, so each check is made twice, on the Euler angle at \
         the end and on its difference from this baseline. The groups follow from the moment \
         arms at neutral (table below; r = −∂l/∂q): A every muscle with a plantarflexing ankle \
         arm, B every dorsiflexor, C every muscle with an inverting subtalar arm of at least \
         {:.0} mm (smaller arms, as of the triceps surae, make a muscle a plantarflexor first), D \
         the dorsiflexors with an everting arm. No joint axis is vertical, so adduction comes \
         from the axes' inclination: the Euler-angle arms Σⱼ ∂Eᵢ/∂qⱼ·rⱼ (the Euler rates a unit \
         tension drives if both joints yield equally per unit torque) pick E and F as the muscles \
         with an adduction arm of at least ±{:.0} mm whose sagittal arm stays below {:.0} mm.\n",
        cfg.level,
        cfg.step_time,
        cfg.rise_time * 1e3,
        cfg.duration,
        active::CLEAR_ARM * 1e3,
        active::CLEAR_ARM * 1e3,
        active::SMALL_SAGITTAL_ARM * 1e3
    );
}

/// Each muscle's moment arms at neutral and the cases it is in.
fn write_leverage_table(md: &mut String, a: &active::ActiveResult) {
    md.push_str("| muscle | r ankle (mm) | r subtalar (mm) | moment/N x, y, z (mm) | Euler arms X, Y, Z (mm) | in cases |\n|---|---|---|---|---|---|\n");
    for l in &a.leverage {
        let cases: Vec<&str> = a
            .cases
            .iter()
            .filter(|c| c.muscles.contains(&l.name))
            .map(|c| c.letter.as_str())
            .collect();
        let m = l.moment_per_newton;
        let e = l.euler_arm;
        let _ = writeln!(
            md,
            "| {} | {:+.1} | {:+.1} | {:+.1}, {:+.1}, {:+.1} | {:+.1}, {:+.1}, {:+.1} | {} |",
            l.name,
            l.r_ankle * 1e3,
            l.r_subtalar * 1e3,
            m[0] * 1e3,
            m[1] * 1e3,
            m[2] * 1e3,
            e[0] * 1e3,
            e[1] * 1e3,
            e[2] * 1e3,
            cases.join(" ")
        );
    }
}

/// The rule behind each case's muscle group, and where each run ends.
fn write_groups(md: &mut String, a: &active::ActiveResult) {
    md.push_str("\nGroups:\n\n");
    for (r, c) in a.rules.iter().zip(&a.cases) {
        let end = end_euler_deg(&c.euler);
        let _ = writeln!(
            md,
            "- {r} → {} (end: X {:+.1}°, Y {:+.1}°, Z {:+.1}°)",
            c.muscles.join(", "),
            end[0],
            end[1],
            end[2]
        );
    }
    let b = end_euler_deg(&a.baseline.euler);
    let _ = writeln!(
        md,
        "- no excitation → end: X {:+.1}°, Y {:+.1}°, Z {:+.1}°\n",
        b[0], b[1], b[2]
    );
    let _ = writeln!(
        md,
        "![Experiment 2](active_motions.svg)\n\nData: `active_motions.csv`.\n"
    );
}

/// "Known deviations": why a case can move the foot the other way.
fn write_deviations(md: &mut String, a: &active::ActiveResult) {
    let fails: Vec<&Check> = a.checks.iter().filter(|c| !c.passed).collect();
    if !fails.is_empty() {
        md.push_str("**Known deviations.**\n\n");
        for c in fails {
            let _ = writeln!(
                md,
                "- `{}`: {:+.1}°. Muscles that act out of the sagittal plane in this model also \
                 plantar- or dorsiflex strongly, and plantarflexion about the inclined ankle axis \
                 adducts the foot; together with the drift without excitation (which the \
                 `_vs_baseline` check removes) this can outweigh the intended direction.",
                c.name, c.model_value
            );
        }
        md.push('\n');
    }
}
