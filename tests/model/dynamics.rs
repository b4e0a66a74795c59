//! Physics checks of the dynamics and the F/T sensor model against `config/robots/kr60.toml`:
//! energy balance, virtual work under gravity, friction dissipation, the Lagrangian, and the
//! SITS's momentum balance, each from finite differences of the forward kinematics alone; and
//! the one-pass torques + reading against the two separate recursions.

use std::path::Path;
use std::sync::LazyLock;

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use orbitrig::config::robot::load_robot;
use orbitrig::model::dynamics::{
    Dynamics, Wrench, joint_power_w, mechanical_energy, wrench_from_joints, wrench_from_motion,
};
use orbitrig::model::{JointVector, N_JOINTS, Robot};
use proptest::prelude::*;

static KR60: LazyLock<Robot> = LazyLock::new(|| {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/robots/kr60.toml");
    load_robot(&file).unwrap_or_else(|e| panic!("{e}"))
});

fn frictionless(robot: &Robot) -> Robot {
    let mut r = robot.clone();
    r.viscous_friction_nms_rad = [0.0; N_JOINTS];
    r
}

/// A smooth joint trajectory: per joint `c + a sin(w t + p) + b sin(v t)`.
#[derive(Debug, Clone)]
struct Traj {
    c: [f64; 6],
    a: [f64; 6],
    w: [f64; 6],
    p: [f64; 6],
    b: [f64; 6],
    v: [f64; 6],
}

impl Traj {
    fn q(&self, t: f64) -> JointVector {
        JointVector::from_fn(|i, _| {
            self.c[i] + self.a[i] * (self.w[i] * t + self.p[i]).sin() + self.b[i] * (self.v[i] * t).sin()
        })
    }
    fn qd(&self, t: f64) -> JointVector {
        JointVector::from_fn(|i, _| {
            self.a[i] * self.w[i] * (self.w[i] * t + self.p[i]).cos()
                + self.b[i] * self.v[i] * (self.v[i] * t).cos()
        })
    }
    fn qdd(&self, t: f64) -> JointVector {
        JointVector::from_fn(|i, _| {
            -self.a[i] * self.w[i].powi(2) * (self.w[i] * t + self.p[i]).sin()
                - self.b[i] * self.v[i].powi(2) * (self.v[i] * t).sin()
        })
    }
}

fn traj() -> impl Strategy<Value = Traj> {
    let u6 = |lo: f64, hi: f64| prop::array::uniform6(lo..hi);
    (u6(-2.5, 2.5), u6(-1.0, 1.0), u6(0.3, 3.0), u6(-3.0, 3.0), u6(-1.0, 1.0), u6(0.3, 3.0))
        .prop_map(|(c, a, w, p, b, v)| Traj { c, a, w, p, b, v })
}

fn joints() -> impl Strategy<Value = JointVector> {
    prop::array::uniform6(-3.0f64..3.0).prop_map(JointVector::from)
}

/// Fourth-order central first derivative of `f` at `x` with step `h`.
fn d1<T, F>(f: F, x: f64, h: f64) -> T
where
    F: Fn(f64) -> T,
    T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    (f(x - 2.0 * h) - f(x + 2.0 * h) + (f(x + h) - f(x - h)) * 8.0) * (1.0 / (12.0 * h))
}

/// Fourth-order central second derivative.
fn d2<T, F>(f: F, x: f64, h: f64) -> T
where
    F: Fn(f64) -> T,
    T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    let c = f(x);
    ((f(x + h) + f(x - h)) * 16.0 - (f(x + 2.0 * h) + f(x - 2.0 * h)) - c * 30.0) * (1.0 / (12.0 * h * h))
}

/// Every moving body as (mass, centre of mass in the ground frame) at `q`, from FK alone.
fn coms(robot: &Robot, q: &JointVector) -> Vec<(f64, Vector3<f64>)> {
    let frames = robot.fk_frames(q);
    let mut out: Vec<_> = (0..N_JOINTS)
        .map(|i| (robot.links[i].mass_kg, (frames.frames[i + 1] * Point3::from(robot.links[i].com_m)).coords))
        .collect();
    out.push((robot.payload.mass_kg, (frames.flange() * Point3::from(robot.payload.com_m)).coords));
    out
}

