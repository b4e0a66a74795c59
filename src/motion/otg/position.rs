//! Position interface of one DOF, Step 1 (Berscheid & Kröger 2021, Sec. IV-A): enumerate the
//! profile families of the time-optimal seven-phase UDDU profile (direction UP and DOWN; the
//! acceleration limit reached in the first and/or second acceleration phase or not; the
//! velocity limit reached or not), solve each family's condition in closed form (a polynomial
//! in one unknown, module `polys`), integrate every candidate and keep the valid ones. The
//! shortest valid profile is time-optimal; the others give the blocked duration intervals
//! (Sec. V, at most two).
//!
//! Direction DOWN is direction UP with the signed jerk and acceleration limit negated: the
//! family formulas are derived for a signed jerk `j` and signed limits `am`, `vm`.

use super::polys::step1 as poly;
use super::profile::{Phase, Profile, State, Sweep};
use super::roots::{MAX_ROOTS, Solver, roots_in, roots_in_unexcluded};

/// Kinematic limits of one DOF (all > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofLimits {
    pub v_max: f64,
    pub a_max: f64,
    pub j_max: f64,
}

/// Final-state and limit tolerances of a valid profile (half the acceptance tolerances of
/// issue 5, 1e-8 / 1e-8 / 1e-10 and 1e-9 on the limits, so that a braking prefix joined in
/// front still passes).
const TOL_P: f64 = 5e-9;
const TOL_V: f64 = 5e-9;
const TOL_A: f64 = 5e-11;
const TOL_LIM: f64 = 5e-10;

/// Rounding floor of a final state in f64: a profile that travels a path of length L cannot
/// end closer than a few ulps of L (with v_max = 1e3, a_max = 1e-3 the path is ~1e9 m and
/// the absolute 1e-8 is below one ulp), and an acceleration known to one ulp of a_peak drifts
/// by ulp * T^2 / 2 over a cruise of T (T ~ 1e5 s when one DOF with tiny limits forces the
/// others to stretch). For a profile from `start` lasting `t` s with peaks `vm`, `am`; returns the
/// (position, velocity) floors.
pub fn rounding_floor(start: State, target: State, t: f64, vm: f64, am: f64) -> (f64, f64) {
    let path_p = start.p.abs() + target.p.abs() + vm * t + 0.5 * am * t * t;
    let path_v = start.v.abs() + target.v.abs() + am * t;
    (16.0 * f64::EPSILON * path_p, 16.0 * f64::EPSILON * path_v)
}

/// How a candidate profile meets its target and limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fit {
    Valid,
    /// Within the limits and the final velocity and acceleration, only the final position off:
    /// what polishing a hold can repair.
    PositionOff,
    /// Within the limits (or beyond them by no more than a root's imprecision could explain),
    /// final state off.
    EndOff,
    /// A limit exceeded by more than 1e-6 of it: no polishing of the family unknowns helps.
    OverLimits,
}

/// `Fit` of a profile (one integration).
pub fn fit(prof: &Profile, target: State, lim: &DofLimits) -> Fit {
    let Sweep { v_peak: vm, a_peak: am, end: e, duration_s } = prof.sweep();
    if vm > lim.v_max * (1.0 + 1e-6) + TOL_LIM || am > lim.a_max * (1.0 + 1e-6) + TOL_LIM {
        return Fit::OverLimits;
    }
    let (fp, fv) = rounding_floor(prof.start, target, duration_s, vm, am);
    if vm <= lim.v_max + TOL_LIM
        && am <= lim.a_max + TOL_LIM
        && (e.v - target.v).abs() <= TOL_V.max(fv)
        && (e.a - target.a).abs() <= TOL_A
    {
        if (e.p - target.p).abs() <= TOL_P.max(fp) { Fit::Valid } else { Fit::PositionOff }
    } else {
        Fit::EndOff
    }
}

/// Whether a profile reaches `target` within tolerance and respects the limits.
pub fn valid(prof: &Profile, target: State, lim: &DofLimits) -> bool {
    fit(prof, target, lim) == Fit::Valid
}

