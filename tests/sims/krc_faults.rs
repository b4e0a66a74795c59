//! `sim-krc` when the sensor misbehaves: late and missing replies, the RSI timeout,
//! foreign Type / IPOC / XML / address, correction and software limits, drives off.

use std::net::UdpSocket;
use std::time::Duration;

use crate::support::{Sensor, axes, finish, sen, serve, sim_krc, u};

/// Replies stop after 20 cycles: Delay counts the late packets, and the 10th
/// consecutive one (Timeout = 10) stops RSI with an error exit. (Tests whose counts need
/// every intended reply in time run a 20 ms cycle: the peer shares two loaded cores.)
#[test]
fn consecutive_late_packets_end_in_an_rsi_timeout() {
    let sensor = Sensor::new();
    let child = sim_krc(&sensor, &["--max-late-packets", "10", "--cycle-ms", "20", "--duration-s", "5"]);
    let docs = serve(&sensor, |k, r| (k < 20).then(|| sen("ImFree", [0.0; 6], r.ipoc)));
    let (status, summary, err) = finish(child);
    assert!(!status.success());
    assert!(err.contains("RSI timeout"), "{err}");
    assert_eq!(docs.len(), 30, "20 answered, 10 late, then RSI stops sending");
    // A reply of the first 20 may still have missed its cycle on a loaded machine
    // (`early`); from document 21 on, Delay rises by one per silent cycle.
    let early = docs[20].delay;
    assert!(early <= 2, "{early} of the answered cycles late");
    for (k, d) in docs.iter().enumerate().skip(20) {
        assert_eq!(d.delay, early + (k - 20) as u64, "Delay of document {k}");
    }
    assert_eq!(summary["stop_reason"], "rsi_timeout");
    assert_eq!(u(&summary, "replies"), 20 - early);
    assert_eq!(u(&summary, "late_replies"), 10 + early);
    assert_eq!(u(&summary, "max_consecutive_late"), 10);
}

/// Every 4th reply missing and one sent after the cycle ended: counted as late, held
/// correction, but never 3 in a row, so RSI keeps running.
#[test]
fn isolated_late_packets_are_counted_not_fatal() {
    let sensor = Sensor::new();
    let child = sim_krc(&sensor, &["--max-late-packets", "3", "--cycles", "40", "--cycle-ms", "20"]);
    let docs = serve(&sensor, |k, r| {
        if k == 10 {
            // Answered too late: after the next cycle has begun.
            std::thread::sleep(Duration::from_millis(30));
        }
        (k % 4 != 3).then(|| sen("ImFree", [0.0; 6], r.ipoc))
    });
    let (status, summary, err) = finish(child);
    assert!(status.success(), "{err}");
    assert_eq!(docs.len(), 40);
    // 10 missing + 1 late (+ any reply that missed its cycle on a loaded machine).
    let late = u(&summary, "late_replies");
    assert!((11..=13).contains(&late), "{late} late");
    assert_eq!(u(&summary, "replies") + late, 40);
    assert!(u(&summary, "max_consecutive_late") >= 2, "cycles 10 (late) and 11 (missing)");
    assert!(u(&summary, "stale_ipoc_replies") >= 1, "the late reply arrives with its own, older IPOC");
    assert_eq!(u(&summary, "ipoc_mismatches"), 0, "an echo of an earlier cycle is late, not foreign");
    assert_eq!(docs[39].delay, late - 1, "the late packets of cycles 0..=38 (cycle 39's reply is missing)");
}

/// A reply under another Type, with another IPOC, malformed or from another port is
/// rejected and counted, and RSI times out as if nothing had come.
#[test]
fn foreign_replies_are_rejected() {
    let other = UdpSocket::bind("127.0.0.1:0").unwrap();
    type Answer = fn(u64) -> String;
    let cases: [(&str, Answer, &str); 4] = [
        ("type_mismatches", |ipoc| sen("ImFree2", [0.0; 6], ipoc), ""),
        ("ipoc_mismatches", |ipoc| sen("ImFree", [0.0; 6], ipoc + 4), ""),
        (
            "malformed_replies",
            |ipoc| format!("<Sen Type=\"ImFree\"><AK A1=\"0\"/><IPOC>{ipoc}</IPOC></Sen>"),
            "",
        ),
        ("foreign_datagrams", |ipoc| sen("ImFree", [0.0; 6], ipoc), "other"),
    ];
    for (counter, answer, via) in cases {
        let sensor = Sensor::new();
        let child = sim_krc(&sensor, &["--max-late-packets", "5", "--duration-s", "5"]);
        let docs = serve(&sensor, |_, r| {
            if via == "other" {
                other.send_to(answer(r.ipoc).as_bytes(), r.from).unwrap();
                None
            } else {
                Some(answer(r.ipoc))
            }
        });
        let (status, summary, err) = finish(child);
        assert!(!status.success(), "{counter}");
        assert!(err.contains("RSI timeout"), "{counter}: {err}");
        assert_eq!(docs.len(), 5, "{counter}");
        assert_eq!(u(&summary, counter), 5, "{counter}: {summary}");
        assert_eq!(u(&summary, "replies"), 0);
        assert_eq!(axes(&summary, "final_ak_deg"), [0.0; 6], "{counter}: nothing applied");
    }
}

