//! Spawning the simulators and speaking both protocols from the test's side.

use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use orbitrig::bridge::sim::xml;

pub const HOME: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];

/// `orbitrig ARGS` from the repository root (the default robot file is found).
pub fn orbitrig(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_orbitrig"));
    c.current_dir(env!("CARGO_MANIFEST_DIR")).args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    c
}

/// Waits for the child and returns its exit status, its JSON summary (last stdout line)
/// and its stderr.
pub fn finish(mut child: Child) -> (ExitStatus, serde_json::Value, String) {
    let mut out = String::new();
    let mut err = String::new();
    child.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    let status = child.wait().unwrap();
    let line = out.lines().last().unwrap_or_else(|| panic!("no summary; stderr: {err}"));
    let json = serde_json::from_str(line).unwrap_or_else(|e| panic!("summary {line:?}: {e}; stderr: {err}"));
    (status, json, err)
}

pub fn u(v: &serde_json::Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or_else(|| panic!("{key} missing in {v}"))
}

pub fn axes(v: &serde_json::Value, key: &str) -> [f64; 6] {
    let a = v[key].as_array().unwrap_or_else(|| panic!("{key} missing in {v}"));
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}

/// One `<Rob>` document as the test reads it.
#[derive(Debug, Clone)]
pub struct Rob {
    pub from: SocketAddr,
    pub rist: [f64; 6],
    pub aipos: [f64; 6],
    pub aspos: [f64; 6],
    pub delay: u64,
    pub ipoc: u64,
    pub at: Instant,
}

fn attrs(e: &xml::Element, tag: &str, names: [&str; 6]) -> [f64; 6] {
    let c = e.child(tag).unwrap_or_else(|| panic!("no <{tag}> in the Rob document"));
    std::array::from_fn(|i| {
        c.attribute(names[i])
            .unwrap_or_else(|| panic!("{tag}.{} missing", names[i]))
            .parse()
            .unwrap_or_else(|_| panic!("{tag}.{} not a number", names[i]))
    })
}

/// The sensor side of RSI: a socket the KRC sends to.
pub struct Sensor {
    pub socket: UdpSocket,
}

const AXES: [&str; 6] = ["A1", "A2", "A3", "A4", "A5", "A6"];

impl Sensor {
    pub fn new() -> Self {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        Self { socket }
    }

    pub fn addr(&self) -> String {
        self.socket.local_addr().unwrap().to_string()
    }

    /// The next `<Rob>` document, or `None` after `timeout` of silence.
    pub fn recv(&self, timeout: Duration) -> Option<Rob> {
        self.socket.set_read_timeout(Some(timeout)).unwrap();
        let mut buf = [0u8; 4096];
        let (n, from) = match self.socket.recv_from(&mut buf) {
            Ok(x) => x,
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                return None;
            }
            Err(e) => panic!("sensor socket: {e}"),
        };
        let at = Instant::now();
        let text = std::str::from_utf8(&buf[..n]).expect("Rob document is UTF-8");
        let e = xml::parse(text).unwrap_or_else(|err| panic!("{text}: {err}"));
        assert_eq!(e.name, "Rob");
        assert_eq!(e.attribute("Type"), Some("KUKA"));
        let d = e.child("Delay").and_then(|d| d.attribute("D")).expect("Delay D").parse().unwrap();
        let ipoc = e.child("IPOC").expect("IPOC").text.trim().parse().unwrap();
        Some(Rob {
            from,
            rist: attrs(&e, "RIst", ["X", "Y", "Z", "A", "B", "C"]),
            aipos: attrs(&e, "AIPos", AXES),
            aspos: attrs(&e, "ASPos", AXES),
            delay: d,
            ipoc,
            at,
        })
    }

    /// Answers `rob` with `AK` and `ipoc` under `sentype`.
    pub fn reply(&self, rob: &Rob, sentype: &str, ak: [f64; 6], ipoc: u64) {
        self.socket.send_to(sen(sentype, ak, ipoc).as_bytes(), rob.from).unwrap();
    }
}

pub fn sen(sentype: &str, ak: [f64; 6], ipoc: u64) -> String {
    format!(
        "<Sen Type=\"{sentype}\"><AK A1=\"{}\" A2=\"{}\" A3=\"{}\" A4=\"{}\" A5=\"{}\" A6=\"{}\"/><IPOC>{ipoc}</IPOC></Sen>",
        ak[0], ak[1], ak[2], ak[3], ak[4], ak[5]
    )
}

/// Starts `sim-krc` toward `sensor` with `extra` arguments.
pub fn sim_krc(sensor: &Sensor, extra: &[&str]) -> Child {
    let addr = sensor.addr();
    let mut args = vec!["sim-krc", "--sensor", addr.as_str(), "--bind", "127.0.0.1:0"];
    args.extend_from_slice(extra);
    orbitrig(&args).spawn().unwrap()
}

/// Every document until the simulator falls silent, answering each through `answer`
/// (None: no reply).
pub fn serve(sensor: &Sensor, mut answer: impl FnMut(usize, &Rob) -> Option<String>) -> Vec<Rob> {
    let mut docs = Vec::new();
    // The first document may take a while (process start); later ones come every cycle.
    let mut wait = Duration::from_secs(20);
    while let Some(rob) = sensor.recv(wait) {
        wait = Duration::from_millis(300);
        if let Some(text) = answer(docs.len(), &rob) {
            sensor.socket.send_to(text.as_bytes(), rob.from).unwrap();
        }
        docs.push(rob);
    }
    docs
}

