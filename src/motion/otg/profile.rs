//! One DOF's jerk-limited profile: a short list of constant-jerk phases (Berscheid & Kröger 2021,
//! Sec. III: every time-optimal profile is a sequence of at most seven constant-jerk phases; a
//! braking prefix adds up to two more). Integration, sampling and position extrema.

/// Capacity of a profile: 2 braking phases + 3 (first velocity change) + 1 (hold) + 3 (second).
pub const MAX_PHASES: usize = 12;

/// Kinematic state of one DOF.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    pub p: f64,
    pub v: f64,
    pub a: f64,
}

impl State {
    pub const fn new(p: f64, v: f64, a: f64) -> Self {
        Self { p, v, a }
    }

    /// State after `t` seconds of constant jerk `j` (exact cubic integration).
    #[inline]
    pub fn advance(self, j: f64, t: f64) -> Self {
        Self {
            p: self.p + t * (self.v + t * (self.a / 2.0 + t * j / 6.0)),
            v: self.v + t * (self.a + t * j / 2.0),
            a: self.a + t * j,
        }
    }
}

/// A constant-jerk phase.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Phase {
    pub jerk: f64,
    pub duration_s: f64,
}

/// A one-DOF trajectory: start state and a list of constant-jerk phases. After the last phase
/// the motion continues with constant acceleration (the target acceleration). Equality looks
/// at the phases in use only.
#[derive(Debug, Clone, Copy, Default)]
pub struct Profile {
    pub start: State,
    pub phases: [Phase; MAX_PHASES],
    pub len: usize,
}

impl PartialEq for Profile {
    fn eq(&self, other: &Self) -> bool {
        self.start == other.start && self.phases() == other.phases()
    }
}

impl Profile {
    pub const EMPTY: Self = Self {
        start: State::new(0.0, 0.0, 0.0),
        phases: [Phase { jerk: 0.0, duration_s: 0.0 }; MAX_PHASES],
        len: 0,
    };

    pub fn new(start: State) -> Self {
        Self { start, ..Self::default() }
    }

    /// Append a phase; zero-length phases are dropped. Returns false when full.
    pub fn push(&mut self, jerk: f64, duration_s: f64) -> bool {
        if duration_s <= 0.0 {
            return true;
        }
        if self.len == MAX_PHASES {
            return false;
        }
        self.phases[self.len] = Phase { jerk, duration_s };
        self.len += 1;
        true
    }

    /// Put `head` (whose end is assumed to be this profile's start) in front: the result
    /// starts at `head`'s start. Phases beyond the capacity are dropped.
    pub fn prepend(&mut self, head: &Profile) {
        let n = head.len;
        if n == 0 {
            self.start = head.start;
            return;
        }
        let m = self.len.min(MAX_PHASES - n);
        self.phases.copy_within(..m, n);
        self.phases[..n].copy_from_slice(head.phases());
        self.len = n + m;
        self.start = head.start;
    }

    pub fn phases(&self) -> &[Phase] {
        &self.phases[..self.len]
    }

    pub fn duration_s(&self) -> f64 {
        self.phases().iter().map(|p| p.duration_s).sum()
    }

    pub fn end(&self) -> State {
        self.phases().iter().fold(self.start, |s, ph| s.advance(ph.jerk, ph.duration_s))
    }

    /// State at time `t` (clamped below at 0; beyond the end the final acceleration is held).
    pub fn at_time(&self, t: f64) -> State {
        // At and after the end, integrate whole phases: subtracting a long phase from a large
        // time would lose the last bits of a short final jerk phase.
        let total = self.duration_s();
        if t >= total - 1e-13 * (1.0 + total) {
            return self.end().advance(0.0, (t - total).max(0.0));
        }
        let mut s = self.start;
        let mut rest = t.max(0.0);
        for ph in self.phases() {
            if rest <= ph.duration_s {
                return s.advance(ph.jerk, rest);
            }
            s = s.advance(ph.jerk, ph.duration_s);
            rest -= ph.duration_s;
        }
        s.advance(0.0, rest)
    }

