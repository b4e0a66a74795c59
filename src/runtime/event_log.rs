//! The logger thread's side of the servo's events: what each becomes as a `tracing` line,
//! and rate limiting of the repetitive ones. A monitor that fires every cycle (an F/T
//! excursion under `warn`, a bridge sending NaN states) must not write a thousand lines a
//! second into the journal: the first event of a kind is logged at once, then at most one
//! per interval, with the number suppressed in between.

use super::monitors::Alarm;
use super::servo::ServoEvent;
use crate::rt::{RtReport, monotonic_ns};

/// What the servo thread hands the logger thread (through a bounded channel, `try_send`).
pub(super) enum LogEvent {
    /// A servo event.
    Servo(ServoEvent),
    /// Deadlines missed (phase kept); sent at most once a second.
    Overrun { missed_total: u64, lateness_ns: u64 },
    /// The servo thread is up.
    Started { rt: RtReport, cleaned: u64 },
}

/// The kinds of event that are throttled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repeated {
    /// An F/T excursion alarm (Eq. 9).
    FtAlarm,
    /// A tracking alarm.
    TrackingAlarm,
    /// A stale-bridge alarm.
    StaleAlarm,
    /// A rejected bridge state.
    StateRejected,
    /// The γ_M check suspended for want of a valid F/T reading.
    FtSuspended,
}

const KINDS: usize = 5;

/// Per kind: when it was last logged and how many were suppressed since.
#[derive(Debug, Clone)]
pub struct LogThrottle {
    interval_ns: u64,
    last_ns: [Option<u64>; KINDS],
    suppressed: [u64; KINDS],
}

impl LogThrottle {
    /// At most one line per kind per `interval_ns`.
    pub fn new(interval_ns: u64) -> Self {
        Self { interval_ns, last_ns: [None; KINDS], suppressed: [0; KINDS] }
    }

    /// Whether an event of `kind` at `now_ns` is to be logged; if so, how many of its kind
    /// were suppressed since the last logged one.
    pub fn admit(&mut self, kind: Repeated, now_ns: u64) -> Option<u64> {
        let k = kind as usize;
        match self.last_ns[k] {
            Some(t) if now_ns.saturating_sub(t) < self.interval_ns => {
                self.suppressed[k] += 1;
                None
            }
            _ => {
                self.last_ns[k] = Some(now_ns);
                Some(std::mem::take(&mut self.suppressed[k]))
            }
        }
    }
}

