//! The servo thread's logic, free of I/O and clocks so it is unit-testable: each cycle
//! `step` reads the newest bridge state, runs the monitors, advances the state machine
//! and writes one limit-checked setpoint. Lifecycle (copper-rs style): [`Servo::new`]
//! allocates everything, [`Servo::step`] (process) allocates nothing, and a stop is a
//! command like any other.
//!
//! States: idle → approaching (jerk-limited, from the measured state to the plan's
//! start) → replaying (cubic interpolation of the plan at the servo rate) → stopping or
//! pausing (jerk-limited to standstill) → holding; fault when a setpoint would break a
//! limit or the generator fails (then nothing more is sent and the bridge holds).
//!
//! Stops and what resumes (what a rig operator expects of an industrial controller):
//! - an operator `Stop` (and SIGTERM) ends the plan: `Resume` is refused, `Start` replays
//!   it from its beginning;
//! - a `Pause`, and a stop or pause a monitor ordered (stale or silent bridge, F/T error
//!   beyond γ_M, tracking error), keep the plan time where the deceleration began: once
//!   the cause is gone and the bridge is fresh, `Resume` re-approaches — jerk-limited,
//!   from the measured state — the plan's full state (q, q̇, q̈) at that time and continues
//!   the replay from there with the plan's own timing;
//! - `Fault` (a setpoint that broke a limit, a generator failure) ends the plan; `Reset`
//!   leaves it for `Holding` at the measured position, only while the bridge is fresh.
//!
//! - the bridge clearing `ENABLED` or setting `FAULT` (drives off, E-stop, RSI off) stops
//!   an approach, replay, pause or stop at once: the servo holds at the measured position
//!   and sends nothing while the bridge stays disabled ([`bridge`]); `Resume` re-approaches
//!   once it is enabled and fault-free again.
//!
//! Every state drained in a cycle passes [`validate`] first; a rejected one is counted and
//! is no news, so a bridge sending only garbage goes stale like a silent one.

use hdrhistogram::Histogram;
use orbitrig_ipc::{ServoMode, Setpoint, State};

use super::config::Reaction;
use super::monitors::{Alarm, Monitors};
use super::plan::ServoPlan;
use crate::model::robot::N_JOINTS;
use crate::motion::interpolate::JointSample;
use crate::motion::otg::trajectory::{InputParameter, Interface};
use crate::motion::otg::{Otg, OtgError, OutputParameter, Status};

pub mod bridge;
#[cfg(test)]
mod bridge_tests;
#[cfg(test)]
mod catch_up_tests;
#[cfg(test)]
mod fault_tests;
mod types;
pub mod validate;

pub use bridge::BridgeView;
pub use types::{
    CommandError, FaultCycles, MAX_CATCH_UP_S, ServoCommand, ServoCounters, ServoEvent, ServoSettings, Tick,
};
use validate::{Rejection, StateCheck};

const EVENTS: usize = 32;
/// While moving, a state naming a setpoint sent longer than this before the newest one
/// raises [`Alarm::NotFollowing`] (s). A bridge's designed lag is far shorter (the mock
/// a few cycles; the KUKA bridge its playback delay, at most 20 ms of catch-up and the
/// KRC's following delay: under 50 ms).
pub const MAX_FOLLOW_LAG_S: f64 = 0.25;
/// Setpoints remembered for the states that acknowledge them (512 cycles: half a second
/// at 1 kHz, far beyond any bridge's lag).
const HISTORY: usize = 512;
// The tracking monitor looks back over the robot's following delay in this history.
const _: () = assert!(HISTORY > crate::runtime::config::MAX_TRACKING_LAG_CYCLES as usize);

#[derive(Debug, Clone, Copy)]
pub(super) struct Applied {
    sequence: u64,
    mode: ServoMode,
    plan_t_s: f64,
    q_rad: [f64; N_JOINTS],
    /// The `time_ns` it was sent with (the cycle's deadline).
    sent_ns: u64,
}