fn unit(j: usize) -> JointVector {
    JointVector::from_fn(|i, _| if i == j { 1.0 } else { 0.0 })
}

/// vee of the antisymmetric part of `m`.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5
}

fn close(a: f64, b: f64, abs: f64, rel: f64) -> bool {
    (a - b).abs() <= abs + rel * a.abs().max(b.abs())
}

fn close_v(a: &Vector3<f64>, b: &Vector3<f64>, abs: f64) -> bool {
    (a - b).norm() <= abs
}

const DT_S: f64 = 1e-3;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Without friction the drives' power goes entirely into kinetic + potential energy:
    /// Σ τ q̇ = dE/dt, E from the kinematics alone, dE/dt by finite differences in time.
    #[test]
    fn energy_balance_without_friction(tr in traj(), t in 0.0f64..5.0) {
        let robot = frictionless(&KR60);
        let dynamics = Dynamics::new(&robot);
        let tau = dynamics.inverse_dynamics(&tr.q(t), &tr.qd(t), &tr.qdd(t)).total_nm;
        let power = tau.dot(&tr.qd(t));
        let de_dt = d1(|s| mechanical_energy(&robot, &tr.q(s), &tr.qd(s)).total_j(), t, DT_S);
        let scale = joint_power_w(&tau, &tr.qd(t));
        prop_assert!((power - de_dt).abs() <= 1e-6 + 1e-8 * scale, "P = {power} W, dE/dt = {de_dt} W (scale {scale} W)");
    }

    /// Friction dissipates exactly Σ C_i q̇_i²: Σ τ q̇ − dE/dt = Σ C q̇², and the friction
    /// part of τ is C q̇ while the rigid part is unchanged by it.
    #[test]
    fn friction_adds_c_times_qd(tr in traj(), t in 0.0f64..5.0) {
        let robot = &*KR60;
        let (q, qd, qdd) = (tr.q(t), tr.qd(t), tr.qdd(t));
        let with = Dynamics::new(robot).inverse_dynamics(&q, &qd, &qdd);
        let without = Dynamics::new(&frictionless(robot)).inverse_dynamics(&q, &qd, &qdd);
        let mut dissipation = 0.0;
        for i in 0..N_JOINTS {
            let c = robot.viscous_friction_nms_rad[i];
            prop_assert!(close(with.total_nm[i] - without.total_nm[i], c * qd[i], 1e-9, 1e-12));
            prop_assert_eq!(with.friction_nm[i], c * qd[i]);
            prop_assert_eq!(with.rigid_nm[i], without.rigid_nm[i]);
            dissipation += c * qd[i] * qd[i];
        }
        let de_dt = d1(|s| mechanical_energy(robot, &tr.q(s), &tr.qd(s)).total_j(), t, DT_S);
        prop_assert!(dissipation > 0.0);
        // The finite-difference error scales with the power flowing, not with the dissipation.
        let scale = joint_power_w(&with.total_nm, &qd);
        let residual = with.total_nm.dot(&qd) - de_dt - dissipation;
        prop_assert!(residual.abs() <= 1e-6 + 1e-8 * scale, "residual {residual} W, dissipation {dissipation} W, scale {scale} W");
    }

    /// Static holding torques are the virtual work of the weights: τ_g = −Σ J_cᵀ m g,
    /// with the COM Jacobians of every link and the payload by finite differences of FK.
    #[test]
    fn gravity_torques_are_jacobian_transpose_of_weights(q in joints()) {
        let robot = &*KR60;
        let tau = Dynamics::new(robot).gravity_torques(&q);
        for j in 0..N_JOINTS {
            let e = unit(j);
            let column: Vec<Vector3<f64>> = d1(
                |s| FdVec(coms(robot, &(q + e * s)).into_iter().map(|(_, c)| c).collect()),
                0.0,
                1e-4,
            ).0;
            let expected: f64 = coms(robot, &q)
                .iter()
                .zip(&column)
                .map(|((m, _), jc)| -jc.dot(&(robot.gravity_m_s2 * *m)))
                .sum();
            prop_assert!(close(tau[j], expected, 1e-6, 1e-9), "joint {}: {} vs {}", j + 1, tau[j], expected);
        }
    }

    /// The RNEA solves Lagrange's equations: τ = d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q, with T and V
    /// from the kinematics alone. T is quadratic in q̇, so its q̇-difference is exact.
    #[test]
    fn rnea_matches_lagrangian(tr in traj(), t in 0.0f64..5.0) {
        let robot = frictionless(&KR60);
        let tau = Dynamics::new(&robot).rigid_body_torques(&tr.q(t), &tr.qd(t), &tr.qdd(t));
        for j in 0..N_JOINTS {
            let e = unit(j);
            let momentum = |s: f64| {
                let (q, qd) = (tr.q(s), tr.qd(s));
                (mechanical_energy(&robot, &q, &(qd + e)).kinetic_j - mechanical_energy(&robot, &q, &(qd - e)).kinetic_j) * 0.5
            };
            let dp_dt = d1(momentum, t, DT_S);
            let lagrangian = |s: f64| {
                let en = mechanical_energy(&robot, &(tr.q(t) + e * s), &tr.qd(t));
                en.kinetic_j - en.potential_j
            };
            let dl_dq = d1(lagrangian, 0.0, 1e-4);
            let expected = dp_dt - dl_dq;
            prop_assert!(close(tau[j], expected, 1e-5, 1e-8), "joint {}: {} vs {}", j + 1, tau[j], expected);
        }
    }
}

