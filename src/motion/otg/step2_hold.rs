//! Step 2 last resort: profiles of duration T with zero-jerk phases at accelerations that are
//! not limits. Some durations above a DOF's minimum, outside every blocked interval, are
//! reachable only this way (an LP over piecewise-constant jerk finds them; no profile with
//! holds only at ±a_max or a cruise only at a = 0 has them — `benches/RESULTS-otg.md`). Six
//! templates, each with the hold acceleration a1 as the one unknown (s = ±1 either way):
//!
//! - `EndHold`: jerk s j to a1, hold h1 at a1, jerk -s j to af, hold h2 at af;
//! - `StartHold`: hold h0 at a0, jerk s j to a1, hold h1 at a1, jerk -s j to af;
//! - `PeakHold`: jerk s j to x, jerk -s j to a1, hold h at a1, jerk s j to af;
//! - `HoldPeak`: jerk s j to a1, hold h at a1, jerk -s j to x, jerk s j to af;
//! - `PeakHoldOn`: jerk s j to x, jerk -s j to a1, hold h at a1, jerk -s j on to af;
//! - `HoldOnPeak`: jerk s j to a1, hold h at a1, jerk s j on to x, jerk -s j to af.
//!
//! For a given a1 the duration and the final velocity fix the rest: the two holds of the first
//! two templates are linear in them (a 2x2 system); in the others the hold follows from the
//! duration and the peak x from the velocity (a quadratic with one root on the side its jerk
//! phases need). The final position error is then a function g(a1), bracketed on samples and
//! solved by regula falsi; the candidate is built and checked like every other. The last four
//! are the shapes Ruckig's step 2 returned for DOFs the first two missed
//! (`benches/reference/ruckig_durations.py`).

use super::bracket::regula_falsi;
use super::position::{DofLimits, Phases, build_refined};
use super::profile::{Profile, State};
use super::step2::lasts;

/// Samples of g over the admissible hold accelerations (32: a still-failing case costs ~28 µs;
/// 64 found a few more profiles per million cases for ~41 µs).
const SAMPLES: usize = 32;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Template {
    EndHold,
    StartHold,
    PeakHold,
    HoldPeak,
    PeakHoldOn,
    HoldOnPeak,
}

#[derive(Clone, Copy)]
struct Holds {
    template: Template,
    j: f64,
    start: State,
    vf: f64,
    af: f64,
    t_s: f64,
}

impl Holds {
    /// Phases for the hold acceleration a1 (durations possibly negative: `build_fit` rejects
    /// those; NaN where the template has no profile for this a1).
    fn phases(&self, a1: f64) -> Phases {
        let (a0, af, j, t_s) = (self.start.a, self.af, self.j, self.t_s);
        let dv = self.vf - self.start.v;
        let mut ph = [(0.0, 0.0); 7];
        match self.template {
            Template::EndHold | Template::StartHold => {
                let (t_up, t_down) = ((a1 - a0) / j, (a1 - af) / j);
                // Velocity gained in the two jerk phases.
                let dv_jerk = (a1 * a1 - a0 * a0) / (2.0 * j) + (a1 * a1 - af * af) / (2.0 * j);
                let rest_t = t_s - t_up - t_down;
                let rest_v = dv - dv_jerk;
                // h_other + h1 = rest_t, a_other h_other + a1 h1 = rest_v.
                let a_other = if self.template == Template::EndHold { af } else { a0 };
                let h1 = (rest_v - a_other * rest_t) / (a1 - a_other);
                let h_other = rest_t - h1;
                if self.template == Template::EndHold {
                    ph[..4].copy_from_slice(&[(j, t_up), (0.0, h1), (-j, t_down), (0.0, h_other)]);
                } else {
                    ph[..4].copy_from_slice(&[(0.0, h_other), (j, t_up), (0.0, h1), (-j, t_down)]);
                }
            }
            Template::PeakHold => {
                // 2x^2 - 4 a1 x + c = 0 from the final velocity, with the hold from T.
                let c = -a0 * a0 + 2.0 * a1 * a1 + af * af + 2.0 * j * a1 * t_s + 2.0 * a1 * a0
                    - 2.0 * a1 * af
                    - 2.0 * j * dv;
                let x = a1 + j.signum() * (a1 * a1 - 0.5 * c).sqrt();
                let h = t_s - (2.0 * x - a0 - 2.0 * a1 + af) / j;
                ph[..4].copy_from_slice(&[
                    (j, (x - a0) / j),
                    (-j, (x - a1) / j),
                    (0.0, h),
                    (j, (af - a1) / j),
                ]);
            }
            Template::HoldPeak => {
                // 2x^2 - 4 a1 x - d = 0 from the final velocity, with the hold from T.
                let d = -2.0 * a1 * a1 - a0 * a0 + af * af + 2.0 * j * a1 * t_s + 2.0 * a1 * a0
                    - 2.0 * a1 * af
                    - 2.0 * j * dv;
                let x = a1 - j.signum() * (a1 * a1 + 0.5 * d).sqrt();
                let h = t_s - (2.0 * a1 - a0 + af - 2.0 * x) / j;
                ph[..4].copy_from_slice(&[
                    (j, (a1 - a0) / j),
                    (0.0, h),
                    (-j, (a1 - x) / j),
                    (j, (af - x) / j),
                ]);
            }
            Template::PeakHoldOn | Template::HoldOnPeak => {
                // Both: 2x^2 - 4 a1 x + e = 0 from the final velocity, the hold from T.
                let e =
                    -a0 * a0 - af * af + 2.0 * j * a1 * t_s + 2.0 * a1 * a0 + 2.0 * a1 * af - 2.0 * j * dv;
                let x = a1 + j.signum() * (a1 * a1 - 0.5 * e).sqrt();
                let h = t_s - (2.0 * x - a0 - af) / j;
                if self.template == Template::PeakHoldOn {
                    ph[..4].copy_from_slice(&[
                        (j, (x - a0) / j),
                        (-j, (x - a1) / j),
                        (0.0, h),
                        (-j, (a1 - af) / j),
                    ]);
                } else {
                    ph[..4].copy_from_slice(&[
                        (j, (a1 - a0) / j),
                        (0.0, h),
                        (j, (x - a1) / j),
                        (-j, (x - af) / j),
                    ]);
                }
            }
        }
        (ph, 4)
    }

