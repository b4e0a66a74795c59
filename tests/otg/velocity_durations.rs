//! Velocity interface (issue 15): every DOF's set of reachable durations is complete, so time
//! synchronisation takes the earliest duration every DOF can reach. The reference is a fine
//! scan with an independent test of reachability: a duration T is reachable iff
//! T ≥ |af - a0|/j_max and Δv = vf - v0 lies between the areas under the pointwise-smallest
//! and pointwise-largest admissible accelerations, max(-a_max, a0 - j t, af - j (T - t)) and
//! min(a_max, a0 + j t, af + j (T - t)) (every admissible a(t) lies between them, and both
//! are admissible), integrated numerically here.

use crate::common::{Rng, check, random_input};
use orbitrig::motion::otg::position::DofLimits;
use orbitrig::motion::otg::velocity::{duration_set, solve, time_optimal};
use orbitrig::motion::otg::{InputParameter, Interface, State, calculate};
use orbitrig::plan::par::{default_threads, map_dynamic};

/// The issue's case: Ruckig 0.19.4 (PyPI) synchronises both DOFs to 0.8 s, the second DOF's
/// minimal duration; DOF 0 reaches 0.8 s by holding a free acceleration (0.8558 s before).
#[test]
fn issue_example_takes_ruckigs_duration() {
    let inp = InputParameter::<2> {
        current_velocity: [-1.642744397934748, 0.0],
        current_acceleration: [-3.66218942741413, 0.0],
        target_velocity: [3.660043241735943, 0.16],
        target_acceleration: [4.618326768555123, 0.0],
        max_velocity: [4.128660299658568, 1.0],
        max_acceleration: [8.908516485030136, 1.0],
        max_jerk: [64.26386810572, 1.0],
        interface: Interface::Velocity,
        ..Default::default()
    };
    let t = calculate(&inp).expect("ok");
    assert!(t.synchronized);
    assert!((t.duration() - 0.8).abs() < 1e-9, "{}", t.duration());
    check(&inp, &t).expect("valid");
}

/// (lowest, highest) velocity gain in exactly `t`, by the midpoint rule over the envelopes;
/// None below |af - a0|/j.
fn gains(a0: f64, af: f64, lim: &DofLimits, t: f64) -> Option<(f64, f64)> {
    let (am, j) = (lim.a_max, lim.j_max);
    if t < (af - a0).abs() / j {
        return None;
    }
    let m = 4000;
    let h = t / m as f64;
    let (mut lo, mut hi) = (0.0, 0.0);
    for k in 0..m {
        let s = (k as f64 + 0.5) * h;
        hi += am.min(a0 + j * s).min(af + j * (t - s)) * h;
        lo += (-am).max(a0 - j * s).max(af - j * (t - s)) * h;
    }
    Some((lo, hi))
}

/// Reachability of `t` by the scan: Some(true) clearly reachable, Some(false) clearly not,
/// None within the scan's resolution of a boundary.
fn scan(start: State, target: State, lim: &DofLimits, t: f64) -> Option<bool> {
    let dv = target.v - start.v;
    let margin = 1e-6 * (1.0 + dv.abs() + lim.a_max * t);
    let t_a = (target.a - start.a).abs() / lim.j_max;
    if t < t_a - 1e-9 * (1.0 + t) {
        return Some(false);
    }
    let (lo, hi) = gains(start.a, target.a, lim, t.max(t_a))?;
    if dv > lo + margin && dv < hi - margin && t > t_a + 1e-9 * (1.0 + t) {
        Some(true)
    } else if dv < lo - margin || dv > hi + margin {
        Some(false)
    } else {
        None
    }
}

fn dof<const N: usize>(inp: &InputParameter<N>, i: usize) -> (State, State, DofLimits) {
    (
        State::new(0.0, inp.current_velocity[i], inp.current_acceleration[i]),
        State::new(0.0, inp.target_velocity[i], inp.target_acceleration[i]),
        DofLimits { v_max: inp.max_velocity[i], a_max: inp.max_acceleration[i], j_max: inp.max_jerk[i] },
    )
}

