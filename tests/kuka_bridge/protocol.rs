//! The RSI exchange against a scripted KRC and a scripted daemon: replies, corrections,
//! measured state, stale holds, the step bound and the stop on SIGTERM.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use orbitrig_ipc::state_flags;

use crate::runtime_support::{Disturbed, undisturbed};
use crate::support::*;

/// The daemon's test motion: q_i(t) = HOME_i + amplitude sin(ω t + i) (slow: 8 deg/s peak).
fn motion(t: f64) -> ([f64; 6], [f64; 6], [f64; 6]) {
    let (a, w) = (4f64.to_radians(), 2.0);
    let home = q_of_axes(&HOME_DEG);
    (
        core::array::from_fn(|i| home[i] + a * (w * t + i as f64).sin()),
        core::array::from_fn(|i| a * w * (w * t + i as f64).cos()),
        core::array::from_fn(|i| -a * w * w * (w * t + i as f64).sin()),
    )
}

/// A daemon thread publishing `motion` at `rate_hz` until `stop`; t = 0 at `t0_ns`.
fn daemon_thread(
    prefix: String,
    rate_hz: f64,
    t0_ns: u64,
    stop: Arc<AtomicBool>,
    pause: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut d = Daemon::open(&prefix);
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        while !stop.load(Ordering::Relaxed) {
            if !pause.load(Ordering::Relaxed) {
                let t = (now_ns() - t0_ns) as f64 * 1e-9;
                let (q, qd, qdd) = motion(t);
                d.publish(q, qd, qdd);
            }
            std::thread::sleep(period);
        }
    })
}

