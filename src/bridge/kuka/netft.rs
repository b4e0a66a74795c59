//! ATI Net F/T / Axia RDT client: UDP, big-endian, to the sensor's port 49152.
//!
//! Request (8 bytes): `u16` header 0x1234, `u16` command (0x0002 start real-time streaming,
//! 0x0000 stop, 0x0042 set software bias), `u32` sample count (0 = endless). Each record
//! (36 bytes, one or several per datagram): `u32` rdt_sequence, `u32` ft_sequence, `u32`
//! status, six `i32` counts Fx Fy Fz Tx Ty Tz; force = counts / counts_per_force (N),
//! torque = counts / counts_per_torque (N m).
//!
//! The reading is turned from the sensor's frame into the robot file's F/T sensor frame
//! (`F_m = R F_s`, `M_m = R M_s + p × F_m` with (R, p) the sensor frame's pose in the
//! model frame). ATI reports the load applied to its tool side: the wrench the SITS exerts on
//! the sensor, the convention of `ipc/README.md`, so no sign changes.
//!
//! Validity: a record with a non-zero status word, one after a gap of more than
//! `max_sequence_gap` in rdt_sequence (or a sequence going backwards: a restarted stream),
//! or no record for `timeout_ms` clears `FT_VALID`; each change from valid to invalid is one
//! `ft_invalid_events`. A datagram whose length is not a multiple of 36, or that comes from
//! another address than the sensor's, is rejected and counted. While no record arrives the
//! client requests streaming again every `rerequest_ms`, so a restarted sensor resumes.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nalgebra::{IsometryMatrix3, Vector3};

use super::config::NetFtConfig;
use super::ft_shared::{FtSample, FtShared};
use crate::rt::monotonic_ns;

/// RDT request header.
pub const RDT_HEADER: u16 = 0x1234;
/// Start real-time streaming.
pub const CMD_START: u16 = 0x0002;
/// Stop streaming.
pub const CMD_STOP: u16 = 0x0000;
/// Set the sensor's software bias.
pub const CMD_BIAS: u16 = 0x0042;
/// Bytes per record.
pub const RECORD_LEN: usize = 36;

/// An 8-byte RDT request.
pub fn request(command: u16, sample_count: u32) -> [u8; 8] {
    let mut b = [0u8; 8];
    b[0..2].copy_from_slice(&RDT_HEADER.to_be_bytes());
    b[2..4].copy_from_slice(&command.to_be_bytes());
    b[4..8].copy_from_slice(&sample_count.to_be_bytes());
    b
}

/// One RDT record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Record {
    /// Datagram sequence of the RDT stream.
    pub rdt_sequence: u32,
    /// The sensor's internal sample sequence.
    pub ft_sequence: u32,
    /// Status word (0 = healthy).
    pub status: u32,
    /// Fx, Fy, Fz, Tx, Ty, Tz in counts.
    pub counts: [i32; 6],
}

impl Record {
    /// Decodes 36 big-endian bytes.
    pub fn decode(b: &[u8; RECORD_LEN]) -> Self {
        let u = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        Self {
            rdt_sequence: u(0),
            ft_sequence: u(4),
            status: u(8),
            counts: core::array::from_fn(|k| u(12 + 4 * k) as i32),
        }
    }

    /// Encodes (for simulators and tests).
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        let mut b = [0u8; RECORD_LEN];
        b[0..4].copy_from_slice(&self.rdt_sequence.to_be_bytes());
        b[4..8].copy_from_slice(&self.ft_sequence.to_be_bytes());
        b[8..12].copy_from_slice(&self.status.to_be_bytes());
        for (k, c) in self.counts.iter().enumerate() {
            b[12 + 4 * k..16 + 4 * k].copy_from_slice(&c.to_be_bytes());
        }
        b
    }
}

/// The records of one datagram, or `None` if its length is not a whole number of records.
pub fn records(datagram: &[u8]) -> Option<impl Iterator<Item = Record> + '_> {
    if datagram.is_empty() || !datagram.len().is_multiple_of(RECORD_LEN) {
        return None;
    }
    Some(datagram.chunks_exact(RECORD_LEN).map(|c| Record::decode(c.try_into().expect("36-byte chunk"))))
}

/// Counts → wrench in the model's sensor frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Counts per N.
    pub counts_per_force: f64,
    /// Counts per N m.
    pub counts_per_torque: f64,
    /// The sensor's frame in the model's sensor frame.
    pub sensor_in_model: IsometryMatrix3<f64>,
}

impl Scale {
    /// The reading of `counts` in the model's sensor frame: Fx, Fy, Fz (N), Mx, My, Mz (N m).
    pub fn wrench(&self, counts: &[i32; 6]) -> [f64; 6] {
        let f = Vector3::new(counts[0] as f64, counts[1] as f64, counts[2] as f64) / self.counts_per_force;
        let m = Vector3::new(counts[3] as f64, counts[4] as f64, counts[5] as f64) / self.counts_per_torque;
        let r = &self.sensor_in_model.rotation;
        let fm = r * f;
        let mm = r * m + self.sensor_in_model.translation.vector.cross(&fm);
        [fm.x, fm.y, fm.z, mm.x, mm.y, mm.z]
    }
}

