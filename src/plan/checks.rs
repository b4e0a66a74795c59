//! The constraints of Eq. 9 on a fitted trajectory: the centroid velocity error (Eq. 1,
//! γ_v), the angular velocity error in the target's own frame (Eq. 2, γ_ω), the F/T
//! sensor error (γ_M), and the joint position, velocity and acceleration limits.

use std::fmt;
use std::sync::OnceLock;

use nalgebra::Vector3;

use super::settings::Tolerances;
use super::trajectory::JointTrajectory;
use crate::model::dynamics::{Dynamics, Wrench, WrenchError, wrench_from_motion};
use crate::model::robot::{N_JOINTS, Robot};
use crate::model::target::TargetMotion;

/// Largest error per axis over the samples, and the time it occurred.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisErrors {
    /// max |error| per axis x, y, z.
    pub max: [f64; 3],
    /// Time of each maximum (s).
    pub at_s: [f64; 3],
}

impl AxisErrors {
    fn update(&mut self, err: &Vector3<f64>, t: f64) {
        for k in 0..3 {
            let e = err[k].abs();
            // NaN counts as worst.
            if e > self.max[k] || e.is_nan() {
                self.max[k] = if e.is_nan() { f64::INFINITY } else { e };
                self.at_s[k] = t;
            }
        }
    }

    /// The largest of the three axes.
    pub fn worst(&self) -> f64 {
        self.max.iter().copied().fold(0.0, f64::max)
    }
}

/// Errors of the simulated motion against the given one (the paper's Fig. 11).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionErrors {
    /// Eq. 1: SIT centroid velocity, ground frame (m/s).
    pub centroid_velocity_m_s: AxisErrors,
    /// Eq. 2: SIT angular velocity in its own frame (rad/s).
    pub omega_body_rad_s: AxisErrors,
    /// Eq. 9: F/T sensor force, sensor frame (N).
    pub force_n: AxisErrors,
    /// Eq. 9: F/T sensor torque, sensor frame (N m).
    pub torque_nm: AxisErrors,
}

/// One constraint of Eq. 9 that a trajectory misses.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Which constraint (`gamma_v`, `q_max` …) and axis or joint.
    pub what: String,
    /// When (s).
    pub t_s: f64,
    /// The value reached.
    pub value: f64,
    /// The allowed bound.
    pub limit: f64,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} at t = {:.4} s: {:.6e} exceeds {:.6e} by {:.6e}",
            self.what,
            self.t_s,
            self.value,
            self.limit,
            self.value - self.limit
        )
    }
}

/// The result of checking a trajectory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Verification {
    /// Motion errors.
    pub errors: MotionErrors,
    /// Every missed tolerance or limit (empty when the trajectory is acceptable).
    pub violations: Vec<Violation>,
}

impl Verification {
    /// Whether every constraint holds.
    pub fn ok(&self) -> bool {
        self.violations.is_empty()
    }
}

/// The planned (from the joint motion) and the given (from the target motion) F/T wrench
/// at one sample, sensor frame: planned force (N), planned torque (N m), given force,
/// given torque — the two sides of Eq. 9's γ_M check, as the plan file records them.
pub type WrenchRow = [[f64; 3]; 4];

/// The given side of one checked sample: the centroid velocity (Eq. 1) and the angular
/// velocity in the target's frame (Eq. 2) the motion asks for at `t_s`, and the sensor
/// reading that motion implies (Eq. 9). It depends on `t_s` alone.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Given {
    t_s: f64,
    velocity_m_s: Vector3<f64>,
    omega_body_rad_s: Vector3<f64>,
    wrench: Wrench,
}

impl Given {
    fn at(robot: &Robot, motion: &TargetMotion, t_s: f64) -> Self {
        let given = motion.sample(t_s);
        let wrench = wrench_from_motion(
            robot,
            &given.pose.rotation,
            &given.acceleration_m_s2,
            &given.omega_rad_s,
            &given.alpha_rad_s2,
        );
        Self { t_s, velocity_m_s: given.velocity_m_s, omega_body_rad_s: given.omega_body_rad_s, wrench }
    }
}

