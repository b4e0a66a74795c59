//! The mock robot interface, a separate process (`orbitrig-bridge-mock`): it tracks the
//! daemon's setpoints with a pure delay of `lag_cycles` setpoints, computes joint torques
//! and the F/T reading from the dynamics model at the state it reached, adds Gaussian
//! noise and a bias to the reading, and can inject [`Fault`]s (F/T offset, frozen or
//! silent for a while or for good, crash, NaN, restarted state sequence). It holds
//! position when setpoints go stale for `stale_cycles` periods (counted in its own loop
//! ticks, a stall of the mock itself skipped) and reports how late and how far from the
//! last setpoint it held; a setpoint sequence restarting lower while it holds is a
//! restarted daemon (a new session). It counts every received setpoint that breaks a
//! limit, exactly as a careful real bridge would. Its drives can go off ([`Fault::DrivesOff`],
//! `ENABLED` cleared, like a KRC's E-stop) or the robot side can fault ([`Fault::RobotFault`],
//! `FAULT` set): then the robot stands where it is and follows no setpoint (those received
//! are still checked, each on its own: a robot that does not move has no jerk between them).

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use orbitrig_ipc::{ABI_VERSION, BridgePorts, ServiceNames, Setpoint, State, state_flags};
use serde::Serialize;

use crate::model::dynamics::{Dynamics, TorquesAndWrench};
use crate::model::robot::{JointVector, N_JOINTS, Robot};
use crate::motion::interpolate::JointSample;
use crate::motion::limits::SetpointLimits;
use crate::rt::{monotonic_ns, sleep_until_ns};

pub mod args;
mod fault;

pub use fault::Fault;

/// How the mock behaves.
#[derive(Debug, Clone)]
pub struct MockConfig {
    /// Service prefix.
    pub service_prefix: String,
    /// The robot model.
    pub robot: Robot,
    /// Nominal setpoint period (s): jerk of consecutive setpoints, stale timing.
    pub period_s: f64,
    /// Wall-clock speed-up of the daemon (stale timing is `period_s / speed`).
    pub speed: f64,
    /// Delay between a setpoint and the state reaching it (setpoints).
    pub lag_cycles: usize,
    /// Standard deviation of the F/T noise: force (N), torque (N m).
    pub noise_sigma: [f64; 2],
    /// Constant bias of the F/T reading (Fx, Fy, Fz, Mx, My, Mz).
    pub bias: [f64; 6],
    /// Periods without a new setpoint before the robot holds.
    pub stale_cycles: u32,
    /// Relative slack of the limit count.
    pub limit_slack: f64,
    /// Start position (rad).
    pub q0_rad: [f64; N_JOINTS],
    /// Fault to inject.
    pub fault: Option<Fault>,
    /// Write every received setpoint as CSV here at exit.
    pub record: Option<PathBuf>,
    /// Exit after this many seconds without a setpoint, once some were received.
    pub exit_after_idle_s: Option<f64>,
    /// Noise seed.
    pub seed: u64,
    /// SCHED_FIFO priority of the mock's loop (0 = none): a real robot controller is RT,
    /// and on a loaded machine a normal-priority mock would look stale.
    pub fifo_priority: i32,
    /// Busy-poll instead of sleeping between polls (lowest latency, one core busy):
    /// for latency benchmarks.
    pub spin: bool,
}

/// What the mock saw; printed as JSON at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MockReport {
    /// Setpoints received.
    pub received: u64,
    /// Received setpoints that broke a limit.
    pub limit_violations: u64,
    /// Sequence jumps (a setpoint lost between two received ones).
    pub gaps: u64,
    /// Setpoints those jumps skipped (sent by the daemon, overwritten in the receive buffer
    /// before the mock read them).
    pub skipped: u64,
    /// The first setpoint sequence received (of the first daemon session; 0 = none yet):
    /// the setpoints before it were sent before the mock subscribed.
    pub first_sequence: u64,
    /// Times the robot started holding on stale setpoints.
    pub stale_holds: u64,
    /// States published.
    pub states_sent: u64,
    /// Highest setpoint sequence seen (of the current daemon session).
    pub last_sequence: u64,
    /// Daemon sessions seen: a setpoint sequence restarting lower while holding on stale
    /// setpoints is a restarted daemon.
    pub daemon_sessions: u64,
    /// Of the last hold: nominal periods from the last received setpoint to the hold,
    /// counted by the mock's own loop ticks (missed ticks skipped, so a stall of the mock
    /// itself does not count).
    pub hold_after_periods: f64,
    /// Of the last hold: max over the joints of |held position − last received setpoint|
    /// (rad); the robot lags the setpoints by `lag_cycles`.
    pub hold_offset_rad: f64,
    /// States published with an injected fault (NaN, restarted sequence, F/T offset).
    pub faulty_states: u64,
    /// The last setpoint sequence received when the first faulty, frozen or withheld
    /// state was due (0 = no fault yet).
    pub fault_began_after_setpoint: u64,
    /// States published with the drives off or the robot faulted (not following).
    pub disabled_states: u64,
    /// Setpoints received while not following (checked, not applied).
    pub ignored_setpoints: u64,
    /// Where the robot stood while its drives were off or it was faulted (rad).
    pub disabled_at_q_rad: [f64; N_JOINTS],
}

