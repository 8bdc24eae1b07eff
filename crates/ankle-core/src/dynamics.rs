//! Rigid-body dynamics of a serial chain of revolute joints (talus, then foot).
//!
//! Body k is carried by joints 0..=k. With body Jacobians `Jv_k` (centre of mass) and `Jω_k`,
//! `M = Σ m Jvᵀ Jv + Jωᵀ I Jω` and the bias `c = Σ m Jvᵀ a⁰ + Jωᵀ (I α⁰ + ω × I ω)`, where
//! `a⁰, α⁰` are the accelerations at q̈ = 0. Written for N joints so a knee or a robot
//! platform can be added; the ankle model uses N = 2.

use nalgebra::{SMatrix, SVector, Vector3};

use crate::kinematics::Pose;
use crate::model::{Model, RigidBody};

/// One joint of the chain at the current configuration (axis unit, point on the axis).
#[derive(Debug, Clone, Copy)]
pub struct JointState {
    pub axis: Vector3<f64>,
    pub origin: Vector3<f64>,
}

/// One body at the current configuration: mass, centre of mass, inertia in `O` axes.
#[derive(Debug, Clone, Copy)]
pub struct BodyState {
    pub mass: f64,
    pub center_of_mass: Vector3<f64>,
    pub inertia: nalgebra::Matrix3<f64>,
}

/// `M(q)`, the bias `c(q, q̇)` and the generalised gravity force `τ_g(q)`.
#[derive(Debug, Clone, Copy)]
pub struct ChainDynamics<const N: usize> {
    pub mass_matrix: SMatrix<f64, N, N>,
    pub bias: SVector<f64, N>,
    pub gravity_torque: SVector<f64, N>,
}

/// Dynamics of a serial chain: body k moves with joints 0..=k.
pub fn chain_dynamics<const N: usize>(
    joints: &[JointState; N],
    bodies: &[BodyState; N],
    qdot: &[f64; N],
    gravity: &Vector3<f64>,
) -> ChainDynamics<N> {
    // Angular velocity of body k and the rate of each axis (axis j rides on body j−1).
    let mut omega = [Vector3::zeros(); N];
    let mut axis_rate = [Vector3::zeros(); N];
    let mut w = Vector3::zeros();
    for j in 0..N {
        axis_rate[j] = w.cross(&joints[j].axis);
        w += joints[j].axis * qdot[j];
        omega[j] = w;
    }
    // Velocity of each joint origin (fixed on body j−1).
    let mut origin_vel = [Vector3::zeros(); N];
    for j in 0..N {
        for i in 0..j {
            origin_vel[j] += joints[i].axis.cross(&(joints[j].origin - joints[i].origin)) * qdot[i];
        }
    }
    let mut out = ChainDynamics {
        mass_matrix: SMatrix::zeros(),
        bias: SVector::zeros(),
        gravity_torque: SVector::zeros(),
    };
    for k in 0..N {
        let b = &bodies[k];
        let r = b.center_of_mass;
        let mut jv = [Vector3::zeros(); N];
        let mut jw = [Vector3::zeros(); N];
        let mut v = Vector3::zeros();
        for j in 0..=k {
            jw[j] = joints[j].axis;
            jv[j] = joints[j].axis.cross(&(r - joints[j].origin));
            v += jv[j] * qdot[j];
        }
        // Accelerations at zero joint acceleration.
        let mut a0 = Vector3::zeros();
        let mut alpha0 = Vector3::zeros();
        for j in 0..=k {
            let u = joints[j].axis;
            a0 += (axis_rate[j].cross(&(r - joints[j].origin)) + u.cross(&(v - origin_vel[j])))
                * qdot[j];
            alpha0 += axis_rate[j] * qdot[j];
        }
        let iw = b.inertia * omega[k];
        let moment0 = b.inertia * alpha0 + omega[k].cross(&iw);
        let mut i_jw = [Vector3::zeros(); N];
        for j in 0..=k {
            i_jw[j] = b.inertia * jw[j];
        }
        for i in 0..=k {
            out.bias[i] += b.mass * jv[i].dot(&a0) + jw[i].dot(&moment0);
            out.gravity_torque[i] += b.mass * jv[i].dot(gravity);
            // M is symmetric: fill the lower triangle and mirror it.
            for j in 0..=i {
                let mij = b.mass * jv[i].dot(&jv[j]) + jw[i].dot(&i_jw[j]);
                out.mass_matrix[(i, j)] += mij;
                if i != j {
                    out.mass_matrix[(j, i)] += mij;
                }
            }
        }
    }
    out
}

/// Current state of a body given its neutral mass properties and its displacement.
pub fn body_state(body: &RigidBody, displacement: &nalgebra::IsometryMatrix3<f64>) -> BodyState {
    let r = displacement.rotation.matrix();
    BodyState {
        mass: body.mass,
        center_of_mass: r * body.center_of_mass + displacement.translation.vector,
        inertia: r * body.inertia * r.transpose(),
    }
}

