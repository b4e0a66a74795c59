//! The bridge process: the RSI loop (the KRC is the clock: one reply per datagram, then
//! one state to the daemon), the Net F/T client thread, and the logger thread.
//!
//! Per datagram, in this order: check the sender, parse, check the session; take the
//! daemon's new setpoints into the jitter buffer; play them back at the time the
//! correction applies, `setpoint_delay_ms` behind (`playout`); choose the correction (or
//! hold it); format and send the reply to the datagram's source address and
//! port; measure the reply latency; publish the state. Nothing on this path allocates (the
//! iceoryx2 `send` aside, see `ipc/README.md`), locks or writes a log line.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hdrhistogram::Histogram;
use orbitrig_ipc::{BridgePorts, ServiceNames, State, state_flags};
use serde::Serialize;

use super::config::{KukaConfig, NetFtConfig, Tare as TarePolicy};
use super::events::{self, Event, LatencySummary, Log, Rejection};
use super::follow::{Bounds, Follower, Mode};
use super::ft_shared::{FtSample, FtShared};
use super::playout::Playout;
use super::rsi_xml::{SEN_CAPACITY, format_sen, parse_rob};
use super::session::{Foreign, Session};
use super::setpoints::Setpoints;
use super::tare::Tare;
use crate::model::dynamics::ft_sensor::wrench_from_joints;
use crate::model::robot::{JointVector, N_JOINTS};
use crate::rt::monotonic_ns;

/// How to run (the file plus the command line's overrides).
#[derive(Debug, Clone)]
pub struct KukaOptions {
    /// The validated bridge file.
    pub config: KukaConfig,
    /// Listen here instead of the file's `rsi.listen`.
    pub rsi_listen: Option<SocketAddr>,
    /// The sensor here instead of the file's `netft.address`.
    pub netft: Option<SocketAddr>,
    /// No F/T sensor: FT_VALID stays cleared.
    pub no_netft: bool,
    /// Wall-clock speed-up of daemon and KRC (tests and demos; 1 on a rig).
    pub speed: f64,
}

/// What the bridge saw; printed as one JSON line at exit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct KukaReport {
    /// Datagrams received on the RSI port.
    pub datagrams: u64,
    /// Replies sent.
    pub replies: u64,
    /// RSI datagrams rejected (malformed, foreign IPOC, wrong Type, unexpected sender).
    pub rsi_rejected: u64,
    /// Of those, from the KRC's own address (each sets FAULT).
    pub rsi_rejected_from_krc: u64,
    /// F/T datagrams rejected.
    pub ft_rejected: u64,
    /// RSI sessions.
    pub sessions: u64,
    /// Corrections refused (FAULT).
    pub refused: u64,
    /// Holds on stale setpoints.
    pub stale_holds: u64,
    /// Late packets the KRC counted (`<Delay>`), summed over sessions.
    pub peer_late_packets: u64,
    /// Replies later than the RSI cycle (datagram in → reply out).
    pub late_replies: u64,
    /// KRC datagrams left unanswered because a newer one was already queued (the bridge was
    /// descheduled for more than a cycle; the KRC counts each as a late packet).
    pub superseded: u64,
    /// Reply latency percentiles (µs).
    pub latency_p50_us: f64,
    /// 99th percentile.
    pub latency_p99_us: f64,
    /// 99.9th percentile.
    pub latency_p999_us: f64,
    /// Largest.
    pub latency_max_us: f64,
    /// Setpoints received.
    pub setpoints: u64,
    /// Received setpoints that broke a joint limit (with the slack).
    pub limit_violations: u64,
    /// States published.
    pub states: u64,
    /// Times the F/T reading became invalid.
    pub ft_invalid_events: u64,
    /// Tares done.
    pub tares: u64,
    /// Log events dropped (logger behind).
    pub log_dropped: u64,
}

/// Why the bridge could not run.
#[derive(Debug, thiserror::Error)]
pub enum KukaError {
    /// Transport.
    #[error("iceoryx2: {0}")]
    Ipc(#[from] orbitrig_ipc::IpcError),
    /// Another bridge holds the prefix.
    #[error("bridge instance lock: {0}")]
    Lock(#[from] orbitrig_ipc::InstanceError),
    /// A socket could not be opened.
    #[error("{what} {addr}: {cause}")]
    Socket {
        /// Which socket.
        what: &'static str,
        /// Its address.
        addr: SocketAddr,
        /// The OS error.
        cause: std::io::Error,
    },
    /// A bad option.
    #[error("{0}")]
    Option(String),
}

const RX_CAPACITY: usize = 2048;
/// Setpoints further apart are not interpolated across (s): the daemon catches up on
/// overruns of up to `runtime::servo::MAX_CATCH_UP_S`, so wider gaps mean it slipped or
/// paused sending.
const MAX_INTERPOLATION_GAP_S: f64 = 0.025;
/// IPO cycles of motion one correction may advance the playback by.
const MAX_REJOIN_CYCLES: u64 = 2;
/// ASPos against start + AK: the documents' decimals (RSI's Precision, 4 by default, and
/// our 6) apart.
const ASPOS_TOL_DEG: f64 = 1e-3;

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 10_000_000_000, 3).expect("static bounds")
}

