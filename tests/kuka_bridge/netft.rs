//! The Net F/T side against a scripted RDT server: the streaming request, the tare that
//! keeps the payload's weight, status words, truncated records, dropouts and a sensor restart.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use orbitrig::model::dynamics::ft_sensor::wrench_from_joints;
use orbitrig::model::robot::JointVector;
use orbitrig_ipc::state_flags;

use crate::support::*;

/// What the scripted sensor does.
#[derive(Default)]
struct Script {
    status: AtomicU32,
    silent: AtomicBool,
    truncate_next: AtomicBool,
    stop: AtomicBool,
    requests: AtomicU32,
}

/// A sensor at `socket` streaming `counts` (+ its own status) to whoever requested, at 1 kHz.
fn sensor(socket: UdpSocket, counts: [i32; 6], script: Arc<Script>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        socket.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
        let mut client: Option<SocketAddr> = None;
        let mut rdt = 0u32;
        let mut buf = [0u8; 64];
        while !script.stop.load(Ordering::Relaxed) {
            if let Ok((n, from)) = socket.recv_from(&mut buf) {
                // 8 bytes, header 0x1234, command 0x0002 start, count 0 endless.
                if n == 8 && buf[0..2] == [0x12, 0x34] && buf[2..4] == [0, 2] && buf[4..8] == [0; 4] {
                    client = Some(from);
                    script.requests.fetch_add(1, Ordering::SeqCst);
                }
                if n == 8 && buf[2..4] == [0, 0] {
                    client = None;
                }
            }
            if script.silent.load(Ordering::Relaxed) {
                // A restart: the sensor forgets its client.
                client = None;
                continue;
            }
            let Some(to) = client else { continue };
            rdt = rdt.wrapping_add(1);
            let mut rec = Vec::with_capacity(36);
            for v in [rdt, rdt, script.status.load(Ordering::Relaxed)] {
                rec.extend_from_slice(&v.to_be_bytes());
            }
            for c in counts {
                rec.extend_from_slice(&c.to_be_bytes());
            }
            if script.truncate_next.swap(false, Ordering::SeqCst) {
                rec.truncate(30);
            }
            let _ = socket.send_to(&rec, to);
        }
    })
}