/// The servo state machine.
#[derive(Debug)]
pub struct Servo {
    s: ServoSettings,
    otg: Otg<N_JOINTS>,
    otg_in: InputParameter<N_JOINTS>,
    otg_out: OutputParameter<N_JOINTS>,
    mode: ServoMode,
    plan: Option<Box<ServoPlan>>,
    retired: Option<Box<ServoPlan>>,
    plan_t_s: f64,
    approach_t_s: f64,
    resume_t_s: Option<f64>,
    current: JointSample<N_JOINTS>,
    previous_qdd: Option<[f64; N_JOINTS]>,
    measured: bool,
    measured_q_rad: [f64; N_JOINTS],
    last_state_sequence: u64,
    check: StateCheck,
    /// In a run of rejected states (one event per run).
    rejecting: bool,
    cycle: u64,
    last_state_cycle: u64,
    ft_run_start_cycle: u64,
    sequence: u64,
    history: [Applied; HISTORY],
    monitors: Monitors,
    events: [Option<ServoEvent>; EVENTS],
    n_events: usize,
    counters: ServoCounters,
    /// The bridge's last accepted state, as far as the status reports it.
    bridge: BridgeView,
    /// The newest state accepted since the last step.
    pending: Option<State>,
    /// Flags of a disabled state accepted since the last step (even if a later one was not).
    disabled_in_cycle: Option<u32>,
    /// The bridge says the robot does not follow setpoints.
    bridge_disabled: bool,
    /// Monitors compare only states answering this setpoint or a later one (the first one
    /// sent after the robot was last disabled).
    monitor_from_sequence: u64,
    /// In a run of replayed states without a valid F/T reading.
    ft_suspended: bool,
    /// Highest setpoint sequence a state has named as applied.
    acked_sequence: u64,
    /// Setpoint sent → state acknowledging it (ns).
    round_trip: Histogram<u64>,
    /// [`MAX_CATCH_UP_S`] in periods.
    max_catch_up_periods: u64,
    /// [`MAX_FOLLOW_LAG_S`] in sent setpoints (less than the history).
    max_follow_lag_setpoints: u64,
    /// In a run of states that do not follow (one alarm per run).
    not_following: bool,
    /// The last setpoint sent before the current motion began.
    motion_start_sequence: u64,
}

/// The servo commands motion (the robot should follow the setpoints as they change).
fn moving(mode: ServoMode) -> bool {
    matches!(mode, ServoMode::Approaching | ServoMode::Replaying | ServoMode::Pausing | ServoMode::Stopping)
}

impl Servo {
    /// Allocates everything the servo will use.
    pub fn new(s: ServoSettings) -> Result<Self, OtgError> {
        let blank =
            Applied { sequence: 0, mode: ServoMode::Idle, plan_t_s: 0.0, q_rad: [0.0; N_JOINTS], sent_ns: 0 };
        Ok(Self {
            s,
            otg: Otg::new(s.period_s)?,
            otg_in: InputParameter::default(),
            otg_out: OutputParameter::default(),
            mode: ServoMode::Idle,
            plan: None,
            retired: None,
            plan_t_s: 0.0,
            approach_t_s: 0.0,
            resume_t_s: None,
            current: JointSample::default(),
            previous_qdd: None,
            measured: false,
            measured_q_rad: [0.0; N_JOINTS],
            last_state_sequence: 0,
            check: StateCheck::new(s.limits.joint_limits()),
            rejecting: false,
            cycle: 0,
            last_state_cycle: 0,
            ft_run_start_cycle: 0,
            sequence: 0,
            history: [blank; HISTORY],
            monitors: Monitors::new(s.monitors),
            events: [None; EVENTS],
            n_events: 0,
            counters: ServoCounters::default(),
            bridge: BridgeView::default(),
            pending: None,
            disabled_in_cycle: None,
            bridge_disabled: false,
            monitor_from_sequence: 0,
            ft_suspended: false,
            acked_sequence: 0,
            round_trip: bridge::round_trip_histogram(),
            max_catch_up_periods: (MAX_CATCH_UP_S / s.period_s).floor() as u64,
            max_follow_lag_setpoints: ((MAX_FOLLOW_LAG_S / s.period_s).ceil() as u64).min(HISTORY as u64 - 1),
            not_following: false,
            motion_start_sequence: 0,
        })
    }

