//! Runtime latency benchmark (`cargo bench --bench runtime_latency`), results in
//! `benches/RESULTS-runtime.md`.
//!
//! 1. Round trip setpoint → mock bridge (another process) → state, against a raw iceoryx2
//!    ping-pong of the same payloads (an echo process that only copies the sequence), in
//!    the same run, alternating. Both peers busy-poll at normal priority.
//! 2. The servo loop at 1 kHz and 4 kHz replaying Example 1 with the mock bridge in
//!    another process: lateness histogram and missed cycles, next to a bare
//!    absolute-deadline `clock_nanosleep` loop with the same RT set-up in the same run.
//!
//! `ORBITRIG_BENCH_SECONDS` (default 60) sets each loop's duration (0 skips the loops),
//! `ORBITRIG_BENCH_ROUNDTRIPS` (default 20000) the round trips per block,
//! `ORBITRIG_BENCH_MOCK` another `orbitrig-bridge-mock` binary to measure (default: the one
//! built with this bench), e.g. an older build for an A/B comparison in the same run.
//! `ORBITRIG_BENCH_ECHO_DRAIN=1` adds a third peer: the echo answering only after emptying
//! the setpoint queue, as the mock does (one more, empty, `receive` per round trip).
//! For investigating the loops: `ORBITRIG_BENCH_RATES` (default `1000,4000`),
//! `ORBITRIG_BENCH_LOOP_MOCK_ARGS` (extra arguments, space-separated, for the loops' mock),
//! `ORBITRIG_BENCH_BARE_PEER=1` (a mock process runs next to the bare loop too, idle:
//! no setpoints, but polling and publishing states at the loop's rate as in the servo run).

use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hdrhistogram::Histogram;
use orbitrig::config::robot::load_robot;
use orbitrig::rt::{monotonic_ns, setup_current_thread, sleep_until_ns};
use orbitrig::runtime::config::load_daemon_config;
use orbitrig::runtime::daemon::{DaemonOptions, run as run_daemon};
use orbitrig::runtime::plan::{PlanSource, ScenarioPlanSource};
use orbitrig_ipc::{BridgePorts, DaemonPorts, ServiceNames, Setpoint};

struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// The raw echo peer: copies each setpoint's sequence into a state, nothing else. With
/// `drain`, it first empties the queue and answers the newest setpoint, as the mock does.
fn echo(prefix: &str, drain: bool) {
    let names = ServiceNames::new(prefix).unwrap();
    let (node, _) = orbitrig_ipc::ports::node(&format!("bench-echo-{}", std::process::id())).unwrap();
    let ports = BridgePorts::open(&node, &names).unwrap();
    let mut st = orbitrig_ipc::State::zeroed();
    loop {
        let mut fresh = false;
        while let Ok(Some(sp)) = ports.setpoint.receive() {
            st.sequence += 1;
            st.last_setpoint_sequence = sp.sequence;
            st.q_rad = sp.q_rad;
            if drain {
                fresh = true;
            } else {
                let _ = ports.state.send_copy(st);
            }
        }
        if fresh {
            let _ = ports.state.send_copy(st);
        }
        std::hint::spin_loop();
    }
}

fn prefix(tag: &str) -> String {
    format!("orbitrig-bench-{}-{tag}/", std::process::id())
}

/// `n` round trips through whatever answers on `prefix`; histogram of the round trip (ns). A
/// peer with a lag of `lag` cycles answers setpoint k with the state of setpoint k - lag.
fn round_trips(prefix: &str, n: u64, lag: u64) -> Histogram<u64> {
    let names = ServiceNames::new(prefix).unwrap();
    let (node, _) = orbitrig_ipc::ports::node(&format!("bench-ping-{}", std::process::id())).unwrap();
    let ports = DaemonPorts::open(&node, &names).unwrap();
    let mut sp = Setpoint::zeroed();
    sp.q_rad = [0.0f64, -90.0, 90.0, 0.0, 45.0, 0.0].map(f64::to_radians);
    let mut h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
    // Wait for the peer (its first state or answer).
    let mut seq = 0u64;
    let mut ping = |seq: u64| -> Option<u64> {
        sp.sequence = seq;
        let t0 = monotonic_ns();
        ports.setpoint.send_copy(sp).unwrap();
        loop {
            while let Some(s) = ports.state.receive().unwrap() {
                if s.last_setpoint_sequence + lag == seq {
                    return Some(monotonic_ns() - t0);
                }
            }
            if monotonic_ns() - t0 > 1_000_000_000 {
                return None;
            }
            std::hint::spin_loop();
        }
    };
    for _ in 0..20 {
        seq += 1;
        if ping(seq).is_some() {
            break;
        }
    }
    for _ in 0..1000 {
        seq += 1;
        let _ = ping(seq);
    }
    let mut lost = 0;
    for _ in 0..n {
        seq += 1;
        match ping(seq) {
            Some(ns) => h.record(ns.max(1)).unwrap(),
            None => lost += 1,
        }
    }
    if lost > 0 {
        println!("  ({lost} round trips unanswered within 1 s)");
    }
    h
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1e3
}