/// Builds a profile from (jerk, duration) phases (a family's seven, unused ones (0, 0)) into
/// `prof` and says how it meets its target and limits: durations slightly below zero from
/// rounding are clamped, clearly negative or non-finite ones reject the candidate (as
/// `EndOff`: the caller decides from the durations whether polishing can help). With `polish`
/// (free duration, step 1) the last zero-jerk phase is Newton-polished on the final position
/// when only that is off; step 2 must keep the duration and polishes the family unknown
/// instead. Candidates are built in place: a profile is 224 bytes, and returning it through
/// each layer cost a copy a layer. The loops run over all seven phases without data-dependent
/// branches: every candidate of steps 1 and 2 passes here, and a varying phase count cost more
/// in mispredicted branches than the empty phases cost.
fn build_fit(
    start: State,
    target: State,
    lim: &DofLimits,
    phases: &[(f64, f64); 7],
    polish: bool,
    prof: &mut Profile,
) -> Fit {
    let total: f64 = phases.iter().map(|p| p.1.abs()).sum();
    // Most rejected candidates have a negative phase: reject before building anything.
    let shortest = phases.iter().fold(f64::INFINITY, |m, p| if p.1 < m { p.1 } else { m });
    if !(total.is_finite() && shortest >= -1e-12 * (1.0 + total)) {
        return Fit::EndOff;
    }
    prof.start = start;
    prof.len = 0;
    let mut hold = usize::MAX;
    for &(j, t) in phases {
        // Zero-length phases are dropped (the slot is overwritten by the next phase).
        prof.phases[prof.len] = Phase { jerk: j, duration_s: t };
        let keep = t > 0.0;
        hold = if keep && j == 0.0 { prof.len } else { hold };
        prof.len += usize::from(keep);
    }
    match fit(prof, target, lim) {
        Fit::PositionOff if polish && hold != usize::MAX => {
            prof.polish_hold(hold, target.p);
            fit(prof, target, lim)
        }
        other => other,
    }
}

/// Phases of a family as a function of its one or two unknowns.
pub type Phases = ([(f64, f64); 7], usize);

fn integrate(start: State, ph: &Phases) -> State {
    ph.0[..ph.1].iter().fold(start, |s, &(j, t)| s.advance(j, t.max(0.0)))
}

/// `build_fit` after polishing the unknowns (x, y) by Newton on the final position (and velocity
/// when `two`) with a finite-difference Jacobian: the polynomial roots are exact only to the
/// conditioning of the eliminated polynomial (worst for the degree-6 cruise family), the
/// physical residual is what the tolerance is about.
pub fn build_refined(
    start: State,
    target: State,
    lim: &DofLimits,
    x: f64,
    y: f64,
    two: bool,
    polish: bool,
    x_scale: f64,
    make: &dyn Fn(f64, f64) -> Phases,
) -> Option<Profile> {
    let mut prof = Profile::EMPTY;
    build_refined_into(start, target, lim, (x, y, two), polish, x_scale, make, &mut prof).then_some(prof)
}

/// `build_refined` into `prof` (unknowns `(x, y, two)`); false when no valid profile results.
/// Generic over `make` so that step 2's cruise search (one build per DOF, from a concrete
/// closure) gets its phases inlined instead of an indirect call returning 120 bytes; step 1's
/// families still pass `&dyn Fn` (one instance for all of them).
#[allow(clippy::too_many_arguments)]
pub fn build_refined_into<F: Fn(f64, f64) -> Phases + ?Sized>(
    start: State,
    target: State,
    lim: &DofLimits,
    (x, y, two): (f64, f64, bool),
    polish: bool,
    x_scale: f64,
    make: &F,
    prof: &mut Profile,
) -> bool {
    let ph = make(x, y);
    match build_fit(start, target, lim, &ph.0, polish, prof) {
        Fit::Valid => return true,
        // Over a limit by more than a root's imprecision: the family has no profile here.
        Fit::OverLimits => return false,
        _ => {}
    }
    // A clearly negative duration is a wrong branch, not an imprecise root: no polishing.
    let total: f64 = ph.0[..ph.1].iter().map(|p| p.1.abs()).sum();
    if ph.0[..ph.1].iter().any(|p| p.1 < -1e-6 * (1.0 + total)) {
        return false;
    }
    let (mut x, mut y) = (x, y);
    let res = |x: f64, y: f64| {
        let e = integrate(start, &make(x, y));
        (e.p - target.p, e.v - target.v)
    };
    let (r0p, r0v) = res(x, y);
    let r0 = r0p.abs() + r0v.abs();
    if r0.is_nan() || r0 >= 1e-3 * (1.0 + target.p.abs() + lim.v_max) {
        return false;
    }
    for _ in 0..6 {
        let (rp, rv) = res(x, y);
        let hx = 1e-8 * (x.abs() + x_scale);
        let (xp, xv) = res(x + hx, y);
        let (dpx, dvx) = ((xp - rp) / hx, (xv - rv) / hx);
        if two {
            let hy = 1e-8 * (y.abs() + lim.a_max);
            let (yp, yv) = res(x, y + hy);
            let (dpy, dvy) = ((yp - rp) / hy, (yv - rv) / hy);
            let det = dpx * dvy - dpy * dvx;
            if det == 0.0 || !det.is_finite() {
                return false;
            }
            x -= (rp * dvy - dpy * rv) / det;
            y -= (dpx * rv - dvx * rp) / det;
        } else {
            if dpx == 0.0 || !dpx.is_finite() {
                return false;
            }
            x -= rp / dpx;
        }
        let ph = make(x, y);
        if build_fit(start, target, lim, &ph.0, polish, prof) == Fit::Valid {
            return true;
        }
    }
    false
}

