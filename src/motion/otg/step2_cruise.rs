//! Step 2 fast path (Berscheid & Kröger 2021, Sec. IV-B): the profiles of prescribed duration T
//! with a cruise at zero acceleration, parametrised by the cruise velocity u instead of by the
//! family polynomials of `step2`. Given the two halves' jerk directions, u fixes both halves —
//! (v0, a0) -> (u, 0) and (u, 0) -> (vf, af), each with a hold at the acceleration limit where
//! its peak would exceed it — and T fixes the cruise time, so the position condition is one
//! continuous function g(u) (C1 across the hold thresholds, where the four cruise families
//! of `step2` meet). A sign change of g is bracketed on a few samples and solved by regula
//! falsi (Anderson–Björck), then built and checked like every other candidate. Step 2 needs one valid
//! profile, not all of them; when no sign change is found the complete polynomial search of
//! `step2` decides, so this path can only make step 2 faster, never miss a profile it found.

use super::bracket::regula_falsi;
use super::position::{DofLimits, Phases, build_refined_into};
use super::profile::{Profile, State};
use super::step2::lasts;

/// Samples of g over the admissible cruise velocities (plus the hold thresholds).
const SAMPLES: usize = 2;

/// The two halves and the cruise for one (u, T): phases, the cruise's index and the total
/// duration of the halves.
#[derive(Clone, Copy)]
struct Halves {
    j: f64,
    a_max: f64,
    a0: f64,
    af: f64,
    v0: f64,
    vf: f64,
    s1: f64,
    s2: f64,
}

impl Halves {
    /// Phases of the profile with cruise velocity u and total duration `t_s` (the cruise
    /// takes the rest, possibly negative: then `build_fit` rejects the candidate).
    fn phases(&self, u: f64, t_s: f64) -> Phases {
        let (j1, j2) = (self.s1 * self.j, self.s2 * self.j);
        // Two divisions instead of eight.
        let (inv_j, inv_a) = (1.0 / self.j, 1.0 / self.a_max);
        let (inv_j1, inv_j2) = (self.s1 * inv_j, self.s2 * inv_j);
        let amax2 = self.a_max * self.a_max;
        let mut ph = [(0.0, 0.0); 7];
        // Half 1: peak x with x^2 = j1 (u - v0) + a0^2 / 2, or a hold at s1 a_max.
        let r1 = j1 * (u - self.v0) + 0.5 * self.a0 * self.a0;
        if r1 <= amax2 {
            let x = self.s1 * r1.max(0.0).sqrt();
            ph[0] = (j1, (x - self.a0) * inv_j1);
            ph[2] = (-j1, x * inv_j1);
        } else {
            let am = self.s1 * self.a_max;
            ph[0] = (j1, (am - self.a0) * inv_j1);
            ph[1] =
                (0.0, (u - self.v0 - (2.0 * am * am - self.a0 * self.a0) * 0.5 * inv_j1) * self.s1 * inv_a);
            ph[2] = (-j1, am * inv_j1);
        }
        // Half 2: peak y with y^2 = j2 (vf - u) + af^2 / 2, or a hold at s2 a_max.
        let r2 = j2 * (self.vf - u) + 0.5 * self.af * self.af;
        if r2 <= amax2 {
            let y = self.s2 * r2.max(0.0).sqrt();
            ph[4] = (j2, y * inv_j2);
            ph[6] = (-j2, (y - self.af) * inv_j2);
        } else {
            let am = self.s2 * self.a_max;
            ph[4] = (j2, am * inv_j2);
            ph[5] =
                (0.0, (self.vf - u - (2.0 * am * am - self.af * self.af) * 0.5 * inv_j2) * self.s2 * inv_a);
            ph[6] = (-j2, (am - self.af) * inv_j2);
        }
        let halves: f64 = ph.iter().map(|p| p.1).sum();
        ph[3] = (0.0, t_s - halves);
        (ph, 7)
    }

    /// g(u): final position error of the profile with cruise velocity u, and its cruise time.
    /// The phases of `phases` integrated in closed form, with the jerk's reciprocals taken
    /// once (`Speed`): g is evaluated ~6.5 times per step-2 call, the profile built once.
    /// Inlined into the scan and the regula falsi: a call cost ~15 instructions of ~130.
    #[inline(always)]
    fn g(&self, k: &Speed, u: f64, t_s: f64, dp: f64) -> (f64, f64) {
        let (g, cruise, _) = self.g_slope(k, u, t_s, dp);
        (g, cruise)
    }

