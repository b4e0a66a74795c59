//! Edges of the directed energy graph (§4.3.2): which joint motions between neighbouring
//! nodes are real motions of the robot along the given path, and what each costs.
//!
//! An edge a → b is the cubic Hermite segment through (q_a, q̇_a) and (q_b, q̇_b) over
//! Δt = t_p / (N_dis − 1). It is kept only if (1) the segment stays inside the position
//! range, the speed limits and the acceleration limits (Eq. 9), and (2) it keeps the
//! flange on the given pose trajectory in between: at s = ¼, ½, ¾ of the step its FK is
//! within `k·γ_v·Δt` of the given position and `k·γ_ω·Δt` of the given orientation
//! (k = `edge_tolerance_factor`). Check (2) is what rules out jumps between IK branches
//! and ±2π multiples: such a segment has the right end states but sweeps the flange away
//! from the path in between, by tens of centimetres or by up to π. Branches meet only at
//! singular points, where the segment between the two branches does stay on the path.
//!
//! Edge cost: the energy of the segment by Simpson's rule,
//! Δt/6 · (P_a + 4 P_½ + P_b), with P_½ from the RNEA at the segment's midpoint. Eq. 25's
//! trapezoid (Δt/2)(P_a + P_b) sees only the end nodes; Simpson also sees what happens in
//! between (exact for power varying as a cubic), at one RNEA per surviving edge.

use nalgebra::{Matrix3, Vector3};

use super::graph::LayeredGraph;
use super::settings::{PlannerOptions, Tolerances};
use super::solution_space::{Node, SolutionSpace};
use crate::model::dynamics::{Dynamics, joint_power_w};
use crate::model::robot::{JointVector, N_JOINTS, Robot};
use crate::model::target::{FlangeSample, TargetMotion};

/// Where inside a step the tracking is checked (fractions of Δt).
pub const CHECK_POINTS: [f64; 3] = [0.25, 0.5, 0.75];

/// Slack of [`Hermite::position_bounds`] (rad): far above the rounding of the bounds and of
/// the exact range (~1e-15 rad), far below anything a joint range is measured in.
pub const BOUND_SLACK_RAD: f64 = 1e-9;

/// The check point at the midpoint s = ½, where Simpson's rule takes the power.
const MID_CHECK: usize = 1;
const _: () = assert!(CHECK_POINTS[MID_CHECK] == 0.5);

/// Why an edge was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeRejection {
    /// The segment leaves a joint's position range.
    PositionLimit,
    /// The segment exceeds a joint's speed limit.
    VelocityLimit,
    /// The segment exceeds a joint's acceleration limit.
    AccelerationLimit,
    /// The segment takes the flange off the given path (a branch or 2π jump).
    LeavesPath,
}

/// Rejections between two layers, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RejectionCounts {
    /// Left a position range.
    pub position_limit: usize,
    /// Exceeded a speed limit.
    pub velocity_limit: usize,
    /// Exceeded an acceleration limit.
    pub acceleration_limit: usize,
    /// Left the given path.
    pub leaves_path: usize,
}

impl RejectionCounts {
    fn add(&mut self, r: EdgeRejection) {
        match r {
            EdgeRejection::PositionLimit => self.position_limit += 1,
            EdgeRejection::VelocityLimit => self.velocity_limit += 1,
            EdgeRejection::AccelerationLimit => self.acceleration_limit += 1,
            EdgeRejection::LeavesPath => self.leaves_path += 1,
        }
    }

    /// The reason that cut the most edges, in words.
    pub fn dominant(&self) -> &'static str {
        let all = [
            (self.leaves_path, "the segment leaves the given path (branch or 2π jump, or N_dis too coarse)"),
            (self.velocity_limit, "joint speed limit"),
            (self.acceleration_limit, "joint acceleration limit"),
            (self.position_limit, "joint position range"),
        ];
        all.iter().max_by_key(|(n, _)| *n).map_or("none", |(_, s)| s)
    }
}

/// The cubic Hermite segment of one joint over a step of length `dt`.
#[derive(Debug, Clone, Copy)]
pub struct Hermite {
    qa: f64,
    qb: f64,
    va_dt: f64,
    vb_dt: f64,
    dt: f64,
}

impl Hermite {
    /// Through (qa, va) at s = 0 and (qb, vb) at s = 1, time step `dt`.
    pub fn new(qa: f64, va: f64, qb: f64, vb: f64, dt: f64) -> Self {
        Self { qa, qb, va_dt: va * dt, vb_dt: vb * dt, dt }
    }

