//! Bridge faults with the daemon and the mock bridge as real processes: a SIGKILLed
//! bridge, a hung one (frozen or silent) that recovers, and one sending implausible
//! states. The daemon runs with `stale_cycles = 3`; each scenario runs
//! `ORBITRIG_FAULT_REPEAT` times (default 2).
//!
//! "Within 3 cycles" is read from the daemon's own cycle stamps (`Status`: the cycle of
//! the last accepted state and the cycle the stale alarm fired and the stop began), the
//! honest clock: a stall of the host runs no servo cycle. The mock's record gives the
//! bridge-side view (setpoint sequence at the fault vs. the first stopping one), which
//! also contains the delivery delay between the processes; it is printed, not bounded.

use crate::runtime_support;

use std::time::Duration;

use crate::SERIAL;
use orbitrig::bridge::mock::read_record;
use orbitrig_ipc::{ServoMode, Setpoint, Status};
use runtime_support::{
    Disturbed, FAULT_DT, Tap, bridge_report, check_stream_dt, ctl_until, daemon, default_q0, fault_bridge,
    fault_config, orbitrig, prefix, repeats, resync_steps_rad, robot, segments, undisturbed, wait_clean,
    wait_status,
};

const HANG: Duration = Duration::from_secs(120);
const STOPPING: u32 = ServoMode::Stopping as u32;
const REPLAYING: u32 = ServoMode::Replaying as u32;
const HOLDING: u32 = ServoMode::Holding as u32;

/// Re-syncs moved the hold at most the mock's lag (2 setpoints) of top speed.
fn assert_resync_small(parts: &[&[Setpoint]]) {
    let vmax = robot().limits.qd_max_rad_s.iter().copied().fold(0.0, f64::max);
    let step = resync_steps_rad(parts);
    assert!(step <= 2.0 * FAULT_DT * vmax * 1.01, "re-sync step {step} rad");
}

fn temp(tag: &str, i: usize) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("orbitrig-{}-{tag}-{i}.csv", std::process::id()))
}

/// The stale alarm fired, and the stop began, within 3 daemon cycles of the last state.
fn assert_stopped_within_3_cycles(st: &Status) {
    assert!(st.stale_alarm_cycle > 0, "{st:?}");
    let d = st.stale_alarm_cycle - st.stale_last_state_cycle;
    assert!((1..=3).contains(&d), "stop began {d} cycles after the last state: {st:?}");
}

/// The resumed replay re-enters the plan where the stop began: its first replay setpoint
/// lies within one period of plan time of the last one before the stop (position within
/// one period of top speed, velocity within one of top acceleration).
fn assert_resumed_where_stopped(before: &[Setpoint], after: &[Setpoint]) {
    let l = robot().limits;
    let last = before.iter().rev().find(|s| s.mode == REPLAYING).expect("replayed before the stop");
    let first = after.iter().find(|s| s.mode == REPLAYING).expect("replaying after the resume");
    assert!(
        after.iter().take_while(|s| s.mode != REPLAYING).any(|s| s.mode == ServoMode::Approaching as u32)
    );
    for i in 0..6 {
        let dq = (first.q_rad[i] - last.q_rad[i]).abs();
        let dqd = (first.qd_rad_s[i] - last.qd_rad_s[i]).abs();
        assert!(dq <= FAULT_DT * l.qd_max_rad_s[i] * 1.01 + 1e-12, "joint {i}: re-entered {dq} rad away");
        assert!(
            dqd <= FAULT_DT * l.qdd_max_rad_s2[i] * 1.01 + 1e-12,
            "joint {i}: re-entered {dqd} rad/s away"
        );
    }
}

/// Bridge SIGKILLed mid-replay: the daemon stops within 3 cycles, jerk-limited inside
/// every limit (seen by a tap on the setpoint service, as nobody else receives them),
/// stays up, refuses to resume towards a dead bridge, re-syncs to a new bridge started
/// elsewhere, and resumes the plan on command where the stop began.
#[test]
fn sigkilled_bridge_stops_within_3_cycles_and_the_plan_resumes_with_a_new_bridge() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for i in 0..repeats() {
        undisturbed("kill-bridge", || kill_bridge_once(i));
    }
}