    /// Current state.
    pub fn mode(&self) -> ServoMode {
        self.mode
    }

    /// The loaded plan.
    pub fn plan(&self) -> Option<&ServoPlan> {
        self.plan.as_deref()
    }

    /// Plan time reached (s).
    pub fn plan_time_s(&self) -> f64 {
        self.plan_t_s
    }

    /// The setpoint sent with `sequence` as the servo remembers it (its mode, plan time and
    /// q), while it is among the last 512 sent: what a state reporting it applied is
    /// compared with (allocation-free; used by the per-cycle record).
    pub fn applied_setpoint(&self, sequence: u64) -> Option<(ServoMode, f64, [f64; N_JOINTS])> {
        let a = self.history[(sequence as usize) % HISTORY];
        (sequence != 0 && a.sequence == sequence).then_some((a.mode, a.plan_t_s, a.q_rad))
    }

    /// The setpoint a state at `q_rad` naming `sequence` applied is judged against by the
    /// tracking and Eq. 9 monitors (the closest within the tracking lag before it): its
    /// mode, plan time and q (allocation-free; used by the per-cycle record).
    pub fn judged_setpoint(
        &self,
        q_rad: &[f64; N_JOINTS],
        sequence: u64,
    ) -> Option<(ServoMode, f64, [f64; N_JOINTS])> {
        self.applied_setpoint(sequence)?;
        let a = self.followed_setpoint(q_rad, sequence);
        Some((a.mode, a.plan_t_s, a.q_rad))
    }

    /// The plan time a `Resume` would re-enter (None: nothing to resume).
    pub fn resume_time_s(&self) -> Option<f64> {
        self.resume_t_s
    }

    /// Cycles stepped so far.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// Counters.
    pub fn counters(&self) -> ServoCounters {
        let mut c = self.counters;
        c.monitors = self.monitors.counters;
        c
    }

    /// Whether the servo is standing still (idle, holding or fault).
    pub fn at_rest(&self) -> bool {
        matches!(self.mode, ServoMode::Idle | ServoMode::Holding | ServoMode::Fault)
    }

    /// A plan replaced or refused by [`ServoCommand::Load`], to be dropped outside the
    /// servo thread (freeing memory is not for the hot path either).
    pub fn take_retired(&mut self) -> Option<Box<ServoPlan>> {
        self.retired.take()
    }

    /// Removes and returns the oldest pending event.
    pub fn pop_event(&mut self) -> Option<ServoEvent> {
        if self.n_events == 0 {
            return None;
        }
        let e = self.events[0].take();
        self.events.rotate_left(1);
        self.n_events -= 1;
        e
    }

    fn event(&mut self, e: ServoEvent) {
        if self.n_events < EVENTS {
            self.events[self.n_events] = Some(e);
            self.n_events += 1;
        } else {
            self.counters.events_dropped += 1;
        }
    }

    fn set_mode(&mut self, to: ServoMode) {
        if to != self.mode {
            if !moving(self.mode) && moving(to) {
                // The not-following monitor counts from here: a bridge (perhaps a new one)
                // cannot have named a setpoint of this motion yet.
                self.motion_start_sequence = self.sequence;
            }
            self.event(ServoEvent::Mode { from: self.mode, to });
            self.mode = to;
        }
    }

