//! Reads `sim-krc`'s motion feed on a thread of its own, stamping each sample with the
//! instant it arrived. The sensor's output loop sleeps between records; reading the feed
//! there would stamp every sample that came in meanwhile up to a record period late, and
//! the wrench would lag the motion by that much (SO_RCVTIMEO cannot wait less than a
//! kernel tick, so the loop cannot wait on the socket instead).

use std::io::ErrorKind;
use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::{Scope, ScopedJoinHandle};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};

use super::motion_feed::MotionSample;

/// How often the reader looks at its stop flag while the feed is silent.
const STOP_POLL: Duration = Duration::from_millis(50);

/// The receiving end: samples with their arrival instants, oldest first.
#[derive(Debug)]
pub struct FeedReader<'s> {
    samples: Receiver<(Instant, MotionSample)>,
    bad: &'s AtomicU64,
    stop: &'s AtomicBool,
    thread: ScopedJoinHandle<'s, std::io::Result<()>>,
}

/// Counters and flag the reader thread shares with its owner.
#[derive(Debug, Default)]
pub struct FeedShared {
    /// Datagrams that were not a motion sample.
    pub bad: AtomicU64,
    /// Set to stop the reader.
    pub stop: AtomicBool,
}

impl<'s> FeedReader<'s> {
    /// Starts reading `socket` on a thread of `scope`.
    pub fn spawn<'env>(
        scope: &'s Scope<'s, 'env>,
        socket: &'s UdpSocket,
        shared: &'s FeedShared,
    ) -> std::io::Result<Self> {
        socket.set_nonblocking(false)?;
        socket.set_read_timeout(Some(STOP_POLL))?;
        let (tx, rx) = crossbeam_channel::unbounded();
        let thread = scope.spawn(move || read(socket, &tx, shared));
        Ok(Self { samples: rx, bad: &shared.bad, stop: &shared.stop, thread })
    }

    /// Every sample received since the last call, with its arrival instant.
    pub fn drain(&self) -> impl Iterator<Item = (Instant, MotionSample)> + '_ {
        self.samples.try_iter()
    }

    /// Datagrams rejected so far.
    pub fn bad_datagrams(&self) -> u64 {
        self.bad.load(Ordering::Relaxed)
    }

    /// Stops the reader and returns its result.
    pub fn finish(self) -> std::io::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_else(|_| Err(std::io::Error::other("motion feed reader panicked")))
    }
}

fn read(
    socket: &UdpSocket,
    tx: &Sender<(Instant, MotionSample)>,
    shared: &FeedShared,
) -> std::io::Result<()> {
    let mut buf = [0u8; 512];
    while !shared.stop.load(Ordering::Relaxed) {
        match socket.recv_from(&mut buf) {
            Ok((n, _)) => {
                let at = Instant::now();
                match MotionSample::decode(&buf[..n]) {
                    // The owner is gone only when it stops us.
                    Some(sample) => drop(tx.send((at, sample))),
                    None => {
                        shared.bad.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) => {}
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}