    /// Position at fraction `s` of the step.
    #[inline]
    pub fn position(&self, s: f64) -> f64 {
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * self.qa
            + (s3 - 2.0 * s2 + s) * self.va_dt
            + (-2.0 * s3 + 3.0 * s2) * self.qb
            + (s3 - s2) * self.vb_dt
    }

    /// Position, velocity and acceleration at fraction `s` of the step.
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        let s2 = s * s;
        let p = self.position(s);
        let v = ((6.0 * s2 - 6.0 * s) * (self.qa - self.qb)
            + (3.0 * s2 - 4.0 * s + 1.0) * self.va_dt
            + (3.0 * s2 - 2.0 * s) * self.vb_dt)
            / self.dt;
        let a = ((12.0 * s - 6.0) * (self.qa - self.qb)
            + (6.0 * s - 4.0) * self.va_dt
            + (6.0 * s - 2.0) * self.vb_dt)
            / (self.dt * self.dt);
        (p, v, a)
    }

    /// Coefficients of q̇(s)·Δt = A s² + B s + C.
    fn velocity_poly(&self) -> (f64, f64, f64) {
        let d = self.qa - self.qb;
        (
            6.0 * d + 3.0 * (self.va_dt + self.vb_dt),
            -6.0 * d - 4.0 * self.va_dt - 2.0 * self.vb_dt,
            self.va_dt,
        )
    }

    /// Largest |q̇| on the segment.
    pub fn max_speed(&self) -> f64 {
        let (a, b, c) = self.velocity_poly();
        let mut m = c.abs().max((a + b + c).abs());
        if a != 0.0 {
            let s = -b / (2.0 * a);
            if s > 0.0 && s < 1.0 {
                m = m.max((a * s * s + b * s + c).abs());
            }
        }
        m / self.dt
    }

    /// Smallest and largest position on the segment.
    pub fn position_range(&self) -> (f64, f64) {
        let (mut lo, mut hi) = (self.qa.min(self.qb), self.qa.max(self.qb));
        let (a, b, c) = self.velocity_poly();
        let mut visit = |s: f64| {
            if s > 0.0 && s < 1.0 {
                let p = self.at(s).0;
                lo = lo.min(p);
                hi = hi.max(p);
            }
        };
        if a.abs() > 1e-300 {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let r = disc.sqrt();
                visit((-b + r) / (2.0 * a));
                visit((-b - r) / (2.0 * a));
            }
        } else if b != 0.0 {
            visit(-c / b);
        }
        (lo, hi)
    }

    /// Bounds on the position over the segment from its largest speed `max_speed` (as
    /// [`Hermite::max_speed`] gives it): from either end the joint moves at most
    /// `max_speed · Δt · s`, so it stays within `(q_a + q_b ± max_speed · Δt) / 2`, widened by
    /// [`BOUND_SLACK_RAD`] to cover rounding. Wider than [`Hermite::position_range`] but a
    /// few operations instead of a root search: when they lie inside a joint's range, so
    /// does the exact range.
    #[inline]
    pub fn position_bounds(&self, max_speed: f64) -> (f64, f64) {
        let mid = 0.5 * (self.qa + self.qb);
        let half = 0.5 * max_speed * self.dt + BOUND_SLACK_RAD;
        (mid - half, mid + half)
    }

    /// Largest |q̈| on the segment (it is linear in s, so at an end).
    pub fn max_acceleration(&self) -> f64 {
        self.at(0.0).2.abs().max(self.at(1.0).2.abs())
    }
}

/// Rotation angle between two rotation matrices, accurate for small and large angles.
pub fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let m = a.transpose() * b;
    let v = Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]);
    (0.5 * v.norm()).atan2(0.5 * (m.trace() - 1.0))
}

/// Everything needed to judge the edges of one layer pair.
#[derive(Debug)]
pub struct EdgeJudge<'a> {
    robot: &'a Robot,
    dynamics: &'a Dynamics,
    dt: f64,
    tol_position_m: f64,
    tol_rotation_rad: f64,
    checks: [FlangeSample; CHECK_POINTS.len()],
}

impl<'a> EdgeJudge<'a> {
    /// The judge for the step starting at `t_s`.
    pub fn new(
        robot: &'a Robot,
        dynamics: &'a Dynamics,
        motion: &TargetMotion,
        tolerances: &Tolerances,
        options: &PlannerOptions,
        t_s: f64,
        dt: f64,
    ) -> Self {
        let r_c = robot.r_c_m();
        let checks = CHECK_POINTS.map(|s| motion.flange(t_s + s * dt, &r_c));
        Self {
            robot,
            dynamics,
            dt,
            tol_position_m: options.edge_tolerance_factor * tolerances.gamma_v_m_s * dt,
            tol_rotation_rad: options.edge_tolerance_factor * tolerances.gamma_omega_rad_s * dt,
            checks,
        }
    }

