//! One RSI session as the bridge sees it: which sender is the KRC, whether an IPOC belongs
//! to the session, when the session ended, the KRC's late-packet counter, and the measured
//! joint state from `AIPos`.
//!
//! A session begins with the first acceptable datagram. After `krc_silence_cycles` cycles
//! without one (drives off, E-stop, RSI_OFF, the KRC's own RSI timeout, a lost link) it is
//! suspended: not live, `ENABLED` cleared, its start and correction kept. Datagrams that come
//! back within `session_end` resume it — unless their `Delay` counter went back (RSI_ON resets
//! it) or the caller finds their ASPos is not the held correction's; later ones, or those,
//! begin a new session. Within a session the sender's address is fixed (the configured `krc_address`, else the first
//! sender); the source port is not (it is ephemeral: the reply goes to each datagram's
//! own). An IPOC must be newer than the last and at most `max_ipoc_jump_cycles` IPOC steps
//! ahead (the step is the smallest advance seen this session, whatever unit the KRC counts in).
//!
//! Measured velocity: `q̇_k = q̇_{k−1} + α (Δq_k / Δt_k − q̇_{k−1})`, `α = Δt/(τ + Δt)`, a
//! first-order low-pass of the finite difference of consecutive `AIPos`, with `Δt` the
//! nominal cycle times the IPOC steps elapsed (a lost datagram spans two).

use std::net::{IpAddr, SocketAddr};

use super::rsi_xml::RobFrame;
use crate::model::robot::{AxisMap, N_JOINTS};

/// Why a datagram was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Foreign {
    /// From an address that is not the KRC's.
    Sender,
    /// IPOC not newer than the last, or too far ahead.
    Ipoc,
}

/// The session tracker.
#[derive(Debug, Clone)]
pub struct Session {
    configured_krc: Option<IpAddr>,
    max_jump: u64,
    silence_ns: u64,
    session_end_ns: u64,
    /// A suspended session that may still resume.
    suspended: bool,
    wall_cycle_ns: u64,
    filter_tau_s: f64,
    cycle_s: f64,
    axis_map: AxisMap,
    live: bool,
    krc: Option<IpAddr>,
    last_rx_ns: u64,
    last_ipoc: u64,
    ipoc_step: Option<u64>,
    /// IPO cycles the last accepted datagram's IPOC advanced (1 in a new session).
    ipo_cycles: u64,
    q_rad: [f64; N_JOINTS],
    qd_rad_s: [f64; N_JOINTS],
    have_q: bool,
    /// The AIPos before the last one and when it arrived (= the last one's at a session's start).
    prev_q_rad: [f64; N_JOINTS],
    prev_rx_ns: u64,
    delay_closed: u64,
    delay_current: u64,
    sessions: u64,
}

/// A datagram accepted into the session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Accepted {
    /// It began a new session.
    pub new_session: bool,
    /// It resumed a suspended session after this many ns of silence (0: it did not).
    pub resumed_after_ns: u64,
}

impl Session {
    /// A tracker for a KRC at `krc` (or whoever sends first), cycle `cycle_s` at wall
    /// period `wall_cycle_ns`.
    pub fn new(
        krc: Option<IpAddr>,
        max_ipoc_jump_cycles: u32,
        silence_cycles: u32,
        session_end_ns: u64,
        cycle_s: f64,
        wall_cycle_ns: u64,
        filter_tau_s: f64,
        axis_map: AxisMap,
    ) -> Self {
        Self {
            configured_krc: krc,
            max_jump: max_ipoc_jump_cycles as u64,
            silence_ns: silence_cycles as u64 * wall_cycle_ns,
            session_end_ns,
            suspended: false,
            wall_cycle_ns: wall_cycle_ns.max(1),
            filter_tau_s,
            cycle_s,
            axis_map,
            live: false,
            krc,
            last_rx_ns: 0,
            last_ipoc: 0,
            ipoc_step: None,
            ipo_cycles: 1,
            q_rad: [0.0; N_JOINTS],
            qd_rad_s: [0.0; N_JOINTS],
            have_q: false,
            prev_q_rad: [0.0; N_JOINTS],
            prev_rx_ns: 0,
            delay_closed: 0,
            delay_current: 0,
            sessions: 0,
        }
    }