    /// Applies a command.
    pub fn command(&mut self, cmd: ServoCommand) -> Result<(), CommandError> {
        match cmd {
            ServoCommand::Load(plan) => {
                if !matches!(self.mode, ServoMode::Idle | ServoMode::Holding) {
                    self.retired = Some(plan);
                    return Err(CommandError::NotNow(self.mode));
                }
                self.retired = self.plan.replace(plan);
                self.resume_t_s = None;
                Ok(())
            }
            ServoCommand::StartWithFt => {
                if self.measured && self.bridge.flags & orbitrig_ipc::state_flags::FT_VALID == 0 {
                    return Err(CommandError::FtNotValid);
                }
                self.command(ServoCommand::Start)
            }
            ServoCommand::Start => {
                let start = self.plan.as_ref().ok_or(CommandError::NoPlan)?.track.start_s();
                if !self.measured {
                    return Err(CommandError::NoState);
                }
                if !matches!(self.mode, ServoMode::Idle | ServoMode::Holding) {
                    return Err(CommandError::NotNow(self.mode));
                }
                if self.monitors.is_stale() {
                    return Err(CommandError::BridgeStale);
                }
                self.refuse_if_disabled()?;
                self.begin_approach(start);
                Ok(())
            }
            ServoCommand::Resume => {
                if self.mode != ServoMode::Holding {
                    return Err(CommandError::NotNow(self.mode));
                }
                if self.monitors.is_stale() {
                    return Err(CommandError::BridgeStale);
                }
                let t = self.resume_t_s.ok_or(CommandError::NothingToResume)?;
                self.refuse_if_disabled()?;
                if self.plan.is_none() {
                    return Err(CommandError::NoPlan);
                }
                // From where the robot stands (after a tracking stop it may not be at the
                // held setpoint): the generator starts from the measured state.
                self.hold_at_measured();
                self.begin_approach(t);
                Ok(())
            }
            ServoCommand::Reset => {
                if self.mode != ServoMode::Fault {
                    return Err(CommandError::NotNow(self.mode));
                }
                if !self.measured {
                    return Err(CommandError::NoState);
                }
                if self.monitors.is_stale() {
                    return Err(CommandError::BridgeStale);
                }
                // Re-sync: hold where the robot is (it held on its own while nothing was sent).
                self.hold_at_measured();
                self.previous_qdd = None;
                self.resume_t_s = None;
                self.set_mode(ServoMode::Holding);
                Ok(())
            }
            ServoCommand::Pause => match self.mode {
                ServoMode::Replaying | ServoMode::Approaching => {
                    self.resume_t_s = Some(if self.mode == ServoMode::Replaying {
                        self.plan_t_s
                    } else {
                        self.approach_t_s
                    });
                    self.set_mode(ServoMode::Pausing);
                    Ok(())
                }
                _ => Err(CommandError::NotNow(self.mode)),
            },
            ServoCommand::Stop => match self.mode {
                ServoMode::Replaying | ServoMode::Approaching | ServoMode::Pausing => {
                    self.resume_t_s = None;
                    self.set_mode(ServoMode::Stopping);
                    Ok(())
                }
                ServoMode::Stopping | ServoMode::Idle | ServoMode::Holding => {
                    self.resume_t_s = None;
                    Ok(())
                }
                ServoMode::Fault => Err(CommandError::NotNow(ServoMode::Fault)),
            },
        }
    }

    fn refuse_if_disabled(&self) -> Result<(), CommandError> {
        if self.bridge_disabled() {
            let f = self.bridge.flags;
            return Err(CommandError::BridgeDisabled(bridge::disabled_word(f), f));
        }
        Ok(())
    }

    fn begin_approach(&mut self, plan_t_s: f64) {
        self.approach_t_s = plan_t_s;
        self.resume_t_s = None;
        self.set_mode(ServoMode::Approaching);
    }

    fn hold_at_measured(&mut self) {
        self.current = JointSample {
            q_rad: self.measured_q_rad,
            qd_rad_s: [0.0; N_JOINTS],
            qdd_rad_s2: [0.0; N_JOINTS],
        };
    }

    fn react(&mut self, reaction: Reaction, alarm: Alarm) {
        self.event(ServoEvent::Alarm { alarm, reaction });
        match reaction {
            Reaction::Warn => {}
            // Not moving: nothing to stop; the alarm is logged and counted.
            Reaction::Pause => {
                let _ = self.command(ServoCommand::Pause);
            }
            Reaction::Stop => self.monitor_stop(),
        }
    }