/// A running `sim-netft` and the addresses it printed.
pub struct Netft {
    /// `None` once [`Netft::stop`] took it; a `Netft` dropped with its child (a failed
    /// test) kills it, so no simulator outlives its test.
    child: Option<Child>,
    pub rdt: SocketAddr,
    pub motion: Option<SocketAddr>,
    pub client: UdpSocket,
}

/// Starts `sim-netft` on ephemeral ports with `extra` arguments.
pub fn sim_netft(extra: &[&str]) -> Netft {
    let mut args = vec!["sim-netft", "--listen", "127.0.0.1:0", "--motion-listen", "127.0.0.1:0"];
    args.extend_from_slice(extra);
    let mut child = orbitrig(&args).spawn().unwrap();
    let mut line = String::new();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    err.read_line(&mut line).unwrap();
    // "sim-netft: RDT on ADDR, motion feed on ADDR"
    let rdt =
        line.split("RDT on ").nth(1).and_then(|r| r.split(',').next()).unwrap_or_else(|| panic!("{line}"));
    let motion = line.split("motion feed on ").nth(1).map(str::trim).filter(|m| *m != "off");
    let (rdt, motion) = (rdt.parse().unwrap(), motion.map(|m| m.parse().unwrap()));
    // Keep draining stderr so the child never blocks on it.
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = err.read_to_string(&mut sink);
    });
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    Netft { child: Some(child), rdt, motion, client }
}

/// A decoded RDT record.
#[derive(Debug, Clone, Copy)]
pub struct Record {
    pub rdt_sequence: u32,
    pub ft_sequence: u32,
    pub status: u32,
    pub counts: [i32; 6],
    pub at: Instant,
}

impl Netft {
    pub fn request(&self, command: u16, count: u32) {
        let mut b = [0u8; 8];
        b[0..2].copy_from_slice(&0x1234u16.to_be_bytes());
        b[2..4].copy_from_slice(&command.to_be_bytes());
        b[4..8].copy_from_slice(&count.to_be_bytes());
        self.client.send_to(&b, self.rdt).unwrap();
    }

    /// The next datagram's bytes, or `None` after `timeout`.
    pub fn recv_raw(&self, timeout: Duration) -> Option<Vec<u8>> {
        self.client.set_read_timeout(Some(timeout)).unwrap();
        let mut buf = [0u8; 512];
        let (n, _) = self.client.recv_from(&mut buf).ok()?;
        Some(buf[..n].to_vec())
    }

    /// A record already queued, without waiting (a socket timeout would round up to a
    /// scheduler tick).
    pub fn recv_now(&self) -> Option<Record> {
        self.client.set_nonblocking(true).unwrap();
        let mut buf = [0u8; 512];
        let got = self.client.recv_from(&mut buf).ok();
        self.client.set_nonblocking(false).unwrap();
        got.map(|(n, _)| decode(&buf[..n]).unwrap_or_else(|| panic!("record of {n} bytes")))
    }

    /// The next whole record (a truncated one panics).
    pub fn recv(&self, timeout: Duration) -> Option<Record> {
        let b = self.recv_raw(timeout)?;
        Some(decode(&b).unwrap_or_else(|| panic!("record of {} bytes", b.len())))
    }

    /// Sends one motion-feed sample (the documented 72-byte little-endian layout).
    pub fn motion(
        &self,
        ipoc: u64,
        t_s: f64,
        axes_deg: [f64; 6],
        velocity_deg_s: [f64; 6],
        acceleration_deg_s2: [f64; 6],
    ) {
        let mut b = Vec::with_capacity(168);
        b.extend_from_slice(b"ORMF");
        b.extend_from_slice(&2u16.to_le_bytes());
        b.extend_from_slice(&1u16.to_le_bytes());
        b.extend_from_slice(&ipoc.to_le_bytes());
        b.extend_from_slice(&t_s.to_le_bytes());
        for a in axes_deg.iter().chain(&velocity_deg_s).chain(&acceleration_deg_s2) {
            b.extend_from_slice(&a.to_le_bytes());
        }
        self.client.send_to(&b, self.motion.unwrap()).unwrap();
    }

    /// Stops the simulator (SIGTERM) and returns its summary.
    pub fn stop(mut self) -> serde_json::Value {
        let child = self.child.take().expect("running");
        signal_term(child.id());
        let (status, json, _) = finish_netft(child);
        assert!(status.success(), "sim-netft exit {status}");
        json
    }
}

impl Drop for Netft {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn finish_netft(mut child: Child) -> (ExitStatus, serde_json::Value, String) {
    let mut out = String::new();
    child.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    let status = child.wait().unwrap();
    let line = out.lines().last().unwrap_or_else(|| panic!("no summary"));
    (status, serde_json::from_str(line).unwrap(), String::new())
}

fn signal_term(pid: u32) {
    let status = Command::new("kill").arg("-TERM").arg(pid.to_string()).status().unwrap();
    assert!(status.success());
}

/// A record from bytes in network order (`None` unless 36 bytes).
pub fn decode(b: &[u8]) -> Option<Record> {
    if b.len() != 36 {
        return None;
    }
    let w = |i: usize| [b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]];
    Some(Record {
        rdt_sequence: u32::from_be_bytes(w(0)),
        ft_sequence: u32::from_be_bytes(w(1)),
        status: u32::from_be_bytes(w(2)),
        counts: std::array::from_fn(|i| i32::from_be_bytes(w(3 + i))),
        at: Instant::now(),
    })
}

/// Drains records until `timeout` of silence; returns them.
pub fn drain(n: &Netft, timeout: Duration) -> Vec<Record> {
    let mut v = Vec::new();
    while let Some(r) = n.recv(timeout) {
        v.push(r);
    }
    v
}
