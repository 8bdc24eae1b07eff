//! Ligament loads against cadaver data: peak tensions under 0 → 10 N·m ramps about each
//! anatomical axis against failure loads; Bahr et al.'s (1998) talar tilt test; the ATaFL's
//! recruitment angle (Kobayashi et al. 2021); ATaFL and CFL lengths (de Asla et al. 2009).

use nalgebra::Vector3;

use super::literature::{
    failure_load, BAHR_SOURCE, DE_ASLA_SOURCE, FAILURE_SOURCE, KOBAYASHI_SOURCE, SIEGLER_SOURCE,
};
use super::passive::{simulate_ramp, tissue_only};
use super::{Check, RunOptions};
use crate::error::Result;
use crate::inputs::Inputs;
use crate::kinematics::pose;
use crate::model::Model;
use crate::simulate::rest_state;
use crate::system::AnkleSystem;

/// Settings of the ligament-load experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadsConfig {
    /// Peak of the moment ramps (N·m) and their duration (s).
    pub ramp_peak: f64,
    pub ramp_duration: f64,
    pub ramp_samples: usize,
    /// Bahr's supination torque (N·m) and ankle angles (degrees, dorsiflexion +).
    pub bahr_torque: f64,
    pub bahr_ankle_deg: [f64; 4],
    pub run: RunOptions,
}

impl Default for LoadsConfig {
    fn default() -> Self {
        Self {
            ramp_peak: 10.0,
            ramp_duration: 10.0,
            ramp_samples: 201,
            bahr_torque: 5.7,
            bahr_ankle_deg: [10.0, 0.0, -10.0, -20.0],
            run: RunOptions::default(),
        }
    }
}

/// Peak tension of every ligament along one ramp.
#[derive(Debug, Clone, PartialEq)]
pub struct RampLoads {
    pub label: String,
    /// Applied moment at the ramp's end, anatomical axes (N·m).
    pub moment: [f64; 3],
    /// Foot Euler angles at the end (deg).
    pub end_euler_deg: [f64; 3],
    /// Per ligament: peak tension (N) and the time it is reached (s).
    pub peak_force: Vec<f64>,
    pub peak_time: Vec<f64>,
}

/// One pose of Bahr's test: ankle held, the subtalar joint at rest under the torque.
#[derive(Debug, Clone, PartialEq)]
pub struct BahrPose {
    pub ankle_deg: f64,
    pub subtalar_deg: f64,
    /// Tension of every ligament (N).
    pub forces: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LoadsResult {
    pub ligament_names: Vec<String>,
    /// Failure load per ligament (N) and whether it is an estimate.
    pub failure_load: Vec<(f64, bool)>,
    pub ramps: Vec<RampLoads>,
    pub bahr: Vec<BahrPose>,
    pub checks: Vec<Check>,
}

/// Ligament tensions and the generalised element torque at rest at joint angles `q` (rad).
fn rest_loads(model: &Model, q: [f64; 2]) -> Result<(Vec<f64>, [f64; 2])> {
    let inputs = Inputs::none(model.n_muscles());
    let x = rest_state(model, &inputs, 0.0, q)?;
    let mut sys = AnkleSystem::new(model, &inputs);
    sys.evaluate(0.0, &x, None);
    Ok((sys.eval.ligament_forces.clone(), sys.eval.element_torque))
}

fn ramp_loads(model: &Model, q0: [f64; 2], end: [f64; 3], cfg: &LoadsConfig) -> Result<RampLoads> {
    let (t_out, r) = simulate_ramp(
        model,
        q0,
        end,
        cfg.ramp_duration,
        cfg.ramp_samples,
        &cfg.run,
    )?;
    let col = |c: &str| r.column(c).unwrap_or_default();
    let (mut peak_force, mut peak_time) = (Vec::new(), Vec::new());
    for l in &model.ligaments {
        let f = col(&format!("{}.force", l.name));
        let (k, v) =
            f.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |a, (k, &v)| if v > a.1 { (k, v) } else { a },
            );
        peak_force.push(v);
        peak_time.push(t_out.get(k).copied().unwrap_or(f64::NAN));
    }
    let last = |c: &str| col(c).last().copied().unwrap_or(f64::NAN).to_degrees();
    let axis = ["x", "y", "z"];
    let names = [
        ["dorsiflexing", "plantarflexing"],
        ["inverting", "everting"],
        ["adducting", "abducting"],
    ];
    let (a, v) = end
        .iter()
        .enumerate()
        .find(|(_, v)| **v != 0.0)
        .map_or((0, 0.0), |(a, v)| (a, *v));
    Ok(RampLoads {
        label: format!(
            "{} {:+.0} N·m about {}",
            names[a][usize::from(v < 0.0)],
            v,
            axis[a]
        ),
        moment: end,
        end_euler_deg: [last("euler_x"), last("euler_y"), last("euler_z")],
        peak_force,
        peak_time,
    })
}

