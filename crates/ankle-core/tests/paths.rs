//! Element paths: analytic ∂l/∂q against finite differences, moment-arm signs, the moment
//! of an element against its generalised forces, and gait2392 geometry against OpenSim.

mod common;

use ankle_core::kinematics::pose;
use ankle_core::model::Path;
use ankle_core::path::{evaluate, PathKinematics, PathTable};
use common::*;
use nalgebra::Vector3;
use proptest::prelude::*;
use serde_json::Value;

proptest! {
    #[test]
    fn dl_dq_matches_central_differences((qa, qs) in any_joint_angles()) {
        let m = model();
        let h = 1e-6;
        let paths = m.ligaments.iter().map(|l| &l.path).chain(m.muscles.iter().map(|x| &x.path));
        for path in paths {
            let p = evaluate(path, &pose(m, qa, qs), &m.reference_point);
            for j in 0..2 {
                let (dp, dm) = if j == 0 { ((h, 0.0), (-h, 0.0)) } else { ((0.0, h), (0.0, -h)) };
                let lp = evaluate(path, &pose(m, qa + dp.0, qs + dp.1), &m.reference_point).length;
                let lm = evaluate(path, &pose(m, qa + dm.0, qs + dm.1), &m.reference_point).length;
                let fd = (lp - lm) / (2.0 * h);
                prop_assert!((fd - p.dl_dq[j]).abs() < 1e-8, "joint {j}: fd {fd} vs {}", p.dl_dq[j]);
            }
        }
    }

    /// The right-hand side's flat table gives what each path's own evaluation gives, for paths
    /// written either way round and about any reference point.
    #[test]
    fn path_table_matches_per_path_evaluation(
        (qa, qs) in any_joint_angles(),
        r in prop::array::uniform3(-0.2f64..0.2),
    ) {
        let m = model();
        let reference = Vector3::from(r);
        let ps = pose(m, qa, qs);
        let forward: Vec<Path> = m.ligaments.iter().map(|l| l.path.clone())
            .chain(m.muscles.iter().map(|x| x.path.clone())).collect();
        let reversed: Vec<Path> = forward.iter()
            .map(|p| Path::new(p.points.iter().rev().copied().collect())).collect();
        for paths in [&forward, &reversed] {
            let mut table = PathTable::new(paths.iter());
            let mut out = vec![PathKinematics::default(); table.len()];
            table.evaluate(&ps, &reference, &mut out);
            for (path, got) in paths.iter().zip(&out) {
                let want = evaluate(path, &ps, &reference);
                prop_assert!((got.length - want.length).abs() < 1e-14);
                for j in 0..2 {
                    prop_assert!((got.dl_dq[j] - want.dl_dq[j]).abs() < 1e-14, "{j}: {got:?} vs {want:?}");
                }
                prop_assert!((got.moment_per_newton - want.moment_per_newton).norm() < 1e-14);
            }
        }
    }

    /// The moment per newton about a point on a joint axis, projected on that axis, is the
    /// element's generalised force per newton (−∂l/∂q): the 3-axis moments and the joint
    /// torques describe the same forces.
    #[test]
    fn element_moment_projects_onto_the_joint_torques((qa, qs) in joint_angles()) {
        let m = model();
        let ps = pose(m, qa, qs);
        for lig in &m.ligaments {
            let about_ankle = evaluate(&lig.path, &ps, &ps.ankle_origin);
            prop_assert!((ps.ankle_axis.dot(&about_ankle.moment_per_newton) + about_ankle.dl_dq[0]).abs() < 1e-12);
        }
        for mus in &m.muscles {
            let about_ankle = evaluate(&mus.path, &ps, &ps.ankle_origin);
            prop_assert!((ps.ankle_axis.dot(&about_ankle.moment_per_newton) + about_ankle.dl_dq[0]).abs() < 1e-12);
        }
    }
}

#[test]
fn moment_arm_signs_at_neutral() {
    let m = model();
    let p = pose(m, 0.0, 0.0);
    let arms = |name: &str| {
        let i = m
            .muscle_index(name)
            .unwrap_or_else(|| panic!("no muscle {name}"));
        evaluate(&m.muscles[i].path, &p, &m.reference_point).moment_arms()
    };
    assert!(arms("tib_ant")[0] > 0.02, "tibialis anterior dorsiflexes");
    for n in ["soleus", "med_gas", "lat_gas"] {
        assert!(arms(n)[0] < -0.02, "{n} plantarflexes");
    }
    for n in ["per_brev", "per_long"] {
        assert!(arms(n)[1] < -0.01, "{n} everts");
    }
    assert!(arms("tib_post")[1] > 0.01, "tibialis posterior inverts");
}

fn opensim() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/opensim_ankle_extract.json"
    ))
    .expect("tests/data/opensim_ankle_extract.json");
    serde_json::from_str(&text).unwrap()
}

