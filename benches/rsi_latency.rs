//! KUKA bridge reply latency (issue 12): a KRC's view of `orbitrig-bridge-kuka` at the 4 ms
//! IPO cycle (and 12 ms), with `orbitrig serve` streaming setpoints at 1 kHz, next to a bare
//! UDP echo process measured in the same run.
//!
//! `cargo bench --bench rsi_latency` (`ORBITRIG_BENCH_SECONDS`, default 60, per block;
//! `ORBITRIG_BENCH_CYCLES_MS`, default `4,12`).
//!
//! This bench is the KRC: every cycle, on an absolute schedule under SCHED_FIFO 85 (a KRC
//! is hard real time), it sends a `<Rob>` document whose ASPos/AIPos are the start plus the
//! last correction received (the robot follows exactly), and waits for the `<Sen>` reply with
//! the same IPOC until the cycle ends. Per block: round trip (send → reply read) percentiles,
//! replies later than the cycle or missing, and of those the ones in cycles the KRC itself
//! woke more than a quarter cycle late (the host took its vCPU: counted apart). The bridge's
//! own figure (datagram in → reply out) comes from its report at exit. The echo peer is this
//! bench re-executed (`ORBITRIG_BENCH_ECHO=ADDR`): receive, send the same bytes back, at
//! SCHED_FIFO 80 like the bridge.

use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use orbitrig::rt::{fifo, monotonic_ns};

struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn free_addr() -> SocketAddr {
    UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap()
}

/// The echo peer: answers every datagram with its own bytes, forever.
fn echo(addr: &str) -> ! {
    let _ = fifo(80);
    let s = UdpSocket::bind(addr).unwrap();
    let mut buf = [0u8; 2048];
    loop {
        if let Ok((n, from)) = s.recv_from(&mut buf) {
            let _ = s.send_to(&buf[..n], from);
        }
    }
}

/// A copy of a shipped config with its robot path made absolute and lines replaced.
fn config(file: &str, replace: &[(&str, &str)]) -> std::path::PathBuf {
    let robot = root().join("config/robots/kr60.toml");
    let mut text = std::fs::read_to_string(root().join(file)).unwrap();
    text =
        text.replace("robot = \"robots/kr60.toml\"", &format!("robot = {:?}", robot.display().to_string()));
    for (a, b) in replace {
        assert!(text.contains(a), "{a}");
        text = text.replace(a, b);
    }
    let path = std::env::temp_dir().join(format!(
        "orbitrig-rsi-latency-{}-{}",
        std::process::id(),
        file.replace('/', "-")
    ));
    std::fs::write(&path, text).unwrap();
    path
}

fn rob(axes: &[f64; 6], ipoc: u64) -> String {
    let a = |tag: &str| {
        let mut s = format!("<{tag}");
        for (i, x) in axes.iter().enumerate() {
            s += &format!(" A{}=\"{x:.4}\"", i + 1);
        }
        s + "/>"
    };
    format!(
        "<Rob Type=\"KUKA\"><RIst X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"/>{}{}<Delay D=\"0\"/><IPOC>{ipoc}</IPOC></Rob>",
        a("AIPos"),
        a("ASPos")
    )
}

/// The IPOC and, for a `<Sen>`, the six AK values of a reply.
fn reply(text: &str) -> Option<(u64, Option<[f64; 6]>)> {
    let ipoc = text.split("<IPOC>").nth(1)?.split("</IPOC>").next()?.trim().parse().ok()?;
    let ak = text.contains("<AK").then(|| {
        core::array::from_fn(|i| {
            let key = format!("A{}=\"", i + 1);
            let ak = &text[text.find("<AK").unwrap()..];
            ak.split(&key)
                .nth(1)
                .and_then(|v| v.split('"').next())
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.0)
        })
    });
    Some((ipoc, ak))
}

struct Block {
    round_trip: Histogram<u64>,
    late: u64,
    late_own_wake: u64,
    cycles: u64,
}