/// Bahr's talar tilt test at one ankle angle: the subtalar angle where the element torque
/// balances the supination torque's share about the subtalar axis (bisection), and the
/// ligament tensions there.
fn bahr_pose(model: &Model, qa: f64, torque: f64) -> Result<BahrPose> {
    let s = model.anatomical_sign;
    let m = Vector3::new(0.0, torque * s.y, 0.0);
    let residual = |qs: f64| -> Result<f64> {
        let (_, tau) = rest_loads(model, [qa, qs])?;
        Ok(tau[1] + pose(model, qa, qs).subtalar_axis.dot(&m))
    };
    let (mut lo, mut hi) = (-0.3f64, 1.0f64);
    let (r_lo, r_hi) = (residual(lo)?, residual(hi)?);
    if r_lo.signum() == r_hi.signum() {
        return Err(crate::error::AnkleError::Numerical {
            what: format!("Bahr test at ankle {:.0}°", qa.to_degrees()),
            message: format!(
                "no subtalar balance between {:.0}° and {:.0}°",
                lo.to_degrees(),
                hi.to_degrees()
            ),
        });
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if residual(mid)?.signum() == r_lo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let qs = 0.5 * (lo + hi);
    let (forces, _) = rest_loads(model, [qa, qs])?;
    Ok(BahrPose {
        ankle_deg: qa.to_degrees(),
        subtalar_deg: qs.to_degrees(),
        forces,
    })
}

/// Length of ligament `name` at joint angles `q` (rad), NaN if the model lacks it.
fn ligament_length(model: &Model, name: &str, q: [f64; 2]) -> Result<f64> {
    let Some(i) = model.ligaments.iter().position(|l| l.name == name) else {
        return Ok(f64::NAN);
    };
    let inputs = Inputs::none(model.n_muscles());
    let x = rest_state(model, &inputs, 0.0, q)?;
    let mut sys = AnkleSystem::new(model, &inputs);
    sys.evaluate(0.0, &x, None);
    Ok(sys.eval.ligament_paths()[i].length)
}

fn sum_named(names: &[String], values: &[f64], which: &[&str]) -> f64 {
    names
        .iter()
        .zip(values)
        .filter(|(n, _)| which.contains(&n.as_str()))
        .map(|(_, v)| *v)
        .sum()
}

/// The lateral collateral ligaments and the deltoid (medial collateral) ones.
pub const LATERAL_COLLATERAL: [&str; 3] = ["ATaFL", "CFL", "PTaFL"];
pub const DELTOID: [&str; 4] = ["PTiTaL", "TiCL", "ATiTaL", "TiNL"];

/// Run the experiment.
pub fn run(model: &Model, cfg: &LoadsConfig) -> Result<LoadsResult> {
    let names: Vec<String> = model.ligaments.iter().map(|l| l.name.clone()).collect();
    let failure: Vec<(f64, bool)> = names.iter().map(|n| failure_load(n)).collect();
    let (m0, eq) = tissue_only(model)?;
    let mut ramps = Vec::new();
    for axis in 0..3 {
        for dir in [1.0, -1.0] {
            let mut end = [0.0; 3];
            end[axis] = dir * cfg.ramp_peak;
            ramps.push(ramp_loads(&m0, eq, end, cfg)?);
        }
    }
    let bahr = cfg
        .bahr_ankle_deg
        .iter()
        .map(|d| bahr_pose(model, d.to_radians(), cfg.bahr_torque))
        .collect::<Result<Vec<_>>>()?;
    let mut checks = vec![failure_check(&names, &failure, &ramps, cfg)];
    collateral_checks(&names, &ramps, &mut checks);
    bahr_checks(&names, &bahr, cfg, &mut checks);
    recruitment_checks(model, &names, &mut checks)?;
    de_asla_checks(model, &mut checks)?;
    Ok(LoadsResult {
        ligament_names: names,
        failure_load: failure,
        ramps,
        bahr,
        checks,
    })
}

/// The largest peak tension over its failure load, over every ligament and ramp.
fn failure_check(
    names: &[String],
    failure: &[(f64, bool)],
    ramps: &[RampLoads],
    cfg: &LoadsConfig,
) -> Check {
    let (mut worst, mut worst_at) = (0.0f64, String::new());
    for r in ramps {
        for (i, f) in r.peak_force.iter().enumerate() {
            let ratio = f / failure[i].0;
            if ratio > worst {
                worst = ratio;
                worst_at = format!(
                    "{} in the {} ramp ({f:.0} N of {:.0} N)",
                    names[i], r.label, failure[i].0
                );
            }
        }
    }
    Check::less(
        "ramp_loads_below_failure",
        worst,
        1.0,
        "ratio",
        format!(
            "Largest peak tension over failure load, any ligament, any of the six 0 → ±{:.0} N·m \
             ramps about the anatomical axes (gravity off, muscles relaxed): {worst_at}. Failure \
             loads: {FAILURE_SOURCE}",
            cfg.ramp_peak
        ),
    )
}

/// Lateral ligaments resist supination, the deltoid pronation (ramps 2: inverting, 3: everting).
fn collateral_checks(names: &[String], ramps: &[RampLoads], checks: &mut Vec<Check>) {
    let lat_inv = sum_named(names, &ramps[2].peak_force, &LATERAL_COLLATERAL);
    let med_inv = sum_named(names, &ramps[2].peak_force, &DELTOID);
    let lat_ev = sum_named(names, &ramps[3].peak_force, &LATERAL_COLLATERAL);
    let med_ev = sum_named(names, &ramps[3].peak_force, &DELTOID);
    checks.push(Check::greater(
        "lateral_over_medial_in_inversion",
        lat_inv,
        med_inv,
        "N",
        format!(
            "Sum of peak tensions of the lateral collateral ligaments ({}) (model value) over the \
             deltoid ones ({}) (reference column) in the inverting ramp. {SIEGLER_SOURCE}",
            LATERAL_COLLATERAL.join(", "),
            DELTOID.join(", ")
        ),
    ));
    checks.push(Check::greater(
        "medial_over_lateral_in_eversion",
        med_ev,
        lat_ev,
        "N",
        format!("The deltoid sum (model value) over the lateral sum (reference column) in the everting ramp. {SIEGLER_SOURCE}"),
    ));
}

/// Bahr et al.: ATaFL force grows from dorsiflexion to plantarflexion, CFL force is largest in DF.
fn bahr_checks(names: &[String], bahr: &[BahrPose], cfg: &LoadsConfig, checks: &mut Vec<Check>) {
    let at = |n: &str, p: &BahrPose| {
        names
            .iter()
            .position(|m| m == n)
            .map_or(f64::NAN, |i| p.forces[i])
    };
    let atafl: Vec<f64> = bahr.iter().map(|p| at("ATaFL", p)).collect();
    let cfl: Vec<f64> = bahr.iter().map(|p| at("CFL", p)).collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|f| format!("{f:.1}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let non_decreasing = atafl.windows(2).all(|w| w[1] >= w[0] - 1e-9);
    checks.push(Check::greater(
        "bahr_atafl_rises_toward_plantarflexion",
        if non_decreasing {
            atafl[atafl.len() - 1] - atafl[0]
        } else {
            -1.0
        },
        0.0,
        "N",
        format!(
            "ATaFL tension under a {:.1} N·m supination torque at ankle {:?}° (subtalar free): \
             {} N; must not fall from one angle to the next and must end above where it began \
             (model value: last minus first, −1 if it falls). {BAHR_SOURCE}",
            cfg.bahr_torque,
            cfg.bahr_ankle_deg,
            list(&atafl)
        ),
    ));
    let cfl_max = cfl.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let cfl_rest = cfl[1..].iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    checks.push(Check::greater(
        "bahr_cfl_largest_in_dorsiflexion",
        cfl[0],
        cfl_rest,
        "N",
        format!(
            "CFL tension at {:.0}° dorsiflexion (model value) over the largest at the other angles \
             (reference column) in the same test: {} N (max {cfl_max:.1}). {BAHR_SOURCE}",
            cfg.bahr_ankle_deg[0],
            list(&cfl)
        ),
    ));
}

/// ATaFL recruitment (the model's resting length comes from this source: a calibration check).
fn recruitment_checks(model: &Model, names: &[String], checks: &mut Vec<Check>) -> Result<()> {
    if names.iter().any(|n| n == "ATaFL") {
        let i = names.iter().position(|n| n == "ATaFL").unwrap_or(0);
        let (f10, _) = rest_loads(model, [(-10.0f64).to_radians(), 0.0])?;
        let (f25, _) = rest_loads(model, [(-25.0f64).to_radians(), 0.0])?;
        checks.push(
            Check::less(
                "atafl_slack_at_10_pf",
                f10[i],
                0.5,
                "N",
                format!("ATaFL tension at rest at 10° plantarflexion (subtalar 0) must be below 0.5 N (slack). {KOBAYASHI_SOURCE}"),
            )
            .calibrated(),
        );
        checks.push(
            Check::greater(
                "atafl_taut_at_25_pf",
                f25[i],
                0.5,
                "N",
                format!("ATaFL tension at rest at 25° plantarflexion must exceed 0.5 N (taut). {KOBAYASHI_SOURCE}"),
            )
            .calibrated(),
        );
    }
    Ok(())
}

/// de Asla et al.: ATaFL and CFL lengths at neutral, maximal plantarflexion and dorsiflexion.
fn de_asla_checks(model: &Model, checks: &mut Vec<Check>) -> Result<()> {
    // de Asla: lengths at neutral, maximal plantarflexion (50°) and dorsiflexion (20°).
    let [pf, df] = [model.range_of_motion[0][0], model.range_of_motion[0][1]];
    for (name, refs) in [
        ("ATaFL", [(16.3, 3.0), (20.8, 2.7), (13.9, 2.9)]),
        ("CFL", [(28.0, 2.9), (26.6, 2.2), (29.9, 3.0)]),
    ] {
        for ((pose_name, qa), (mean, sd)) in [("neutral", 0.0), ("max_pf", pf), ("max_df", df)]
            .into_iter()
            .zip(refs)
        {
            let l = ligament_length(model, name, [qa, 0.0])? * 1000.0;
            checks.push(Check::absolute(
                &format!("de_asla_{}_length_{pose_name}", name.to_lowercase()),
                l,
                mean,
                sd,
                "mm",
                format!(
                    "{name} length at {pose_name} (ankle {:.0}°, subtalar 0) vs the in-vivo mean, \
                     pass within one standard deviation ({sd} mm). {DE_ASLA_SOURCE}",
                    qa.to_degrees()
                ),
            ));
        }
    }
    Ok(())
}
