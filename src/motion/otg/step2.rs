//! Position interface of one DOF, Step 2 (Berscheid & Kröger 2021, Sec. IV-B): a profile of
//! exactly duration T. With T fixed one more condition holds, so the families that remain
//! isolated are (i) the profiles with a cruise at a = 0 and free cruise velocity v_c (UDDU or
//! UDUD depending on the two halves' directions, each half with or without a hold at the
//! acceleration limit) and (ii) the UDUD profiles without cruise (no hold, or a hold in the
//! first or the last acceleration phase). Each family is one polynomial in one unknown
//! (`polys::cruise`, `polys::udud`), solved in closed form by `roots_in` and then checked by
//! integration (`position::build_refined`).

use super::polys::{cruise, udud};
use super::position::{DofLimits, Phases, build_refined, peak_range};
use super::profile::{Profile, State};
use super::roots::{MAX_ROOTS, Solver, roots_in};
use super::step2_cruise::by_cruise_velocity_into;
use super::step2_hold::with_free_holds;

/// A valid profile of one DOF with duration `t_s` (None when no family has one): the cruise
/// profiles by their cruise velocity first (`step2_cruise`, the common case), then every
/// family by its polynomial, and last the profiles with holds at free accelerations
/// (`step2_hold`) for the durations no family reaches.
pub fn fixed_duration(start: State, target: State, lim: &DofLimits, t_s: f64) -> Option<Profile> {
    let mut prof = Profile::EMPTY;
    fixed_duration_into(start, target, lim, t_s, &mut prof).then_some(prof)
}

/// `fixed_duration` into `prof` (written in place on the common path); false when no family
/// has a profile.
pub fn fixed_duration_into(
    start: State,
    target: State,
    lim: &DofLimits,
    t_s: f64,
    prof: &mut Profile,
) -> bool {
    if !(t_s.is_finite() && t_s >= 0.0) {
        return false;
    }
    if direction_order(start, target, lim, t_s)
        .into_iter()
        .any(|dirs| by_cruise_velocity_into(start, target, lim, t_s, dirs, prof))
    {
        return true;
    }
    match fixed_duration_with(start, target, lim, t_s, roots_in)
        .or_else(|| with_free_holds(start, target, lim, t_s))
    {
        Some(p) => {
            *prof = p;
            true
        }
        None => false,
    }
}

/// Whether a step-2 candidate takes the prescribed duration `t_s` (to 1e-9 relative).
pub(super) fn lasts(p: &Profile, t_s: f64) -> bool {
    (p.duration_s() - t_s).abs() <= 1e-9 * (1.0 + t_s)
}

/// The halves' jerk directions in order of likelihood: towards the mean velocity dp / T from
/// the start's and to the target's "velocity once a = 0" (a search order only; every
/// combination is tried).
fn direction_order(start: State, target: State, lim: &DofLimits, t_s: f64) -> [(f64, f64); 4] {
    let (v0, a0, vf, af) = (start.v, start.a, target.v, target.a);
    let v_mean = (target.p - start.p) / t_s.max(f64::MIN_POSITIVE);
    let g1 = if v_mean >= v0 + a0 * a0.abs() / (2.0 * lim.j_max) { 1.0 } else { -1.0 };
    let g2 = if vf - af * af.abs() / (2.0 * lim.j_max) >= v_mean { 1.0 } else { -1.0 };
    [(g1, g2), (g1, -g2), (-g1, g2), (-g1, -g2)]
}