/// A list of vectors with the arithmetic the stencils need.
#[derive(Debug, Clone)]
struct FdVec(Vec<Vector3<f64>>);

impl std::ops::Add for FdVec {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self(self.0.iter().zip(&o.0).map(|(a, b)| a + b).collect())
    }
}
impl std::ops::Sub for FdVec {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self(self.0.iter().zip(&o.0).map(|(a, b)| a - b).collect())
    }
}
impl std::ops::Mul<f64> for FdVec {
    type Output = Self;
    fn mul(self, k: f64) -> Self {
        Self(self.0.iter().map(|a| a * k).collect())
    }
}

/// The SITS's motion along a joint trajectory by finite differences of FK alone: ground
/// rotation, centroid position, ω from Ṙ Rᵀ.
struct FdMotion<'a> {
    robot: &'a Robot,
    tr: &'a Traj,
}

impl FdMotion<'_> {
    fn rotation(&self, t: f64) -> Matrix3<f64> {
        *self.robot.fk(&self.tr.q(t)).rotation.matrix()
    }
    fn centroid(&self, t: f64) -> Vector3<f64> {
        (self.robot.fk(&self.tr.q(t)) * Point3::from(self.robot.payload.com_m)).coords
    }
    fn sensor_origin(&self, t: f64) -> Vector3<f64> {
        (self.robot.fk(&self.tr.q(t)) * self.robot.ft_sensor).translation.vector
    }
    fn omega(&self, t: f64) -> Vector3<f64> {
        vee(&(d1(|s| self.rotation(s), t, DT_S) * self.rotation(t).transpose()))
    }
    fn alpha(&self, t: f64) -> Vector3<f64> {
        d1(|s| self.omega(s), t, DT_S)
    }
    fn centroid_acc(&self, t: f64) -> Vector3<f64> {
        d2(|s| self.centroid(s), t, DT_S)
    }
    /// Angular momentum about the centroid, ground frame.
    fn angular_momentum(&self, t: f64) -> Vector3<f64> {
        let r = self.rotation(t);
        r * self.robot.payload.inertia_kgm2 * r.transpose() * self.omega(t)
    }
}