/// The given side of the checks at a trajectory's sample times, computed by the first
/// check that asks and then shared. Every attempt of the N_dis search samples its
/// trajectory at the same N_traj times of [0, t_p] (the knots' ends are the same), so the
/// search keeps one of these for all its attempts: the target's motion and its sensor
/// reading were a third of each attempt's checks. A sample whose time differs from the
/// table's (to the bit) is computed afresh, so the checks are the same bits either way.
/// The table is keyed by time only: one belongs to one robot and one target motion (the
/// search makes a fresh one per call).
#[derive(Debug, Default)]
pub struct GivenSamples {
    table: OnceLock<Vec<Given>>,
}

impl GivenSamples {
    /// The table, computed on up to `threads` threads at `t_s` if this is the first call
    /// (a concurrent caller waits for it rather than computing it again).
    fn at_times(&self, robot: &Robot, motion: &TargetMotion, t_s: &[f64], threads: usize) -> &[Given] {
        self.table.get_or_init(|| {
            let parts = super::par::map_chunks(t_s.len(), threads, 64, |r| {
                t_s[r].iter().map(|&t| Given::at(robot, motion, t)).collect::<Vec<_>>()
            });
            parts.into_iter().flatten().collect()
        })
    }
}

/// The worst joint-limit excess per slot (joint × kind): (t, value, limit).
type Worst = [Option<(f64, f64, f64)>; 4 * N_JOINTS];

/// The checks of one contiguous run of samples, mergeable with the next run.
struct Partial {
    errors: MotionErrors,
    /// Per error kind and axis: whether a NaN was seen (it pins the maximum at +∞).
    nan: [[bool; 3]; 4],
    worst: Worst,
    /// Each sample's wrenches, in order, when they are kept.
    rows: Vec<WrenchRow>,
}

impl Partial {
    /// Continues `self` with the run after it: the same result as one sequential pass
    /// (a later maximum wins only when strictly larger, a later NaN always).
    fn then(mut self, later: Partial) -> Partial {
        let mine = [
            &mut self.errors.centroid_velocity_m_s,
            &mut self.errors.omega_body_rad_s,
            &mut self.errors.force_n,
            &mut self.errors.torque_nm,
        ];
        let theirs = [
            &later.errors.centroid_velocity_m_s,
            &later.errors.omega_body_rad_s,
            &later.errors.force_n,
            &later.errors.torque_nm,
        ];
        for (c, (a, b)) in mine.into_iter().zip(theirs).enumerate() {
            for k in 0..3 {
                if later.nan[c][k] || b.max[k] > a.max[k] {
                    a.max[k] = b.max[k];
                    a.at_s[k] = b.at_s[k];
                }
                self.nan[c][k] |= later.nan[c][k];
            }
        }
        self.rows.extend(later.rows);
        for (a, b) in self.worst.iter_mut().zip(later.worst) {
            if let Some((t, v, l)) = b
                && a.is_none_or(|(_, va, la)| v - l > va - la)
            {
                *a = Some((t, v, l));
            }
        }
        self
    }
}

/// Checks a trajectory against the given motion, the tolerances and the joint limits.
pub fn verify(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    tolerances: &Tolerances,
    trajectory: &JointTrajectory,
) -> Verification {
    verify_threaded(robot, dynamics, motion, tolerances, trajectory, 1)
}