/// Runs a KRC at 4 ms for `cycles`, the robot following the correction exactly; returns
/// (send time, IPOC text, reply) per cycle.
fn run_krc(krc: &Krc, start: &[f64; 6], first_ipoc: u64, cycles: usize) -> Vec<(u64, String, Option<Sen>)> {
    let mut out = Vec::new();
    let mut commanded = *start;
    let mut next = Instant::now();
    for k in 0..cycles {
        // Leading zeros: the reply must carry the IPOC verbatim.
        let ipoc = format!("{:010}", first_ipoc + 4 * k as u64);
        let t = now_ns();
        let reply = krc.exchange(rob(&commanded, start, 0, &ipoc).as_bytes(), Duration::from_millis(3));
        let sen = reply
            .as_deref()
            .map(|r| parse_sen(r).unwrap_or_else(|| panic!("not a Sen: {}", String::from_utf8_lossy(r))));
        if let Some(s) = &sen {
            assert_eq!(s.ipoc, ipoc, "IPOC echoed verbatim");
            assert_eq!(s.sen_type, "ImFree");
            commanded = core::array::from_fn(|i| start[i] + s.ak[i]);
        }
        out.push((t, ipoc, sen));
        next += Duration::from_millis(4);
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    out
}

fn setup(tag: &str, wide_step: bool, extra: &[(&str, &str)]) -> (String, Guard, Krc) {
    let prefix = prefix(tag);
    // A wide step bound: a stall of this test's KRC thread (the real one does not stall)
    // must not fault; the bound itself is tested below.
    let wide = [(
        "max_step_deg = [0.62, 0.49, 0.62, 1.25, 1.18, 1.55]",
        "max_step_deg = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]",
    )];
    let mut replace = vec![
        // The tests below begin new RSI sessions after 100 ms of silence.
        ("session_end_ms = 1000.0", "session_end_ms = 50.0"),
    ];
    if wide_step {
        replace.extend_from_slice(&wide);
    }
    replace.extend_from_slice(extra);
    let config = bridge_config(tag, &replace);
    let rsi: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let bridge = spawn_bridge(&prefix, &config, rsi, &["--no-netft"]);
    let krc = Krc::new(rsi);
    (prefix, bridge, krc)
}

/// At 1 kHz and at 250 Hz: every datagram answered to its source port with its IPOC, the
/// correction is the daemon's position (axis map applied) at about the time it applies,
/// and the state carries q from AIPos with the KR60's signs.
#[test]
fn the_correction_follows_the_daemon_at_1_khz_and_250_hz() {
    let _one_at_a_time = real_time_run();
    for rate_hz in [1000.0, 250.0] {
        undisturbed(&format!("follow at {rate_hz} Hz"), || follow_once(rate_hz));
    }
}

/// One run of [`the_correction_follows_the_daemon_at_1_khz_and_250_hz`] at `rate_hz`;
/// `Disturbed` when the correction left the curve while the bridge held a stale setpoint:
/// the scripted daemon thread was not scheduled in time (a host stall of this VM), and the
/// bridge rightly held. A correction off the curve without a stale hold fails the test.
fn follow_once(rate_hz: f64) -> Result<(), Disturbed> {
    let (prefix, bridge, krc) = setup(&format!("follow{}", rate_hz as u32), true, &[]);
    let first = first_reply(&krc, 1000);
    std::thread::sleep(Duration::from_millis(100)); // that session ends: a fresh one below
    let t0 = now_ns();
    let (stop, pause) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
    let daemon = daemon_thread(prefix.clone(), rate_hz, t0, stop.clone(), pause);
    let mut observer = Daemon::open(&prefix);
    // The daemon's motion starts at HOME + a sin(i): the KRL program held that pose when
    // RSI was switched on.
    let start = axes_of_q(&motion(0.0).0);
    let log = run_krc(&krc, &start, first + 1_000_000, 500);
    stop.store(true, Ordering::SeqCst);
    daemon.join().unwrap();
    let answered = log.iter().filter(|(_, _, s)| s.is_some()).count();
    assert!(answered >= 490, "{answered} of 500 answered within 3 ms at {rate_hz} Hz");
    // Each correction is the motion at some time near its datagram: one cycle of lead, the
    // bridge's playback `setpoint_delay_ms` (8) behind ± its dead band (2), at most
    // `playout::MAX_LAG_NS` (20) further behind after stalls, the daemon's own period:
    // within 2e-3 deg of the curve in [-35, +10] ms.
    let mut worst: f64 = 0.0;
    for (t, _, sen) in log.iter().skip(100) {
        let Some(s) = sen else { continue };
        let best = (-350..=100)
            .map(|k| {
                let tau = (*t as f64 - t0 as f64) * 1e-9 + k as f64 * 1e-4;
                let a = axes_of_q(&motion(tau).0);
                (0..6).map(|i| (s.ak[i] - (a[i] - start[i])).abs()).fold(0.0, f64::max)
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(best);
    }
    // The measured state: q from AIPos through the axis map, the setpoint behind the correction.
    let st = observer.drain().expect("states");
    let last_cmd: [f64; 6] = {
        let s = log.iter().rev().find_map(|(_, _, s)| s.clone()).unwrap();
        core::array::from_fn(|i| start[i] + s.ak[i])
    };
    // The last AIPos sent is the commanded position of the cycle before the last reply.
    let q = q_of_axes(&last_cmd);
    let err = (0..6).map(|i| (st.q_rad[i] - q[i]).abs()).fold(0.0, f64::max);
    assert!(err < 0.5f64.to_radians(), "state q {:?} vs AIPos {:?}", st.q_rad, q);
    assert!(st.last_setpoint_sequence > 0);
    let enabled = observer.states.iter().filter(|s| s.status_flags & state_flags::ENABLED != 0).count();
    assert!(enabled > 0 && observer.states.iter().all(|s| s.status_flags & state_flags::FAULT == 0));
    bridge.signal("TERM");
    let out = bridge.wait(Duration::from_secs(20));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = report(&out);
    assert_eq!(r["refused"], 0, "{r}");
    assert_eq!(r["rsi_rejected"], 0, "{r}");
    if worst >= 2e-3 && r["stale_holds"].as_u64().unwrap() > 0 {
        return Err(Disturbed(format!("{worst} deg off the curve after {} stale holds", r["stale_holds"])));
    }
    assert!(worst < 2e-3, "correction off the daemon's curve by {worst} deg at {rate_hz} Hz: {r}");
    Ok(())
}

/// Stale setpoints: the correction is held (HOLDING_STALE); when the daemon comes back
/// elsewhere the bridge waits (not re-synced), and it follows again without a jump once the
/// setpoints continue from the held position. A jump while following is refused: FAULT.
#[test]
fn stale_setpoints_hold_and_a_jump_is_never_sent() {
    let _one_at_a_time = real_time_run();
    // This scripted daemon publishes one position per exchange (q̇ = q̈ = 0), so it is played
    // back without the jitter buffer's delay: each reply answers the newest setpoint.
    let (prefix, bridge, krc) =
        setup("stale", false, &[("setpoint_delay_ms = 8.0", "setpoint_delay_ms = 0.0")]);
    let first = first_reply(&krc, 10);
    std::thread::sleep(Duration::from_millis(100));
    let mut daemon = Daemon::open(&prefix);
    let start = HOME_DEG;
    let mut ipoc = first + 1_000_000;
    let mut cycle = |daemon: &mut Daemon, q_deg: Option<[f64; 6]>| -> Sen {
        if let Some(a) = q_deg {
            daemon.publish(q_of_axes(&a), [0.0; 6], [0.0; 6]);
        }
        let mut s = None;
        for _ in 0..3 {
            // A retry is a new IPO cycle (the same IPOC again would be a foreign one).
            ipoc += 4;
            if let Some(r) =
                krc.exchange(rob(&start, &start, 0, &ipoc.to_string()).as_bytes(), Duration::from_millis(50))
            {
                s = parse_sen(&r);
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(4));
        daemon.drain();
        s.expect("answered")
    };
    // Follow a ramp of A1 at 0.1 deg per cycle.
    let mut a = start;
    for _ in 0..50 {
        a[0] += 0.1;
        cycle(&mut daemon, Some(a));
    }
    let held = cycle(&mut daemon, Some(a)).ak;
    assert!((held[0] - 5.0).abs() < 1e-6, "{held:?}");
    // Silence: after 5 cycles the correction is held and HOLDING_STALE set.
    for _ in 0..10 {
        assert_eq!(cycle(&mut daemon, None).ak, held);
    }
    let st = daemon.drain().unwrap();
    assert_ne!(st.status_flags & state_flags::HOLDING_STALE, 0, "{:#x}", st.status_flags);
    // The daemon returns 3 deg further: held, not re-synced (ENABLED cleared), no jump.
    let mut ahead = a;
    ahead[0] += 3.0;
    for _ in 0..10 {
        assert_eq!(cycle(&mut daemon, Some(ahead)).ak, held);
    }
    assert_eq!(daemon.drain().unwrap().status_flags & state_flags::ENABLED, 0);
    // From the held position on: follows again, steps within the bound.
    let mut prev = held;
    let mut b = a;
    for _ in 0..20 {
        b[0] += 0.2;
        let s = cycle(&mut daemon, Some(b));
        assert!((s.ak[0] - prev[0]).abs() <= 0.62 + 1e-9, "{prev:?} -> {:?}", s.ak);
        prev = s.ak;
    }
    assert!((prev[0] - (b[0] - start[0])).abs() < 1e-6, "following again: {prev:?}");
    let st = daemon.drain().unwrap();
    assert_eq!(st.status_flags & (state_flags::ENABLED | state_flags::HOLDING_STALE), state_flags::ENABLED);
    // A jump of 2 deg while following: never sent, FAULT.
    let mut jump = b;
    jump[2] += 2.0;
    for _ in 0..5 {
        assert_eq!(cycle(&mut daemon, Some(jump)).ak, prev);
    }
    let st = daemon.drain().unwrap();
    assert_ne!(st.status_flags & state_flags::FAULT, 0);
    assert_eq!(st.status_flags & state_flags::ENABLED, 0);
    bridge.signal("INT");
    let r = report(&bridge.wait(Duration::from_secs(20)));
    assert!(r["refused"].as_u64().unwrap() >= 1 && r["stale_holds"].as_u64().unwrap() >= 1, "{r}");
}

/// SIGTERM: the bridge keeps answering with the held correction while the KRC sends, at
/// most about 1 s, then exits 0; the states it publishes meanwhile have ENABLED cleared.
#[test]
fn sigterm_answers_with_the_held_correction_then_exits() {
    let _one_at_a_time = real_time_run();
    let (prefix, mut bridge, krc) = setup("term", true, &[]);
    let first = first_reply(&krc, 100);
    let mut daemon = Daemon::open(&prefix);
    let mut ipoc = first;
    let mut a = HOME_DEG;
    let mut last = None;
    for _ in 0..50 {
        a[4] += 0.05;
        daemon.publish(q_of_axes(&a), [0.0; 6], [0.0; 6]);
        ipoc += 4;
        if let Some(r) = krc
            .exchange(rob(&HOME_DEG, &HOME_DEG, 0, &ipoc.to_string()).as_bytes(), Duration::from_millis(20))
        {
            last = parse_sen(&r);
        }
        std::thread::sleep(Duration::from_millis(4));
    }
    assert!(last.is_some(), "replies");
    bridge.signal("TERM");
    // The KRC goes on sending (and the daemon too): the held correction comes back each time.
    let mut after = Vec::new();
    let t = Instant::now();
    while bridge.try_status().is_none() && t.elapsed() < Duration::from_secs(10) {
        a[4] += 0.05;
        daemon.publish(q_of_axes(&a), [0.0; 6], [0.0; 6]);
        ipoc += 4;
        if let Some(r) =
            krc.exchange(rob(&HOME_DEG, &HOME_DEG, 0, &ipoc.to_string()).as_bytes(), Duration::from_millis(4))
        {
            after.push(parse_sen(&r).unwrap().ak);
        }
    }
    assert!(after.len() > 10, "answered {} datagrams after SIGTERM", after.len());
    // Once the signal is taken (on a loaded machine the signal thread may run some cycles
    // late), the correction is held although the daemon moves on, until the bridge exits.
    let held = after[after.len() - 1];
    let tail = after.iter().rev().take_while(|a| **a == held).count();
    assert!(tail >= 10, "held while stopping: the last {tail} replies equal; {after:?}");
    let states: Vec<_> = {
        daemon.drain();
        daemon.states.iter().rev().take(5).copied().collect()
    };
    assert!(
        states.iter().all(|s| s.status_flags & state_flags::ENABLED == 0),
        "ENABLED cleared while stopping"
    );
    let out = bridge.wait(Duration::from_secs(10));
    assert!(out.status.success());
    assert!(report(&out)["replies"].as_u64().unwrap() > 60);
}