    /// Whether a session is running.
    pub fn live(&self) -> bool {
        self.live
    }

    /// The KRC's address while a session runs.
    pub fn krc(&self) -> Option<IpAddr> {
        self.krc
    }

    /// Sessions begun so far.
    pub fn sessions(&self) -> u64 {
        self.sessions
    }

    /// Suspends the session if the KRC has been silent too long, and ends a suspended one
    /// after `session_end`; true if it was just suspended.
    pub fn check_silence(&mut self, now_ns: u64) -> bool {
        let silent_ns = now_ns.saturating_sub(self.last_rx_ns);
        if self.suspended && silent_ns > self.session_end_ns {
            self.end();
        }
        if self.live && silent_ns > self.silence_ns {
            self.live = false;
            self.suspended = true;
            self.qd_rad_s = [0.0; N_JOINTS];
            return true;
        }
        false
    }

    /// Whether a suspended session may still resume.
    pub fn suspended(&self) -> bool {
        self.suspended
    }

    /// The suspended session is over: the next datagram begins a new one.
    pub fn end(&mut self) {
        if self.suspended {
            self.suspended = false;
            self.delay_closed += self.delay_current;
            self.delay_current = 0;
            if self.configured_krc.is_none() {
                self.krc = None;
            }
        }
    }

    /// Whether `from` may be the KRC (before parsing: a stranger's bytes are not read).
    pub fn sender_ok(&self, from: &SocketAddr) -> bool {
        self.krc.is_none_or(|k| k == from.ip())
    }

    /// Takes a parsed datagram from `from` received at `now_ns`. `held_start(aspos)` says
    /// whether a datagram's ASPos is where the suspended session's correction holds the robot
    /// (start + the last AK): if not, the KRC switched RSI on anew, elsewhere.
    pub fn accept(
        &mut self,
        frame: &RobFrame,
        from: &SocketAddr,
        now_ns: u64,
        held_start: impl Fn(&[f64; N_JOINTS]) -> bool,
    ) -> Result<Accepted, Foreign> {
        self.check_silence(now_ns);
        if !self.sender_ok(from) {
            return Err(Foreign::Sender);
        }
        // RSI_ON resets the KRC's late-packet counter: a smaller one is a new session.
        if self.suspended
            && (frame.delay.is_some_and(|d| d < self.delay_current) || !held_start(&frame.aspos_deg))
        {
            self.end();
        }
        let resumed_after_ns = if self.suspended { now_ns.saturating_sub(self.last_rx_ns).max(1) } else { 0 };
        let new_session = !self.live && !self.suspended;
        let mut steps = 1u64;
        if !new_session {
            if frame.ipoc <= self.last_ipoc {
                return Err(Foreign::Ipoc);
            }
            let d = frame.ipoc - self.last_ipoc;
            if let Some(step) = self.ipoc_step {
                // After a silence the IPOC has advanced by the cycles that passed, too.
                let silent_cycles = resumed_after_ns / self.wall_cycle_ns;
                if d > step.saturating_mul(self.max_jump.saturating_add(silent_cycles)) {
                    return Err(Foreign::Ipoc);
                }
                steps = (d as f64 / step as f64).round().max(1.0) as u64;
            }
            self.ipoc_step = Some(self.ipoc_step.map_or(d, |s| s.min(d)));
        } else {
            self.krc = Some(from.ip());
            self.ipoc_step = None;
            self.sessions += 1;
            self.delay_current = 0;
        }
        self.live = true;
        self.suspended = false;
        self.last_ipoc = frame.ipoc;
        let previous_rx_ns = self.last_rx_ns;
        self.last_rx_ns = now_ns;
        if let Some(d) = frame.delay {
            // Cumulative within a session; a decrease is a counter the KRC reset.
            if d < self.delay_current {
                self.delay_closed += self.delay_current;
            }
            self.delay_current = d;
        }
        let q = self.axis_map.q_rad_from_axes_deg(&frame.aipos_deg);
        let continuous = !(new_session || resumed_after_ns > 0 || !self.have_q);
        (self.prev_q_rad, self.prev_rx_ns) =
            if continuous { (self.q_rad, previous_rx_ns) } else { (q, now_ns) };
        if !continuous {
            self.qd_rad_s = [0.0; N_JOINTS];
        } else {
            let dt = steps as f64 * self.cycle_s;
            let alpha = dt / (self.filter_tau_s + dt);
            for i in 0..N_JOINTS {
                let raw = (q[i] - self.q_rad[i]) / dt;
                self.qd_rad_s[i] += alpha * (raw - self.qd_rad_s[i]);
            }
        }
        self.q_rad = q;
        self.have_q = true;
        self.ipo_cycles = steps;
        Ok(Accepted { new_session, resumed_after_ns })
    }

