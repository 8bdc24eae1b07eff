//! Experiment 4 (robot trial): its CSV file, figure and report section.

use std::fmt::Write as _;

use super::*;

pub(super) fn write_robot(
    out: &Path,
    r: &robot_trial::RobotTrialResult,
    src: &str,
    synthetic: bool,
    md: &mut String,
) -> Result<(), AnkleError> {
    write_csv(out, r)?;
    write_figure(out, r, synthetic)?;
    write_method(md, r, src, synthetic);
    if !r.checks.is_empty() {
        check_table(md, &r.checks);
    }
    Ok(())
}

const AXES: [&str; 3] = ["X (dorsiflexion +)", "Y (inversion +)", "Z (adduction +)"];

/// `robot_trial.csv`: the trial's moments, measured and model Euler angles.
fn write_csv(out: &Path, r: &robot_trial::RobotTrialResult) -> Result<(), AnkleError> {
    let header = h(&[
        "time",
        "moment_x",
        "moment_y",
        "moment_z",
        "measured_euler_x_deg",
        "measured_euler_y_deg",
        "measured_euler_z_deg",
        "model_euler_x_deg",
        "model_euler_y_deg",
        "model_euler_z_deg",
    ]);
    let mut cols = vec![r.time.clone()];
    for i in 0..3 {
        cols.push(r.moment.iter().map(|m| m[i]).collect());
    }
    for i in 0..3 {
        cols.push(r.measured_deg.iter().map(|m| m[i]).collect());
    }
    for i in 0..3 {
        cols.push(r.model_deg.iter().map(|m| m[i]).collect());
    }
    csv(&out.join("robot_trial.csv"), &header, &cols)
}

/// `robot_trial.svg`: model against measured angles, and the applied moments.
fn write_figure(
    out: &Path,
    r: &robot_trial::RobotTrialResult,
    synthetic: bool,
) -> Result<(), AnkleError> {
    let ax = AXES;
    let mut pa = Panel::new(
        "(a) Foot orientation: measured (dashed) and model (solid)",
        "time (s)",
        "foot Euler angle (deg)",
    );
    for i in 0..3 {
        pa = pa.with(Series::new(
            format!("model {}", ax[i]),
            r.time.clone(),
            r.model_deg.iter().map(|e| e[i]).collect(),
            i,
        ));
        pa = pa.with(
            Series::new(
                format!("measured {}", ax[i]),
                r.time.clone(),
                r.measured_deg.iter().map(|e| e[i]).collect(),
                i,
            )
            .dashed(),
        );
    }
    let mut pb = Panel::new(
        "(b) Applied moments (from the trial)",
        "time (s)",
        "moment (N·m)",
    );
    let mx = [
        "M_x (dorsiflexing +)",
        "M_y (inverting +)",
        "M_z (adducting +)",
    ];
    for i in 0..3 {
        pb = pb.with(Series::new(
            mx[i],
            r.time.clone(),
            r.moment.iter().map(|m| m[i]).collect(),
            i,
        ));
    }
    let title = if synthetic {
        "Experiment 4: robot trial (SYNTHETIC data) — model vs 'measured' (paper Fig. 6)"
    } else {
        "Experiment 4: robot trial — model vs measured (paper Fig. 6)"
    };
    svg(
        &out.join("robot_trial.svg"),
        title,
        &[pa, pb],
        1,
        (1000, 430),
    )
}

/// The section's method, its RMSE table and the figure link.
fn write_method(md: &mut String, r: &robot_trial::RobotTrialResult, src: &str, synthetic: bool) {
    let ax = AXES;
    let _ = writeln!(md, "## 4. Robot-trial comparison (paper Fig. 6)\n");
    let _ = writeln!(
        md,
        "**Method.** The trial's moments (anatomical axes about the reference point) are applied \
         to the model as a piecewise-linear input (forward simulation, relaxed muscles, gravity \
         on, starting at the static equilibrium under the first sample's moment) and the model's \
         foot Euler angles are compared with the measured ones, sample by sample. Trial: `{src}` \
         ({} samples, {:.1} s).{}\n",
        r.time.len(),
        r.time.last().copied().unwrap_or(0.0) - r.time[0],
        if synthetic {
            " **The paper's trial data are not public: this trial is synthetic**, made by the \
             model itself (smooth multi-sine moments; the 'measured' angles are the model's plus a \
             constant offset and Gaussian noise, the moments carry noise too). It tests the \
             pipeline, not the model; use `--trial FILE` for real data."
        } else {
            ""
        }
    );
    md.push_str("| axis | RMSE (deg) | mean difference model − measured (deg) |\n|---|---|---|\n");
    #[allow(clippy::needless_range_loop)]
    for i in 0..3 {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:+.3} |",
            ax[i], r.rmse_deg[i], r.bias_deg[i]
        );
    }
    let _ = writeln!(
        md,
        "\n![Experiment 4](robot_trial.svg)\n\nData: `robot_trial.csv`.\n"
    );
}