    fn segments(&self, a: &Node, b: &Node) -> [Hermite; N_JOINTS] {
        std::array::from_fn(|i| Hermite::new(a.q[i], a.qd[i], b.q[i], b.qd[i], self.dt))
    }

    /// The joint state of the segment at fraction `s`.
    fn state(seg: &[Hermite; N_JOINTS], s: f64) -> (JointVector, JointVector, JointVector) {
        let mut q = JointVector::zeros();
        let mut qd = JointVector::zeros();
        let mut qdd = JointVector::zeros();
        for i in 0..N_JOINTS {
            (q[i], qd[i], qdd[i]) = seg[i].at(s);
        }
        (q, qd, qdd)
    }

    /// The energy of edge a → b (J), or why it is not a real motion along the path.
    pub fn judge(&self, a: &Node, b: &Node) -> Result<f64, EdgeRejection> {
        let seg = self.segments(a, b);
        let l = &self.robot.limits;
        let mut speed = [0.0; N_JOINTS];
        for i in 0..N_JOINTS {
            speed[i] = seg[i].max_speed();
            if speed[i] > l.qd_max_rad_s[i] {
                return Err(EdgeRejection::VelocityLimit);
            }
        }
        for i in 0..N_JOINTS {
            if seg[i].max_acceleration() > l.qdd_max_rad_s2[i] {
                return Err(EdgeRejection::AccelerationLimit);
            }
            // Most segments stay well inside the range: the speed bound settles those, and
            // only the rest need the exact extrema (the same decision either way). NaN
            // bounds fall through to the exact test.
            let (lo, hi) = seg[i].position_bounds(speed[i]);
            if !(lo >= l.q_min_rad[i] && hi <= l.q_max_rad[i]) {
                let (lo, hi) = seg[i].position_range();
                if lo < l.q_min_rad[i] || hi > l.q_max_rad[i] {
                    return Err(EdgeRejection::PositionLimit);
                }
            }
        }
        // The flange pose at each check point by the closed-form FK, from one sin/cos per
        // joint. The midpoint's serve the energy's Newton–Euler pass below as well, so they
        // are the platform's, as `inverse_dynamics` takes them (the energy keeps its bits);
        // the others only decide, so the cheaper `libm` crate's do.
        let mut mid = [(0.0, 1.0); N_JOINTS];
        for (k, &s) in CHECK_POINTS.iter().enumerate() {
            let q = JointVector::from_fn(|i, _| seg[i].position(s));
            let sc = if k == MID_CHECK { self.robot.dh_sin_cos(&q) } else { self.robot.dh_sin_cos_fast(&q) };
            let (p, r) = self.robot.fk_from_sin_cos(&sc);
            let want = &self.checks[k].pose;
            if (p - want.translation.vector).norm() > self.tol_position_m
                || rotation_angle(&r, want.rotation.matrix()) > self.tol_rotation_rad
            {
                return Err(EdgeRejection::LeavesPath);
            }
            if k == MID_CHECK {
                mid = sc;
            }
        }
        let (_, qd, qdd) = Self::state(&seg, 0.5);
        let tau = self.dynamics.inverse_dynamics_from_sin_cos(&mid, &qd, &qdd).total_nm;
        Ok(self.dt / 6.0 * (a.power_w + 4.0 * joint_power_w(&tau, &qd) + b.power_w))
    }
}

/// Joint displacement Σ|Δq_i| of an edge (rad): the cost of the shortest-path baseline π_SL.
pub fn displacement_rad(a: &Node, b: &Node) -> f64 {
    (b.q - a.q).abs().sum()
}

/// The energy graph and the displacement graph over the same feasible edges, and the
/// rejection counts per layer pair.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyGraph {
    /// Edge cost: energy (J).
    pub energy: LayeredGraph,
    /// Edge cost: joint displacement (rad), same edges.
    pub displacement: LayeredGraph,
    /// Why edges were rejected, per layer pair.
    pub rejections: Vec<RejectionCounts>,
}

/// The judged edges of one layer pair: dense energy and displacement blocks (+∞: no edge)
/// and the rejection counts.
type PairEdges = (Vec<f64>, Vec<f64>, RejectionCounts);

impl EnergyGraph {
    /// Evaluates every edge of `space` once.
    pub fn build(
        robot: &Robot,
        dynamics: &Dynamics,
        motion: &TargetMotion,
        tolerances: &Tolerances,
        options: &PlannerOptions,
        space: &SolutionSpace,
    ) -> Self {
        Self::build_threaded(robot, dynamics, motion, tolerances, options, space, 1)
    }