/// Why the mock could not run.
#[derive(Debug, thiserror::Error)]
pub enum MockError {
    /// Transport.
    #[error("iceoryx2: {0}")]
    Ipc(#[from] orbitrig_ipc::IpcError),
    /// Record file.
    #[error("record file: {0}")]
    Io(#[from] std::io::Error),
    /// Another bridge holds the service prefix (or its lock could not be taken).
    #[error("bridge on service prefix {prefix}: {holder}")]
    Instance {
        /// The service prefix.
        prefix: String,
        /// Who holds it.
        holder: orbitrig_ipc::InstanceError,
    },
}

/// Gaussian noise from a xorshift64* generator (Box–Muller): reproducible per seed.
#[derive(Debug)]
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// The next state's six standard-normal draws (Fx, Fy, Fz, Mx, My, Mz), in the order
    /// the generator yields them. The sequence does not depend on the state, so the mock
    /// draws a state's noise after publishing the one before, off the round trip.
    fn gauss6(&mut self) -> [f64; 6] {
        std::array::from_fn(|_| self.gauss())
    }
}

fn jv(a: &[f64; N_JOINTS]) -> JointVector {
    JointVector::from_column_slice(a)
}

/// Runs the mock until `shutdown` is set, the idle timeout passes or a crash fault fires.
pub fn run(cfg: &MockConfig, shutdown: &AtomicBool) -> Result<MockReport, MockError> {
    let rt = crate::rt::setup_current_thread(&crate::rt::RtConfig {
        fifo_priority: cfg.fifo_priority,
        lock_memory: false,
        cpus: vec![],
    });
    if rt.any_refused() {
        eprintln!("orbitrig-bridge-mock: RT set-up refused, running without it: {rt}");
    }
    let names = ServiceNames::new(&cfg.service_prefix)?;
    // One bridge (of any kind) per prefix: two would answer the same setpoints.
    let _instance = orbitrig_ipc::InstanceLock::acquire(&cfg.service_prefix, "bridge")
        .map_err(|holder| MockError::Instance { prefix: cfg.service_prefix.clone(), holder })?;
    let (node, _) = orbitrig_ipc::ports::node(&format!("orbitrig-bridge-mock-{}", std::process::id()))?;
    let ports = BridgePorts::open(&node, &names)?;
    let dynamics = Dynamics::new(&cfg.robot);
    let limits = SetpointLimits::new(cfg.robot.limits, cfg.limit_slack, cfg.period_s);
    let wall_period_ns = ((cfg.period_s / cfg.speed.max(1e-3)) * 1e9) as u64;
    // Poll four times per period so a setpoint is answered within a quarter period.
    let poll_ns = (wall_period_ns / 4).max(20_000);
    // Stale after `stale_cycles` nominal periods of wall-clock time, whatever the speed-up,
    // counted in loop ticks (or nanoseconds when spinning).
    let stale_ns = (cfg.stale_cycles as f64 * cfg.period_s * 1e9) as u64;
    let stale_ticks = stale_ns.div_ceil(poll_ns);
    let nominal_period_ns = cfg.period_s * 1e9;
    let mut noise = Noise(cfg.seed.max(1));
    // The noise of the next computed state, drawn ahead (see `Noise::gauss6`).
    let mut next_noise = noise.gauss6();
    // With a lag of one cycle or more the next measured sample is already in the delay line
    // when a state has been published: its dynamics are computed then, off the round trip,
    // and used if that sample is the one measured when the next state is due.
    let mut ahead: Option<(JointSample<N_JOINTS>, TorquesAndWrench)> = None;
    let mut report = MockReport::default();
    let mut recorded: Vec<Setpoint> = Vec::new();
    // Setpoints received since the last state, moved into `recorded` after publishing, so
    // the record's growth (a reallocation now and then) stays off the round trip.
    let mut record_pending: Vec<Setpoint> = Vec::with_capacity(if cfg.record.is_some() { 64 } else { 0 });
    // Delay line of applied setpoints; the measured state is the oldest.
    let mut line: std::collections::VecDeque<Setpoint> =
        std::collections::VecDeque::with_capacity(cfg.lag_cycles + 2);
    let mut measured = JointSample::<N_JOINTS> { q_rad: cfg.q0_rad, ..Default::default() };
    let mut last_received = Setpoint::zeroed();
    let mut applied_seq = 0u64;
    let mut prev_qdd: Option<[f64; N_JOINTS]> = None;
    let mut last_setpoint_ns = 0u64;
    let mut ticks_since_setpoint = 0u64;
    let mut last_state_ns = 0u64;
    let mut holding = false;
    let mut violation_seen = false;
    // Drives off or robot faulted: the robot stands and follows nothing.
    let mut standing = false;
    // Fault state: started, state periods elapsed since, over.
    let (mut fault_on, mut fault_periods, mut fault_over) = (false, 0u64, false);
    let mut st = State::zeroed();
    let mut next = monotonic_ns() + poll_ns;
    while !shutdown.load(Ordering::Relaxed) {
        if cfg.spin {
            std::hint::spin_loop();
        } else {
            sleep_until_ns(next);
            next += poll_ns;
            let late = monotonic_ns();
            if late > next {
                // Descheduled: skip the ticks already past, so a stall is not counted as
                // setpoint silence (the daemon's setpoints are read at the next tick).
                next += (late - next) / poll_ns * poll_ns + poll_ns;
            }
        }
        let now = monotonic_ns();
        ticks_since_setpoint += 1;
        let mut fresh = false;
        while let Ok(Some(sample)) = ports.setpoint.receive() {
            let sp = *sample.payload();
            if sp.abi_version != ABI_VERSION {
                continue;
            }
            if sp.sequence <= report.last_sequence {
                if !holding {
                    continue;
                }
                // Lower while holding: a restarted daemon, a new session.
                report.daemon_sessions += 1;
                report.last_sequence = 0;
            }
            if report.daemon_sessions == 0 {
                report.daemon_sessions = 1;
            }
            if report.last_sequence != 0 && sp.sequence != report.last_sequence + 1 {
                report.gaps += 1;
                report.skipped += sp.sequence - report.last_sequence - 1;
                prev_qdd = None;
            }
            if report.first_sequence == 0 {
                report.first_sequence = sp.sequence;
            }
            let s = JointSample { q_rad: sp.q_rad, qd_rad_s: sp.qd_rad_s, qdd_rad_s2: sp.qdd_rad_s2 };
            // Deadlines apart (the daemon stamps each setpoint with its cycle's deadline).
            let periods = (sp.time_ns.saturating_sub(last_received.time_ns) as f64 / wall_period_ns as f64)
                .round()
                .max(1.0) as u64;
            if limits.check_after(&s, prev_qdd.as_ref(), periods).is_err() {
                report.limit_violations += 1;
                violation_seen = true;
            }
            prev_qdd = (!standing).then_some(sp.qdd_rad_s2);
            report.received += 1;
            report.last_sequence = sp.sequence;
            last_received = sp;
            if cfg.record.is_some() {
                record_pending.push(sp);
            }
            if standing {
                report.ignored_setpoints += 1;
            } else {
                line.push_back(sp);
            }
            fresh = true;
            if let Some(Fault::Crash { at_sequence }) = cfg.fault
                && sp.sequence >= at_sequence
            {
                std::process::exit(86);
            }
        }
        if fresh {
            last_setpoint_ns = now;
            ticks_since_setpoint = 0;
            holding = false;
            while line.len() > cfg.lag_cycles + 1 {
                line.pop_front();
            }
            if line.len() == cfg.lag_cycles + 1 {
                let sp = line[0];
                measured = JointSample { q_rad: sp.q_rad, qd_rad_s: sp.qd_rad_s, qdd_rad_s2: sp.qdd_rad_s2 };
                applied_seq = sp.sequence;
            }
        } else if report.received > 0 && !holding {
            let stale = if cfg.spin {
                now.saturating_sub(last_setpoint_ns) > stale_ns
            } else {
                ticks_since_setpoint >= stale_ticks
            };
            if stale {
                // Stale setpoints: hold where the robot is. The next setpoint's jerk is
                // not defined against one from before the hold.
                holding = true;
                report.stale_holds += 1;
                report.hold_after_periods = if cfg.spin {
                    now.saturating_sub(last_setpoint_ns) as f64 / nominal_period_ns
                } else {
                    // Stale time is nominal periods of wall-clock time, whatever the speed-up.
                    (ticks_since_setpoint * poll_ns) as f64 / nominal_period_ns
                };
                report.hold_offset_rad = (0..N_JOINTS)
                    .map(|i| (measured.q_rad[i] - last_received.q_rad[i]).abs())
                    .fold(0.0, f64::max);
                measured.qd_rad_s = [0.0; N_JOINTS];
                measured.qdd_rad_s2 = [0.0; N_JOINTS];
                line.clear();
                prev_qdd = None;
            }
        }
        if let Some(idle) = cfg.exit_after_idle_s
            && report.received > 0
            && now.saturating_sub(last_setpoint_ns) as f64 > idle * 1e9
        {
            break;
        }
        if !fresh && now.saturating_sub(last_state_ns) < wall_period_ns {
            continue;
        }
        last_state_ns = now;
        // A state is due: is a fault on?
        if let Some(f) = cfg.fault
            && !fault_on
            && report.last_sequence >= f.at()
        {
            fault_on = true;
            report.fault_began_after_setpoint = report.last_sequence;
            if let Fault::Backwards { .. } = f {
                st.sequence = 0;
            }
        }
        let fault = cfg.fault.filter(|_| fault_on && !fault_over);
        if fault.is_some() {
            fault_periods += 1;
            if fault.and_then(|f| f.periods()).is_some_and(|p| fault_periods > p) {
                fault_over = true;
            }
        }
        let fault = cfg.fault.filter(|_| fault_on && !fault_over);
        let stands = matches!(fault, Some(Fault::DrivesOff { .. } | Fault::RobotFault { .. }));
        if stands && !standing {
            // Brakes: it stands where it is (at once, for a mock) and forgets what was in flight.
            line.clear();
            ahead = None;
            prev_qdd = None;
            measured.qd_rad_s = [0.0; N_JOINTS];
            measured.qdd_rad_s2 = [0.0; N_JOINTS];
            report.disabled_at_q_rad = measured.q_rad;
        }
        standing = stands;
        if matches!(fault, Some(Fault::Silence { .. })) {
            continue;
        }
        let computed = !matches!(fault, Some(Fault::Freeze { .. }));
        if computed {
            let (q, qd, qdd) = (jv(&measured.q_rad), jv(&measured.qd_rad_s), jv(&measured.qdd_rad_s2));
            // τ and the F/T reading from one Newton–Euler pass (or the one computed ahead).
            let tw = match ahead.take() {
                Some((sample, tw)) if sample == measured => tw,
                _ => dynamics.torques_and_wrench(&q, &qd, &qdd),
            };
            let (tau, w) = (tw.torques.total_nm, tw.wrench);
            let mut wrench =
                [w.force_n.x, w.force_n.y, w.force_n.z, w.torque_nm.x, w.torque_nm.y, w.torque_nm.z];
            for (k, v) in wrench.iter_mut().enumerate() {
                *v += cfg.bias[k] + cfg.noise_sigma[k / 3] * next_noise[k];
            }
            st.sequence += 1;
            st.time_ns = now;
            st.last_setpoint_sequence = applied_seq;
            st.q_rad = measured.q_rad;
            st.qd_rad_s = measured.qd_rad_s;
            st.tau_nm = core::array::from_fn(|i| tau[i]);
            st.wrench_sensor = wrench;
            st.status_flags = state_flags::ENABLED
                | state_flags::FT_VALID
                | if holding { state_flags::HOLDING_STALE } else { 0 }
                | if violation_seen { state_flags::LIMIT_VIOLATION_SEEN } else { 0 };
            match fault {
                Some(Fault::FtExcursion { offset_n, .. }) => st.wrench_sensor[0] += offset_n,
                Some(Fault::Nan { .. }) => st.q_rad[0] = f64::NAN,
                Some(Fault::DrivesOff { .. }) => st.status_flags &= !state_flags::ENABLED,
                Some(Fault::RobotFault { .. }) => st.status_flags |= state_flags::FAULT,
                _ => {}
            }
            report.disabled_states += u64::from(standing);
        }
        if ports.state.send_copy(st).is_ok() {
            report.states_sent += 1;
        }
        // Bookkeeping that does not change the state just published.
        if computed {
            if matches!(fault, Some(Fault::FtExcursion { .. } | Fault::Nan { .. } | Fault::Backwards { .. }))
            {
                report.faulty_states += 1;
            }
            // The next state's noise, exactly as if drawn when that state is due.
            next_noise = noise.gauss6();
            // The sample measured after the next setpoint arrives (lag >= 1).
            if cfg.lag_cycles >= 1 && line.len() == cfg.lag_cycles + 1 {
                let sp = line[1];
                let next = JointSample { q_rad: sp.q_rad, qd_rad_s: sp.qd_rad_s, qdd_rad_s2: sp.qdd_rad_s2 };
                let tw =
                    dynamics.torques_and_wrench(&jv(&next.q_rad), &jv(&next.qd_rad_s), &jv(&next.qdd_rad_s2));
                ahead = Some((next, tw));
            }
        }
        recorded.append(&mut record_pending);
    }
    recorded.append(&mut record_pending);
    if let Some(path) = &cfg.record {
        write_record(path, &recorded)?;
    }
    Ok(report)
}

/// Columns: sequence, time_ns, mode, q1..q6 (rad), qd1..qd6 (rad/s), qdd1..qdd6 (rad/s²).
fn write_record(path: &std::path::Path, rows: &[Setpoint]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    for r in rows {
        write!(w, "{},{},{}", r.sequence, r.time_ns, r.mode)?;
        for v in r.q_rad.iter().chain(&r.qd_rad_s).chain(&r.qdd_rad_s2) {
            write!(w, ",{v:e}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// Reads a record written by the mock back (for tests and tools).
pub fn read_record(path: &std::path::Path) -> std::io::Result<Vec<Setpoint>> {
    let text = std::fs::read_to_string(path)?;
    let bad = |l: usize| {
        std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{}: line {l}", path.display()))
    };
    text.lines()
        .enumerate()
        .map(|(l, line)| {
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 3 + 3 * N_JOINTS {
                return Err(bad(l + 1));
            }
            let num = |i: usize| f[i].parse::<f64>().map_err(|_| bad(l + 1));
            let mut sp = Setpoint::zeroed();
            sp.sequence = f[0].parse().map_err(|_| bad(l + 1))?;
            sp.time_ns = f[1].parse().map_err(|_| bad(l + 1))?;
            sp.mode = f[2].parse().map_err(|_| bad(l + 1))?;
            for i in 0..N_JOINTS {
                sp.q_rad[i] = num(3 + i)?;
                sp.qd_rad_s[i] = num(3 + N_JOINTS + i)?;
                sp.qdd_rad_s2[i] = num(3 + 2 * N_JOINTS + i)?;
            }
            Ok(sp)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_round_trips_bit_exact() {
        let mut a = Setpoint::zeroed();
        a.sequence = 42;
        a.time_ns = 123_456_789;
        a.mode = 2;
        for i in 0..N_JOINTS {
            a.q_rad[i] = 0.1 + i as f64 / 3.0;
            a.qd_rad_s[i] = -1e-17 * i as f64;
            a.qdd_rad_s2[i] = f64::MAX / (i + 1) as f64;
        }
        let path = std::env::temp_dir().join(format!("orbitrig-record-{}.csv", std::process::id()));
        write_record(&path, &[a, a]).unwrap();
        let back = read_record(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!(back, vec![a, a]);
    }

    /// Drawing a state's six values ahead keeps the per-seed sequence: `gauss6` yields the
    /// same numbers, in the same order, as six `gauss` calls did when the state was due.
    #[test]
    fn noise_drawn_ahead_is_the_same_sequence() {
        let (mut ahead, mut due) = (Noise(7), Noise(7));
        for _ in 0..1000 {
            let six = ahead.gauss6();
            for v in six {
                assert_eq!(v.to_bits(), due.gauss().to_bits());
            }
        }
    }

    /// The noise is standard normal: mean ≈ 0, variance ≈ 1, within 5 standard errors.
    #[test]
    fn noise_is_standard_normal() {
        let mut n = Noise(7);
        let k = 200_000;
        let xs: Vec<f64> = (0..k).map(|_| n.gauss()).collect();
        let mean = xs.iter().sum::<f64>() / k as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
        let se = 1.0 / (k as f64).sqrt();
        assert!(mean.abs() < 5.0 * se, "mean {mean}");
        // Var of the sample variance of a normal: 2/(k-1).
        assert!((var - 1.0).abs() < 5.0 * (2.0 / (k - 1) as f64).sqrt(), "variance {var}");
    }
}