fn row(name: &str, h: &Histogram<u64>, extra: &str) {
    println!(
        "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {extra} |",
        us(h.value_at_quantile(0.5)),
        us(h.value_at_quantile(0.99)),
        us(h.value_at_quantile(0.999)),
        us(h.max()),
        us(h.mean() as u64),
    );
}

fn bridge_cmd(prefix: &str, extra: &[&str]) -> Kill {
    Kill(
        Command::new(
            std::env::var_os("ORBITRIG_BENCH_MOCK")
                .unwrap_or_else(|| env!("CARGO_BIN_EXE_orbitrig-bridge-mock").into()),
        )
        .args(["--prefix", prefix])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap(),
    )
}

fn bench_round_trip(n: u64) {
    println!("\n## Round trip setpoint -> peer process -> state ({n} per block, busy-polling peers)\n");
    println!("| peer | p50 (us) | p99 (us) | p99.9 (us) | max (us) | mean (us) | |");
    println!("|---|---|---|---|---|---|---|");
    let mut raw = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
    let mut mock = raw.clone();
    let mut mock_lag1 = raw.clone();
    let mut drained = raw.clone();
    let with_drain = env_u64("ORBITRIG_BENCH_ECHO_DRAIN", 0) != 0;
    let echo_child = |p: &str, drain: bool| {
        Kill(
            Command::new(std::env::current_exe().unwrap())
                .env("ORBITRIG_BENCH_ECHO", p)
                .env("ORBITRIG_BENCH_ECHO_MODE", if drain { "drain" } else { "" })
                .stdout(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    for block in 0..2 {
        let p = prefix(&format!("raw{block}"));
        let child = echo_child(&p, false);
        raw.add(round_trips(&p, n, 0)).unwrap();
        drop(child);
        if with_drain {
            let p = prefix(&format!("drain{block}"));
            let child = echo_child(&p, true);
            drained.add(round_trips(&p, n, 0)).unwrap();
            drop(child);
        }
        for (lag, hist) in [(0, &mut mock), (1, &mut mock_lag1)] {
            let p = prefix(&format!("mock{block}lag{lag}"));
            let lag_arg = lag.to_string();
            let child = bridge_cmd(
                &p,
                &["--spin", "--lag-cycles", &lag_arg, "--fifo-priority", "0", "--stale-cycles", "100000000"],
            );
            hist.add(round_trips(&p, n, lag)).unwrap();
            drop(child);
        }
    }
    row("raw iceoryx2 echo (same payloads)", &raw, "");
    if with_drain {
        row("raw echo answering after draining the queue", &drained, "");
    }
    let ratio = |q: f64| mock.value_at_quantile(q) as f64 / raw.value_at_quantile(q) as f64;
    row(
        "orbitrig-bridge-mock (dynamics, F/T, limit count)",
        &mock,
        &format!("p50 ratio {:.2}x (goal <= 1.5x), p99 ratio {:.2}x", ratio(0.5), ratio(0.99)),
    );
    let ratio1 = |q: f64| mock_lag1.value_at_quantile(q) as f64 / raw.value_at_quantile(q) as f64;
    row(
        "orbitrig-bridge-mock, lag 1 (answers with the previous setpoint's state, computed ahead)",
        &mock_lag1,
        &format!("p50 ratio {:.2}x, p99 ratio {:.2}x", ratio1(0.5), ratio1(0.99)),
    );
    println!(
        "\np50 in ns: raw {}, mock {}, mock lag 1 {}",
        raw.value_at_quantile(0.5),
        mock.value_at_quantile(0.5),
        mock_lag1.value_at_quantile(0.5)
    );
}

/// The loops' mock: the servo's bridge, or the bare loop's idle peer.
fn loop_mock(prefix: &str, rate_hz: f64) -> Kill {
    let extra = std::env::var("ORBITRIG_BENCH_LOOP_MOCK_ARGS").unwrap_or_default();
    let rate = rate_hz.to_string();
    let mut args = vec!["--rate-hz", &rate];
    args.extend(extra.split_whitespace());
    bridge_cmd(prefix, &args)
}

fn bare_loop(rate_hz: f64, secs: u64) -> (Histogram<u64>, u64) {
    let cfg = load_daemon_config(std::path::Path::new("config/orbitrig.toml")).unwrap();
    let _peer = (env_u64("ORBITRIG_BENCH_BARE_PEER", 0) != 0)
        .then(|| loop_mock(&prefix(&format!("bare{}", rate_hz as u64)), rate_hz));
    std::thread::spawn(move || {
        let _ = setup_current_thread(&cfg.rt);
        let period = (1e9 / rate_hz) as u64;
        let mut h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
        let cycles = (secs as f64 * rate_hz) as u64;
        let mut missed = 0;
        let mut next = monotonic_ns() + period;
        for _ in 0..cycles {
            sleep_until_ns(next);
            let late = monotonic_ns().saturating_sub(next);
            h.record(late.max(1)).unwrap();
            next += period;
            let end = monotonic_ns();
            if end > next {
                let behind = (end - next) / period + 1;
                missed += behind;
                next += behind * period;
            }
        }
        (h, missed)
    })
    .join()
    .unwrap()
}

fn daemon_loop(rate_hz: f64, secs: u64) -> (Histogram<u64>, u64, u64) {
    let mut config = load_daemon_config(std::path::Path::new("config/orbitrig.toml")).unwrap();
    config.servo.rate_hz = rate_hz;
    config.service_prefix = prefix(&format!("loop{}", rate_hz as u64));
    let robot = load_robot(&config.robot_file).unwrap();
    let plan = ScenarioPlanSource.load("config/scenarios/example1.toml").unwrap();
    let _bridge = loop_mock(&config.service_prefix, rate_hz);
    let shutdown = Arc::new(AtomicBool::new(false));
    let s = shutdown.clone();
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(secs));
        s.store(true, Ordering::SeqCst);
    });
    let opts = DaemonOptions {
        config,
        robot,
        initial_plan: Some(Box::new(plan)),
        initial_request: None,
        autostart: true,
        exit_when_finished: false,
        speed: 1.0,
    };
    let r = run_daemon(opts, Box::new(ScenarioPlanSource), shutdown).unwrap();
    (r.lateness_histogram, r.missed_cycles, r.counters.limit_rejections)
}