    /// A stop a monitor ordered: like the operator's, but the plan time where it began
    /// is kept for `Resume` (an operator stop in progress stays final).
    fn monitor_stop(&mut self) {
        let resume = match self.mode {
            ServoMode::Replaying => self.plan_t_s,
            ServoMode::Approaching => self.approach_t_s,
            ServoMode::Pausing => {
                self.set_mode(ServoMode::Stopping);
                return;
            }
            _ => return,
        };
        self.resume_t_s = Some(resume);
        self.set_mode(ServoMode::Stopping);
    }

    fn reject(&mut self, r: Rejection) {
        self.counters.rejected_states += 1;
        if !self.rejecting {
            self.rejecting = true;
            self.event(ServoEvent::StateRejected(r));
        }
    }

    fn otg_limits(&mut self, scale: f64) {
        let l = *self.s.limits.joint_limits();
        for i in 0..N_JOINTS {
            // Never below what the target state itself needs.
            let v_need = 1.05 * self.otg_in.target_velocity[i].abs();
            let a_need = 1.05 * self.otg_in.target_acceleration[i].abs();
            self.otg_in.max_velocity[i] = (scale * l.qd_max_rad_s[i]).max(v_need).min(l.qd_max_rad_s[i]);
            self.otg_in.max_acceleration[i] =
                (scale * l.qdd_max_rad_s2[i]).max(a_need).min(l.qdd_max_rad_s2[i]);
            self.otg_in.max_jerk[i] = scale * l.qddd_max_rad_s3[i];
        }
    }

    /// One generator cycle from the current setpoint state; true when finished.
    fn otg_cycle(&mut self) -> Result<bool, OtgError> {
        self.otg_in.current_position = self.current.q_rad;
        self.otg_in.current_velocity = self.current.qd_rad_s;
        self.otg_in.current_acceleration = self.current.qdd_rad_s2;
        let status = self.otg.update(&self.otg_in, &mut self.otg_out)?;
        self.current = JointSample {
            q_rad: self.otg_out.new_position,
            qd_rad_s: self.otg_out.new_velocity,
            qdd_rad_s2: self.otg_out.new_acceleration,
        };
        Ok(status == Status::Finished)
    }

    fn advance(&mut self) -> Result<(), OtgError> {
        match self.mode {
            ServoMode::Idle | ServoMode::Holding | ServoMode::Fault => {
                self.current.qd_rad_s = [0.0; N_JOINTS];
                self.current.qdd_rad_s2 = [0.0; N_JOINTS];
            }
            ServoMode::Approaching => {
                let Some(plan) = self.plan.as_deref_mut() else {
                    self.set_mode(ServoMode::Stopping);
                    return Ok(());
                };
                let target = plan.track.sample(self.approach_t_s);
                self.otg_in.interface = Interface::Position;
                self.otg_in.target_position = target.q_rad;
                self.otg_in.target_velocity = target.qd_rad_s;
                self.otg_in.target_acceleration = target.qdd_rad_s2;
                self.otg_limits(self.s.approach_scale);
                if self.otg_cycle()? {
                    // The generator reached the target `overshoot` before this cycle's
                    // time; from there the plan itself continues, so q, q̇, q̈ stay consistent.
                    let overshoot =
                        (self.otg_out.time_s - self.otg_out.duration_s).clamp(0.0, self.s.period_s);
                    self.plan_t_s = self.approach_t_s + overshoot;
                    if let Some(plan) = self.plan.as_deref_mut() {
                        self.current = plan.track.sample(self.plan_t_s);
                    }
                    self.set_mode(ServoMode::Replaying);
                }
            }
            ServoMode::Replaying => {
                let Some(plan) = self.plan.as_deref_mut() else {
                    self.set_mode(ServoMode::Stopping);
                    return Ok(());
                };
                self.plan_t_s += self.s.period_s;
                let end = plan.track.end_s();
                self.current = plan.track.sample(self.plan_t_s);
                if self.plan_t_s >= end {
                    // Past the last sample by d < one period: continue the end state at
                    // constant acceleration for d, so the stop starts from a consistent state.
                    let d = self.plan_t_s - end;
                    let e = &mut self.current;
                    for i in 0..N_JOINTS {
                        e.q_rad[i] += e.qd_rad_s[i] * d + 0.5 * e.qdd_rad_s2[i] * d * d;
                        e.qd_rad_s[i] += e.qdd_rad_s2[i] * d;
                    }
                    let id = plan.id;
                    self.event(ServoEvent::PlanFinished { id });
                    self.set_mode(ServoMode::Stopping);
                }
            }
            ServoMode::Pausing | ServoMode::Stopping => {
                self.otg_in.interface = Interface::Velocity;
                self.otg_in.target_velocity = [0.0; N_JOINTS];
                self.otg_in.target_acceleration = [0.0; N_JOINTS];
                self.otg_limits(self.s.stop_scale);
                if self.otg_cycle()? {
                    self.current.qd_rad_s = [0.0; N_JOINTS];
                    self.current.qdd_rad_s2 = [0.0; N_JOINTS];
                    self.set_mode(ServoMode::Holding);
                }
            }
        }
        Ok(())
    }