/// gait2392 MTU lengths and moment arms from our polylines match OpenSim 4.6 within 0.5 mm.
#[test]
fn mtu_lengths_and_moment_arms_match_opensim() {
    let m = model();
    let os = opensim();
    let mut worst_len = 0.0f64;
    let mut worst_arm = 0.0f64;
    for sweep in ["ankle_sweep", "subtalar_sweep"] {
        let s = &os["reference_curves"][sweep];
        let (ankle, subtalar): (Vec<f64>, Vec<f64>) = if sweep == "ankle_sweep" {
            let a: Vec<f64> = serde_json::from_value(s["ankle_deg"].clone()).unwrap();
            let n = a.len();
            (a, vec![s["subtalar_deg"].as_f64().unwrap(); n])
        } else {
            let b: Vec<f64> = serde_json::from_value(s["subtalar_deg"].clone()).unwrap();
            let n = b.len();
            (vec![s["ankle_deg"].as_f64().unwrap(); n], b)
        };
        for (osname, data) in s["muscles"].as_object().unwrap() {
            let name = osname.trim_end_matches("_r");
            let i = m
                .muscle_index(name)
                .unwrap_or_else(|| panic!("no muscle {name}"));
            let len: Vec<f64> = serde_json::from_value(data["mtu_length"].clone()).unwrap();
            let ra: Vec<f64> = serde_json::from_value(data["r_ankle"].clone()).unwrap();
            let rs: Vec<f64> = serde_json::from_value(data["r_subtalar"].clone()).unwrap();
            for k in 0..len.len() {
                let p = pose(m, ankle[k].to_radians(), subtalar[k].to_radians());
                let e = evaluate(&m.muscles[i].path, &p, &m.reference_point);
                let arms = e.moment_arms();
                worst_len = worst_len.max((e.length - len[k]).abs());
                worst_arm = worst_arm
                    .max((arms[0] - ra[k]).abs())
                    .max((arms[1] - rs[k]).abs());
                assert!(
                    (e.length - len[k]).abs() < 5e-4,
                    "{name} length at {sweep}[{k}]: {} vs {}",
                    e.length,
                    len[k]
                );
                assert!(
                    (arms[0] - ra[k]).abs() < 5e-4,
                    "{name} ankle arm at {sweep}[{k}]: {} vs {}",
                    arms[0],
                    ra[k]
                );
                assert!(
                    (arms[1] - rs[k]).abs() < 5e-4,
                    "{name} subtalar arm at {sweep}[{k}]: {} vs {}",
                    arms[1],
                    rs[k]
                );
            }
        }
    }
    eprintln!(
        "worst MTU length error {:.3e} m, worst moment-arm error {:.3e} m",
        worst_len, worst_arm
    );
}

#[test]
fn tension_only_elements_pull_the_foot_towards_their_origin() {
    // Sanity: a single tibia→foot segment's moment equals r × f with f along the segment.
    let m = model();
    let p = pose(m, 0.0, 0.0);
    let i = m.muscle_index("soleus").unwrap();
    let e = evaluate(&m.muscles[i].path, &p, &m.reference_point);
    let pts = &m.muscles[i].path.points;
    let a = pts[pts.len() - 2].position;
    let b = pts[pts.len() - 1].position;
    let f: Vector3<f64> = (a - b).normalize();
    let expect = (b - m.reference_point).cross(&f);
    assert!((e.moment_per_newton - expect).norm() < 1e-12);
}

/// The default ankle origin is O's origin; a model whose ankle axis does not pass through it
/// must still move the subtalar axis with the talus (a point, not a direction).
#[test]
fn dl_dq_matches_finite_differences_with_a_shifted_ankle_origin() {
    let mut spec = model().spec.clone();
    spec.kinematics.ankle.origin.value = [0.012, -0.02, 0.015];
    let m = ankle_core::Model::from_spec(spec).unwrap();
    let (qa, qs) = (0.3, -0.2);
    let p = pose(&m, qa, qs);
    // The moved subtalar origin is where the talus carries it.
    let carried = p.talus.transform_point(&m.subtalar.origin.into()).coords;
    assert!((p.subtalar_origin - carried).norm() < 1e-15);
    let h = 1e-6;
    for mus in &m.muscles {
        let e = evaluate(&mus.path, &p, &m.reference_point);
        let l = |a: f64, s: f64| evaluate(&mus.path, &pose(&m, a, s), &m.reference_point).length;
        let fd = [
            (l(qa + h, qs) - l(qa - h, qs)) / (2.0 * h),
            (l(qa, qs + h) - l(qa, qs - h)) / (2.0 * h),
        ];
        for (j, fd_j) in fd.iter().enumerate() {
            assert!(
                (fd_j - e.dl_dq[j]).abs() < 1e-8,
                "{} joint {j}: {} vs {}",
                mus.name,
                fd_j,
                e.dl_dq[j]
            );
        }
    }
}
