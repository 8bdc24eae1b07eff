//! Experiment 1 (paper Fig. 3b): passive moment-displacement.
//!
//! (a) Quasi-static moment-angle curves: for a grid of joint angles the state at rest (fibres in
//! equilibrium at zero activation, Maxwell branches relaxed) is evaluated and the passive
//! element torques are read. Gravity is not part of the element torque.
//! (b) Slow moment ramps: an external moment 0 → ±`ramp_peak` about the anatomical x axis
//! (dorsi/plantarflexing) and y axis (inverting/everting) over `ramp_duration`, applied to a
//! copy of the model with gravity switched off, starting from the passive equilibrium.

use nalgebra::Vector3;

use super::literature::{
    demers_moment, riener_edrich_dorsiflexing_moment, DEMERS_SOURCE, RIENER_EDRICH_RANGE_DEG,
    RIENER_EDRICH_SOURCE, ROM_NORMS_DEG, ROM_SOURCE,
};
use super::{interp, linspace, rmse, Check, RunOptions};
use crate::error::Result;
use crate::inputs::Inputs;
use crate::kinematics::{euler_xyz, pose};
use crate::model::Model;
use crate::simulate::{rest_state, simulate, InitialState, SimulationResult};
use crate::system::AnkleSystem;

/// Settings of the passive experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveConfig {
    /// Ankle sweep (degrees, dorsiflexion +), subtalar held at 0.
    pub ankle_range_deg: [f64; 2],
    /// Subtalar sweep (degrees, inversion +), ankle held at 0.
    pub subtalar_range_deg: [f64; 2],
    /// Grid step of both sweeps (degrees).
    pub step_deg: f64,
    /// Peak of the moment ramps (N·m) and their duration (s).
    pub ramp_peak: f64,
    pub ramp_duration: f64,
    /// Output samples per ramp.
    pub ramp_samples: usize,
    pub run: RunOptions,
}

impl Default for PassiveConfig {
    fn default() -> Self {
        Self {
            ankle_range_deg: [-50.0, 25.0],
            subtalar_range_deg: [-20.0, 35.0],
            step_deg: 1.0,
            ramp_peak: 10.0,
            ramp_duration: 10.0,
            ramp_samples: 201,
            run: RunOptions::default(),
        }
    }
}

/// Passive element loads at one pose (at rest, zero activation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuasiStaticPoint {
    /// Joint angles (rad).
    pub qa: f64,
    pub qs: f64,
    /// Foot Euler angles, anatomical (rad).
    pub euler: [f64; 3],
    /// Generalised element torque about the ankle and subtalar axes (N·m; ankle + dorsiflexing,
    /// subtalar + inverting): all elements and the joint limits, ligaments only, muscles only
    /// (the joint limits' share is the rest).
    pub torque: [f64; 2],
    pub ligament_torque: [f64; 2],
    pub muscle_torque: [f64; 2],
    /// Net element moment about the reference point, anatomical axes (N·m): all, ligaments only.
    pub moment: [f64; 3],
    pub ligament_moment: [f64; 3],
}

/// One quasi-static sweep over a joint.
#[derive(Debug, Clone, PartialEq)]
pub struct MomentAngleCurve {
    pub label: String,
    /// Knee flexion the model's gastrocnemius is placed for (degrees).
    pub knee_angle_deg: f64,
    pub points: Vec<QuasiStaticPoint>,
}

/// One slow moment ramp (forward simulation).
#[derive(Debug, Clone, PartialEq)]
pub struct MomentRamp {
    pub label: String,
    /// Anatomical axis of the applied moment: 0 = x (dorsiflexing +), 1 = y (inverting +).
    pub axis: usize,
    /// +1 or −1: direction of the ramp.
    pub direction: f64,
    pub time: Vec<f64>,
    /// Applied moment about `axis` (N·m, signed).
    pub moment: Vec<f64>,
    /// Foot Euler angles (rad).
    pub euler: Vec<[f64; 3]>,
    pub qa: Vec<f64>,
    pub qs: Vec<f64>,
}

