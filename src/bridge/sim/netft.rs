//! An ATI Net F/T sensor speaking RDT, simulated: it streams, to whoever sent the start
//! request, one 36-byte record per output period with the wrench the dynamics model
//! predicts for the simulated robot's measured motion ([`WrenchSource`]), plus a zero
//! offset, Gaussian noise and the software bias, in counts of the configured calibration.
//!
//! Like the real sensor: `rdt_sequence` numbers the records of one stream from 1,
//! `ft_sequence` counts the internal samples since power-up (7000 Hz by default, so it
//! advances by internal rate / output rate per record), status 0 means healthy, and the
//! software bias (0x0042) subtracts the reading at that moment from every later one until
//! a restart. Faults for tests, timed from the first start request: windows of records
//! with a non-zero status word, dropouts (records counted but not sent, so
//! `rdt_sequence` jumps), truncated records, and a restart (the sensor forgets its client,
//! its bias and its sequences, ignores requests while it boots, and streams again only
//! when asked).

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nalgebra::IsometryMatrix3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::feed_reader::{FeedReader, FeedShared};
use super::rdt::{RECORD_LEN, Record, Request, parse_request};
use super::robot_axes::RobotAxes;
use super::wrench_source::WrenchSource;

/// Output periods a held-up simulator catches up on before it skips ahead.
const CATCH_UP: u32 = 100;

/// A time window of a fault, from the first start request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultWindow {
    /// Start (s after the first start request).
    pub at_s: f64,
    /// Length (s).
    pub duration_s: f64,
    /// Status word for status faults (unused otherwise).
    pub status: u32,
}

impl FaultWindow {
    fn contains(&self, t_s: f64) -> bool {
        t_s >= self.at_s && t_s < self.at_s + self.duration_s
    }
}

/// Settings of the simulated sensor.
#[derive(Debug, Clone)]
pub struct NetftConfig {
    /// RDT address (the sensor's port is 49152).
    pub listen: SocketAddr,
    /// Where `sim-krc`'s motion feed arrives; `None`: the robot stands at `static_axes_deg`.
    pub motion_listen: Option<SocketAddr>,
    /// Axis positions before any motion arrives (deg).
    pub static_axes_deg: [f64; 6],
    /// IPO cycle of the motion feed (s).
    pub motion_cycle_s: f64,
    /// RDT output rate (Hz).
    pub rate_hz: f64,
    /// Internal sample rate behind `ft_sequence` (Hz).
    pub internal_rate_hz: f64,
    /// Calibration: counts per N.
    pub counts_per_force: f64,
    /// Calibration: counts per N m.
    pub counts_per_torque: f64,
    /// Zero offset added to every reading: Fx, Fy, Fz (N), Tx, Ty, Tz (N m).
    pub offset: [f64; 6],
    /// Noise standard deviation: force (N), torque (N m).
    pub noise_sigma: [f64; 2],
    /// Noise seed.
    pub seed: u64,
    /// Physical sensor frame in the model's sensor frame.
    pub sensor_in_model: IsometryMatrix3<f64>,
    /// Records with a non-zero status word.
    pub status_faults: Vec<FaultWindow>,
    /// Records counted but not sent.
    pub dropouts: Vec<FaultWindow>,
    /// Records sent cut to 20 bytes.
    pub truncations: Vec<FaultWindow>,
    /// A restart this long after the first start request (s).
    pub restart_at_s: Option<f64>,
    /// How long a restart takes (s).
    pub restart_downtime_s: f64,
    /// Stop after this much time.
    pub duration: Option<Duration>,
    /// The robot model and its axis mapping.
    pub robot: RobotAxes,
}

/// What the simulated sensor counted (printed as JSON at exit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NetftSummary {
    /// Records sent whole.
    pub records_sent: u64,
    /// Records dropped by a dropout window.
    pub records_dropped: u64,
    /// Records sent truncated.
    pub records_truncated: u64,
    /// Records with a non-zero status word.
    pub status_fault_records: u64,
    /// Start requests (0x0002).
    pub start_requests: u64,
    /// Stop requests (0x0000).
    pub stop_requests: u64,
    /// Bias requests (0x0042).
    pub bias_requests: u64,
    /// Requests ignored as malformed or unsupported.
    pub bad_requests: u64,
    /// Requests ignored while restarting.
    pub requests_while_restarting: u64,
    /// Restarts.
    pub restarts: u64,
    /// Motion-feed samples taken in.
    pub motion_samples: u64,
    /// Motion-feed datagrams rejected.
    pub bad_motion_datagrams: u64,
    /// Output periods the simulator began more than one period late (caught up on).
    pub sim_overruns: u64,
    /// The client of the last stream.
    pub last_client: Option<String>,
    /// The bias in force, N and N m (Fx..Tz).
    pub bias: [f64; 6],
    /// The last wrench sent, after bias: Fx..Tz (N, N m).
    pub last_wrench: [f64; 6],
}