    /// One servo cycle ([`Tick`]: its deadline, when it woke, the deadlines skipped before
    /// it) with the bridge states drained this cycle, oldest first (each is
    /// [`Servo::receive`]d; pass none if they were received already): monitors, the bridge's
    /// flags, state machine, limit check. Writes `out` and returns true when a setpoint is to
    /// be sent (false before the first state, in fault, while the bridge reports the robot
    /// disabled or faulted, and while standing still with a stale bridge).
    ///
    /// The motion advances one period per deadline, skipped ones included (up to
    /// [`MAX_CATCH_UP_S`]); each intermediate state passes the limit check as if it had
    /// been sent, so the one sent is reached within every limit.
    pub fn step(&mut self, tick: Tick, states: &[State], out: &mut Setpoint) -> bool {
        let now_ns = tick.now_ns;
        for st in states {
            self.receive(now_ns, st);
        }
        self.cycle += 1;
        let newest = self.pending.take();
        let fresh = newest.is_some();
        if let Some(st) = newest {
            self.observe(&st);
        }
        if let Some((r, a)) = self.monitors.cycle(fresh) {
            // Only the stale monitor reports here.
            self.counters.fault_cycles.stale_alarm = self.cycle;
            self.counters.fault_cycles.stale_last_state = self.last_state_cycle;
            self.react(r, a);
        }
        let robot_disabled = self.obey_bridge();
        if !self.measured || self.mode == ServoMode::Fault || robot_disabled {
            return false;
        }
        if self.monitors.is_stale() && self.at_rest() {
            // Standing still and the robot is silent: command nothing until it is back, so a
            // restarted bridge's first setpoint is its own position (re-synced in `observe`).
            return false;
        }
        let catch_up = tick.skipped.min(self.max_catch_up_periods);
        self.counters.caught_up_periods += catch_up;
        self.counters.slipped_periods += tick.skipped - catch_up;
        for k in 0..=catch_up {
            if let Err(e) = self.advance() {
                self.event(ServoEvent::Generator(e));
                self.set_mode(ServoMode::Fault);
                return false;
            }
            if let Err(v) = self.s.limits.check(&self.current, self.previous_qdd.as_ref()) {
                self.counters.limit_rejections += 1;
                self.event(ServoEvent::LimitRejected(v));
                self.set_mode(ServoMode::Fault);
                return false;
            }
            if k < catch_up {
                self.previous_qdd = Some(self.current.qdd_rad_s2);
            }
        }
        self.previous_qdd = Some(self.current.qdd_rad_s2);
        self.sequence += 1;
        self.counters.setpoints += 1;
        *out = Setpoint {
            abi_version: orbitrig_ipc::ABI_VERSION,
            mode: self.mode as u32,
            sequence: self.sequence,
            time_ns: tick.deadline_ns,
            q_rad: self.current.q_rad,
            qd_rad_s: self.current.qd_rad_s,
            qdd_rad_s2: self.current.qdd_rad_s2,
        };
        self.history[(self.sequence as usize) % HISTORY] = Applied {
            sequence: self.sequence,
            mode: self.mode,
            plan_t_s: self.plan_t_s,
            q_rad: self.current.q_rad,
            sent_ns: tick.deadline_ns,
        };
        true
    }
}