/// Every duration on a fine grid that the scan finds reachable is in the DOF's set and has a
/// profile of exactly that duration reaching the target; every one it finds unreachable is
/// not in the set.
#[test]
fn duration_set_matches_an_exhaustive_scan() {
    let n = crate::cases(3_000);
    let mut rng = Rng(41);
    let inputs: Vec<_> =
        (0..n).map(|k| random_input::<1>(&mut rng, k % 4 == 3, Interface::Velocity)).collect();
    // Per case, on every core (the cases drawn above in order, so they are the same as a
    // sequential loop's): (durations checked, whether the DOF has a blocked interval).
    let results = map_dynamic(n, default_threads(), |k| {
        let (start, target, lim) = dof(&inputs[k], 0);
        let t_min = time_optimal(start, target, &lim).expect("profile").duration_s();
        let set = duration_set(start, target, &lim, t_min);
        let t_hi = 3.0 * t_min + 4.0 * lim.a_max / lim.j_max;
        let (mut was_reachable, mut gap, mut checked) = (true, false, 0usize);
        for g in 0..=600 {
            let t = t_hi * g as f64 / 600.0;
            let Some(reach) = scan(start, target, &lim, t) else { continue };
            checked += 1;
            let ctx =
                || format!("case {k}, T = {t}: set {set:?}, t_min {t_min}\n{start:?} -> {target:?} {lim:?}");
            assert_eq!(set.contains(t), reach, "{}", ctx());
            if reach {
                let p = solve(start, target, &lim, t).unwrap_or_else(|| panic!("no profile: {}", ctx()));
                let (e, (_, a_peak)) = (p.end(), p.peak_va());
                assert!((p.duration_s() - t).abs() <= 1e-9 * (1.0 + t), "{}: {}", ctx(), p.duration_s());
                assert!((e.v - target.v).abs() <= 1e-8 * (1.0 + target.v.abs()), "{}: {e:?}", ctx());
                assert!((e.a - target.a).abs() <= 1e-10 * (1.0 + lim.a_max), "{}: {e:?}", ctx());
                assert!(a_peak <= lim.a_max * (1.0 + 1e-12), "{}: {a_peak}", ctx());
                assert!(p.phases().iter().all(|ph| ph.jerk.abs() <= lim.j_max && ph.duration_s >= 0.0));
                gap |= t > t_min && !was_reachable;
            } else {
                assert!(solve(start, target, &lim, t).is_none(), "{}", ctx());
            }
            was_reachable = reach || t < t_min;
        }
        (checked, gap)
    });
    let checked: usize = results.iter().map(|r| r.0).sum();
    let gaps = results.iter().filter(|r| r.1).count();
    eprintln!("{checked} durations checked, {gaps} of {n} DOFs with a blocked interval");
    // The comparison says something about the blocked interval only if cases with one occur.
    assert!(gaps * 100 >= n, "{gaps} of {n} DOFs with a blocked interval");
}

/// 6-DOF velocity-interface cases with target accelerations: valid, and no duration before
/// the synchronised one is clearly reachable by every DOF.
#[test]
fn synchronised_duration_is_the_earliest_all_dofs_reach() {
    let n = crate::cases(1_000);
    let mut rng = Rng(42);
    for k in 0..n {
        let inp = random_input::<6>(&mut rng, false, Interface::Velocity);
        let traj = calculate(&inp).unwrap_or_else(|e| panic!("case {k}: {e}"));
        check(&inp, &traj).unwrap_or_else(|e| panic!("case {k}: {e}\n{inp:?}"));
        assert!(traj.synchronized, "case {k}: unsynchronised\n{inp:?}");
        let dofs: Vec<_> = (0..6).map(|i| dof(&inp, i)).collect();
        let t_lo = dofs
            .iter()
            .map(|(s, t, l)| time_optimal(*s, *t, l).expect("profile").duration_s())
            .fold(0.0, f64::max);
        for g in 0..200 {
            let t = t_lo + (traj.duration() - t_lo) * g as f64 / 200.0;
            if t >= traj.duration() * (1.0 - 1e-6) {
                break;
            }
            let all = dofs.iter().all(|(s, tg, l)| scan(*s, *tg, l, t) == Some(true));
            assert!(!all, "case {k}: every DOF reaches {t} < {}\n{inp:?}", traj.duration());
        }
    }
}