struct Stream {
    to: SocketAddr,
    remaining: Option<u32>,
    rdt_sequence: u32,
}

/// Runs the sensor until the duration runs out or `stop` is set.
pub fn run(cfg: &NetftConfig, stop: &AtomicBool) -> Result<NetftSummary, NetftError> {
    let socket = UdpSocket::bind(cfg.listen)?;
    socket.set_nonblocking(true)?;
    let motion = match cfg.motion_listen {
        Some(a) => {
            let m = UdpSocket::bind(a)?;
            m.set_nonblocking(true)?;
            Some(m)
        }
        None => None,
    };
    run_on(cfg, &socket, motion.as_ref(), stop)
}

/// Socket and set-up errors.
#[derive(Debug, thiserror::Error)]
pub enum NetftError {
    /// Binding, sending or receiving failed.
    #[error("RDT socket: {0}")]
    Io(#[from] std::io::Error),
}

/// [`run`] on sockets already bound (the RDT one non-blocking; the motion one is read on
/// a thread of its own, [`FeedReader`]), so a caller can print or pick their addresses first.
pub fn run_on(
    cfg: &NetftConfig,
    socket: &UdpSocket,
    motion: Option<&UdpSocket>,
    stop: &AtomicBool,
) -> Result<NetftSummary, NetftError> {
    let shared = FeedShared::default();
    std::thread::scope(|scope| {
        let feed = motion.map(|m| FeedReader::spawn(scope, m, &shared)).transpose()?;
        let out = serve(cfg, socket, feed.as_ref(), stop);
        let fed = feed.map_or(Ok(()), FeedReader::finish);
        let s = out?;
        fed?;
        Ok(s)
    })
}

/// The output loop: records at the configured rate, requests answered between them.
fn serve(
    cfg: &NetftConfig,
    socket: &UdpSocket,
    feed: Option<&FeedReader<'_>>,
    stop: &AtomicBool,
) -> Result<NetftSummary, NetftError> {
    let mut source =
        WrenchSource::new(cfg.robot.clone(), cfg.sensor_in_model, cfg.static_axes_deg, cfg.motion_cycle_s);
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut s = NetftSummary {
        records_sent: 0,
        records_dropped: 0,
        records_truncated: 0,
        status_fault_records: 0,
        start_requests: 0,
        stop_requests: 0,
        bias_requests: 0,
        bad_requests: 0,
        requests_while_restarting: 0,
        restarts: 0,
        motion_samples: 0,
        bad_motion_datagrams: 0,
        sim_overruns: 0,
        last_client: None,
        bias: [0.0; 6],
        last_wrench: [0.0; 6],
    };
    let period = Duration::from_secs_f64(1.0 / cfg.rate_hz);
    let t0 = Instant::now();
    let mut power_up = t0;
    let mut next = t0;
    let mut stream: Option<Stream> = None;
    let mut first_start: Option<Instant> = None;
    let mut restarted = false;
    let mut booting_until: Option<Instant> = None;
    let mut bias = [0.0f64; 6];
    let mut buf = [0u8; 256];
    loop {
        if stop.load(Ordering::SeqCst) || cfg.duration.is_some_and(|d| t0.elapsed() >= d) {
            break;
        }
        // The output clock: records belong to their scheduled period. A simulator that
        // was held up catches up (a burst of records), so every fault window holds its
        // rate × duration records; only a stall of more than CATCH_UP periods is skipped.
        let now = Instant::now();
        if now < next {
            std::thread::sleep(next - now);
        } else if now > next + period {
            s.sim_overruns += 1;
            if now > next + period * CATCH_UP {
                next = now;
            }
        }
        let scheduled = next;
        next += period;
        let now = Instant::now();

        if let Some(feed) = feed {
            for (at, sample) in feed.drain() {
                source.push(&sample, at);
            }
            s.motion_samples = source.samples();
            s.bad_motion_datagrams = feed.bad_datagrams();
        }
        // The reading before bias, in N and N m: model + offset + noise.
        let w = source.wrench_at(now);
        let mut raw = [0.0; 6];
        for i in 0..3 {
            raw[i] = w.force_n[i] + cfg.offset[i] + cfg.noise_sigma[0] * gauss(&mut rng);
            raw[i + 3] = w.torque_nm[i] + cfg.offset[i + 3] + cfg.noise_sigma[1] * gauss(&mut rng);
        }

        if booting_until.is_some_and(|t| scheduled >= t) {
            booting_until = None;
        }
        while let Some((n, from)) = recv(socket, &mut buf)? {
            if booting_until.is_some() {
                s.requests_while_restarting += 1;
                continue;
            }
            match parse_request(&buf[..n]) {
                Ok(Request::Start { count }) => {
                    s.start_requests += 1;
                    s.last_client = Some(from.to_string());
                    first_start.get_or_insert(scheduled);
                    stream =
                        Some(Stream { to: from, remaining: (count > 0).then_some(count), rdt_sequence: 0 });
                }
                Ok(Request::Stop) => {
                    s.stop_requests += 1;
                    stream = None;
                }
                Ok(Request::SetBias) => {
                    s.bias_requests += 1;
                    bias = raw;
                    s.bias = bias;
                }
                Err(_) => s.bad_requests += 1,
            }
        }
        let t_s = first_start.map_or(-1.0, |f| scheduled.saturating_duration_since(f).as_secs_f64());
        if let (Some(at), false) = (cfg.restart_at_s, restarted)
            && first_start.is_some()
            && t_s >= at
        {
            restarted = true;
            s.restarts += 1;
            stream = None;
            bias = [0.0; 6];
            let back = scheduled + Duration::from_secs_f64(cfg.restart_downtime_s);
            booting_until = Some(back);
            power_up = back;
        }
        let Some(st) = stream.as_mut() else { continue };
        if booting_until.is_some() {
            continue;
        }
        st.rdt_sequence = st.rdt_sequence.wrapping_add(1);
        let out: [f64; 6] = std::array::from_fn(|i| raw[i] - bias[i]);
        let status = cfg.status_faults.iter().find(|f| f.contains(t_s)).map_or(0, |f| f.status);
        let internal = scheduled.saturating_duration_since(power_up).as_secs_f64() * cfg.internal_rate_hz;
        let record = Record {
            rdt_sequence: st.rdt_sequence,
            // The internal counter wraps like the sensor's u32.
            ft_sequence: (internal as u64 & 0xffff_ffff) as u32,
            status,
            counts: std::array::from_fn(|i| {
                let per = if i < 3 { cfg.counts_per_force } else { cfg.counts_per_torque };
                // Saturates at the i32 range, as a sensor at its limit would.
                (out[i] * per).round() as i32
            }),
        };
        if status != 0 {
            s.status_fault_records += 1;
        }
        let bytes = record.encode();
        if cfg.dropouts.iter().any(|f| f.contains(t_s)) {
            s.records_dropped += 1;
        } else if cfg.truncations.iter().any(|f| f.contains(t_s)) {
            send(socket, &bytes[..20], st.to)?;
            s.records_truncated += 1;
        } else {
            send(socket, &bytes[..RECORD_LEN], st.to)?;
            s.records_sent += 1;
            s.last_wrench = out;
        }
        if let Some(r) = st.remaining.as_mut() {
            *r -= 1;
            if *r == 0 {
                stream = None;
            }
        }
    }
    Ok(s)
}

/// A standard normal number (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One datagram if one is queued.
fn recv(socket: &UdpSocket, buf: &mut [u8]) -> Result<Option<(usize, SocketAddr)>, NetftError> {
    loop {
        match socket.recv_from(buf) {
            Ok(x) => return Ok(Some(x)),
            Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(None),
            // The client went away (ICMP port unreachable on an earlier record).
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => continue,
            Err(e) => return Err(e.into()),
        }
    }
}

fn send(socket: &UdpSocket, bytes: &[u8], to: SocketAddr) -> Result<(), NetftError> {
    match socket.send_to(bytes, to) {
        Ok(_) => Ok(()),
        // A client that is gone is not the sensor's problem; it keeps streaming.
        Err(e) if matches!(e.kind(), ErrorKind::ConnectionRefused | ErrorKind::WouldBlock) => Ok(()),
        Err(e) => Err(e.into()),
    }
}
