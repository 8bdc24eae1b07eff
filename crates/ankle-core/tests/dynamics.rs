//! Rigid-body dynamics against an independent Lagrangian derivation.
//!
//! Kinetic energy is computed from finite differences of the bodies' poses (no Jacobians);
//! M(q) follows by polarisation of T(q, q̇), and c(q, q̇) = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q.

mod common;

use ankle_core::dynamics::{ankle_dynamics, ankle_dynamics_general, potential_energy};
use ankle_core::kinematics::{log_so3, pose};
use ankle_core::model::RigidBody;
use ankle_core::Model;
use common::*;
use nalgebra::{Matrix2, Vector2};
use proptest::prelude::*;

/// ½ m v² + ½ ωᵀ I ω from pose finite differences along q̇.
fn kinetic_energy_fd(m: &Model, q: [f64; 2], qd: [f64; 2]) -> f64 {
    let h = 1e-6;
    let pp = pose(m, q[0] + h * qd[0], q[1] + h * qd[1]);
    let pm = pose(m, q[0] - h * qd[0], q[1] - h * qd[1]);
    let p0 = pose(m, q[0], q[1]);
    let mut t = 0.0;
    for (body, ip, im, i0) in [
        (&m.talus, pp.talus, pm.talus, p0.talus),
        (&m.foot, pp.foot, pm.foot, p0.foot),
    ] {
        let body: &RigidBody = body;
        let c = |iso: nalgebra::IsometryMatrix3<f64>| {
            iso.rotation * body.center_of_mass + iso.translation.vector
        };
        let v = (c(ip) - c(im)) / (2.0 * h);
        let w = log_so3((ip.rotation * im.rotation.inverse()).matrix()) / (2.0 * h);
        let r = i0.rotation.matrix();
        let inertia = r * body.inertia * r.transpose();
        t += 0.5 * body.mass * v.norm_squared() + 0.5 * w.dot(&(inertia * w));
    }
    t
}

fn mass_matrix_fd(m: &Model, q: [f64; 2]) -> Matrix2<f64> {
    let t = |a: f64, b: f64| kinetic_energy_fd(m, q, [a, b]);
    let m00 = 2.0 * t(1.0, 0.0);
    let m11 = 2.0 * t(0.0, 1.0);
    let m01 = t(1.0, 1.0) - 0.5 * m00 - 0.5 * m11;
    Matrix2::new(m00, m01, m01, m11)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn two_joint_dynamics_equals_general_chain((qa, qs) in joint_angles(), (wa, ws) in joint_rates()) {
        let m = model();
        let p = pose(m, qa, qs);
        let (a, b) = (ankle_dynamics(m, &p, [wa, ws]), ankle_dynamics_general(m, &p, [wa, ws]));
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + y.abs());
        for i in 0..2 {
            prop_assert!(close(a.bias[i], b.bias[i]), "bias {i}: {} vs {}", a.bias[i], b.bias[i]);
            prop_assert!(close(a.gravity_torque[i], b.gravity_torque[i]));
            for j in 0..2 {
                prop_assert!(close(a.mass_matrix[(i, j)], b.mass_matrix[(i, j)]), "M{i}{j}");
            }
        }
    }

    #[test]
    fn mass_matrix_matches_kinetic_energy((qa, qs) in joint_angles()) {
        let m = model();
        let d = ankle_dynamics(m, &pose(m, qa, qs), [0.0, 0.0]);
        let fd = mass_matrix_fd(m, [qa, qs]);
        prop_assert!((d.mass_matrix - fd).norm() < 1e-7 * fd.norm(), "{} vs {}", d.mass_matrix, fd);
        prop_assert!(d.mass_matrix.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn bias_matches_lagrange((qa, qs) in joint_angles(), (wa, ws) in joint_rates()) {
        let m = model();
        let q = [qa, qs];
        let qd = Vector2::new(wa, ws);
        let h = 1e-5;
        let mm = |q: [f64; 2]| ankle_dynamics(m, &pose(m, q[0], q[1]), [0.0, 0.0]).mass_matrix;
        // Ṁ = Σ_k ∂M/∂q_k q̇_k ; ∂T/∂q_k = ½ q̇ᵀ ∂M/∂q_k q̇.
        let dm = |k: usize| {
            let (mut a, mut b) = (q, q);
            a[k] += h;
            b[k] -= h;
            (mm(a) - mm(b)) / (2.0 * h)
        };
        let (d0, d1) = (dm(0), dm(1));
        let mdot = d0 * qd[0] + d1 * qd[1];
        let dt = Vector2::new(0.5 * qd.dot(&(d0 * qd)), 0.5 * qd.dot(&(d1 * qd)));
        let c_lagrange = mdot * qd - dt;
        let d = ankle_dynamics(m, &pose(m, qa, qs), [wa, ws]);
        let c = Vector2::new(d.bias[0], d.bias[1]);
        prop_assert!((c - c_lagrange).norm() < 1e-6 * (1.0 + c_lagrange.norm()), "{c} vs {c_lagrange}");
        // Gravity torque is −∂V/∂q.
        let v = |q: [f64; 2]| potential_energy(m, &pose(m, q[0], q[1]));
        for k in 0..2 {
            let (mut a, mut b) = (q, q);
            a[k] += h;
            b[k] -= h;
            let g_fd = -(v(a) - v(b)) / (2.0 * h);
            prop_assert!((g_fd - d.gravity_torque[k]).abs() < 1e-8, "gravity {k}: {g_fd} vs {}", d.gravity_torque[k]);
        }
    }
}
