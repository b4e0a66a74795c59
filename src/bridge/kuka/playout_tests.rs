use super::*;

const MS: u64 = 1_000_000;

/// A smooth "plan": q_j(t) = sin(ω_j t + j), with its exact derivatives.
fn plan(t_s: f64) -> ([f64; 6], [f64; 6], [f64; 6]) {
    let w = |j: usize| 2.0 + j as f64;
    (
        core::array::from_fn(|j| (w(j) * t_s + j as f64).sin()),
        core::array::from_fn(|j| w(j) * (w(j) * t_s + j as f64).cos()),
        core::array::from_fn(|j| -w(j) * w(j) * (w(j) * t_s + j as f64).sin()),
    )
}

fn sample(sequence: u64, time_ns: u64) -> Sample {
    let (q_rad, qd_rad_s, qdd_rad_s2) = plan(time_ns as f64 * 1e-9);
    Sample { sequence, time_ns, q_rad, qd_rad_s, qdd_rad_s2 }
}

/// A small deterministic generator (no dependency for a test's jitter).
fn lcg(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn the_quintic_hermite_reproduces_a_quintic_exactly() {
    let c = [0.3, -1.2, 2.5, 0.7, -3.1, 1.9];
    let p = |t: f64| c.iter().rev().fold(0.0, |acc, k| acc * t + k);
    let dp = |t: f64| (1..6).rev().fold(0.0, |acc, k| acc * t + k as f64 * c[k]);
    let ddp = |t: f64| (2..6).rev().fold(0.0, |acc, k| acc * t + (k * (k - 1)) as f64 * c[k]);
    let (t0, h) = (0.4, 0.25);
    let at = |t: f64| Sample {
        sequence: 0,
        time_ns: 0,
        q_rad: [p(t); 6],
        qd_rad_s: [dp(t); 6],
        qdd_rad_s2: [ddp(t); 6],
    };
    let (a, b) = (at(t0), at(t0 + h));
    for k in 0..=20 {
        let s = k as f64 / 20.0;
        let q = hermite5(&a, &b, s, h)[0];
        assert!((q - p(t0 + s * h)).abs() < 1e-12, "s = {s}: {q} vs {}", p(t0 + s * h));
    }
}

#[test]
fn playback_between_setpoints_is_the_plan_even_across_overrun_gaps() {
    let mut buf = SetpointBuffer::new(1.0);
    // Deadlines every 1 ms, with overruns of up to 10 ms (the daemon sends the state at
    // the next deadline it reaches).
    let mut d = 1_000u64;
    let mut seq = 0;
    let mut seed = 7;
    while d < 1_300 {
        seq += 1;
        buf.push(sample(seq, d * MS));
        d += if lcg(&mut seed) < 0.1 { 1 + (lcg(&mut seed) * 10.0) as u64 } else { 1 };
    }
    assert_eq!(buf.period_ns(), MS);
    let newest = *buf.newest().unwrap();
    let mut t = 1_000 * MS;
    while t <= newest.time_ns {
        let (s, q) = buf.at(t, 20 * MS).unwrap();
        let (want, _, _) = plan(t as f64 * 1e-9);
        for j in 0..6 {
            assert!((q[j] - want[j]).abs() < 1e-9, "t = {t} ns, joint {j}: {} vs {}", q[j], want[j]);
        }
        // Named: the newest setpoint at or before t.
        let named = (0..buf.len).rev().map(|i| buf.get(i)).find(|x| x.time_ns <= t).unwrap();
        assert_eq!(s, named.sequence);
        t += 137_000;
    }
}

#[test]
fn past_the_newest_it_extrapolates_one_period_then_holds_and_before_the_oldest_it_holds_that() {
    let mut buf = SetpointBuffer::new(1.0);
    assert_eq!(buf.at(5 * MS, 20 * MS), None);
    for k in 1..=10 {
        buf.push(sample(k, k * MS));
    }
    let one = buf.at(11 * MS, 20 * MS).unwrap();
    let (want, _, _) = plan(0.011);
    // Cubic extrapolation over 1 ms: error O(h⁴ q⁗) ≈ 1e-12·ω⁴.
    assert!((0..6).all(|j| (one.1[j] - want[j]).abs() < 1e-8), "{one:?}");
    assert_eq!(one.0, 10);
    assert_eq!(buf.at(30 * MS, 20 * MS), Some(one), "held after one period");
    let first = buf.at(0, 20 * MS).unwrap();
    assert_eq!(first, (1, sample(1, MS).q_rad));
    // A gap wider than the interpolation bound: the earlier one, extrapolated, then held.
    buf.push(sample(11, 60 * MS));
    assert_eq!(buf.at(30 * MS, 20 * MS), Some(one));
}

#[test]
fn a_restarted_daemon_begins_a_new_buffer_and_the_ring_keeps_the_newest() {
    let mut buf = SetpointBuffer::new(1.0);
    for k in 1..=(CAPACITY as u64 + 40) {
        buf.push(sample(k, k * MS));
    }
    assert_eq!(buf.len, CAPACITY);
    assert_eq!(buf.get(0).sequence, 41);
    buf.push(sample(1, 500 * MS));
    assert_eq!((buf.len, buf.period_ns()), (1, 0));
    assert_eq!(buf.at(600 * MS, 20 * MS).unwrap().0, 1);
}

#[test]
fn the_clock_ignores_datagram_jitter_and_advances_one_cycle_per_correction() {
    let (delay, cycle) = (8 * MS, 4 * MS);
    let mut p = Playout::new(delay);
    let mut seed = 3;
    let mut prev = None;
    for k in 0..5_000u64 {
        // Datagrams up to 1.5 ms late, on the KRC's 4 ms grid.
        let t_apply = 1_000 * MS + k * cycle + (lcg(&mut seed) * 1.5e6) as u64;
        let tau = p.tau(t_apply, cycle, true, None);
        if let Some(prev) = prev {
            assert_eq!(tau - prev, cycle, "cycle {k}: the robot's timing is the KRC's");
        }
        assert_eq!(p.rate(), 1.0);
        prev = Some(tau);
    }
}

#[test]
fn after_a_daemon_stall_the_clock_stands_then_catches_up_smoothly() {
    let (delay, cycle) = (8 * MS, 4 * MS);
    let mut p = Playout::new(delay);
    let (mut prev_tau, mut prev_rate) = (0u64, 1.0);
    let mut back_at = None;
    for k in 0..3_000u64 {
        let t_apply = 1_000 * MS + k * cycle;
        // The daemon's setpoints reach 1 ms before now, except during a 30 ms stall.
        let now = t_apply - cycle;
        let data_end = if (100..105).contains(&k) { 1_000 * MS + 99 * cycle - cycle } else { now } + MS;
        let tau = p.tau(t_apply, cycle, true, Some(data_end));
        assert!(tau <= data_end);
        if k > 0 {
            assert!(tau >= prev_tau, "never backwards");
            assert!((tau - prev_tau) as f64 <= cycle as f64 * (1.0 + MAX_WARP) + 1.0);
            assert!((p.rate() - prev_rate).abs() <= RATE_SLEW + 1e-12);
        }
        let behind = (t_apply - delay) as f64 - tau as f64;
        // Back to the edge of the dead band (it approaches it from outside).
        if k > 105 && back_at.is_none() && behind.abs() <= delay as f64 / 4.0 + 50e3 {
            back_at = Some(k);
        }
        (prev_tau, prev_rate) = (tau, p.rate());
    }
    let back_at = back_at.expect("back within the dead band");
    // About 15 ms behind, caught up at ≤ 1 % after a 100-cycle ramp: ~2 s.
    assert!(back_at < 105 + 1_000, "back after {} cycles", back_at - 105);
    // Datagrams every 4 ms, but the KRC's clock says 2 ms each (as if every other cycle went
    // unanswered): τ falls behind, but never by more than MAX_LAG_NS.
    for k in 0..2_000u64 {
        let t_apply = 20_000 * MS + k * cycle;
        let tau = p.tau(t_apply, cycle / 2, true, None);
        assert!(t_apply - delay - tau <= MAX_LAG_NS, "{} ms behind", (t_apply - delay - tau) / MS);
    }
    // Not following: `delay` behind outright.
    let t = 2_000 * MS;
    assert_eq!(p.tau(t, cycle, false, None), t - delay);
}

#[test]
fn without_a_delay_tau_is_the_time_the_correction_applies() {
    let mut p = Playout::new(0);
    for k in 0..10u64 {
        let t = 1_000 * MS + k * 7 * MS;
        assert_eq!(p.tau(t, 4 * MS, k > 0, Some(t - 3 * MS)), t);
    }
}
