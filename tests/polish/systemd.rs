//! The units in `systemd/`: a daemon the watchdog keeps killing ends in a failed unit that
//! is reported, the controller is shielded from the OOM killer, `ExecStart` never starts a
//! motion by itself, and the mock bridge takes its rate from the daemon's file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use super::support::{BRIDGE_MOCK, Guard, ORBITRIG, daemon_config, prefix, root, text, wait_for_daemon};
use crate::runtime_support::{unit_section, unit_value};

/// `key -> values` of the section `[name]` of `unit` in `systemd/`.
fn section(unit: &str, name: &str) -> HashMap<String, Vec<String>> {
    unit_section(&std::fs::read_to_string(root().join("systemd").join(unit)).unwrap(), name)
}

/// systemd's time spans as the units write them: `2s`, `300s`, `5min`.
fn seconds(v: &str) -> f64 {
    let (n, unit) = v.split_at(v.find(|c: char| !c.is_ascii_digit() && c != '.').unwrap_or(v.len()));
    let n: f64 = n.parse().unwrap_or_else(|_| panic!("time span {v}"));
    match unit {
        "" | "s" => n,
        "min" => 60.0 * n,
        other => panic!("unit {other} in {v}"),
    }
}

/// `orbitrig`'s (or the mock's) own parser on a unit's `ExecStart=`, run in parse-only mode.
fn parsed_exec_start(unit: &str) -> String {
    let exec = unit_value(&section(unit, "Service"), "ExecStart").to_string();
    let mut words = exec.split_whitespace();
    let program = words.next().unwrap();
    let binary = match program {
        "/usr/local/bin/orbitrig" => ORBITRIG,
        "/usr/local/bin/orbitrig-bridge-mock" => BRIDGE_MOCK,
        other => panic!("{unit}: unexpected program {other}"),
    };
    let o = Command::new(binary).args(words).env("ORBITRIG_PARSE_ONLY", "1").output().unwrap();
    assert!(o.status.success(), "{unit}: ExecStart does not parse: {}", text(&o.stderr));
    text(&o.stdout)
}

#[test]
fn a_unit_that_keeps_failing_ends_failed_and_is_reported() {
    for unit in ["orbitrig.service", "orbitrig-bridge-mock.service"] {
        let (u, s) = (section(unit, "Unit"), section(unit, "Service"));
        assert_eq!(unit_value(&s, "Restart"), "on-failure", "{unit}");
        let interval = seconds(unit_value(&u, "StartLimitIntervalSec"));
        let burst: f64 = unit_value(&u, "StartLimitBurst").parse().unwrap();
        assert!(burst >= 2.0, "{unit}: one failure alone must not end it");
        // A process that fails right after it started (for the daemon: the watchdog kills it
        // one WatchdogSec after its last ping) comes back every RestartSec + that: the limit
        // must be reached within the interval, or it restarts forever.
        let watchdog = s.get("WatchdogSec").map_or(0.0, |v| seconds(&v[0]));
        let cycle = seconds(unit_value(&s, "RestartSec")) + watchdog;
        assert!(
            burst * cycle < interval,
            "{unit}: {burst} restarts every {cycle} s never exhaust {interval} s"
        );
        assert_eq!(unit_value(&u, "OnFailure"), "orbitrig-failure@%N.service", "{unit}");
    }
    // The failure report: a one-shot template that logs at priority crit and runs the rig's hook.
    let f = section("orbitrig-failure@.service", "Service");
    assert_eq!(unit_value(&f, "Type"), "oneshot");
    let exec = &f["ExecStart"];
    assert!(exec.iter().any(|e| e.contains("<2>%i.service failed")), "{exec:?}");
    assert!(exec.iter().any(|e| e.contains("/etc/orbitrig/on-failure")), "{exec:?}");
    assert_eq!(unit_value(&f, "User"), unit_value(&section("orbitrig.service", "Service"), "User"));
    assert_eq!(unit_value(&f, "RemoveIPC"), "no", "the same user's iceoryx2 memory must survive this unit");
}

#[test]
fn the_controller_is_the_oom_killers_last_choice() {
    for unit in ["orbitrig.service", "orbitrig-bridge-mock.service"] {
        let s = section(unit, "Service");
        assert_eq!(unit_value(&s, "LimitMEMLOCK"), "infinity", "{unit}");
        let adj: i32 = unit_value(&s, "OOMScoreAdjust").parse().unwrap();
        assert!((-999..=-500).contains(&adj), "{unit}: OOMScoreAdjust {adj}");
    }
}

#[test]
fn exec_start_never_starts_a_motion_by_itself() {
    // What the daemon's own parser makes of the unit's command line.
    let parsed = parsed_exec_start("orbitrig.service");
    assert!(parsed.contains("Serve(ServeArgs {"), "{parsed}");
    assert!(parsed.contains("plan: None"), "a restart would load a plan: {parsed}");
    assert!(parsed.contains("start: false"), "a restart would start a motion: {parsed}");
    assert!(parsed.contains("config: \"/etc/orbitrig/orbitrig.toml\""), "{parsed}");
    let text = std::fs::read_to_string(root().join("systemd/orbitrig.service")).unwrap();
    assert!(text.contains("a restart must not replay a plan from t = 0"), "the why is in the unit");
}