impl MomentRamp {
    /// Displacement along the ramp's own axis at the end, in the ramp's direction (degrees).
    pub fn final_range_deg(&self) -> f64 {
        let e = self.euler.last().copied().unwrap_or([f64::NAN; 3]);
        self.direction * e[self.axis].to_degrees()
    }
}

/// Ligament-only loads at ±20° inversion/eversion vs the DeMers et al. (2017) bushing.
///
/// The poses: ankle at 0, subtalar angle where the foot's Euler Y is +20° / −20°. The bushing
/// is evaluated at the pose's Euler angles (OpenSim θx ↔ our Y inversion, θy ↔ Z adduction,
/// θz ↔ X dorsiflexion; +θx read as inversion) and its restoring moment vector is projected on
/// the subtalar axis: the torque it would exert on the subtalar joint, comparable to the
/// model's ligament torque about that joint (the components of a moment across the axes are
/// carried by the joint in a two-hinge model).
#[derive(Debug, Clone, PartialEq)]
pub struct DemersComparison {
    /// Subtalar angles (rad) of the +20° and −20° poses.
    pub qs_at: [f64; 2],
    /// Euler angles (deg) of these poses.
    pub euler_deg: [[f64; 3]; 2],
    /// |ligament torque about the subtalar axis| (N·m) at inversion, eversion.
    pub model_torque: [f64; 2],
    /// |DeMers restoring moment projected on the subtalar axis| (N·m) at inversion, eversion.
    pub demers_torque: [f64; 2],
    /// |ligament moment about the anatomical y axis| (N·m) (for information).
    pub model_moment_y: [f64; 2],
    /// |DeMers Mx(±20°)| alone (N·m) (for information).
    pub demers_mx: [f64; 2],
}

#[derive(Debug, Clone, PartialEq)]
pub struct PassiveResult {
    pub ankle_sweep: MomentAngleCurve,
    pub subtalar_sweep: MomentAngleCurve,
    /// The same ankle sweep for a model at 60° knee flexion, when given.
    pub ankle_sweep_knee60: Option<MomentAngleCurve>,
    /// Passive equilibrium with gravity off (start of the ramps), joint angles (rad).
    pub equilibrium_q: [f64; 2],
    pub ramps: Vec<MomentRamp>,
    /// Ranges at the ramp peak (deg): dorsiflexion, plantarflexion, inversion, eversion.
    pub ranges_deg: [f64; 4],
    /// Passive stiffness −dτ/dqa at +15° (DF) and −15° (PF) ankle angle (N·m/rad).
    pub stiffness_at_15: [f64; 2],
    pub demers: DemersComparison,
    pub checks: Vec<Check>,
}

/// Passive loads at joint angles `q` (rad): zero activation, fibres in equilibrium.
pub fn quasi_static_point(model: &Model, q: [f64; 2]) -> Result<QuasiStaticPoint> {
    let inputs = Inputs::none(model.n_muscles());
    let x = rest_state(model, &inputs, 0.0, q)?;
    let mut sys = AnkleSystem::new(model, &inputs);
    sys.evaluate(0.0, &x, None);
    let e = &sys.eval;
    let mut lt = [0.0; 2];
    let mut lm = Vector3::zeros();
    for (i, pk) in e.ligament_paths().iter().enumerate() {
        let f = e.ligament_forces[i];
        lt[0] -= f * pk.dl_dq[0];
        lt[1] -= f * pk.dl_dq[1];
        lm += pk.moment_per_newton * f;
    }
    let s = model.anatomical_sign;
    let m = e.element_moment;
    let limit = model.joint_limits.map_or([0.0; 2], |j| j.torque(q));
    Ok(QuasiStaticPoint {
        qa: q[0],
        qs: q[1],
        euler: euler_xyz(model, q[0], q[1]),
        torque: e.element_torque,
        ligament_torque: lt,
        muscle_torque: [
            e.element_torque[0] - lt[0] - limit[0],
            e.element_torque[1] - lt[1] - limit[1],
        ],
        moment: [m.x * s.x, m.y * s.y, m.z * s.z],
        ligament_moment: [lm.x * s.x, lm.y * s.y, lm.z * s.z],
    })
}