    /// As [`EnergyGraph::build`], the layer pairs judged on up to `threads` threads (each
    /// edge by the same judge, so the graph is the same for any thread count).
    pub fn build_threaded(
        robot: &Robot,
        dynamics: &Dynamics,
        motion: &TargetMotion,
        tolerances: &Tolerances,
        options: &PlannerOptions,
        space: &SolutionSpace,
        threads: usize,
    ) -> Self {
        let never = || false;
        let ctx = EdgeContext { robot, dynamics, motion, tolerances, options };
        match Self::build_unless(&ctx, space, threads, &never) {
            Some(g) => g,
            None => unreachable!("a graph that is never abandoned is always built"),
        }
    }

    /// As [`EnergyGraph::build_threaded`], given up (`None`) between layer pairs once
    /// `abandon()` says so (it must stay true once it is): the N_dis search stops an
    /// attempt it no longer needs without waiting for the stage to end.
    pub fn build_unless(
        ctx: &EdgeContext<'_>,
        space: &SolutionSpace,
        threads: usize,
        abandon: &(dyn Fn() -> bool + Sync),
    ) -> Option<Self> {
        let EdgeContext { robot, dynamics, motion, tolerances, options } = *ctx;
        let sizes: Vec<usize> = space.layers.iter().map(|l| l.nodes.len()).collect();
        let mut energy = LayeredGraph::new(sizes.clone());
        let mut displacement = LayeredGraph::new(sizes);
        let n_pairs = space.n_dis().saturating_sub(1);
        let judge_pair = |j: usize| -> Option<PairEdges> {
            if abandon() {
                return None;
            }
            let (la, lb) = (&space.layers[j], &space.layers[j + 1]);
            let judge = EdgeJudge::new(robot, dynamics, motion, tolerances, options, la.t_s, lb.t_s - la.t_s);
            let nb = lb.nodes.len();
            let mut e = vec![f64::INFINITY; la.nodes.len() * nb];
            let mut d = vec![f64::INFINITY; la.nodes.len() * nb];
            let mut counts = RejectionCounts::default();
            for (ia, a) in la.nodes.iter().enumerate() {
                for (ib, b) in lb.nodes.iter().enumerate() {
                    match judge.judge(a, b) {
                        Ok(cost) => {
                            e[ia * nb + ib] = cost;
                            d[ia * nb + ib] = displacement_rad(a, b);
                        }
                        Err(r) => counts.add(r),
                    }
                }
            }
            Some((e, d, counts))
        };
        // Pairs differ in cost (node counts, how early edges are cut): hand them out one at
        // a time rather than in two fixed halves.
        let pairs = super::par::map_dynamic(n_pairs, threads, judge_pair);
        let mut rejections = Vec::with_capacity(n_pairs);
        for (j, pair) in pairs.into_iter().enumerate() {
            let (e, d, counts) = pair?;
            energy.layer_costs_mut(j).copy_from_slice(&e);
            displacement.layer_costs_mut(j).copy_from_slice(&d);
            rejections.push(counts);
        }
        Some(Self { energy, displacement, rejections })
    }
}