/// Logs one event.
pub(super) fn log_event(e: LogEvent, throttle: &mut LogThrottle) {
    match e {
        LogEvent::Started { rt, cleaned } => {
            if rt.any_refused() {
                tracing::warn!("RT set-up partly refused (running without it): {rt}");
            } else {
                tracing::info!("RT set-up: {rt}");
            }
            if cleaned > 0 {
                tracing::info!(cleaned, "removed the resources of dead iceoryx2 nodes");
            }
        }
        LogEvent::Overrun { missed_total, lateness_ns } => {
            tracing::warn!(
                missed_total,
                lateness_us = lateness_ns as f64 / 1e3,
                "servo overrun (phase kept)"
            );
        }
        LogEvent::Servo(ServoEvent::Mode { from, to }) => {
            tracing::info!("servo: {} -> {}", from.name(), to.name())
        }
        LogEvent::Servo(ServoEvent::Alarm { alarm, reaction }) => {
            let kind = match alarm {
                Alarm::FtExcursion { .. } => Repeated::FtAlarm,
                Alarm::Tracking { .. } => Repeated::TrackingAlarm,
                Alarm::Stale { .. } | Alarm::NotFollowing { .. } => Repeated::StaleAlarm,
            };
            if let Some(suppressed) = throttle.admit(kind, monotonic_ns()) {
                tracing::warn!(?reaction, suppressed, "monitor: {alarm:?}")
            }
        }
        LogEvent::Servo(ServoEvent::LimitRejected(v)) => {
            tracing::error!("setpoint refused, servo faulted: {v}")
        }
        LogEvent::Servo(ServoEvent::Generator(e)) => {
            tracing::error!("trajectory generator failed, servo faulted: {e}")
        }
        LogEvent::Servo(ServoEvent::PlanFinished { id }) => tracing::info!(id, "plan replayed to its end"),
        LogEvent::Servo(ServoEvent::Resynced) => {
            tracing::info!("bridge back after silence: hold position re-synced to the measured one")
        }
        LogEvent::Servo(ServoEvent::StateRejected(r)) => {
            if let Some(suppressed) = throttle.admit(Repeated::StateRejected, monotonic_ns()) {
                tracing::warn!(suppressed, "bridge state rejected (counted, treated as silence): {r}")
            }
        }
        LogEvent::Servo(ServoEvent::BridgeDisabled { flags, interrupted, resume_t_s }) => {
            let flags = FlagNames(flags);
            match (interrupted, resume_t_s) {
                (Some(m), Some(t)) => tracing::warn!(
                    %flags,
                    resume_plan_time_s = t,
                    "bridge: robot disabled or faulted while {}: stopped at once, holding at the measured \
                     position, nothing sent until it is enabled; resume re-approaches",
                    m.name()
                ),
                (Some(m), None) => tracing::warn!(
                    %flags,
                    "bridge: robot disabled or faulted while {}: stopped at once, holding at the measured \
                     position, nothing sent until it is enabled; nothing to resume",
                    m.name()
                ),
                (None, _) => tracing::warn!(
                    %flags,
                    "bridge: robot disabled or faulted: nothing sent until it is enabled and fault-free"
                ),
            }
        }
        LogEvent::Servo(ServoEvent::BridgeEnabled { flags }) => {
            tracing::info!(flags = %FlagNames(flags), "bridge: robot enabled again; holding at the measured position")
        }
        LogEvent::Servo(ServoEvent::FtSuspended) => {
            if let Some(suppressed) = throttle.admit(Repeated::FtSuspended, monotonic_ns()) {
                tracing::warn!(
                    suppressed,
                    "F/T reading not valid (FT_VALID clear): gamma_M check suspended, counted"
                )
            }
        }
        LogEvent::Servo(ServoEvent::BridgeRestarted { last, got }) => {
            tracing::info!(last, got, "bridge sequence restarted after a silence: a new bridge session")
        }
    }
}

/// `status_flags` by name, `|`-separated (`-` for none).
#[derive(Debug, Clone, Copy)]
pub struct FlagNames(pub u32);

impl core::fmt::Display for FlagNames {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut first = true;
        for (bit, name) in orbitrig_ipc::state_flags::NAMES {
            if self.0 & bit != 0 {
                write!(f, "{}{name}", if first { "" } else { "|" })?;
                first = false;
            }
        }
        let unknown = self.0 & !orbitrig_ipc::state_flags::NAMES.iter().fold(0, |a, (b, _)| a | b);
        if unknown != 0 {
            write!(f, "{}{unknown:#x}", if first { "" } else { "|" })?;
        } else if first {
            write!(f, "-")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_per_interval_per_kind_with_the_suppressed_count() {
        let mut t = LogThrottle::new(1_000_000_000);
        // 1 kHz of F/T alarms for 2.5 s: lines at 0, 1 and 2 s.
        let mut lines = Vec::new();
        for k in 0..2500u64 {
            if let Some(n) = t.admit(Repeated::FtAlarm, k * 1_000_000) {
                lines.push((k, n));
            }
        }
        assert_eq!(lines, vec![(0, 0), (1000, 999), (2000, 999)]);
        // Another kind is not held back by the first.
        assert_eq!(t.admit(Repeated::StateRejected, 2_500_000_000), Some(0));
        // After a quiet spell the next one is logged at once, with what was held back.
        assert_eq!(t.admit(Repeated::FtAlarm, 10_000_000_000), Some(499));
    }

    #[test]
    fn flags_read_by_name() {
        use orbitrig_ipc::state_flags::{ENABLED, FAULT, FT_VALID};
        assert_eq!(FlagNames(ENABLED | FT_VALID).to_string(), "ENABLED|FT_VALID");
        assert_eq!(FlagNames(FAULT).to_string(), "FAULT");
        assert_eq!(FlagNames(0).to_string(), "-");
        assert_eq!(FlagNames(ENABLED | 0x40).to_string(), "ENABLED|0x40");
    }
}