fn grid(range_deg: [f64; 2], step_deg: f64) -> Vec<f64> {
    let n = ((range_deg[1] - range_deg[0]) / step_deg).round() as usize + 1;
    linspace(range_deg[0], range_deg[1], n)
}

/// Knee flexion (deg) a model's gastrocnemius origins are placed for (0 when not stated).
pub fn knee_angle_deg(model: &Model) -> f64 {
    model.spec.knee_angle_deg.as_ref().map_or(0.0, |n| n.value)
}

/// Quasi-static sweep of one joint (`joint` 0 = ankle, 1 = subtalar), the other at 0.
pub fn sweep(
    model: &Model,
    joint: usize,
    range_deg: [f64; 2],
    step_deg: f64,
) -> Result<MomentAngleCurve> {
    let mut points = Vec::new();
    for d in grid(range_deg, step_deg) {
        let mut q = [0.0, 0.0];
        q[joint] = d.to_radians();
        points.push(quasi_static_point(model, q)?);
    }
    let knee = knee_angle_deg(model);
    Ok(MomentAngleCurve {
        label: format!(
            "{} sweep, knee {knee:.0}°",
            if joint == 0 { "ankle" } else { "subtalar" }
        ),
        knee_angle_deg: knee,
        points,
    })
}

/// RMSE (N·m) of the model's passive ankle torque against Riener & Edrich over their range.
pub fn riener_edrich_rmse(curve: &MomentAngleCurve) -> (f64, usize) {
    let [lo, hi] = RIENER_EDRICH_RANGE_DEG;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for p in &curve.points {
        let d = p.qa.to_degrees();
        if d >= lo - 1e-9 && d <= hi + 1e-9 {
            a.push(p.torque[0]);
            b.push(riener_edrich_dorsiflexing_moment(d, curve.knee_angle_deg));
        }
    }
    (rmse(&a, &b), a.len())
}

/// Passive stiffness −dτ_ankle/dqa (N·m/rad) at ankle angle `deg` (central difference, ±1°).
fn stiffness_at(model: &Model, deg: f64) -> Result<f64> {
    let h = 1.0f64.to_radians();
    let q = deg.to_radians();
    let p = quasi_static_point(model, [q + h, 0.0])?;
    let m = quasi_static_point(model, [q - h, 0.0])?;
    Ok(-(p.torque[0] - m.torque[0]) / (2.0 * h))
}

fn ramp(
    model: &Model,
    q0: [f64; 2],
    axis: usize,
    direction: f64,
    cfg: &PassiveConfig,
) -> Result<MomentRamp> {
    let mut end = [0.0; 3];
    end[axis] = direction * cfg.ramp_peak;
    let (t_out, r) = simulate_ramp(
        model,
        q0,
        end,
        cfg.ramp_duration,
        cfg.ramp_samples,
        &cfg.run,
    )?;
    let col = |c: &str| r.column(c).unwrap_or_default();
    let (ex, ey, ez) = (col("euler_x"), col("euler_y"), col("euler_z"));
    let names = ["dorsiflexing", "plantarflexing", "inverting", "everting"];
    let idx = axis * 2 + usize::from(direction < 0.0);
    Ok(MomentRamp {
        label: format!("{} moment ramp 0 → {:+.0} N·m", names[idx], end[axis]),
        axis,
        direction,
        moment: t_out
            .iter()
            .map(|t| end[axis] * t / cfg.ramp_duration)
            .collect(),
        time: t_out,
        euler: (0..r.n_times).map(|k| [ex[k], ey[k], ez[k]]).collect(),
        qa: col("qa"),
        qs: col("qs"),
    })
}

