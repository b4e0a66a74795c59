//! The bridge's playback of the daemon's setpoints: a jitter buffer and a clock of its own.
//!
//! The daemon stamps each setpoint with its cycle's deadline: q, q̇, q̈ are the commanded
//! state at that instant (`ipc/README.md`), even when the cycle woke late, and the plan has
//! advanced over deadlines the daemon overran. The bridge keeps the recent setpoints
//! ([`SetpointBuffer`]) and plays them back `delay` behind the time its correction applies,
//! at a playback instant τ ([`Playout`]) that advances by the KRC's IPO cycles — the KRC is
//! the clock — not with the arrival times of its datagrams. (In a cycle the KRC got no reply
//! for, it held the last correction: the robot stood. The run loop lets one correction
//! advance τ by at most two cycles, so after a longer miss the motion continues from where
//! the robot stood instead of jumping, and the catch-up below rejoins the timeline.) The correction at τ interpolates the
//! two setpoints around τ with a quintic Hermite in q, q̇, q̈: the plan itself to O(h⁶), and
//! C² across setpoints, so no acceleration step reaches the robot (nor its F/T sensor). The
//! daemon's wake-up jitter, overruns shorter than the delay, and the KRC's datagram jitter
//! therefore never reach the motion.
//!
//! When τ runs past the newest setpoint (the daemon stalled for longer than the delay), the
//! newest is extrapolated with its q̇, q̈ and jerk for at most one servo period, then held:
//! the robot stands. τ stops there instead of jumping, and afterwards returns to `delay`
//! behind at most [`MAX_WARP`] faster than real time, its rate changing by at most
//! [`RATE_SLEW`] per IPO cycle, so the robot never sees a position step and its velocity
//! changes smoothly; it never falls more than [`MAX_LAG_NS`] behind, though (beyond, it
//! keeps real time's pace and the robot rejoins in steps). Offsets within a dead band of a quarter of the delay are left alone
//! (on a real KRC they are the slow drift between its clock and ours). While the bridge does
//! not follow (holding, stale, a new session) τ is set to `delay` behind outright.

use crate::model::robot::N_JOINTS;

/// Setpoints kept: 256 ms at 1 kHz, far beyond any useful delay.
pub const CAPACITY: usize = 256;
/// The playback clock's largest rate offset from real time while it catches up.
/// (Small: the dynamic part of the payload's wrench grows with the speed squared, and
/// Eq. 9 compares it with the plan's.)
pub const MAX_WARP: f64 = 0.01;
/// Largest change of the playback rate per IPO cycle.
pub const RATE_SLEW: f64 = 1e-4;
/// τ never falls further behind its target (`delay` behind) than this (ns): beyond, it
/// keeps the target's pace, so every reaction of the daemon reaches the robot within
/// `delay` + this, however often the host stalls (the robot then rejoins the timeline in
/// steps, which the bridge's per-cycle bound still checks).
pub const MAX_LAG_NS: u64 = 20_000_000;
/// Outside the dead band, the rate offset is the remaining offset over this many cycles.
const GAIN_CYCLES: f64 = 25.0;

/// One setpoint as the bridge keeps it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Its sequence.
    pub sequence: u64,
    /// The instant it applies (the daemon cycle's deadline, `CLOCK_MONOTONIC` ns; same host).
    pub time_ns: u64,
    /// q (rad).
    pub q_rad: [f64; N_JOINTS],
    /// q̇ (rad/s).
    pub qd_rad_s: [f64; N_JOINTS],
    /// q̈ (rad/s²).
    pub qdd_rad_s2: [f64; N_JOINTS],
}

/// The recent setpoints, oldest first, in a fixed ring (no allocation after `new`).
#[derive(Debug, Clone)]
pub struct SetpointBuffer {
    ring: [Sample; CAPACITY],
    start: usize,
    len: usize,
    /// Shortest spacing of consecutive setpoints (wall ns; 0 = not known yet): the servo period.
    period_ns: u64,
    /// Plan seconds per wall second (the daemon's speed-up; 1 on a rig).
    speed: f64,
}

impl SetpointBuffer {
    /// An empty buffer for a daemon running `speed` times faster than real time.
    pub fn new(speed: f64) -> Self {
        Self { ring: [Sample::default(); CAPACITY], start: 0, len: 0, period_ns: 0, speed }
    }

    /// Forgets every setpoint (a restarted daemon).
    pub fn clear(&mut self) {
        self.start = 0;
        self.len = 0;
        self.period_ns = 0;
    }

    fn get(&self, i: usize) -> &Sample {
        &self.ring[(self.start + i) % CAPACITY]
    }

    /// The newest setpoint.
    pub fn newest(&self) -> Option<&Sample> {
        (self.len > 0).then(|| self.get(self.len - 1))
    }

    /// The daemon's servo period seen so far (wall ns; 0 before two consecutive setpoints).
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Appends `s`. One not later than the newest (in sequence or time) begins anew: the
    /// caller passes only those of a restarted daemon.
    pub fn push(&mut self, s: Sample) {
        if let Some(n) = self.newest().copied() {
            if s.sequence <= n.sequence || s.time_ns <= n.time_ns {
                self.clear();
            } else if s.sequence == n.sequence + 1 {
                let gap = s.time_ns - n.time_ns;
                self.period_ns = if self.period_ns == 0 { gap } else { self.period_ns.min(gap) };
            }
        }
        if self.len == CAPACITY {
            self.start = (self.start + 1) % CAPACITY;
            self.len -= 1;
        }
        let end = (self.start + self.len) % CAPACITY;
        self.ring[end] = s;
        self.len += 1;
    }

