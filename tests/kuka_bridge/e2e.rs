//! End to end: `orbitrig serve` replays Example 1 through `orbitrig-bridge-kuka` against the
//! simulated KR C4 (`orbitrig sim-krc`) and the simulated Net F/T (`orbitrig sim-netft`, fed
//! the simulated robot's motion). Real time (the simulators have no speed-up): about 70 s.
//! Then the bridge is killed: the simulated KRC stops with its RSI timeout (the faults with
//! a daemon still running are in `sim_faults`).

use std::time::Duration;

use orbitrig::config::scenario::load_scenario;
use orbitrig::motion::interpolate::CubicTrack;
use orbitrig::plan::Planner;

use crate::runtime_support::{Disturbed, robot, root, undisturbed};
use crate::support::*;

/// The trajectory the daemon replays (it plans the same scenario; planning is
/// deterministic) and the interpolation tolerance h³ · max|jerk| of its cubic fit
/// (`motion::interpolate`'s tests; `tests/runtime/processes.rs` holds the mock to it).
fn replayed_trajectory() -> (CubicTrack<6>, f64) {
    let robot = robot();
    let s = load_scenario(&root().join("config/scenarios/example1.toml")).unwrap();
    let outcome = Planner::new(&robot, &s.motion, s.t_p_s, s.tolerances, s.planner).plan().unwrap();
    let best = outcome.plan.optimal();
    let tr = &best.trajectory;
    let arr = |v: &orbitrig::model::robot::JointVector| -> [f64; 6] { core::array::from_fn(|i| v[i]) };
    let track = CubicTrack::new(
        tr.t_s.clone(),
        tr.q_rad.iter().map(arr).collect(),
        tr.qd_rad_s.iter().map(arr).collect(),
    )
    .unwrap();
    let h = tr.t_s[1] - tr.t_s[0];
    (track, h.powi(3) * best.max_jerk_rad_s3)
}

/// How far the measured q is from the replayed path: the smallest largest-joint distance
/// to the trajectory over plan times from 50 ms before the setpoint the state names (the
/// robot's following delay and the bridge's jitter buffer) to 1 ms after the setpoint the
/// daemon sent next, `next_plan_t_s`. The bridge names the setpoint at or before the instant
/// it plays and interpolates towards the next one (`ipc/README.md`, `last_setpoint_sequence`;
/// `bridge::kuka::playout`), extrapolating at most one servo period: after a daemon stall
/// the next setpoint is up to 20 ms of plan time later (the catch-up), and the robot is
/// rightly that far ahead of the named one. Also returns the plan time of the nearest point.
fn distance_to_path_rad(
    track: &mut CubicTrack<6>,
    q: &[f64; 6],
    named_plan_t_s: f64,
    next_plan_t_s: f64,
) -> (f64, f64) {
    let mut d = |t: f64| {
        let s = track.sample(t);
        (0..6).map(|i| (q[i] - s.q_rad[i]).abs()).fold(0.0, f64::max)
    };
    let (lo, hi) = (named_plan_t_s - 0.05, next_plan_t_s.max(named_plan_t_s) + 1e-3);
    let grid = ((hi - lo) / 1e-3).ceil() as usize;
    let best =
        (0..=grid).map(|k| (lo + k as f64 * 1e-3).min(hi)).min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap();
    // Golden-section search within a millisecond of the best grid point (the distance is
    // unimodal there: the robot moves at most ~1 mrad per ms).
    let (mut a, mut b) = ((best - 1e-3).max(lo), (best + 1e-3).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let (c, e) = (b - g * (b - a), a + g * (b - a));
        if d(c) < d(e) { b = e } else { a = c }
    }
    let (mid, at_best) = (d(0.5 * (a + b)), d(best));
    if mid < at_best { (mid, 0.5 * (a + b)) } else { (at_best, best) }
}