/// A forward run from rest at `q0` under an external moment rising linearly from 0 to `end`
/// (anatomical axes, N·m) over `duration`, muscles relaxed; returns the output times and run.
pub(super) fn simulate_ramp(
    model: &Model,
    q0: [f64; 2],
    end: [f64; 3],
    duration: f64,
    samples: usize,
    run: &RunOptions,
) -> Result<(Vec<f64>, SimulationResult)> {
    let inputs = Inputs {
        times: vec![0.0, duration],
        n_muscles: model.n_muscles(),
        excitation: vec![],
        moment: vec![0.0, 0.0, 0.0, end[0], end[1], end[2]],
    };
    let t_out = linspace(0.0, duration, samples);
    let opts = run.simulation(InitialState::Equilibrium { q: Some(q0) });
    let r = simulate(model, &inputs, &t_out, &opts)?;
    Ok((t_out, r))
}

/// The model with gravity off (the tissues alone, the foot's weight supported) and its passive
/// equilibrium, where the moment ramps start.
pub(super) fn tissue_only(model: &Model) -> Result<(Model, [f64; 2])> {
    let mut m0 = model.clone();
    m0.gravity = Vector3::zeros();
    let eq =
        crate::simulate::equilibrium_angles(&m0, &Inputs::none(m0.n_muscles()), 0.0, [0.0, 0.0])?;
    Ok((m0, eq))
}