/// The interval of a peak acceleration x whose jerk phase from `from` runs in direction `dir`
/// for a non-negative time: dir (x - from) >= 0, |x| <= a_max (widened by rounding).
pub fn peak_range(dir: f64, from: f64, a_max: f64) -> (f64, f64) {
    let w = 1e-9 * a_max;
    let from = from.clamp(-a_max, a_max);
    if dir > 0.0 { (from - w, a_max + w) } else { (-a_max - w, from + w) }
}

/// Valid step-1 profiles of one DOF, sorted by duration (duplicates removed), with their
/// durations (looked up many times during synchronisation).
#[derive(Debug, Clone, Copy)]
pub struct Step1 {
    // Private, so the durations always match the profiles.
    profiles: [Profile; Self::CAP],
    durations_s: [f64; Self::CAP],
    len: usize,
    /// Where a candidate is built once all `CAP` slots are used (kept here so that no scratch
    /// profile is initialised per call).
    scratch: Profile,
}

impl Step1 {
    pub const CAP: usize = 8;
    pub const EMPTY: Self = Self {
        profiles: [Profile::EMPTY; Self::CAP],
        durations_s: [0.0; Self::CAP],
        len: 0,
        scratch: Profile::EMPTY,
    };

    /// A single profile (the velocity interface's fastest).
    pub fn set_single(&mut self, p: Profile) {
        self.durations_s[0] = p.duration_s();
        self.profiles[0] = p;
        self.len = 1;
    }

    /// Where a profile of duration `t` goes in the list sorted by duration, or None when
    /// one of the same duration (within 1e-9 (1 + t)) is there already.
    #[inline(always)]
    fn position_for(&self, t: f64) -> Option<usize> {
        let tol = 1e-9 * (1.0 + t);
        let mut i = 0;
        while i < self.len {
            let ti = self.durations_s[i];
            if (ti - t).abs() <= tol {
                return None;
            }
            if ti > t {
                break;
            }
            i += 1;
        }
        Some(i)
    }

    fn insert(&mut self, p: &Profile) {
        let t = p.duration_s();
        let Some(i) = self.position_for(t) else { return };
        if i >= Self::CAP {
            return;
        }
        let end = self.len.min(Self::CAP - 1);
        // Usually appended at the end: no (empty) moves then.
        if i < end {
            self.profiles.copy_within(i..end, i + 1);
            self.durations_s.copy_within(i..end, i + 1);
        }
        self.profiles[i] = *p;
        self.durations_s[i] = t;
        self.len = (self.len + 1).min(Self::CAP);
    }

    /// `insert` of the profile already built in the first free slot (`profiles[len]`, which
    /// must exist: `len < CAP`), without copying it in first: the same order, duplicates and
    /// durations as `insert(&profiles[len])`.
    fn insert_built(&mut self) {
        let n = self.len;
        let t = self.profiles[n].duration_s();
        let Some(i) = self.position_for(t) else { return };
        // Usually appended at the end: no (empty) moves then.
        if i < n {
            self.profiles[i..=n].rotate_right(1);
            self.durations_s.copy_within(i..n, i + 1);
        }
        self.durations_s[i] = t;
        self.len = n + 1;
    }

