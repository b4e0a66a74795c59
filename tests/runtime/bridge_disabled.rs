//! The mock bridge's drives go off (`ENABLED` cleared, like a KRC E-stop) or its robot side
//! faults (`FAULT` set) mid-replay, for 500 state periods (2 s at 250 Hz): the daemon
//! stops at once, holds where the robot stands, sends nothing while it stays disabled,
//! counts and logs it, refuses to resume; once the robot is enabled again its first
//! setpoint is where the robot stood and `ctl resume` re-approaches and finishes the plan,
//! with 0 limit violations counted by the bridge.

use orbitrig::bridge::mock::read_record;
use orbitrig_ipc::state_flags::{ENABLED, FAULT};
use orbitrig_ipc::{ServoMode, bridge_link};

use super::SERIAL;
use super::runtime_support::{
    Disturbed, FAULT_DT, bridge_report, check_stream_dt, ctl_until, daemon_bare, fault_bridge, fault_config,
    orbitrig, prefix, robot, short_example1, undisturbed, wait_clean, wait_status,
};

const HANG: std::time::Duration = std::time::Duration::from_secs(120);

fn temp(tag: &str, i: usize) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("orbitrig-{}-{tag}-{i}.csv", std::process::id()))
}

const REPLAYING: u32 = ServoMode::Replaying as u32;
const HOLDING: u32 = ServoMode::Holding as u32;

#[test]
fn a_disabled_or_faulted_bridge_stops_the_replay_at_once_and_resume_finishes_the_plan() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Once per kind, each replaying Example 1's motion cut to 15 s to its end (the fault
    // comes 4.8 s in).
    for fault in ["drives-off", "fault"] {
        undisturbed(fault, || disabled_once(0, fault));
    }
}

fn disabled_once(i: usize, fault: &str) -> Result<(), Disturbed> {
    let p = prefix(fault);
    let rec = temp(fault, i);
    let cfg = fault_config(fault, &[]);
    let at = 1200u64;
    let br = fault_bridge(&p, &rec, &["--fault", &format!("{fault}:{at}:500")]);
    let scenario = short_example1(fault, 15.0);
    let mut d = daemon_bare(&p, &cfg, &["--plan", &scenario.to_string_lossy(), "--start"]);
    let is_off = |flags: u32| if fault == "fault" { flags & FAULT != 0 } else { flags & ENABLED == 0 };
    let st = wait_clean(&p, &mut d, HANG, 0, |s| s.bridge_disabled_stops >= 1 && s.state == HOLDING)?;
    assert_eq!(st.bridge_disabled_stops, 1, "{st:?}");
    assert!(is_off(st.bridge_flags), "{fault}: flags {:#x}", st.bridge_flags);
    assert_eq!(st.bridge_link, bridge_link::FRESH, "the bridge keeps reporting");
    assert!(st.resume_plan_time_s > 0.0, "interrupted mid-replay, resumable: {st:?}");
    assert!((st.resume_plan_time_s - st.plan_time_s).abs() < 1e-9, "{st:?}");
    let word = if fault == "fault" { "faulted" } else { "disabled" };
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "resume"]);
    let still_off = wait_status(&p, &mut d, HANG, |_| true);
    if is_off(still_off.bridge_flags) {
        assert!(!ok && text.contains(word) && text.contains("once it is enabled"), "{text}");
        // The plan stands still with the robot.
        assert_eq!(still_off.plan_time_s, st.plan_time_s);
        assert_eq!(still_off.state, HOLDING);
    }
    let (ok, text) = ctl_until(&p, "resume", word, HANG);
    assert!(ok && text.contains("ok (approaching)"), "{fault}: {text}");
    let done = wait_clean(&p, &mut d, HANG, 0, |s| {
        s.state == HOLDING && s.resume_plan_time_s < 0.0 && s.plan_time_s >= s.plan_duration_s - 0.01
    })?;
    assert_eq!((done.bridge_disabled_stops, done.limit_rejections), (1, 0), "{done:?}");
    assert_eq!(done.tracking_excursions, 0, "{done:?}");
    d.signal("TERM");
    let out = d.wait(HANG);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("robot disabled or faulted while replaying: stopped at once"), "{log}");
    assert!(log.contains("robot enabled again"), "{log}");
    br.signal("TERM");
    let rep = bridge_report(&br.wait(HANG));
    assert_eq!((rep["limit_violations"].as_u64(), rep["gaps"].as_u64()), (Some(0), Some(0)), "{rep}");
    assert!(rep["disabled_states"].as_u64().unwrap() >= 500, "{rep}");
    let stood: Vec<f64> =
        rep["disabled_at_q_rad"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let sent = read_record(&rec).unwrap();
    // Where the daemon fell silent: the one pause in the stream (the robot disabled).
    let pause_ns = (20.0 * FAULT_DT * 1e9) as u64;
    let pauses: Vec<usize> =
        (1..sent.len()).filter(|&k| sent[k].time_ns - sent[k - 1].time_ns > pause_ns).collect();
    assert_eq!(pauses.len(), 1, "one silence, the disable's: {pauses:?}");
    let (before, after) = sent.split_at(pauses[0]);
    assert!(before.last().unwrap().sequence >= at, "silent only after the fault");
    assert_eq!(after[0].sequence, before.last().unwrap().sequence + 1, "the sequence counts sent setpoints");
    // The first setpoint after the disable: where the robot stood, at rest.
    assert_eq!(after[0].q_rad.to_vec(), stood, "the hold is where the robot stood");
    assert_eq!(after[0].mode, HOLDING);
    assert!(after[0].qd_rad_s.iter().chain(&after[0].qdd_rad_s2).all(|v| *v == 0.0));
    // Both sides of the silence are continuous streams inside every limit, the second
    // through the re-approach and the rest of the replay.
    check_stream_dt(&robot(), before, FAULT_DT);
    check_stream_dt(&robot(), after, FAULT_DT);
    assert!(after.iter().any(|s| s.mode == ServoMode::Approaching as u32));
    assert!(after.iter().any(|s| s.mode == REPLAYING));
    eprintln!(
        "{fault}: from setpoint {at}; last before the silence {}, {} setpoints ignored by the standing robot",
        before.last().unwrap().sequence,
        rep["ignored_setpoints"]
    );
    let _ = std::fs::remove_file(&rec);
    let _ = std::fs::remove_file(&cfg);
    let _ = std::fs::remove_file(&scenario);
    Ok(())
}