/// The validity rules over a stream of records.
#[derive(Debug, Clone)]
pub struct RdtMonitor {
    max_gap: u32,
    last_rdt: Option<u32>,
    valid: bool,
    /// Times the reading became invalid.
    pub invalid_events: u64,
}

/// Why a reading is invalid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Invalid {
    /// Non-zero status word.
    Status(u32),
    /// rdt_sequence jumped by this much (or went back: a restarted stream).
    Gap(i64),
    /// No record within the timeout.
    Timeout,
}

impl RdtMonitor {
    /// Gaps beyond `max_gap` invalidate.
    pub fn new(max_gap: u32) -> Self {
        Self { max_gap, last_rdt: None, valid: false, invalid_events: 0 }
    }

    /// Whether the last record was valid.
    pub fn valid(&self) -> bool {
        self.valid
    }

    fn set(&mut self, valid: bool) {
        if self.valid && !valid {
            self.invalid_events += 1;
        }
        self.valid = valid;
    }

    /// A record arrived: is it a valid reading? (`Err` says why not.)
    pub fn record(&mut self, r: &Record) -> Result<(), Invalid> {
        let gap = self.last_rdt.map(|last| r.rdt_sequence as i64 - last as i64);
        self.last_rdt = Some(r.rdt_sequence);
        let why = if r.status != 0 {
            Some(Invalid::Status(r.status))
        } else {
            gap.filter(|&g| g <= 0 || g > self.max_gap as i64).map(Invalid::Gap)
        };
        self.set(why.is_none());
        why.map_or(Ok(()), Err)
    }

    /// No record within the timeout.
    pub fn timeout(&mut self) -> bool {
        let was = self.valid;
        self.set(false);
        // After silence the sensor may have restarted: its next sequence is not a gap.
        self.last_rdt = None;
        was
    }
}

/// What the client thread tells the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FtEvent {
    /// The reading became invalid.
    Invalid(Invalid),
    /// Valid again.
    Valid,
    /// Streaming (re-)requested.
    Requested,
    /// A datagram was rejected.
    Rejected {
        /// Its length.
        len: usize,
        /// It came from the sensor's address.
        from_sensor: bool,
    },
}

/// Runs the client until `shutdown`: requests streaming, reads records, publishes the newest
/// reading into `shared`, sends a stop request at the end. `event` is called off the hot
/// path for the log (it must not block).
pub fn run_client(
    cfg: &NetFtConfig,
    socket: &UdpSocket,
    shared: &FtShared,
    shutdown: &AtomicBool,
    mut event: impl FnMut(FtEvent),
) {
    let scale = Scale {
        counts_per_force: cfg.counts_per_force,
        counts_per_torque: cfg.counts_per_torque,
        sensor_in_model: cfg.sensor_in_model,
    };
    let timeout = Duration::from_secs_f64(cfg.timeout_s);
    let rerequest = Duration::from_secs_f64(cfg.rerequest_s);
    let _ = socket.set_read_timeout(Some((timeout / 2).max(Duration::from_micros(200))));
    let mut monitor = RdtMonitor::new(cfg.max_sequence_gap);
    let mut sample = FtSample::default();
    let mut buf = [0u8; 1500];
    let mut last_record = Instant::now();
    let mut last_request: Option<Instant> = None;
    let mut silent = true;
    while !shutdown.load(Ordering::Relaxed) {
        let now = Instant::now();
        if silent && last_request.is_none_or(|t| now.duration_since(t) >= rerequest) {
            let _ = socket.send_to(&request(CMD_START, 0), cfg.address);
            last_request = Some(now);
            event(FtEvent::Requested);
        }
        if let Ok((n, from)) = socket.recv_from(&mut buf) {
            let received_ns = monotonic_ns();
            // A stranger's datagram or a truncated record is counted; the timeout below
            // still runs (a flood of bad datagrams is not a reading).
            let sensor = same_sensor(&from, &cfg.address);
            let recs = if sensor { records(&buf[..n]) } else { None };
            if recs.is_none() {
                shared.rejected.fetch_add(1, Ordering::Relaxed);
                event(FtEvent::Rejected { len: n, from_sensor: sensor });
            }
            for r in recs.into_iter().flatten() {
                let was = monitor.valid();
                match monitor.record(&r) {
                    Ok(()) if !was => event(FtEvent::Valid),
                    Err(why) if was || sample.records == 0 => event(FtEvent::Invalid(why)),
                    _ => {}
                }
                sample.records += 1;
                sample.received_ns = received_ns;
                sample.wrench = scale.wrench(&r.counts);
                sample.valid = monitor.valid();
            }
            if sensor && n.is_multiple_of(RECORD_LEN) && n > 0 {
                shared.invalid_events.store(monitor.invalid_events, Ordering::Relaxed);
                shared.write(&sample);
                last_record = Instant::now();
                silent = false;
            }
        }
        if Instant::now().duration_since(last_record) > timeout {
            if monitor.timeout() {
                event(FtEvent::Invalid(Invalid::Timeout));
            }
            shared.invalid_events.store(monitor.invalid_events, Ordering::Relaxed);
            if sample.valid {
                sample.valid = false;
                shared.write(&sample);
            }
            if !silent {
                silent = true;
                last_request = None;
            }
            // Re-request only after a full re-request period of silence.
            if last_request.is_none() {
                last_request = Some(Instant::now());
            }
        }
    }
    let _ = socket.send_to(&request(CMD_STOP, 0), cfg.address);
}

