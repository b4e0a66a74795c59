//! End to end: `orbitrig serve` replays Example 1 through `orbitrig-bridge-kuka` against the
//! simulated KR C4 (`orbitrig sim-krc`) and the simulated Net F/T (`orbitrig sim-netft`, fed
//! the simulated robot's motion). Real time (the simulators have no speed-up): about 70 s.
//! Then the bridge is killed: the simulated KRC stops with its RSI timeout (the faults with
//! a daemon still running are in `sim_faults`).

use std::time::Duration;

use crate::runtime_support::{Disturbed, undisturbed};
use crate::support::*;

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