/// The sensor reading rotated into the ground frame (torque still about the sensor origin).
fn to_ground(robot: &Robot, q: &JointVector, w: &Wrench) -> (Vector3<f64>, Vector3<f64>) {
    let sensor = robot.fk(q) * robot.ft_sensor;
    (sensor.rotation * w.force_n, sensor.rotation * w.torque_nm)
}

/// The KR60 with the sensor at `mount`, and the same robot with a massless SITS (the payload's
/// share of the torques is their difference).
fn with_and_without_sits(mount: nalgebra::IsometryMatrix3<f64>) -> (Robot, Robot) {
    let mut robot = KR60.clone();
    robot.ft_sensor = mount;
    let mut bare = robot.clone();
    bare.payload.mass_kg = 0.0;
    bare.payload.inertia_kgm2 = Matrix3::zeros();
    (robot, bare)
}

/// The payload's share of the joint torques implied by a sensor reading: −J_sᵀ (f, n) with the
/// sensor Jacobian J_s by central differences of FK and (f, n) in the ground frame.
fn payload_share(robot: &Robot, q: &JointVector, wrench: &Wrench) -> JointVector {
    let (f, n) = to_ground(robot, q, wrench);
    JointVector::from_fn(|j, _| {
        let e = unit(j);
        let sensor = |s: f64| robot.fk(&(q + e * s)) * robot.ft_sensor;
        let jv = d1(|s| sensor(s).translation.vector, 0.0, 1e-4);
        let jw =
            vee(&(d1(|s| *sensor(s).rotation.matrix(), 0.0, 1e-4)
                * sensor(0.0).rotation.matrix().transpose()));
        -(jv.dot(&f) + jw.dot(&n))
    })
}