    /// Where the next candidate is built: the first free slot, or `scratch` when all are used.
    fn slot(&mut self) -> &mut Profile {
        if self.len < Self::CAP { &mut self.profiles[self.len] } else { &mut self.scratch }
    }

    /// Keeps the candidate `slot` returned (built in place, or in `scratch`).
    fn keep(&mut self) {
        if self.len < Self::CAP {
            self.insert_built()
        } else {
            let p = self.scratch;
            self.insert(&p)
        }
    }

    pub fn fastest(&self) -> Option<&Profile> {
        self.profiles[..self.len].first()
    }

    /// Number of valid profiles.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Duration of the fastest profile (0 when there is none).
    pub fn fastest_s(&self) -> f64 {
        if self.len > 0 { self.durations_s[0] } else { 0.0 }
    }

    pub fn durations(&self) -> impl Iterator<Item = f64> + '_ {
        self.durations_s[..self.len].iter().copied()
    }

    /// The profile of duration `t_s` (within `tol`), if step 1 found one.
    pub fn with_duration(&self, t_s: f64, tol: f64) -> Option<&Profile> {
        let i = self.durations_s[..self.len].iter().position(|d| (d - t_s).abs() <= tol)?;
        Some(&self.profiles[i])
    }

    /// Blocked intervals (open): with 2k+1 valid profiles sorted by duration, the durations
    /// between the 2nd and 3rd (and 4th and 5th) cannot be reached (Sec. V). An even count
    /// means a profile was missed or duplicated; then nothing is assumed blocked and step 2
    /// decides.
    pub fn blocked(&self) -> [(f64, f64); 2] {
        let none = (f64::NAN, f64::NAN);
        let d = &self.durations_s;
        match self.len {
            3 => [(d[1], d[2]), none],
            5 | 7 => [(d[1], d[2]), (d[3], d[4])],
            _ => [none, none],
        }
    }
}

/// Step 1 for one DOF from `start` (inside the limits) to `target`.
pub fn step1(start: State, target: State, lim: &DofLimits) -> Step1 {
    let mut out = Step1::EMPTY;
    step1_into(start, target, lim, roots_in, &mut out);
    out
}

/// `step1` into `out` (emptied first) with the polynomial solver `roots_in` (the closed-form
/// one, or `roots::roots_in_isolated` as the fallback for ill-conditioned cases).
pub fn step1_into(start: State, target: State, lim: &DofLimits, roots_in: Solver, out: &mut Step1) {
    step1_families(start, target, lim, roots_in, false, out);
}

/// `step1_into` solving every family in both directions, without the pruning after a valid
/// velocity-limited profile, the peak bounds of the family without limits and the Bernstein
/// exclusion of the solver: the reference the pruned enumeration is tested against.
pub fn step1_exhaustive(start: State, target: State, lim: &DofLimits, out: &mut Step1) {
    step1_families(start, target, lim, roots_in_unexcluded, true, out);
}

