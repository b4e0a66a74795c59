//! N-DOF calculation: input validation, braking, per-DOF step 1, and time synchronisation to
//! the earliest duration that no DOF blocks (Berscheid & Kröger 2021, Sec. V).

use super::brake::{brake, inside};
use super::durations::DurationSet;
use super::error::OtgError;
use super::position::{self, DofLimits, Step1};
use super::profile::{Extrema, Phase, Profile, State};
use super::roots::{roots_in, roots_in_isolated};
use super::{phase, step2, velocity};

/// What is prescribed at the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interface {
    /// Position, velocity and acceleration.
    #[default]
    Position,
    /// Velocity and acceleration; position free (a stop is v = 0, a = 0).
    Velocity,
}

/// How the DOFs are coordinated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Synchronization {
    /// All DOFs arrive together at the earliest duration none of them blocks.
    #[default]
    Time,
    /// Every DOF takes its own minimal duration.
    None,
    /// Straight line in joint space (all DOFs' profiles proportional) when the start and
    /// target velocities and accelerations are parallel to the displacement; otherwise `Time`.
    Phase,
}

/// Input of one calculation, with the field names of online generators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputParameter<const N: usize> {
    pub current_position: [f64; N],
    pub current_velocity: [f64; N],
    pub current_acceleration: [f64; N],
    pub target_position: [f64; N],
    pub target_velocity: [f64; N],
    pub target_acceleration: [f64; N],
    pub max_velocity: [f64; N],
    pub max_acceleration: [f64; N],
    pub max_jerk: [f64; N],
    pub interface: Interface,
    pub synchronization: Synchronization,
}

impl<const N: usize> Default for InputParameter<N> {
    fn default() -> Self {
        Self {
            current_position: [0.0; N],
            current_velocity: [0.0; N],
            current_acceleration: [0.0; N],
            target_position: [0.0; N],
            target_velocity: [0.0; N],
            target_acceleration: [0.0; N],
            max_velocity: [1.0; N],
            max_acceleration: [1.0; N],
            max_jerk: [1.0; N],
            interface: Interface::Position,
            synchronization: Synchronization::Time,
        }
    }
}

impl<const N: usize> InputParameter<N> {
    fn validate(&self) -> Result<(), OtgError> {
        for dof in 0..N {
            let fields = [
                ("current_position", self.current_position[dof]),
                ("current_velocity", self.current_velocity[dof]),
                ("current_acceleration", self.current_acceleration[dof]),
                ("target_position", self.target_position[dof]),
                ("target_velocity", self.target_velocity[dof]),
                ("target_acceleration", self.target_acceleration[dof]),
                ("max_velocity", self.max_velocity[dof]),
                ("max_acceleration", self.max_acceleration[dof]),
                ("max_jerk", self.max_jerk[dof]),
            ];
            for (field, value) in fields {
                if !value.is_finite() {
                    return Err(OtgError::NonFinite { dof, field, value });
                }
            }
            for (field, value) in &fields[6..] {
                if *value <= 0.0 {
                    return Err(OtgError::NonPositiveLimit { dof, field, value: *value });
                }
            }
            let (v, a) = (self.target_velocity[dof], self.target_acceleration[dof]);
            let (vm, am) = (self.max_velocity[dof], self.max_acceleration[dof]);
            if v.abs() > vm {
                return Err(OtgError::TargetOutsideLimits {
                    dof,
                    field: "target_velocity",
                    value: v,
                    limit: vm,
                });
            }
            if a.abs() > am {
                return Err(OtgError::TargetOutsideLimits {
                    dof,
                    field: "target_acceleration",
                    value: a,
                    limit: am,
                });
            }
            // Velocity just before arrival, when the acceleration was brought to a at full jerk.
            let needed = v - a * a.abs() / (2.0 * self.max_jerk[dof]);
            if needed.abs() > vm * (1.0 + 1e-12) && self.interface == Interface::Position {
                return Err(OtgError::TargetUnreachable { dof, needed, limit: vm });
            }
        }
        Ok(())
    }

    fn limits(&self, dof: usize) -> DofLimits {
        DofLimits {
            v_max: self.max_velocity[dof],
            a_max: self.max_acceleration[dof],
            j_max: self.max_jerk[dof],
        }
    }
}

/// A computed N-DOF trajectory: one profile per DOF (braking prefix included), common duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory<const N: usize> {
    pub profiles: [Profile; N],
    pub duration_s: f64,
    /// False when no common duration was found and every DOF took its own minimal duration
    /// (step 2 failed for every candidate duration; measured rate in `tests/otg/random.rs`).
    pub synchronized: bool,
}

impl<const N: usize> Default for Trajectory<N> {
    fn default() -> Self {
        Self { profiles: [Profile::default(); N], duration_s: 0.0, synchronized: true }
    }
}

