//! Which correction goes to the KRC each RSI cycle: the daemon's setpoints played back at
//! the time the correction applies ([`playout`](super::playout)), as an absolute axis
//! correction `AK = A(q_target) − A_start` — or the last correction held, with the reason.
//!
//! `A_start` is the first datagram's `ASPos` of an RSI session: in absolute axis-correction
//! mode the KRC adds AK to the position the KRL program held when RSI was switched on, and
//! before any correction the commanded position `ASPos` is exactly that position. `AIPos`
//! lags it by the drives' following error, which would become a standing offset.
//!
//! A correction is never sent if it is not finite, puts an axis outside the robot file's
//! range (less a margin) or changes any axis by more than its per-cycle bound: the last
//! correction is held instead. While following, such a setpoint stream is a fault; after a
//! hold (stale setpoints, a new session, a fault) it only means the daemon has not re-synced
//! yet, and the bridge follows again once a fresh setpoint lies within one step of the held
//! correction — so a resume never jumps.

use orbitrig_ipc::state_flags;

use crate::model::robot::{AxisMap, JointLimits, N_JOINTS};

/// Why a correction was not sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    /// Not a finite number.
    NotFinite {
        /// Axis index (0 = A1).
        axis: usize,
    },
    /// Outside the robot file's range less the margin.
    OutOfRange {
        /// Axis index.
        axis: usize,
        /// The joint position asked for (rad).
        q_rad: f64,
    },
    /// More than the per-cycle bound from the last correction.
    Step {
        /// Axis index.
        axis: usize,
        /// The change asked for (deg).
        step_deg: f64,
        /// The bound (deg).
        bound_deg: f64,
    },
}

/// Why the bridge holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Following the daemon.
    Following,
    /// No setpoint yet in this session (ready: the daemon's first setpoint is the measured position).
    NoSetpoint,
    /// The daemon's setpoints went stale.
    Stale,
    /// Fresh setpoints, but not within one step of the held correction (not re-synced).
    Unsynced,
    /// A refused correction or a protocol error.
    Fault,
}

/// What changed in a cycle (for the log).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Stale setpoints: holding.
    StaleHold,
    /// Following again.
    Resumed,
    /// Fresh setpoints far from the held correction.
    Unsynced(Refusal),
    /// A correction refused while following: FAULT.
    Refused(Refusal),
    /// FAULT cleared, following again.
    FaultCleared,
}

/// The per-cycle bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Per-cycle AK change bound (deg).
    pub max_step_deg: [f64; N_JOINTS],
    /// Lower joint limit plus the margin (rad).
    pub q_min_rad: [f64; N_JOINTS],
    /// Upper joint limit minus the margin (rad).
    pub q_max_rad: [f64; N_JOINTS],
    /// Cycles without a fresh setpoint before holding.
    pub stale_cycles: u32,
    /// Cycles a fault holds after its last cause.
    pub fault_clear_cycles: u32,
}

impl Bounds {
    /// From the joint limits, shrunk by `margin_deg`.
    pub fn new(
        limits: &JointLimits,
        margin_deg: f64,
        max_step_deg: [f64; N_JOINTS],
        stale: u32,
        clear: u32,
    ) -> Self {
        let m = margin_deg.to_radians();
        Self {
            max_step_deg,
            q_min_rad: core::array::from_fn(|i| limits.q_min_rad[i] + m),
            q_max_rad: core::array::from_fn(|i| limits.q_max_rad[i] - m),
            stale_cycles: stale,
            fault_clear_cycles: clear,
        }
    }
}

/// The correction state of one RSI session.
#[derive(Debug, Clone)]
pub struct Follower {
    bounds: Bounds,
    axis_map: AxisMap,
    start_deg: [f64; N_JOINTS],
    ak_deg: [f64; N_JOINTS],
    previous_ak_deg: [f64; N_JOINTS],
    ak_sequence: u64,
    mode: Mode,
    since_fresh: u32,
    fault_age: u32,
}