fn step1_families(
    start: State,
    target: State,
    lim: &DofLimits,
    roots_in: Solver,
    exhaustive: bool,
    out: &mut Step1,
) {
    out.len = 0;
    let out = &mut *out;
    let (v0, a0) = (start.v, start.a);
    let (dp, vf, af) = (target.p - start.p, target.v, target.a);
    let amax = lim.a_max;
    let mut roots = [0.0; MAX_ROOTS];
    // Candidates are built in place in the first free slot of `out` (its scratch profile once all
    // are used), so a valid one is not copied in (224 bytes).
    let try_build = |phases: &[(f64, f64); 7], out: &mut Step1| {
        if build_fit(start, target, lim, phases, true, out.slot()) == Fit::Valid {
            out.keep();
        }
    };
    let refined = |x: f64, y: f64, two: bool, make: &dyn Fn(f64, f64) -> Phases, out: &mut Step1| {
        if build_refined_into(start, target, lim, (x, y, two), true, lim.a_max, make, out.slot()) {
            out.keep();
        }
    };
    // Already at the target: the empty profile (checked only when start and target are close,
    // a necessary condition far looser than the tolerances of `fit`).
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * (1.0 + x.abs() + y.abs());
    if close(start.p, target.p) && close(v0, vf) && close(a0, af) {
        try_build(&[(0.0, 0.0); 7], out);
    }
    // Reciprocals once: the per-direction conditions below would take ten divisions each.
    let (inv_j, inv_a) = (1.0 / lim.j_max, 1.0 / amax);
    for dir in [1.0, -1.0] {
        let j = dir * lim.j_max;
        let (inv_jd, inv_am) = (dir * inv_j, dir * inv_a);
        let am = dir * amax;
        let vm = dir * lim.v_max;
        // Velocity limit reached: (v0, a0) -> (vm, 0), cruise, (vm, 0) -> target, each half a
        // closed-form velocity change with a hold at ±a_max when the peak would exceed it.
        {
            // A start or target at v_max itself (e.g. after braking) may sit a rounding error
            // beyond it: accept slightly negative radicands as zero.
            let tiny = 1e-12 * (lim.j_max * lim.v_max + amax * amax);
            let sq1 = j * (vm - v0) + 0.5 * a0 * a0;
            let sq2 = 0.5 * af * af + j * (vm - vf);
            if sq1 >= -tiny && sq2 >= -tiny {
                // The cruise covers what the two halves do not (a wrong-signed phase rejects
                // the candidate in `build_fit`).
                let PeakHalves { ta, h1, tb, tc, h2, td, distance } =
                    peak_halves(start, target, lim, dir, vm, inv_jd, inv_am);
                let ph =
                    [(j, ta), (0.0, h1), (-j, tb), (0.0, (dp - distance) / vm), (-j, tc), (0.0, h2), (j, td)];
                let before = out.len;
                try_build(&ph, out);
                // A valid profile cruising at v_max in this direction leaves no other profile
                // in it: one without cruise peaks below v_max, and the distance of an
                // accelerate-decelerate profile grows with its peak velocity, so it falls short
                // of the target. The remaining families of this direction are skipped (checked
                // against `step1_exhaustive` on random and extreme cases, tests/otg/step1.rs).
                if out.len > before && !exhaustive {
                    continue;
                }
            }
        }
        // Which of the four zero-cruise families below can hold a profile (all of them unless
        // the distance test of `zero_cruise_families` decides).
        let [try_none, try_one_hold, try_both] =
            if exhaustive { [true; 3] } else { zero_cruise_families(start, target, lim, dir, inv_j, inv_a) };
        // No velocity limit, neither acceleration limit: peaks x = a1, y = a2, with
        // x^2 - y^2 = kk (the velocity condition). Both within ±a_max, so |kk| <= a_max^2 and
        // |x| <= sqrt(a_max^2 + kk): no polynomial to solve otherwise, and a tighter interval
        // for the exclusion test (the margin is far wider than the limit tolerance of `fit`).
        let kk = 0.5 * (2.0 * j * (vf - v0) + a0 * a0 - af * af);
        let amax2 = (amax * (1.0 + 1e-6) + 1e-9).powi(2);
        let (lo, hi) = peak_range(dir, a0, amax);
        let n = if exhaustive {
            roots_in(&poly::poly_s1_none(v0, a0, dp, vf, af, j), lo, hi, &mut roots)
        } else if try_none && kk.abs() <= amax2 {
            let x_max = (amax2 + kk.min(0.0)).sqrt();
            roots_in(&poly::poly_s1_none(v0, a0, dp, vf, af, j), lo.max(-x_max), hi.min(x_max), &mut roots)
        } else {
            0
        };
        for &x in &roots[..n] {
            let (pp, qq) = poly::rem_s1_none(v0, a0, dp, vf, af, j, x);
            let ysq = x * x - kk;
            let sq = ysq.max(0.0).sqrt();
            // y = ±sq; the linear remainder P + Q y = 0 picks the sign when its residuals for
            // the two signs differ clearly, otherwise (Q ~ 0 or y ~ 0, where it is
            // ill-conditioned) both are tried, the remainder's sign first.
            let (r_plus, r_minus) = ((pp + qq * sq).abs(), (pp - qq * sq).abs());
            let first = if r_minus < r_plus { -sq } else { sq };
            let clear = (r_plus - r_minus).abs() > 1e-6 * (pp.abs() + (qq * sq).abs()) && sq > 0.0;
            let ys = [first, -first];
            for &y0 in &ys[..if clear { 1 } else { 2 }] {
                let phases = |x: f64, y: f64| -> Phases {
                    let mut ph = [(0.0, 0.0); 7];
                    ph[..3].copy_from_slice(&[(j, (x - a0) / j), (-j, (x - y) / j), (j, (af - y) / j)]);
                    (ph, 3)
                };
                // The smaller peak follows the larger one on the velocity condition
                // x^2 - y^2 = kk (sign kept) and Newton acts on the smaller: near y = 0,
                // dy/dx = x / y is unbounded and a root x accurate to rounding still leaves
                // the position off by ~1e-8 when the jerk is small (durations ~1e3 s).
                if y0.abs() < x.abs() {
                    let make = |y: f64, _: f64| phases(x.signum() * (y * y + kk).max(0.0).sqrt(), y);
                    refined(y0, 0.0, false, &make, out);
                } else {
                    let make = |x: f64, _: f64| phases(x, y0.signum() * (x * x - kk).max(0.0).sqrt());
                    refined(x, y0, false, &make, out);
                }
            }
        }
        // Cheap necessary conditions of the two one-hold families, checked before their
        // quartics are solved. A hold h >= 0 needs k_hold (+ x^2 - a_max^2 <= 0) >= 0 for acc0
        // and <= 0 for acc1 (their h am j have opposite signs of k_hold), so at most one of
        // them is possible; and the velocity on reaching +a_max from a0 (acc0), or at the end
        // of the hold at -a_max before the last phase to af (acc1), is a point of the profile
        // and must be within v_max.
        let k_hold = 0.5 * (a0 * a0 - af * af) + j * (vf - v0);
        // The margins (1e-6 relative) only keep rounding from rejecting a boundary case.
        let k_tol = 1e-6 * (amax * amax + a0 * a0 + af * af + lim.j_max * (v0.abs() + vf.abs() + lim.v_max));
        let v_tol = 1e-6 * lim.v_max + 1e-9;
        let reach_up = dir * v0 + (amax * amax - a0 * a0) * 0.5 * inv_j <= lim.v_max + v_tol;
        let reach_down = dir * vf + (amax * amax - af * af) * 0.5 * inv_j <= lim.v_max + v_tol;
        // First acceleration limit reached: a1 = am with a hold; x = a2.
        // The last phase (j, (af - x) / j) needs dir (af - x) >= 0.
        let (lo, hi) = peak_range(-dir, af, amax);
        let n = if try_one_hold && k_hold >= -k_tol && reach_up {
            roots_in(&poly::poly_s1_acc0(v0, a0, dp, vf, af, j, am), lo, hi, &mut roots)
        } else {
            0
        };
        for &x in &roots[..n] {
            let make = |x: f64, _: f64| -> Phases {
                let h1 = (0.5 * a0 * a0 - 0.5 * af * af - am * am + j * (vf - v0) + x * x) / (am * j);
                let mut ph = [(0.0, 0.0); 7];
                ph[..4].copy_from_slice(&[
                    (j, (am - a0) / j),
                    (0.0, h1),
                    (-j, (am - x) / j),
                    (j, (af - x) / j),
                ]);
                (ph, 4)
            };
            refined(x, 0.0, false, &make, out);
        }
        // Second acceleration limit reached: a2 = -am with a hold; x = a1.
        let (lo, hi) = peak_range(dir, a0, amax);
        let n = if try_one_hold && k_hold <= k_tol && reach_down {
            roots_in(&poly::poly_s1_acc1(v0, a0, dp, vf, af, j, am), lo, hi, &mut roots)
        } else {
            0
        };
        for &x in &roots[..n] {
            let make = |x: f64, _: f64| -> Phases {
                let h2 = (-0.5 * a0 * a0 + 0.5 * af * af - am * am + j * (v0 - vf) + x * x) / (am * j);
                let mut ph = [(0.0, 0.0); 7];
                ph[..4].copy_from_slice(&[
                    (j, (x - a0) / j),
                    (-j, (x + am) / j),
                    (0.0, h2),
                    (j, (af + am) / j),
                ]);
                (ph, 4)
            };
            refined(x, 0.0, false, &make, out);
        }
        // Both acceleration limits reached: x = h2, h1 = x + c (quadratic).
        let cc = (a0 * a0 - af * af + 2.0 * j * (vf - v0)) * 0.5 * inv_am * inv_jd;
        // A hold at ±a_max for h changes the velocity by a_max h, at most 2 v_max.
        let hi = 2.0 * lim.v_max * inv_a * (1.0 + 1e-9);
        let (lo, hi) = if exhaustive {
            (-1e-9 * hi, hi)
        } else {
            // Both holds non-negative, x >= 0 and h1 = x + cc >= 0, and the peak velocity,
            // v0 + (2 a_max^2 - a0^2) / (2 j_max) + a_max h1 in direction `dir`, within v_max:
            // h1 <= h1_max. Up to 1 µs below zero is tolerated, as a clamped hold of that
            // length changes the final velocity by a_max * 1e-6, which no tolerance accepts
            // (the rounding floor reaches it only for durations of ~1e8 s).
            let h1_max = (vm - v0 - (2.0 * am * am - a0 * a0) * 0.5 * inv_jd) * inv_am;
            let slack = 1e-6 + 1e-9 * hi;
            ((-cc).max(0.0) - slack, hi.min(h1_max - cc + slack))
        };
        let n = if try_both && reach_up && reach_down && lo <= hi {
            roots_in(&poly::poly_s1_acc0_acc1(v0, a0, dp, vf, af, j, am), lo, hi, &mut roots)
        } else {
            0
        };
        for &x in &roots[..n] {
            let make = |x: f64, _: f64| -> Phases {
                let mut ph = [(0.0, 0.0); 7];
                ph[..5].copy_from_slice(&[
                    (j, (am - a0) / j),
                    (0.0, x + cc),
                    (-j, 2.0 * am / j),
                    (0.0, x),
                    (j, (af + am) / j),
                ]);
                (ph, 5)
            };
            refined(x, 0.0, false, &make, out);
        }
    }
}