fn kill_bridge_once(i: usize) -> Result<(), Disturbed> {
    let p = prefix("kill-bridge");
    let (rec1, rec2) = (temp("kill1", i), temp("kill2", i));
    let cfg = fault_config("kill-bridge", &[]);
    let tap = Tap::open(&p);
    let br1 = fault_bridge(&p, &rec1, &[]);
    let mut d = daemon(&p, &cfg, &[]);
    wait_clean(&p, &mut d, HANG, 0, |s| s.state == REPLAYING && s.plan_time_s > 0.5)?;
    br1.signal("KILL");
    let _ = br1.wait(HANG);
    let st = wait_status(&p, &mut d, HANG, |s| s.stale_events >= 1 && s.state == HOLDING);
    if st.stale_events != 1 {
        return Err(Disturbed(format!("a stale alarm just before the kill: {st:?}")));
    }
    assert_stopped_within_3_cycles(&st);
    assert!((st.resume_plan_time_s - st.plan_time_s).abs() < 1e-9, "resumable where the stop began: {st:?}");
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "resume"]);
    assert!(!ok && text.contains("stale"), "{text}");
    let br2 = fault_bridge(&p, &rec2, &["--q0-deg", "2,-88,88,1,44,1"]);
    let (ok, text) = ctl_until(&p, "resume", "stale", HANG);
    assert!(ok && text.contains("ok (approaching)"), "{text}");
    let t_resume = st.resume_plan_time_s;
    wait_clean(&p, &mut d, HANG, 1, |s| s.state == REPLAYING && s.plan_time_s > t_resume + 0.3)?;
    d.signal("TERM");
    let out = d.wait(HANG);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    br2.signal("TERM");
    let rep = bridge_report(&br2.wait(HANG));
    assert_eq!((rep["limit_violations"].as_u64(), rep["gaps"].as_u64()), (Some(0), Some(0)), "{rep}");
    let tapped = tap.finish();
    let after = read_record(&rec2).unwrap();
    let q0: [f64; 6] = [2.0f64, -88.0, 88.0, 1.0, 44.0, 1.0].map(f64::to_radians);
    assert_eq!(after[0].q_rad, q0, "the new bridge's first setpoint is its measured position");
    // The tap saw the whole run: the stop to the dead bridge, then the new bridge's.
    let split = tapped.iter().position(|s| s.sequence == after[0].sequence).expect("tap saw the resume");
    let before = &tapped[..split];
    assert_eq!(before[0].q_rad, default_q0());
    let stop = before.iter().position(|s| s.mode == STOPPING).expect("a stop");
    assert!(before[stop..].iter().all(|s| s.mode == STOPPING || s.mode == HOLDING));
    let last = before.last().unwrap();
    assert!(last.qd_rad_s.iter().chain(&last.qdd_rad_s2).all(|v| v.abs() < 1e-9), "at rest");
    check_stream_dt(&robot(), before, FAULT_DT);
    check_stream_dt(&robot(), &after, FAULT_DT);
    assert_resumed_where_stopped(before, &after);
    assert_eq!(&tapped[split..], &after[..], "the tap and the new bridge saw the same stream");
    for f in [rec1, rec2, cfg] {
        let _ = std::fs::remove_file(f);
    }
    Ok(())
}

/// The first stale alarm is the injected fault's: in the status, no earlier one, none
/// before cycle `at` (every sent setpoint takes a cycle); in the record, no stop before.
fn injected(st: &Status, at: u64) -> Result<(), Disturbed> {
    if st.stale_events != 1 || st.stale_alarm_cycle <= at {
        return Err(Disturbed(format!("a stale alarm before the fault: {st:?}")));
    }
    Ok(())
}

fn first_stop_after(sent: &[Setpoint], at: u64) -> Result<usize, Disturbed> {
    let stop = sent.iter().position(|s| s.mode == STOPPING).expect("a stop");
    if sent[stop].sequence <= at {
        return Err(Disturbed(format!(
            "a stop at setpoint {} before the fault at {at}",
            sent[stop].sequence
        )));
    }
    Ok(stop)
}

/// A hung bridge — republishing one state (`freeze`) or publishing none (`silence`) — is
/// stopped within 3 cycles; once it recovers (after 400 state periods) the daemon
/// re-syncs and the plan resumes on command where the stop began.
#[test]
fn hung_bridge_stops_within_3_cycles_and_the_plan_resumes_after_it_recovers() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for i in 0..repeats() {
        for fault in ["freeze", "silence"] {
            undisturbed(fault, || hung_once(i, fault));
        }
    }
}