    /// Final position relative to the start, and the shortest hold (negative: no profile).
    fn g(&self, a1: f64) -> (f64, f64) {
        let (ph, n) = self.phases(a1);
        let s =
            ph[..n].iter().fold(State::new(0.0, self.start.v, self.start.a), |s, &(j, t)| s.advance(j, t));
        let holds = ph[..n].iter().filter(|p| p.0 == 0.0).map(|p| p.1).fold(f64::INFINITY, f64::min);
        (s.p, holds)
    }
}

/// A valid profile of duration `t_s` from one of the templates, or None.
pub fn with_free_holds(start: State, target: State, lim: &DofLimits, t_s: f64) -> Option<Profile> {
    let dp = target.p - start.p;
    let (a0, af, am) = (start.a, target.a, lim.a_max);
    let templates = [
        Template::EndHold,
        Template::StartHold,
        Template::PeakHold,
        Template::HoldPeak,
        Template::PeakHoldOn,
        Template::HoldOnPeak,
    ];
    for template in templates {
        for s in [1.0, -1.0] {
            let h = Holds { template, j: s * lim.j_max, start, vf: target.v, af, t_s };
            // Where the jerk phases that a1 bounds run forwards, |a1| <= a_max.
            let (lo, hi) = match (template, s > 0.0) {
                // s (a1 - a0) >= 0 and s (a1 - af) >= 0.
                (Template::EndHold | Template::StartHold, true) => (a0.max(af), am),
                (Template::EndHold | Template::StartHold, false) => (-am, a0.min(af)),
                // s (af - a1) >= 0.
                (Template::PeakHold, true) => (-am, af),
                (Template::PeakHold, false) => (af, am),
                // s (a1 - a0) >= 0.
                (Template::HoldPeak | Template::HoldOnPeak, true) => (a0, am),
                (Template::HoldPeak | Template::HoldOnPeak, false) => (-am, a0),
                // s (a1 - af) >= 0.
                (Template::PeakHoldOn, true) => (af, am),
                (Template::PeakHoldOn, false) => (-am, af),
            };
            if lo >= hi {
                continue;
            }
            let make = |a1: f64, _: f64| h.phases(a1);
            let at = |k: usize| lo + (hi - lo) * k as f64 / SAMPLES as f64;
            let (mut xa, (mut ga, mut ha)) = (at(0), h.g(at(0)));
            ga -= dp;
            for k in 1..=SAMPLES {
                let xb = at(k);
                let (gb, hb) = h.g(xb);
                let gb = gb - dp;
                if ga.is_finite() && gb.is_finite() && (ga <= 0.0) != (gb <= 0.0) && (ha >= 0.0 || hb >= 0.0)
                {
                    let tol = 1e-13 * (dp.abs() + start.v.abs() * t_s + 1e-300);
                    let x = regula_falsi(|a1| h.g(a1).0 - dp, xa, xb, ga, gb, tol);
                    if let Some(p) = build_refined(start, target, lim, x, 0.0, false, false, lim.a_max, &make)
                        && lasts(&p, t_s)
                    {
                        return Some(p);
                    }
                }
                (xa, ga, ha) = (xb, gb, hb);
            }
        }
    }
    None
}