/// AXISCORRMON: a correction beyond MaxA2 stops RSI; a command past a software limit
/// switch too.
#[test]
fn correction_and_software_limits_stop_rsi() {
    let sensor = Sensor::new();
    let child = sim_krc(&sensor, &["--corr-max-deg", "5,5,5,5,5,5", "--cycle-ms", "20", "--duration-s", "5"]);
    let docs = serve(&sensor, |k, r| {
        Some(sen("ImFree", [0.0, if k >= 3 { 6.0 } else { 1.0 }, 0.0, 0.0, 0.0, 0.0], r.ipoc))
    });
    let (status, summary, err) = finish(child);
    assert!(!status.success());
    assert!(err.contains("correction limit"), "{err}");
    assert_eq!(summary["stop_reason"], "correction_limit");
    assert!(docs.len() >= 4, "stopped by the first reply with AK.A2 = 6, the 4th");

    let sensor = Sensor::new();
    // A1's range is ±185 deg.
    let child =
        sim_krc(&sensor, &["--start-deg", "180,-90,90,0,0,0", "--cycle-ms", "20", "--duration-s", "5"]);
    let docs = serve(&sensor, |_, r| Some(sen("ImFree", [6.0, 0.0, 0.0, 0.0, 0.0, 0.0], r.ipoc)));
    let (status, summary, err) = finish(child);
    assert!(!status.success());
    assert!(err.contains("software limit switch A1"), "{err}");
    assert_eq!(summary["stop_reason"], "software_limit");
    assert!(!docs.is_empty());
}

/// Drives off: no documents for the off time; back on, RSI restarts where the robot
/// stands (the new start position) and AK counts from there.
#[test]
fn drives_off_silences_rsi_and_a_restart_starts_from_where_it_stands() {
    let sensor = Sensor::new();
    let child = sim_krc(
        &sensor,
        &[
            "--cycle-ms",
            "20",
            "--drives-off-at-s",
            "0.2",
            "--drives-on-after-s",
            "0.3",
            "--duration-s",
            "1.0",
            "--speed-deg-s",
            "100,100,100,100,100,100",
        ],
    );
    let mut docs = Vec::new();
    let mut wait = Duration::from_secs(20);
    while let Some(r) = sensor.recv(wait) {
        wait = Duration::from_millis(600);
        sensor.reply(&r, "ImFree", [2.0, 0.0, 0.0, 0.0, 0.0, 0.0], r.ipoc);
        docs.push(r);
    }
    let (status, summary, err) = finish(child);
    assert!(status.success(), "{err}");
    let gap = docs.windows(2).map(|w| (w[1].ipoc - w[0].ipoc, w[1].clone())).max_by_key(|(g, _)| *g).unwrap();
    assert_eq!(gap.0, 300 + 20, "IPOC runs on while the drives are off");
    let resumed = gap.1;
    // Stood at start + 2 when the drives went off; that is the new start.
    assert!((resumed.aipos[0] - 2.0).abs() < 1e-4);
    assert!((resumed.aspos[0] - 2.0).abs() < 1e-4, "AK is zero at the restart");
    assert!((docs.last().unwrap().aipos[0] - 4.0).abs() < 1e-4, "AK 2 again on the new start");
    assert_eq!(u(&summary, "rsi_starts"), 2);
    assert_eq!(u(&summary, "drives_off_cycles"), 15);
}

/// With `--late-limit-total` the same isolated late packets add up: the 5th in total
/// stops RSI although never two in a row were late.
#[test]
fn late_packets_in_total_can_end_rsi_too() {
    let sensor = Sensor::new();
    let child = sim_krc(
        &sensor,
        &["--max-late-packets", "5", "--late-limit-total", "--cycle-ms", "20", "--cycles", "100"],
    );
    let docs = serve(&sensor, |k, r| (k % 4 != 3).then(|| sen("ImFree", [0.0; 6], r.ipoc)));
    let (status, summary, err) = finish(child);
    assert!(!status.success());
    assert!(err.contains("RSI timeout: 5 late packets since RSI_ON"), "{err}");
    assert_eq!(u(&summary, "late_replies"), 5);
    assert!(docs.len() <= 20, "stopped by cycle 19 at the latest ({} documents)", docs.len());
}