/// The two halves of a profile of direction `dir` through the peak velocity `u` (dir-signed)
/// at a = 0, without a cruise: (v0, a0) → (u, 0) as phases (j, ta), (0, h1), (−j, tb) and
/// (u, 0) → (vf, af) as (−j, tc), (0, h2), (j, td), each a closed-form velocity change with
/// a hold at ±a_max where its peak would exceed it (radicands below zero taken as zero), and
/// the distance they cover. Step 1's v_max candidate (u = v_max, a cruise between) and the
/// zero-cruise distance test both use it. `inv_jd`, `inv_am`: 1 / (dir j_max), 1 / (dir a_max).
#[derive(Debug, Clone, Copy)]
struct PeakHalves {
    ta: f64,
    h1: f64,
    tb: f64,
    tc: f64,
    h2: f64,
    td: f64,
    distance: f64,
}

#[inline(always)]
fn peak_halves(
    start: State,
    target: State,
    lim: &DofLimits,
    dir: f64,
    u: f64,
    inv_jd: f64,
    inv_am: f64,
) -> PeakHalves {
    let (v0, a0, vf, af) = (start.v, start.a, target.v, target.a);
    let (j, am, amax) = (dir * lim.j_max, dir * lim.a_max, lim.a_max);
    let sq1 = (j * (u - v0) + 0.5 * a0 * a0).max(0.0);
    let sq2 = (0.5 * af * af + j * (u - vf)).max(0.0);
    let x = dir * sq1.sqrt();
    let (x, h1) = if x.abs() <= amax {
        (x, 0.0)
    } else {
        (am, (u - v0 - (2.0 * am * am - a0 * a0) * 0.5 * inv_jd) * inv_am)
    };
    let y = -dir * sq2.sqrt();
    let (y, h2) = if y.abs() <= amax {
        (y, 0.0)
    } else {
        (-am, (u - vf + (af * af - 2.0 * am * am) * 0.5 * inv_jd) * inv_am)
    };
    let (ta, tb, tc, td) = ((x - a0) * inv_jd, x * inv_jd, -y * inv_jd, (af - y) * inv_jd);
    let j6 = j / 6.0;
    let va = v0 + ta * (a0 + 0.5 * ta * j);
    let vh = va + x * h1;
    let vc = u - 0.5 * tc * tc * j;
    let vh2 = vc + y * h2;
    let distance = ta * (v0 + ta * (0.5 * a0 + ta * j6))
        + h1 * (va + 0.5 * h1 * x)
        + tb * (vh + tb * (0.5 * x - tb * j6))
        + tc * (u - tc * tc * j6)
        + h2 * (vc + 0.5 * h2 * y)
        + td * (vh2 + td * (0.5 * y + td * j6));
    PeakHalves { ta, h1, tb, tc, h2, td, distance }
}

