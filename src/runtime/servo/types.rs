//! The servo's settings, commands, events and counters.

use orbitrig_ipc::ServoMode;

use super::validate::Rejection;
use crate::motion::limits::{LimitViolation, SetpointLimits};
use crate::motion::otg::OtgError;
use crate::runtime::config::{MonitorConfig, Reaction};
use crate::runtime::monitors::{Alarm, MonitorCounters};
use crate::runtime::plan::ServoPlan;

/// Settings of the servo logic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoSettings {
    /// Servo period (s).
    pub period_s: f64,
    /// Fraction of the limits used by the approach.
    pub approach_scale: f64,
    /// Fraction of the limits used by pause and stop.
    pub stop_scale: f64,
    /// The setpoint check.
    pub limits: SetpointLimits,
    /// Monitor thresholds and reactions.
    pub monitors: MonitorConfig,
}

/// When a servo cycle runs (daemon `CLOCK_MONOTONIC`, ns).
///
/// The setpoint of a cycle is the commanded state at its **deadline**, whenever the thread
/// actually woke: the plan is sampled on the deadline grid, so the wake-up jitter never
/// reaches the motion, and a bridge that plays setpoints back on their `time_ns` reproduces
/// the plan exactly. Deadlines the thread overran entirely are `skipped`: the plan advances
/// over them (up to [`MAX_CATCH_UP_S`]) so it keeps the wall clock's pace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// The cycle's deadline: the instant its setpoint applies (its `time_ns`).
    pub deadline_ns: u64,
    /// When the cycle woke (≥ the deadline): the ages of bridge states are taken from here.
    pub now_ns: u64,
    /// Deadlines skipped since the previous cycle.
    pub skipped: u64,
}

impl Tick {
    /// A cycle that woke exactly at its deadline `ns`, none skipped.
    pub fn on_time(ns: u64) -> Self {
        Self { deadline_ns: ns, now_ns: ns, skipped: 0 }
    }
}

/// The longest overrun the plan catches up on (s). A robot bridge plays setpoints back a
/// few milliseconds late (a jitter buffer), so it sees no gap in a plan that kept the
/// clock's pace; after a longer stall the robot has stood, and a plan that had run on
/// meanwhile would be out of its reach (the bridge re-syncs only within one step). Beyond
/// this bound the plan time slips by the rest of the overrun instead.
pub const MAX_CATCH_UP_S: f64 = 0.02;

/// A request to the servo thread.
#[derive(Debug)]
pub enum ServoCommand {
    /// Replace the plan (only while not moving).
    Load(Box<ServoPlan>),
    /// Approach the plan's start and replay it.
    Start,
    /// `Start`, but refused with [`CommandError::FtNotValid`] while the bridge reports no
    /// valid F/T reading: an automatic start waits for it (a bridge tares its sensor with the
    /// robot at rest, which a motion already under way would postpone).
    StartWithFt,
    /// Jerk-limited stop, resumable.
    Pause,
    /// Re-approach the plan state where a pause or a monitor's stop began, then continue
    /// the replay from there with the plan's own timing.
    Resume,
    /// Operator stop: jerk-limited, ends the plan (not resumable; `Start` replays it anew).
    Stop,
    /// Leave `Fault` for `Holding` at the measured position; only with a fresh bridge.
    Reset,
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// No plan is loaded.
    #[error("no plan loaded")]
    NoPlan,
    /// No bridge state has been received yet, so the start position is unknown.
    #[error("no state from the bridge yet")]
    NoState,
    /// The command does not apply in this state.
    #[error("not possible while {}", .0.name())]
    NotNow(ServoMode),
    /// Holding, but nothing to resume (the plan was stopped by the operator or ended).
    #[error("nothing to resume (stopped by command or finished; start replays the plan)")]
    NothingToResume,
    /// The bridge's state is stale: no motion is started towards a silent robot.
    #[error("the bridge is stale")]
    BridgeStale,
    /// The bridge reports the robot disabled (`ENABLED` clear) or faulted (`FAULT` set): no
    /// motion is started towards a robot that does not follow its setpoints.
    #[error(
        "the bridge reports the robot {0} (status flags {1:#x}); resume or start once it is enabled and fault-free"
    )]
    BridgeDisabled(&'static str, u32),
    /// The bridge has no valid F/T reading yet (`FT_VALID` clear).
    #[error("the bridge reports no valid F/T reading yet (FT_VALID clear)")]
    FtNotValid,
}