fn sensor_pose() -> impl Strategy<Value = nalgebra::IsometryMatrix3<f64>> {
    (prop::array::uniform3(-0.1f64..0.1), prop::array::uniform3(-3.2f64..3.2)).prop_map(|(p, r)| {
        let rot = UnitQuaternion::from_euler_angles(r[0], r[1], r[2]).to_rotation_matrix();
        nalgebra::IsometryMatrix3::from_parts(Translation3::from(Vector3::from(p)), rot)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// At rest the sensor reads the SITS's weight (G = 271.26 N) and its moment about the
    /// sensor origin, in the sensor frame, for any sensor mounting.
    #[test]
    fn sensor_at_rest_reads_the_weight(q in joints(), mount in sensor_pose(), use_mount in any::<bool>()) {
        let mut robot = KR60.clone();
        if use_mount {
            robot.ft_sensor = mount;
        }
        let zero = JointVector::zeros();
        let w = wrench_from_joints(&robot, &q, &zero, &zero);
        let (f, n) = to_ground(&robot, &q, &w);
        let weight = robot.gravity_m_s2 * robot.payload.mass_kg;
        let centroid = (robot.fk(&q) * Point3::from(robot.payload.com_m)).coords;
        let origin = (robot.fk(&q) * robot.ft_sensor).translation.vector;
        prop_assert!(close_v(&f, &weight, 1e-9));
        prop_assert!(close_v(&n, &(centroid - origin).cross(&weight), 1e-9));
        prop_assert!((w.force_n.norm() - 271.26).abs() < 1e-3, "|f| = {}", w.force_n.norm());
    }

    /// Moving, the reading balances the SITS's momentum: m a_c = m g − f and
    /// d/dt (I ω) = r × f − n (about the centroid, ground frame), a_c and I ω by finite
    /// differences of FK. Tolerances are far below γ_M (0.05 N, 0.015 N m).
    #[test]
    fn sensor_moving_balances_momentum(tr in traj(), t in 0.0f64..5.0, mount in sensor_pose()) {
        let mut robot = KR60.clone();
        robot.ft_sensor = mount;
        let q = tr.q(t);
        let w = Dynamics::new(&robot).wrench_from_joints(&q, &tr.qd(t), &tr.qdd(t));
        let (f, n) = to_ground(&robot, &q, &w);
        let fd = FdMotion { robot: &robot, tr: &tr };
        let m = robot.payload.mass_kg;
        let f_expected = (robot.gravity_m_s2 - fd.centroid_acc(t)) * m;
        prop_assert!(close_v(&f, &f_expected, 1e-6), "f {f} vs {f_expected}");
        let r = fd.centroid(t) - fd.sensor_origin(t);
        let dl_dt = d1(|s| fd.angular_momentum(s), t, DT_S);
        let n_expected = r.cross(&f_expected) - dl_dt;
        prop_assert!(close_v(&n, &n_expected, 1e-6), "n {n} vs {n_expected}");
    }

    /// The joint-trajectory reading (^IT M_ITa) equals the given-motion reading (^IT M_IT)
    /// fed the same motion, taken from FK by finite differences.
    #[test]
    fn wrench_from_joints_equals_wrench_from_motion(tr in traj(), t in 0.0f64..5.0) {
        let robot = &*KR60;
        let fd = FdMotion { robot, tr: &tr };
        let motion = Dynamics::new(robot).flange_motion(&tr.q(t), &tr.qd(t), &tr.qdd(t));
        let rotation = Rotation3::from_matrix_unchecked(fd.rotation(t));
        prop_assert!((motion.rotation_ground.matrix() - rotation.matrix()).norm() < 1e-12);
        prop_assert!(close_v(&motion.omega_ground, &fd.omega(t), 1e-8));
        prop_assert!(close_v(&motion.alpha_ground, &fd.alpha(t), 1e-6));
        prop_assert!(close_v(&motion.centroid_acc_ground, &fd.centroid_acc(t), 1e-6));
        let given = wrench_from_motion(robot, &rotation, &fd.centroid_acc(t), &fd.omega(t), &fd.alpha(t));
        let planned = wrench_from_joints(robot, &tr.q(t), &tr.qd(t), &tr.qdd(t));
        prop_assert!(close_v(&planned.force_n, &given.force_n, 1e-5));
        prop_assert!(close_v(&planned.torque_nm, &given.torque_nm, 1e-6));
    }

    /// The payload's share of the joint torques is the sensor wrench mapped through the
    /// sensor Jacobian: τ(with SITS) − τ(massless SITS) = −J_sᵀ (f, n), J_s by finite
    /// differences of FK. Ties the RNEA's merged payload to the F/T model.
    #[test]
    fn payload_torques_are_sensor_jacobian_transpose(tr in traj(), t in 0.0f64..5.0, mount in sensor_pose()) {
        let (robot, bare) = with_and_without_sits(mount);
        let (q, qd, qdd) = (tr.q(t), tr.qd(t), tr.qdd(t));
        let tau = Dynamics::new(&robot).rigid_body_torques(&q, &qd, &qdd) - Dynamics::new(&bare).rigid_body_torques(&q, &qd, &qdd);
        let expected = payload_share(&robot, &q, &wrench_from_joints(&robot, &q, &qd, &qdd));
        for j in 0..N_JOINTS {
            prop_assert!(close(tau[j], expected[j], 1e-6, 1e-8), "joint {}: {} vs {}", j + 1, tau[j], expected[j]);
        }
    }
}

/// `|a − b| ≤ rel · |b|` over the whole vector (components may cancel to ~0, the vector does not).
fn close_rel<const D: usize>(a: &nalgebra::SVector<f64, D>, b: &nalgebra::SVector<f64, D>, rel: f64) -> bool {
    (a - b).norm() <= rel * b.norm()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// One Newton–Euler pass gives what the two separate recursions give: the RNEA's torques
    /// (rigid, friction, total) and the F/T reading from the flange motion, for any sensor
    /// mounting, to rounding.
    #[test]
    fn one_pass_equals_the_two_recursions(tr in traj(), t in 0.0f64..5.0, mount in sensor_pose(), use_mount in any::<bool>()) {
        let mut robot = KR60.clone();
        if use_mount {
            robot.ft_sensor = mount;
        }
        let dynamics = Dynamics::new(&robot);
        let (q, qd, qdd) = (tr.q(t), tr.qd(t), tr.qdd(t));
        let one = dynamics.torques_and_wrench(&q, &qd, &qdd);
        let tau = dynamics.inverse_dynamics(&q, &qd, &qdd);
        let w = dynamics.wrench_from_joints(&q, &qd, &qdd);
        // Same recursion, same operations: the torques are bit-identical.
        prop_assert_eq!(one.torques, tau);
        // The wrench takes another route (gravity through the chain instead of rotated once).
        prop_assert!(close_rel(&one.wrench.force_n, &w.force_n, 1e-12), "f {} vs {}", one.wrench.force_n, w.force_n);
        prop_assert!(close_rel(&one.wrench.torque_nm, &w.torque_nm, 1e-12), "n {} vs {}", one.wrench.torque_nm, w.torque_nm);
    }

    /// The one-pass outputs on their own satisfy the physics the separate ones do: the drives'
    /// power is dE/dt plus the friction's Σ C q̇², and the payload's share of the rigid torques
    /// is the reading from the same call mapped through the sensor Jacobian, −J_sᵀ (f, n).
    #[test]
    fn one_pass_balances_energy_and_payload_wrench(tr in traj(), t in 0.0f64..5.0, mount in sensor_pose()) {
        let (robot, bare) = with_and_without_sits(mount);
        let (q, qd, qdd) = (tr.q(t), tr.qd(t), tr.qdd(t));
        let one = Dynamics::new(&robot).torques_and_wrench(&q, &qd, &qdd);
        let dissipation: f64 = (0..N_JOINTS).map(|i| robot.viscous_friction_nms_rad[i] * qd[i] * qd[i]).sum();
        let de_dt = d1(|s| mechanical_energy(&robot, &tr.q(s), &tr.qd(s)).total_j(), t, DT_S);
        let scale = joint_power_w(&one.torques.total_nm, &qd);
        let residual = one.torques.total_nm.dot(&qd) - de_dt - dissipation;
        prop_assert!(residual.abs() <= 1e-6 + 1e-8 * scale, "residual {residual} W, scale {scale} W");
        let payload_tau = one.torques.rigid_nm - Dynamics::new(&bare).torques_and_wrench(&q, &qd, &qdd).torques.rigid_nm;
        let expected = payload_share(&robot, &q, &one.wrench);
        for j in 0..N_JOINTS {
            prop_assert!(close(payload_tau[j], expected[j], 1e-6, 1e-8), "joint {}: {} vs {}", j + 1, payload_tau[j], expected[j]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The flange state the checks of Eq. 1, 2 and 9 use: its motion is `flange_motion`'s to
    /// the bit, its rotation the forward kinematics', and its origin velocity and angular
    /// velocity the geometric Jacobian's J q̇ and the time derivative of the FK position.
    #[test]
    fn flange_state_is_fk_jacobian_and_flange_motion(tr in traj(), t in 0.0f64..5.0) {
        let dynamics = Dynamics::new(&KR60);
        let (q, qd, qdd) = (tr.q(t), tr.qd(t), tr.qdd(t));
        let state = dynamics.flange_state(&q, &qd, &qdd);
        prop_assert_eq!(state.motion, dynamics.flange_motion(&q, &qd, &qdd));
        let pose = KR60.fk(&q);
        prop_assert!((state.motion.rotation_ground.matrix() - pose.rotation.matrix()).norm() < 1e-14);
        let twist = KR60.jacobian(&q) * qd;
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let w = Vector3::new(twist[3], twist[4], twist[5]);
        prop_assert!((state.origin_velocity_ground - v).norm() <= 1e-12 * (1.0 + v.norm()), "v {} vs J q̇ {}", state.origin_velocity_ground, v);
        prop_assert!((state.motion.omega_ground - w).norm() <= 1e-12 * (1.0 + w.norm()));
        let fd = d1(|s| KR60.fk(&tr.q(s)).translation.vector, t, DT_S);
        prop_assert!((state.origin_velocity_ground - fd).norm() <= 1e-6 * (1.0 + fd.norm()), "v {} vs d/dt FK {}", state.origin_velocity_ground, fd);
    }
}