fn hung_once(i: usize, fault: &str) -> Result<(), Disturbed> {
    let p = prefix(fault);
    let rec = temp(fault, i);
    let cfg = fault_config(fault, &[]);
    let at = 800u64;
    let br = fault_bridge(&p, &rec, &["--fault", &format!("{fault}:{at}:400")]);
    let mut d = daemon(&p, &cfg, &[]);
    let st = wait_status(&p, &mut d, HANG, |s| s.stale_events >= 1 && s.state == HOLDING);
    injected(&st, at)?;
    assert_stopped_within_3_cycles(&st);
    let (ok, text) = ctl_until(&p, "resume", "stale", HANG);
    assert!(ok && text.contains("ok (approaching)"), "{fault}: {text}");
    let t_resume = st.resume_plan_time_s;
    assert!(t_resume >= 0.0, "{st:?}");
    wait_clean(&p, &mut d, HANG, 1, |s| s.state == REPLAYING && s.plan_time_s > t_resume + 0.3)?;
    d.signal("TERM");
    let out = d.wait(HANG);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    br.signal("TERM");
    let rep = bridge_report(&br.wait(HANG));
    assert_eq!((rep["limit_violations"].as_u64(), rep["gaps"].as_u64()), (Some(0), Some(0)), "{rep}");
    let sent = read_record(&rec).unwrap();
    let stop = first_stop_after(&sent, at)?;
    let parts = segments(&sent, FAULT_DT);
    for part in &parts {
        check_stream_dt(&robot(), part, FAULT_DT);
    }
    assert_resync_small(&parts);
    // Where the daemon stopped sending (at rest, bridge hung) and later re-synced.
    let pause_ns = (4.0 * FAULT_DT * 1e9) as u64;
    let resync = stop
        + sent[stop..].windows(2).position(|w| w[1].time_ns - w[0].time_ns > pause_ns).expect("a pause")
        + 1;
    eprintln!(
        "{fault}: fault from setpoint {at}, first stopping setpoint {} ({} later; daemon: {} cycles after the \
         last state)",
        sent[stop].sequence,
        sent[stop].sequence - at,
        st.stale_alarm_cycle - st.stale_last_state_cycle
    );
    assert_resumed_where_stopped(&sent[..resync], &sent[resync..]);
    let _ = std::fs::remove_file(&rec);
    let _ = std::fs::remove_file(&cfg);
    Ok(())
}

/// Implausible states: from setpoint 800 on the bridge sends q1 = NaN (`nan`) or
/// restarts its state sequence at 1 (`backwards`). The daemon rejects and counts them
/// (`rejected_states`), they never reach its decisions (no re-sync, no alarm but the
/// stale one), and it stops within 3 cycles. With only NaN arriving it stays stale; a
/// restarted numbering is taken as a new bridge session once the robot stands still.
#[test]
fn implausible_states_are_rejected_counted_and_stop_the_robot() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for i in 0..repeats() {
        for fault in ["nan", "backwards"] {
            undisturbed(fault, || implausible_once(i, fault));
        }
    }
}

fn implausible_once(i: usize, fault: &str) -> Result<(), Disturbed> {
    let p = prefix(fault);
    let rec = temp(fault, i);
    let cfg = fault_config(fault, &[]);
    let at = 800u64;
    let br = fault_bridge(&p, &rec, &["--fault", &format!("{fault}:{at}")]);
    let mut d = daemon(&p, &cfg, &[]);
    let st = wait_status(&p, &mut d, HANG, |s| {
        s.stale_events >= 1 && s.state == HOLDING && s.rejected_states >= 3
    });
    injected(&st, at)?;
    assert_stopped_within_3_cycles(&st);
    assert_eq!((st.tracking_excursions, st.limit_rejections), (0, 0), "{fault}: {st:?}");
    let (ok, text) = orbitrig(&["status", "--prefix", &p]);
    assert!(ok && text.contains("rejected states") && !text.contains("rejected states 0"), "{text}");
    if fault == "nan" {
        // Still only NaN: still stale, so no resume.
        std::thread::sleep(Duration::from_millis(200));
        let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "resume"]);
        assert!(!ok && text.contains("stale"), "{text}");
        let later = wait_status(&p, &mut d, HANG, |s| s.rejected_states > st.rejected_states + 50);
        assert_eq!(later.stale_events, 1);
    } else {
        let (ok, text) = ctl_until(&p, "resume", "stale", HANG);
        assert!(ok, "a renumbered bridge at rest is a new session: {text}");
    }
    d.signal("TERM");
    let out = d.wait(HANG);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(log.contains("bridge state rejected"), "{log}");
    br.signal("TERM");
    let rep = bridge_report(&br.wait(HANG));
    assert_eq!(rep["limit_violations"].as_u64(), Some(0), "{rep}");
    assert!(rep["faulty_states"].as_u64().unwrap() >= 3, "{rep}");
    let sent = read_record(&rec).unwrap();
    let began = rep["fault_began_after_setpoint"].as_u64().unwrap();
    let stop = first_stop_after(&sent, began)?;
    eprintln!(
        "{fault}: first bad state after setpoint {began}, first stopping setpoint {}",
        sent[stop].sequence
    );
    let parts = segments(&sent, FAULT_DT);
    for part in &parts {
        check_stream_dt(&robot(), part, FAULT_DT);
    }
    assert_resync_small(&parts);
    let _ = std::fs::remove_file(&rec);
    let _ = std::fs::remove_file(&cfg);
    Ok(())
}