/// Something the servo wants logged; the daemon forwards these to the logger thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ServoEvent {
    /// The state machine changed state.
    Mode {
        /// From.
        from: ServoMode,
        /// To.
        to: ServoMode,
    },
    /// A monitor tripped.
    Alarm {
        /// What.
        alarm: Alarm,
        /// The configured reaction.
        reaction: Reaction,
    },
    /// A computed setpoint broke a limit; the servo faulted and sent nothing.
    LimitRejected(LimitViolation),
    /// The jerk-limited generator failed; the servo faulted.
    Generator(OtgError),
    /// The plan reached its end.
    PlanFinished {
        /// Plan id.
        id: u64,
    },
    /// A bridge state was rejected (the first of a run of rejections; all are counted).
    StateRejected(Rejection),
    /// After a silence the bridge's sequence restarted lower: a new bridge session.
    BridgeRestarted {
        /// Last sequence of the old session.
        last: u64,
        /// First of the new one.
        got: u64,
    },
    /// The bridge came back after being stale while at rest; the hold position was
    /// re-synced to the measured one.
    Resynced,
    /// The bridge cleared `ENABLED` or set `FAULT`. With `interrupted`, a motion in that
    /// mode was stopped at once: the servo holds at the measured position and sends nothing
    /// while the bridge stays disabled.
    BridgeDisabled {
        /// The state's `status_flags`.
        flags: u32,
        /// The mode the servo was in, if it was moving.
        interrupted: Option<ServoMode>,
        /// The plan time a `Resume` re-enters (None: nothing to resume).
        resume_t_s: Option<f64>,
    },
    /// The bridge is enabled and fault-free again: the hold was re-synced to the measured
    /// position, which the next setpoint carries.
    BridgeEnabled {
        /// The state's `status_flags`.
        flags: u32,
    },
    /// A replayed state came with `FT_VALID` clear: the γ_M check (Eq. 9) is suspended
    /// (counted per cycle; one event per run of invalid readings).
    FtSuspended,
}

/// Servo cycles (counted by [`super::Servo::step`], 1 = the first; 0 = never) at which
/// the last faults were seen and answered: the daemon's own clock, immune to a stall of
/// both processes (no cycle runs while the daemon is stalled).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaultCycles {
    /// The cycle the last stale alarm fired (its reaction began in the same cycle).
    pub stale_alarm: u64,
    /// The cycle of the last accepted state before that alarm.
    pub stale_last_state: u64,
    /// The cycle of the first excursive F/T state of the run that last tripped.
    pub ft_first_excursion: u64,
    /// The cycle that run tripped the F/T reaction.
    pub ft_reaction: u64,
}

/// Counters the daemon reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ServoCounters {
    /// Setpoints sent.
    pub setpoints: u64,
    /// Setpoints refused by the limit check.
    pub limit_rejections: u64,
    /// Bridge states rejected by the plausibility check.
    pub rejected_states: u64,
    /// Monitor counters.
    pub monitors: MonitorCounters,
    /// Events dropped because the queue was full.
    pub events_dropped: u64,
    /// When the last faults happened.
    pub fault_cycles: FaultCycles,
    /// Motions (approach, replay, pause, stop) interrupted because the bridge cleared
    /// `ENABLED` or set `FAULT`.
    pub bridge_disabled_stops: u64,
    /// Replayed cycles whose state had `FT_VALID` clear: the γ_M check was suspended.
    pub ft_suspended_cycles: u64,
    /// Skipped deadlines the plan advanced over (caught up).
    pub caught_up_periods: u64,
    /// Skipped deadlines beyond [`MAX_CATCH_UP_S`]: the plan time slipped by these.
    pub slipped_periods: u64,
}
