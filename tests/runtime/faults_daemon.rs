//! Daemon-side faults with real processes: the daemon SIGKILLed (the bridge holds, a
//! restarted daemon takes over without any shared-memory cleanup by hand), SIGTERM
//! mid-motion, an F/T excursion beyond γ_M, and a fault left by `reset`. Each scenario
//! runs `ORBITRIG_FAULT_REPEAT` times (default 2); stale after 3 cycles on both sides.

use crate::runtime_support;

use std::time::Duration;

use crate::SERIAL;
use orbitrig::bridge::mock::read_record;
use orbitrig_ipc::{ServoMode, Setpoint};
use runtime_support::{
    Disturbed, FAULT_DT, bridge_report, check_stream_dt, ctl_until, daemon, daemon_bare, default_q0,
    fault_bridge, fault_config, orbitrig, prefix, repeats, resync_steps_rad, robot, segments, undisturbed,
    wait_clean, wait_status,
};

const HANG: Duration = Duration::from_secs(120);
const REPLAYING: u32 = ServoMode::Replaying as u32;
const HOLDING: u32 = ServoMode::Holding as u32;
const LAG: usize = 2; // the mock's default --lag-cycles

/// Re-syncs moved the hold at most the mock's lag (2 setpoints) of top speed.
fn assert_resync_small(parts: &[&[Setpoint]]) {
    let vmax = robot().limits.qd_max_rad_s.iter().copied().fold(0.0, f64::max);
    let step = resync_steps_rad(parts);
    assert!(step <= 2.0 * FAULT_DT * vmax * 1.01, "re-sync step {step} rad");
}

fn temp(tag: &str, i: usize) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("orbitrig-{}-{tag}-{i}.csv", std::process::id()))
}

/// Daemon SIGKILLed mid-replay: the mock holds within its 3 stale periods, at most the
/// robot's lag behind the last setpoint; a daemon restarted on the same prefix runs
/// without any cleanup by hand (dead nodes are cleaned when a node is created), starts
/// from the held position, and the bridge follows it.
#[test]
fn sigkilled_daemon_leaves_the_bridge_holding_and_a_restarted_daemon_takes_over() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let l = robot().limits;
    for i in 0..repeats() {
        undisturbed("kill-daemon", || -> Result<(), Disturbed> {
            let p = prefix("kill-daemon");
            let rec = temp("kill-daemon", i);
            let cfg = fault_config("kill-daemon", &[]);
            let br = fault_bridge(&p, &rec, &[]);
            let mut d1 = daemon(&p, &cfg, &[]);
            wait_clean(&p, &mut d1, HANG, 0, |s| s.state == REPLAYING && s.plan_time_s > 0.5)?;
            d1.signal("KILL");
            let _ = d1.wait(HANG);
            // No status reader in between: its node would clean the dead nodes first.
            let mut d2 = daemon(&p, &cfg, &[]);
            wait_clean(&p, &mut d2, HANG, 0, |s| s.state == REPLAYING && s.plan_time_s > 0.3)?;
            d2.signal("TERM");
            let out = d2.wait(HANG);
            let log = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{log}");
            assert!(String::from_utf8_lossy(&out.stdout).contains("final state holding"));
            // Who removes the dead nodes is a race: any iceoryx2 node created on this host
            // (other tests, other users of iceoryx2) cleans every dead node. Reported, not asserted.
            eprintln!(
                "restarted daemon cleaned the dead nodes itself: {}",
                log.contains("removed the resources of dead iceoryx2 nodes")
            );
            br.signal("TERM");
            let rep = bridge_report(&br.wait(HANG));
            assert_eq!(rep["daemon_sessions"].as_u64(), Some(2), "{rep}");
            assert_eq!(rep["limit_violations"].as_u64(), Some(0), "{rep}");
            assert!(rep["stale_holds"].as_u64().unwrap() >= 1, "{rep}");
            // Held within 3 periods of the last setpoint (the mock's own loop clock) ...
            let after = rep["hold_after_periods"].as_f64().unwrap();
            assert!(after > 0.0 && after <= 3.0 + 1e-9, "held after {after} periods: {rep}");
            // ... where the robot was: at most LAG setpoints behind the last one.
            let vmax = l.qd_max_rad_s.iter().copied().fold(0.0, f64::max);
            let offset = rep["hold_offset_rad"].as_f64().unwrap();
            assert!(
                offset <= LAG as f64 * FAULT_DT * vmax * 1.01,
                "held {offset} rad from the last setpoint"
            );
            let sent = read_record(&rec).unwrap();
            let restart =
                sent.windows(2).position(|w| w[1].sequence <= w[0].sequence).expect("a second session") + 1;
            let (s1, s2) = sent.split_at(restart);
            assert_eq!(s1[0].q_rad, default_q0());
            assert_eq!(s2[0].sequence, 1);
            // The restarted daemon's first setpoint is the held position: the state LAG
            // setpoints behind the last one the dead daemon sent.
            assert_eq!(s2[0].q_rad, s1[s1.len() - 1 - LAG].q_rad);
            assert!(s1.last().unwrap().mode == REPLAYING, "killed mid-replay");
            assert!(s2.iter().any(|s| s.mode == REPLAYING));
            check_stream_dt(&robot(), s1, FAULT_DT);
            check_stream_dt(&robot(), s2, FAULT_DT);
            let _ = std::fs::remove_file(&rec);
            let _ = std::fs::remove_file(&cfg);
            Ok(())
        });
    }
}

