//! Logs written to a file or a pipe are plain text: no ANSI colour codes (ESC, 0x1b).

use std::process::Command;
use std::time::Duration;

use super::support::{BRIDGE_MOCK, Guard, ORBITRIG, daemon_config, prefix, text, wait_for_daemon};

const ESC: u8 = 0x1b;

#[test]
fn piped_serve_and_bridge_logs_have_no_colour_codes() {
    let dir = tempfile::tempdir().unwrap();
    let p = prefix("ansi");
    let config = daemon_config(dir.path(), &p, 250.0);
    let mut daemon = Guard::spawn(
        "orbitrig serve",
        Command::new(ORBITRIG)
            .current_dir(dir.path())
            .arg("serve")
            .arg("--config")
            .arg(&config)
            .env("RUST_LOG", "info"),
    );
    let mock = Guard::spawn(
        "orbitrig-bridge-mock",
        Command::new(BRIDGE_MOCK)
            .current_dir(dir.path())
            .arg("--config")
            .arg(&config)
            .args(["--fifo-priority", "0"]),
    );
    wait_for_daemon(&p, &mut daemon);
    std::thread::sleep(Duration::from_millis(500));
    mock.signal("INT");
    let m = mock.wait(Duration::from_secs(30));
    daemon.signal("INT");
    let d = daemon.wait(Duration::from_secs(60));
    let log = text(&d.stderr);
    // There is a log to look at: the start-up line and the RT report at least.
    assert!(log.contains("INFO") && log.contains("orbitrig serve:"), "{log}");
    assert!(!d.stderr.contains(&ESC), "colour codes in the piped serve log:\n{}", log.escape_debug());
    assert!(
        !m.stderr.contains(&ESC),
        "colour codes in the piped bridge log:\n{}",
        text(&m.stderr).escape_debug()
    );
    assert!(!m.stdout.contains(&ESC) && !d.stdout.contains(&ESC));
}

#[test]
fn a_piped_bridge_error_is_plain_text() {
    let o = Command::new(BRIDGE_MOCK).args(["--config", "/nonexistent/orbitrig.toml"]).output().unwrap();
    assert!(!o.status.success());
    let stderr = text(&o.stderr);
    assert_eq!(stderr.trim_end(), "error: /nonexistent/orbitrig.toml: no such file");
    assert!(!o.stderr.contains(&ESC));
}

#[test]
fn a_piped_kuka_bridge_log_has_no_colour_codes() {
    let p = prefix("kuka-ansi");
    let bridge = Guard::spawn(
        "orbitrig-bridge-kuka",
        Command::new(env!("CARGO_BIN_EXE_orbitrig-bridge-kuka"))
            .current_dir(super::support::root())
            .args(["--no-netft", "--rsi-listen", "127.0.0.1:0", "--prefix", &p])
            .env("RUST_LOG", "info"),
    );
    std::thread::sleep(Duration::from_secs(2));
    bridge.signal("INT");
    let o = bridge.wait(Duration::from_secs(30));
    let log = text(&o.stderr);
    assert!(log.contains("INFO") && log.contains("waiting for the KRC"), "{log}");
    assert!(!o.stderr.contains(&ESC), "colour codes in the piped bridge log:\n{}", log.escape_debug());
}