/// The samples `range` of `trajectory` checked in one pass, the given side from `given`
/// where it has the sample's time; each sample's wrenches are kept if `keep_rows`.
fn verify_range(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    trajectory: &JointTrajectory,
    given: &[Given],
    range: std::ops::Range<usize>,
    keep_rows: bool,
) -> Partial {
    let mut rows = Vec::with_capacity(if keep_rows { range.len() } else { 0 });
    let r_c = robot.r_c_m();
    let mut e = MotionErrors::default();
    let mut nan = [[false; 3]; 4];
    let l = &robot.limits;
    // Joint limits: the worst excess per joint and kind, named only when one is found.
    let mut worst: Worst = [None; 4 * N_JOINTS];
    let mut note = |slot: usize, t: f64, value: f64, limit: f64| {
        if value > limit && worst[slot].is_none_or(|(_, v, l)| value - limit > v - l) {
            worst[slot] = Some((t, value, limit));
        }
    };
    let mut update = |c: usize, axes: &mut AxisErrors, err: &Vector3<f64>, t: f64| {
        axes.update(err, t);
        for k in 0..3 {
            nan[c][k] |= err[k].is_nan();
        }
    };
    for k in range {
        let t = trajectory.t_s[k];
        let (q, qd, qdd) = (&trajectory.q_rad[k], &trajectory.qd_rad_s[k], &trajectory.qdd_rad_s2[k]);
        for i in 0..N_JOINTS {
            note(i, t, q[i], l.q_max_rad[i]);
            note(N_JOINTS + i, t, -q[i], -l.q_min_rad[i]);
            note(2 * N_JOINTS + i, t, qd[i].abs(), l.qd_max_rad_s[i]);
            note(3 * N_JOINTS + i, t, qdd[i].abs(), l.qdd_max_rad_s2[i]);
        }
        let given = match given.get(k) {
            Some(g) if g.t_s.to_bits() == t.to_bits() => *g,
            _ => Given::at(robot, motion, t),
        };
        // One outward recursion gives the flange's rotation, velocities (Eq. 1, 2) and
        // accelerations (the sensor reading of Eq. 9).
        let state = dynamics.flange_state(q, qd, qdd);
        let m = &state.motion;
        let omega = m.omega_ground;
        let v_c = state.origin_velocity_ground + omega.cross(&(m.rotation_ground * r_c));
        update(0, &mut e.centroid_velocity_m_s, &(v_c - given.velocity_m_s), t);
        let omega_body = m.rotation_ground.inverse() * omega;
        update(1, &mut e.omega_body_rad_s, &(omega_body - given.omega_body_rad_s), t);
        let planned = dynamics.wrench_of(m);
        let want = given.wrench;
        if keep_rows {
            let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
            rows.push([v(&planned.force_n), v(&planned.torque_nm), v(&want.force_n), v(&want.torque_nm)]);
        }
        let we = WrenchError::between(&planned, &want);
        update(2, &mut e.force_n, &we.abs_force_n, t);
        update(3, &mut e.torque_nm, &we.abs_torque_nm, t);
    }
    Partial { errors: e, nan, worst, rows }
}

/// As [`verify`], the samples checked on up to `threads` threads in contiguous runs merged
/// in order: the same verification for any thread count.
pub fn verify_threaded(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    tolerances: &Tolerances,
    trajectory: &JointTrajectory,
    threads: usize,
) -> Verification {
    match verify_unless(robot, dynamics, motion, tolerances, trajectory, threads, &|| false) {
        Some(v) => v,
        None => unreachable!("checks that are never abandoned always finish"),
    }
}

/// Samples checked between two looks at `abandon` in [`verify_unless`].
const ABANDON_EVERY: usize = 128;

/// As [`verify_threaded`], given up (`None`) once `abandon()` says so (it must stay true
/// once it is): each thread's run is checked in pieces of [`ABANDON_EVERY`] samples,
/// merged in order as the runs are ([`Partial::then`]), so the result is the same.
pub fn verify_unless(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    tolerances: &Tolerances,
    trajectory: &JointTrajectory,
    threads: usize,
    abandon: &(dyn Fn() -> bool + Sync),
) -> Option<Verification> {
    verify_pieces(robot, dynamics, motion, tolerances, trajectory, threads, false, None, abandon)
        .map(|(v, _)| v)
}

