//! A KR C4 with KUKA.RobotSensorInterface, simulated: the controller is the clock.
//!
//! Every IPO cycle (4 ms with IPO_FAST, 12 ms with IPO) the simulator sends one `<Rob>`
//! document from its own ephemeral port to the sensor (the bridge) and waits until the
//! cycle ends for the `<Sen>` reply with the same IPOC. A reply with a foreign `Type`, a
//! foreign IPOC, malformed XML or from an unexpected address is rejected and counted; a
//! cycle without an accepted reply is a late packet: the last correction is held (the
//! receive elements' `HOLDON`), `Delay D` counts it, and after `max_late_packets`
//! consecutive late packets (or in total, [`KrcConfig::late_limit_total`]) RSI stops with
//! a timeout (the Ethernet object's `Timeout`).
//!
//! `AK` is the absolute axis correction against the position where RSI was switched on
//! (`RSI_ON(#ABSOLUTE)` with the KRL program holding its programmed point): the commanded
//! position `ASPos` = start + AK. The drives follow it speed-limited with a lag
//! ([`Drives`]); `AIPos` is what they reach. A correction beyond the `AXISCORRMON` bound
//! or a commanded position past a software limit switch stops RSI, as the KRC does.
//!
//! A reply is judged when the cycle ends: whatever is queued on the socket at that moment
//! counts as received in time, so a simulator that wakes a little late (the host stealing
//! its CPU) does not blame the bridge for it. A reply queued after that is late, even if
//! it was sent before the next cycle's document.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::Serialize;
use thiserror::Error;

use super::drives::Drives;
use super::motion_feed::{FLAG_RSI_ACTIVE, MotionSample};
use super::robot_axes::RobotAxes;
use super::rsi_doc::{RobState, SenError, parse_sen, write_rob};

/// KUKA's HOME position {A1 0, A2 −90, A3 90, A4 0, A5 0, A6 0} (deg).
pub const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];

/// Settings of the simulated controller.
#[derive(Debug, Clone)]
pub struct KrcConfig {
    /// Where the sensor (bridge) listens: the Ethernet config's IP_NUMBER and PORT.
    pub sensor: SocketAddr,
    /// Local address to send from (port 0: ephemeral, like the KRC).
    pub bind: SocketAddr,
    /// IPO cycle (ms): 4 (IPO_FAST) or 12 (IPO); any whole number of ms is accepted.
    pub cycle_ms: u64,
    /// SENTYPE the reply's `Type` must carry.
    pub sentype: String,
    /// Axis positions where RSI is switched on (deg).
    pub start_deg: [f64; 6],
    /// Maximum axis speeds (deg/s).
    pub speed_deg_s: [f64; 6],
    /// IPO cycles the measured position trails the speed-limited setpoint.
    pub lag_cycles: usize,
    /// Consecutive late packets that stop RSI (the Ethernet object's `Timeout`).
    pub max_late_packets: u32,
    /// Count every late packet since RSI_ON against `max_late_packets`, not only a run of
    /// consecutive ones (KUKA's manual words the limit as late packets in total; which one
    /// a given RSI version applies is for the commissioning to find out).
    pub late_limit_total: bool,
    /// `AXISCORRMON`: |AK_i| beyond this stops RSI (deg); `None` = not monitored.
    pub corr_max_deg: Option<[f64; 6]>,
    /// Software limit switches per axis (deg); `None` = not checked.
    pub axis_range_deg: Option<[(f64, f64); 6]>,
    /// IPOC of the first cycle.
    pub ipoc_start: u64,
    /// Digits after the decimal point in the document (the `Precision` parameter).
    pub decimals: usize,
    /// Stop after this many cycles.
    pub cycles: Option<u64>,
    /// Stop after this much time.
    pub duration: Option<Duration>,
    /// Drives off (E-stop: RSI stops sending) this long after start.
    pub drives_off_at: Option<Duration>,
    /// Drives on again this long after they went off; RSI restarts at the current position.
    pub drives_on_after: Option<Duration>,
    /// Where to send the motion feed each cycle.
    pub motion_feed: Option<SocketAddr>,
    /// Model for `RIst` (zeros without one).
    pub robot: Option<RobotAxes>,
}

/// Why the simulated controller stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The requested cycles or duration ran out.
    Completed,
    /// SIGINT / SIGTERM.
    Signal,
    /// `max_late_packets` consecutive late packets.
    RsiTimeout,
    /// A correction beyond `AXISCORRMON`'s bound.
    CorrectionLimit,
    /// A commanded position past a software limit switch.
    SoftwareLimit,
}

impl StopReason {
    /// Whether the controller stopped with an error.
    pub fn is_error(self) -> bool {
        !matches!(self, Self::Completed | Self::Signal)
    }
}

