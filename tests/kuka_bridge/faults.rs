//! Bad input on the RSI port: malformed XML, a foreign IPOC, the wrong Type, a datagram from
//! another address, arbitrary bytes. Each is rejected and counted, never answered, never a
//! panic; the KRC's own bad datagrams set FAULT; every reply that does go out is a valid
//! correction for a datagram that was valid.

use std::collections::HashSet;
use std::net::SocketAddr;
use std::time::Duration;

use orbitrig_ipc::state_flags;

use crate::support::*;

#[test]
fn bad_datagrams_are_rejected_counted_and_never_answered() {
    let _one_at_a_time = real_time_run();
    let prefix = prefix("faults");
    // The KRC's address configured, and a long silence timeout: a stall of this test must
    // not end the session (after which any sender may begin the next one).
    let config = bridge_config(
        "faults",
        &[
            ("fault_clear_cycles = 250", "fault_clear_cycles = 25"),
            ("# krc_address = \"192.168.1.10\"", "krc_address = \"127.0.0.1\""),
            ("krc_silence_cycles = 5", "krc_silence_cycles = 100"),
        ],
    );
    let rsi: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let bridge = spawn_bridge(&prefix, &config, rsi, &["--no-netft"]);
    let krc = Krc::new(rsi);
    let mut daemon = Daemon::open(&prefix);
    let mut ipoc = first_reply(&krc, 5000);
    let mut valid: HashSet<String> = HashSet::new();
    let good = |ipoc: u64| rob(&HOME_DEG, &HOME_DEG, 0, &ipoc.to_string());
    // A stranger on another loopback address, during the session.
    let stranger = Krc::from("127.0.0.2:0", rsi);
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let mut bad_from_krc = 0u64;
    let mut bad_from_stranger = 0u64;
    for k in 0..400u64 {
        ipoc += 4;
        let doc = good(ipoc);
        match k % 8 {
            // Malformed: cut short, or bytes flipped.
            1 => {
                krc.send(&doc.as_bytes()[..(next() as usize % doc.len())]);
                bad_from_krc += 1;
            }
            2 => {
                let mut b = doc.clone().into_bytes();
                let i = next() as usize % b.len();
                b[i] = b'<';
                // A flipped byte may still leave a valid document (inside a number it cannot).
                if orbitrig::bridge::kuka::rsi_xml::parse_rob(&b, "KUKA").is_err() {
                    bad_from_krc += 1;
                } else {
                    valid.insert(ipoc.to_string());
                }
                krc.send(&b);
            }
            // The wrong Type.
            3 => {
                krc.send(doc.replace("Type=\"KUKA\"", "Type=\"ABB\"").as_bytes());
                bad_from_krc += 1;
            }
            // A foreign IPOC: an old one (a delayed duplicate).
            4 => {
                krc.send(good(ipoc - 400).as_bytes());
                bad_from_krc += 1;
            }
            // Arbitrary bytes.
            5 => {
                let n = 1 + next() as usize % 300;
                let b: Vec<u8> = (0..n).map(|_| next() as u8).collect();
                krc.send(&b);
                bad_from_krc += 1;
            }
            // A valid document from another address.
            6 => {
                stranger.send(doc.as_bytes());
                bad_from_stranger += 1;
            }
            _ => {
                krc.send(doc.as_bytes());
                valid.insert(ipoc.to_string());
            }
        }
        std::thread::sleep(Duration::from_millis(4));
    }
    let replies = krc.replies(Duration::from_millis(200));
    assert!(stranger.replies(Duration::from_millis(10)).is_empty(), "the stranger got an answer");
    let mut answered = 0;
    for r in &replies {
        let s = parse_sen(r).unwrap_or_else(|| panic!("not a valid reply: {}", String::from_utf8_lossy(r)));
        assert!(valid.contains(&s.ipoc), "answered a datagram that was not valid (IPOC {})", s.ipoc);
        assert!(s.ak.iter().all(|a| a.abs() < 1e-9), "no setpoint: the correction stays 0");
        answered += 1;
    }
    assert!(
        answered as f64 >= 0.9 * valid.len() as f64,
        "{answered} of {} valid datagrams answered",
        valid.len()
    );
    let st = daemon.drain().expect("states");
    assert_eq!(st.rejected_inputs, bad_from_krc + bad_from_stranger, "every rejection counted");
    assert!(
        daemon.states.iter().any(|s| s.status_flags & state_flags::FAULT != 0),
        "the KRC's bad datagrams fault"
    );
    // Good datagrams only from now on: the fault clears after its hold.
    for _ in 0..60 {
        ipoc += 4;
        krc.exchange(good(ipoc).as_bytes(), Duration::from_millis(20));
        std::thread::sleep(Duration::from_millis(4));
    }
    let st = daemon.drain().unwrap();
    assert_eq!(st.status_flags & state_flags::FAULT, 0, "{:#x}", st.status_flags);
    bridge.signal("TERM");
    let out = bridge.wait(Duration::from_secs(20));
    assert!(out.status.success());
    let r = report(&out);
    assert_eq!(r["rsi_rejected"].as_u64().unwrap(), bad_from_krc + bad_from_stranger, "{r}");
    assert_eq!(r["rsi_rejected_from_krc"].as_u64().unwrap(), bad_from_krc, "{r}");
}