    /// The commanded position at `t_ns` and the sequence of the setpoint behind it (the
    /// newest one at or before `t_ns`): interpolated between the setpoints around `t_ns` if
    /// they are at most `max_gap_ns` apart, else the earlier one extrapolated for at most
    /// one servo period; before the oldest, the oldest. None while empty.
    pub fn at(&self, t_ns: u64, max_gap_ns: u64) -> Option<(u64, [f64; N_JOINTS])> {
        let oldest = *self.newest().map(|_| self.get(0))?;
        if t_ns <= oldest.time_ns {
            return Some((oldest.sequence, oldest.q_rad));
        }
        let mut i = self.len - 1;
        while self.get(i).time_ns > t_ns {
            i -= 1; // stops at 0 at the latest: the oldest is before t_ns
        }
        let a = self.get(i);
        let wall_s = |ns: u64| ns as f64 * 1e-9 * self.speed;
        if i + 1 < self.len {
            let b = self.get(i + 1);
            let h_ns = b.time_ns - a.time_ns;
            if h_ns <= max_gap_ns {
                let s = (t_ns - a.time_ns) as f64 / h_ns as f64;
                return Some((a.sequence, hermite5(a, b, s, wall_s(h_ns))));
            }
        }
        let jerk: [f64; N_JOINTS] = match i.checked_sub(1).map(|p| self.get(p)) {
            Some(p) if p.sequence + 1 == a.sequence => {
                let h = wall_s(a.time_ns - p.time_ns);
                core::array::from_fn(|j| (a.qdd_rad_s2[j] - p.qdd_rad_s2[j]) / h)
            }
            _ => [0.0; N_JOINTS],
        };
        let t = wall_s((t_ns - a.time_ns).min(self.period_ns));
        let q = core::array::from_fn(|j| {
            a.q_rad[j] + t * (a.qd_rad_s[j] + t * (0.5 * a.qdd_rad_s2[j] + t * jerk[j] / 6.0))
        });
        Some((a.sequence, q))
    }
}

/// The quintic Hermite through `a` and `b` (q, q̇, q̈ at both ends, `h_s` apart) at the
/// fraction `s` ∈ [0, 1] of the way.
fn hermite5(a: &Sample, b: &Sample, s: f64, h_s: f64) -> [f64; N_JOINTS] {
    let (s2, s3) = (s * s, s * s * s);
    let (s4, s5) = (s3 * s, s3 * s2);
    let h00 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5;
    let h10 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5;
    let h20 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5;
    let h21 = 0.5 * s3 - s4 + 0.5 * s5;
    let h11 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5;
    let h01 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5;
    let h2 = h_s * h_s;
    core::array::from_fn(|j| {
        h00 * a.q_rad[j]
            + h10 * h_s * a.qd_rad_s[j]
            + h20 * h2 * a.qdd_rad_s2[j]
            + h21 * h2 * b.qdd_rad_s2[j]
            + h11 * h_s * b.qd_rad_s[j]
            + h01 * b.q_rad[j]
    })
}

/// The playback instant τ, `delay` behind the time a correction applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playout {
    delay_ns: u64,
    tau_ns: Option<u64>,
    rate: f64,
}

impl Playout {
    /// A clock `delay_ns` behind (0: none, τ is the time the correction applies).
    pub fn new(delay_ns: u64) -> Self {
        Self { delay_ns, tau_ns: None, rate: 1.0 }
    }

    /// The current playback rate (1 = real time).
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// τ for a correction that applies at `t_apply_ns`, `advance_ns` (IPO cycles, in wall
    /// ns) of robot motion after the previous one; `following`: the bridge follows the
    /// daemon (else τ is re-set to `delay` behind); `data_end_ns`: the newest setpoint's
    /// time plus one servo period (τ never passes it: the robot stands instead).
    pub fn tau(
        &mut self,
        t_apply_ns: u64,
        advance_ns: u64,
        following: bool,
        data_end_ns: Option<u64>,
    ) -> u64 {
        let target = t_apply_ns.saturating_sub(self.delay_ns);
        if self.delay_ns == 0 {
            // No buffer: the newest setpoint at the time the correction applies (`at`
            // extrapolates it for at most one servo period).
            return target;
        }
        let tau = match self.tau_ns {
            Some(prev) if following => {
                // How far τ, advanced by this cycle at the current rate, would be behind.
                let behind = target as f64 - (prev as f64 + advance_ns as f64 * self.rate);
                let band = self.delay_ns as f64 / 4.0;
                let excess = behind.signum() * (behind.abs() - band).max(0.0);
                let cycle = advance_ns.max(1) as f64;
                // Proportional, but never faster than the rate can slew back down before τ
                // arrives (r²/2δ cycles of catching up), so it lands without overshoot.
                let offset = (excess.abs() / (GAIN_CYCLES * cycle))
                    .min((2.0 * RATE_SLEW * excess.abs() / cycle).sqrt())
                    .min(MAX_WARP);
                let want = 1.0 + excess.signum() * offset;
                self.rate += (want - self.rate).clamp(-RATE_SLEW, RATE_SLEW);
                let next =
                    (prev + (advance_ns as f64 * self.rate) as u64).max(target.saturating_sub(MAX_LAG_NS));
                // Past the data the robot stands rather than jump later; never backwards.
                data_end_ns.map_or(next, |end| next.min(end.max(prev)))
            }
            _ => {
                self.rate = 1.0;
                data_end_ns.map_or(target, |end| target.min(end))
            }
        };
        self.tau_ns = Some(tau);
        tau
    }
}

#[cfg(test)]
#[path = "playout_tests.rs"]
mod tests;