/// What the simulated controller counted (printed as JSON at exit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KrcSummary {
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// The controller's message for it.
    pub message: String,
    /// IPO cycle (ms).
    pub cycle_ms: u64,
    /// IPO cycles run (including cycles with the drives off).
    pub cycles: u64,
    /// `<Rob>` datagrams sent.
    pub datagrams_sent: u64,
    /// Replies accepted in time.
    pub replies: u64,
    /// Cycles with RSI on but no accepted reply (late or missing).
    pub late_replies: u64,
    /// Longest run of consecutive late packets.
    pub max_consecutive_late: u64,
    /// Well-formed replies carrying an IPOC this RSI session never sent (not an echo).
    pub ipoc_mismatches: u64,
    /// Well-formed replies carrying the IPOC of an earlier cycle of this RSI session: echoes
    /// that arrived after their cycle ended (each such cycle is also a late packet).
    pub stale_ipoc_replies: u64,
    /// Late packets in cycles the simulator itself sent more than a quarter cycle late (its
    /// process was descheduled: the peer had less than the cycle to answer).
    pub late_after_sim_overrun: u64,
    /// Replies whose `Type` was not the SENTYPE.
    pub type_mismatches: u64,
    /// Replies that were not a readable `<Sen>` document.
    pub malformed_replies: u64,
    /// Datagrams from another address than the sensor's.
    pub foreign_datagrams: u64,
    /// Further replies with the cycle's IPOC after the first.
    pub duplicate_replies: u64,
    /// Datagrams received while RSI was off.
    pub replies_while_off: u64,
    /// Cycles in which some axis ran at its speed limit.
    pub speed_limited_cycles: u64,
    /// Times RSI was switched on (1 + restarts after drives off).
    pub rsi_starts: u64,
    /// Cycles with the drives off.
    pub drives_off_cycles: u64,
    /// Cycles the simulator itself started more than half a cycle late.
    pub sim_overruns: u64,
    /// IPOC of the first cycle.
    pub first_ipoc: u64,
    /// Last IPOC sent (0 if none).
    pub last_ipoc: u64,
    /// RSI start position of the last RSI start (deg).
    pub start_axes_deg: [f64; 6],
    /// Final `AK` (deg).
    pub final_ak_deg: [f64; 6],
    /// Final `ASPos` (deg).
    pub final_commanded_axes_deg: [f64; 6],
    /// Final `AIPos` (deg).
    pub final_actual_axes_deg: [f64; 6],
    /// Largest |ASPos − AIPos| of any axis (deg).
    pub max_following_error_deg: f64,
}

/// Socket errors of the simulator (protocol events are counted, not errors).
#[derive(Debug, Error)]
pub enum KrcError {
    /// Binding, sending or receiving failed.
    #[error("RSI socket: {0}")]
    Io(#[from] std::io::Error),
}

struct Rsi {
    /// IPOC of this RSI start's first cycle: a reply naming one from here to the current
    /// cycle's, on the IPOC grid, echoes a datagram of this session.
    first_ipoc: Option<u64>,
    start_deg: [f64; 6],
    ak_deg: [f64; 6],
    consecutive_late: u64,
    late_total: u64,
}

impl Rsi {
    fn on(at_deg: [f64; 6]) -> Self {
        Self { first_ipoc: None, start_deg: at_deg, ak_deg: [0.0; 6], consecutive_late: 0, late_total: 0 }
    }

    fn commanded_deg(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.start_deg[i] + self.ak_deg[i])
    }
}

/// Outcome of waiting for the cycle's reply.
#[derive(Default)]
struct Reply {
    ak_deg: Option<[f64; 6]>,
}

