//! `sim-krc` in normal operation: documents at the cycle, IPOC, AK applied, speed limit,
//! the motion feed.

use std::time::Duration;

use crate::support::{HOME, Sensor, axes, finish, sen, serve, sim_krc, u};

/// Every cycle one well-formed `<Rob>` from one ephemeral port, IPOC advancing by the
/// cycle in ms, HOME in AIPos and ASPos, Delay counting, and the flange of HOME in RIst.
#[test]
fn one_document_per_cycle_with_ipoc_in_ms() {
    for cycle_ms in [4u64, 12] {
        let sensor = Sensor::new();
        let child = sim_krc(&sensor, &["--cycles", "40", "--cycle-ms", &cycle_ms.to_string()]);
        let docs = serve(&sensor, |_, r| Some(sen("ImFree", [0.0; 6], r.ipoc)));
        let (status, summary, err) = finish(child);
        assert!(status.success(), "{err}");
        assert_eq!(docs.len(), 40);
        let port = docs[0].from.port();
        assert_ne!(port, 0);
        for (k, d) in docs.iter().enumerate() {
            assert_eq!(d.from.port(), port, "one socket for the whole session");
            assert_eq!(d.ipoc, 100_000 + k as u64 * cycle_ms);
            assert_eq!(d.aipos, HOME);
            assert_eq!(d.aspos, HOME);
            // HOME's flange: 350 + 820 + 170 mm forward, 815 + 850 + 145 mm up.
            assert!(
                (d.rist[0] - 1340.0).abs() < 1e-3
                    && d.rist[1].abs() < 1e-3
                    && (d.rist[2] - 1810.0).abs() < 1e-3
            );
        }
        // The controller is the clock: 40 documents span at least 39 cycles.
        let span = docs[39].at - docs[0].at;
        assert!(span >= Duration::from_millis(39 * cycle_ms - 2), "{span:?}");
        // Delay counts the late packets so far (a reply may miss a 4 ms cycle here: the
        // test's peer shares two loaded cores), never going back.
        assert!(docs.windows(2).all(|w| w[1].delay >= w[0].delay && w[1].delay <= w[0].delay + 1));
        assert!(docs[39].delay <= u(&summary, "late_replies"));
        // Replies in time or not (the test's peer shares two cores with the other tests),
        // every cycle is accounted for.
        assert_eq!(u(&summary, "replies") + u(&summary, "late_replies"), 40);
        assert!(u(&summary, "replies") > 0);
        assert_eq!(summary["stop_reason"], "completed");
    }
}

/// AK is absolute against the start position: ASPos = start + AK from the next cycle on;
/// AIPos follows at no more than the axis speed, one cycle behind, and settles on it.
/// A 40 ms cycle gives the test's peer time to answer every cycle on a loaded machine.
#[test]
fn ak_is_absolute_and_the_drives_follow_speed_limited() {
    let sensor = Sensor::new();
    let start = [10.0, -80.0, 80.0, 5.0, 30.0, -20.0];
    let ak = [4.0, 0.0, -2.0, 0.0, 0.0, 1.0];
    let child = sim_krc(
        &sensor,
        &[
            "--cycles",
            "60",
            "--cycle-ms",
            "40",
            "--start-deg",
            "10,-80,80,5,30,-20",
            "--speed-deg-s",
            "5,5,5,5,5,5",
        ],
    );
    // AK from the 5th reply on; the same absolute value every cycle.
    let docs = serve(&sensor, |k, r| Some(sen("ImFree", if k >= 4 { ak } else { [0.0; 6] }, r.ipoc)));
    let (status, summary, err) = finish(child);
    assert!(status.success(), "{err}");
    assert_eq!(docs.len(), 60);
    let step = 5.0 * 0.040;
    // The first document commanding start + AK: the one after the first accepted reply
    // with AK (cycle 5 when every reply is in time; later if one missed its cycle on a
    // loaded machine, the KRC then holding the previous correction).
    let j = docs.iter().position(|d| d.aspos != start).expect("AK applied");
    assert!(j >= 5 && j <= 5 + u(&summary, "late_replies") as usize, "AK commanded from cycle {j}");
    for (k, d) in docs.iter().enumerate() {
        let want_cmd: [f64; 6] = std::array::from_fn(|i| start[i] + if k >= j { ak[i] } else { 0.0 });
        for i in 0..6 {
            assert!((d.aspos[i] - want_cmd[i]).abs() < 1e-9, "cycle {k} ASPos A{}", i + 1);
        }
        if k > 0 {
            for i in 0..6 {
                let moved = (d.aipos[i] - docs[k - 1].aipos[i]).abs();
                assert!(moved <= step + 2e-4, "cycle {k} A{} moved {moved} deg", i + 1);
            }
        }
    }
    // The setpoint moves in the cycle AK is commanded, AIPos one cycle later.
    assert_eq!(docs[j].aipos, start);
    assert!((docs[j + 1].aipos[0] - (start[0] + step)).abs() < 1e-4);
    assert!((docs[j + 1].aipos[2] - (start[2] - step)).abs() < 1e-4);
    // 4 deg at 0.2 deg per cycle: 20 cycles; settled well before the end.
    let end: [f64; 6] = std::array::from_fn(|i| start[i] + ak[i]);
    for i in 0..6 {
        assert!((docs[59].aipos[i] - end[i]).abs() < 1e-4, "A{}", i + 1);
    }
    assert!(u(&summary, "speed_limited_cycles") >= 19);
    let fin = axes(&summary, "final_actual_axes_deg");
    assert!((0..6).all(|i| (fin[i] - end[i]).abs() < 1e-9));
    assert!((summary["max_following_error_deg"].as_f64().unwrap() - 4.0).abs() < 1e-9);
}