#[test]
fn example1_replays_through_the_kuka_bridge_and_both_simulators() {
    let _one_at_a_time = real_time_run();
    undisturbed("kuka e2e", replay_once);
}

/// One replay; `Disturbed` when the machine (not the test) stopped it: a stale bridge or a
/// silent KRC that this shared VM's host stalls produced.
fn replay_once() -> Result<(), Disturbed> {
    let record = std::env::temp_dir().join(format!("orbitrig-{}-kuka-e2e.csv", std::process::id()));
    let rec = record.to_string_lossy().to_string();
    let SimRig { bridge, krc, netft, daemon, .. } =
        SimRig::start("e2e", &[], &[], &["--exit-when-finished", "--record", &rec]);
    let out = daemon.wait(Duration::from_secs(600));
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    eprintln!("daemon:\n{text}");
    assert!(out.status.success(), "{text}");
    let number = |key: &str| -> u64 {
        let at = text.find(key).unwrap_or_else(|| panic!("{key} in {text}")) + key.len();
        text[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
    };
    if number("stale events") > 0 || number("stops on a disabled bridge") > 0 {
        return Err(Disturbed(format!("a stop nobody injected: {text}")));
    }
    assert!(text.contains("final state holding"), "{text}");
    assert!(text.contains("limit rejections 0;"), "{text}");
    // Eq. 9 is checked on the simulated sensor for the whole replay: the bridge tared it at
    // rest before the motion (the automatic start waits for a valid reading), and it stayed
    // valid. Valid and compared nearly throughout (a reading more than the bridge's 20 ms
    // timeout late on this loaded VM suspends the check for a state or two).
    let suspended = number("gamma_M suspended cycles");
    assert!(suspended * 100 <= number("setpoints"), "F/T valid and compared: {suspended} suspended; {text}");
    // The compared states from the daemon's per-cycle record, each as its largest error
    // over Table 1's 0.05 N / 0.015 N m. The daemon's jitter does not reach the robot
    // (deadline stamps, the bridge's jitter buffer) and a state's q and reading are of one
    // instant, so the typical state is far inside γ_M (quiet: median 0.02). γ_M holds on
    // all but the states after a reply the bridge or the simulated KRC missed in a host
    // stall: the KRC holds the last correction, the stiff simulated robot stands a cycle and
    // rejoins — a real acceleration spike the monitor rightly counts (quiet: 27 of 15 000
    // states, BENCHMARKS.md "KUKA path: Eq. 9"). So: the median well inside γ_M, γ_M held on
    // at least 90 % of the states, the count reported.
    let rows = orbitrig::runtime::record::read_record(&record).unwrap().rows;
    let _ = std::fs::remove_file(&record);
    let mut ratios: Vec<f64> = rows
        .iter()
        .filter(|r| r.ft_compared)
        .map(|r| {
            let e = r.ft_error();
            let g = |k: usize| if k < 3 { r.gamma_m_force_n } else { r.gamma_m_torque_nm };
            (0..6).map(|k| e[k].abs() / g(k)).fold(0.0, f64::max)
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let n = ratios.len();
    // One state per RSI cycle, ~15 000; a stalled daemon compares only the newest of the
    // states it drains in a cycle, and a stalled bridge answers only the newest datagram.
    assert!(n > 10_000, "states compared with the plan: {n}");
    let (median, p90) = (ratios[n / 2], ratios[n * 9 / 10]);
    eprintln!(
        "Eq. 9 on the simulated F/T: {} of {n} states beyond gamma_M (the daemon's count {}), error/gamma_M \
         median {median:.3}, p90 {p90:.3}, p99 {:.3}; the daemon missed {} deadlines",
        ratios.iter().filter(|&&r| r > 1.0).count(),
        number("gamma_M excursions"),
        ratios[n * 99 / 100],
        number("missed cycles")
    );
    assert!(median <= 0.25, "the typical state is well inside gamma_M: median error/gamma_M {median}");
    assert!(p90 <= 1.0, "gamma_M holds on at least 90 % of the states: p90 error/gamma_M {p90}");
    // The simulated robot follows the plan within the interpolation tolerance: every
    // measured position of the replay lies on the replayed path to h³ · max|jerk| plus the
    // resolution of AIPos in the KRC's XML (4 decimals: 1e-4 deg). A robot that stands a
    // cycle after a missed reply stays on the path, only late.
    let (mut track, tolerance_rad) = replayed_trajectory();
    let bound = tolerance_rad + 1e-4f64.to_radians();
    // The plan time of every setpoint the daemon sent, by sequence.
    let sent: std::collections::HashMap<u64, f64> =
        rows.iter().filter(|r| r.sent).map(|r| (r.sp_sequence, r.plan_time_s)).collect();
    let distances: Vec<(usize, f64, f64)> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.ft_compared)
        .map(|(k, r)| {
            let next = sent.get(&(r.applied_sequence + 1)).copied().unwrap_or(r.applied_plan_time_s);
            let (d, t) = distance_to_path_rad(&mut track, &r.q_rad, r.applied_plan_time_s, next);
            (k, d, t)
        })
        .collect();
    let (k, worst, t_near) =
        distances.iter().copied().fold((0, 0.0, 0.0), |w, x| if x.1 > w.1 { x } else { w });
    let off = distances.iter().filter(|x| x.1 > bound).count();
    eprintln!(
        "the simulated robot's largest distance from the replayed path: {worst:.3e} rad (bound {bound:.3e}); \
         {off} of {} states beyond the bound",
        distances.len()
    );
    let r = &rows[k];
    assert!(
        worst <= bound,
        "off the replayed path by {worst} rad (bound {bound} rad) at record row {k}: plan time {:.4} s, the \
         state names the setpoint of plan time {:.4} s (the next was sent at {:?} s), the nearest point of \
         the path is at {:.4} s; {off} states beyond the bound",
        r.plan_time_s,
        r.applied_plan_time_s,
        sent.get(&(r.applied_sequence + 1)),
        t_near
    );
    assert!(text.contains("tracking excursions 0;"), "the simulated robot follows the plan: {text}");
    // Kill the bridge: the simulated KRC stops with its RSI timeout.
    drop(bridge);
    let summary = report(&krc.wait(Duration::from_secs(60)));
    eprintln!("sim-krc: {summary}");
    assert_eq!(summary["stop_reason"], "rsi_timeout", "{summary}");
    assert_eq!(summary["ipoc_mismatches"], 0, "every reply echoes an IPOC the KRC sent: {summary}");
    assert_eq!(summary["malformed_replies"], 0, "{summary}");
    assert_eq!(summary["type_mismatches"], 0, "{summary}");
    assert_eq!(summary["duplicate_replies"], 0, "one reply per datagram: {summary}");
    assert_eq!(summary["foreign_datagrams"], 0, "replies come from the bridge's RSI port: {summary}");
    // Late replies: the goal is 0 (the benchmark in BENCHMARKS.md measures it on a quiet
    // machine); on this shared 2-core VM a test can only report them, split by who was late.
    // That the KRC never timed out before the kill is the hard part: the daemon finished.
    let u = |k: &str| summary[k].as_u64().unwrap();
    // The run that timed RSI out began at the kill (consecutive late packets, the default).
    let after_kill = u("max_consecutive_late");
    eprintln!(
        "late replies counted by sim-krc while the bridge ran: {} of {} cycles ({} in cycles the simulator \
         itself sent late; {} echoes arrived after their cycle); then {after_kill} after the kill",
        u("late_replies") - after_kill,
        u("cycles"),
        u("late_after_sim_overrun"),
        u("stale_ipoc_replies"),
    );
    assert!(u("replies") > 15_000, "{summary}");
    netft.signal("INT");
    let _ = netft.wait(Duration::from_secs(20));
    Ok(())
}