    /// `g` with its derivative: (g(u), cruise time, g'(u)). Differentiating the closed form, a
    /// half's distance D1 has D1' = u t1' + x / 2j (t1' = 1 / (s1 x) is the change of its
    /// duration; x = a_max in a hold, which lengthens by du / a_max), likewise the second half,
    /// and the cruise u (T - t1 - t2) contributes T - t1 - t2 - u (t1' + t2'): so
    /// g'(u) = cruise + (|x| + |y|) / 2j, i.e. cruise + (tb + tc) / 2.
    #[inline(always)]
    fn g_slope(&self, k: &Speed, u: f64, t_s: f64, dp: f64) -> (f64, f64, f64) {
        let (j1, j2) = (self.s1 * self.j, self.s2 * self.j);
        let amax2 = self.a_max * self.a_max;
        // Half 1: jerk j1 for ta to the peak x, hold h at x, jerk -j1 for tb to (u, 0).
        // Without branches on whether a half holds (that changes along the search, and the
        // branch was mispredicted about once per call): the peak is sqrt(r) clamped to the
        // limit (sqrt(a_max^2) is a_max exactly), and the hold is the formula's positive part
        // (zero at the threshold, negative below it).
        let r1 = j1 * (u - self.v0) + 0.5 * self.a0 * self.a0;
        let x = self.s1 * r1.max(0.0).min(amax2).sqrt();
        let h = positive((u - self.v0 - k.dv_hold1) * k.inv_am1);
        let (ta, tb) = ((x - self.a0) * k.inv_j1, x * k.inv_j1);
        // Half 2 from (u, 0): jerk j2 for tc to the peak y, hold h2, jerk -j2 for td to af.
        let r2 = j2 * (self.vf - u) + 0.5 * self.af * self.af;
        let y = self.s2 * r2.max(0.0).min(amax2).sqrt();
        let h2 = positive((self.vf - u - k.dv_hold2) * k.inv_am2);
        let (tc, td) = (y * k.inv_j2, (y - self.af) * k.inv_j2);
        let cruise = t_s - (ta + h + tb + tc + h2 + td);
        let va = self.v0 + ta * (self.a0 + 0.5 * ta * j1);
        let vh = va + x * h;
        let vc = u + 0.5 * tc * tc * j2;
        let vh2 = vc + y * h2;
        let p = ta * (self.v0 + ta * (0.5 * self.a0 + ta * k.j1_6))
            + h * (va + 0.5 * h * x)
            + tb * (vh + tb * (0.5 * x - tb * k.j1_6))
            + u * cruise
            + tc * (u + tc * tc * k.j2_6)
            + h2 * (vc + 0.5 * h2 * y)
            + td * (vh2 + td * (0.5 * y - td * k.j2_6));
        (p - dp, cruise, cruise + 0.5 * (tb + tc))
    }

    /// `g` by integrating the phases the build uses (for long cruises, see `LONG_CRUISE`);
    /// negative durations are integrated as they are, which keeps g continuous where a
    /// candidate's cruise would be negative.
    fn g_integrated(&self, u: f64, t_s: f64, dp: f64) -> (f64, f64) {
        let (ph, n) = self.phases(u, t_s);
        let s = ph[..n].iter().fold(State::new(0.0, self.v0, self.a0), |s, &(j, t)| s.advance(j, t));
        (s.p - dp, ph[3].1)
    }

    /// The constants of `g` for these halves, from 1 / j_max and 1 / a_max.
    fn speed(&self, inv_j: f64, inv_a: f64) -> Speed {
        let (inv_j1, inv_j2) = (self.s1 * inv_j, self.s2 * inv_j);
        let (j1, j2) = (self.s1 * self.j, self.s2 * self.j);
        let two_amax2 = 2.0 * self.a_max * self.a_max;
        Speed {
            inv_j1,
            inv_j2,
            j1_6: j1 / 6.0,
            j2_6: j2 / 6.0,
            inv_am1: self.s1 * inv_a,
            inv_am2: self.s2 * inv_a,
            dv_hold1: 0.5 * (two_amax2 - self.a0 * self.a0) * inv_j1,
            dv_hold2: 0.5 * (two_amax2 - self.af * self.af) * inv_j2,
        }
    }
}

/// Above this T^2 a_max (m) a cruise shows the halves' rounding: the closed-form g idealises
/// the cruise as starting at exactly (u, 0), the built profile starts it with a residual
/// acceleration of ~1 ulp of a_max, which drifts by that times T^2 / 2 (1e-6 m after 2e4 s,
/// within `fit`'s rounding floor but 1e3 times what the integrated g reaches). So above it g
/// integrates the phases as the build does, and its root absorbs the drift. Below it the
/// drift stays under 1e-10 m.
const LONG_CRUISE: f64 = 1e5;

/// max(t, 0) as a select (no NaN handling needed: g is evaluated on finite u).
#[inline]
fn positive(t: f64) -> f64 {
    if t > 0.0 { t } else { 0.0 }
}

