//! The daemon and the mock bridge as real processes on the real iceoryx2 transport:
//! replay end to end, SIGTERM mid-replay, a frozen bridge, an F/T excursion.
//! Each test has its own service prefix; children are killed on every exit path.

use crate::runtime_support;

use std::path::Path;
use std::time::Duration;

use crate::SERIAL;
use orbitrig::bridge::mock::read_record;
use orbitrig::config::scenario::load_scenario;
use orbitrig::model::robot::N_JOINTS;
use orbitrig::motion::interpolate::CubicTrack;
use orbitrig::plan::Planner;
use orbitrig::plan::trajectory::JointSplines;
use orbitrig_ipc::{ServoMode, Setpoint};
use runtime_support::{
    DT, bridge, bridge_report, check_stream, config_with, daemon, daemon_bare, orbitrig, plan_periods,
    prefix, robot, root, wait_status,
};

const HANG: Duration = Duration::from_secs(120);

#[test]
fn replay_matches_the_plan_and_sigterm_stops_inside_limits() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = prefix("replay");
    let record = std::env::temp_dir().join(format!("orbitrig-{}-replay.csv", std::process::id()));
    let cfg = config_with("replay", &[]);
    let br = bridge(&p, &record, &[]);
    let mut d = daemon(&p, &cfg, &[]);
    let st = wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Replaying as u32 && s.plan_time_s > 3.0);
    assert_eq!(st.limit_rejections, 0);
    // Ctrl-C mid-replay.
    d.signal("INT");
    let out = d.wait(HANG);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("final state holding"), "{stdout}");
    br.signal("TERM");
    let out = br.wait(HANG);
    assert!(out.status.success());
    let rep = bridge_report(&out);
    assert_eq!(rep["limit_violations"], 0, "{rep}");
    assert_eq!(rep["gaps"], 0, "{rep}");

    let sent = read_record(&record).unwrap();
    let robot = robot();
    // First setpoint = the measured position (the mock starts at its default q0).
    let q0: [f64; 6] = [0.0f64, -90.0, 90.0, 0.0, 45.0, 0.0].map(f64::to_radians);
    assert_eq!(sent[0].sequence, 1);
    assert_eq!(sent[0].q_rad, q0);
    check_stream(&robot, &sent);
    // Stopped: the last setpoint is at rest, after a stop from the replay.
    let last = sent.last().unwrap();
    assert_eq!(last.mode, ServoMode::Holding as u32);
    assert!(last.qd_rad_s.iter().chain(&last.qdd_rad_s2).all(|v| v.abs() < 1e-9));
    assert!(sent.iter().any(|s| s.mode == ServoMode::Stopping as u32));

    // Against the planner's own splines (the daemon planned the same scenario).
    let scenario = load_scenario(&root().join("config/scenarios/example1.toml")).unwrap();
    let outcome =
        Planner::new(&robot, &scenario.motion, scenario.t_p_s, scenario.tolerances, scenario.planner)
            .plan()
            .unwrap();
    let best = outcome.plan.optimal();
    let splines = JointSplines::through(&outcome.plan.space, &best.path.nodes).unwrap();
    let tr = &best.trajectory;
    let arr = |v: &orbitrig::model::robot::JointVector| -> [f64; 6] { core::array::from_fn(|i| v[i]) };
    let mut track = CubicTrack::new(
        tr.t_s.clone(),
        tr.q_rad.iter().map(arr).collect(),
        tr.qd_rad_s.iter().map(arr).collect(),
    )
    .unwrap();
    let replay: Vec<&Setpoint> = sent.iter().filter(|s| s.mode == ServoMode::Replaying as u32).collect();
    // The daemon was stopped after 3 s of plan time. Over an overrun it sends one
    // setpoint for the deadlines it skipped, so on a stalled host fewer than 3000
    // setpoints cover those 3 s: count the plan periods they cover.
    let periods_of = |k: usize| plan_periods(replay[k - 1], replay[k], (DT * 1e9) as u64, DT);
    let covered: u64 = 1 + (1..replay.len()).map(periods_of).sum::<u64>();
    assert!(covered as f64 * DT > 3.0, "{} replay setpoints cover {covered} periods", replay.len());
    // The first replay time lies within one period after the plan's start; find it by
    // Newton on the fastest joint.
    let t0 = tr.t_s[0];
    let j = (0..6).max_by(|&a, &b| tr.qd_rad_s[0][a].abs().total_cmp(&tr.qd_rad_s[0][b].abs())).unwrap();
    let mut t = t0;
    for _ in 0..8 {
        let s = track.sample(t);
        t -= (s.q_rad[j] - replay[0].q_rad[j]) / s.qd_rad_s[j];
    }
    assert!((t0 - 1e-9..t0 + DT).contains(&t), "first replay time {t} vs start {t0}");
    // Interpolation tolerance: h³ max|jerk| (see motion::interpolate's tests).
    let h = tr.t_s[1] - tr.t_s[0];
    let bound = h.powi(3) * best.max_jerk_rad_s3 + 1e-9;
    let mut worst: f64 = 0.0;
    // Each setpoint is the plan at its deadline (the daemon runs in real time here).
    let mut periods = 0u64;
    for (k, s) in replay.iter().enumerate() {
        assert_eq!(s.sequence, replay[0].sequence + k as u64);
        if k > 0 {
            periods += periods_of(k);
        }
        let want = splines.state(t + periods as f64 * DT)[0];
        for i in 0..N_JOINTS {
            worst = worst.max((s.q_rad[i] - want[i]).abs());
        }
    }
    assert!(worst <= bound, "replay deviates {worst} rad from the planner's spline (bound {bound})");
    let _ = std::fs::remove_file(&record);
    let _ = std::fs::remove_file(&cfg);
}