impl<const N: usize> Trajectory<N> {
    pub fn duration(&self) -> f64 {
        self.duration_s
    }

    /// (position, velocity, acceleration) at time `t` from the start.
    pub fn at_time(&self, t: f64) -> ([f64; N], [f64; N], [f64; N]) {
        let (mut p, mut v, mut a) = ([0.0; N], [0.0; N], [0.0; N]);
        for i in 0..N {
            let s = self.profiles[i].at_time(t);
            (p[i], v[i], a[i]) = (s.p, s.v, s.a);
        }
        (p, v, a)
    }

    pub fn position_extrema(&self) -> [Extrema; N] {
        core::array::from_fn(|i| self.profiles[i].position_extrema())
    }

    /// The constant-jerk phases of one DOF (braking first).
    pub fn phases(&self, dof: usize) -> &[Phase] {
        self.profiles[dof].phases()
    }
}

/// One DOF after braking and step 1.
#[derive(Debug, Clone, Copy)]
struct DofPlan {
    brake: Profile,
    /// Duration of `brake`.
    offset_s: f64,
    start: State,
    target: State,
    lim: DofLimits,
    /// Position interface: every valid step-1 profile (sorted); velocity interface: the
    /// fastest only.
    step1: Step1,
    /// Velocity interface: reachable durations.
    vel_set: Option<DurationSet>,
}

impl DofPlan {
    const EMPTY: Self = Self {
        brake: Profile::EMPTY,
        offset_s: 0.0,
        start: State::new(0.0, 0.0, 0.0),
        target: State::new(0.0, 0.0, 0.0),
        lim: DofLimits { v_max: 1.0, a_max: 1.0, j_max: 1.0 },
        step1: Step1::EMPTY,
        vel_set: None,
    };

    fn offset(&self) -> f64 {
        self.offset_s
    }

    /// The time-optimal main profile. `plan_dof` rejects a DOF without one, so the braking
    /// profile stands in only to avoid a panic path.
    fn fastest(&self) -> &Profile {
        self.step1.fastest().unwrap_or(&self.brake)
    }

    fn total_min(&self) -> f64 {
        self.offset() + self.step1.fastest_s()
    }

    /// Whether total duration `t` lies in a blocked interval of this DOF.
    fn blocked(&self, t: f64) -> bool {
        let tm = t - self.offset();
        if let Some(set) = &self.vel_set {
            return !set.contains(tm);
        }
        let tol = 1e-12 * (1.0 + tm);
        tm < self.step1.fastest_s() - tol
            || self.step1.blocked().iter().any(|&(lo, hi)| tm > lo + tol && tm < hi - tol)
    }

    /// The profile of total duration `t` (braking prefix included) into `out`; false when this
    /// DOF cannot take `t`.
    fn solve_into(&self, t: f64, interface: Interface, out: &mut Profile) -> bool {
        let tm = t - self.offset();
        let tol = 1e-12 * (1.0 + tm);
        if let Some(p) = self.step1.with_duration(tm, tol) {
            self.join_into(p, out);
            return true;
        }
        let (start, target, lim) = (self.start, self.target, &self.lim);
        // Step 2 writes the main profile into `out` in place (no copy on the common path),
        // then the braking prefix goes in front of it.
        let found = match interface {
            // The closed-form solver first; where it misses (ill-conditioned polynomials of
            // extreme limits), pure isolation, which the previous version used throughout.
            Interface::Position => {
                step2::fixed_duration_into(start, target, lim, tm, out)
                    || step2::fixed_duration_with(start, target, lim, tm, roots_in_isolated)
                        .map(|m| *out = m)
                        .is_some()
            }
            Interface::Velocity => velocity::solve(start, target, lim, tm).map(|m| *out = m).is_some(),
        };
        if found {
            out.prepend(&self.brake);
        }
        found
    }

    /// The braking prefix followed by `main`, written into `out`.
    fn join_into(&self, main: &Profile, out: &mut Profile) {
        *out = *main;
        out.prepend(&self.brake);
    }
}