/// Runs the controller until the cycles or duration run out, `stop` is set, or RSI
/// stops with an error (reported in the summary's `stop_reason`).
pub fn run(cfg: &KrcConfig, stop: &AtomicBool) -> Result<KrcSummary, KrcError> {
    let socket = UdpSocket::bind(cfg.bind)?;
    socket.set_nonblocking(true)?;
    let feed = match cfg.motion_feed {
        Some(to) => Some((UdpSocket::bind(SocketAddr::new(cfg.bind.ip(), 0))?, to)),
        None => None,
    };
    let cycle = Duration::from_millis(cfg.cycle_ms.max(1));
    let cycle_s = cycle.as_secs_f64();
    let mut drives = Drives::new(cfg.start_deg, cfg.speed_deg_s, cycle_s, cfg.lag_cycles);
    let mut rsi = Some(Rsi::on(cfg.start_deg));
    let mut s = KrcSummary {
        stop_reason: StopReason::Completed,
        message: String::new(),
        cycle_ms: cfg.cycle_ms,
        cycles: 0,
        datagrams_sent: 0,
        replies: 0,
        late_replies: 0,
        max_consecutive_late: 0,
        ipoc_mismatches: 0,
        stale_ipoc_replies: 0,
        late_after_sim_overrun: 0,
        type_mismatches: 0,
        malformed_replies: 0,
        foreign_datagrams: 0,
        duplicate_replies: 0,
        replies_while_off: 0,
        speed_limited_cycles: 0,
        rsi_starts: 1,
        drives_off_cycles: 0,
        sim_overruns: 0,
        first_ipoc: cfg.ipoc_start,
        last_ipoc: 0,
        start_axes_deg: cfg.start_deg,
        final_ak_deg: [0.0; 6],
        final_commanded_axes_deg: cfg.start_deg,
        final_actual_axes_deg: cfg.start_deg,
        max_following_error_deg: 0.0,
    };
    let mut doc = String::with_capacity(512);
    let mut buf = [0u8; 2048];
    let t0 = Instant::now();
    // When the drives went off; whether they came back on (once only).
    let mut drives_off_since: Option<Duration> = None;
    let mut drives_back_on = false;
    let mut k: u64 = 0;
    loop {
        let tick = cycle * (k as u32);
        if stop.load(Ordering::SeqCst) {
            s.stop_reason = StopReason::Signal;
            s.message = "stopped by signal".into();
            break;
        }
        if cfg.cycles.is_some_and(|n| k >= n) || cfg.duration.is_some_and(|d| tick >= d) {
            s.message = format!("ran {k} cycles");
            break;
        }
        let cycle_start = t0 + tick;
        let now = Instant::now();
        if now > cycle_start + cycle / 2 {
            s.sim_overruns += 1;
        } else if now < cycle_start {
            std::thread::sleep(cycle_start - now);
        }
        let ipoc = cfg.ipoc_start + k * cfg.cycle_ms;
        // Drives off (E-stop) and on again: RSI stops sending; on restart the KRL program
        // switches RSI on where the robot now stands.
        if rsi.is_some() && drives_off_since.is_none() && cfg.drives_off_at.is_some_and(|t| tick >= t) {
            rsi = None;
            drives.brake();
            drives_off_since = Some(tick);
        }
        if let (None, Some(since), Some(after)) = (&rsi, drives_off_since, cfg.drives_on_after)
            && !drives_back_on
            && tick >= since + after
        {
            rsi = Some(Rsi::on(drives.actual_deg()));
            s.rsi_starts += 1;
            s.start_axes_deg = drives.actual_deg();
            drives_back_on = true;
        }
        let actual = drives.actual_deg();
        let mut sent_late = false;
        if let Some(r) = rsi.as_mut() {
            r.first_ipoc.get_or_insert(ipoc);
            let state = RobState {
                rist: cfg.robot.as_ref().map_or([0.0; 6], |m| m.rist(&actual)),
                aipos_deg: actual,
                aspos_deg: r.commanded_deg(),
                delay: r.late_total,
                ipoc,
            };
            write_rob(&mut doc, &state, cfg.decimals);
            match socket.send_to(doc.as_bytes(), cfg.sensor) {
                // A missing peer (an earlier ICMP port unreachable) or a full send buffer
                // loses this datagram, as the network would; the late count shows it.
                Ok(_) => {}
                Err(e) if matches!(e.kind(), ErrorKind::ConnectionRefused | ErrorKind::WouldBlock) => {}
                Err(e) => return Err(e.into()),
            }
            s.datagrams_sent += 1;
            s.last_ipoc = ipoc;
            sent_late = Instant::now() > cycle_start + cycle / 4;
        } else {
            s.drives_off_cycles += 1;
        }
        if let Some((feed_socket, to)) = &feed {
            let flags = if rsi.is_some() { FLAG_RSI_ACTIVE } else { 0 };
            let m = drives.motion();
            let sample = MotionSample {
                flags,
                ipoc,
                t_s: tick.as_secs_f64(),
                axes_deg: m.position_deg,
                velocity_deg_s: m.velocity_deg_s,
                acceleration_deg_s2: m.acceleration_deg_s2,
            };
            // The feed is best effort: a receiver that is not up yet is no error.
            let _ = feed_socket.send_to(&sample.encode(), to);
        }
        let since = rsi.as_ref().and_then(|r| r.first_ipoc);
        let reply = wait_reply(&socket, cfg, ipoc, since, cycle_start + cycle, &mut buf, &mut s)?;
        k += 1;
        s.cycles = k;
        if let Some(r) = rsi.as_mut() {
            match reply.ak_deg {
                Some(ak) => {
                    s.replies += 1;
                    r.consecutive_late = 0;
                    r.ak_deg = ak;
                }
                None => {
                    s.late_replies += 1;
                    if sent_late {
                        s.late_after_sim_overrun += 1;
                    }
                    r.late_total += 1;
                    r.consecutive_late += 1;
                    s.max_consecutive_late = s.max_consecutive_late.max(r.consecutive_late);
                    let (count, what) = if cfg.late_limit_total {
                        (r.late_total, "late packets since RSI_ON")
                    } else {
                        (r.consecutive_late, "consecutive late packets")
                    };
                    if count >= u64::from(cfg.max_late_packets) {
                        s.stop_reason = StopReason::RsiTimeout;
                        s.message = format!(
                            "RSI timeout: {count} {what} (Timeout = {}) at IPOC {ipoc}; RSI stopped",
                            cfg.max_late_packets
                        );
                        break;
                    }
                }
            }
            if let Some(msg) = check_limits(cfg, r) {
                s.stop_reason = msg.0;
                s.message = msg.1;
                break;
            }
            drives.step(&r.commanded_deg());
            if drives.speed_limited() {
                s.speed_limited_cycles += 1;
            }
            let (cmd, act) = (r.commanded_deg(), drives.actual_deg());
            for i in 0..6 {
                s.max_following_error_deg = s.max_following_error_deg.max((cmd[i] - act[i]).abs());
            }
        }
    }
    s.final_actual_axes_deg = drives.actual_deg();
    if let Some(r) = &rsi {
        s.final_ak_deg = r.ak_deg;
        s.final_commanded_axes_deg = r.commanded_deg();
    } else {
        s.final_commanded_axes_deg = s.final_actual_axes_deg;
    }
    Ok(s)
}