/// As [`verify_unless`], with the planned and given wrench of every sample as the checks
/// computed them (what the plan file records for an accepted trajectory), the given side
/// taken from (or first computed into) `given` if there is one.
pub fn verify_keeping_wrench_unless(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    tolerances: &Tolerances,
    trajectory: &JointTrajectory,
    threads: usize,
    given: Option<&GivenSamples>,
    abandon: &(dyn Fn() -> bool + Sync),
) -> Option<(Verification, Vec<WrenchRow>)> {
    verify_pieces(robot, dynamics, motion, tolerances, trajectory, threads, true, given, abandon)
}

/// The checks of [`verify_unless`], each sample's wrenches kept if `keep_rows`.
#[allow(clippy::too_many_arguments)]
fn verify_pieces(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    tolerances: &Tolerances,
    trajectory: &JointTrajectory,
    threads: usize,
    keep_rows: bool,
    given: Option<&GivenSamples>,
    abandon: &(dyn Fn() -> bool + Sync),
) -> Option<(Verification, Vec<WrenchRow>)> {
    let given = given.map_or(&[][..], |g| g.at_times(robot, motion, &trajectory.t_s, threads));
    let parts = super::par::map_chunks(trajectory.t_s.len(), threads, 64, |r| {
        let pieces = r.clone().step_by(ABANDON_EVERY).map(|a| a..(a + ABANDON_EVERY).min(r.end));
        let mut merged: Option<Partial> = None;
        for piece in pieces {
            if abandon() {
                return None;
            }
            let p = verify_range(robot, dynamics, motion, trajectory, given, piece, keep_rows);
            merged = Some(match merged {
                Some(m) => m.then(p),
                // The chunk's rows, kept, in one buffer from the start (no regrowth).
                None if keep_rows => {
                    let mut p = p;
                    p.rows.reserve(r.len() - p.rows.len());
                    p
                }
                None => p,
            });
        }
        merged
    });
    if abandon() {
        return None;
    }
    let mut parts = parts.into_iter().flatten();
    let first = parts.next().map(|mut p| {
        if keep_rows {
            p.rows.reserve(trajectory.t_s.len() - p.rows.len());
        }
        p
    });
    let Some(Partial { errors: e, worst, rows, .. }) = first.map(|p| parts.fold(p, Partial::then)) else {
        return Some((Verification::default(), Vec::new()));
    };
    let name = |slot: usize| {
        let i = slot % N_JOINTS + 1;
        match slot / N_JOINTS {
            0 => format!("q{i} above q_max"),
            1 => format!("q{i} below q_min"),
            2 => format!("|qd{i}| above qd_max"),
            _ => format!("|qdd{i}| above qdd_max"),
        }
    };
    let mut violations: Vec<Violation> = worst
        .iter()
        .enumerate()
        .filter_map(|(slot, w)| {
            w.map(|(t_s, value, limit)| Violation { what: name(slot), t_s, value, limit })
        })
        .collect();
    let tol = [
        ("gamma_v", &e.centroid_velocity_m_s, tolerances.gamma_v_m_s),
        ("gamma_omega", &e.omega_body_rad_s, tolerances.gamma_omega_rad_s),
        ("gamma_M force", &e.force_n, tolerances.gamma_m_force_n),
        ("gamma_M torque", &e.torque_nm, tolerances.gamma_m_torque_nm),
    ];
    for (name, axes, limit) in tol {
        for k in 0..3 {
            // NaN errors were mapped to +inf by AxisErrors::update, so `>` catches them.
            if axes.max[k] > limit {
                violations.push(Violation {
                    what: format!("{name} {}", ["x", "y", "z"][k]),
                    t_s: axes.at_s[k],
                    value: axes.max[k],
                    limit,
                });
            }
        }
    }
    Some((Verification { errors: e, violations }, rows))
}
