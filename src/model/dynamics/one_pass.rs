//! Joint torques and the F/T sensor reading from one Newton–Euler pass (Eq. 10 and 11).
//!
//! [`Dynamics::inverse_dynamics`] and [`Dynamics::wrench_from_joints`] each run their own
//! outward recursion. Both need the same link motion: the RNEA starts from the base
//! accelerating at −g, so its link-6 (= flange = SITS frame) origin acceleration is
//! already a_6 − g in flange axes, and the SITS centroid's a_c − g follows by the rigid-body
//! formula; the sensor reading f = m (g − a_c), n = r × f − (I α + ω × I ω) needs nothing
//! else. The mock bridge needs both at every state, so one pass halves its work.

use super::ft_sensor::{Wrench, sensor_wrench_flange};
use super::rnea::{Dynamics, JointTorques};
use crate::model::robot::{JointVector, N_JOINTS};

/// Joint torques and sensor reading at one joint state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorquesAndWrench {
    /// As [`Dynamics::inverse_dynamics`].
    pub torques: JointTorques,
    /// As [`Dynamics::wrench_from_joints`].
    pub wrench: Wrench,
}

impl Dynamics {
    /// Joint torques (rigid body + viscous friction) and the F/T sensor reading at
    /// (q, q̇, q̈) from a single forward/backward recursion: equal to
    /// [`Dynamics::inverse_dynamics`] and [`Dynamics::wrench_from_joints`] up to rounding.
    /// Units: rad, rad/s, rad/s² in; N m, N out.
    pub fn torques_and_wrench(
        &self,
        q: &JointVector,
        qd: &JointVector,
        qdd: &JointVector,
    ) -> TorquesAndWrench {
        let (kin, sc) = self.forward(q, qd, qdd, self.base_acc_m_s2);
        let rigid_nm = self.backward(&kin, &sc);
        let friction_nm = self.friction_torques(qd);
        let k = &kin[N_JOINTS - 1];
        let r_c = self.payload.com_m;
        // Gravity trick: this is a_c − g of the SITS centroid, flange axes.
        let acc_c_minus_g = k.acc + k.alpha.cross(&r_c) + k.omega.cross(&k.omega.cross(&r_c));
        let wrench =
            sensor_wrench_flange(&self.payload, &self.ft_sensor, &k.omega, &k.alpha, &-acc_c_minus_g);
        TorquesAndWrench {
            torques: JointTorques { rigid_nm, friction_nm, total_nm: rigid_nm + friction_nm },
            wrench,
        }
    }
}
