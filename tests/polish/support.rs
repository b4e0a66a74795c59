//! Child processes killed on every exit path, unique service prefixes, the binaries.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

pub const ORBITRIG: &str = env!("CARGO_BIN_EXE_orbitrig");
pub const BRIDGE_MOCK: &str = env!("CARGO_BIN_EXE_orbitrig-bridge-mock");

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A service prefix no other test or run uses.
pub fn prefix(tag: &str) -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos();
    format!("orbitrig-polish-{}-{nanos}-{tag}/", std::process::id())
}

/// `orbitrig ARGS` run to completion from `dir` (stdout and stderr piped, so not a terminal).
pub fn orbitrig_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(ORBITRIG).current_dir(dir).args(args).env_remove("RUST_LOG").output().expect("run orbitrig")
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Children killed on every exit path: the runtime tests' guard.
pub use crate::runtime_support::Guard;

/// Waits until a daemon on `prefix` publishes its status (`orbitrig status` succeeds).
pub fn wait_for_daemon(prefix: &str, daemon: &mut Guard) {
    let end = Instant::now() + Duration::from_secs(120);
    loop {
        if let Some(status) = daemon.child.as_mut().and_then(|c| c.try_wait().unwrap()) {
            panic!("the daemon exited early ({status})");
        }
        let o = Command::new(ORBITRIG).args(["status", "--prefix", prefix]).output().unwrap();
        if o.status.success() {
            return;
        }
        assert!(Instant::now() < end, "no status from the daemon on {prefix}: {}", text(&o.stderr));
    }
}

/// A daemon configuration in `dir`: the shipped one with another rate, the robot by
/// absolute path, and `prefix`.
pub fn daemon_config(dir: &Path, prefix: &str, rate_hz: f64) -> PathBuf {
    let shipped = std::fs::read_to_string(root().join("config/orbitrig.toml")).unwrap();
    let robot = root().join("config/robots/kr60.toml");
    let text = shipped
        .replace("service_prefix = \"orbitrig/\"", &format!("service_prefix = \"{prefix}\""))
        .replace("robot = \"robots/kr60.toml\"", &format!("robot = \"{}\"", robot.display()))
        .replace("rate_hz = 1000.0", &format!("rate_hz = {rate_hz:.1}"))
        .replace("fifo_priority = 80", "fifo_priority = 0")
        .replace("lock_memory = true", "lock_memory = false");
    for (key, want) in [("service_prefix", prefix.to_string()), ("rate_hz", format!("{rate_hz:.1}"))] {
        assert!(text.contains(&want), "{key} not replaced in the shipped config");
    }
    let path = dir.join("orbitrig.toml");
    std::fs::write(&path, text).unwrap();
    path
}