    /// IPO cycles the last accepted datagram's IPOC advanced over the one before (1 in a
    /// new session): the KRC's own clock, free of the network's and our wake-up jitter.
    pub fn ipo_cycles(&self) -> u64 {
        self.ipo_cycles
    }

    /// Measured joint positions (rad), from the last AIPos.
    pub fn q_rad(&self) -> &[f64; N_JOINTS] {
        &self.q_rad
    }

    /// Measured joint positions (rad) at `t_ns`, between the last two AIPos by their
    /// arrival times (each stands for the KRC's measurement of its cycle); clamped to that
    /// span, never extrapolated. The F/T reading the bridge pairs with AIPos is up to a
    /// record period older than the datagram, and at 1 rad/s the SITS's wrench turns
    /// ~0.14 N per ms: a state's q and wrench must be of one instant for Eq. 9.
    pub fn q_rad_at(&self, t_ns: u64) -> [f64; N_JOINTS] {
        let (t0, t1) = (self.prev_rx_ns, self.last_rx_ns);
        if t_ns >= t1 || t1 <= t0 {
            return self.q_rad;
        }
        let s = t_ns.saturating_sub(t0) as f64 / (t1 - t0) as f64;
        core::array::from_fn(|i| self.prev_q_rad[i] + s * (self.q_rad[i] - self.prev_q_rad[i]))
    }

    /// Arrival time of the last accepted datagram (ns).
    pub fn last_rx_ns(&self) -> u64 {
        self.last_rx_ns
    }

    /// Measured joint velocities (rad/s), filtered; zero outside a session.
    pub fn qd_rad_s(&self) -> &[f64; N_JOINTS] {
        &self.qd_rad_s
    }

    /// Whether a measurement exists.
    pub fn has_measurement(&self) -> bool {
        self.have_q
    }