fn summary(h: &Histogram<u64>, late: u64) -> LatencySummary {
    let us = |ns: u64| ns as f64 / 1e3;
    LatencySummary {
        count: h.len(),
        p50_us: us(h.value_at_quantile(0.5)),
        p99_us: us(h.value_at_quantile(0.99)),
        p999_us: us(h.value_at_quantile(0.999)),
        max_us: us(h.max()),
        late,
    }
}

fn bind(what: &'static str, addr: SocketAddr) -> Result<UdpSocket, KukaError> {
    UdpSocket::bind(addr).map_err(|cause| KukaError::Socket { what, addr, cause })
}

fn netft_thread(
    cfg: NetFtConfig,
    shared: Arc<FtShared>,
    stop: Arc<AtomicBool>,
    log: Log,
) -> Result<std::thread::JoinHandle<()>, KukaError> {
    let any: SocketAddr = if cfg.address.is_ipv4() {
        "0.0.0.0:0".parse().expect("addr")
    } else {
        "[::]:0".parse().expect("addr")
    };
    let socket = bind("Net F/T client socket", any)?;
    std::thread::Builder::new()
        .name("netft".into())
        .spawn(move || super::netft::run_client(&cfg, &socket, &shared, &stop, |e| log.send(Event::Ft(e))))
        .map_err(|e| KukaError::Option(format!("cannot start the Net F/T thread: {e}")))
}

