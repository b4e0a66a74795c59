//! Both simulators together, as in a dry run: `sim-krc` feeds its measured motion to
//! `sim-netft`, which reads the wrench of that motion.

use std::time::Duration;

use crate::support::{Sensor, finish, sim_krc, sim_netft};

/// The test answers the KRC with AK.A1 ramping at 60 deg/s from HOME; the simulated
/// sensor then reads the SITS's weight plus the centripetal force m ω² R along the
/// flange normal (R = 1340 + 250 mm from the A1 axis), the motion having travelled
/// KRC → drives → motion feed (position, velocity, acceleration) → dynamics model.
#[test]
fn the_sensor_feels_the_motion_the_krc_reports() {
    // A 20 ms cycle on both sides.
    let n = sim_netft(&["--motion-cycle-ms", "20"]);
    n.request(0x0002, 0);
    let at_rest = n.recv(Duration::from_secs(10)).expect("records");
    let sensor = Sensor::new();
    let feed = n.motion.unwrap().to_string();
    let child = sim_krc(&sensor, &["--cycles", "100", "--cycle-ms", "20", "--motion-feed", &feed]);
    let rate_deg_s = 60.0;
    // Per cycle: the KRC's Delay and the newest record after the reply. AK follows the
    // IPOC (ms), so a reply that misses its cycle on a loaded machine only makes the
    // drives catch up; the record compared is one after 20 cycles without a late packet
    // (the ramp's start, a step in velocity, long past).
    let mut cycles: Vec<(u64, Option<crate::support::Record>)> = Vec::new();
    let mut wait = Duration::from_secs(20);
    let mut ipoc0 = None;
    while let Some(rob) = sensor.recv(wait) {
        wait = Duration::from_millis(300);
        let t_s = (rob.ipoc - *ipoc0.get_or_insert(rob.ipoc)) as f64 * 1e-3;
        sensor.reply(&rob, "ImFree", [rate_deg_s * t_s, 0.0, 0.0, 0.0, 0.0, 0.0], rob.ipoc);
        // Keep the socket drained: a full buffer drops the newest records.
        let mut newest = None;
        while let Some(r) = n.recv_now() {
            newest = Some(r);
        }
        cycles.push((rob.delay, newest));
    }
    let (status, _, err) = finish(child);
    assert!(status.success(), "{err}");
    assert_eq!(cycles.len(), 100);
    let moving = (25..100)
        .rev()
        .filter(|&k| cycles[k].0 == cycles[k - 20].0)
        .find_map(|k| cycles[k].1)
        .expect("some stretch of 20 cycles without a late packet, with a record");
    let fz = |r: &crate::support::Record| r.counts[2] as f64 / 1e6;
    let omega = rate_deg_s.to_radians();
    let centripetal = 27.6514 * omega * omega * 1.59;
    let got = fz(&moving) - fz(&at_rest);
    assert!((got - centripetal).abs() < 0.01 * centripetal, "Fz rose by {got} N, m ω² R = {centripetal} N");
    let s = n.stop();
    assert!(s["motion_samples"].as_u64().unwrap() >= 100);
}