/// Which zero-cruise families of direction `dir` (no hold, one hold, both holds) can hold a
/// profile, decided from the distance where that is proven; `[true; 3]` otherwise.
///
/// In dir-normalised terms (v, a, p multiplied by `dir`), every profile of these families that
/// starts with a0 >= 0 and ends with af <= 0 crosses a = 0 downwards once, at its peak velocity
/// u: it is half1(u), the time-optimal change from (v0, a0) to (u, 0) (peak x >= a0, a hold at
/// a_max when x would exceed it), followed by half2(u) from (u, 0) to (vf, af) (trough -y <= af).
/// (The other shapes, a first peak below zero or a last trough above it, need a0 < 0 or
/// af > 0.) The family follows from u and the hold thresholds th1, th2 (half1 holds iff
/// u > th1, half2 iff u > th2): none for u <= min(th1, th2), one hold between, both above; and
/// u >= u_min = max(v0 + a0^2 / 2j, vf + af^2 / 2j), where x = a0 or y = -af.
/// Differentiating the closed-form halves: D(u) = D1 + D2 has D1' = u / x + x / 2j (with x = a_max
/// in a hold, the hold lengthening by du / a_max), D2' = u / y + y / 2j, so
/// D'(u) = (1/x + 1/y) (u + x y / 2j). The second factor grows strictly with u (x, y do not
/// fall), so when it is >= 0 at u_min, which x >= a0, y >= -af bound from below by
/// u_min + a0 (-af) / 2j, D grows strictly on [u_min, inf): a distance dp is reached by at most
/// one u, and only the family whose u-range has D(range) around dp can hold it. The ends are
/// widened by 1e-6 of the distances (and of the DOF's scale v_max (a_max / j + v_max / a_max)),
/// far beyond rounding and the duration tolerances that let a family's root sit a few ulps
/// beyond its range. Checked against `step1_exhaustive` (tests/otg/step1.rs).
fn zero_cruise_families(
    start: State,
    target: State,
    lim: &DofLimits,
    dir: f64,
    inv_j: f64,
    inv_a: f64,
) -> [bool; 3] {
    let (a0n, afn) = (dir * start.a, dir * target.a);
    if !(a0n >= 0.0 && afn <= 0.0) {
        return [true; 3];
    }
    let u_min = (dir * start.v + 0.5 * a0n * a0n * inv_j).max(dir * target.v + 0.5 * afn * afn * inv_j);
    let slope_factor = u_min - 0.5 * a0n * afn * inv_j;
    if slope_factor.is_nan() || slope_factor < 0.0 {
        return [true; 3];
    }
    let vmax = lim.v_max;
    let amax2 = lim.a_max * lim.a_max;
    let th1 = dir * start.v + (amax2 - 0.5 * a0n * a0n) * inv_j;
    let th2 = dir * target.v + (amax2 - 0.5 * afn * afn) * inv_j;
    // u-ranges: none [u_min, t_a], one hold [t_a, t_b], both [t_b, v_max].
    let t_a = th1.min(th2).min(vmax).max(u_min);
    let t_b = th1.max(th2).min(vmax).max(u_min);
    let dpn = dir * (target.p - start.p);
    let scale = vmax * (lim.a_max * inv_j + vmax * inv_a);
    // dp - D(u) at the dir-normalised peak velocity u, and the margin there (NaN when either
    // is not finite: then no family is ruled out).
    let off = |u: f64| {
        let d = dir * peak_halves(start, target, lim, dir, dir * u, dir * inv_j, dir * inv_a).distance;
        let e = dpn - d;
        if e.is_finite() && d.is_finite() {
            (e, 1e-6 * (dpn.abs() + d.abs() + scale))
        } else {
            (f64::NAN, 0.0)
        }
    };
    let (ea, ma) = off(t_a);
    if ea < -ma {
        // dp < D(t_a): only the family without holds, and only if dp >= D(u_min).
        let (e0, m0) = off(u_min);
        return [e0.is_nan() || e0 >= -m0, false, false];
    }
    if ea.is_nan() || ea <= ma {
        // dp at D(t_a) (or a NaN): every family.
        return [true; 3];
    }
    // dp > D(t_a): a hold in one half at least.
    let (eb, mb) = off(t_b);
    [false, eb.is_nan() || eb <= mb, eb.is_nan() || eb >= -mb]
}