/// Runs the bridge until `shutdown` (then holds the correction until the KRC stops sending
/// or 1 s passes). `tare` requests a tare when set (SIGUSR1); it is cleared when taken.
pub fn run(
    opts: &KukaOptions,
    shutdown: &AtomicBool,
    tare_request: &AtomicBool,
) -> Result<KukaReport, KukaError> {
    let cfg = &opts.config;
    if !(opts.speed.is_finite() && opts.speed > 0.0) {
        return Err(KukaError::Option(format!("--speed must be > 0 ({})", opts.speed)));
    }
    let rsi = &cfg.rsi;
    let wall_cycle_ns = ((rsi.cycle_s / opts.speed) * 1e9).round().max(1.0) as u64;
    let listen = opts.rsi_listen.unwrap_or(rsi.listen);

    let (log, log_rx, log_dropped) = events::channel();
    let logger = std::thread::Builder::new()
        .name("log".into())
        .spawn(move || events::logger(log_rx))
        .map_err(|e| KukaError::Option(format!("cannot start the logger: {e}")))?;

    let _lock = orbitrig_ipc::InstanceLock::acquire(&cfg.service_prefix, "bridge")?;
    let names = ServiceNames::new(&cfg.service_prefix)?;
    let (node, _) = orbitrig_ipc::ports::node(&format!("orbitrig-bridge-kuka-{}", std::process::id()))?;
    let ports = BridgePorts::open(&node, &names)?;

    let ft_cfg = if opts.no_netft {
        None
    } else {
        cfg.netft.clone().map(|mut n| {
            if let Some(a) = opts.netft {
                n.address = a;
            }
            n
        })
    };
    let ft_shared = Arc::new(FtShared::default());
    let ft_stop = Arc::new(AtomicBool::new(false));
    let ft_thread = match &ft_cfg {
        Some(n) => Some(netft_thread(n.clone(), ft_shared.clone(), ft_stop.clone(), log.clone())?),
        None => None,
    };
    let mut tare = ft_cfg.as_ref().map(|n| Tare::new(n.tare_records, n.tare == TarePolicy::Startup));
    let tare_speed = ft_cfg.as_ref().map_or(0.0, |n| n.tare_max_speed_rad_s);
    if tare.as_ref().is_some_and(Tare::pending) {
        log.send(Event::TareWaiting);
    }

    // The RSI port is bound last, when everything else is ready: a KRC switching RSI on
    // earlier finds no listener (its datagrams are dropped, counted as late by the KRC) rather
    // than a backlog answered too late.
    let socket = bind("RSI listen socket", listen)?;
    socket
        .set_read_timeout(Some(Duration::from_nanos(wall_cycle_ns)))
        .map_err(|cause| KukaError::Socket { what: "RSI listen socket", addr: listen, cause })?;
    let local = socket.local_addr().unwrap_or(listen);

    if cfg.fifo_priority > 0
        && let Err(e) = crate::rt::fifo(cfg.fifo_priority)
    {
        tracing::warn!(
            "SCHED_FIFO {} refused ({e}): the RSI loop runs at normal priority",
            cfg.fifo_priority
        );
    }
    tracing::info!(
        listen = %local,
        sen_type = %rsi.sen_type,
        cycle_ms = rsi.cycle_s * 1e3,
        prefix = %cfg.service_prefix,
        netft = %ft_cfg.as_ref().map_or("off".to_string(), |n| n.address.to_string()),
        "orbitrig-bridge-kuka: waiting for the KRC"
    );

    let robot = &cfg.robot;
    let bounds = Bounds::new(
        &robot.limits,
        rsi.range_margin_deg,
        rsi.max_step_deg,
        rsi.stale_cycles,
        rsi.fault_clear_cycles,
    );
    let mut session = Session::new(
        rsi.krc_address,
        rsi.max_ipoc_jump_cycles,
        rsi.krc_silence_cycles,
        (rsi.session_end_s / opts.speed * 1e9) as u64,
        rsi.cycle_s,
        wall_cycle_ns,
        rsi.velocity_filter_s,
        robot.axis_map,
    );
    let mut follower: Option<Follower> = None;
    let stale_ns = rsi.stale_cycles as u64 * wall_cycle_ns;
    let lead_ns = (rsi.apply_lead_cycles * wall_cycle_ns as f64) as u64;
    let mut sps = Setpoints::new(opts.speed);
    let mut playout = Playout::new((rsi.setpoint_delay_s / opts.speed * 1e9) as u64);
    // Setpoints further apart than this (a daemon that slipped or sent nothing for a while)
    // are not interpolated across.
    let max_gap_ns = (MAX_INTERPOLATION_GAP_S / opts.speed * 1e9) as u64;
    let mut report = KukaReport::default();
    let mut total = histogram();
    let mut period = histogram();
    let mut period_late = 0u64;
    let report_ns = (rsi.latency_report_s * 1e9) as u64;
    let mut next_report = monotonic_ns() + report_ns;
    let mut rx = [0u8; RX_CAPACITY];
    let mut tx = [0u8; SEN_CAPACITY];
    let mut st = State::zeroed();
    let mut answered_in_session = 0u64;
    let mut last_state_ns = 0u64;
    let mut last_peer_late = 0u64;
    let mut shutdown_deadline: Option<u64> = None;
    let mut behind = false;
    let zero = JointVector::zeros();

    loop {
        let now = monotonic_ns();
        if shutdown.load(Ordering::Relaxed) && shutdown_deadline.is_none() {
            shutdown_deadline = Some(now + 1_000_000_000);
            log.send(Event::ShuttingDown);
        }
        if let Some(end) = shutdown_deadline
            && (now >= end || !session.live())
        {
            break;
        }
        if tare_request.swap(false, Ordering::SeqCst)
            && let Some(t) = tare.as_mut()
        {
            t.request();
            log.send(Event::TareWaiting);
        }
        let got = socket.recv_from(&mut rx);
        let t_in = monotonic_ns();
        // The daemon's setpoints, drained on every wake-up.
        while let Ok(Some(sample)) = ports.setpoint.receive() {
            sps.take(sample.payload(), t_in, stale_ns, &cfg.robot.limits);
        }
        let (n, from) = match got {
            Ok(x) => x,
            Err(_) => {
                // No datagram this cycle: has the KRC gone? (The correction state is kept
                // while the session may resume: see `Session`.)
                if session.check_silence(t_in) {
                    log.send(Event::SessionEnded { answered: answered_in_session });
                    answered_in_session = 0;
                }
                if session.has_measurement() && t_in.saturating_sub(last_state_ns) >= wall_cycle_ns {
                    // Still a state every cycle: the daemon hears the bridge is alive and what
                    // it knows — the last measurement, and while the session lasts its flags;
                    // after it, not enabled. A KRC gone silent thus reads as disabled in the
                    // daemon, never as a stale bridge.
                    last_state_ns = t_in;
                    publish(
                        &ports,
                        &mut st,
                        &mut report,
                        t_in,
                        &session,
                        follower.as_ref(),
                        &ft_shared,
                        tare.as_ref(),
                        shutdown_deadline.is_none(),
                        &sps,
                    );
                }
                continue;
            }
        };
        report.datagrams += 1;
        let reject = |report: &mut KukaReport, why: Rejection, from_krc: bool| {
            report.rsi_rejected += 1;
            if from_krc {
                report.rsi_rejected_from_krc += 1;
            }
            log.send(Event::Rejected(why, from, from_krc));
        };
        if n == rx.len() {
            reject(&mut report, Rejection::Oversized, session.live() && session.sender_ok(&from));
            continue;
        }
        if !session.sender_ok(&from) {
            reject(&mut report, Rejection::Foreign(Foreign::Sender), false);
            continue;
        }
        if super::os::queued_sender(&socket) == Some(from.ip()) {
            // The KRC's next datagram is already queued (the bridge was descheduled): this
            // one's cycle is over, answer the newest instead.
            report.superseded += 1;
            if !behind {
                behind = true;
                log.send(Event::Superseded(report.superseded));
            }
            continue;
        }
        behind = false;
        // A configured KRC address is the KRC's even between sessions.
        let from_krc = session.live() || rsi.krc_address.is_some();
        let frame = match parse_rob(&rx[..n], &rsi.rob_type) {
            Ok(f) => f,
            Err(e) => {
                reject(&mut report, Rejection::Malformed(e), from_krc);
                if from_krc && let Some(f) = follower.as_mut() {
                    f.protocol_fault();
                }
                continue;
            }
        };
        // In a session that resumes, the KRC still commands start + the AK it last applied.
        let held_start =
            |aspos: &[f64; N_JOINTS]| follower.as_ref().is_some_and(|f| f.holds_at(aspos, ASPOS_TOL_DEG));
        let accepted = match session.accept(&frame, &from, t_in, held_start) {
            Ok(a) => a,
            Err(why) => {
                reject(&mut report, Rejection::Foreign(why), why == Foreign::Ipoc);
                if why == Foreign::Ipoc
                    && let Some(f) = follower.as_mut()
                {
                    f.protocol_fault();
                }
                continue;
            }
        };
        if accepted.new_session || follower.is_none() {
            follower = Some(Follower::new(bounds, robot.axis_map, frame.aspos_deg));
            answered_in_session = 0;
            log.send(Event::SessionStarted(from, frame.aspos_deg));
        } else if accepted.resumed_after_ns > 0 {
            log.send(Event::SessionResumed { silent_ns: accepted.resumed_after_ns });
        }
        let f = follower.as_mut().expect("a session has a follower");
        if shutdown_deadline.is_none() {
            let t_apply = t_in + lead_ns;
            let data_end = sps.buffer.newest().map(|n| n.time_ns + sps.buffer.period_ns());
            // The KRC's cycles since the last datagram, but at most MAX_REJOIN_CYCLES: in
            // a cycle it got no reply for, the KRC held the last correction (the robot
            // stood); the motion rejoins the plan's timeline at once after a short miss (at
            // most twice the plan's speed for a cycle, inside `max_step_deg`), and by the
            // playback's catch-up after a longer one.
            let advance = session.ipo_cycles().min(MAX_REJOIN_CYCLES) * wall_cycle_ns;
            let tau = playout.tau(t_apply, advance, f.mode() == Mode::Following, data_end);
            let target = sps.buffer.at(tau, max_gap_ns);
            let fresh = std::mem::take(&mut sps.fresh);
            if let Some(change) = f.cycle(target, fresh) {
                match change {
                    super::follow::Change::Refused(_) => report.refused += 1,
                    super::follow::Change::StaleHold => report.stale_holds += 1,
                    _ => {}
                }
                log.send(Event::Follow(change));
            }
        }
        // The reply: the correction (new or held) and the IPOC verbatim, to the sender.
        match format_sen(&mut tx, &rsi.sen_type, f.ak_deg(), frame.ipoc_text()) {
            Ok(len) => match socket.send_to(&tx[..len], from) {
                Ok(_) => {
                    report.replies += 1;
                    answered_in_session += 1;
                }
                Err(e) => log.send(Event::SendFailed(e.kind())),
            },
            Err(_) => log.send(Event::FormatFailed),
        }
        let t_out = monotonic_ns();
        let latency = t_out.saturating_sub(t_in).max(1);
        let _ = total.record(latency);
        let _ = period.record(latency);
        if latency > wall_cycle_ns {
            report.late_replies += 1;
            period_late += 1;
        }
        // Then the state for the daemon, off the reply's path.
        let ft = ft_shared.read();
        if let Some(t) = tare.as_mut() {
            let at_rest = session.qd_rad_s().iter().all(|v| v.abs() < tare_speed);
            let q = JointVector::from_column_slice(session.q_rad());
            if let Some(offset) = t.step(&ft, at_rest, || {
                let w = wrench_from_joints(robot, &q, &zero, &zero);
                [w.force_n.x, w.force_n.y, w.force_n.z, w.torque_nm.x, w.torque_nm.y, w.torque_nm.z]
            }) {
                report.tares += 1;
                log.send(Event::Tared(offset));
            }
        }
        let following = shutdown_deadline.is_none();
        last_state_ns = t_in;
        publish(
            &ports,
            &mut st,
            &mut report,
            t_in,
            &session,
            Some(f),
            &ft_shared,
            tare.as_ref(),
            following,
            &sps,
        );
        let late = session.peer_late_packets();
        if late > last_peer_late {
            last_peer_late = late;
            log.send(Event::PeerLate(late));
        }
        if report_ns > 0 && t_out >= next_report {
            next_report = t_out + report_ns;
            log.send(Event::Latency(summary(&period, period_late)));
            period.reset();
            period_late = 0;
        }
        let _ = f.mode();
    }

    ft_stop.store(true, Ordering::SeqCst);
    if let Some(t) = ft_thread {
        let _ = t.join();
    }
    let s = summary(&total, report.late_replies);
    log.send(Event::Latency(s));
    report.latency_p50_us = s.p50_us;
    report.latency_p99_us = s.p99_us;
    report.latency_p999_us = s.p999_us;
    report.latency_max_us = s.max_us;
    report.sessions = session.sessions();
    report.peer_late_packets = session.peer_late_packets();
    report.setpoints = sps.received;
    report.limit_violations = sps.violations;
    report.ft_rejected = ft_shared.rejected.load(Ordering::Relaxed);
    report.ft_invalid_events = ft_shared.invalid_events.load(Ordering::Relaxed);
    drop(log);
    let _ = logger.join();
    report.log_dropped = log_dropped.load(Ordering::Relaxed);
    Ok(report)
}