#[test]
fn the_mock_unit_reads_the_daemons_file() {
    let parsed = parsed_exec_start("orbitrig-bridge-mock.service");
    let daemon = unit_value(&section("orbitrig.service", "Service"), "ExecStart").to_string();
    let file = daemon.split_whitespace().skip_while(|w| *w != "--config").nth(1).unwrap();
    assert!(parsed.contains(&format!("config: Some(\"{file}\")")), "{parsed}");
    // Nothing the file gives is overridden on the command line.
    for field in ["prefix: None", "robot: None", "rate_hz: None"] {
        assert!(parsed.contains(field), "{field}: {parsed}");
    }
}

/// The mock publishes a state for each setpoint and, between setpoints, one per period of
/// its own rate: states per received setpoint tell the rate it runs at.
fn states_per_setpoint(dir: &Path, config: &Path, prefix: &str, mock_extra: &[&str]) -> f64 {
    let mut daemon = Guard::spawn(
        "orbitrig serve",
        Command::new(ORBITRIG).current_dir(dir).arg("serve").arg("--config").arg(config),
    );
    let mock = Guard::spawn(
        "orbitrig-bridge-mock",
        Command::new(BRIDGE_MOCK)
            .current_dir(dir)
            .arg("--config")
            .arg(config)
            .args(["--fifo-priority", "0"])
            .args(mock_extra),
    );
    wait_for_daemon(prefix, &mut daemon);
    std::thread::sleep(Duration::from_secs(2));
    mock.signal("INT");
    let m = mock.wait(Duration::from_secs(30));
    daemon.signal("INT");
    let _ = daemon.wait(Duration::from_secs(60));
    let report: serde_json::Value = serde_json::from_str(text(&m.stdout).trim())
        .unwrap_or_else(|e| panic!("mock report ({e}): {}{}", text(&m.stdout), text(&m.stderr)));
    let (states, received) = (report["states_sent"].as_f64().unwrap(), report["received"].as_f64().unwrap());
    assert!(received > 100.0, "the mock heard the daemon on the file's prefix: {report}");
    states / received
}

#[test]
fn the_mock_takes_the_servo_rate_from_the_daemons_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = prefix("rate");
    let config: PathBuf = daemon_config(dir.path(), &p, 250.0);
    // Prefix, rate and robot from the file: one state per setpoint.
    let matched = states_per_setpoint(dir.path(), &config, &p, &[]);
    // The same file with the rate overridden to the old default: four states per setpoint.
    let overridden = states_per_setpoint(dir.path(), &config, &p, &["--rate-hz", "1000"]);
    eprintln!("states per setpoint: {matched:.2} at the file's 250 Hz, {overridden:.2} at --rate-hz 1000");
    assert!(matched < 1.5, "the mock does not run at the file's 250 Hz: {matched:.2} states per setpoint");
    assert!(overridden > 3.0, "--rate-hz 1000 should give ~4 states per 250 Hz setpoint: {overridden:.2}");
}

fn systemd_analyze() -> Option<PathBuf> {
    let o = Command::new("systemd-analyze").arg("--version").output().ok()?;
    o.status.success().then(|| PathBuf::from("systemd-analyze"))
}

#[test]
fn systemd_analyze_verifies_all_three_units() {
    let Some(sa) = systemd_analyze() else {
        eprintln!("SKIPPED: systemd-analyze not found; the units in systemd/ were not verified");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let bin = Path::new(ORBITRIG).parent().unwrap();
    let units = ["orbitrig.service", "orbitrig-bridge-mock.service", "orbitrig-failure@.service"];
    let paths: Vec<PathBuf> = units
        .iter()
        .map(|u| {
            let t = std::fs::read_to_string(root().join("systemd").join(u)).unwrap();
            let p = dir.path().join(u);
            std::fs::write(&p, t.replace("/usr/local/bin/", &format!("{}/", bin.display()))).unwrap();
            p
        })
        .collect();
    // The instance OnFailure= starts, as well as the template.
    let instance = dir.path().join("orbitrig-failure@orbitrig.service");
    let o = Command::new(&sa).args(["verify", "--man=no"]).args(&paths).arg(&instance).output().unwrap();
    let stderr = text(&o.stderr);
    assert!(o.status.success(), "systemd-analyze verify failed:\n{stderr}");
    for u in ["orbitrig.service", "orbitrig-bridge-mock.service", "orbitrig-failure@"] {
        assert!(!stderr.contains(u), "systemd-analyze verify about {u}:\n{stderr}");
    }
    let o = Command::new(&sa).args(["security", "--offline=yes"]).arg(&paths[2]).output().unwrap();
    let out = text(&o.stdout);
    let line = out.lines().find(|l| l.contains("Overall exposure level")).expect("exposure");
    let figure: f64 = line.split(':').nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap();
    eprintln!("orbitrig-failure@.service: exposure {figure}");
    assert!(figure <= 3.0, "{line}");
}