/// Braking and step 1 of one DOF.
fn plan_dof<const N: usize>(
    input: &InputParameter<N>,
    dof: usize,
    plan: &mut DofPlan,
) -> Result<(), OtgError> {
    let lim = input.limits(dof);
    let s0 =
        State::new(input.current_position[dof], input.current_velocity[dof], input.current_acceleration[dof]);
    let target =
        State::new(input.target_position[dof], input.target_velocity[dof], input.target_acceleration[dof]);
    // Inside the limits (the usual case) the kept brake profile is emptied in place instead of
    // overwritten by a new one (a 224-byte copy per DOF); phases beyond `len` are never read.
    if inside(s0, &lim) {
        (plan.brake.start, plan.brake.len) = (s0, 0);
    } else {
        plan.brake = brake(s0, &lim);
    }
    let start = plan.brake.end();
    (plan.start, plan.target, plan.lim) = (start, target, lim);
    plan.offset_s = plan.brake.duration_s();
    match input.interface {
        Interface::Position => {
            position::step1_into(start, target, &lim, roots_in, &mut plan.step1);
            // None, or an even count (a profile missed or duplicated): retry by isolation.
            if plan.step1.len().is_multiple_of(2) {
                let mut again = Step1::EMPTY;
                position::step1_into(start, target, &lim, roots_in_isolated, &mut again);
                if again.len() % 2 == 1 || plan.step1.is_empty() {
                    plan.step1 = again;
                }
            }
            plan.vel_set = None;
        }
        Interface::Velocity => {
            let fastest = velocity::time_optimal(start, target, &lim).ok_or(OtgError::NoProfile { dof })?;
            plan.step1.set_single(fastest);
            plan.vel_set = Some(velocity::duration_set(start, target, &lim, fastest.duration_s()));
        }
    }
    if plan.step1.is_empty() {
        return Err(OtgError::NoProfile { dof });
    }
    Ok(())
}

/// Time-optimal, time-synchronised trajectory for `input`. Allocation-free; a caller that
/// calculates repeatedly keeps a [`Calculator`] instead.
pub fn calculate<const N: usize>(input: &InputParameter<N>) -> Result<Trajectory<N>, OtgError> {
    let mut out = Trajectory::default();
    Calculator::new().calculate_into(input, &mut out)?;
    Ok(out)
}

/// Working memory of a calculation: every DOF's braking and step-1 profiles (~2 kB per DOF).
/// Kept by the real-time generator so that a recalculation neither allocates nor clears it.
#[derive(Debug, Clone)]
pub struct Calculator<const N: usize> {
    plans: [DofPlan; N],
}

impl<const N: usize> Default for Calculator<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Calculator<N> {
    pub fn new() -> Self {
        Self { plans: [DofPlan::EMPTY; N] }
    }

    /// `calculate` into `out`; on an error `out` is left as it was.
    pub fn calculate_into(
        &mut self,
        input: &InputParameter<N>,
        out: &mut Trajectory<N>,
    ) -> Result<(), OtgError> {
        input.validate()?;
        if input.synchronization == Synchronization::Phase
            && input.interface == Interface::Position
            && N > 1
            && let Some((profiles, duration_s)) = phase::straight_line(input)
        {
            *out = Trajectory { profiles, duration_s, synchronized: true };
            return Ok(());
        }
        let plans = &mut self.plans;
        for (dof, plan) in plans.iter_mut().enumerate() {
            plan_dof(input, dof, plan)?;
        }
        let t_lo = plans.iter().map(DofPlan::total_min).fold(0.0, f64::max);
        if input.synchronization == Synchronization::None || N <= 1 {
            for (p, pl) in out.profiles.iter_mut().zip(plans.iter()) {
                pl.join_into(pl.fastest(), p);
            }
            (out.duration_s, out.synchronized) = (t_lo, N <= 1);
            return Ok(());
        }
        // Candidates: t_lo and every step-1 duration above it (the ends of blocked intervals
        // are among them), ascending; the first one no DOF blocks and every DOF can reach wins.
        let mut cands = [f64::INFINITY; 1 + Step1::CAP * 8];
        let mut nc = 0;
        cands[nc] = t_lo;
        nc += 1;
        for pl in plans.iter() {
            for d in pl.step1.durations() {
                let t = d + pl.offset();
                if t > t_lo && nc < cands.len() {
                    cands[nc] = t;
                    nc += 1;
                }
            }
            if let Some(set) = &pl.vel_set {
                for iv in &set.intervals[..set.len] {
                    let t = iv.0 + pl.offset();
                    if t > t_lo && nc < cands.len() {
                        cands[nc] = t;
                        nc += 1;
                    }
                }
            }
        }
        let cands = &mut cands[..nc];
        cands.sort_unstable_by(f64::total_cmp);
        'cand: for &t in cands.iter() {
            if plans.iter().any(|pl| pl.blocked(t)) {
                continue;
            }
            for (p, pl) in out.profiles.iter_mut().zip(plans.iter()) {
                if !pl.solve_into(t, input.interface, p) {
                    continue 'cand;
                }
            }
            out.duration_s = out.profiles.iter().map(Profile::duration_s).fold(t, f64::max);
            out.synchronized = true;
            return Ok(());
        }
        for (p, pl) in out.profiles.iter_mut().zip(plans.iter()) {
            pl.join_into(pl.fastest(), p);
        }
        (out.duration_s, out.synchronized) = (t_lo, false);
        Ok(())
    }
}
