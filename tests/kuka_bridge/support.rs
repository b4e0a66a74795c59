//! The scripted peers of the KUKA bridge tests, written from the protocol text of issue 12
//! (not from the bridge's code): a KRC sending `<Rob>` datagrams and reading `<Sen>` replies,
//! a daemon publishing setpoints and reading states on the real iceoryx2 transport, and the
//! bridge process itself.
#![allow(dead_code)]

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use orbitrig_ipc::{DaemonPorts, ServiceNames, Setpoint, State};

pub use crate::runtime_support::{Guard, root};

pub fn prefix(tag: &str) -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos();
    format!("orbitrig-kuka-test-{}-{nanos}-{tag}/", std::process::id())
}

pub fn now_ns() -> u64 {
    orbitrig::rt::monotonic_ns()
}

/// The KR60's axis map (kr60.toml): A = sign * q[deg].
pub const SIGN: [f64; 6] = [-1.0, 1.0, 1.0, -1.0, 1.0, -1.0];
pub const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];

pub fn q_of_axes(a: &[f64; 6]) -> [f64; 6] {
    core::array::from_fn(|i| (SIGN[i] * a[i]).to_radians())
}

pub fn axes_of_q(q: &[f64; 6]) -> [f64; 6] {
    core::array::from_fn(|i| SIGN[i] * q[i].to_degrees())
}

/// The simulated KRC's SCHED_FIFO priority in the end-to-end tests: above the daemon's 80,
/// as a KRC's clock is hard real time (it sleeps almost all of each cycle).
pub const KRC_FIFO_PRIORITY: &str = "85";

