//! `sim-netft` in normal operation: the RDT commands, the record layout and byte order,
//! the model's wrench at rest and in motion, the bias, the noise.

use std::path::Path;
use std::time::Duration;

use nalgebra::Vector6;
use orbitrig::config::robot::load_robot;
use orbitrig::model::dynamics::wrench_from_joints;

use crate::support::{HOME, Record, drain, sim_netft};

const T: Duration = Duration::from_secs(10);
const QUIET: Duration = Duration::from_millis(150);

/// The model's reading at axis positions `axes` and axis rates `rates` (deg, deg/s).
fn model(axes: [f64; 6], rates: [f64; 6]) -> [f64; 6] {
    let robot = load_robot(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config/robots/kr60.toml")).unwrap();
    let q = Vector6::from(robot.axis_map.q_rad_from_axes_deg(&axes));
    let q_at = |a: [f64; 6]| Vector6::from(robot.axis_map.q_rad_from_axes_deg(&a));
    let qd = q_at(std::array::from_fn(|i| axes[i] + rates[i])) - q;
    let w = wrench_from_joints(&robot, &q, &qd, &Vector6::zeros());
    [w.force_n.x, w.force_n.y, w.force_n.z, w.torque_nm.x, w.torque_nm.y, w.torque_nm.z]
}

fn newtons(r: &Record, per_force: f64, per_torque: f64) -> [f64; 6] {
    std::array::from_fn(|i| r.counts[i] as f64 / if i < 3 { per_force } else { per_torque })
}

/// Start (0x0002, endless) streams 36-byte big-endian records at the rate: rdt_sequence
/// 1, 2, 3..., ft_sequence advancing by internal / output rate, status 0, the SITS's
/// weight at HOME; stop (0x0000) ends it.
#[test]
fn streams_the_weight_at_rest_and_stops_on_request() {
    let n =
        sim_netft(&["--rate-hz", "500", "--counts-per-force", "1000000", "--counts-per-torque", "2000000"]);
    n.request(0x0002, 0);
    let first = n.recv(T).expect("records after start");
    let mut records = vec![first];
    while records.len() < 200 {
        records.push(n.recv(T).unwrap());
    }
    n.request(0x0000, 0);
    let _late = drain(&n, QUIET);
    assert!(n.recv(QUIET).is_none(), "no records after stop");
    for (k, r) in records.iter().enumerate() {
        assert_eq!(r.rdt_sequence, k as u32 + 1);
        assert_eq!(r.status, 0);
    }
    // 7000 Hz inside, 500 Hz out: 14 internal samples per record on average.
    let span = records[199].ft_sequence - records[0].ft_sequence;
    let per = span as f64 / 199.0;
    assert!(per > 10.0 && per < 40.0, "ft_sequence advances {per} per record");
    let w = newtons(&records[100], 1e6, 2e6);
    let want = model(HOME, [0.0; 6]);
    for i in 0..6 {
        assert!((w[i] - want[i]).abs() < 2e-6, "axis {i}: {} vs {}", w[i], want[i]);
    }
    // Independent of the model code: the weight is 27.6514 kg · 9.81 = 271.26 N, and at
    // HOME the flange normal (sensor z) is horizontal, so it has no z component; its
    // moment arm is the 250 mm centroid offset along z.
    let f = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    assert!((f - 271.26).abs() < 1e-3, "|F| = {f}");
    assert!(w[2].abs() < 1e-3);
    let m = (w[3] * w[3] + w[4] * w[4] + w[5] * w[5]).sqrt();
    assert!((m - 0.25 * 271.26).abs() < 1e-3, "|M| = {m}");
    let summary = n.stop();
    assert_eq!(summary["start_requests"], 1);
    assert_eq!(summary["stop_requests"], 1);
}

/// A sample count streams exactly that many records; bias (0x0042) subtracts the reading
/// of that moment from every later record, offset included.
#[test]
fn sample_count_and_software_bias() {
    let n = sim_netft(&["--offset", "1,-2,3,0.1,-0.2,0.3"]);
    n.request(0x0002, 25);
    let records = drain(&n, QUIET);
    assert_eq!(records.len(), 25);
    let want = model(HOME, [0.0; 6]);
    let offset = [1.0, -2.0, 3.0, 0.1, -0.2, 0.3];
    let w = newtons(&records[10], 1e6, 1e6);
    for i in 0..6 {
        assert!((w[i] - (want[i] + offset[i])).abs() < 2e-6);
    }
    n.request(0x0042, 0);
    n.request(0x0002, 0);
    let mut after = Vec::new();
    while after.len() < 20 {
        after.push(n.recv(T).unwrap());
    }
    n.request(0x0000, 0);
    assert_eq!(after[0].rdt_sequence, 1, "a new stream counts from 1");
    for r in &after {
        assert!(r.counts.iter().all(|c| c.abs() <= 1), "{:?}", r.counts);
    }
    let summary = n.stop();
    assert_eq!(summary["bias_requests"], 1);
}

/// The motion feed moves the simulated robot: A1 turning at a constant 60 deg/s from
/// HOME keeps the SITS's weight constant in the sensor frame and adds the centripetal
/// force m ω² R along the flange normal (R = 1340 + 250 mm from the A1 axis).
#[test]
fn wrench_follows_the_fed_motion() {
    let n = sim_netft(&["--rate-hz", "1000"]);
    n.request(0x0002, 0);
    let rate = 60.0;
    let h = 0.004;
    let mut last = None;
    for k in 0..100u64 {
        let t = k as f64 * h;
        let mut a = HOME;
        a[0] = rate * t;
        n.motion(100_000 + 4 * k, t, a, [rate, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 6]);
        std::thread::sleep(Duration::from_millis(4));
        while let Some(r) = n.recv_now() {
            last = Some(r);
        }
    }
    let r = last.expect("records");
    n.request(0x0000, 0);
    let w = newtons(&r, 1e6, 1e6);
    let want = model(HOME, [rate, 0.0, 0.0, 0.0, 0.0, 0.0]);
    for i in 0..6 {
        assert!((w[i] - want[i]).abs() < 1e-3, "axis {i}: {} vs model {}", w[i], want[i]);
    }
    let omega = rate.to_radians();
    let centripetal = 27.6514 * omega * omega * 1.59;
    let rest = model(HOME, [0.0; 6]);
    assert!(
        (w[2] - rest[2] - centripetal).abs() < 1e-3 * centripetal,
        "Fz {} vs {}",
        w[2] - rest[2],
        centripetal
    );
    let summary = n.stop();
    assert_eq!(summary["motion_samples"], 100);
}

/// Noise of the requested standard deviation around the model's reading.
#[test]
fn noise_has_the_requested_spread() {
    let n = sim_netft(&["--noise-force-n", "0.5", "--noise-torque-nm", "0.05", "--rate-hz", "2000"]);
    n.request(0x0002, 4000);
    let records = drain(&n, QUIET);
    // Records the test's socket dropped while the test was descheduled do not matter here.
    assert!(records.len() >= 2000, "{} records", records.len());
    let want = model(HOME, [0.0; 6]);
    for i in 0..6 {
        let xs: Vec<f64> = records.iter().map(|r| newtons(r, 1e6, 1e6)[i] - want[i]).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt();
        let sigma = if i < 3 { 0.5 } else { 0.05 };
        assert!((sd / sigma - 1.0).abs() < 0.06, "axis {i}: sd {sd}");
        assert!(mean.abs() < 5.0 * sigma / (xs.len() as f64).sqrt(), "axis {i}: mean {mean}");
    }
    n.stop();
}
