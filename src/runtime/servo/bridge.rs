//! What the servo reads from its bridge: every state drained in a cycle is validated and
//! counted ([`Servo::receive`]), the newest accepted one feeds the monitors
//! ([`Servo::observe`]), and the bridge's own word on the robot is obeyed
//! ([`Servo::obey_bridge`]): with `ENABLED` clear or `FAULT` set the robot does not follow
//! setpoints, so a motion stops at once — the servo holds at the measured position, sends
//! nothing until the bridge is enabled and fault-free again, and never integrates the plan
//! while the robot stands.

use hdrhistogram::Histogram;
use orbitrig_ipc::{ServoMode, State, bridge_link, state_flags};

use super::validate::{Rejection, SequenceVerdict, check_sequence};
use super::{Applied, HISTORY, Servo, ServoEvent};
use crate::model::robot::N_JOINTS;
use crate::runtime::monitors::Alarm;

/// Round trips above this are recorded as this (ns): 60 s, far beyond any stale timeout.
pub const ROUND_TRIP_MAX_NS: u64 = 60_000_000_000;

/// A round-trip histogram, allocated once (1 ns … 60 s, 3 significant digits).
pub(super) fn round_trip_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, ROUND_TRIP_MAX_NS, 3).expect("constant, valid bounds")
}

/// The bridge as the servo last heard from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BridgeView {
    /// A state has been accepted in this run.
    pub seen: bool,
    /// `status_flags` of the last accepted state.
    pub flags: u32,
    /// Daemon time the last accepted state was read (ns).
    pub read_ns: u64,
    /// That state's `peer_late_packets`.
    pub peer_late_packets: u64,
    /// That state's `rejected_inputs`.
    pub rejected_inputs: u64,
}

/// Whether `flags` say the robot does not follow setpoints.
pub fn disabled(flags: u32) -> bool {
    flags & state_flags::ENABLED == 0 || flags & state_flags::FAULT != 0
}

/// How a disabled state reads in a message.
pub(super) fn disabled_word(flags: u32) -> &'static str {
    match (flags & state_flags::ENABLED == 0, flags & state_flags::FAULT != 0) {
        (true, true) => "disabled and faulted",
        (true, false) => "disabled",
        _ => "faulted",
    }
}

impl Servo {
    /// Reads one bridge state drained this cycle, oldest first, before [`Servo::step`] at the
    /// same daemon time `now_ns`: validated (a rejected one is counted), checked for its
    /// sequence, its acknowledgement timed (the round trip), and its flags noted, so a
    /// disabled state followed by a good one in the same cycle still stops a motion. The
    /// newest accepted state is what the cycle's step observes.
    pub fn receive(&mut self, now_ns: u64, st: &State) {
        if let Err(r) = self.check.check(st) {
            self.reject(r);
            return;
        }
        let (last, got) = (self.last_state_sequence, st.sequence);
        match check_sequence(last, got) {
            SequenceVerdict::New => {}
            SequenceVerdict::Repeat => return,
            // A restarted bridge counts from 1 again: a new session, but only after a
            // silence and standing still; otherwise a protocol error.
            SequenceVerdict::Backwards if self.monitors.is_stale() && self.at_rest() => {
                self.event(ServoEvent::BridgeRestarted { last, got });
                // Its acknowledgements count from 0 again too.
                self.acked_sequence = 0;
            }
            SequenceVerdict::Backwards => {
                self.reject(Rejection::Backwards { last, got });
                return;
            }
        }
        self.rejecting = false;
        self.last_state_sequence = got;
        self.bridge = BridgeView {
            seen: true,
            flags: st.status_flags,
            read_ns: now_ns,
            peer_late_packets: st.peer_late_packets,
            rejected_inputs: st.rejected_inputs,
        };
        if disabled(st.status_flags) {
            self.disabled_in_cycle = Some(st.status_flags);
        }
        self.time_acknowledgement(now_ns, st.last_setpoint_sequence);
        self.pending = Some(*st);
    }

    /// The round trip of the setpoint a state names as applied, the first time it is named:
    /// from the cycle that sent it to the cycle that read the state (daemon clock).
    fn time_acknowledgement(&mut self, now_ns: u64, acked: u64) {
        if acked <= self.acked_sequence {
            return;
        }
        self.acked_sequence = acked;
        let a = &self.history[(acked as usize) % HISTORY];
        if a.sequence == acked {
            self.round_trip.saturating_record(now_ns.saturating_sub(a.sent_ns).max(1));
        }
    }