/// Per-call constants of `Halves::g`: reciprocals and the velocity changes of the jerk phases
/// around a hold at the acceleration limit.
struct Speed {
    inv_j1: f64,
    inv_j2: f64,
    j1_6: f64,
    j2_6: f64,
    inv_am1: f64,
    inv_am2: f64,
    dv_hold1: f64,
    dv_hold2: f64,
}

/// A valid profile of duration `t_s` with a cruise, halves in jerk directions `s1`, `s2`, or
/// None when no sign change of g was found (not a proof that none exists).
pub fn by_cruise_velocity(
    start: State,
    target: State,
    lim: &DofLimits,
    t_s: f64,
    s1: f64,
    s2: f64,
) -> Option<Profile> {
    let mut prof = Profile::EMPTY;
    by_cruise_velocity_into(start, target, lim, t_s, (s1, s2), &mut prof).then_some(prof)
}

/// `by_cruise_velocity` into `prof` (directions `(s1, s2)`); false when none was found.
pub fn by_cruise_velocity_into(
    start: State,
    target: State,
    lim: &DofLimits,
    t_s: f64,
    (s1, s2): (f64, f64),
    prof: &mut Profile,
) -> bool {
    let (v0, a0, vf, af) = (start.v, start.a, target.v, target.a);
    let dp = target.p - start.p;
    let jm = lim.j_max;
    let inv_j = 1.0 / jm;
    let h = Halves { j: jm, a_max: lim.a_max, a0, af, v0, vf, s1, s2 };
    // Admissible u: each half's first phase runs forwards (its peak on the far side of the
    // boundary acceleration), |u| <= v_max.
    let c1 = (s1 * a0).max(0.0).powi(2) - 0.5 * a0 * a0;
    let c2 = (s2 * af).max(0.0).powi(2) - 0.5 * af * af;
    // s1 (u - v0) >= c1 / jm and s2 (vf - u) >= c2 / jm.
    let (mut lo, mut hi) = (-lim.v_max, lim.v_max);
    let b1 = v0 + s1 * c1 * inv_j;
    if s1 > 0.0 {
        lo = lo.max(b1)
    } else {
        hi = hi.min(b1)
    }
    let b2 = vf - s2 * c2 * inv_j;
    if s2 > 0.0 {
        hi = hi.min(b2)
    } else {
        lo = lo.max(b2)
    }
    if lo > hi || !(lo.is_finite() && hi.is_finite()) {
        return false;
    }
    // Sample points: uniform, plus the hold thresholds (where g's second derivative jumps).
    let amax2 = lim.a_max * lim.a_max;
    let th1 = v0 + s1 * (amax2 - 0.5 * a0 * a0) * inv_j;
    let th2 = vf - s2 * (amax2 - 0.5 * af * af) * inv_j;
    let mut us = [0.0; SAMPLES + 3];
    let mut n = 0;
    for k in 0..=SAMPLES {
        us[n] = lo + (hi - lo) * k as f64 / SAMPLES as f64;
        n += 1;
    }
    // Inserted in order (the uniform samples are sorted already).
    for th in [th1, th2] {
        if th > lo && th < hi {
            let mut m = n;
            while us[m - 1] > th {
                us[m] = us[m - 1];
                m -= 1;
            }
            us[m] = th;
            n += 1;
        }
    }
    let us = &us[..n];
    let k = h.speed(inv_j, 1.0 / lim.a_max);
    let search = Search { start, target, lim, t_s, halves: &h };
    if t_s * t_s * lim.a_max > LONG_CRUISE {
        search.run(us, |u| h.g_integrated(u, t_s, dp), prof)
    } else {
        // Halves in opposite directions (accelerate, cruise, decelerate or the mirror): Newton
        // from the end where it converges monotonically, the scan below when it does not.
        if s1 != s2
            && let Some(found) =
                search.newton(if s1 > 0.0 { lo } else { hi }, lo, hi, |u| h.g_slope(&k, u, t_s, dp), prof)
        {
            return found;
        }
        search.run(us, |u| h.g(&k, u, t_s, dp), prof)
    }
}

/// The sign-change scan and root solve of `by_cruise_velocity_into`, for either g.
struct Search<'a> {
    start: State,
    target: State,
    lim: &'a DofLimits,
    t_s: f64,
    halves: &'a Halves,
}

