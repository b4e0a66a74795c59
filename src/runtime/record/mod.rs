//! The per-cycle record: one fixed-size [`CycleRecord`] per servo cycle (timing, servo
//! mode, setpoint, measured state, measured and planned F/T wrench, γ_M of Eq. 9), pushed by
//! the servo thread into a preallocated lock-free [`RecordRing`] and written to a CSV file by
//! a non-real-time writer thread ([`Recorder`]).
//!
//! The servo never waits for the record: [`RecordRing::push`] is one lock-free slot write
//! into a buffer allocated at start (crossbeam's `ArrayQueue`); when the writer has fallen
//! behind and the ring is full, the record is dropped and counted. Dropped records show in
//! the file as gaps in the `cycle` column.
//!
//! # File format, version 1 (CSV)
//!
//! Line 1 is `# orbitrig cycle record v1`, line 2 the column names below, then one line per
//! cycle. Numbers are decimal (floats in Rust's shortest round-trip `{:e}` form, so a file
//! read back gives bit-identical values); `NaN` marks a value that does not exist in that
//! cycle; booleans are `0`/`1`; modes are names (`idle`, `approaching`, `replaying`,
//! `pausing`, `stopping`, `holding`, `fault`, or `-` for none). Joints are 1…6, SI units.
//!
//! | columns | meaning |
//! |---|---|
//! | `cycle` | servo cycle, from 1 |
//! | `wake_ns` | `CLOCK_MONOTONIC` time the servo woke (ns) |
//! | `lateness_ns` | wake-up lateness behind the absolute deadline (ns) |
//! | `period_ns` | wall-clock servo period (ns; shorter than nominal with `--speed`) |
//! | `missed_total` | deadlines missed so far |
//! | `mode` | servo mode after the step |
//! | `plan_id`, `plan_time_s` | loaded plan (0 = none) and the plan time reached (s, on the plan's own time axis) |
//! | `sent` | a setpoint was sent this cycle |
//! | `sp_sequence`, `sp_q1_rad`…, `sp_qd1_rad_s`…, `sp_qdd1_rad_s2`… | the last setpoint computed (this cycle's if `sent`) |
//! | `state_received` | a bridge state arrived this cycle (else the `state_*`, `q*`, `qd*`, `f*`, `m*` columns are 0 / `NaN`) |
//! | `state_sequence`, `state_time_ns`, `status_flags` | that state's sequence, bridge time (ns) and flags |
//! | `applied_sequence` | the setpoint the state reports applied |
//! | `q1_rad`…, `qd1_rad_s`… | measured joint positions and velocities |
//! | `fx_n`, `fy_n`, `fz_n`, `mx_nm`, `my_nm`, `mz_nm` | measured F/T wrench, sensor frame |
//! | `applied_mode`, `applied_plan_time_s`, `applied_q1_rad`… | the applied setpoint as the servo sent it (`-`/`NaN` if no longer known) |
//! | `ft_compared` | the measured wrench is compared with the plan (applied and judged setpoints replaying, F/T valid, robot enabled and fault-free), as the Eq. 9 monitor does |
//! | `planned_fx_n`…`planned_mz_nm` | planned wrench at the plan time of the setpoint the Eq. 9 monitor judges the state against: the closest to the measured q of those sent within `tracking_lag_ms` before the applied one (`NaN` unless `ft_compared`) |
//! | `gamma_m_force_n`, `gamma_m_torque_nm` | γ_M of the loaded plan (Eq. 9; `NaN` without a plan); the monitor's bound adds `monitors.ft_allowance_*` |
//!
//! The tracking error is `q − applied_q` (the robot against the setpoint it says it
//! reached); `q − sp_q` of the same cycle adds the transport and robot delay.

mod format;
mod writer;

use std::sync::atomic::{AtomicU64, Ordering};

use crossbeam_queue::ArrayQueue;
use orbitrig_ipc::{ABI_VERSION, ServoMode, Setpoint, State, state_flags};

pub use format::{
    COLUMNS_V1, HEADER_V1, RecordContents, RecordReadError, column_names, read_record, write_header,
    write_row,
};
pub use writer::{Recorder, RecorderOutcome, RecorderStartError};

use super::servo::Servo;
use crate::model::robot::N_JOINTS;

/// The timing of one servo cycle, as the daemon's loop knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CycleClock {
    /// Cycle index, from 1.
    pub cycle: u64,
    /// Wake-up time (ns, `CLOCK_MONOTONIC`).
    pub wake_ns: u64,
    /// Wake-up lateness behind the deadline (ns).
    pub lateness_ns: u64,
    /// Wall-clock period (ns).
    pub period_ns: u64,
    /// Deadlines missed so far.
    pub missed_total: u64,
}

