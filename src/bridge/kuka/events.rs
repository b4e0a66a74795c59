//! What the bridge logs, sent from the RSI and Net F/T threads to a logger thread through a
//! bounded channel (`try_send` of a `Copy` value: no allocation, no lock, never blocks; an
//! event that does not fit is dropped and counted). Only the logger thread formats and writes.
//! Rejected datagrams are summarised at most once a second.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender, TrySendError};

use super::follow::{Change, Refusal};
use super::netft::{FtEvent, Invalid};
use super::rsi_xml::RobError;
use super::session::Foreign;

/// Why a datagram was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rejection {
    /// Not a usable `<Rob>` document.
    Malformed(RobError),
    /// Not from the KRC, or not of its session.
    Foreign(Foreign),
    /// Longer than the receive buffer.
    Oversized,
}

/// Reply latency summary (µs) over a period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatencySummary {
    /// Replies in the period.
    pub count: u64,
    /// Median, 99th, 99.9th percentile and largest (µs).
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest.
    pub max_us: f64,
    /// Replies later than the RSI cycle.
    pub late: u64,
}

/// One thing to log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A session began (KRC address, start axes A1..A6 in deg).
    SessionStarted(SocketAddr, [f64; 6]),
    /// The KRC went silent: ENABLED cleared, the session suspended.
    SessionEnded {
        /// Datagrams answered in it.
        answered: u64,
    },
    /// The KRC's datagrams came back within `session_end`: the same session goes on.
    SessionResumed {
        /// How long it was silent (ns).
        silent_ns: u64,
    },
    /// A datagram was rejected (`from_krc`: from the session's KRC address: FAULT).
    Rejected(Rejection, SocketAddr, bool),
    /// The correction logic changed mode.
    Follow(Change),
    /// A reply could not be sent.
    SendFailed(std::io::ErrorKind),
    /// A reply could not be formatted (never sent).
    FormatFailed,
    /// Latency over the last period.
    Latency(LatencySummary),
    /// F/T side.
    Ft(FtEvent),
    /// Tare done: offset subtracted (model frame).
    Tared([f64; 6]),
    /// Tare waiting for the robot to stand still.
    TareWaiting,
    /// The KRC reported more late packets (new cumulative total).
    PeerLate(u64),
    /// Shutting down: holding the correction until the KRC stops or 1 s passes.
    ShuttingDown,
    /// A newer KRC datagram was already queued: the older ones are left unanswered (the
    /// total so far). Logged at most once a second.
    Superseded(u64),
}

