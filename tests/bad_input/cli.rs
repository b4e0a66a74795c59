//! Bad input as an operator meets it: `orbitrig check`, `orbitrig plan` and `orbitrig
//! serve` on a table of broken robot, scenario, plan and daemon config files (real
//! processes); and a running daemon with a mock bridge asked to `ctl load` a tampered plan
//! and a scenario with NaN. Each must end with `file:key: problem` on stderr (or in the
//! refusal), a non-zero exit, no panic, and no motion: the mock bridge's record shows that
//! nothing but its own position was ever commanded. The random mutations are in
//! tests/bad_input/loaders.rs; this is the process-level table.

use crate::{bad_input_support, runtime_support};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use bad_input_support::mutate::reseal;
use bad_input_support::{read, root, write_fixture};
use orbitrig::bridge::mock::read_record;
use orbitrig::config::plan_file::render;
use orbitrig_ipc::ServoMode;
use runtime_support::{bridge, config_with, daemon_bare, prefix, wait_status};
use serde_json::Value;

const HANG: Duration = Duration::from_secs(120);

/// Runs `orbitrig <args>` from the repository root; (success, stderr).
fn orbitrig(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_orbitrig")).current_dir(root()).args(args).output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Asserts a failed run whose stderr names `file:key` and did not panic.
fn assert_refused(what: &str, (ok, stderr): (bool, String), file: &Path, key: &str) {
    let want = format!("{}:{key}", file.display());
    assert!(!ok, "{what}: exit status success\n{stderr}");
    assert!(!stderr.contains("panicked"), "{what}: panicked\n{stderr}");
    assert!(stderr.contains(&want), "{what}: stderr lacks {want:?}\n{stderr}");
}

/// `text` with the first `from` (after the header comment) replaced by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    let body = text.find("\nname = ").unwrap_or(0);
    let (head, tail) = text.split_at(body);
    assert!(tail.contains(from), "{from}");
    format!("{head}{}", tail.replacen(from, to, 1))
}

fn robot_abs() -> String {
    format!("robot = {:?}", root().join("config/robots/kr60.toml").display().to_string())
}

#[test]
fn check_refuses_broken_robot_files_by_key() {
    let dir = tempfile::tempdir().unwrap();
    let kr60 = read("config/robots/kr60.toml");
    let mut bad_utf8 = kr60.clone().into_bytes();
    let at = kr60.find("a_mm = 350.0").unwrap();
    bad_utf8[at] = 0xff;
    let utf8_key = format!("line {} col 1", kr60[..at].matches('\n').count() + 1);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("nan", edit(&kr60, "qd_max_deg_s = 128.0", "qd_max_deg_s = nan").into(), "joints[0].qd_max_deg_s"),
        ("min > max", edit(&kr60, "q_min_deg = -185.0", "q_min_deg = 186.0").into(), "joints[0].q_max_deg"),
        (
            "huge inertia",
            edit(&kr60, "[6.933, 7.200, 6.933, 0.0", "[1e308, 7.200, 6.933, 1e308").into(),
            "joints[0].link_inertia_kgm2",
        ),
        (
            "unknown key",
            edit(&kr60, "wrist_q5_deg = 0.5", "wrist_q5_deg = 0.5\nwrist_q4_deg = 1").into(),
            "line ",
        ),
        // Cut inside the header comment: no table left to tell what the file is.
        ("truncated early", kr60.as_bytes()[..kr60.len() / 8].to_vec(), "joints, t_p_s"),
        ("truncated", kr60.as_bytes()[..kr60.len() * 3 / 4].to_vec(), "line "),
        ("not UTF-8", bad_utf8, &utf8_key),
    ];
    for (what, bytes, key) in cases {
        let file = dir.path().join(format!("{}.toml", what.replace(' ', "_")));
        std::fs::write(&file, bytes).unwrap();
        assert_refused(what, orbitrig(&["check", file.to_str().unwrap()]), &file, key);
    }
}

