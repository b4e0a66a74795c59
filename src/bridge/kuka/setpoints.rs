//! The daemon's setpoints as the bridge takes them in: ABI check, a restarted daemon, the
//! count of setpoints outside the robot's limits (`LIMIT_VIOLATION_SEEN`), and the
//! [`SetpointBuffer`] the corrections are played back from.

use orbitrig_ipc::{ABI_VERSION, Setpoint};

use super::playout::{Sample, SetpointBuffer};
use crate::model::robot::{JointLimits, N_JOINTS};

/// Relative slack of the bridge's own limit count (the daemon checks exactly).
const LIMIT_SLACK: f64 = 0.01;

/// What the bridge keeps of the daemon's setpoints.
#[derive(Debug, Clone)]
pub struct Setpoints {
    /// The recent ones.
    pub buffer: SetpointBuffer,
    /// A new one arrived since the last RSI cycle.
    pub fresh: bool,
    last_rx_ns: u64,
    /// Setpoints taken.
    pub received: u64,
    /// Of those, outside the robot's limits.
    pub violations: u64,
}

impl Setpoints {
    /// None yet, from a daemon `speed` times faster than real time.
    pub fn new(speed: f64) -> Self {
        Self { buffer: SetpointBuffer::new(speed), fresh: false, last_rx_ns: 0, received: 0, violations: 0 }
    }

    /// Takes `sp`, received at `now_ns`; `stale_ns`: the silence after which a lower
    /// sequence is a restarted daemon rather than an old message.
    pub fn take(&mut self, sp: &Setpoint, now_ns: u64, stale_ns: u64, limits: &JointLimits) {
        if sp.abi_version != ABI_VERSION {
            return;
        }
        if let Some(n) = self.buffer.newest()
            && (sp.sequence <= n.sequence || sp.time_ns <= n.time_ns)
        {
            if now_ns.saturating_sub(self.last_rx_ns) < stale_ns {
                // Older or repeated, and not a restarted daemon (which begins after a silence).
                return;
            }
            self.buffer.clear();
        }
        let l = limits;
        let s = 1.0 + LIMIT_SLACK;
        let range = |i: usize| (l.q_max_rad[i] - l.q_min_rad[i]) * LIMIT_SLACK;
        if (0..N_JOINTS).any(|i| {
            !(sp.q_rad[i] >= l.q_min_rad[i] - range(i)
                && sp.q_rad[i] <= l.q_max_rad[i] + range(i)
                && sp.qd_rad_s[i].abs() <= l.qd_max_rad_s[i] * s
                && sp.qdd_rad_s2[i].abs() <= l.qdd_max_rad_s2[i] * s)
        }) {
            self.violations += 1;
        }
        self.buffer.push(Sample {
            sequence: sp.sequence,
            time_ns: sp.time_ns,
            q_rad: sp.q_rad,
            qd_rad_s: sp.qd_rad_s,
            qdd_rad_s2: sp.qdd_rad_s2,
        });
        self.fresh = true;
        self.last_rx_ns = now_ns;
        self.received += 1;
    }
}
