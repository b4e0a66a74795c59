//! The check every setpoint passes before it is sent: position, velocity and acceleration
//! against the robot's limits, and jerk from two consecutive setpoints (Δq̈ / Δt).

use crate::model::robot::{JointLimits, N_JOINTS};
use crate::motion::interpolate::JointSample;

/// Which limit a setpoint broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitKind {
    /// A value is NaN or infinite.
    NotFinite,
    /// Outside [q_min, q_max].
    Position,
    /// |q̇| above q̇_max.
    Velocity,
    /// |q̈| above q̈_max.
    Acceleration,
    /// |Δq̈ / Δt| above the jerk limit.
    Jerk,
}

/// A broken limit: which, on which joint (0-based), the value and the limit.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{kind:?} limit of joint {} broken: {value} beyond {limit}", joint + 1)]
pub struct LimitViolation {
    /// Which limit.
    pub kind: LimitKind,
    /// Joint index, 0-based.
    pub joint: usize,
    /// The offending value (rad, rad/s, rad/s², rad/s³).
    pub value: f64,
    /// The limit it broke, slack included.
    pub limit: f64,
}

/// The robot's joint limits with a relative slack, for setpoints `period_s` apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointLimits {
    limits: JointLimits,
    /// Relative slack on velocity, acceleration and jerk; absolute `slack × 1e-3` rad on position.
    pub slack: f64,
    /// Time between consecutive setpoints (s).
    pub period_s: f64,
}

impl SetpointLimits {
    /// Limits for setpoints every `period_s`.
    pub fn new(limits: JointLimits, slack: f64, period_s: f64) -> Self {
        Self { limits, slack, period_s }
    }

    /// The robot limits without slack.
    pub fn joint_limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Checks `sp`; `previous_qdd` is the acceleration of the setpoint sent one period
    /// before (None for the first setpoint, whose jerk is not defined).
    pub fn check(
        &self,
        sp: &JointSample<N_JOINTS>,
        previous_qdd: Option<&[f64; N_JOINTS]>,
    ) -> Result<(), LimitViolation> {
        self.check_after(sp, previous_qdd, 1)
    }

    /// [`check`](Self::check) for a setpoint `periods` periods after the one with
    /// `previous_qdd` (a daemon that overran deadlines sends the state at its next one).
    pub fn check_after(
        &self,
        sp: &JointSample<N_JOINTS>,
        previous_qdd: Option<&[f64; N_JOINTS]>,
        periods: u64,
    ) -> Result<(), LimitViolation> {
        let dt_s = self.period_s * periods.max(1) as f64;
        let l = &self.limits;
        let k = 1.0 + self.slack;
        for i in 0..N_JOINTS {
            let (q, qd, qdd) = (sp.q_rad[i], sp.qd_rad_s[i], sp.qdd_rad_s2[i]);
            let bad = |kind, value, limit| Err(LimitViolation { kind, joint: i, value, limit });
            if !(q.is_finite() && qd.is_finite() && qdd.is_finite()) {
                return bad(LimitKind::NotFinite, if q.is_finite() { qd } else { q }, f64::INFINITY);
            }
            let pos_slack = self.slack * 1e-3;
            if q < l.q_min_rad[i] - pos_slack {
                return bad(LimitKind::Position, q, l.q_min_rad[i] - pos_slack);
            }
            if q > l.q_max_rad[i] + pos_slack {
                return bad(LimitKind::Position, q, l.q_max_rad[i] + pos_slack);
            }
            if qd.abs() > l.qd_max_rad_s[i] * k {
                return bad(LimitKind::Velocity, qd, l.qd_max_rad_s[i] * k);
            }
            if qdd.abs() > l.qdd_max_rad_s2[i] * k {
                return bad(LimitKind::Acceleration, qdd, l.qdd_max_rad_s2[i] * k);
            }
            if let Some(prev) = previous_qdd {
                let jerk = (qdd - prev[i]) / dt_s;
                if jerk.abs() > l.qddd_max_rad_s3[i] * k {
                    return bad(LimitKind::Jerk, jerk, l.qddd_max_rad_s3[i] * k);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> SetpointLimits {
        let l = JointLimits {
            q_min_rad: [-1.0; 6],
            q_max_rad: [1.0; 6],
            qd_max_rad_s: [2.0; 6],
            qdd_max_rad_s2: [10.0; 6],
            qddd_max_rad_s3: [100.0; 6],
        };
        SetpointLimits::new(l, 0.0, 1e-3)
    }

    #[test]
    fn each_limit_is_caught_on_the_joint_that_breaks_it() {
        let lim = limits();
        let ok = JointSample::<6> { q_rad: [0.5; 6], qd_rad_s: [1.0; 6], qdd_rad_s2: [5.0; 6] };
        assert_eq!(lim.check(&ok, None), Ok(()));
        let mut s = ok;
        s.q_rad[2] = 1.01;
        assert_eq!(lim.check(&s, None).unwrap_err().kind, LimitKind::Position);
        assert_eq!(lim.check(&s, None).unwrap_err().joint, 2);
        let mut s = ok;
        s.qd_rad_s[4] = -2.5;
        assert_eq!(lim.check(&s, None).unwrap_err().kind, LimitKind::Velocity);
        let mut s = ok;
        s.qdd_rad_s2[0] = 11.0;
        assert_eq!(lim.check(&s, None).unwrap_err().kind, LimitKind::Acceleration);
        let mut s = ok;
        s.q_rad[5] = f64::NAN;
        assert_eq!(lim.check(&s, None).unwrap_err().kind, LimitKind::NotFinite);
    }

    /// Jerk is Δq̈/Δt: 0.1 rad/s² in 1 ms is 100 rad/s³ (at the limit), 0.11 breaks it.
    #[test]
    fn jerk_comes_from_consecutive_accelerations() {
        let lim = limits();
        let s = JointSample::<6> { q_rad: [0.0; 6], qd_rad_s: [0.0; 6], qdd_rad_s2: [5.0; 6] };
        let mut prev = [4.9; 6];
        assert_eq!(lim.check(&s, Some(&prev)), Ok(()));
        prev[3] = 4.89;
        let e = lim.check(&s, Some(&prev)).unwrap_err();
        assert_eq!((e.kind, e.joint), (LimitKind::Jerk, 3));
        assert!((e.value - 110.0).abs() < 1e-6);
    }
}