/// Publishes one state: q and q̇ from AIPos, the setpoint behind the last correction, the
/// flags, the (tared) F/T reading and the counters. With a valid reading older than the
/// last AIPos, the state is of the reading's instant (`time_ns`), q interpolated there.
fn publish(
    ports: &BridgePorts,
    st: &mut State,
    report: &mut KukaReport,
    now_ns: u64,
    session: &Session,
    follower: Option<&Follower>,
    ft_shared: &FtShared,
    tare: Option<&Tare>,
    following: bool,
    sps: &Setpoints,
) {
    let ft: FtSample = ft_shared.read();
    let ft_ok = ft.valid && tare.is_some_and(Tare::ready) && ft.wrench.iter().all(|x| x.is_finite());
    let mut flags = match follower {
        Some(f) if session.live() => {
            let fl = f.flags();
            if following { fl } else { fl & !state_flags::ENABLED }
        }
        _ => 0,
    };
    if ft_ok {
        flags |= state_flags::FT_VALID;
    }
    if sps.violations > 0 {
        flags |= state_flags::LIMIT_VIOLATION_SEEN;
    }
    // One instant for q and the wrench: the reading's, with q between the last two AIPos
    // (a record is up to a record period older than the datagram that triggers the state).
    let measured_ns = if ft_ok && ft.received_ns < session.last_rx_ns() { ft.received_ns } else { now_ns };
    st.sequence += 1;
    st.time_ns = measured_ns.min(now_ns);
    st.status_flags = flags;
    st.last_setpoint_sequence = follower.map_or(st.last_setpoint_sequence, Follower::ak_sequence);
    st.q_rad = if measured_ns < now_ns { session.q_rad_at(measured_ns) } else { *session.q_rad() };
    st.qd_rad_s = if session.live() { *session.qd_rad_s() } else { [0.0; N_JOINTS] };
    // RSI as configured sends no joint torques.
    st.tau_nm = [0.0; N_JOINTS];
    st.wrench_sensor = match (ft_ok, tare) {
        (true, Some(t)) => t.apply(&ft.wrench),
        _ => [0.0; 6],
    };
    st.peer_late_packets = session.peer_late_packets();
    st.rejected_inputs = report.rsi_rejected + ft_shared.rejected.load(Ordering::Relaxed);
    st.ft_invalid_events = ft_shared.invalid_events.load(Ordering::Relaxed);
    if ports.state.send_copy(*st).is_ok() {
        report.states += 1;
    }
}

impl Mode {
    /// Lower-case name for logs.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Following => "following",
            Mode::NoSetpoint => "waiting for setpoints",
            Mode::Stale => "holding (stale setpoints)",
            Mode::Unsynced => "holding (not re-synced)",
            Mode::Fault => "fault",
        }
    }
}