    /// Reads the cycle's newest accepted state: the first one fixes the hold position (the
    /// first setpoint is the measured position); later ones feed the tracking and F/T
    /// monitors, unless the robot was not following the setpoint the state answers.
    pub(super) fn observe(&mut self, st: &State) {
        self.measured_q_rad = st.q_rad;
        self.last_state_cycle = self.cycle;
        if !self.measured {
            self.measured = true;
            self.hold_at_measured();
            return;
        }
        if self.monitors.is_stale() && self.at_rest() && self.mode != ServoMode::Fault {
            // The bridge is back (perhaps a restarted one): standing still, re-sync the
            // held setpoint to where the robot is, so its first setpoint is its position.
            self.hold_at_measured();
            self.event(ServoEvent::Resynced);
            return;
        }
        if disabled(st.status_flags) {
            return;
        }
        if self.not_following_check(st.last_setpoint_sequence) {
            return;
        }
        // A robot answering a setpoint from before it was last disabled did not follow:
        // neither its position nor its wrench says anything about the plan.
        if st.last_setpoint_sequence < self.monitor_from_sequence {
            return;
        }
        let applied = self.history[(st.last_setpoint_sequence as usize) % HISTORY];
        if st.last_setpoint_sequence == 0 || applied.sequence != st.last_setpoint_sequence {
            return;
        }
        let followed = self.followed_setpoint(&st.q_rad, st.last_setpoint_sequence);
        if let Some((r, a)) = self.monitors.tracking(&st.q_rad, &followed.q_rad) {
            self.react(r, a);
        }
        // Eq. 9 compares a replayed motion only: an approach's wrench is not the plan's.
        if applied.mode != ServoMode::Replaying
            || followed.mode != ServoMode::Replaying
            || self.plan.is_none()
        {
            return;
        }
        if st.status_flags & state_flags::FT_VALID == 0 {
            // No reading: Eq. 9 cannot be checked, which is not an excursion. A run of
            // excursions is neither continued nor broken by it.
            self.counters.ft_suspended_cycles += 1;
            if !self.ft_suspended {
                self.ft_suspended = true;
                self.event(ServoEvent::FtSuspended);
            }
            return;
        }
        self.ft_suspended = false;
        let Some(plan) = self.plan.as_deref() else { return };
        // The wrench the robot's measured motion produces is the plan's where the robot is.
        let planned = plan.planned_wrench(followed.plan_t_s);
        let m = &self.s.monitors;
        let (gf, gt) = (
            plan.gamma_m_force_n + m.ft_allowance_force_n,
            plan.gamma_m_torque_nm + m.ft_allowance_torque_nm,
        );
        let tripped = self.monitors.ft(&st.wrench_sensor, &planned, gf, gt);
        if self.monitors.ft_run() == 1 {
            self.ft_run_start_cycle = self.cycle;
        }
        if let Some((r, a)) = tripped {
            if self.monitors.ft_run() == self.s.monitors.ft_cycles {
                self.counters.fault_cycles.ft_first_excursion = self.ft_run_start_cycle;
                self.counters.fault_cycles.ft_reaction = self.cycle;
            }
            self.react(r, a);
        }
    }

    /// Whether a state naming `acked` as applied shows a robot that does not follow: moving,
    /// and `acked` more than [`MAX_FOLLOW_LAG_S`](super::MAX_FOLLOW_LAG_S) of setpoints behind
    /// the newest sent, counted from the start of the motion at the earliest (a bridge stuck
    /// on an old setpoint, a robot standing while its bridge reports on; a bridge that has
    /// not yet named any setpoint of a motion just begun is not behind). Raises [`Alarm::NotFollowing`] once per run, with the stale reaction: the
    /// robot does not take setpoints, as with a silent bridge.
    fn not_following_check(&mut self, acked: u64) -> bool {
        let behind = self.sequence.saturating_sub(acked.max(self.motion_start_sequence));
        if !super::moving(self.mode) || behind <= self.max_follow_lag_setpoints {
            self.not_following = false;
            return false;
        }
        if !self.not_following {
            self.not_following = true;
            self.monitors.counters.not_following_events += 1;
            let newest = self.history[(self.sequence as usize) % HISTORY].sent_ns;
            let named = self.history[(acked as usize) % HISTORY];
            let behind_ms = if named.sequence == acked {
                newest.saturating_sub(named.sent_ns) as f64 * 1e-6
            } else {
                behind as f64 * self.s.period_s * 1e3
            };
            self.react(self.s.monitors.stale_reaction, Alarm::NotFollowing { behind_ms });
        }
        true
    }

    /// The setpoint a measured `q` is judged against (its position by the tracking monitor,
    /// its plan time's wrench by Eq. 9's): of the setpoints from
    /// `tracking_lag_cycles` before the named one `acked` up to it (a robot interface's
    /// following delay: a KR C4's AIPos reflects a correction two or three IPO cycles after it
    /// was sent), the closest in the largest joint error, then moved along the path to where
    /// `q` projects between it and a neighbour ([`Self::between_setpoints`]); never one sent
    /// before the robot was last disabled. With no lag, the named setpoint (so moved).
    pub(super) fn followed_setpoint(&self, q: &[f64; N_JOINTS], acked: u64) -> Applied {
        let distance = |sp: &[f64; N_JOINTS]| {
            (0..N_JOINTS)
                .map(|i| (q[i] - sp[i]).abs())
                .fold(0.0, |m: f64, e| if e.is_nan() { f64::INFINITY } else { m.max(e) })
        };
        let mut best = self.history[(acked as usize) % HISTORY];
        let mut best_distance = distance(&best.q_rad);
        let earliest = acked
            .saturating_sub(u64::from(self.s.monitors.tracking_lag_cycles))
            .max(self.monitor_from_sequence)
            .max(1);
        for sequence in earliest..acked {
            let a = &self.history[(sequence as usize) % HISTORY];
            if a.sequence != sequence {
                continue;
            }
            let d = distance(&a.q_rad);
            if d < best_distance {
                (best, best_distance) = (*a, d);
            }
        }
        self.between_setpoints(q, best)
    }