#[test]
fn frozen_bridge_state_stops_the_robot() {
    stale_bridge_stops_the_robot("freeze");
}

#[test]
fn silent_bridge_stops_the_robot() {
    stale_bridge_stops_the_robot("silence");
}

fn stale_bridge_stops_the_robot(fault: &str) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = prefix(fault);
    let record = std::env::temp_dir().join(format!("orbitrig-{}-{fault}.csv", std::process::id()));
    let cfg = config_with(fault, &[]);
    let br = bridge(&p, &record, &["--fault", &format!("{fault}:3000")]);
    let mut d = daemon(&p, &cfg, &[]);
    let st = wait_status(&p, &mut d, HANG, |s| s.stale_events >= 1 && s.state == ServoMode::Holding as u32);
    assert!(st.plan_time_s < st.plan_duration_s);
    d.signal("TERM");
    let out = d.wait(HANG);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    br.signal("TERM");
    let out = br.wait(HANG);
    assert_eq!(bridge_report(&out)["limit_violations"], 0);
    let sent = read_record(&record).unwrap();
    // After the freeze the daemon kept commanding: a stop, then holding still.
    let frozen_at = sent.iter().position(|s| s.sequence == 3000).unwrap();
    let after = &sent[frozen_at..];
    let stop =
        after.iter().position(|s| s.mode == ServoMode::Stopping as u32).expect("a stop after the freeze");
    assert!(after[stop..].iter().any(|s| s.mode == ServoMode::Holding as u32));
    check_stream(&robot(), &sent);
    let _ = std::fs::remove_file(&record);
    let _ = std::fs::remove_file(&cfg);
}

#[test]
fn ft_excursion_gets_the_configured_reaction() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = prefix("ft");
    let record = std::env::temp_dir().join(format!("orbitrig-{}-ft.csv", std::process::id()));
    let cfg = config_with("ft", &[("ft_reaction = \"warn\"", "ft_reaction = \"pause\"")]);
    // 1 N on Fx against γ_M = 0.05 N.
    let br = bridge(&p, &record, &["--fault", "ft:3500:1.0"]);
    let mut d = daemon(&p, &cfg, &[]);
    let st = wait_status(&p, &mut d, HANG, |s| s.ft_excursions >= 5 && s.state == ServoMode::Holding as u32);
    assert!(st.plan_time_s < st.plan_duration_s, "paused mid-plan");
    assert_eq!(st.stale_events, 0);
    // The tools see it too.
    let (ok, text) = orbitrig(&["status", "--prefix", &p]);
    assert!(ok && text.contains("state holding") && !text.contains("gamma_M excursions 0,"), "{text}");
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "status"]);
    assert!(ok && text.contains("ok (holding)"), "{text}");
    d.signal("INT");
    let out = d.wait(HANG);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    drop(br);
    let _ = std::fs::remove_file(&record);
    let _ = std::fs::remove_file(Path::new(&cfg));
}