    /// Late packets the KRC counted, summed over sessions.
    pub fn peer_late_packets(&self) -> u64 {
        self.delay_closed + self.delay_current
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bridge::kuka::rsi_xml::parse_rob;

    fn frame(a1: f64, delay: u64, ipoc: u64) -> RobFrame {
        let doc = format!(
            "<Rob Type=\"KUKA\"><AIPos A1=\"{a1}\" A2=\"-90\" A3=\"90\" A4=\"0\" A5=\"0\" A6=\"0\"/>\
             <ASPos A1=\"0\" A2=\"-90\" A3=\"90\" A4=\"0\" A5=\"0\" A6=\"0\"/><Delay D=\"{delay}\"/><IPOC>{ipoc}</IPOC></Rob>"
        );
        parse_rob(doc.as_bytes(), "KUKA").unwrap()
    }

    const MAP: AxisMap = AxisMap { sign: [-1.0, 1.0, 1.0, -1.0, 1.0, -1.0], offset_deg: [0.0; 6] };
    const MS: u64 = 1_000_000;

    fn session(tau: f64) -> Session {
        Session::new(None, 10, 5, 200 * MS, 0.004, 4 * MS, tau, MAP)
    }

    #[test]
    fn sender_ipoc_and_silence() {
        let mut s = session(0.0);
        let krc: SocketAddr = "10.0.0.2:6008".parse().unwrap();
        let other: SocketAddr = "10.0.0.3:6008".parse().unwrap();
        assert_eq!(
            s.accept(&frame(0.0, 0, 100), &krc, 0, |_| true),
            Ok(Accepted { new_session: true, resumed_after_ns: 0 })
        );
        // Another port of the KRC is fine (ephemeral), another host is not.
        assert_eq!(
            s.accept(&frame(0.0, 0, 104), &"10.0.0.2:7000".parse().unwrap(), 4 * MS, |_| true),
            Ok(Accepted { new_session: false, resumed_after_ns: 0 })
        );
        assert_eq!(s.accept(&frame(0.0, 0, 108), &other, 8 * MS, |_| true), Err(Foreign::Sender));
        // Old, repeated and far-ahead IPOCs are foreign; step 4 learned, 10 steps allowed.
        assert_eq!(s.accept(&frame(0.0, 0, 104), &krc, 8 * MS, |_| true), Err(Foreign::Ipoc));
        assert_eq!(s.accept(&frame(0.0, 0, 50), &krc, 8 * MS, |_| true), Err(Foreign::Ipoc));
        assert_eq!(s.accept(&frame(0.0, 0, 104 + 44), &krc, 8 * MS, |_| true), Err(Foreign::Ipoc));
        assert!(s.accept(&frame(0.0, 0, 112), &krc, 8 * MS, |_| true).is_ok());
        // 5 cycles of silence suspend it (the caller clears ENABLED); another host is still
        // not the KRC while the session may resume ...
        assert!(!s.check_silence(8 * MS + 20 * MS));
        assert!(s.check_silence(8 * MS + 21 * MS));
        assert!(!s.live() && s.suspended());
        assert_eq!(s.accept(&frame(0.0, 0, 7), &other, 40 * MS, |_| true), Err(Foreign::Sender));
        // ... and after `session_end` (200 ms) it is over: the next datagram, from anyone,
        // begins a new one.
        s.check_silence(8 * MS + 201 * MS);
        assert!(!s.suspended());
        assert_eq!(s.accept(&frame(0.0, 0, 7), &other, 210 * MS, |_| true), Ok(NEW));
        assert_eq!(s.sessions(), 2);
    }

    const NEW: Accepted = Accepted { new_session: true, resumed_after_ns: 0 };

    /// The KRC adds AK to where RSI was switched on: datagrams after a short silence (a lost
    /// link) continue the session and its start; a Delay counter that went back, an ASPos
    /// that is not the held correction's, or a silence longer than `session_end` mean RSI_ON
    /// anew, with a new start.
    #[test]
    fn a_short_silence_resumes_a_reset_delay_or_another_aspos_begins_anew() {
        let krc: SocketAddr = "10.0.0.2:6008".parse().unwrap();
        let mut s = session(0.0);
        s.accept(&frame(0.0, 3, 100), &krc, 0, |_| true).unwrap();
        s.accept(&frame(0.0, 3, 104), &krc, 4 * MS, |_| true).unwrap();
        assert!(s.check_silence(30 * MS));
        // 52 ms later the IPOC is 13 cycles on, beyond the 10 allowed in a running session.
        let r = s.accept(&frame(0.0, 3, 156), &krc, 56 * MS, |_| true);
        assert_eq!(r, Ok(Accepted { new_session: false, resumed_after_ns: 52 * MS }));
        assert!(s.live() && !s.suspended());
        assert_eq!(s.sessions(), 1);
        // Delay back to 0: RSI was switched on again.
        assert!(s.check_silence(56 * MS + 21 * MS));
        assert_eq!(s.accept(&frame(0.0, 0, 200), &krc, 100 * MS, |_| true), Ok(NEW));
        assert_eq!(s.peer_late_packets(), 3, "the first session's 3 late packets are kept");
        // ASPos elsewhere than the held correction: a new session too.
        assert!(s.check_silence(100 * MS + 21 * MS));
        assert_eq!(s.accept(&frame(0.0, 0, 240), &krc, 140 * MS, |_| false), Ok(NEW));
        assert_eq!(s.sessions(), 3);
    }

    #[test]
    fn a_configured_krc_is_the_only_sender() {
        let mut s = Session::new(Some("10.0.0.2".parse().unwrap()), 10, 5, 200 * MS, 0.004, 4 * MS, 0.0, MAP);
        assert_eq!(
            s.accept(&frame(0.0, 0, 1), &"10.0.0.3:1".parse().unwrap(), 0, |_| true),
            Err(Foreign::Sender)
        );
        assert!(s.accept(&frame(0.0, 0, 1), &"10.0.0.2:1".parse().unwrap(), 0, |_| true).is_ok());
    }

    #[test]
    fn velocity_is_the_filtered_difference_and_delay_sums_over_sessions() {
        let krc: SocketAddr = "10.0.0.2:1".parse().unwrap();
        // Unfiltered: A1 +0.4 deg per 4 ms cycle = 100 deg/s, i.e. q1 = -100 deg/s.
        let mut s = session(0.0);
        s.accept(&frame(0.0, 2, 4), &krc, 0, |_| true).unwrap();
        s.accept(&frame(0.4, 3, 8), &krc, 4 * MS, |_| true).unwrap();
        assert!((s.qd_rad_s()[0].to_degrees() + 100.0).abs() < 1e-9, "{:?}", s.qd_rad_s());
        // A lost datagram: IPOC 16 after 8 is two cycles, 0.8 deg over 8 ms is 100 deg/s again.
        s.accept(&frame(1.2, 3, 16), &krc, 12 * MS, |_| true).unwrap();
        assert!((s.qd_rad_s()[0].to_degrees() + 100.0).abs() < 1e-9);
        assert_eq!(s.peer_late_packets(), 3);
        // Suspended, then over (session_end 200 ms): a new session counts from its own 0.
        assert!(s.check_silence(100 * MS));
        s.check_silence(300 * MS);
        s.accept(&frame(1.2, 5, 1), &krc, 300 * MS, |_| true).unwrap();
        assert_eq!(s.peer_late_packets(), 8);
        // Filtered with tau = 3 cycles: a constant speed is approached, first step a quarter of it.
        let mut f = session(0.012);
        f.accept(&frame(0.0, 0, 4), &krc, 0, |_| true).unwrap();
        f.accept(&frame(0.4, 0, 8), &krc, 4 * MS, |_| true).unwrap();
        assert!((f.qd_rad_s()[0].to_degrees() + 25.0).abs() < 1e-9);
        for k in 2..200u64 {
            f.accept(&frame(0.4 * k as f64, 0, 4 + 4 * k), &krc, 4 * k * MS, |_| true).unwrap();
        }
        assert!((f.qd_rad_s()[0].to_degrees() + 100.0).abs() < 1e-6);
    }

    /// q at an instant between the last two AIPos is interpolated by their arrival times,
    /// clamped to that span; a new session has no span yet.
    #[test]
    fn q_at_an_instant_between_the_last_two_measurements() {
        let mut s = session(0.0);
        let krc: SocketAddr = "10.0.0.2:6008".parse().unwrap();
        s.accept(&frame(1.0, 0, 100), &krc, 10 * MS, |_| true).unwrap();
        // One measurement: q wherever asked.
        assert_eq!(s.q_rad_at(9 * MS), *s.q_rad());
        s.accept(&frame(2.0, 0, 104), &krc, 14 * MS, |_| true).unwrap();
        let a1 = |q: [f64; N_JOINTS]| -q[0].to_degrees(); // A1 runs opposite to q1 here
        assert!((a1(s.q_rad_at(13 * MS)) - 1.75).abs() < 1e-12);
        assert!((a1(s.q_rad_at(10 * MS)) - 1.0).abs() < 1e-12);
        assert!((a1(s.q_rad_at(5 * MS)) - 1.0).abs() < 1e-12, "never before the span");
        assert!((a1(s.q_rad_at(20 * MS)) - 2.0).abs() < 1e-12, "never past the newest");
        // After a silence that suspended the session, the span starts afresh.
        assert!(s.check_silence(60 * MS));
        s.accept(&frame(3.0, 0, 160), &krc, 70 * MS, |_| true).unwrap();
        assert!((a1(s.q_rad_at(40 * MS)) - 3.0).abs() < 1e-12);
    }
}
