//! Faults on the whole KUKA path — `orbitrig serve`, `orbitrig-bridge-kuka`, `orbitrig
//! sim-krc`, `orbitrig sim-netft`, real UDP and the real iceoryx2 transport — as a rig sees
//! them, in the order they are injected into one replay of Example 1:
//! 1. an F/T dropout while replaying: `FT_VALID` cleared, the γ_M check (Eq. 9) suspended
//!    and counted, not an excursion; the replay goes on;
//! 2. drives off (E-stop: the KRC stops sending): the bridge clears `ENABLED`, the daemon
//!    holds at once and counts it, plan time stands; drives on (RSI switched on again where
//!    the robot stands): `ctl resume` re-approaches and the replay goes on;
//! 3. the bridge SIGKILLed: the simulated KRC stops with its RSI timeout, the daemon sees a
//!    stale bridge and stops; plan time stands.
//!
//! Real time (the simulators have no speed-up): about 40 s.

use std::time::{Duration, Instant};

use orbitrig_ipc::{ServoMode, Status, bridge_link, state_flags};

use crate::runtime_support::{Disturbed, ctl_until, undisturbed, wait_status};
use crate::support::*;

/// F/T dropout window, seconds after sim-netft starts.
const DROPOUT_AT_S: f64 = 16.0;
const DROPOUT_S: f64 = 1.0;
/// Drives off, seconds after sim-krc starts, and for how long.
const DRIVES_OFF_AT_S: f64 = 22.0;
const DRIVES_OFF_S: f64 = 2.0;

fn mode(s: &Status) -> ServoMode {
    ServoMode::from_u32(s.state).unwrap()
}

#[test]
fn dropout_drives_off_and_a_killed_bridge_on_the_kuka_path() {
    let _one_at_a_time = real_time_run();
    undisturbed("kuka faults", faults_once);
}

/// A stop the test did not inject: a stale bridge, or a disabled one before the drives went
/// off (this shared VM's host stalls a simulator or the bridge now and then).
fn disturbed(s: &Status, drives_off: bool) -> Result<(), Disturbed> {
    if s.stale_events > 0 || (!drives_off && s.bridge_disabled_stops > 0) || s.bridge_disabled_stops > 1 {
        return Err(Disturbed(format!("a stop nobody injected: {s:?}")));
    }
    Ok(())
}

fn faults_once() -> Result<(), Disturbed> {
    let dropout = format!("{DROPOUT_AT_S}:{DROPOUT_S}");
    let (off_at, off_for) = (DRIVES_OFF_AT_S.to_string(), DRIVES_OFF_S.to_string());
    let SimRig { prefix, netft, mut bridge, krc, mut daemon } = SimRig::start(
        "simfaults",
        &["--dropout", &dropout],
        &["--drives-off-at-s", &off_at, "--drives-on-after-s", &off_for],
        &[],
    );
    let t_sims = Instant::now();
    let limit = Duration::from_secs(90);
    let s = wait_status(&prefix, &mut daemon, limit, |s| mode(s) == ServoMode::Replaying);
    disturbed(&s, false)?;
    assert!(
        t_sims.elapsed().as_secs_f64() < DROPOUT_AT_S,
        "the approach outlasted the set-up: the dropout would not fall in the replay ({s:?})"
    );

    // 1. The dropout: suspended and counted, not an excursion; still replaying.
    let s = wait_status(&prefix, &mut daemon, limit, |s| {
        s.ft_suspended_cycles > 0 || disturbed(s, false).is_err()
    });
    disturbed(&s, false)?;
    assert_eq!(mode(&s), ServoMode::Replaying, "{s:?}");
    let s = wait_status(&prefix, &mut daemon, limit, |s| {
        s.bridge_flags & state_flags::FT_VALID != 0 || disturbed(s, false).is_err()
    });
    disturbed(&s, false)?;
    assert_eq!(mode(&s), ServoMode::Replaying, "F/T back, the replay went on: {s:?}");
    let suspended = s.ft_suspended_cycles;
    // About the dropout plus the bridge's timeout, in states (one per 4 ms RSI cycle).
    assert!(suspended as f64 >= 0.5 * DROPOUT_S * 250.0, "{s:?}");

    // 2. Drives off: held at once, counted, plan time stands.
    let s = wait_status(&prefix, &mut daemon, limit, |s| s.bridge_disabled_stops > 0 || s.stale_events > 0);
    if t_sims.elapsed().as_secs_f64() < DRIVES_OFF_AT_S {
        return Err(Disturbed(format!("disabled before the drives went off: {s:?}")));
    }
    disturbed(&s, true)?;
    assert_eq!(mode(&s), ServoMode::Holding, "{s:?}");
    assert_eq!(s.bridge_flags & state_flags::ENABLED, 0, "{s:?}");
    assert_eq!(s.stale_events, 0, "a silent KRC reads as disabled, not as a stale bridge: {s:?}");
    let held_at = s.resume_plan_time_s;
    assert!(held_at > 0.0, "resumable where it stopped: {s:?}");
    std::thread::sleep(Duration::from_millis(500));
    let s = wait_status(&prefix, &mut daemon, limit, |_| true);
    if s.bridge_flags & state_flags::ENABLED == 0 {
        assert_eq!(s.plan_time_s, held_at, "plan time stands while the robot stands: {s:?}");
    }
    // Drives on: a new RSI session; resume (refused while the bridge is still disabled).
    let (ok, text) = ctl_until(&prefix, "resume", "disabled", Duration::from_secs(30));
    assert!(ok, "{text}");
    let s = wait_status(&prefix, &mut daemon, limit, |s| {
        (mode(s) == ServoMode::Replaying && s.plan_time_s > held_at + 1.0) || disturbed(s, true).is_err()
    });
    disturbed(&s, true)?;
    assert_eq!(s.bridge_disabled_stops, 1, "{s:?}");
    assert_eq!((s.limit_rejections, s.tracking_excursions), (0, 0), "{s:?}");

    // 3. The bridge killed: the KRC times out, the daemon goes stale and stops.
    bridge.child.as_mut().unwrap().kill().unwrap();
    let summary = report(&krc.wait(Duration::from_secs(60)));
    eprintln!("sim-krc: {summary}");
    assert_eq!(summary["stop_reason"], "rsi_timeout", "{summary}");
    assert_eq!(summary["rsi_starts"], 2, "switched on again after the drives came back: {summary}");
    assert_eq!(summary["ipoc_mismatches"], 0, "{summary}");
    let s = wait_status(&prefix, &mut daemon, limit, |s| {
        s.bridge_link == bridge_link::STALE && matches!(mode(s), ServoMode::Holding | ServoMode::Idle)
    });
    assert!(s.stale_events >= 1, "{s:?}");
    let stood = s.plan_time_s;
    std::thread::sleep(Duration::from_millis(300));
    let s = wait_status(&prefix, &mut daemon, limit, |_| true);
    assert_eq!(s.plan_time_s, stood, "no plan time integrated without a robot: {s:?}");
    assert!(s.plan_time_s < s.plan_duration_s, "{s:?}");
    assert_eq!(s.limit_rejections, 0, "{s:?}");

    daemon.signal("TERM");
    let out = daemon.wait(Duration::from_secs(30));
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    netft.signal("INT");
    let _ = netft.wait(Duration::from_secs(20));
    Ok(())
}