    /// Largest |v| and |a| reached over the profile (checked at phase ends and at the
    /// velocity extrema inside phases, where a = 0).
    pub fn peak_va(&self) -> (f64, f64) {
        let sw = self.sweep();
        (sw.v_peak, sw.a_peak)
    }

    /// One integration over the phases: peaks of |v| and |a|, end state and duration (what
    /// checking a candidate needs, and the cost of every candidate of steps 1 and 2).
    #[inline]
    pub fn sweep(&self) -> Sweep {
        let mut s = self.start;
        let (mut vm, mut am, mut t) = (s.v.abs(), s.a.abs(), 0.0);
        // Plain comparisons instead of the NaN-aware `f64::max` (a NaN phase leaves a NaN end
        // state, which no check accepts).
        for ph in self.phases() {
            let next = s.advance(ph.jerk, ph.duration_s);
            // |v| has an interior maximum only where a changes sign (then jerk != 0): the
            // velocity there is v - a^2 / (2 j). Selected, not branched on: the sign pattern
            // varies from candidate to candidate.
            let v_interior = (s.v - 0.5 * s.a * s.a / ph.jerk).abs();
            let v_interior = if s.a * next.a < 0.0 { v_interior } else { 0.0 };
            if v_interior > vm {
                vm = v_interior;
            }
            s = next;
            if s.v.abs() > vm {
                vm = s.v.abs();
            }
            if s.a.abs() > am {
                am = s.a.abs();
            }
            t += ph.duration_s;
        }
        Sweep { v_peak: vm, a_peak: am, end: s, duration_s: t }
    }

    /// Newton-correct the duration of the zero-jerk phase `k` so the final position is
    /// `target_p`: rounding leaves a residual acceleration of ~1e-16 a_max in a long hold,
    /// whose t^2 drift would otherwise exceed the position tolerance.
    pub fn polish_hold(&mut self, k: usize, target_p: f64) {
        for _ in 0..3 {
            let s_k = self.phases[..=k].iter().fold(self.start, |s, ph| s.advance(ph.jerk, ph.duration_s));
            let rest: f64 = self.phases[k + 1..self.len].iter().map(|p| p.duration_s).sum();
            let slope = s_k.v + s_k.a * rest;
            let err = self.end().p - target_p;
            if slope == 0.0 || err == 0.0 {
                return;
            }
            self.phases[k].duration_s = (self.phases[k].duration_s - err / slope).max(0.0);
        }
    }

    /// Minimum and maximum position over [0, duration] with the times they are reached.
    pub fn position_extrema(&self) -> Extrema {
        let mut s = self.start;
        let mut t0 = 0.0;
        let mut ex = Extrema { min_m: s.p, t_min_s: 0.0, max_m: s.p, t_max_s: 0.0 };
        for ph in self.phases() {
            // Interior stationary points: v + a t + j t^2/2 = 0.
            let mut roots = [f64::NAN; 2];
            if ph.jerk == 0.0 {
                if s.a != 0.0 {
                    roots[0] = -s.v / s.a;
                }
            } else {
                let disc = s.a * s.a - 2.0 * ph.jerk * s.v;
                if disc >= 0.0 {
                    let sq = disc.sqrt();
                    roots = [(-s.a + sq) / ph.jerk, (-s.a - sq) / ph.jerk];
                }
            }
            for r in roots {
                if r > 0.0 && r < ph.duration_s {
                    ex.include(s.advance(ph.jerk, r).p, t0 + r);
                }
            }
            s = s.advance(ph.jerk, ph.duration_s);
            t0 += ph.duration_s;
            ex.include(s.p, t0);
        }
        ex
    }
}

/// Result of [`Profile::sweep`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweep {
    pub v_peak: f64,
    pub a_peak: f64,
    pub end: State,
    pub duration_s: f64,
}

/// Position extrema of one DOF over a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Extrema {
    pub min_m: f64,
    pub t_min_s: f64,
    pub max_m: f64,
    pub t_max_s: f64,
}

impl Extrema {
    fn include(&mut self, p: f64, t: f64) {
        if p < self.min_m {
            self.min_m = p;
            self.t_min_s = t;
        }
        if p > self.max_m {
            self.max_m = p;
            self.t_max_s = t;
        }
    }
}