/// The ankle complex as a two-joint chain at `pose` (ankle then subtalar), with the general
/// [`chain_dynamics`] worked out for N = 2 (the right-hand side's path; a test keeps the two
/// equal). The talus turns about the fixed ankle axis only, so its bias is zero and its
/// inertia about that axis is the neutral one: only the foot's inertia is rotated.
pub fn ankle_dynamics(model: &Model, pose: &Pose, qdot: [f64; 2]) -> ChainDynamics<2> {
    let (u0, o0) = (pose.ankle_axis, pose.ankle_origin);
    let (u1, o1) = (pose.subtalar_axis, pose.subtalar_origin);
    let (w0, w1) = (qdot[0], qdot[1]);
    let g = &model.gravity;
    let talus = &model.talus;
    let r_talus = pose.talus.rotation * talus.center_of_mass + pose.talus.translation.vector;
    let jt = u0.cross(&(r_talus - o0));
    let foot = &model.foot;
    let rot = pose.foot.rotation.matrix();
    let r = rot * foot.center_of_mass + pose.foot.translation.vector;
    let (j0, j1) = (u0.cross(&(r - o0)), u1.cross(&(r - o1)));
    let v = j0 * w0 + j1 * w1;
    // Accelerations at q̈ = 0: the subtalar axis turns at w0 (u0 × u1), its origin moves at
    // w0 u0 × (o1 − o0).
    let u01 = u0.cross(&u1);
    let origin_vel = u0.cross(&(o1 - o0)) * w0;
    let a0 = u0.cross(&v) * w0 + ((u01 * w0).cross(&(r - o1)) + u1.cross(&(v - origin_vel))) * w1;
    // The foot's rotational terms in its neutral-pose axes, where its inertia is the stored
    // one: there the subtalar axis is the neutral one (the foot turns about it) and the
    // ankle axis is Rᵀ u0. Dot and cross products do not change under the rotation.
    let (b0, b1) = (rot.transpose() * u0, model.subtalar.axis);
    let ib = &foot.inertia;
    let (i0, i1) = (ib * b0, ib * b1);
    let omega = b0 * w0 + b1 * w1;
    let moment0 = ib * (b0.cross(&b1) * (w0 * w1)) + omega.cross(&(i0 * w0 + i1 * w1));
    let m = foot.mass;
    let m00 = talus.mass * jt.norm_squared()
        + u0.dot(&(talus.inertia * u0))
        + m * j0.dot(&j0)
        + b0.dot(&i0);
    let m01 = m * j0.dot(&j1) + b0.dot(&i1);
    let m11 = m * j1.dot(&j1) + b1.dot(&i1);
    ChainDynamics {
        mass_matrix: SMatrix::<f64, 2, 2>::new(m00, m01, m01, m11),
        bias: SVector::<f64, 2>::new(
            m * j0.dot(&a0) + b0.dot(&moment0),
            m * j1.dot(&a0) + b1.dot(&moment0),
        ),
        gravity_torque: SVector::<f64, 2>::new(
            talus.mass * jt.dot(g) + m * j0.dot(g),
            m * j1.dot(g),
        ),
    }
}

/// [`ankle_dynamics`] through the general N-joint [`chain_dynamics`] (the reference it is
/// tested against).
pub fn ankle_dynamics_general(model: &Model, pose: &Pose, qdot: [f64; 2]) -> ChainDynamics<2> {
    let joints = [
        JointState {
            axis: pose.ankle_axis,
            origin: pose.ankle_origin,
        },
        JointState {
            axis: pose.subtalar_axis,
            origin: pose.subtalar_origin,
        },
    ];
    let bodies = [
        body_state(&model.talus, &pose.talus),
        body_state(&model.foot, &pose.foot),
    ];
    chain_dynamics(&joints, &bodies, &qdot, &model.gravity)
}

/// Kinetic energy of the chain (for energy checks).
pub fn kinetic_energy(model: &Model, pose: &Pose, qdot: [f64; 2]) -> f64 {
    let d = ankle_dynamics(model, pose, qdot);
    let qd = SVector::<f64, 2>::new(qdot[0], qdot[1]);
    0.5 * qd.dot(&(d.mass_matrix * qd))
}

/// Gravitational potential energy (zero at the origin of `O`).
pub fn potential_energy(model: &Model, pose: &Pose) -> f64 {
    let t = body_state(&model.talus, &pose.talus);
    let f = body_state(&model.foot, &pose.foot);
    -(t.mass * model.gravity.dot(&t.center_of_mass) + f.mass * model.gravity.dot(&f.center_of_mass))
}