/// The motion feed carries AIPos and the IPOC of every cycle in the documented layout.
#[test]
fn motion_feed_reports_the_measured_axes() {
    let sensor = Sensor::new();
    let feed = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let feed_addr = feed.local_addr().unwrap().to_string();
    let child = sim_krc(
        &sensor,
        &[
            "--cycles",
            "30",
            "--cycle-ms",
            "20",
            "--motion-feed",
            &feed_addr,
            "--speed-deg-s",
            "10,10,10,10,10,10",
        ],
    );
    let docs = serve(&sensor, |_, r| Some(sen("ImFree", [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], r.ipoc)));
    let (status, _, err) = finish(child);
    assert!(status.success(), "{err}");
    feed.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
    let mut samples = Vec::new();
    let mut buf = [0u8; 256];
    while let Ok(n) = feed.recv(&mut buf) {
        samples.push(buf[..n].to_vec());
    }
    assert_eq!(samples.len(), 30);
    let field = |b: &[u8], f: usize, i: usize| {
        f64::from_le_bytes(b[24 + 48 * f + 8 * i..32 + 48 * f + 8 * i].try_into().unwrap())
    };
    for (k, b) in samples.iter().enumerate() {
        assert_eq!(b.len(), 168);
        assert_eq!(&b[0..4], b"ORMF");
        assert_eq!(u16::from_le_bytes([b[4], b[5]]), 2);
        assert_eq!(u16::from_le_bytes([b[6], b[7]]) & 1, 1, "RSI active");
        let ipoc = u64::from_le_bytes(b[8..16].try_into().unwrap());
        assert_eq!(ipoc, docs[k].ipoc);
        let t = f64::from_le_bytes(b[16..24].try_into().unwrap());
        assert!((t - k as f64 * 0.020).abs() < 1e-12);
        for i in 0..6 {
            assert!((field(b, 0, i) - docs[k].aipos[i]).abs() < 1e-4, "sample {k} A{}", i + 1);
        }
        // Velocity and acceleration at that instant: with the default one cycle of lag the
        // drives already know the next AIPos, so they are central differences of AIPos
        // (to the XML's 4 decimals: 1e-4 deg / 40 ms and 4e-4 deg / (20 ms)²).
        if (1..docs.len() - 1).contains(&k) {
            let h = 0.020;
            for i in 0..6 {
                let (prev, now, next) = (docs[k - 1].aipos[i], docs[k].aipos[i], docs[k + 1].aipos[i]);
                let v = (next - prev) / (2.0 * h);
                let a = (next - 2.0 * now + prev) / (h * h);
                assert!(
                    (field(b, 1, i) - v).abs() < 5e-3,
                    "sample {k} A{} velocity {} vs {v}",
                    i + 1,
                    field(b, 1, i)
                );
                assert!(
                    (field(b, 2, i) - a).abs() < 1.0,
                    "sample {k} A{} acceleration {} vs {a}",
                    i + 1,
                    field(b, 2, i)
                );
            }
        }
    }
    // A1 ran at the 10 deg/s limit toward AK = 1 deg and stopped there: the feed saw both.
    let v1: Vec<f64> = samples.iter().map(|b| field(b, 1, 0)).collect();
    assert!(v1.iter().any(|v| (v - 10.0).abs() < 5e-3), "{v1:?}");
    assert!(v1.last().is_some_and(|v| v.abs() < 1e-9), "{v1:?}");
}

/// Bad arguments: a clear error naming the option and the value, no summary.
#[test]
fn bad_arguments_are_named() {
    for (args, want) in [
        (vec!["sim-krc", "--start-deg", "1,2"], "--start-deg: needs 6 comma-separated values (2)"),
        (vec!["sim-krc", "--cycle-ms", "0"], "--cycle-ms: must be 1..=1000 ms (0)"),
        (
            vec!["sim-krc", "--speed-deg-s", "1,1,1,1,1,-1"],
            "--speed-deg-s: every value must be positive (-1)",
        ),
        (vec!["sim-krc", "--robot", "nope.toml"], "nope.toml"),
        (vec!["sim-netft", "--dropout", "1"], "--dropout: expected AT_S:DURATION_S (1)"),
        (vec!["sim-netft", "--rate-hz", "9000"], "--rate-hz: the Net F/T streams at most 7000 Hz (9000)"),
    ] {
        let out = crate::support::orbitrig(&args).output().unwrap();
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