/// Subtalar angle (ankle at 0) where the foot's Euler Y equals `target` (rad), by bisection.
fn subtalar_for_inversion(model: &Model, target: f64) -> f64 {
    let (mut lo, mut hi) = (-1.2f64, 1.2f64);
    let f = |qs: f64| euler_xyz(model, 0.0, qs)[1] - target;
    let increasing = f(hi) > f(lo);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == increasing {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

fn demers_comparison(model: &Model) -> Result<DemersComparison> {
    let th = 20.0f64.to_radians();
    let mut out = DemersComparison {
        qs_at: [0.0; 2],
        euler_deg: [[0.0; 3]; 2],
        model_torque: [0.0; 2],
        demers_torque: [0.0; 2],
        model_moment_y: [0.0; 2],
        demers_mx: [demers_moment(0, th).abs(), demers_moment(0, -th).abs()],
    };
    let s = model.anatomical_sign;
    for (k, sgn) in [1.0, -1.0].into_iter().enumerate() {
        let qs = subtalar_for_inversion(model, sgn * th);
        let p = quasi_static_point(model, [0.0, qs])?;
        let e = p.euler;
        // Restoring bushing moment in anatomical axes (x DF, y inversion, z adduction).
        let m = Vector3::new(
            -demers_moment(2, e[0]),
            -demers_moment(0, e[1]),
            -demers_moment(1, e[2]),
        );
        let axis = pose(model, 0.0, qs).subtalar_axis;
        let axis = Vector3::new(axis.x * s.x, axis.y * s.y, axis.z * s.z);
        out.qs_at[k] = qs;
        out.euler_deg[k] = e.map(f64::to_degrees);
        out.model_torque[k] = p.ligament_torque[1].abs();
        out.demers_torque[k] = m.dot(&axis).abs();
        out.model_moment_y[k] = p.ligament_moment[1].abs();
    }
    Ok(out)
}

/// Run experiment 1. `knee60`: the same model with the gastrocnemius placed for 60° knee
/// flexion (for the second Riener & Edrich comparison), if available.
pub fn run(model: &Model, knee60: Option<&Model>, cfg: &PassiveConfig) -> Result<PassiveResult> {
    let ankle_sweep = sweep(model, 0, cfg.ankle_range_deg, cfg.step_deg)?;
    let subtalar_sweep = sweep(model, 1, cfg.subtalar_range_deg, cfg.step_deg)?;
    let ankle_sweep_knee60 = match knee60 {
        Some(m) => Some(sweep(m, 0, cfg.ankle_range_deg, cfg.step_deg)?),
        None => None,
    };

    // Ramps: gravity off, so that the moment-angle relation is that of the tissues alone.
    let (m0, eq) = tissue_only(model)?;
    let mut ramps = Vec::new();
    for axis in 0..2 {
        for dir in [1.0, -1.0] {
            ramps.push(ramp(&m0, eq, axis, dir, cfg)?);
        }
    }
    let ranges_deg = [
        ramps[0].final_range_deg(),
        ramps[1].final_range_deg(),
        ramps[2].final_range_deg(),
        ramps[3].final_range_deg(),
    ];
    let stiffness_at_15 = [stiffness_at(model, 15.0)?, stiffness_at(model, -15.0)?];
    let demers = demers_comparison(model)?;
    let mut checks = riener_edrich_checks(&ankle_sweep, ankle_sweep_knee60.as_ref());
    stiffness_and_range_checks(&ankle_sweep, stiffness_at_15, ranges_deg, cfg, &mut checks);
    demers_checks(&demers, &mut checks);
    Ok(PassiveResult {
        ankle_sweep,
        subtalar_sweep,
        ankle_sweep_knee60,
        equilibrium_q: eq,
        ramps,
        ranges_deg,
        stiffness_at_15,
        demers,
        checks,
    })
}

/// Riener & Edrich's passive ankle moment: the RMSE at each knee angle swept.
fn riener_edrich_checks(
    ankle_sweep: &MomentAngleCurve,
    ankle_sweep_knee60: Option<&MomentAngleCurve>,
) -> Vec<Check> {
    let mut checks = Vec::new();
    let [lo, hi] = RIENER_EDRICH_RANGE_DEG;
    let (e0, n0) = riener_edrich_rmse(ankle_sweep);
    checks.push(Check::absolute(
        "riener_edrich_rmse_knee0",
        e0,
        0.0,
        5.0,
        "N·m",
        format!(
            "RMSE of the passive ankle torque (all elements, about the ankle axis, subtalar 0) vs \
             Riener & Edrich at knee {:.0}°, ankle {lo:.0}…{hi:+.0}° ({n0} points). {RIENER_EDRICH_SOURCE}",
            ankle_sweep.knee_angle_deg
        ),
    ));
    if let Some(c) = ankle_sweep_knee60 {
        let (e, n) = riener_edrich_rmse(c);
        checks.push(Check::absolute(
            "riener_edrich_rmse_knee60",
            e,
            0.0,
            5.0,
            "N·m",
            format!(
                "As above with the knee-{:.0}° model (gastrocnemius origins for that knee angle), \
                 {n} points.",
                c.knee_angle_deg
            ),
        ));
    }
    checks
}

/// The shape of the passive curves: stiffer in dorsiflexion, the ranges' order, the ranges
/// at the ramp's peak inside the normal maximal ones.
fn stiffness_and_range_checks(
    ankle_sweep: &MomentAngleCurve,
    stiffness_at_15: [f64; 2],
    ranges_deg: [f64; 4],
    cfg: &PassiveConfig,
    checks: &mut Vec<Check>,
) {
    let h = 1.0;
    let re_k = |d: f64| {
        -(riener_edrich_dorsiflexing_moment(d + h, ankle_sweep.knee_angle_deg)
            - riener_edrich_dorsiflexing_moment(d - h, ankle_sweep.knee_angle_deg))
            / (2.0 * h.to_radians())
    };
    let re_ratio = re_k(15.0) / re_k(-15.0);
    checks.push(Check::greater(
        "df_stiffer_than_pf_slope",
        stiffness_at_15[0] / stiffness_at_15[1],
        1.0,
        "ratio",
        format!(
            "Passive stiffness −dτ/dqa at +15° (DF) over that at −15° (PF): {:.1} / {:.1} N·m/rad; \
             must exceed 1 (Riener & Edrich give {re_ratio:.1}).",
            stiffness_at_15[0], stiffness_at_15[1]
        ),
    ));
    checks.push(Check::less(
        "df_range_smaller_than_pf_range",
        ranges_deg[0],
        ranges_deg[1],
        "deg",
        format!(
            "Dorsiflexion reached at +{p:.0} N·m (model value) must be smaller than the \
             plantarflexion reached at −{p:.0} N·m (reference column); gravity off.",
            p = cfg.ramp_peak
        ),
    ));
    checks.push(Check::greater(
        "inversion_range_larger_than_eversion_range",
        ranges_deg[2],
        ranges_deg[3],
        "deg",
        format!(
            "Inversion reached at +{p:.0} N·m (model value) must exceed the eversion reached at \
             −{p:.0} N·m (reference column); gravity off.",
            p = cfg.ramp_peak
        ),
    ));
    let rom_names = ["dorsiflexion", "plantarflexion", "inversion", "eversion"];
    for k in 0..4 {
        checks.push(Check::less(
            &format!(
                "rom_{}_at_{:.0}Nm_within_normal",
                rom_names[k], cfg.ramp_peak
            ),
            ranges_deg[k],
            ROM_NORMS_DEG[k],
            "deg",
            format!(
                "{} (Euler angle from neutral) at the end of the {:.0} N·m ramp must stay inside \
                 the normal maximal range (reference column): a load well inside what a \
                 rehabilitation robot applies must not take a healthy foot past it. {ROM_SOURCE}",
                rom_names[k], cfg.ramp_peak
            ),
        ));
    }
}

/// DeMers et al.'s subtalar bushing against the ligament-only torque.
fn demers_checks(demers: &DemersComparison, checks: &mut Vec<Check>) {
    for (k, dir) in ["inversion", "eversion"].iter().enumerate() {
        checks.push(Check::order_of_magnitude(
            &format!("demers_ligament_torque_{dir}_20deg"),
            demers.model_torque[k],
            demers.demers_torque[k],
            1.0,
            "N·m",
            format!(
                "|ligament-only torque about the subtalar axis| at Euler Y = {}20° (ankle 0, \
                 subtalar {:.1}°, Euler X/Z {:+.1}°/{:+.1}°) vs the DeMers bushing at the same \
                 Euler angles projected on the subtalar axis (+θx read as inversion); error = \
                 log10(model/reference), pass within one order of magnitude. {DEMERS_SOURCE}",
                if k == 0 { "+" } else { "−" },
                demers.qs_at[k].to_degrees(),
                demers.euler_deg[k][0],
                demers.euler_deg[k][2],
            ),
        ));
    }
    let model_ratio = demers.model_torque[1] / demers.model_torque[0];
    let ref_ratio = demers.demers_torque[1] / demers.demers_torque[0];
    checks.push(Check::greater(
        "eversion_stiffer_than_inversion_ligaments",
        model_ratio,
        1.0,
        "ratio",
        format!(
            "Ligament-only subtalar torque at 20° eversion over that at 20° inversion; must \
             exceed 1 (the DeMers bushing gives {ref_ratio:.2} projected, {:.2} for Mx alone, \
             under the +θx = inversion reading; the opposite reading would invert it).",
            demers.demers_mx[1] / demers.demers_mx[0]
        ),
    ));
}

/// The moment (N·m) about `ramp.axis` at which the ramp first reaches `angle_deg` along it
/// (NaN if it never does): the inverse reading of a moment-angle curve.
pub fn moment_at_angle(ramp: &MomentRamp, angle_deg: f64) -> f64 {
    let xs: Vec<f64> = ramp
        .euler
        .iter()
        .map(|e| ramp.direction * e[ramp.axis].to_degrees())
        .collect();
    match xs.iter().position(|&x| x >= angle_deg) {
        Some(k) if k > 0 => {
            let m: Vec<f64> = ramp.moment.iter().map(|v| v.abs()).collect();
            interp(&xs[k - 1..=k], &m[k - 1..=k], angle_deg)
        }
        Some(_) => 0.0,
        None => f64::NAN,
    }
}