/// A sensor answering from its RDT port (an unspecified configured IP accepts any host).
fn same_sensor(from: &SocketAddr, sensor: &SocketAddr) -> bool {
    (sensor.ip().is_unspecified() || from.ip() == sensor.ip()) && from.port() == sensor.port()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3};
    use proptest::prelude::*;

    #[test]
    fn requests_are_big_endian() {
        assert_eq!(request(CMD_START, 0), [0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0]);
        assert_eq!(request(CMD_BIAS, 0x0102_0304), [0x12, 0x34, 0x00, 0x42, 1, 2, 3, 4]);
        assert_eq!(request(CMD_STOP, 0)[2..4], [0, 0]);
    }

    #[test]
    fn a_record_decodes_and_scales() {
        let r = Record {
            rdt_sequence: 7,
            ft_sequence: 9,
            status: 0,
            counts: [1_000_000, -2_000_000, 271_260_000, 500_000, 0, -1],
        };
        let b = r.encode();
        assert_eq!(&b[0..4], &[0, 0, 0, 7]);
        assert_eq!(&b[16..20], &(-2_000_000i32).to_be_bytes());
        assert_eq!(Record::decode(&b), r);
        let identity = Scale {
            counts_per_force: 1e6,
            counts_per_torque: 1e6,
            sensor_in_model: IsometryMatrix3::identity(),
        };
        let w = identity.wrench(&r.counts);
        assert_eq!(w, [1.0, -2.0, 271.26, 0.5, 0.0, -1e-6]);
        // Sensor turned 180 deg about z and 0.1 m out along z of the model frame: x, y negate,
        // and the torque about the model origin gains p x F.
        let turned = Scale {
            sensor_in_model: IsometryMatrix3::from_parts(
                Translation3::new(0.0, 0.0, 0.1),
                Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
            ),
            ..identity
        };
        let w = turned.wrench(&[10_000_000, 0, 0, 0, 0, 0]);
        // F_m = (-10, 0, 0); M_m = (0, 0, 0.1) x (-10, 0, 0) = (0, -1, 0).
        let want = [-10.0, 0.0, 0.0, 0.0, -1.0, 0.0];
        for k in 0..6 {
            assert!((w[k] - want[k]).abs() < 1e-12, "{w:?}");
        }
        assert!(records(&b[..35]).is_none());
        assert!(records(&[]).is_none());
        assert_eq!(records(&[b, b].concat()).unwrap().count(), 2);
    }

    #[test]
    fn status_gaps_and_timeouts_invalidate_and_count_once_each() {
        let rec =
            |seq: u32, status: u32| Record { rdt_sequence: seq, ft_sequence: seq, status, counts: [0; 6] };
        let mut m = RdtMonitor::new(3);
        assert!(m.record(&rec(1, 0)).is_ok());
        assert!(m.record(&rec(2, 0)).is_ok());
        assert!(m.record(&rec(5, 0)).is_ok(), "a gap of 3 is allowed");
        assert_eq!(m.record(&rec(9, 0)), Err(Invalid::Gap(4)));
        assert!(m.record(&rec(10, 0)).is_ok());
        assert_eq!(m.record(&rec(11, 0x8000_0000)), Err(Invalid::Status(0x8000_0000)));
        assert_eq!(m.record(&rec(12, 1)), Err(Invalid::Status(1)));
        assert!(m.record(&rec(13, 0)).is_ok());
        assert_eq!(m.record(&rec(2, 0)), Err(Invalid::Gap(-11)), "backwards: a restarted stream");
        assert!(m.record(&rec(3, 0)).is_ok());
        assert!(m.timeout());
        assert!(!m.timeout());
        // After a timeout the next sequence is a fresh start, not a gap.
        assert!(m.record(&rec(1000, 0)).is_ok());
        assert_eq!(m.invalid_events, 4);
    }

    proptest! {
        /// Arbitrary datagrams: records only for whole multiples of 36 bytes, never a panic,
        /// and records round-trip through encode.
        #[test]
        fn arbitrary_datagrams_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            match records(&bytes) {
                Some(rs) => {
                    prop_assert!(bytes.len() % RECORD_LEN == 0 && !bytes.is_empty());
                    let back: Vec<u8> = rs.flat_map(|r| r.encode()).collect();
                    prop_assert_eq!(&back, &bytes);
                }
                None => prop_assert!(bytes.is_empty() || bytes.len() % RECORD_LEN != 0),
            }
        }
    }
}
