//! Shared helpers of the multi-process runtime tests: unique service prefixes, child
//! processes killed on every exit path, and a status reader on the real transport.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use orbitrig_ipc::{ClientPorts, ServiceNames, Status, Transport};

/// A child process that is killed (SIGKILL) and reaped when dropped, unless waited for.
pub struct Guard {
    pub child: Option<Child>,
    pub name: &'static str,
}

impl Guard {
    pub fn spawn(name: &'static str, cmd: &mut Command) -> Self {
        let child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("spawn");
        Self { child: Some(child), name }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, |c| c.id())
    }

    /// Sends `signal` (e.g. "TERM", "INT") with kill(1).
    pub fn signal(&self, signal: &str) {
        let ok = Command::new("kill").arg(format!("-{signal}")).arg(self.pid().to_string()).status().unwrap();
        assert!(ok.success(), "kill -{signal} {}", self.name);
    }

    /// Waits for exit, at most `limit` (a hang guard, not a timing assertion).
    pub fn wait(mut self, limit: Duration) -> Output {
        let mut child = self.child.take().unwrap();
        let end = Instant::now() + limit;
        loop {
            if child.try_wait().unwrap().is_some() {
                return child.wait_with_output().unwrap();
            }
            if Instant::now() > end {
                let _ = child.kill();
                let out = child.wait_with_output().unwrap();
                panic!("{} hung; stderr:\n{}", self.name, String::from_utf8_lossy(&out.stderr));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn try_status(&mut self) -> Option<ExitStatus> {
        self.child.as_mut().and_then(|c| c.try_wait().unwrap())
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A service prefix no other test or run uses.
pub fn prefix(tag: &str) -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos();
    format!("orbitrig-test-{}-{nanos}-{tag}/", std::process::id())
}

pub fn bridge(prefix: &str, record: &Path, extra: &[&str]) -> Guard {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orbitrig-bridge-mock"));
    cmd.current_dir(root()).args(["--prefix", prefix, "--record"]).arg(record).args(extra);
    Guard::spawn("orbitrig-bridge-mock", &mut cmd)
}

/// `orbitrig serve` planning Example 1 at start and starting it.
pub fn daemon(prefix: &str, config: &Path, extra: &[&str]) -> Guard {
    let mut args = vec!["--plan", "config/scenarios/example1.toml", "--start"];
    args.extend_from_slice(extra);
    daemon_bare(prefix, config, &args)
}

/// Example 1 with its motion time cut to `t_p_s` (the same target motion, a shorter replay),
/// in a temp dir: for tests whose point is a fault and a resume, not the whole minute.
pub fn short_example1(tag: &str, t_p_s: f64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("config/scenarios/example1.toml")).unwrap();
    let robot = root().join("config/robots/kr60.toml");
    let robot_line = "robot = \"../robots/kr60.toml\"";
    assert!(text.contains(robot_line) && text.contains("t_p_s = 60.0"), "example1.toml changed");
    let text = text
        .replace(robot_line, &format!("robot = {:?}", robot.display().to_string()))
        .replace("t_p_s = 60.0", &format!("t_p_s = {t_p_s:?}"));
    let path = std::env::temp_dir().join(format!("orbitrig-{}-{tag}-scenario.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

/// `orbitrig serve` with only `extra` arguments.
pub fn daemon_bare(prefix: &str, config: &Path, extra: &[&str]) -> Guard {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orbitrig"));
    cmd.current_dir(root())
        .env("RUST_LOG", "info")
        .args(["serve", "--prefix", prefix, "--config"])
        .arg(config)
        .args(extra);
    Guard::spawn("orbitrig serve", &mut cmd)
}

/// Runs `orbitrig <args>`; (success, stdout + stderr).
pub fn orbitrig(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_orbitrig")).current_dir(root()).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    (o.status.success(), text)
}

/// A copy of `config/orbitrig.toml` with some lines replaced, in a temp dir.
pub fn config_with(tag: &str, replace: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("config/orbitrig.toml")).unwrap();
    let robot = root().join("config/robots/kr60.toml");
    text =
        text.replace("robot = \"robots/kr60.toml\"", &format!("robot = {:?}", robot.display().to_string()));
    for (a, b) in replace {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let path = std::env::temp_dir().join(format!("orbitrig-{}-{tag}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

/// Reads the daemon's status until `pred` holds; panics after `limit` (hang guard) or if
/// `daemon` exits first.
pub fn wait_status(
    prefix: &str,
    daemon: &mut Guard,
    limit: Duration,
    pred: impl Fn(&Status) -> bool,
) -> Status {
    let names = ServiceNames::new(prefix).unwrap();
    let (node, _) =
        orbitrig_ipc::ports::node(&format!("orbitrig-test-reader-{}", std::process::id())).unwrap();
    let ports: ClientPorts = ClientPorts::open(&node, &names).unwrap();
    let _keep: &iceoryx2::prelude::Node<Transport> = &node;
    let end = Instant::now() + limit;
    let mut last = None;
    loop {
        while let Some(s) = ports.status.receive().unwrap() {
            last = Some(*s.payload());
        }
        if let Some(s) = last
            && pred(&s)
        {
            return s;
        }
        if let Some(code) = daemon.try_status() {
            panic!("daemon exited early ({code}); last status {last:?}");
        }
        assert!(Instant::now() < end, "condition not reached; last status {last:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Records every setpoint the daemon sends, independently of any bridge (a second
/// subscriber on the setpoint service), on a FIFO-priority thread so it keeps up.
pub struct Tap {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handle: Option<std::thread::JoinHandle<Vec<orbitrig_ipc::Setpoint>>>,
}

impl Tap {
    pub fn open(prefix: &str) -> Self {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (s, p) = (stop.clone(), prefix.to_string());
        let handle = std::thread::spawn(move || {
            let _ = orbitrig::rt::setup_current_thread(&orbitrig::rt::RtConfig {
                fifo_priority: 60,
                lock_memory: false,
                cpus: vec![],
            });
            let names = ServiceNames::new(&p).unwrap();
            let (node, _) =
                orbitrig_ipc::ports::node(&format!("orbitrig-test-tap-{}", std::process::id())).unwrap();
            let ports = orbitrig_ipc::BridgePorts::open(&node, &names).unwrap();
            ready_tx.send(()).unwrap();
            let mut got = Vec::with_capacity(1 << 18);
            while !s.load(std::sync::atomic::Ordering::Relaxed) {
                while let Some(sp) = ports.setpoint.receive().unwrap() {
                    got.push(*sp.payload());
                }
                std::thread::sleep(Duration::from_micros(500));
            }
            got
        });
        ready_rx.recv().unwrap();
        Self { stop, handle: Some(handle) }
    }

    pub fn finish(mut self) -> Vec<orbitrig_ipc::Setpoint> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.handle.take().unwrap().join().unwrap()
    }
}

impl Drop for Tap {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

/// How many times each fault scenario runs: `ORBITRIG_FAULT_REPEAT`, default 2.
pub fn repeats() -> usize {
    std::env::var("ORBITRIG_FAULT_REPEAT").ok().and_then(|v| v.parse().ok()).unwrap_or(2)
}

/// Retries `orbitrig ctl --prefix <prefix> <cmd>` while it is refused with `retry_on`
/// in its message (e.g. the bridge still stale); the outcome of the last attempt.
pub fn ctl_until(prefix: &str, cmd: &str, retry_on: &str, limit: Duration) -> (bool, String) {
    let end = Instant::now() + limit;
    loop {
        let (ok, text) = orbitrig(&["ctl", "--prefix", prefix, cmd]);
        if ok || !text.contains(retry_on) || Instant::now() > end {
            return (ok, text);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The servo period of the shipped configuration (s).
pub const DT: f64 = 1e-3;

pub fn robot() -> orbitrig::model::robot::Robot {
    orbitrig::config::robot::load_robot(&root().join("config/robots/kr60.toml")).unwrap()
}

/// Independent check of a setpoint stream at the shipped 1 kHz: see [`check_stream_dt`].
pub fn check_stream(robot: &orbitrig::model::robot::Robot, sent: &[orbitrig_ipc::Setpoint]) {
    check_stream_dt(robot, sent, DT);
}

/// Independent check of a setpoint stream `dt` apart: gapless, q̇ consistent with q
/// (trapezoid: off by at most j·dt²/12 for a jerk j), every limit (1 % slack as
/// configured), jerk from consecutive accelerations.
pub fn check_stream_dt(robot: &orbitrig::model::robot::Robot, sent: &[orbitrig_ipc::Setpoint], dt: f64) {
    let l = &robot.limits;
    // Setpoints are stamped with their deadlines, so gaps are whole periods (of wall time,
    // whatever the speed-up): a daemon that overran sends the state at its next deadline,
    // the motion having advanced over the skipped ones up to its catch-up bound.
    let wall_period =
        sent.windows(2).map(|w| w[1].time_ns.saturating_sub(w[0].time_ns)).filter(|&g| g > 0).min();
    for w in sent.windows(2) {
        assert_eq!(w[1].sequence, w[0].sequence + 1, "gap after {}", w[0].sequence);
        let periods = wall_period.map_or(1, |p| plan_periods(&w[0], &w[1], p, dt));
        let h = periods as f64 * dt;
        for i in 0..6 {
            let v_fd = (w[1].q_rad[i] - w[0].q_rad[i]) / h;
            let v_mean = 0.5 * (w[1].qd_rad_s[i] + w[0].qd_rad_s[i]);
            let tol = (1.01 * l.qddd_max_rad_s3[i] * h * h / 12.0).max(1e-3);
            assert!(
                (v_fd - v_mean).abs() < tol,
                "q̇ inconsistent with q at {} ({periods} periods after the last; {v_fd} vs {v_mean}, joint {i})",
                w[1].sequence
            );
            assert!(w[1].q_rad[i] >= l.q_min_rad[i] - 1e-5 && w[1].q_rad[i] <= l.q_max_rad[i] + 1e-5);
            assert!(w[1].qd_rad_s[i].abs() <= l.qd_max_rad_s[i] * 1.01);
            assert!(w[1].qdd_rad_s2[i].abs() <= l.qdd_max_rad_s2[i] * 1.01);
            let jerk = (w[1].qdd_rad_s2[i] - w[0].qdd_rad_s2[i]) / h;
            assert!(jerk.abs() <= l.qddd_max_rad_s3[i] * 1.01, "jerk {jerk} at {}", w[1].sequence);
        }
    }
}

/// Servo periods the plan advanced from setpoint `a` to `b`, `wall_period_ns` of wall time
/// apart per period: one per deadline, skipped ones included up to the daemon's catch-up
/// bound (beyond it the plan time slipped).
pub fn plan_periods(
    a: &orbitrig_ipc::Setpoint,
    b: &orbitrig_ipc::Setpoint,
    wall_period_ns: u64,
    dt: f64,
) -> u64 {
    let catch_up = (orbitrig::runtime::servo::MAX_CATCH_UP_S / dt).floor() as u64;
    let gap = (b.time_ns.saturating_sub(a.time_ns) as f64 / wall_period_ns as f64).round() as u64;
    gap.clamp(1, 1 + catch_up)
}

/// The mock bridge's JSON report (its last stdout line).
pub fn bridge_report(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.lines().last().unwrap_or(""))
        .unwrap_or_else(|e| panic!("{e}: {text} {:?}\n{}", out.status, String::from_utf8_lossy(&out.stderr)))
}

/// Splits a recorded stream where the daemon stopped sending: standing still (holding)
/// with a stale bridge it sends nothing, and the next setpoint is re-synced to where the
/// robot is (or a restarted daemon counts from 1 again). Each piece is one continuous
/// stream for [`check_stream`]; the re-sync steps between them are [`resync_steps_rad`].
pub fn segments(sent: &[orbitrig_ipc::Setpoint], period_s: f64) -> Vec<&[orbitrig_ipc::Setpoint]> {
    let holding = orbitrig_ipc::ServoMode::Holding as u32;
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..sent.len() {
        let (a, b) = (&sent[k - 1], &sent[k]);
        let restarted = b.sequence <= a.sequence;
        // A hold with no setpoint for more than 4 periods: the stale rest, not an overrun.
        let paused_at_rest =
            a.mode == holding && b.time_ns.saturating_sub(a.time_ns) as f64 > 4.0 * period_s * 1e9;
        // Two holds at different positions: the hold was re-synced to the measured one.
        let resynced = a.mode == holding && b.mode == holding && a.q_rad != b.q_rad;
        if restarted || paused_at_rest || resynced {
            out.push(&sent[start..k]);
            start = k;
        }
    }
    out.push(&sent[start..]);
    out
}

/// Servo period of the fault tests (s): 250 Hz, the RSI-like rate of the shipped
/// configuration's comment. At 1 kHz, 3 cycles (3 ms) is below this shared VM's
/// scheduling stalls (measured: 9 false stale alarms in 30 s of normal replay, 7.5 ms
/// worst lateness of a SCHED_FIFO servo thread); 3 cycles of 4 ms gave none.
pub const FAULT_DT: f64 = 4e-3;

/// A copy of the shipped configuration for the fault tests: 250 Hz, stale after 3
/// cycles, status at 10 Hz, plus `replace`.
pub fn fault_config(tag: &str, replace: &[(&str, &str)]) -> PathBuf {
    let mut all = vec![
        ("stale_cycles = 20", "stale_cycles = 3"),
        ("rate_hz = 1000.0", "rate_hz = 250.0"),
        ("status_every_cycles = 100", "status_every_cycles = 25"),
    ];
    all.extend_from_slice(replace);
    config_with(tag, &all)
}

/// The mock bridge at 250 Hz with stale_cycles 3 (holds after 3 periods without a setpoint).
pub fn fault_bridge(prefix: &str, record: &Path, extra: &[&str]) -> Guard {
    let mut args = vec!["--stale-cycles", "3", "--rate-hz", "250"];
    args.extend_from_slice(extra);
    bridge(prefix, record, &args)
}

/// The mock's start position (its default `--q0-deg`).
pub fn default_q0() -> [f64; 6] {
    [0.0f64, -90.0, 90.0, 0.0, 45.0, 0.0].map(f64::to_radians)
}

/// The largest position step (rad, any joint) between consecutive [`segments`] of the
/// same daemon session: a re-sync moves the hold to where the robot is, which a robot
/// `lag` setpoints behind is at most `lag` periods of top speed away.
pub fn resync_steps_rad(parts: &[&[orbitrig_ipc::Setpoint]]) -> f64 {
    parts
        .windows(2)
        .filter(|w| w[1][0].sequence > w[0][w[0].len() - 1].sequence)
        .map(|w| {
            let (a, b) = (w[0][w[0].len() - 1], w[1][0]);
            (0..6).map(|i| (a.q_rad[i] - b.q_rad[i]).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// A run the machine disturbed: a stale alarm nobody injected (this shared VM stalls a
/// process now and then for longer than 3 servo cycles; from the daemon's side that is a
/// late bridge, and it rightly stops).
#[derive(Debug)]
pub struct Disturbed(pub String);

/// [`wait_status`] that gives up with [`Disturbed`] as soon as the daemon counts more
/// than `stale_baseline` stale events.
pub fn wait_clean(
    prefix: &str,
    daemon: &mut Guard,
    limit: Duration,
    stale_baseline: u64,
    pred: impl Fn(&Status) -> bool,
) -> Result<Status, Disturbed> {
    let s = wait_status(prefix, daemon, limit, |s| pred(s) || s.stale_events > stale_baseline);
    if s.stale_events > stale_baseline {
        return Err(Disturbed(format!("stale alarm {} not injected by the test: {s:?}", s.stale_events)));
    }
    Ok(s)
}

/// Runs `scenario` until it completes undisturbed, at most 4 attempts; every disturbed
/// attempt is printed. Assertion failures inside `scenario` fail at once.
pub fn undisturbed(name: &str, mut scenario: impl FnMut() -> Result<(), Disturbed>) {
    for attempt in 1..=4 {
        match scenario() {
            Ok(()) => return,
            Err(Disturbed(why)) => eprintln!("{name}: attempt {attempt} disturbed, repeated: {why}"),
        }
    }
    panic!("{name}: disturbed 4 times in a row");
}

/// `key -> values` of the section `[name]` of a systemd unit's text (a key may repeat;
/// comment lines are skipped).
pub fn unit_section(text: &str, name: &str) -> HashMap<String, Vec<String>> {
    let mut out: HashMap<String, Vec<String>> = HashMap::new();
    let mut inside = false;
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) == Some(name);
        } else if inside
            && !line.starts_with('#')
            && let Some((k, v)) = line.split_once('=')
        {
            out.entry(k.to_string()).or_default().push(v.to_string());
        }
    }
    out
}

/// The one value of `key` in a unit section; panics naming the key if it has none or several.
pub fn unit_value<'a>(section: &'a HashMap<String, Vec<String>>, key: &str) -> &'a str {
    match section.get(key).map(Vec::as_slice) {
        Some([v]) => v,
        other => panic!("{key}: {other:?}"),
    }
}