/// Everything recorded about one servo cycle; fixed size, `Copy`, no heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRecord {
    /// Timing.
    pub clock: CycleClock,
    /// Servo mode after the step.
    pub mode: ServoMode,
    /// Loaded plan (0 = none).
    pub plan_id: u64,
    /// Plan time reached (s, the plan's own time axis).
    pub plan_time_s: f64,
    /// A setpoint was sent this cycle.
    pub sent: bool,
    /// Sequence of the last setpoint computed.
    pub sp_sequence: u64,
    /// Its positions (rad).
    pub sp_q_rad: [f64; N_JOINTS],
    /// Its velocities (rad/s).
    pub sp_qd_rad_s: [f64; N_JOINTS],
    /// Its accelerations (rad/s²).
    pub sp_qdd_rad_s2: [f64; N_JOINTS],
    /// A bridge state arrived this cycle.
    pub state_received: bool,
    /// Its sequence (0 without a state).
    pub state_sequence: u64,
    /// Its bridge time (ns).
    pub state_time_ns: u64,
    /// Its [`state_flags`].
    pub status_flags: u32,
    /// The setpoint it reports applied.
    pub applied_sequence: u64,
    /// Measured positions (rad; NaN without a state).
    pub q_rad: [f64; N_JOINTS],
    /// Measured velocities (rad/s; NaN without a state).
    pub qd_rad_s: [f64; N_JOINTS],
    /// Measured wrench, sensor frame (N, N m; NaN without a state).
    pub wrench_measured: [f64; 6],
    /// Mode of the applied setpoint when it was sent (None if unknown).
    pub applied_mode: Option<ServoMode>,
    /// Plan time of the applied setpoint (s; NaN if unknown).
    pub applied_plan_time_s: f64,
    /// Positions of the applied setpoint (rad; NaN if unknown).
    pub applied_q_rad: [f64; N_JOINTS],
    /// The wrench is compared with the plan in this cycle (Eq. 9 monitor's condition).
    pub ft_compared: bool,
    /// Planned wrench at the applied plan time (NaN unless compared).
    pub wrench_planned: [f64; 6],
    /// γ_M force part (N; NaN without a plan), Eq. 9.
    pub gamma_m_force_n: f64,
    /// γ_M torque part (N m; NaN without a plan), Eq. 9.
    pub gamma_m_torque_nm: f64,
}

impl CycleRecord {
    /// The record of the cycle just stepped: `state` is the newest bridge state given to
    /// [`Servo::step`], `sp` the setpoint buffer it wrote (`sent` = it returned true).
    /// Allocation-free. The F/T comparison follows the servo's Eq. 9 monitor: measured
    /// wrench against the planned wrench at the plan time of the setpoint the state
    /// reports applied, only when that setpoint was a replay one and the reading is valid.
    pub fn capture(
        clock: CycleClock,
        servo: &Servo,
        state: Option<&State>,
        sp: &Setpoint,
        sent: bool,
    ) -> Self {
        let plan = servo.plan();
        let nan6 = [f64::NAN; 6];
        let mut r = Self {
            clock,
            mode: servo.mode(),
            plan_id: plan.map_or(0, |p| p.id),
            plan_time_s: servo.plan_time_s(),
            sent,
            sp_sequence: sp.sequence,
            sp_q_rad: sp.q_rad,
            sp_qd_rad_s: sp.qd_rad_s,
            sp_qdd_rad_s2: sp.qdd_rad_s2,
            state_received: false,
            state_sequence: 0,
            state_time_ns: 0,
            status_flags: 0,
            applied_sequence: 0,
            q_rad: nan6,
            qd_rad_s: nan6,
            wrench_measured: nan6,
            applied_mode: None,
            applied_plan_time_s: f64::NAN,
            applied_q_rad: nan6,
            ft_compared: false,
            wrench_planned: nan6,
            gamma_m_force_n: plan.map_or(f64::NAN, |p| p.gamma_m_force_n),
            gamma_m_torque_nm: plan.map_or(f64::NAN, |p| p.gamma_m_torque_nm),
        };
        let Some(st) = state.filter(|s| s.abi_version == ABI_VERSION) else {
            return r;
        };
        r.state_received = true;
        r.state_sequence = st.sequence;
        r.state_time_ns = st.time_ns;
        r.status_flags = st.status_flags;
        r.applied_sequence = st.last_setpoint_sequence;
        r.q_rad = st.q_rad;
        r.qd_rad_s = st.qd_rad_s;
        r.wrench_measured = st.wrench_sensor;
        if let Some((mode, plan_t_s, q)) = servo.applied_setpoint(st.last_setpoint_sequence) {
            r.applied_mode = Some(mode);
            r.applied_plan_time_s = plan_t_s;
            r.applied_q_rad = q;
            // Eq. 9 takes the plan's wrench where the robot is: at the setpoint the state is
            // judged against (the closest within the tracking lag), as the monitor does.
            let judged = servo.judged_setpoint(&st.q_rad, st.last_setpoint_sequence);
            if mode == ServoMode::Replaying
                && st.status_flags & state_flags::FT_VALID != 0
                && !crate::runtime::servo::bridge::disabled(st.status_flags)
                && st.last_setpoint_sequence >= servo.monitor_from_sequence()
                && let Some(p) = plan
                && let Some((ServoMode::Replaying, judged_t_s, _)) = judged
            {
                r.ft_compared = true;
                r.wrench_planned = p.planned_wrench(judged_t_s);
            }
        }
        r
    }