/// SIGTERM mid-motion (during the approach in even runs, the replay in odd ones): a
/// jerk-limited stop inside every limit to standstill, then exit 0.
#[test]
fn sigterm_mid_motion_stops_inside_every_limit_and_exits_0() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for i in 0..repeats() {
        undisturbed("term", || -> Result<(), Disturbed> {
            let p = prefix("term");
            let rec = temp("term", i);
            let cfg = fault_config("term", &[]);
            let br = fault_bridge(&p, &rec, &[]);
            let mut d = daemon(&p, &cfg, &[]);
            let moving = if i % 2 == 0 { ServoMode::Approaching } else { ServoMode::Replaying };
            wait_clean(&p, &mut d, HANG, 0, |s| {
                s.state == moving as u32 && (s.plan_time_s > 0.3 || i % 2 == 0)
            })?;
            d.signal("TERM");
            let out = d.wait(HANG);
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
            assert!(stdout.contains("final state holding"), "{stdout}");
            br.signal("TERM");
            let rep = bridge_report(&br.wait(HANG));
            assert_eq!((rep["limit_violations"].as_u64(), rep["gaps"].as_u64()), (Some(0), Some(0)), "{rep}");
            let sent = read_record(&rec).unwrap();
            check_stream_dt(&robot(), &sent, FAULT_DT);
            let stop = sent.iter().position(|s| s.mode == ServoMode::Stopping as u32).expect("a stop");
            assert_eq!(sent[stop - 1].mode, moving as u32, "stopped from {moving:?}");
            let last = sent.last().unwrap();
            assert_eq!(last.mode, HOLDING);
            assert!(last.qd_rad_s.iter().chain(&last.qdd_rad_s2).all(|v| v.abs() < 1e-9), "at rest");
            let _ = std::fs::remove_file(&rec);
            let _ = std::fs::remove_file(&cfg);
            Ok(())
        });
    }
}

