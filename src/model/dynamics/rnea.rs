//! Recursive Newton–Euler inverse dynamics of the KR60 with the SITS on its flange (Eq. 10).
//!
//! Frames are the standard-DH frames of [`crate::model::kinematics::fk`]: link i carries
//! DH frame i, whose origin o_i lies on the axis of joint i+1, and joint i turns about
//! z_{i-1}. Every vector of link i is kept in frame i, so the rotation between
//! neighbours is the DH rotation `Rz(theta_i) Rx(alpha_i)`, applied here in closed form
//! from precomputed sin/cos of alpha (no matrices are built in the loop).
//!
//! The payload is rigidly fixed in the flange frame (= DH frame 6), so it is merged
//! with link 6 once, by the parallel-axis theorem, in [`Dynamics::new`]. Gravity enters
//! the classic way, as an upward acceleration `-g` of the base.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::model::robot::{JointVector, N_JOINTS, RigidBody, Robot};

/// Per-link constants of the recursion, all in DH frame i.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LinkConst {
    sin_alpha: f64,
    cos_alpha: f64,
    theta_offset_rad: f64,
    /// o_i − o_{i−1} in frame i: `(a, d sin(alpha), d cos(alpha))`.
    p_star_m: Vector3<f64>,
    /// z_{i−1} in frame i: `(0, sin(alpha), cos(alpha))`.
    z_prev: Vector3<f64>,
    mass_kg: f64,
    /// Centre of mass relative to o_i, frame i.
    com_m: Vector3<f64>,
    /// Inertia about the centre of mass, frame-i axes.
    inertia_kgm2: Matrix3<f64>,
    friction_nms_rad: f64,
}

/// Joint torques of one inverse-dynamics evaluation (N m), split by cause.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTorques {
    /// Rigid-body part: inertia, Coriolis/centrifugal and gravity of links and payload.
    pub rigid_nm: JointVector,
    /// Viscous friction `C_i * qd_i`.
    pub friction_nm: JointVector,
    /// What the drives must deliver: `rigid_nm + friction_nm` (the paper's T_qi, Eq. 8).
    pub total_nm: JointVector,
}

/// Motion of the flange (DH frame 6) and of the SITS centroid, in the ground frame.
/// Gravity is not in these accelerations: they are kinematic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlangeMotion {
    /// Flange (= SITS) rotation, flange axes → ground axes.
    pub rotation_ground: Rotation3<f64>,
    /// Angular velocity ω (rad/s).
    pub omega_ground: Vector3<f64>,
    /// Angular acceleration α (rad/s²).
    pub alpha_ground: Vector3<f64>,
    /// Acceleration of the flange origin (m/s²).
    pub origin_acc_ground: Vector3<f64>,
    /// Acceleration of the SITS centroid r_c (m/s²).
    pub centroid_acc_ground: Vector3<f64>,
}

/// [`FlangeMotion`] with the velocity of the flange origin (ground frame, m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlangeState {
    /// Rotation, angular velocity and accelerations.
    pub motion: FlangeMotion,
    /// Velocity of the flange origin (m/s).
    pub origin_velocity_ground: Vector3<f64>,
}

/// Precomputed dynamic model: build once per robot, then call [`Dynamics::inverse_dynamics`]
/// as often as needed (no allocation, fixed-size types only).
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics {
    links: [LinkConst; N_JOINTS],
    /// −g in DH frame 0: the base acceleration that makes gravity appear in every link.
    pub(super) base_acc_m_s2: Vector3<f64>,
    base_rotation: Rotation3<f64>,
    pub(super) gravity_ground_m_s2: Vector3<f64>,
    pub(super) payload: RigidBody,
    pub(super) ft_sensor: nalgebra::IsometryMatrix3<f64>,
}