/// The KRC stops sending (drives off): the session ends and ENABLED is cleared, while the
/// bridge keeps publishing the last measurement so the daemon sees a disabled robot, not a
/// silent bridge. Late packets the KRC counts (`<Delay>`) reach the state.
#[test]
fn a_silent_krc_clears_enabled_and_delay_is_surfaced() {
    let _one_at_a_time = real_time_run();
    let prefix = prefix("silent");
    let config = bridge_config("silent", &[]);
    let rsi: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let bridge = spawn_bridge(&prefix, &config, rsi, &["--no-netft"]);
    let krc = Krc::new(rsi);
    let mut daemon = Daemon::open(&prefix);
    let mut ipoc = first_reply(&krc, 1);
    for d in 0..50u64 {
        ipoc += 4;
        krc.exchange(
            rob(&HOME_DEG, &HOME_DEG, d / 10, &ipoc.to_string()).as_bytes(),
            Duration::from_millis(20),
        );
        std::thread::sleep(Duration::from_millis(4));
    }
    let st = daemon.drain().unwrap();
    assert_ne!(st.status_flags & state_flags::ENABLED, 0);
    assert_eq!(st.peer_late_packets, 4);
    let n = daemon.states.len();
    std::thread::sleep(Duration::from_millis(300));
    let st = daemon.drain().unwrap();
    assert!(daemon.states.len() > n + 10, "states go on while the KRC is silent");
    assert_eq!(st.status_flags & state_flags::ENABLED, 0, "{:#x}", st.status_flags);
    assert_eq!(st.qd_rad_s, [0.0; 6]);
    let home = q_of_axes(&HOME_DEG);
    assert!((0..6).all(|i| (st.q_rad[i] - home[i]).abs() < 1e-6));
    drop(bridge);
}

/// After a short silence (a lost link, a stalled host) the KRC still adds AK to where RSI was
/// switched on: the bridge resumes the same session and its correction — a reset to 0 would
/// drive the robot back to the RSI start. After RSI_ON anew (a silence beyond
/// `session_end_ms`, the robot standing where the correction held it, Delay from 0) the
/// correction starts from the new start: 0 where the robot stands.
#[test]
fn a_short_silence_resumes_the_correction_and_rsi_on_anew_restarts_it() {
    let _one_at_a_time = real_time_run();
    let prefix = prefix("resume");
    let config = bridge_config("resume", &[("session_end_ms = 1000.0", "session_end_ms = 400.0")]);
    let rsi: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let bridge = spawn_bridge(&prefix, &config, rsi, &["--no-netft"]);
    let krc = Krc::new(rsi);
    let mut daemon = Daemon::open(&prefix);
    let mut ipoc = first_reply(&krc, 1);
    // One KRC cycle: the robot at start + AK, the daemon's setpoint A1 = `a1` deg off HOME.
    let mut cycle = |ipoc: u64, start: &[f64; 6], ak: &mut [f64; 6], delay: u64, a1: f64| {
        let commanded: [f64; 6] = core::array::from_fn(|i| start[i] + ak[i]);
        let mut target = HOME_DEG;
        target[0] += a1;
        daemon.publish(q_of_axes(&target), [0.0; 6], [0.0; 6]);
        let doc = rob(&commanded, &commanded, delay, &ipoc.to_string());
        if let Some(r) = krc.exchange(doc.as_bytes(), Duration::from_millis(20)) {
            *ak = parse_sen(&r).unwrap().ak;
        }
        std::thread::sleep(Duration::from_millis(4));
    };
    let start = HOME_DEG;
    let mut ak = [0.0; 6];
    for k in 0..60 {
        ipoc += 4;
        cycle(ipoc, &start, &mut ak, 2, (0.05 * k as f64).min(2.0));
    }
    assert!((ak[0] - 2.0).abs() < 1e-3, "following: {ak:?}");
    // 100 ms of silence, then the same session goes on: AK stays where it was.
    std::thread::sleep(Duration::from_millis(100));
    ipoc += 4 * 26;
    for _ in 0..10 {
        ipoc += 4;
        cycle(ipoc, &start, &mut ak, 2, 2.0);
    }
    assert!((ak[0] - 2.0).abs() < 1e-3, "the same session resumed, its correction kept: {ak:?}");
    // RSI_ON anew after 600 ms where the robot stands: the new start is HOME + 2 deg on A1.
    std::thread::sleep(Duration::from_millis(600));
    let new_start: [f64; 6] = core::array::from_fn(|i| start[i] + ak[i]);
    let mut ak = [0.0; 6];
    for _ in 0..20 {
        ipoc += 4;
        cycle(ipoc, &new_start, &mut ak, 0, 2.0);
    }
    assert!(ak.iter().all(|a| a.abs() < 1e-3), "a new session corrects from its own start: {ak:?}");
    bridge.signal("TERM");
    let r = report(&bridge.wait(Duration::from_secs(20)));
    assert_eq!(r["sessions"], 2, "{r}");
}