    /// `best` moved to where `q` projects onto the path from or to a neighbouring setpoint
    /// of the same replay (plan time interpolated): Eq. 9 compares a wrench that changes
    /// with the payload's orientation, so the plan time of the comparison matters to a
    /// fraction of a servo period (at 1 rad/s, a 270 N weight turns 0.14 N per ms).
    fn between_setpoints(&self, q: &[f64; N_JOINTS], best: Applied) -> Applied {
        for n in [best.sequence.wrapping_sub(1), best.sequence + 1] {
            let b = &self.history[(n as usize) % HISTORY];
            if n == 0 || b.sequence != n || b.mode != best.mode || n < self.monitor_from_sequence {
                continue;
            }
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..N_JOINTS {
                let d = b.q_rad[i] - best.q_rad[i];
                num += (q[i] - best.q_rad[i]) * d;
                den += d * d;
            }
            let f = num / den;
            if den > 0.0 && f > 0.0 && f < 1.0 {
                let mut at = best;
                at.plan_t_s += f * (b.plan_t_s - best.plan_t_s);
                at.q_rad = core::array::from_fn(|i| best.q_rad[i] + f * (b.q_rad[i] - best.q_rad[i]));
                return at;
            }
        }
        best
    }

    /// Once per cycle after [`Servo::observe`]: true while the bridge says the robot does not
    /// follow setpoints (nothing is to be sent). A motion in progress ends at once in
    /// `Holding`, resumable where it was; the hold follows the measured position every
    /// cycle, so the first setpoint once the bridge is enabled again is where the robot
    /// stands, at rest, with no jerk defined against the setpoints before (the robot
    /// stood still in between, as after a stale bridge's hold).
    pub(super) fn obey_bridge(&mut self) -> bool {
        let flags = self.disabled_in_cycle.take().unwrap_or(self.bridge.flags);
        if !self.bridge.seen || !disabled(flags) {
            if self.bridge_disabled {
                self.bridge_disabled = false;
                if self.mode != ServoMode::Fault {
                    self.hold_at_measured();
                }
                self.event(ServoEvent::BridgeEnabled { flags: self.bridge.flags });
            }
            return false;
        }
        let interrupted = match self.mode {
            ServoMode::Replaying => {
                self.resume_t_s = Some(self.plan_t_s);
                Some(ServoMode::Replaying)
            }
            ServoMode::Approaching => {
                self.resume_t_s = Some(self.approach_t_s);
                Some(ServoMode::Approaching)
            }
            // A pause keeps its resume time; a stop keeps what it had (an operator's or the
            // plan's end: nothing; a monitor's: where it began).
            m @ (ServoMode::Pausing | ServoMode::Stopping) => Some(m),
            ServoMode::Idle | ServoMode::Holding | ServoMode::Fault => None,
        };
        if interrupted.is_some() {
            self.counters.bridge_disabled_stops += 1;
            self.set_mode(ServoMode::Holding);
        }
        if !self.bridge_disabled || interrupted.is_some() {
            self.bridge_disabled = true;
            self.event(ServoEvent::BridgeDisabled { flags, interrupted, resume_t_s: self.resume_t_s });
        }
        if self.mode != ServoMode::Fault {
            self.hold_at_measured();
        }
        // The next setpoint starts a new stream: no jerk against the one before the
        // disable, and no monitor compares a state answering an older setpoint.
        self.previous_qdd = None;
        self.monitor_from_sequence = self.sequence + 1;
        true
    }

    /// The bridge as last heard from.
    pub fn bridge(&self) -> BridgeView {
        self.bridge
    }

    /// `Status.bridge_link` and `Status.bridge_state_age_ns` at daemon time `now_ns`.
    pub fn bridge_link(&self, now_ns: u64) -> (u32, u64) {
        if !self.bridge.seen {
            return (bridge_link::NEVER_SEEN, u64::MAX);
        }
        let link = if self.monitors.is_stale() { bridge_link::STALE } else { bridge_link::FRESH };
        (link, now_ns.saturating_sub(self.bridge.read_ns))
    }

    /// Round trips so far (ns): setpoint sent → first state naming it in
    /// `last_setpoint_sequence`, both at the daemon's cycle times.
    pub fn round_trip(&self) -> &Histogram<u64> {
        &self.round_trip
    }

    /// Monitors compare only states answering this setpoint sequence or a later one: the
    /// first sent since the robot was last disabled (0 = all).
    pub fn monitor_from_sequence(&self) -> u64 {
        self.monitor_from_sequence
    }

    /// Whether the last accepted state said the robot does not follow setpoints.
    pub fn bridge_disabled(&self) -> bool {
        self.bridge.seen && disabled(self.bridge.flags)
    }
}
