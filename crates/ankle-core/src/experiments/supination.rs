//! Experiment 3 (paper Fig. 5): ligament tensions along a supination trajectory.
//!
//! The foot is driven (prescribed motion) from neutral to a supinated orientation the two
//! joints can reach: the joint angles closest (inverse kinematics) to the requested Euler angles
//! (X, Y, Z) = (−15°, 25°, 10°) by default — plantarflexion, inversion, adduction — are
//! approached along a quintic smooth step in joint space over `duration`, then held for `hold`.
//! Every sample is reachable; the distance of the requested orientation from the reachable set
//! is reported. Muscles are relaxed; the ligament Maxwell branches and fibre lengths are
//! integrated along the motion.

use super::literature::SIEGLER_SOURCE;
use super::{linspace, smoothstep5, Check, RunOptions};
use crate::error::Result;
use crate::inputs::Inputs;
use crate::kinematics::{euler_xyz, inverse_kinematics};
use crate::model::Model;
use crate::simulate::{prescribe, InitialState, Motion};

#[derive(Debug, Clone, PartialEq)]
pub struct SupinationConfig {
    /// Target anatomical Euler angles (degrees).
    pub target_deg: [f64; 3],
    pub duration: f64,
    pub hold: f64,
    pub samples: usize,
    pub run: RunOptions,
}

impl Default for SupinationConfig {
    fn default() -> Self {
        Self {
            target_deg: [-15.0, 25.0, 10.0],
            duration: 2.0,
            hold: 0.5,
            samples: 126,
            run: RunOptions::default(),
        }
    }
}

/// The lateral collateral ligaments (paper Fig. 5).
pub const LATERAL: [&str; 4] = ["ATaFL", "CFL", "LTaCL", "PTaFL"];
/// The medial (deltoid and medial talocalcaneal) ligaments.
pub const MEDIAL: [&str; 5] = ["PTiTaL", "TiCL", "MTaCL", "ATiTaL", "TiNL"];

#[derive(Debug, Clone, PartialEq)]
pub struct SupinationResult {
    pub time: Vec<f64>,
    /// Reachable target path and reached Euler angles (rad).
    pub target_euler: Vec<[f64; 3]>,
    pub euler: Vec<[f64; 3]>,
    pub qa: Vec<f64>,
    pub qs: Vec<f64>,
    /// Angle between the requested orientation and the closest reachable one (rad).
    pub ik_residual: f64,
    /// The reachable orientation the motion ends at (rad).
    pub reached_target: [f64; 3],
    pub ligament_names: Vec<String>,
    /// `forces[l][k]`: tension of ligament `l` at time `k` (N).
    pub forces: Vec<Vec<f64>>,
    /// Moment the motion requires, anatomical axes (N·m), per time.
    pub required_moment: Vec<[f64; 3]>,
    pub checks: Vec<Check>,
}

/// Run experiment 3.
pub fn run(model: &Model, cfg: &SupinationConfig) -> Result<SupinationResult> {
    let total = cfg.duration + cfg.hold;
    let time = linspace(0.0, total, cfg.samples);
    let goal = inverse_kinematics(model, cfg.target_deg.map(f64::to_radians), None)?;
    let (qa, qs): (Vec<f64>, Vec<f64>) = time
        .iter()
        .map(|&t| {
            let s = smoothstep5(t / cfg.duration);
            (s * goal.qa, s * goal.qs)
        })
        .unzip();
    let target: Vec<[f64; 3]> = qa
        .iter()
        .zip(&qs)
        .map(|(&a, &b)| euler_xyz(model, a, b))
        .collect();
    let reached_target = euler_xyz(model, goal.qa, goal.qs);
    let ik_residual = goal.residual;
    let motion = Motion {
        times: time.clone(),
        qa,
        qs,
    };
    let inputs = Inputs::none(model.n_muscles());
    let opts = cfg.run.simulation(InitialState::Equilibrium { q: None });
    let r = prescribe(model, &motion, &inputs, &time, &opts)?;
    let col = |c: &str| r.column(c).unwrap_or_default();
    let (ex, ey, ez) = (col("euler_x"), col("euler_y"), col("euler_z"));
    let (mx, my, mz) = (
        col("required_moment_x"),
        col("required_moment_y"),
        col("required_moment_z"),
    );
    let ligament_names: Vec<String> = model.ligaments.iter().map(|l| l.name.clone()).collect();
    let forces: Vec<Vec<f64>> = ligament_names
        .iter()
        .map(|n| col(&format!("{n}.force")))
        .collect();
    let checks = supination_checks(model, &ligament_names, &forces);
    Ok(SupinationResult {
        euler: (0..r.n_times).map(|k| [ex[k], ey[k], ez[k]]).collect(),
        required_moment: (0..r.n_times).map(|k| [mx[k], my[k], mz[k]]).collect(),
        qa: col("qa"),
        qs: col("qs"),
        time,
        target_euler: target,
        ik_residual,
        reached_target,
        ligament_names,
        forces,
        checks,
    })
}

/// Lateral over medial load, no ligament at its cap, the lateral ones taut at the end.
fn supination_checks(model: &Model, ligament_names: &[String], forces: &[Vec<f64>]) -> Vec<Check> {
    let peak = |names: &[&str]| -> f64 {
        names
            .iter()
            .filter_map(|n| ligament_names.iter().position(|m| m == n))
            .map(|i| forces[i].iter().cloned().fold(0.0, f64::max))
            .sum()
    };
    let (lat, med) = (peak(&LATERAL), peak(&MEDIAL));
    let mut checks = vec![Check::greater(
        "lateral_ligaments_carry_load",
        lat,
        med,
        "N",
        format!(
            "Sum of peak tensions of the lateral ligaments ({}) (model value) must exceed that of \
             the medial ones ({}) (reference column) along the supination. {SIEGLER_SOURCE}",
            LATERAL.join(", "),
            MEDIAL.join(", ")
        ),
    )];
    let cap = model
        .ligaments
        .iter()
        .map(|l| l.params.max_force)
        .fold(f64::INFINITY, f64::min);
    let peak_any = forces
        .iter()
        .flat_map(|f| f.iter().copied())
        .fold(0.0, f64::max);
    checks.push(
        Check::less(
            "no_ligament_at_cap",
            peak_any,
            cap,
            "N",
            format!(
                "Largest tension of any ligament along the supination (model value) must stay \
                 below the force cap ({cap:.0} N, reference column): a capped ligament is \
                 strained past any data its law was fitted on."
            ),
        )
        .consistency(),
    );
    for name in ["ATaFL", "CFL", "LTaCL"] {
        let end = ligament_names
            .iter()
            .position(|m| m == name)
            .and_then(|i| forces[i].last().copied())
            .unwrap_or(f64::NAN);
        checks.push(Check::greater(
            &format!("{name}_taut_at_supination"),
            end,
            1.0,
            "N",
            format!("{name} tension at the end of the supination (held pose) must exceed 1 N."),
        ));
    }
    checks
}