/// `AXISCORRMON` and the software limit switches, checked on the newest correction.
fn check_limits(cfg: &KrcConfig, r: &Rsi) -> Option<(StopReason, String)> {
    if let Some(max) = &cfg.corr_max_deg {
        for i in 0..6 {
            if r.ak_deg[i].abs() > max[i] {
                return Some((
                    StopReason::CorrectionLimit,
                    format!(
                        "RSI correction limit exceeded: AK.A{} = {} deg beyond AXISCORRMON MaxA{} = {} deg; RSI stopped",
                        i + 1,
                        r.ak_deg[i],
                        i + 1,
                        max[i]
                    ),
                ));
            }
        }
    }
    if let Some(range) = &cfg.axis_range_deg {
        let cmd = r.commanded_deg();
        for i in 0..6 {
            if cmd[i] < range[i].0 || cmd[i] > range[i].1 {
                return Some((
                    StopReason::SoftwareLimit,
                    format!(
                        "software limit switch A{}: commanded {} deg outside [{}, {}] deg; RSI stopped",
                        i + 1,
                        cmd[i],
                        range[i].0,
                        range[i].1
                    ),
                ));
            }
        }
    }
    None
}

/// Sleeps until `deadline`, then reads what is queued; returns the first accepted reply
/// for `ipoc` and counts every other datagram. `session_first_ipoc` is the first IPOC of the
/// running RSI session (`None`: RSI is off). (Judging only at the deadline needs no
/// socket timeout, whose kernel granularity is a scheduler tick, 4 ms on many kernels.)
fn wait_reply(
    socket: &UdpSocket,
    cfg: &KrcConfig,
    ipoc: u64,
    session_first_ipoc: Option<u64>,
    deadline: Instant,
    buf: &mut [u8],
    s: &mut KrcSummary,
) -> Result<Reply, KrcError> {
    let mut reply = Reply::default();
    let now = Instant::now();
    if now < deadline {
        std::thread::sleep(deadline - now);
    }
    loop {
        let (n, from) = match socket.recv_from(buf) {
            Ok(x) => x,
            Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(reply),
            // A reply to a datagram the peer could not receive (ICMP port unreachable)
            // surfaces here on Linux: the peer is missing, which the late count shows.
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => continue,
            Err(e) => return Err(e.into()),
        };
        if from != cfg.sensor {
            s.foreign_datagrams += 1;
            continue;
        }
        let Some(first) = session_first_ipoc else {
            s.replies_while_off += 1;
            continue;
        };
        let step = cfg.cycle_ms.max(1);
        let earlier = |i: u64| i >= first && i < ipoc && (i - first).is_multiple_of(step);
        match parse_sen(&buf[..n], &cfg.sentype) {
            Ok(sen) if earlier(sen.ipoc) => s.stale_ipoc_replies += 1,
            Ok(sen) if sen.ipoc != ipoc => s.ipoc_mismatches += 1,
            Ok(_) if reply.ak_deg.is_some() => s.duplicate_replies += 1,
            Ok(sen) => reply.ak_deg = Some(sen.ak_deg),
            Err(SenError::Type { .. }) => s.type_mismatches += 1,
            Err(_) => s.malformed_replies += 1,
        }
    }
}
