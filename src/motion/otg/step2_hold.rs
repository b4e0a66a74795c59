//! Step 2 last resort: profiles of duration T with zero-jerk phases at accelerations that are
//! not limits. Some durations above a DOF's minimum, outside every blocked interval, are
//! reachable only this way (an LP over piecewise-constant jerk finds them; no profile with
//! holds only at ±a_max or a cruise only at a = 0 has them — `benches/RESULTS-otg.md`). Two
//! templates, each with the peak acceleration a1 as the one unknown:
//!
//! - `EndHold`: jerk s j to a1, hold h1 at a1, jerk -s j to af, hold h2 at af;
//! - `StartHold`: hold h0 at a0, jerk s j to a1, hold h1 at a1, jerk -s j to af.
//!
//! For a given a1 the duration and the final velocity are linear in the two holds (a 2x2
//! system), so the final position error is a function g(a1), bracketed on samples and solved by
//! regula falsi; the candidate is then built and checked like every other.

use super::bracket::illinois;
use super::position::{DofLimits, Phases, build_refined};
use super::profile::{Profile, State};

/// Samples of g over the admissible peak accelerations.
const SAMPLES: usize = 16;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Template {
    EndHold,
    StartHold,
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
    /// Phases for peak acceleration a1 (holds possibly negative: `build` rejects those).
    fn phases(&self, a1: f64) -> Phases {
        let (a0, af, j) = (self.start.a, self.af, self.j);
        let (t_up, t_down) = ((a1 - a0) / j, (a1 - af) / j);
        // Velocity gained in the two jerk phases.
        let dv_jerk = (a1 * a1 - a0 * a0) / (2.0 * j) + (a1 * a1 - af * af) / (2.0 * j);
        let rest_t = self.t_s - t_up - t_down;
        let rest_v = self.vf - self.start.v - dv_jerk;
        // h_other + h1 = rest_t, a_other h_other + a1 h1 = rest_v.
        let a_other = if self.template == Template::EndHold { af } else { a0 };
        let det = a1 - a_other;
        let h1 = (rest_v - a_other * rest_t) / det;
        let h_other = rest_t - h1;
        let mut ph = [(0.0, 0.0); 7];
        match self.template {
            Template::EndHold => {
                ph[..4].copy_from_slice(&[(j, t_up), (0.0, h1), (-j, t_down), (0.0, h_other)]);
            }
            Template::StartHold => {
                ph[..4].copy_from_slice(&[(0.0, h_other), (j, t_up), (0.0, h1), (-j, t_down)]);
            }
        }
        (ph, 4)
    }

    /// Final position relative to the start and the smaller of the two holds.
    fn g(&self, a1: f64) -> (f64, f64) {
        let (ph, n) = self.phases(a1);
        let s =
            ph[..n].iter().fold(State::new(0.0, self.start.v, self.start.a), |s, &(j, t)| s.advance(j, t));
        let holds = ph[..n].iter().filter(|p| p.0 == 0.0).map(|p| p.1).fold(f64::INFINITY, f64::min);
        (s.p, holds)
    }
}

/// A valid profile of duration `t_s` from one of the two templates, or None.
pub fn with_free_holds(start: State, target: State, lim: &DofLimits, t_s: f64) -> Option<Profile> {
    let dp = target.p - start.p;
    for template in [Template::EndHold, Template::StartHold] {
        for s in [1.0, -1.0] {
            let h = Holds { template, j: s * lim.j_max, start, vf: target.v, af: target.a, t_s };
            // Both jerk phases run forwards: s a1 >= s max(a0, af) (in direction s), |a1| <= a_max.
            let from = if s > 0.0 { start.a.max(target.a) } else { start.a.min(target.a) };
            let (lo, hi) = if s > 0.0 { (from, lim.a_max) } else { (-lim.a_max, from) };
            if lo >= hi {
                continue;
            }
            let make = |a1: f64, _: f64| h.phases(a1);
            let ok = |p: &Profile| (p.duration_s() - t_s).abs() <= 1e-9 * (1.0 + t_s);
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
                    let x = illinois(|a1| h.g(a1).0 - dp, xa, xb, ga, gb, tol);
                    if let Some(p) = build_refined(start, target, lim, x, 0.0, false, false, lim.a_max, &make)
                        && ok(&p)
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