/// The tests of this binary one at a time: each runs real processes against real-time
/// deadlines (a KRC cycle, a daemon period), and side by side on two cores the whole-path
/// runs (daemon and KRC under SCHED_FIFO) starve the others' scripted peers.
pub fn real_time_run() -> std::sync::MutexGuard<'static, ()> {
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A free UDP port on 127.0.0.1 (bound and released: good enough for tests).
pub fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Waits until a process listens on UDP `addr` (read from `/proc/net/udp`, so the check sends
/// nothing and binds nothing): the commissioning order is bridge first, then `RSI_ON`.
pub fn wait_listening(addr: SocketAddr, limit: Duration) {
    assert!(addr.is_ipv4(), "IPv4 only: {addr}");
    let end = Instant::now() + limit;
    loop {
        if orbitrig::bridge::kuka::os::udp_listening(addr) {
            return;
        }
        assert!(Instant::now() < end, "nothing listens on {addr} after {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The shipped bridge file with the robot path made absolute and lines replaced.
pub fn bridge_config(tag: &str, replace: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("config/bridge-kuka.toml")).unwrap();
    let robot = root().join("config/robots/kr60.toml");
    text =
        text.replace("robot = \"robots/kr60.toml\"", &format!("robot = {:?}", robot.display().to_string()));
    // Normal scheduling: the tests run beside others on a small machine.
    text = text.replace("fifo_priority = 80", "fifo_priority = 0");
    for (a, b) in replace {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let path = std::env::temp_dir().join(format!("orbitrig-kuka-{}-{tag}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

/// Spawns `orbitrig-bridge-kuka` listening on `rsi`.
pub fn spawn_bridge(prefix: &str, config: &Path, rsi: SocketAddr, extra: &[&str]) -> Guard {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orbitrig-bridge-kuka"));
    cmd.current_dir(root())
        .env("RUST_LOG", "info")
        .args(["--prefix", prefix, "--config"])
        .arg(config)
        .args(["--rsi-listen", &rsi.to_string()])
        .args(extra);
    Guard::spawn("orbitrig-bridge-kuka", &mut cmd)
}

pub fn report(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .last()
        .unwrap_or_else(|| panic!("no report; stderr:\n{}", String::from_utf8_lossy(&out.stderr)));
    serde_json::from_str(line).unwrap()
}

/// A `<Rob>` document as a KR C4 sends it.
pub fn rob(aipos: &[f64; 6], aspos: &[f64; 6], delay: u64, ipoc: &str) -> String {
    let axes = |tag: &str, v: &[f64; 6]| {
        let mut s = format!("<{tag}");
        for (i, x) in v.iter().enumerate() {
            s += &format!(" A{}=\"{x:.4}\"", i + 1);
        }
        s + "/>"
    };
    format!(
        "<Rob Type=\"KUKA\"><RIst X=\"1340.0\" Y=\"0.0\" Z=\"1810.0\" A=\"0.0\" B=\"90.0\" C=\"0.0\"/>\
         <RSol X=\"1340.0\" Y=\"0.0\" Z=\"1810.0\" A=\"0.0\" B=\"90.0\" C=\"0.0\"/>{}{}<Delay D=\"{delay}\"/><IPOC>{ipoc}</IPOC></Rob>",
        axes("AIPos", aipos),
        axes("ASPos", aspos)
    )
}

/// A reply read back: its Type, AK A1..A6 and IPOC text.
#[derive(Debug, Clone, PartialEq)]
pub struct Sen {
    pub sen_type: String,
    pub ak: [f64; 6],
    pub ipoc: String,
}

/// Reads `<Sen Type="..."><AK A1=".." .. A6=".."/><IPOC>n</IPOC></Sen>`; None if it is not one.
pub fn parse_sen(bytes: &[u8]) -> Option<Sen> {
    let s = std::str::from_utf8(bytes).ok()?;
    let rest = s.strip_prefix("<Sen Type=\"")?;
    let (sen_type, rest) = rest.split_once('"')?;
    let rest = rest.strip_prefix("><AK")?;
    let (attrs, rest) = rest.split_once("/>")?;
    let mut ak = [f64::NAN; 6];
    for part in attrs.split_whitespace() {
        let (k, v) = part.split_once('=')?;
        let i: usize = k.strip_prefix('A')?.parse().ok()?;
        ak[i.checked_sub(1)?] = v.trim_matches('"').parse().ok()?;
    }
    if ak.iter().any(|a| !a.is_finite()) {
        return None;
    }
    let ipoc = rest.strip_prefix("<IPOC>")?.strip_suffix("</IPOC></Sen>")?;
    if ipoc.is_empty() || !ipoc.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some(Sen { sen_type: sen_type.to_string(), ak, ipoc: ipoc.to_string() })
}

/// The scripted KRC: one socket (its source port is what the bridge must answer).
pub struct Krc {
    pub socket: UdpSocket,
    pub bridge: SocketAddr,
}

impl Krc {
    pub fn new(bridge: SocketAddr) -> Self {
        Self::from("127.0.0.1:0", bridge)
    }

    pub fn from(local: &str, bridge: SocketAddr) -> Self {
        let socket = UdpSocket::bind(local).unwrap();
        socket.set_read_timeout(Some(Duration::from_millis(3))).unwrap();
        Self { socket, bridge }
    }

    pub fn send(&self, doc: &[u8]) {
        self.socket.send_to(doc, self.bridge).unwrap();
    }

    /// Every datagram that arrives within `wait`.
    pub fn replies(&self, wait: Duration) -> Vec<Vec<u8>> {
        let end = Instant::now() + wait;
        let mut out = Vec::new();
        let mut buf = [0u8; 2048];
        while Instant::now() < end {
            if let Ok((n, from)) = self.socket.recv_from(&mut buf) {
                assert_eq!(from, self.bridge, "replies come from the bridge's port");
                out.push(buf[..n].to_vec());
            }
        }
        out
    }

    /// Sends and waits for the reply carrying this datagram's IPOC (at most `wait`); late
    /// replies to earlier datagrams are skipped, as the KRC skips them.
    pub fn exchange(&self, doc: &[u8], wait: Duration) -> Option<Vec<u8>> {
        self.send(doc);
        let text = String::from_utf8_lossy(doc);
        let ipoc =
            text.split("<IPOC>").nth(1).and_then(|r| r.split("</IPOC>").next()).unwrap_or("").to_string();
        let end = Instant::now() + wait;
        let mut buf = [0u8; 2048];
        while Instant::now() < end {
            if let Ok((n, _)) = self.socket.recv_from(&mut buf) {
                let r = buf[..n].to_vec();
                if parse_sen(&r).is_none_or(|s| s.ipoc == ipoc) {
                    return Some(r);
                }
            }
        }
        None
    }
}

/// The scripted daemon: setpoint publisher and state subscriber on the real transport.
pub struct Daemon {
    pub ports: DaemonPorts,
    _node: iceoryx2::node::Node<orbitrig_ipc::Transport>,
    pub sequence: u64,
    pub states: Vec<State>,
}

impl Daemon {
    pub fn open(prefix: &str) -> Self {
        let names = ServiceNames::new(prefix).unwrap();
        let (node, _) =
            orbitrig_ipc::ports::node(&format!("orbitrig-kuka-test-daemon-{}", std::process::id())).unwrap();
        // The bridge may be creating the services right now: retry for a while.
        let end = Instant::now() + Duration::from_secs(20);
        let ports = loop {
            match DaemonPorts::open(&node, &names) {
                Ok(p) => break p,
                Err(e) if Instant::now() > end => panic!("{e}"),
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        Self { ports, _node: node, sequence: 0, states: Vec::new() }
    }

    pub fn publish(&mut self, q: [f64; 6], qd: [f64; 6], qdd: [f64; 6]) {
        self.sequence += 1;
        let sp = Setpoint {
            abi_version: orbitrig_ipc::ABI_VERSION,
            mode: 2,
            sequence: self.sequence,
            time_ns: now_ns(),
            q_rad: q,
            qd_rad_s: qd,
            qdd_rad_s2: qdd,
        };
        self.ports.setpoint.send_copy(sp).unwrap();
    }

    /// Drains the state subscriber; returns the newest.
    pub fn drain(&mut self) -> Option<State> {
        while let Some(s) = self.ports.state.receive().unwrap() {
            self.states.push(*s.payload());
        }
        self.states.last().copied()
    }
}

/// Waits until the bridge answers (it may still be starting up).
pub fn first_reply(krc: &Krc, start_ipoc: u64) -> u64 {
    let end = Instant::now() + Duration::from_secs(30);
    let mut ipoc = start_ipoc;
    while Instant::now() < end {
        if krc
            .exchange(rob(&HOME_DEG, &HOME_DEG, 0, &ipoc.to_string()).as_bytes(), Duration::from_millis(20))
            .is_some()
        {
            // Late answers to the earlier tries must not be taken for later replies.
            krc.replies(Duration::from_millis(50));
            return ipoc;
        }
        std::thread::sleep(Duration::from_millis(50));
        // A new session each time (the bridge forgets a silent KRC): IPOC may go on.
        ipoc += 4;
    }
    panic!("the bridge never answered");
}

/// Silence thresholds for a shared VM whose host takes a vCPU for up to ~25 ms (seen in this
/// workplace): the simulated KRC is not hard real time here, and neither are the bridge and
/// the daemon. The shipped 5 RSI cycles and 20 servo cycles would turn each such stall into
/// a disabled or stale stop nobody injected.
const VM_BRIDGE: &[(&str, &str)] =
    &[("stale_cycles = 5", "stale_cycles = 15"), ("krc_silence_cycles = 5", "krc_silence_cycles = 15")];
const VM_DAEMON: &[(&str, &str)] = &[("stale_cycles = 20", "stale_cycles = 60")];

/// The whole KUKA path as processes, started in the commissioning order: the simulated
/// Net F/T, the bridge (waited for until it listens), the simulated KRC at SCHED_FIFO
/// [`KRC_FIFO_PRIORITY`]; then `orbitrig serve` on Example 1 with `--start` and `daemon_extra`.
pub struct SimRig {
    pub prefix: String,
    pub netft: Guard,
    pub bridge: Guard,
    pub krc: Guard,
    pub daemon: Guard,
}

fn orbitrig_child(name: &'static str, args: &[&str]) -> Guard {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orbitrig"));
    cmd.current_dir(root()).env("RUST_LOG", "warn").args(args);
    Guard::spawn(name, &mut cmd)
}

impl SimRig {
    pub fn start(tag: &str, netft_extra: &[&str], krc_extra: &[&str], daemon_extra: &[&str]) -> Self {
        let prefix = prefix(tag);
        let port = || format!("127.0.0.1:{}", free_port());
        let (rsi, ft, motion) = (port(), port(), port());
        let rsi_addr: SocketAddr = rsi.parse().unwrap();
        let mut args = vec!["sim-netft", "--listen", &ft, "--motion-listen", &motion];
        args.extend_from_slice(netft_extra);
        let netft = orbitrig_child("sim-netft", &args);
        let bridge = spawn_bridge(&prefix, &bridge_config(tag, VM_BRIDGE), rsi_addr, &["--netft", &ft]);
        wait_listening(rsi_addr, Duration::from_secs(30));
        let mut args = vec!["sim-krc", "--sensor", &rsi, "--motion-feed", &motion, "--duration-s", "600"];
        args.extend_from_slice(&["--fifo-priority", KRC_FIFO_PRIORITY]);
        args.extend_from_slice(krc_extra);
        let krc = orbitrig_child("sim-krc", &args);
        let dconf = crate::runtime_support::config_with(&format!("kuka-{tag}"), VM_DAEMON);
        let dconf = dconf.to_string_lossy().to_string();
        let mut args = vec![
            "serve",
            "--prefix",
            &prefix,
            "--config",
            &dconf,
            "--plan",
            "config/scenarios/example1.toml",
        ];
        args.push("--start");
        args.extend_from_slice(daemon_extra);
        let daemon = orbitrig_child("orbitrig serve", &args);
        Self { prefix, netft, bridge, krc, daemon }
    }
}