fn main() {
    if let Ok(p) = std::env::var("ORBITRIG_BENCH_ECHO") {
        echo(&p, std::env::var("ORBITRIG_BENCH_ECHO_MODE").is_ok_and(|m| m == "drain"));
        return;
    }
    // `cargo bench` passes `--bench`; nothing else is accepted.
    let secs = env_u64("ORBITRIG_BENCH_SECONDS", 60);
    let n = env_u64("ORBITRIG_BENCH_ROUNDTRIPS", 20_000);
    println!("# orbitrig runtime latency ({} s per loop)", secs);
    bench_round_trip(n);
    let rates = std::env::var("ORBITRIG_BENCH_RATES").unwrap_or_else(|_| "1000,4000".into());
    let rates: Vec<f64> = rates.split(',').filter_map(|r| r.trim().parse().ok()).collect();
    for rate in rates.into_iter().filter(|_| secs > 0) {
        println!(
            "\n## Servo loop at {rate} Hz for {secs} s (replaying Example 1, mock bridge in another process)\n"
        );
        println!(
            "| loop | lateness p50 (us) | p99 (us) | p99.9 (us) | max (us) | mean (us) | missed cycles |"
        );
        println!("|---|---|---|---|---|---|---|");
        let (h, missed) = bare_loop(rate, secs);
        row("bare clock_nanosleep(TIMER_ABSTIME)", &h, &missed.to_string());
        let (h, missed, rejected) = daemon_loop(rate, secs);
        row(
            "orbitrig servo (read state, step, send)",
            &h,
            &format!("{missed} (limit rejections {rejected})"),
        );
    }
}