/// 1 N on Fx against γ_M = 0.05 N from setpoint 800 on, `ft_cycles = 2`, reaction
/// `pause`: the reaction comes within 2 cycles of the first excursive state (the daemon's
/// stamps), the mode changes in the stream the bridge recorded, and the count shows.
#[test]
fn ft_excursion_gets_the_configured_reaction_within_2_cycles() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for i in 0..repeats() {
        undisturbed("ft", || -> Result<(), Disturbed> {
            let p = prefix("ft");
            let rec = temp("ft", i);
            let cfg = fault_config(
                "ft",
                &[("ft_reaction = \"warn\"", "ft_reaction = \"pause\""), ("ft_cycles = 5", "ft_cycles = 2")],
            );
            let br = fault_bridge(&p, &rec, &["--fault", "ft:800:1.0"]);
            let mut d = daemon(&p, &cfg, &[]);
            let st = wait_clean(&p, &mut d, HANG, 0, |s| s.ft_reaction_cycle > 0 && s.state == HOLDING)?;
            let d_cycles = st.ft_reaction_cycle - st.ft_first_excursion_cycle;
            assert!(d_cycles <= 2, "reaction {d_cycles} cycles after the first excursive state: {st:?}");
            assert!(st.ft_excursions >= 2 && st.stale_events == 0, "{st:?}");
            assert!(st.resume_plan_time_s >= 0.0, "a pause is resumable");
            d.signal("TERM");
            assert!(d.wait(HANG).status.success());
            br.signal("TERM");
            let rep = bridge_report(&br.wait(HANG));
            assert_eq!(rep["limit_violations"].as_u64(), Some(0), "{rep}");
            let sent = read_record(&rec).unwrap();
            check_stream_dt(&robot(), &sent, FAULT_DT);
            let pause = sent.iter().position(|s| s.mode == ServoMode::Pausing as u32).expect("a pause");
            assert_eq!(sent[pause - 1].mode, REPLAYING);
            let began = rep["fault_began_after_setpoint"].as_u64().unwrap();
            assert!(sent[pause].sequence > began, "paused before the excursion");
            eprintln!(
                "ft: first excursive state after setpoint {began}, first pausing setpoint {}; daemon: {d_cycles} cycles",
                sent[pause].sequence
            );
            let _ = std::fs::remove_file(&rec);
            let _ = std::fs::remove_file(&cfg);
            Ok(())
        });
    }
}

/// A bridge starting 2° beyond A1's range (a plausible measurement) makes the first
/// hold setpoint break the limit: fault, nothing sent, start refused. Reset is refused
/// while the bridge is stale; with a new bridge inside the range it holds at the measured
/// position, and the plan starts and replays.
#[test]
fn reset_leaves_fault_only_with_a_fresh_bridge() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for i in 0..repeats() {
        undisturbed("reset", || -> Result<(), Disturbed> {
            let p = prefix("reset");
            let (rec1, rec2) = (temp("reset1", i), temp("reset2", i));
            let cfg = fault_config("reset", &[]);
            let br1 = fault_bridge(&p, &rec1, &["--q0-deg", "-187,-90,90,0,45,0"]);
            let mut d = daemon_bare(&p, &cfg, &["--plan", "config/scenarios/example1.toml"]);
            let st = wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Fault as u32);
            assert_eq!(st.limit_rejections, 1);
            let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "start"]);
            assert!(!ok && text.contains("not possible while fault"), "{text}");
            br1.signal("TERM");
            let rep1 = bridge_report(&br1.wait(HANG));
            assert_eq!(rep1["received"].as_u64(), Some(0), "nothing sent in fault: {rep1}");
            let base = wait_status(&p, &mut d, HANG, |s| s.stale_events >= 1).stale_events;
            let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "reset"]);
            assert!(!ok && text.contains("stale"), "{text}");
            let br2 = fault_bridge(&p, &rec2, &[]);
            let (ok, text) = ctl_until(&p, "reset", "stale", HANG);
            assert!(ok && text.contains("ok (holding)"), "{text}");
            let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "reset"]);
            assert!(!ok && text.contains("not possible while holding"), "{text}");
            let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "start"]);
            assert!(ok && text.contains("ok (approaching)"), "{text}");
            let st = wait_clean(&p, &mut d, HANG, base, |s| s.state == REPLAYING && s.plan_time_s > 0.3)?;
            assert_eq!(st.limit_rejections, 1);
            d.signal("TERM");
            assert!(d.wait(HANG).status.success());
            br2.signal("TERM");
            let rep = bridge_report(&br2.wait(HANG));
            assert_eq!(rep["limit_violations"].as_u64(), Some(0), "{rep}");
            let sent = read_record(&rec2).unwrap();
            assert_eq!(sent[0].q_rad, default_q0(), "held at the measured position after reset");
            let parts = segments(&sent, FAULT_DT);
            for part in &parts {
                check_stream_dt(&robot(), part, FAULT_DT);
            }
            assert_resync_small(&parts);
            for f in [rec1, rec2, cfg] {
                let _ = std::fs::remove_file(f);
            }
            Ok(())
        });
    }
}