impl Follower {
    /// A session that switched RSI on at `start_deg` (the first datagram's ASPos):
    /// correction zero, waiting for the daemon.
    pub fn new(bounds: Bounds, axis_map: AxisMap, start_deg: [f64; N_JOINTS]) -> Self {
        Self {
            bounds,
            axis_map,
            start_deg,
            ak_deg: [0.0; N_JOINTS],
            previous_ak_deg: [0.0; N_JOINTS],
            ak_sequence: 0,
            mode: Mode::NoSetpoint,
            since_fresh: 0,
            fault_age: u32::MAX,
        }
    }

    /// The correction last sent (deg).
    pub fn ak_deg(&self) -> &[f64; N_JOINTS] {
        &self.ak_deg
    }

    /// Whether `aspos_deg` is where the KRC holds the robot with one of the last two
    /// corrections sent (start + AK; the last reply may not have reached it), to `tol_deg`.
    pub fn holds_at(&self, aspos_deg: &[f64; N_JOINTS], tol_deg: f64) -> bool {
        [&self.ak_deg, &self.previous_ak_deg]
            .iter()
            .any(|ak| (0..N_JOINTS).all(|i| (aspos_deg[i] - (self.start_deg[i] + ak[i])).abs() <= tol_deg))
    }

    /// The setpoint behind the last correction sent (0 = none this session).
    pub fn ak_sequence(&self) -> u64 {
        self.ak_sequence
    }