#[test]
fn check_and_plan_refuse_broken_scenarios_by_key() {
    let dir = tempfile::tempdir().unwrap();
    let e1 = read("config/scenarios/example1.toml").replace("robot = \"../robots/kr60.toml\"", &robot_abs());
    let cases = [
        ("t_p nan", edit(&e1, "t_p_s = 60.0", "t_p_s = nan"), "t_p_s"),
        ("negative gamma", edit(&e1, "gamma_v_mm_s = 0.3", "gamma_v_mm_s = -1"), "tolerances.gamma_v_mm_s"),
        ("n_traj 0", edit(&e1, "n_traj = 1000", "n_traj = 0"), "planner.n_traj"),
        ("n_traj huge", edit(&e1, "n_traj = 1000", "n_traj = 4000000000"), "planner.n_traj"),
        ("n_traj beyond u32", edit(&e1, "n_traj = 1000", "n_traj = 18446744073709551616"), "line "),
        (
            "rate overflow",
            edit(&e1, "rate_poly_deg_s = [2.0]", "rate_poly_deg_s = [2.0, 0, 0, 0, 0, 0, 0, 1e300]"),
            "attitude.precession",
        ),
        ("empty array", edit(&e1, "axis = [1.0, 0.0, 0.0]", "axis = []"), "line "),
        (
            "unreachable",
            edit(&e1, "centre_start_mm = [1450.0, 0.0, 1200.0]", "centre_start_mm = [5000.0, 0.0, 1200.0]"),
            "centroid",
        ),
    ];
    for (what, text, key) in cases {
        let file = dir.path().join(format!("{}.toml", what.replace(' ', "_")));
        std::fs::write(&file, text).unwrap();
        let path = file.to_str().unwrap();
        assert_refused(what, orbitrig(&["check", path]), &file, key);
        let out = dir.path().join("plan.json");
        assert_refused(what, orbitrig(&["plan", path, "-o", out.to_str().unwrap(), "--quiet"]), &file, key);
        assert!(!out.exists(), "{what}: a plan was written");
    }
}

/// A written plan's text edited through its JSON value, optionally re-checksummed.
fn edited_plan(text: &str, fresh_checksum: bool, edit: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(text).unwrap();
    edit(&mut v);
    if fresh_checksum {
        reseal(&mut v);
    }
    render(&v)
}

/// The fixture's plan in a few broken forms: (name, text, key named).
fn broken_plans(plan_text: &str) -> Vec<(&'static str, String, &'static str)> {
    let q = |v: &mut Value| v["trajectory"]["q_rad"][17][2].as_f64().unwrap();
    vec![
        (
            "tampered",
            edited_plan(plan_text, false, |v| v["trajectory"]["q_rad"][17][2] = Value::from(q(v) + 1e-3)),
            "trajectory",
        ),
        ("truncated", plan_text[..plan_text.len() * 2 / 3].to_string(), "line "),
        (
            "resealed null",
            edited_plan(plan_text, true, |v| v["trajectory"]["qd_rad_s"][5][1] = Value::Null),
            "trajectory.qd_rad_s[5][1]",
        ),
        (
            "resealed short",
            edited_plan(plan_text, true, |v| {
                v["trajectory"]["tau_nm"].as_array_mut().unwrap().pop();
            }),
            "trajectory.tau_nm",
        ),
        (
            "resealed missing",
            edited_plan(plan_text, true, |v| {
                v.as_object_mut().unwrap().remove("energy_j");
            }),
            "energy_j",
        ),
    ]
}

/// `orbitrig serve` reads its config, the robot and the initial plan (checksum and full
/// re-verification) before `runtime::daemon::run_threads` opens any iceoryx2 port, so a bad
/// one ends the process before a setpoint publisher exists; the listening bridge confirms it.
#[test]
fn check_and_serve_refuse_broken_plans_by_key_before_any_setpoint() {
    let dir = tempfile::tempdir().unwrap();
    let (_scenario, plan) = write_fixture(&dir);
    let text = std::fs::read_to_string(&plan).unwrap();
    assert!(orbitrig(&["check", plan.to_str().unwrap()]).0, "the fixture plan passes check");
    let cfg = config_with("bad-input-plan", &[]);
    for (what, bad, key) in broken_plans(&text) {
        let file = dir.path().join(format!("{}.json", what.replace(' ', "_")));
        std::fs::write(&file, &bad).unwrap();
        assert_refused(what, orbitrig(&["check", file.to_str().unwrap()]), &file, key);
        // serve refuses the initial plan before it opens a port: a listening bridge gets nothing.
        let p = prefix("badplan");
        let record = dir.path().join(format!("{}.csv", what.replace(' ', "_")));
        let br = bridge(&p, &record, &[]);
        let d = daemon_bare(&p, &cfg, &["--plan", file.to_str().unwrap(), "--start"]);
        let out = d.wait(HANG);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_refused(&format!("serve {what}"), (out.status.success(), stderr), &file, key);
        br.signal("TERM");
        let rep = bridge_report(&br.wait(HANG));
        assert_eq!(rep["received"], 0, "serve {what}: the bridge received setpoints: {rep}");
    }
    let _ = std::fs::remove_file(&cfg);
}