impl Search<'_> {
    /// Newton on g from `u0` (`lo` or `hi`) for halves in opposite directions: whether a valid
    /// profile was found, or None when it does not apply or converge (the caller then scans as
    /// for every other pair).
    ///
    /// With s1 = +1, s2 = -1, both halves lengthen with u (t1' = 1/x, t2' = 1/y), so the cruise
    /// falls with u and g'' = -(t1' + t2') + (x' + y') / 2j = -(3/4) (1/x + 1/y) < 0 (x' = j / 2x
    /// below the hold threshold; in a hold x' = 0 and t1' = 1 / a_max): g is concave, and it rises
    /// wherever the cruise is non-negative (g' = cruise + (|x| + |y|) / 2j), which is an interval
    /// [lo, alpha]. From lo with g(lo) < 0, Newton's tangents lie above the concave g, so the
    /// iterates rise monotonically to the first root and stay below it — the root the scan's
    /// first sign change brackets (g < 0 before it). The mirror pair (s1 = -1, s2 = +1) has g
    /// convex and the cruise rising, and Newton from hi with g(hi) > 0 falls monotonically to
    /// the last root, the only one with a non-negative cruise (below it g' < 0, so the cruise is
    /// negative). Whatever else happens (wrong sign at the start, a non-positive slope, a step
    /// out of [lo, hi], no convergence in 12 steps, or a candidate that does not build) leaves
    /// it to the scan — except a start of the wrong sign by more than `margin`: then |g| >
    /// `margin` on the whole of the cruise's interval (g is monotone there). A valid profile
    /// needs a cruise of at least -1e-9 (1 + T) (`lasts`) and its final position within
    /// max(5e-9, the rounding floor 16 eps path) of the target, i.e. |g| below that plus
    /// |u| 1e-9 (1 + T) for a clamped cruise; a u with such a cruise outside the interval lies
    /// within a_max 1e-9 (1 + T) / 2 of its end (the cruise changes at rate 1/|x| + 1/|y| >=
    /// 2 / a_max), where |g'| <= a_max / j + 1 + T, so g there still exceeds `margin` less
    /// 1e-9 (1 + T) a_max (a_max / j + 1 + T). `margin` is 1e-6 of these scales, so no valid
    /// profile has these directions and the scan is skipped (Some(false)).
    fn newton(
        &self,
        u0: f64,
        lo: f64,
        hi: f64,
        g: impl Fn(f64) -> (f64, f64, f64),
        prof: &mut Profile,
    ) -> Option<bool> {
        let (t_s, lim) = (self.t_s, self.lim);
        let dp = self.target.p - self.start.p;
        let tol = 1e-12 * (dp.abs() + (lo.abs() + hi.abs()) * t_s);
        let (t1, p_scale) = (1.0 + t_s, self.start.p.abs() + self.target.p.abs());
        let margin = 1e-6
            * (t1 * lim.a_max * (lim.a_max / lim.j_max + t1)
                + 1.0
                + p_scale
                + t1 * (lim.v_max + lim.a_max * t1));
        let from_below = u0 == lo;
        let mut u = u0;
        for step in 0..12 {
            let (gu, _, slope) = g(u);
            if gu.abs() <= tol {
                return self.build_at(u, prof).then_some(true);
            }
            if step == 0 && (gu < 0.0) != from_below {
                return (gu.abs() > margin).then_some(false);
            }
            if slope.is_nan() || slope <= 0.0 {
                return None;
            }
            let next = u - gu / slope;
            if !(next >= lo && next <= hi) {
                return None;
            }
            u = next;
        }
        None
    }

    /// Builds the profile of cruise velocity `u` into `prof`: whether it reaches the target
    /// and its cruise lasts.
    #[inline(always)]
    fn build_at(&self, u: f64, prof: &mut Profile) -> bool {
        let (t_s, lim, h) = (self.t_s, self.lim, self.halves);
        let make = |u: f64, _: f64| h.phases(u, t_s);
        build_refined_into(self.start, self.target, lim, (u, 0.0, false), false, lim.v_max, &make, prof)
            && lasts(prof, t_s)
    }

    fn run(&self, us: &[f64], g: impl Fn(f64) -> (f64, f64), prof: &mut Profile) -> bool {
        let t_s = self.t_s;
        let dp = self.target.p - self.start.p;
        let (mut ua, (mut ga, mut ca)) = (us[0], g(us[0]));
        for &ub in &us[1..] {
            let (gb, cb) = g(ub);
            // A root with a cruise needs the cruise time non-negative at one end at least.
            if (ga <= 0.0) != (gb <= 0.0) && (ca >= 0.0 || cb >= 0.0) {
                let tol = 1e-12 * (dp.abs() + (ua.abs() + ub.abs()) * t_s);
                let u = regula_falsi(|u| g(u).0, ua, ub, ga, gb, tol);
                if self.build_at(u, prof) {
                    return true;
                }
            }
            (ua, ga, ca) = (ub, gb, cb);
        }
        false
    }
}