/// Two rigid bodies in the same frame as one (parallel-axis theorem).
pub fn combine_bodies(a: &RigidBody, b: &RigidBody) -> RigidBody {
    let mass_kg = a.mass_kg + b.mass_kg;
    if mass_kg <= 0.0 {
        // Two massless bodies: the inertias still add (both are about their own, arbitrary, point).
        return RigidBody {
            mass_kg: 0.0,
            com_m: Vector3::zeros(),
            inertia_kgm2: a.inertia_kgm2 + b.inertia_kgm2,
        };
    }
    let com_m = (a.com_m * a.mass_kg + b.com_m * b.mass_kg) / mass_kg;
    let shift = |body: &RigidBody| {
        let d = body.com_m - com_m;
        (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * body.mass_kg
    };
    RigidBody { mass_kg, com_m, inertia_kgm2: a.inertia_kgm2 + shift(a) + b.inertia_kgm2 + shift(b) }
}

/// `Rz(theta) Rx(alpha)` transposed, applied to `v`: a vector of frame i−1 into frame i.
#[inline(always)]
fn to_child(l: &LinkConst, st: f64, ct: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let ux = ct * v.x + st * v.y;
    let uy = -st * v.x + ct * v.y;
    Vector3::new(ux, l.cos_alpha * uy + l.sin_alpha * v.z, -l.sin_alpha * uy + l.cos_alpha * v.z)
}

/// `Rz(theta) Rx(alpha)` applied to `v`: a vector of frame i into frame i−1.
#[inline(always)]
fn to_parent(l: &LinkConst, st: f64, ct: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let wy = l.cos_alpha * v.y - l.sin_alpha * v.z;
    let wz = l.sin_alpha * v.y + l.cos_alpha * v.z;
    Vector3::new(ct * v.x - st * wy, st * v.x + ct * wy, wz)
}

/// Velocities and accelerations of one link from the forward recursion, frame i.
#[derive(Debug, Clone, Copy)]
pub(super) struct LinkKinematics {
    pub(super) omega: Vector3<f64>,
    pub(super) alpha: Vector3<f64>,
    /// Acceleration of o_i (including −g when the recursion starts from the gravity trick).
    pub(super) acc: Vector3<f64>,
}

/// The forward recursion's result: every link's motion, and sin/cos of every DH angle.
pub(super) type ForwardPass = ([LinkKinematics; N_JOINTS], [(f64, f64); N_JOINTS]);

impl Dynamics {
    /// Precomputes the per-link constants, merging the payload into link 6.
    pub fn new(robot: &Robot) -> Self {
        let links = std::array::from_fn(|i| {
            let row = &robot.dh[i];
            let (sin_alpha, cos_alpha) = row.alpha_rad.sin_cos();
            let body = if i == N_JOINTS - 1 {
                combine_bodies(&robot.links[i], &robot.payload)
            } else {
                robot.links[i]
            };
            LinkConst {
                sin_alpha,
                cos_alpha,
                theta_offset_rad: row.theta_offset_rad,
                p_star_m: Vector3::new(row.a_m, row.d_m * sin_alpha, row.d_m * cos_alpha),
                z_prev: Vector3::new(0.0, sin_alpha, cos_alpha),
                mass_kg: body.mass_kg,
                com_m: body.com_m,
                inertia_kgm2: body.inertia_kgm2,
                friction_nms_rad: robot.viscous_friction_nms_rad[i],
            }
        });
        let base_rotation = robot.base.rotation;
        Self {
            links,
            base_acc_m_s2: -(base_rotation.inverse() * robot.gravity_m_s2),
            base_rotation,
            gravity_ground_m_s2: robot.gravity_m_s2,
            payload: robot.payload,
            ft_sensor: robot.ft_sensor,
        }
    }

    /// Forward recursion (outward): ω, α and origin acceleration of every link in its own
    /// frame, plus sin/cos of every DH angle for the backward pass.
    #[inline(always)]
    pub(super) fn forward(
        &self,
        q: &JointVector,
        qd: &JointVector,
        qdd: &JointVector,
        base_acc: Vector3<f64>,
    ) -> ForwardPass {
        let sc = std::array::from_fn(|i| (q[i] + self.links[i].theta_offset_rad).sin_cos());
        (self.forward_from_sin_cos(&sc, qd, qdd, base_acc), sc)
    }

    /// [`Dynamics::forward`] with sin/cos of the DH angles given.
    #[inline(always)]
    fn forward_from_sin_cos(
        &self,
        sc: &[(f64, f64); N_JOINTS],
        qd: &JointVector,
        qdd: &JointVector,
        base_acc: Vector3<f64>,
    ) -> [LinkKinematics; N_JOINTS] {
        let mut kin =
            [LinkKinematics { omega: Vector3::zeros(), alpha: Vector3::zeros(), acc: Vector3::zeros() };
                N_JOINTS];
        let mut omega = Vector3::zeros();
        let mut alpha = Vector3::zeros();
        let mut acc = base_acc;
        for i in 0..N_JOINTS {
            let l = &self.links[i];
            let (st, ct) = sc[i];
            // In frame i−1 the joint axis is e_z, so ω × (e_z qd) = (ω_y qd, −ω_x qd, 0).
            let w_in = Vector3::new(omega.x, omega.y, omega.z + qd[i]);
            let a_in = Vector3::new(alpha.x + omega.y * qd[i], alpha.y - omega.x * qd[i], alpha.z + qdd[i]);
            let omega_i = to_child(l, st, ct, &w_in);
            let alpha_i = to_child(l, st, ct, &a_in);
            let acc_i = to_child(l, st, ct, &acc)
                + alpha_i.cross(&l.p_star_m)
                + omega_i.cross(&omega_i.cross(&l.p_star_m));
            kin[i] = LinkKinematics { omega: omega_i, alpha: alpha_i, acc: acc_i };
            omega = omega_i;
            alpha = alpha_i;
            acc = acc_i;
        }
        kin
    }

    /// Rigid-body joint torques τ(q, q̇, q̈) of links and payload under gravity, without
    /// friction (Eq. 10). Units: rad, rad/s, rad/s² in; N m out.
    pub fn rigid_body_torques(&self, q: &JointVector, qd: &JointVector, qdd: &JointVector) -> JointVector {
        let (kin, sc) = self.forward(q, qd, qdd, self.base_acc_m_s2);
        self.backward(&kin, &sc)
    }

    /// Backward recursion (inward) over a forward pass started with the gravity trick:
    /// the rigid-body joint torques (N m).
    #[inline(always)]
    pub(super) fn backward(
        &self,
        kin: &[LinkKinematics; N_JOINTS],
        sc: &[(f64, f64); N_JOINTS],
    ) -> JointVector {
        // Each link's inertial force F = m a_c and moment N = I α + ω × I ω about its
        // centre of mass, frame i.
        let mut big_f = [Vector3::zeros(); N_JOINTS];
        let mut big_n = [Vector3::zeros(); N_JOINTS];
        for i in 0..N_JOINTS {
            let (l, k) = (&self.links[i], &kin[i]);
            let acc_c = k.acc + k.alpha.cross(&l.com_m) + k.omega.cross(&k.omega.cross(&l.com_m));
            big_f[i] = acc_c * l.mass_kg;
            big_n[i] = l.inertia_kgm2 * k.alpha + k.omega.cross(&(l.inertia_kgm2 * k.omega));
        }
        // Inward: force and moment (about o_{i−1}) that link i receives from link i−1.
        let mut tau = JointVector::zeros();
        let l = &self.links[N_JOINTS - 1];
        let mut f = big_f[N_JOINTS - 1];
        let mut n = (l.p_star_m + l.com_m).cross(&f) + big_n[N_JOINTS - 1];
        tau[N_JOINTS - 1] = n.dot(&l.z_prev);
        for i in (0..N_JOINTS - 1).rev() {
            let l = &self.links[i];
            let (st, ct) = sc[i + 1];
            let lc = &self.links[i + 1];
            let f_child = to_parent(lc, st, ct, &f);
            let n_child = to_parent(lc, st, ct, &n);
            // Newton and Euler for link i: p* × f_i + s × F = p* × f_child + (p* + s) × F.
            f = f_child + big_f[i];
            n = n_child + l.p_star_m.cross(&f) + l.com_m.cross(&big_f[i]) + big_n[i];
            tau[i] = n.dot(&l.z_prev);
        }
        tau
    }

    /// Viscous friction torques `C_i * qd_i` (N m).
    #[inline]
    pub fn friction_torques(&self, qd: &JointVector) -> JointVector {
        JointVector::from_fn(|i, _| self.links[i].friction_nms_rad * qd[i])
    }

    /// Full inverse dynamics: rigid-body torques, friction, and their sum.
    pub fn inverse_dynamics(&self, q: &JointVector, qd: &JointVector, qdd: &JointVector) -> JointTorques {
        let rigid_nm = self.rigid_body_torques(q, qd, qdd);
        let friction_nm = self.friction_torques(qd);
        JointTorques { rigid_nm, friction_nm, total_nm: rigid_nm + friction_nm }
    }

    /// [`Dynamics::inverse_dynamics`] with the sines and cosines of the DH angles
    /// θ_i = q_i + offset_i already known ([`Robot::dh_sin_cos`] of the robot this was
    /// built from: the same bits as computed here), for a caller that needed them first.
    pub fn inverse_dynamics_from_sin_cos(
        &self,
        sc: &[(f64, f64); N_JOINTS],
        qd: &JointVector,
        qdd: &JointVector,
    ) -> JointTorques {
        let kin = self.forward_from_sin_cos(sc, qd, qdd, self.base_acc_m_s2);
        let rigid_nm = self.backward(&kin, sc);
        let friction_nm = self.friction_torques(qd);
        JointTorques { rigid_nm, friction_nm, total_nm: rigid_nm + friction_nm }
    }

    /// Holding torques at rest, τ_g(q) (N m).
    pub fn gravity_torques(&self, q: &JointVector) -> JointVector {
        let zero = JointVector::zeros();
        self.rigid_body_torques(q, &zero, &zero)
    }

    /// Flange and SITS-centroid motion in the ground frame from the joint motion, by the
    /// same outward recursion as the RNEA (started without gravity).
    pub fn flange_motion(&self, q: &JointVector, qd: &JointVector, qdd: &JointVector) -> FlangeMotion {
        let (kin, sc) = self.forward(q, qd, qdd, Vector3::zeros());
        self.in_ground(&kin, &sc)
    }

    /// [`Dynamics::flange_motion`] and the velocity of the flange origin, from one outward
    /// recursion: everything the checks of Eq. 1, 2 and 9 need of a joint state, without
    /// the forward kinematics and Jacobian (whose sin/cos the recursion already has). The
    /// motion is the same bits as `flange_motion`'s.
    pub fn flange_state(&self, q: &JointVector, qd: &JointVector, qdd: &JointVector) -> FlangeState {
        let (kin, sc) = self.forward(q, qd, qdd, Vector3::zeros());
        let motion = self.in_ground(&kin, &sc);
        // v_i = R_iᵀ v_{i−1} + ω_i × p*_i, frame i (o_i moves with link i).
        let mut v = Vector3::zeros();
        for i in 0..N_JOINTS {
            let (st, ct) = sc[i];
            let l = &self.links[i];
            v = to_child(l, st, ct, &v) + kin[i].omega.cross(&l.p_star_m);
        }
        FlangeState { origin_velocity_ground: motion.rotation_ground * v, motion }
    }

    /// The flange's motion of a forward pass, in the ground frame.
    fn in_ground(&self, kin: &[LinkKinematics; N_JOINTS], sc: &[(f64, f64); N_JOINTS]) -> FlangeMotion {
        let mut rot = *self.base_rotation.matrix();
        for i in 0..N_JOINTS {
            let (st, ct) = sc[i];
            let l = &self.links[i];
            let (sa, ca) = (l.sin_alpha, l.cos_alpha);
            let r = Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
            rot *= r;
        }
        let k = &kin[N_JOINTS - 1];
        let r_c = self.payload.com_m;
        let acc_c = k.acc + k.alpha.cross(&r_c) + k.omega.cross(&k.omega.cross(&r_c));
        FlangeMotion {
            rotation_ground: Rotation3::from_matrix_unchecked(rot),
            omega_ground: rot * k.omega,
            alpha_ground: rot * k.alpha,
            origin_acc_ground: rot * k.acc,
            centroid_acc_ground: rot * acc_c,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combining_two_point_masses_gives_the_dumbbell_inertia() {
        // Masses m1, m2 a distance d apart along x: COM at the mass-weighted mean, inertia
        // about it μ d² about y and z, zero about x (μ = m1 m2 / (m1 + m2)).
        let point = |m: f64, x: f64| RigidBody {
            mass_kg: m,
            com_m: Vector3::new(x, 0.0, 0.0),
            inertia_kgm2: Matrix3::zeros(),
        };
        let (m1, m2, d) = (2.0, 6.0, 0.8);
        let c = combine_bodies(&point(m1, 0.1), &point(m2, 0.1 + d));
        let mu = m1 * m2 / (m1 + m2);
        assert!((c.mass_kg - 8.0).abs() < 1e-15);
        assert!((c.com_m.x - (0.1 + d * m2 / (m1 + m2))).abs() < 1e-15);
        let expected = Matrix3::from_diagonal(&Vector3::new(0.0, mu * d * d, mu * d * d));
        assert!((c.inertia_kgm2 - expected).norm() < 1e-14);
    }

    #[test]
    fn a_massless_payload_leaves_the_link_unchanged() {
        let link = RigidBody {
            mass_kg: 15.0,
            com_m: Vector3::new(0.0, 0.0, -0.03),
            inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(0.041, 0.041, 0.075)),
        };
        let none =
            RigidBody { mass_kg: 0.0, com_m: Vector3::new(0.0, 0.0, 0.25), inertia_kgm2: Matrix3::zeros() };
        let c = combine_bodies(&link, &none);
        assert!((c.com_m - link.com_m).norm() < 1e-15);
        assert!((c.inertia_kgm2 - link.inertia_kgm2).norm() < 1e-15);
    }
}
