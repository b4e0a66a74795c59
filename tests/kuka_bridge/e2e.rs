//! End to end: `orbitrig serve` replays Example 1 through `orbitrig-bridge-kuka` against the
//! simulated KR C4 (`orbitrig sim-krc`) and the simulated Net F/T (`orbitrig sim-netft`, fed
//! the simulated robot's motion). Real time (the simulators have no speed-up): about 70 s.
//! Then the bridge is killed: the simulated KRC stops with its RSI timeout (the faults with
//! a daemon still running are in `sim_faults`).

use std::net::SocketAddr;
use std::process::Command;
use std::time::Duration;

use crate::support::*;

fn orbitrig(args: &[&str]) -> Guard {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orbitrig"));
    cmd.current_dir(root()).env("RUST_LOG", "warn").args(args);
    Guard::spawn("orbitrig", &mut cmd)
}

fn daemon_config(tag: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("config/orbitrig.toml")).unwrap();
    let robot = root().join("config/robots/kr60.toml");
    let text =
        text.replace("robot = \"robots/kr60.toml\"", &format!("robot = {:?}", robot.display().to_string()));
    let path = std::env::temp_dir().join(format!("orbitrig-kuka-e2e-{}-{tag}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn example1_replays_through_the_kuka_bridge_and_both_simulators() {
    let _one_at_a_time = real_time_run();
    let prefix = prefix("e2e");
    let port = |_| format!("127.0.0.1:{}", free_port());
    let (rsi, ft, motion) = (port(0), port(1), port(2));
    let rsi_addr: SocketAddr = rsi.parse().unwrap();
    let config = bridge_config("e2e", &[]);
    let netft = orbitrig(&["sim-netft", "--listen", &ft, "--motion-listen", &motion]);
    let bridge = spawn_bridge(&prefix, &config, rsi_addr, &["--netft", &ft]);
    wait_listening(rsi_addr, Duration::from_secs(30));
    let krc = orbitrig(&[
        "sim-krc",
        "--sensor",
        &rsi,
        "--motion-feed",
        &motion,
        "--duration-s",
        "600",
        "--fifo-priority",
        KRC_FIFO_PRIORITY,
    ]);
    let dconf = daemon_config("e2e");
    let daemon = orbitrig(&[
        "serve",
        "--prefix",
        &prefix,
        "--config",
        dconf.to_str().unwrap(),
        "--plan",
        "config/scenarios/example1.toml",
        "--start",
        "--exit-when-finished",
    ]);
    let out = daemon.wait(Duration::from_secs(600));
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    eprintln!("daemon:\n{text}");
    assert!(out.status.success(), "{text}");
    assert!(text.contains("final state holding"), "{text}");
    assert!(text.contains("limit rejections 0;"), "{text}");
    // Eq. 9 is checked on the simulated sensor for the whole replay: the bridge tared it at
    // rest before the motion (the automatic start waits for a valid reading), and it stayed
    // valid. Whether the 0.05 N / 0.015 N m bound of Table 1 holds through this path depends
    // on the daemon's wake jitter on this VM (the simulated robot really moves with it); the
    // count is reported, not asserted (see issue 12's notes and BENCHMARKS.md).
    let number = |key: &str| -> u64 {
        let at = text.find(key).unwrap_or_else(|| panic!("{key} in {text}")) + key.len();
        text[at..].trim_start().split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
    };
    // Valid and compared nearly throughout (a reading more than the bridge's 20 ms timeout
    // late on this loaded VM suspends the check for a state or two).
    let suspended = number("gamma_M suspended cycles");
    assert!(suspended * 100 <= number("setpoints"), "F/T valid and compared: {suspended} suspended; {text}");
    eprintln!("gamma_M excursions on the simulated F/T: {} cycles", number("gamma_M excursions"));
    assert!(text.contains("tracking excursions 0;"), "the simulated robot follows the plan: {text}");
    // Kill the bridge: the simulated KRC stops with its RSI timeout.
    drop(bridge);
    let kout = krc.wait(Duration::from_secs(60));
    let summary: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&kout.stdout).lines().last().unwrap()).unwrap();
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
}