/// A bridge that crashes mid-replay leaves its iceoryx2 resources behind; the daemon goes
/// stale and stops; a restarted bridge cleans the dead node, connects (more than two
/// publishers allowed), receives its own measured position first, and a new start works.
#[test]
fn crashed_bridge_is_replaced_by_a_restarted_one() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = prefix("crash");
    let rec1 = std::env::temp_dir().join(format!("orbitrig-{}-crash1.csv", std::process::id()));
    let rec2 = std::env::temp_dir().join(format!("orbitrig-{}-crash2.csv", std::process::id()));
    let cfg = config_with("crash", &[]);
    let br1 = bridge(&p, &rec1, &["--fault", "crash:3000"]);
    let mut d = daemon(&p, &cfg, &[]);
    wait_status(&p, &mut d, HANG, |s| s.stale_events >= 1 && s.state == ServoMode::Holding as u32);
    assert_eq!(br1.wait(HANG).status.code(), Some(86), "the crash fault exits with 86");
    // Restarted elsewhere: a different start position.
    let br2 = bridge(&p, &rec2, &["--q0-deg", "5,-85,85,0,40,0"]);
    std::thread::sleep(Duration::from_millis(500));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_orbitrig"))
        .current_dir(root())
        .args(["ctl", "--prefix", &p, "start"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Replaying as u32);
    d.signal("TERM");
    assert!(d.wait(HANG).status.success());
    br2.signal("TERM");
    let out = br2.wait(HANG);
    assert_eq!(bridge_report(&out)["limit_violations"], 0);
    let sent = read_record(&rec2).unwrap();
    let q0: [f64; 6] = [5.0f64, -85.0, 85.0, 0.0, 40.0, 0.0].map(f64::to_radians);
    assert_eq!(sent[0].q_rad, q0, "first setpoint to the new bridge = its measured position");
    check_stream(&robot(), &sent);
    let _ = std::fs::remove_file(&rec2);
    let _ = std::fs::remove_file(&cfg);
}

/// The control service end to end: refused start without a plan, load (planned by the
/// daemon's planner thread), start, stop, and the status the tools show.
#[test]
fn control_service_loads_starts_and_stops() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let p = prefix("ctl");
    let record = std::env::temp_dir().join(format!("orbitrig-{}-ctl.csv", std::process::id()));
    let cfg = config_with("ctl", &[]);
    let br = bridge(&p, &record, &[]);
    let mut d = daemon_bare(&p, &cfg, &[]);
    wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Idle as u32 && s.cycles > 100);
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "start"]);
    assert!(!ok && text.contains("no plan loaded"), "{text}");
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "load", "config/scenarios/nonexistent.toml"]);
    assert!(!ok && text.contains("nonexistent.toml"), "{text}");
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "load", "config/scenarios/example1.toml"]);
    assert!(ok, "{text}");
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "start"]);
    assert!(ok && text.contains("ok (approaching)"), "{text}");
    let st = wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Replaying as u32 && s.plan_time_s > 0.5);
    assert!(st.plan_id != 0 && (st.plan_duration_s - 60.0).abs() < 1e-9);
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "stop"]);
    assert!(ok, "{text}");
    wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Holding as u32);
    let (ok, text) = orbitrig(&["ctl", "--prefix", &p, "resume"]);
    assert!(!ok && text.contains("nothing to resume"), "a stopped plan does not resume: {text}");
    d.signal("TERM");
    assert!(d.wait(HANG).status.success());
    br.signal("TERM");
    assert_eq!(bridge_report(&br.wait(HANG))["limit_violations"], 0);
    check_stream(&robot(), &read_record(&record).unwrap());
    let _ = std::fs::remove_file(&record);
    let _ = std::fs::remove_file(&cfg);
}