/// What judging edges needs besides the solution space.
#[derive(Debug, Clone, Copy)]
pub struct EdgeContext<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Its dynamics.
    pub dynamics: &'a Dynamics,
    /// The given motion.
    pub motion: &'a TargetMotion,
    /// The tolerances.
    pub tolerances: &'a Tolerances,
    /// The planner's options.
    pub options: &'a PlannerOptions,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_hits_its_end_states_and_bounds_its_extrema() {
        let h = Hermite::new(0.3, 1.2, -0.4, -0.8, 0.7);
        let (p0, v0, _) = h.at(0.0);
        let (p1, v1, _) = h.at(1.0);
        assert!((p0 - 0.3).abs() < 1e-15 && (v0 - 1.2).abs() < 1e-14);
        assert!((p1 + 0.4).abs() < 1e-15 && (v1 + 0.8).abs() < 1e-14);
        // Dense sampling never beats the analytic extrema.
        let (lo, hi) = h.position_range();
        let mut vmax: f64 = 0.0;
        for k in 0..=10_000 {
            let s = f64::from(k) / 10_000.0;
            let (p, v, _) = h.at(s);
            assert!(p >= lo - 1e-12 && p <= hi + 1e-12);
            vmax = vmax.max(v.abs());
        }
        assert!((vmax - h.max_speed()).abs() < 1e-6);
        // The speed bounds contain the exact range.
        let (blo, bhi) = h.position_bounds(h.max_speed());
        assert!(blo <= lo && bhi >= hi, "[{blo}, {bhi}] does not contain [{lo}, {hi}]");
        // Velocity and acceleration are the derivatives of position (per unit time).
        let (s, ds) = (0.37, 1e-6);
        let (pa, va, aa) = h.at(s);
        let (pb, vb, _) = h.at(s + ds);
        assert!(((pb - pa) / (ds * 0.7) - va).abs() < 1e-5);
        assert!(((vb - va) / (ds * 0.7) - aa).abs() < 1e-4);
    }

    /// The judge as it was before the closed-form FK and the shared midpoint sin/cos:
    /// `Robot::fk` and a full RNEA.
    fn judge_by_generic_fk(j: &EdgeJudge<'_>, a: &Node, b: &Node) -> Result<f64, EdgeRejection> {
        let seg = j.segments(a, b);
        let l = &j.robot.limits;
        if (0..N_JOINTS).any(|i| seg[i].max_speed() > l.qd_max_rad_s[i]) {
            return Err(EdgeRejection::VelocityLimit);
        }
        for i in 0..N_JOINTS {
            if seg[i].max_acceleration() > l.qdd_max_rad_s2[i] {
                return Err(EdgeRejection::AccelerationLimit);
            }
            let (lo, hi) = seg[i].position_range();
            if lo < l.q_min_rad[i] || hi > l.q_max_rad[i] {
                return Err(EdgeRejection::PositionLimit);
            }
        }
        for (k, &s) in CHECK_POINTS.iter().enumerate() {
            let pose = j.robot.fk(&EdgeJudge::state(&seg, s).0);
            let want = &j.checks[k].pose;
            if (pose.translation.vector - want.translation.vector).norm() > j.tol_position_m
                || rotation_angle(pose.rotation.matrix(), want.rotation.matrix()) > j.tol_rotation_rad
            {
                return Err(EdgeRejection::LeavesPath);
            }
        }
        let (q, qd, qdd) = EdgeJudge::state(&seg, 0.5);
        let tau = j.dynamics.inverse_dynamics(&q, &qd, &qdd).total_nm;
        Ok(j.dt / 6.0 * (a.power_w + 4.0 * joint_power_w(&tau, &qd) + b.power_w))
    }

    /// Examples 1 and 3 (example 2's wrist is continuously singular: its graphs are the
    /// coupled planner's), at the N_dis example 1's search tries.
    #[test]
    fn every_edge_of_examples_1_and_3_is_judged_as_by_the_generic_fk() {
        use crate::config::robot::load_robot;
        use crate::config::scenario::load_scenario;
        let mut judged = [0usize; 2];
        for (example, n_dis) in [1, 3].into_iter().flat_map(|e| [20, 25, 32, 40, 50].map(|n| (e, n))) {
            let path = format!("{}/config/scenarios/example{example}.toml", env!("CARGO_MANIFEST_DIR"));
            let s = load_scenario(std::path::Path::new(&path)).unwrap();
            let robot = load_robot(&s.robot_file).unwrap();
            let dynamics = Dynamics::new(&robot);
            let space = SolutionSpace::build(&robot, &dynamics, &s.motion, s.t_p_s, n_dis).unwrap();
            for w in space.layers.windows(2) {
                let dt = w[1].t_s - w[0].t_s;
                let j = EdgeJudge::new(&robot, &dynamics, &s.motion, &s.tolerances, &s.planner, w[0].t_s, dt);
                for a in &w[0].nodes {
                    for b in &w[1].nodes {
                        let got = j.judge(a, b);
                        // The same decision, reason and energy bits.
                        let want = judge_by_generic_fk(&j, a, b);
                        assert_eq!(got, want, "example {example}, N_dis {n_dis}, t {}", w[0].t_s);
                        judged[usize::from(got.is_ok())] += 1;
                    }
                }
            }
        }
        // Both outcomes occur, many times.
        assert!(judged[0] > 1000 && judged[1] > 1000, "{judged:?}");
    }

    #[test]
    fn rotation_angle_is_accurate_small_and_large() {
        use nalgebra::Rotation3;
        for angle in [1e-10, 1e-5, 0.3, 2.0, std::f64::consts::PI - 1e-6] {
            let r = Rotation3::from_axis_angle(&Vector3::y_axis(), angle);
            let a = Rotation3::from_euler_angles(0.2, -0.4, 1.1);
            let got = rotation_angle(a.matrix(), (a * r).matrix());
            assert!((got - angle).abs() < 1e-12 * angle.max(1.0), "{angle}: {got}");
        }
    }
}