    /// The axis positions RSI corrects against (deg).
    pub fn start_deg(&self) -> &[f64; N_JOINTS] {
        &self.start_deg
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// `ENABLED`, `HOLDING_STALE`, `FAULT` of this mode (the caller adds the session and F/T).
    pub fn flags(&self) -> u32 {
        match self.mode {
            Mode::Following | Mode::NoSetpoint => state_flags::ENABLED,
            Mode::Stale => state_flags::ENABLED | state_flags::HOLDING_STALE,
            Mode::Unsynced => state_flags::HOLDING_STALE,
            Mode::Fault => state_flags::FAULT,
        }
    }

    /// A protocol error from the KRC: hold and fault.
    pub fn protocol_fault(&mut self) {
        self.mode = Mode::Fault;
        self.fault_age = 0;
    }

    /// The correction `q_target` asks for, if it may be sent after the last one.
    pub fn candidate(&self, q_target: &[f64; N_JOINTS]) -> Result<[f64; N_JOINTS], Refusal> {
        let axes = self.axis_map.axes_deg_from_q_rad(q_target);
        let mut ak = [0.0; N_JOINTS];
        for i in 0..N_JOINTS {
            if !(q_target[i].is_finite() && axes[i].is_finite()) {
                return Err(Refusal::NotFinite { axis: i });
            }
            if q_target[i] < self.bounds.q_min_rad[i] || q_target[i] > self.bounds.q_max_rad[i] {
                return Err(Refusal::OutOfRange { axis: i, q_rad: q_target[i] });
            }
            ak[i] = axes[i] - self.start_deg[i];
            let step = ak[i] - self.ak_deg[i];
            if step.abs() > self.bounds.max_step_deg[i] {
                return Err(Refusal::Step {
                    axis: i,
                    step_deg: step,
                    bound_deg: self.bounds.max_step_deg[i],
                });
            }
        }
        Ok(ak)
    }

    /// One RSI cycle: `target` is the newest setpoint's sequence and its position at the
    /// time this reply's correction applies (None before the first setpoint), `fresh`
    /// whether a new setpoint arrived since the last cycle. Returns what changed.
    pub fn cycle(&mut self, target: Option<(u64, [f64; N_JOINTS])>, fresh: bool) -> Option<Change> {
        self.since_fresh = if fresh { 0 } else { self.since_fresh.saturating_add(1) };
        self.fault_age = self.fault_age.saturating_add(1);
        let stale = target.is_none() || self.since_fresh >= self.bounds.stale_cycles;
        let Some((seq, q)) = target else {
            // No daemon at all: a fault still clears, back to waiting for the first setpoint.
            if self.mode == Mode::Fault && self.fault_age >= self.bounds.fault_clear_cycles {
                self.mode = if self.ak_sequence == 0 { Mode::NoSetpoint } else { Mode::Stale };
                return Some(Change::FaultCleared);
            }
            return None;
        };
        match self.mode {
            Mode::Following => {
                if stale {
                    self.mode = Mode::Stale;
                    return Some(Change::StaleHold);
                }
                match self.candidate(&q) {
                    Ok(ak) => {
                        self.previous_ak_deg = self.ak_deg;
                        self.ak_deg = ak;
                        self.ak_sequence = seq;
                        None
                    }
                    Err(why) => {
                        self.mode = Mode::Fault;
                        self.fault_age = 0;
                        Some(Change::Refused(why))
                    }
                }
            }
            Mode::NoSetpoint | Mode::Stale | Mode::Unsynced | Mode::Fault => {
                if stale {
                    if self.mode == Mode::Unsynced {
                        self.mode = Mode::Stale;
                    }
                    return None;
                }
                if self.mode == Mode::Fault && self.fault_age < self.bounds.fault_clear_cycles {
                    return None;
                }
                match self.candidate(&q) {
                    Ok(ak) => {
                        let was = self.mode;
                        self.previous_ak_deg = self.ak_deg;
                        self.ak_deg = ak;
                        self.ak_sequence = seq;
                        self.mode = Mode::Following;
                        match was {
                            Mode::Fault => Some(Change::FaultCleared),
                            Mode::NoSetpoint => None,
                            _ => Some(Change::Resumed),
                        }
                    }
                    Err(why @ Refusal::Step { .. }) => {
                        if self.mode == Mode::Fault {
                            return None;
                        }
                        let first = self.mode != Mode::Unsynced;
                        self.mode = Mode::Unsynced;
                        first.then_some(Change::Unsynced(why))
                    }
                    Err(why) => {
                        let first = self.mode != Mode::Fault;
                        self.mode = Mode::Fault;
                        self.fault_age = 0;
                        first.then_some(Change::Refused(why))
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> JointLimits {
        let d = |v: [f64; 6]| v.map(f64::to_radians);
        JointLimits {
            q_min_rad: d([-185.0, -135.0, -120.0, -350.0, -119.0, -350.0]),
            q_max_rad: d([185.0, 35.0, 158.0, 350.0, 119.0, 350.0]),
            qd_max_rad_s: [1.0; 6],
            qdd_max_rad_s2: [1.0; 6],
            qddd_max_rad_s3: [1.0; 6],
        }
    }

    const HOME: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
    const MAP: AxisMap = AxisMap { sign: [-1.0, 1.0, 1.0, -1.0, 1.0, -1.0], offset_deg: [0.0; 6] };

    fn follower() -> Follower {
        let b = Bounds::new(&limits(), 0.5, [0.5; 6], 3, 10);
        Follower::new(b, MAP, HOME)
    }

    fn q_of_axes(a: [f64; 6]) -> [f64; 6] {
        MAP.q_rad_from_axes_deg(&a)
    }

    #[test]
    fn the_correction_is_the_target_axes_less_the_start() {
        let mut f = follower();
        assert_eq!(f.flags(), state_flags::ENABLED);
        // The daemon's first setpoint is the measured position: AK stays 0.
        assert_eq!(f.cycle(Some((1, q_of_axes(HOME))), true), None);
        assert_eq!(f.mode(), Mode::Following);
        let mut a = HOME;
        a[0] = 0.3; // A1 +0.3 deg is q1 -0.3 deg
        a[3] = -0.4;
        f.cycle(Some((2, q_of_axes(a))), true);
        let ak = f.ak_deg();
        assert!((ak[0] - 0.3).abs() < 1e-12 && (ak[3] + 0.4).abs() < 1e-12, "{ak:?}");
        assert_eq!(f.ak_sequence(), 2);
    }

    #[test]
    fn a_jump_while_following_is_held_and_faults_then_clears_when_back_in_step() {
        let mut f = follower();
        f.cycle(Some((1, q_of_axes(HOME))), true);
        let mut far = HOME;
        far[2] += 0.6;
        let c = f.cycle(Some((2, q_of_axes(far))), true);
        assert!(matches!(c, Some(Change::Refused(Refusal::Step { axis: 2, .. }))), "{c:?}");
        assert_eq!((f.ak_deg(), f.ak_sequence(), f.flags()), (&[0.0; 6], 1, state_flags::FAULT));
        // Back within a step of the held correction: still held until the fault has aged.
        for s in 3..12 {
            assert_eq!(f.cycle(Some((s, q_of_axes(HOME))), true), None);
            assert_eq!(f.mode(), Mode::Fault);
        }
        assert_eq!(f.cycle(Some((12, q_of_axes(HOME))), true), Some(Change::FaultCleared));
        assert_eq!(f.flags(), state_flags::ENABLED);
    }

    #[test]
    fn out_of_range_is_never_sent() {
        let mut f = follower();
        f.cycle(Some((1, q_of_axes(HOME))), true);
        // A2 at -134.8 deg is inside the file's range but not inside the 0.5 deg margin.
        let b = Bounds::new(&limits(), 0.5, [100.0; 6], 3, 10);
        let mut g = Follower::new(b, MAP, HOME);
        let mut a = HOME;
        a[1] = -134.8;
        let c = g.cycle(Some((1, q_of_axes(a))), true);
        assert!(matches!(c, Some(Change::Refused(Refusal::OutOfRange { axis: 1, .. }))), "{c:?}");
        assert_eq!(g.ak_deg(), &[0.0; 6]);
        let mut nan = q_of_axes(HOME);
        nan[4] = f64::NAN;
        let c = f.cycle(Some((2, nan)), true);
        assert!(matches!(c, Some(Change::Refused(Refusal::NotFinite { axis: 4 }))), "{c:?}");
    }

    #[test]
    fn stale_setpoints_hold_and_fresh_ones_resume_only_when_re_synced() {
        let mut f = follower();
        let mut a = HOME;
        for s in 1..=5 {
            a[0] = 0.1 * s as f64;
            f.cycle(Some((s, q_of_axes(a))), true);
        }
        let held = *f.ak_deg();
        // No new setpoint for 3 cycles: hold.
        assert_eq!(f.cycle(Some((5, q_of_axes(a))), false), None);
        assert_eq!(f.cycle(Some((5, q_of_axes(a))), false), None);
        assert_eq!(f.cycle(Some((5, q_of_axes(a))), false), Some(Change::StaleHold));
        assert_eq!(f.flags(), state_flags::ENABLED | state_flags::HOLDING_STALE);
        // The daemon comes back 2 deg further on: not re-synced, held, ENABLED cleared.
        let mut ahead = a;
        ahead[0] += 2.0;
        assert!(matches!(f.cycle(Some((9, q_of_axes(ahead))), true), Some(Change::Unsynced(_))));
        assert_eq!((f.ak_deg(), f.flags()), (&held, state_flags::HOLDING_STALE));
        assert_eq!(f.cycle(Some((10, q_of_axes(ahead))), true), None, "logged once");
        // Back at the held position: follows again, without a jump.
        assert_eq!(f.cycle(Some((11, q_of_axes(a))), true), Some(Change::Resumed));
        assert_eq!(f.ak_deg(), &held);
        assert_eq!(f.ak_sequence(), 11);
    }
}