    /// Measured minus applied position per joint (rad; NaN if either is unknown).
    pub fn tracking_error_rad(&self) -> [f64; N_JOINTS] {
        core::array::from_fn(|i| self.q_rad[i] - self.applied_q_rad[i])
    }

    /// Measured minus planned wrench (N, N m; NaN unless compared).
    pub fn ft_error(&self) -> [f64; 6] {
        core::array::from_fn(|k| self.wrench_measured[k] - self.wrench_planned[k])
    }
}

// Fixed size, small enough that a ring of a few thousand cycles is a few MB.
const _: () = assert!(size_of::<CycleRecord>() <= 512);

/// The preallocated single-producer ring between the servo thread and the writer.
#[derive(Debug)]
pub struct RecordRing {
    queue: ArrayQueue<CycleRecord>,
    dropped: AtomicU64,
}

impl RecordRing {
    /// A ring of `capacity` records (at least 1), allocated and touched now.
    pub fn new(capacity: usize) -> Self {
        Self { queue: ArrayQueue::new(capacity.max(1)), dropped: AtomicU64::new(0) }
    }

    /// Servo side: stores `r`, or drops and counts it when the ring is full. Never
    /// allocates, locks or blocks. True when stored.
    pub fn push(&self, r: CycleRecord) -> bool {
        match self.queue.push(r) {
            Ok(()) => true,
            Err(_) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Writer side: the oldest record.
    pub fn pop(&self) -> Option<CycleRecord> {
        self.queue.pop()
    }

    /// Records dropped because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Capacity (records).
    pub fn capacity(&self) -> usize {
        self.queue.capacity()
    }

    /// Records waiting.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// Whether no record is waiting.
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot::JointLimits;
    use crate::motion::limits::SetpointLimits;
    use crate::runtime::config::{MonitorConfig, Reaction};
    use crate::runtime::servo::ServoSettings;

    fn rec(cycle: u64) -> CycleRecord {
        let servo = Servo::new(ServoSettings {
            period_s: 1e-3,
            approach_scale: 0.5,
            stop_scale: 1.0,
            limits: SetpointLimits::new(
                JointLimits {
                    q_min_rad: [-1.0; N_JOINTS],
                    q_max_rad: [1.0; N_JOINTS],
                    qd_max_rad_s: [1.0; N_JOINTS],
                    qdd_max_rad_s2: [1.0; N_JOINTS],
                    qddd_max_rad_s3: [1.0; N_JOINTS],
                },
                0.01,
                1e-3,
            ),
            monitors: MonitorConfig {
                ft_reaction: Reaction::Warn,
                ft_cycles: 1,
                ft_allowance_force_n: 0.0,
                ft_allowance_torque_nm: 0.0,
                tracking_max_rad: 0.1,
                tracking_reaction: Reaction::Warn,
                tracking_lag_cycles: 0,
                stale_cycles: 5,
                stale_reaction: Reaction::Stop,
            },
        })
        .unwrap();
        let clock = CycleClock { cycle, ..CycleClock::default() };
        CycleRecord::capture(clock, &servo, None, &Setpoint::zeroed(), false)
    }

    /// A full ring drops (and counts) the newest records; the stored ones come out in order
    /// and the ring takes records again once drained.
    #[test]
    fn full_ring_drops_and_counts() {
        let ring = RecordRing::new(16);
        let stored: Vec<bool> = (1..=40).map(|k| ring.push(rec(k))).collect();
        assert_eq!(stored.iter().filter(|s| **s).count(), 16);
        assert!(stored[..16].iter().all(|s| *s) && stored[16..].iter().all(|s| !*s));
        assert_eq!(ring.dropped(), 24);
        let out: Vec<u64> = std::iter::from_fn(|| ring.pop()).map(|r| r.clock.cycle).collect();
        assert_eq!(out, (1..=16).collect::<Vec<_>>());
        assert!(ring.push(rec(41)) && ring.pop().map(|r| r.clock.cycle) == Some(41));
        assert_eq!(ring.dropped(), 24);
    }

    /// Without a state nothing measured is invented: NaN, no comparison, no applied setpoint.
    #[test]
    fn capture_without_state_records_nothing_measured() {
        let r = rec(3);
        assert!(!r.state_received && !r.ft_compared && r.applied_mode.is_none());
        assert!(r.q_rad.iter().chain(&r.wrench_measured).chain(&r.applied_q_rad).all(|v| v.is_nan()));
        assert!(r.gamma_m_force_n.is_nan(), "no plan, no γ_M");
    }
}