#[test]
fn netft_readings_are_tared_with_the_weight_kept_and_invalidated_on_faults() {
    let _one_at_a_time = real_time_run();
    let prefix = prefix("netft");
    let sensor_socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let sensor_addr = sensor_socket.local_addr().unwrap();
    // The model's wrench at HOME, plus a sensor offset the tare must remove.
    let robot = orbitrig::config::robot::load_robot(&root().join("config/robots/kr60.toml")).unwrap();
    let q = JointVector::from_column_slice(&q_of_axes(&HOME_DEG));
    let w = wrench_from_joints(&robot, &q, &JointVector::zeros(), &JointVector::zeros());
    let model = [w.force_n.x, w.force_n.y, w.force_n.z, w.torque_nm.x, w.torque_nm.y, w.torque_nm.z];
    let offset = [12.0, -7.0, 30.0, 1.5, -0.5, 0.25];
    let counts: [i32; 6] = core::array::from_fn(|k| ((model[k] + offset[k]) * 1e6).round() as i32);
    let script = Arc::new(Script::default());
    let server = sensor(sensor_socket, counts, script.clone());

    let config = bridge_config("netft", &[("tare_records = 200", "tare_records = 20")]);
    let rsi: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let bridge = spawn_bridge(&prefix, &config, rsi, &["--netft", &sensor_addr.to_string()]);
    let krc = Krc::new(rsi);
    let mut daemon = Daemon::open(&prefix);
    let mut ipoc = first_reply(&krc, 1);
    let mut run = |daemon: &mut Daemon, cycles: usize| {
        for _ in 0..cycles {
            ipoc += 4;
            krc.exchange(
                rob(&HOME_DEG, &HOME_DEG, 0, &ipoc.to_string()).as_bytes(),
                Duration::from_millis(20),
            );
            std::thread::sleep(Duration::from_millis(4));
        }
        daemon.drain().unwrap()
    };
    // At rest at HOME: tared, and the reading is the model's wrench (weight kept, offset gone).
    let st = run(&mut daemon, 100);
    assert_ne!(st.status_flags & state_flags::FT_VALID, 0, "{:#x}", st.status_flags);
    for k in 0..6 {
        assert!((st.wrench_sensor[k] - model[k]).abs() < 1e-5, "{:?} vs {model:?}", st.wrench_sensor);
    }
    assert!(model[0].abs() + model[1].abs() + model[2].abs() > 200.0, "the SITS weighs 271 N");
    // (A stall of this test's sensor thread beyond 20 ms is a real timeout: count from here.)
    let base = st.ft_invalid_events;
    // A status word: FT_VALID cleared and counted.
    script.status.store(0x4000_0000, Ordering::SeqCst);
    let st = run(&mut daemon, 20);
    assert_eq!(st.status_flags & state_flags::FT_VALID, 0);
    assert_eq!(st.wrench_sensor, [0.0; 6]);
    assert!(st.ft_invalid_events > base);
    let base = st.ft_invalid_events;
    script.status.store(0, Ordering::SeqCst);
    let st = run(&mut daemon, 20);
    assert_ne!(st.status_flags & state_flags::FT_VALID, 0);
    // A truncated record: rejected and counted.
    let rejected = st.rejected_inputs;
    script.truncate_next.store(true, Ordering::SeqCst);
    let st = run(&mut daemon, 20);
    assert_eq!(st.rejected_inputs, rejected + 1, "the truncated record");
    // A dropout long enough for a restart: FT_VALID cleared; streaming is requested again.
    let requests = script.requests.load(Ordering::SeqCst);
    script.silent.store(true, Ordering::SeqCst);
    let st = run(&mut daemon, 40);
    assert_eq!(st.status_flags & state_flags::FT_VALID, 0);
    assert!(st.ft_invalid_events > base);
    script.silent.store(false, Ordering::SeqCst);
    let end = Instant::now() + Duration::from_secs(20);
    let mut st = run(&mut daemon, 10);
    while st.status_flags & state_flags::FT_VALID == 0 && Instant::now() < end {
        st = run(&mut daemon, 25);
    }
    assert!(script.requests.load(Ordering::SeqCst) > requests, "streaming re-requested");
    assert_ne!(st.status_flags & state_flags::FT_VALID, 0, "valid again after the restart");
    bridge.signal("TERM");
    let out = bridge.wait(Duration::from_secs(20));
    assert!(out.status.success());
    let r = report(&out);
    assert_eq!(r["tares"], 1, "{r}");
    script.stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
}

/// `--no-netft`: FT_VALID cleared, zeros.
#[test]
fn without_netft_the_reading_is_never_valid() {
    let _one_at_a_time = real_time_run();
    let prefix = prefix("noft");
    let config = bridge_config("noft", &[]);
    let rsi: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
    let bridge = spawn_bridge(&prefix, &config, rsi, &["--no-netft"]);
    let krc = Krc::new(rsi);
    let mut daemon = Daemon::open(&prefix);
    let mut ipoc = first_reply(&krc, 1);
    for _ in 0..20 {
        ipoc += 4;
        krc.exchange(rob(&HOME_DEG, &HOME_DEG, 0, &ipoc.to_string()).as_bytes(), Duration::from_millis(20));
        std::thread::sleep(Duration::from_millis(4));
    }
    daemon.drain();
    assert!(!daemon.states.is_empty());
    assert!(
        daemon
            .states
            .iter()
            .all(|s| s.status_flags & state_flags::FT_VALID == 0 && s.wrench_sensor == [0.0; 6])
    );
    drop(bridge);
}