/// The sending side, cheap to clone.
#[derive(Debug, Clone)]
pub struct Log {
    tx: Sender<Event>,
    dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl Log {
    /// Queues an event; drops it if the logger is behind.
    #[inline]
    pub fn send(&self, e: Event) {
        if let Err(TrySendError::Full(_)) = self.tx.try_send(e) {
            self.dropped.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

/// A log channel and the receiver the logger thread drains.
pub fn channel() -> (Log, Receiver<Event>, std::sync::Arc<std::sync::atomic::AtomicU64>) {
    let (tx, rx) = crossbeam_channel::bounded(1024);
    let dropped = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    (Log { tx, dropped: dropped.clone() }, rx, dropped)
}

fn refusal(r: &Refusal) -> String {
    match r {
        Refusal::NotFinite { axis } => format!("A{} not a finite number", axis + 1),
        Refusal::OutOfRange { axis, q_rad } => {
            format!(
                "q{} = {:.3} deg outside the robot file's range less the margin",
                axis + 1,
                q_rad.to_degrees()
            )
        }
        Refusal::Step { axis, step_deg, bound_deg } => {
            format!("A{} would move {step_deg:.4} deg in one cycle (bound {bound_deg} deg)", axis + 1)
        }
    }
}

/// Writes events through `tracing` until every sender is gone.
pub fn logger(rx: Receiver<Event>) {
    let mut rejected = 0u64;
    let mut last: Option<(Rejection, SocketAddr, bool)> = None;
    let mut since = Instant::now();
    // Counters that can rise every cycle on a loaded host: logged at most once a second.
    let mut superseded_logged: Option<Instant> = None;
    let mut peer_late_logged: Option<Instant> = None;
    let flush = |rejected: &mut u64, last: &Option<(Rejection, SocketAddr, bool)>| {
        if *rejected > 0
            && let Some((why, from, krc)) = last
        {
            tracing::warn!(count = *rejected, %from, from_krc = krc, "rejected datagram(s), last: {why:?}");
        }
        *rejected = 0;
    };
    loop {
        let e = match rx.recv_timeout(Duration::from_millis(500)) {
            Ok(e) => e,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                if since.elapsed() >= Duration::from_secs(1) {
                    flush(&mut rejected, &last);
                    since = Instant::now();
                }
                continue;
            }
            Err(_) => break,
        };
        match e {
            Event::Rejected(why, from, krc) => {
                if rejected == 0 && since.elapsed() >= Duration::from_secs(1) {
                    tracing::warn!(%from, from_krc = krc, "rejected datagram: {why:?}");
                    since = Instant::now();
                } else {
                    rejected += 1;
                    last = Some((why, from, krc));
                }
            }
            Event::SessionStarted(from, start) => {
                tracing::info!(%from, "RSI session started; correcting against ASPos {start:?} deg")
            }
            Event::SessionEnded { answered } => tracing::warn!(
                answered,
                "the KRC stopped sending: ENABLED cleared; the session resumes if it comes back within session_end_ms"
            ),
            Event::SessionResumed { silent_ns } => tracing::warn!(
                silent_ms = silent_ns as f64 * 1e-6,
                "the KRC is back: same RSI session (same start, Delay and ASPos continue it)"
            ),
            Event::Follow(Change::StaleHold) => {
                tracing::warn!("daemon setpoints stale: holding the last correction")
            }
            Event::Follow(Change::Resumed) => tracing::info!("following the daemon again (re-synced)"),
            Event::Follow(Change::Unsynced(r)) => tracing::warn!(
                "fresh setpoints do not continue the held correction ({}): holding, ENABLED cleared until re-synced",
                refusal(&r)
            ),
            Event::Follow(Change::Refused(r)) => {
                tracing::error!("correction refused, holding the last one, FAULT: {}", refusal(&r))
            }
            Event::Follow(Change::FaultCleared) => {
                tracing::info!("FAULT cleared: following the daemon again")
            }
            Event::SendFailed(kind) => tracing::error!("reply not sent: {kind:?}"),
            Event::FormatFailed => tracing::error!("a correction could not be formatted: not sent"),
            Event::Latency(s) => tracing::info!(
                replies = s.count,
                p50_us = s.p50_us,
                p99_us = s.p99_us,
                p999_us = s.p999_us,
                max_us = s.max_us,
                late = s.late,
                "reply latency (datagram in -> reply out): p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us, {} later than the cycle",
                s.p50_us,
                s.p99_us,
                s.p999_us,
                s.max_us,
                s.late
            ),
            Event::Ft(FtEvent::Invalid(Invalid::Status(w))) => {
                tracing::warn!("F/T status word 0x{w:08x}: FT_VALID cleared")
            }
            Event::Ft(FtEvent::Invalid(Invalid::Gap(g))) => {
                tracing::warn!("F/T rdt_sequence jumped by {g}: FT_VALID cleared")
            }
            Event::Ft(FtEvent::Invalid(Invalid::Timeout)) => {
                tracing::warn!("no F/T record within the timeout: FT_VALID cleared")
            }
            Event::Ft(FtEvent::Valid) => tracing::info!("F/T readings valid"),
            Event::Ft(FtEvent::Requested) => tracing::debug!("F/T streaming requested"),
            Event::Ft(FtEvent::Rejected { len, from_sensor }) => {
                tracing::warn!(
                    len,
                    from_sensor,
                    "F/T datagram rejected (not whole 36-byte records, or not the sensor)"
                )
            }
            Event::Tared(offset) => {
                tracing::info!("F/T tared at rest: offset {offset:?} (model wrench kept)")
            }
            Event::TareWaiting => tracing::info!("F/T tare waiting for RSI and the robot at rest"),
            Event::PeerLate(total) => {
                if peer_late_logged.is_none_or(|t: Instant| t.elapsed() >= Duration::from_secs(1)) {
                    peer_late_logged = Some(Instant::now());
                    tracing::warn!(total, "the KRC counted late replies (<Delay>)");
                }
            }
            Event::ShuttingDown => {
                tracing::info!("stopping: holding the correction until the KRC stops (at most 1 s)")
            }
            Event::Superseded(total) => {
                if superseded_logged.is_none_or(|t: Instant| t.elapsed() >= Duration::from_secs(1)) {
                    superseded_logged = Some(Instant::now());
                    tracing::warn!(
                        total,
                        "the bridge fell behind the KRC: older datagrams left unanswered, the newest answered"
                    );
                }
            }
        }
    }
    flush(&mut rejected, &last);
}