/// One block of `seconds` as the KRC at `cycle_ms` against the peer at `peer`.
fn krc(peer: SocketAddr, cycle_ms: u64, seconds: f64) -> Block {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let cycle = Duration::from_millis(cycle_ms);
    let start = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
    let mut ak = [0.0; 6];
    let mut b = Block {
        round_trip: Histogram::new_with_bounds(1, 10_000_000_000, 3).unwrap(),
        late: 0,
        late_own_wake: 0,
        cycles: 0,
    };
    let mut buf = [0u8; 2048];
    let t0 = Instant::now() + Duration::from_millis(50);
    let n = (seconds * 1e3 / cycle_ms as f64) as u64;
    for k in 0..n {
        let due = t0 + cycle * k as u32;
        if let Some(d) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        let woke_late = Instant::now().duration_since(due) > cycle / 4;
        let commanded: [f64; 6] = core::array::from_fn(|i| start[i] + ak[i]);
        let ipoc = 1_000_000 + k * cycle_ms;
        let sent = monotonic_ns();
        let _ = s.send_to(rob(&commanded, ipoc).as_bytes(), peer);
        let end = due + cycle;
        let mut got = false;
        while let Some(left) = end.checked_duration_since(Instant::now()) {
            s.set_read_timeout(Some(left.max(Duration::from_micros(1)))).unwrap();
            let Ok((len, _)) = s.recv_from(&mut buf) else { break };
            let now = monotonic_ns();
            if let Some((i, a)) = reply(std::str::from_utf8(&buf[..len]).unwrap_or(""))
                && i == ipoc
            {
                let _ = b.round_trip.record(now.saturating_sub(sent).max(1));
                if let Some(a) = a {
                    ak = a;
                }
                got = true;
                break;
            }
        }
        b.cycles += 1;
        if !got {
            b.late += 1;
            if woke_late {
                b.late_own_wake += 1;
            }
        }
    }
    b
}

fn line(name: &str, cycle_ms: u64, b: &Block) {
    let us = |q: f64| b.round_trip.value_at_quantile(q) as f64 / 1e3;
    println!(
        "{name:<32} {cycle_ms:>2} ms: round trip p50 {:7.1} us, p99 {:7.1} us, p99.9 {:7.1} us, max {:8.1} us; \
         late or missing {} of {} ({} in cycles the KRC itself woke late)",
        us(0.5),
        us(0.99),
        us(0.999),
        b.round_trip.max() as f64 / 1e3,
        b.late,
        b.cycles,
        b.late_own_wake
    );
}

fn main() {
    if let Ok(addr) = std::env::var("ORBITRIG_BENCH_ECHO") {
        echo(&addr);
    }
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let seconds: f64 =
        std::env::var("ORBITRIG_BENCH_SECONDS").ok().and_then(|v| v.parse().ok()).unwrap_or(60.0);
    let cycles: Vec<u64> = std::env::var("ORBITRIG_BENCH_CYCLES_MS")
        .unwrap_or_else(|_| "4,12".into())
        .split(',')
        .filter_map(|v| v.trim().parse().ok())
        .collect();
    if let Err(e) = fifo(85) {
        println!("SCHED_FIFO 85 refused for the KRC thread ({e}): figures at normal priority");
    }
    let echo_addr = free_addr();
    let _echo = Kill(
        Command::new(std::env::current_exe().unwrap())
            .env("ORBITRIG_BENCH_ECHO", echo_addr.to_string())
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );
    for cycle_ms in cycles {
        let prefix = format!("orbitrig-rsi-latency-{}-{cycle_ms}/", std::process::id());
        let rsi = free_addr();
        let bridge_cfg =
            config("config/bridge-kuka.toml", &[("cycle_ms = 4.0", &format!("cycle_ms = {cycle_ms}.0"))]);
        let mut bridge = Kill(
            Command::new(env!("CARGO_BIN_EXE_orbitrig-bridge-kuka"))
                .args(["--config", bridge_cfg.to_str().unwrap(), "--prefix", &prefix, "--no-netft"])
                .args(["--rsi-listen", &rsi.to_string()])
                .env("RUST_LOG", "warn")
                .stdout(Stdio::piped())
                .spawn()
                .unwrap(),
        );
        let daemon_cfg = config("config/orbitrig.toml", &[]);
        let _daemon = Kill(
            Command::new(env!("CARGO_BIN_EXE_orbitrig"))
                .args(["serve", "--prefix", &prefix, "--config", daemon_cfg.to_str().unwrap()])
                .env("RUST_LOG", "warn")
                .current_dir(root())
                .stdout(Stdio::null())
                .spawn()
                .unwrap(),
        );
        // Both peers up: the bridge answers, and the daemon holds it at the measured position.
        std::thread::sleep(Duration::from_secs(2));
        let e = krc(echo_addr, cycle_ms, seconds);
        line("bare UDP echo (process, FIFO 80)", cycle_ms, &e);
        let b = krc(rsi, cycle_ms, seconds);
        line("orbitrig-bridge-kuka + serve 1 kHz", cycle_ms, &b);
        let _ = Command::new("kill").arg("-TERM").arg(bridge.0.id().to_string()).status();
        let out = std::mem::replace(&mut bridge.0, Command::new("true").spawn().unwrap())
            .wait_with_output()
            .unwrap();
        let report = String::from_utf8_lossy(&out.stdout);
        println!("  bridge report (datagram in -> reply out): {}", report.lines().last().unwrap_or("none"));
    }
}