/// `fixed_duration` with the polynomial solver `roots_in`.
pub fn fixed_duration_with(
    start: State,
    target: State,
    lim: &DofLimits,
    t_s: f64,
    roots_in: Solver,
) -> Option<Profile> {
    if !(t_s.is_finite() && t_s >= 0.0) {
        return None;
    }
    let (v0, a0) = (start.v, start.a);
    let (dp, vf, af) = (target.p - start.p, target.v, target.a);
    let amax = lim.a_max;
    let (alo, ahi) = (-amax * (1.0 + 1e-9), amax * (1.0 + 1e-9));
    let mut roots = [0.0; MAX_ROOTS];
    // Every family: phases as a function of its unknown x (the others eliminated), built and,
    // if needed, Newton-polished on x with the duration kept.
    let attempt = |x: f64, make: &dyn Fn(f64, f64) -> Phases| {
        build_refined(start, target, lim, x, 0.0, false, false, amax, make).filter(|p| lasts(p, t_s))
    };
    // Families with a free cruise velocity are polished in v_c rather than in a peak
    // acceleration: for long T the position depends on v_c T, and a peak x enters through
    // x^2 T / j, which f64 cannot resolve to 1e-8 when T is ~1e5 s.
    let attempt_vc = |u: f64, make: &dyn Fn(f64, f64) -> Phases| {
        build_refined(start, target, lim, u, 0.0, false, false, lim.v_max, make).filter(|p| lasts(p, t_s))
    };
    let peak = |sign: f64, sq: f64| sign * sq.max(0.0).sqrt();
    let hold_max = (2.0 * lim.v_max / amax).min(t_s) * (1.0 + 1e-9);
    for (s1, s2) in direction_order(start, target, lim, t_s) {
        {
            let (j1, j2) = (s1 * lim.j_max, s2 * lim.j_max);
            let (am1, am2) = (s1 * amax, s2 * amax);
            // Fill in the cruise duration (phase k) from T.
            let with_t4 = |mut ph: [(f64, f64); 7], n: usize, k: usize| -> Phases {
                ph[k].1 = t_s - ph[..n].iter().map(|p| p.1).sum::<f64>();
                (ph, n)
            };
            // Both halves hold at the acceleration limit: x = h1.
            let c = cruise::poly_s2_cr_hh(v0, a0, dp, vf, af, j1, j2, t_s, am1, am2);
            let n = roots_in(&c, -1e-9 * hold_max, hold_max, &mut roots);
            for &x in &roots[..n] {
                let make = |x: f64, _: f64| {
                    let h2 = (0.5 * af * af * j1 - am2 * am2 * j1
                        + j1 * j2 * (-am1 * x - v0 + vf)
                        + 0.5 * j2 * (a0 * a0 - 2.0 * am1 * am1))
                        / (am2 * j1 * j2);
                    let ph = [
                        (j1, (am1 - a0) / j1),
                        (0.0, x),
                        (-j1, am1 / j1),
                        (0.0, 0.0),
                        (j2, am2 / j2),
                        (0.0, h2),
                        (-j2, (am2 - af) / j2),
                    ];
                    with_t4(ph, 7, 3)
                };
                if let Some(p) = attempt(x, &make) {
                    return Some(p);
                }
            }
            // First half holds, second does not: x = peak of the second half.
            let c = cruise::poly_s2_cr_hn(v0, a0, dp, vf, af, j1, j2, t_s, am1);
            // x: peak of the second half, reached from a = 0 in direction s2 and left towards af.
            let (lo, hi) = peak_range(s2, 0.0f64.max(s2 * af) * s2, amax);
            let n = roots_in(&c, lo, hi, &mut roots);
            for &x in &roots[..n] {
                let u = vf - (2.0 * x * x - af * af) / (2.0 * j2);
                let sx = if x < 0.0 { -1.0 } else { 1.0 };
                let make = |u: f64, _: f64| {
                    let h1 = (u - v0 - (2.0 * am1 * am1 - a0 * a0) / (2.0 * j1)) / am1;
                    let x = peak(sx, (2.0 * j2 * (vf - u) + af * af) / 2.0);
                    let ph = [
                        (j1, (am1 - a0) / j1),
                        (0.0, h1),
                        (-j1, am1 / j1),
                        (0.0, 0.0),
                        (j2, x / j2),
                        (-j2, (x - af) / j2),
                        (0.0, 0.0),
                    ];
                    with_t4(ph, 6, 3)
                };
                if let Some(p) = attempt_vc(u, &make) {
                    return Some(p);
                }
            }
            // Second half holds, first does not: x = peak of the first half.
            let c = cruise::poly_s2_cr_nh(v0, a0, dp, vf, af, j1, j2, t_s, am2);
            // x: peak of the first half, reached from a0 in direction s1 and left towards 0.
            let (lo, hi) = peak_range(s1, 0.0f64.max(s1 * a0) * s1, amax);
            let n = roots_in(&c, lo, hi, &mut roots);
            for &x in &roots[..n] {
                let u = v0 + (2.0 * x * x - a0 * a0) / (2.0 * j1);
                let sx = if x < 0.0 { -1.0 } else { 1.0 };
                let make = |u: f64, _: f64| {
                    let x = peak(sx, (2.0 * j1 * (u - v0) + a0 * a0) / 2.0);
                    let h2 = (vf - u - (2.0 * am2 * am2 - af * af) / (2.0 * j2)) / am2;
                    let ph = [
                        (j1, (x - a0) / j1),
                        (-j1, x / j1),
                        (0.0, 0.0),
                        (j2, am2 / j2),
                        (0.0, h2),
                        (-j2, (am2 - af) / j2),
                        (0.0, 0.0),
                    ];
                    with_t4(ph, 6, 2)
                };
                if let Some(p) = attempt_vc(u, &make) {
                    return Some(p);
                }
            }
            // Neither half holds: x, y = peaks of the two halves (degree 6); y follows x on
            // the velocity condition, both signs tried (the remainder's sign first).
            let c = cruise::poly_s2_cr_nn(v0, a0, dp, vf, af, j1, j2, t_s);
            let (lo, hi) = peak_range(s1, 0.0f64.max(s1 * a0) * s1, amax);
            let n = roots_in(&c, lo, hi, &mut roots);
            for &x in &roots[..n] {
                let (pp, qq) = cruise::rem_s2_cr_nn(v0, a0, dp, vf, af, j1, j2, t_s, x);
                let y_lin = -pp / qq;
                let u = v0 + (2.0 * x * x - a0 * a0) / (2.0 * j1);
                let sx = if x < 0.0 { -1.0 } else { 1.0 };
                for sy in if y_lin < 0.0 { [-1.0, 1.0] } else { [1.0, -1.0] } {
                    let make = |u: f64, _: f64| {
                        let x = peak(sx, (2.0 * j1 * (u - v0) + a0 * a0) / 2.0);
                        let y = peak(sy, (2.0 * j2 * (vf - u) + af * af) / 2.0);
                        let ph = [
                            (j1, (x - a0) / j1),
                            (-j1, x / j1),
                            (0.0, 0.0),
                            (j2, y / j2),
                            (-j2, (y - af) / j2),
                            (0.0, 0.0),
                            (0.0, 0.0),
                        ];
                        with_t4(ph, 5, 2)
                    };
                    if let Some(p) = attempt_vc(u, &make) {
                        return Some(p);
                    }
                }
            }
        }
    }
    for dir in [1.0, -1.0] {
        let j = dir * lim.j_max;
        let am = dir * amax;
        // UDUD without holds: x = a1, y = a3, a5 = c - x + y from T. The final velocity
        // v0 + (2x^2 - 2y^2 + 2 a5^2 - a0^2 - af^2) / (2j) is linear in y (its y^2 terms
        // cancel), so y comes from it directly: the generated remainder of the position
        // condition by it has no y term and cannot give y.
        let c = udud::poly_s2_udud_none(v0, a0, dp, vf, af, j, t_s);
        let (lo, hi) = peak_range(dir, a0, amax);
        let n = roots_in(&c, lo, hi, &mut roots);
        for &x in &roots[..n] {
            let make = |x: f64, _: f64| {
                let d = 0.5 * (a0 + af + j * t_s) - x;
                let y = (2.0 * j * (vf - v0) + a0 * a0 + af * af - 2.0 * x * x - 2.0 * d * d) / (4.0 * d);
                let a5 = d + y;
                let mut ph = [(0.0, 0.0); 7];
                ph[..4].copy_from_slice(&[
                    (j, (x - a0) / j),
                    (-j, (x - y) / j),
                    (j, (a5 - y) / j),
                    (-j, (a5 - af) / j),
                ]);
                (ph, 4)
            };
            if let Some(p) = attempt(x, &make) {
                return Some(p);
            }
        }
        // UDUD with a hold in the first acceleration phase: x = a3, y = a5.
        let c = udud::poly_s2_udud_acc0(v0, a0, dp, vf, af, j, t_s, am);
        let n = roots_in(&c, alo, ahi, &mut roots);
        for &x in &roots[..n] {
            let make = |x: f64, _: f64| {
                let (pp, qq) = udud::rem_s2_udud_acc0(v0, a0, dp, vf, af, j, t_s, am, x);
                let y = -pp / qq;
                let h1 = (a0 + af - 2.0 * am + j * t_s + 2.0 * x - 2.0 * y) / j;
                let mut ph = [(0.0, 0.0); 7];
                ph[..5].copy_from_slice(&[
                    (j, (am - a0) / j),
                    (0.0, h1),
                    (-j, (am - x) / j),
                    (j, (y - x) / j),
                    (-j, (y - af) / j),
                ]);
                (ph, 5)
            };
            if let Some(p) = attempt(x, &make) {
                return Some(p);
            }
        }
        // UDUD with a hold in the last acceleration phase: x = a3, y = a1.
        let c = udud::poly_s2_udud_acc1(v0, a0, dp, vf, af, j, t_s, am);
        let n = roots_in(&c, alo, ahi, &mut roots);
        for &x in &roots[..n] {
            let make = |x: f64, _: f64| {
                let (pp, qq) = udud::rem_s2_udud_acc1(v0, a0, dp, vf, af, j, t_s, am, x);
                let y = -pp / qq;
                let h2 = (a0 + af - 2.0 * am + j * t_s + 2.0 * x - 2.0 * y) / j;
                let mut ph = [(0.0, 0.0); 7];
                ph[..5].copy_from_slice(&[
                    (j, (y - a0) / j),
                    (-j, (y - x) / j),
                    (j, (am - x) / j),
                    (0.0, h2),
                    (-j, (am - af) / j),
                ]);
                (ph, 5)
            };
            if let Some(p) = attempt(x, &make) {
                return Some(p);
            }
        }
    }
    None
}