#[test]
fn serve_refuses_a_broken_config_by_key_before_any_setpoint() {
    let cases: [(&str, &str, &str, &str); 5] = [
        ("rate", "rate_hz = 1000.0", "rate_hz = nan", "servo.rate_hz"),
        ("tracking", "tracking_max_rad = 0.02", "tracking_max_rad = 1e308", "monitors.tracking_max_rad"),
        ("stale", "stale_cycles = 20", "stale_cycles = -1", "line "),
        ("unknown", "[rt]", "[rt]\nfifo_prio = 3", "line "),
        ("priority", "fifo_priority = 80", "fifo_priority = 4294967296", "line "),
    ];
    for (tag, from, to, key) in cases {
        let cfg = config_with(&format!("bad-input-cfg-{tag}"), &[(from, to)]);
        let p = prefix("badcfg");
        let record =
            std::env::temp_dir().join(format!("orbitrig-bad-input-{}-{tag}.csv", std::process::id()));
        let br = bridge(&p, &record, &[]);
        let d = daemon_bare(&p, &cfg, &["--plan", "config/scenarios/example1.toml", "--start"]);
        let out = d.wait(HANG);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_refused(tag, (out.status.success(), stderr), &cfg, key);
        br.signal("TERM");
        let rep = bridge_report(&br.wait(HANG));
        assert_eq!(rep["received"], 0, "{tag}: {rep}");
        let _ = std::fs::remove_file(&cfg);
        let _ = std::fs::remove_file(&record);
    }
}

fn bridge_report(out: &std::process::Output) -> Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.lines().last().unwrap_or(""))
        .unwrap_or_else(|e| panic!("{e}: {text}\n{}", String::from_utf8_lossy(&out.stderr)))
}

/// A running daemon asked to load a tampered plan and a scenario with NaN refuses both,
/// naming file and key, and stays idle: every setpoint the bridge received is its own
/// measured position at rest.
#[test]
fn ctl_load_of_bad_files_is_refused_and_the_servo_stays_idle() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, plan) = write_fixture(&dir);
    let text = std::fs::read_to_string(&plan).unwrap();
    let (_, tampered, key) = broken_plans(&text).swap_remove(0);
    let tampered_file = dir.path().join("t.json");
    std::fs::write(&tampered_file, tampered).unwrap();
    let nan_file = dir.path().join("n.toml");
    std::fs::write(
        &nan_file,
        edit(&std::fs::read_to_string(&scenario).unwrap(), "t_p_s = 60.0", "t_p_s = nan"),
    )
    .unwrap();

    let p = prefix("badctl");
    let record = dir.path().join("ctl.csv");
    let cfg = config_with("bad-input-ctl", &[]);
    let br = bridge(&p, &record, &[]);
    let mut d = daemon_bare(&p, &cfg, &[]);
    wait_status(&p, &mut d, HANG, |s| s.state == ServoMode::Idle as u32 && s.cycles > 100);
    let loads: [(&PathBuf, &str); 2] = [(&tampered_file, key), (&nan_file, "t_p_s")];
    for (file, key) in loads {
        let o = Command::new(env!("CARGO_BIN_EXE_orbitrig"))
            .current_dir(root())
            .args(["ctl", "--prefix", &p, "load", file.to_str().unwrap()])
            .output()
            .unwrap();
        let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert_refused("ctl load", (o.status.success(), said), file, key);
    }
    let (ok, said) = orbitrig(&["ctl", "--prefix", &p, "start"]);
    assert!(!ok && said.contains("no plan loaded"), "{said}");
    let st = wait_status(&p, &mut d, HANG, |s| s.cycles > 300);
    assert_eq!(st.state, ServoMode::Idle as u32);
    assert_eq!(st.plan_id, 0);
    d.signal("TERM");
    assert!(d.wait(HANG).status.success());
    br.signal("TERM");
    let rep = bridge_report(&br.wait(HANG));
    assert_eq!(rep["limit_violations"], 0, "{rep}");
    let q0: [f64; 6] = [0.0f64, -90.0, 90.0, 0.0, 45.0, 0.0].map(f64::to_radians);
    let sent = read_record(&record).unwrap();
    assert_eq!(rep["received"].as_u64(), Some(sent.len() as u64), "{rep}");
    eprintln!("the bridge received {} setpoints, all at rest at its own position", sent.len());
    for s in &sent {
        assert!(
            s.mode == ServoMode::Idle as u32 || s.mode == ServoMode::Holding as u32,
            "setpoint {} in mode {}",
            s.sequence,
            s.mode
        );
        assert_eq!(s.q_rad, q0, "setpoint {} moves the robot", s.sequence);
        assert!(
            s.qd_rad_s.iter().chain(&s.qdd_rad_s2).all(|&x| x == 0.0),
            "setpoint {} not at rest",
            s.sequence
        );
    }
    let _ = std::fs::remove_file(&cfg);
}
