//! The complete path solution space of joint power (§4.3.1, Fig. 8): at each of N_dis
//! discrete times every IK solution of the flange pose is a node carrying q, q̇, q̈, the
//! joint torques (payload and friction included) and its power P = Σ|τ_i q̇_i| (Eq. 8).
//!
//! Joint rates come from the exact flange motion: q̇ = J⁻¹·[v; ω] and
//! q̈ = J⁻¹·([a; α] − J̇ q̇). Near a singularity J⁻¹ amplifies rounding without bound, and
//! exactly at one q4/q6 (wrist) or q1 (shoulder) are not even determined. Rather than
//! only hoping that no discrete point lands on a singularity (the paper's advice), a node
//! in any singularity class (thresholds from the robot file) takes its rates from the IK
//! continuation instead: the nearest solutions at t ± h give q̇ and q̈ by central
//! differences, which stay finite wherever the joint path itself is smooth. A singular
//! wrist family is resolved the same way, by the neighbours' q4 and q6. Nodes whose rates
//! break the speed or acceleration limits (Eq. 9) cannot lie on any feasible path and are
//! dropped, counted per layer.

use nalgebra::Vector6;

use crate::model::dynamics::{Dynamics, joint_power_w};
use crate::model::kinematics::Frames;
use crate::model::kinematics::ik::wrap_pi;
use crate::model::kinematics::jacobian::{jacobian_dot_from_frames, jacobian_from_frames};
use crate::model::kinematics::{Branch, IkError, IkSolutions, WristCombination};
use crate::model::robot::{JointVector, N_JOINTS, Robot};
use crate::model::target::{FlangeSample, TargetMotion};

/// Step of the IK continuation used at singular nodes (s).
pub const CONTINUATION_STEP_S: f64 = 1e-4;

/// Largest joint change between the continuation neighbours that still counts as the
/// same smooth branch (rad over 2h).
const CONTINUATION_MAX_JUMP_RAD: f64 = 0.05;

/// How a node's rates were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateSource {
    /// q̇ = J⁻¹ ẋ, q̈ = J⁻¹ (ẍ − J̇ q̇): exact.
    Jacobian,
    /// Central differences of the IK continuation (near a singularity).
    Continuation,
}

/// One node of the solution space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Joint position (rad).
    pub q: JointVector,
    /// Joint velocity (rad/s).
    pub qd: JointVector,
    /// Joint acceleration (rad/s^2).
    pub qdd: JointVector,
    /// Joint torques, friction included (N m).
    pub tau_nm: JointVector,
    /// P = Σ|τ_i q̇_i| (W).
    pub power_w: f64,
    /// IK branch label.
    pub branch: Branch,
    /// 2π multiples per joint.
    pub turns: [i8; N_JOINTS],
    /// Where q̇ and q̈ came from.
    pub rates: RateSource,
}

/// Solutions left out of a layer, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Dropped {
    /// |q̇_i| above its limit.
    pub velocity_limit: usize,
    /// |q̈_i| above its limit.
    pub acceleration_limit: usize,
    /// Singular, and the IK continuation did not resolve it into a smooth branch.
    pub unresolved_singular: usize,
}

/// All nodes at one discrete time.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Time (s).
    pub t_s: f64,
    /// The flange motion the nodes realise.
    pub flange: FlangeSample,
    /// The usable nodes.
    pub nodes: Vec<Node>,
    /// What was left out.
    pub dropped: Dropped,
}

/// The complete solution space at N_dis points.
#[derive(Debug, Clone, PartialEq)]
pub struct SolutionSpace {
    /// One layer per discrete time, t_0 = 0 … t_{N_dis−1} = t_p.
    pub layers: Vec<Layer>,
}

/// Why the solution space cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SolutionSpaceError {
    /// Fewer than two discrete points.
    #[error("N_dis must be at least 2 ({0})")]
    TooFewPoints(usize),
    /// The flange pose at a discrete time has no IK solution inside the joint ranges.
    #[error("t = {t_s:.4} s: flange pose at ({:.4}, {:.4}, {:.4}) m has no joint solution: {source}", position_m[0], position_m[1], position_m[2])]
    Unreachable {
        /// Time (s).
        t_s: f64,
        /// Flange position (m).
        position_m: [f64; 3],
        /// What the IK said.
        source: IkError,
    },
    /// The wrist stays singular around this time: a continuous singular stretch, which
    /// the coupled planner (§4.4) must handle.
    #[error(
        "t = {t_s:.4} s: the wrist is continuously singular here (q5 = 0 on a stretch); the coupled q4/q6 planner of §4.4 handles it (`plan::singular::plan_scenario`, as `orbitrig plan` does)"
    )]
    ContinuousSingularity {
        /// Time (s).
        t_s: f64,
    },
    /// Every solution at a discrete time breaks a limit or could not be resolved.
    #[error("t = {t_s:.4} s: no usable joint solution ({dropped:?})")]
    EmptyLayer {
        /// Time (s).
        t_s: f64,
        /// Why each was left out.
        dropped: Dropped,
    },
}

/// A candidate (q, branch) before its rates are known.
struct Candidate {
    q: JointVector,
    branch: Branch,
    turns: [i8; N_JOINTS],
    /// `Some` for a singular-wrist family: its combination and value.
    family: Option<(WristCombination, f64)>,
}

/// Scratch buffers of one thread building layers.
struct Scratch {
    sols: IkSolutions,
    near: [IkSolutions; 2],
    rates: Vec<Rates>,
    candidates: Vec<Candidate>,
}

impl Scratch {
    fn new() -> Self {
        Self {
            sols: IkSolutions::with_capacity(),
            near: [IkSolutions::with_capacity(), IkSolutions::with_capacity()],
            rates: Vec::with_capacity(16),
            candidates: Vec::with_capacity(64),
        }
    }
}

/// Layer `j` of `n_dis`: every usable IK solution of the flange pose at t_j with its rates.
fn build_layer(
    robot: &Robot,
    dynamics: &Dynamics,
    motion: &TargetMotion,
    t_p_s: f64,
    n_dis: usize,
    j: usize,
    sc: &mut Scratch,
) -> Result<Layer, SolutionSpaceError> {
    let r_c = robot.r_c_m();
    let Scratch { sols, near, rates, candidates } = sc;
    let t_s = t_p_s * j as f64 / (n_dis - 1) as f64;
    let flange = motion.flange(t_s, &r_c);
    robot.ik_into(&flange.pose, sols).map_err(|source| SolutionSpaceError::Unreachable {
        t_s,
        position_m: flange.pose.translation.vector.into(),
        source,
    })?;
    candidates.clear();
    candidates.extend(sols.solutions.iter().map(|s| Candidate {
        q: s.q,
        branch: s.branch,
        turns: s.turns,
        family: None,
    }));
    candidates.extend(sols.families.iter().map(|f| Candidate {
        q: f.q,
        branch: f.branch,
        turns: f.turns,
        family: Some((f.combination, f.value_rad)),
    }));
    let mut layer =
        Layer { t_s, flange, nodes: Vec::with_capacity(candidates.len()), dropped: Dropped::default() };
    for c in candidates.iter() {
        rates.clear();
        // One sin/cos per joint and one set of DH frames per regular candidate serve the
        // singularity test, J, J̇ and its node's Newton–Euler pass.
        let sc = c.family.is_none().then(|| robot.dh_sin_cos(&c.q));
        let regular =
            sc.map(|sc| robot.fk_frames_from_sin_cos(&sc)).filter(|f| !robot.singularity_in(&c.q, f).any());
        if let Some(frames) = regular {
            rates.push(jacobian_rates(&c.q, &frames, &flange));
        } else {
            continuation_rates(robot, motion, &r_c, t_s, t_p_s, c, near, rates)?;
        }
        if rates.is_empty() {
            layer.dropped.unresolved_singular += 1;
        }
        for &(q, qd, qdd, source) in rates.iter() {
            let l = &robot.limits;
            if (0..N_JOINTS).any(|i| qd[i].abs() > l.qd_max_rad_s[i]) {
                layer.dropped.velocity_limit += 1;
                continue;
            }
            if (0..N_JOINTS).any(|i| qdd[i].abs() > l.qdd_max_rad_s2[i]) {
                layer.dropped.acceleration_limit += 1;
                continue;
            }
            let tau = match (source, sc) {
                // Jacobian rates are at the candidate's own q.
                (RateSource::Jacobian, Some(sc)) => dynamics.inverse_dynamics_from_sin_cos(&sc, &qd, &qdd),
                _ => dynamics.inverse_dynamics(&q, &qd, &qdd),
            }
            .total_nm;
            layer.nodes.push(Node {
                q,
                qd,
                qdd,
                tau_nm: tau,
                power_w: joint_power_w(&tau, &qd),
                branch: c.branch,
                turns: c.turns,
                rates: source,
            });
        }
    }
    if layer.nodes.is_empty() {
        return Err(SolutionSpaceError::EmptyLayer { t_s, dropped: layer.dropped });
    }
    Ok(layer)
}

impl SolutionSpace {
    /// Builds the solution space of `motion` at `n_dis` evenly spaced times of [0, t_p].
    pub fn build(
        robot: &Robot,
        dynamics: &Dynamics,
        motion: &TargetMotion,
        t_p_s: f64,
        n_dis: usize,
    ) -> Result<Self, SolutionSpaceError> {
        Self::build_threaded(robot, dynamics, motion, t_p_s, n_dis, 1)
    }

    /// As [`SolutionSpace::build`], the layers computed on up to `threads` threads; the
    /// same space (or the same first error, by layer) for any thread count.
    pub fn build_threaded(
        robot: &Robot,
        dynamics: &Dynamics,
        motion: &TargetMotion,
        t_p_s: f64,
        n_dis: usize,
        threads: usize,
    ) -> Result<Self, SolutionSpaceError> {
        match Self::build_unless(robot, dynamics, motion, t_p_s, n_dis, threads, &|| false) {
            Some(r) => r,
            None => unreachable!("a build that is never abandoned always finishes"),
        }
    }

    /// As [`SolutionSpace::build_threaded`], given up (`None`) between layers once
    /// `abandon()` says so (it must stay true once it is): the N_dis search stops an
    /// attempt it no longer needs without waiting for the stage to end.
    pub fn build_unless(
        robot: &Robot,
        dynamics: &Dynamics,
        motion: &TargetMotion,
        t_p_s: f64,
        n_dis: usize,
        threads: usize,
        abandon: &(dyn Fn() -> bool + Sync),
    ) -> Option<Result<Self, SolutionSpaceError>> {
        if n_dis < 2 {
            return Some(Err(SolutionSpaceError::TooFewPoints(n_dis)));
        }
        let chunks = super::par::map_chunks(n_dis, threads, 8, |range| {
            let mut sc = Scratch::new();
            let mut layers = Vec::with_capacity(range.len());
            for j in range {
                if abandon() {
                    // Incomplete, and thrown away below.
                    break;
                }
                // A chunk stops at its first error, as the sequential loop would.
                layers.push(build_layer(robot, dynamics, motion, t_p_s, n_dis, j, &mut sc)?);
            }
            Ok(layers)
        });
        if abandon() {
            return None;
        }
        let mut layers = Vec::with_capacity(n_dis);
        for chunk in chunks {
            match chunk {
                Ok(c) => layers.extend(c),
                Err(e) => return Some(Err(e)),
            }
        }
        Some(Ok(Self { layers }))
    }

    /// N_dis.
    pub fn n_dis(&self) -> usize {
        self.layers.len()
    }

    /// Per layer, each node's class of physically identical nodes: nodes whose joint
    /// angles agree modulo 2π (the same arm pose with a joint turned by a full turn) share
    /// the class of the first such node.
    pub fn physical_classes(&self) -> Vec<Vec<usize>> {
        self.layers
            .iter()
            .map(|l| {
                (0..l.nodes.len())
                    .map(|a| {
                        (0..=a)
                            .find(|&b| {
                                (0..N_JOINTS).all(|i| wrap_pi(l.nodes[a].q[i] - l.nodes[b].q[i]).abs() < 1e-9)
                            })
                            .unwrap_or(a)
                    })
                    .collect()
            })
            .collect()
    }

    /// Number of nodes in every layer together.
    pub fn n_nodes(&self) -> usize {
        self.layers.iter().map(|l| l.nodes.len()).sum()
    }
}

type Rates = (JointVector, JointVector, JointVector, RateSource);

/// Exact rates from the Jacobian at `q` (regular configurations only), from its DH frames.
fn jacobian_rates(q: &JointVector, frames: &Frames, flange: &FlangeSample) -> Rates {
    let twist = Vector6::new(
        flange.velocity_m_s.x,
        flange.velocity_m_s.y,
        flange.velocity_m_s.z,
        flange.omega_rad_s.x,
        flange.omega_rad_s.y,
        flange.omega_rad_s.z,
    );
    let j = jacobian_from_frames(frames);
    let lu = j.lu();
    let qd = lu.solve(&twist).unwrap_or_else(JointVector::zeros);
    let jd = jacobian_dot_from_frames(frames, &j, &qd);
    let acc = Vector6::new(
        flange.acceleration_m_s2.x,
        flange.acceleration_m_s2.y,
        flange.acceleration_m_s2.z,
        flange.alpha_rad_s2.x,
        flange.alpha_rad_s2.y,
        flange.alpha_rad_s2.z,
    );
    let qdd = lu.solve(&(acc - jd * qd)).unwrap_or_else(JointVector::zeros);
    (*q, qd, qdd, RateSource::Jacobian)
}

/// The regular IK solution in `sols` nearest to `q` on `joints` (max-norm), if it is
/// within a smooth continuation's reach.
fn nearest(sols: &IkSolutions, q: &JointVector, joints: &[usize]) -> Option<JointVector> {
    sols.solutions
        .iter()
        .map(|s| (joints.iter().map(|&i| (s.q[i] - q[i]).abs()).fold(0.0, f64::max), s.q))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .filter(|(d, _)| *d < CONTINUATION_MAX_JUMP_RAD)
        .map(|(_, q)| q)
}

/// Rates by finite differences of the IK continuation around a singular node. A regular
/// candidate gives at most one node; a wrist family gives one node per continuation of
/// the neighbouring regular solutions (each with its own split of q4 and q6).
fn continuation_rates(
    robot: &Robot,
    motion: &TargetMotion,
    r_c: &nalgebra::Vector3<f64>,
    t_s: f64,
    t_p_s: f64,
    c: &Candidate,
    bufs: &mut [IkSolutions; 2],
    out: &mut Vec<Rates>,
) -> Result<(), SolutionSpaceError> {
    out.clear();
    let h = CONTINUATION_STEP_S;
    // Neighbour offsets in steps: centred inside, one-sided at the ends of [0, t_p].
    let (da, db) = if t_s - h < 0.0 {
        (1.0, 2.0)
    } else if t_s + h > t_p_s {
        (-1.0, -2.0)
    } else {
        (-1.0, 1.0)
    };
    let [buf_a, buf_b] = bufs;
    let solve = |t: f64, buf: &mut IkSolutions| robot.ik_into(&motion.flange(t, r_c).pose, buf).is_ok();
    if !solve(t_s + da * h, buf_a) || !solve(t_s + db * h, buf_b) {
        return Ok(());
    }
    let all = [0, 1, 2, 3, 4, 5];
    let Some((combination, value)) = c.family else {
        if let (Some(qa), Some(qb)) = (nearest(buf_a, &c.q, &all), nearest(buf_b, &c.q, &all)) {
            let (qd, qdd) = stencil(&c.q, &qa, &qb, da, db, h);
            out.push((c.q, qd, qdd, RateSource::Continuation));
        }
        return Ok(());
    };
    // A family: q4 and q6 are unknown here; each regular neighbour solution on this arm
    // branch, continued to the other neighbour, fixes them.
    let arm = [0, 1, 2, 4];
    let mut any_regular = false;
    for s in &buf_a.solutions {
        if arm.iter().any(|&i| (s.q[i] - c.q[i]).abs() >= CONTINUATION_MAX_JUMP_RAD) {
            continue;
        }
        any_regular = true;
        let Some(qb) = nearest(buf_b, &s.q, &all) else { continue };
        let qa = s.q;
        // Linear through the neighbours: the mean when centred, extrapolated at an end.
        let at_t = |i: usize| if da * db < 0.0 { 0.5 * (qa[i] + qb[i]) } else { 2.0 * qa[i] - qb[i] };
        let mut q = c.q;
        q[3] = at_t(3);
        q[5] = match combination {
            WristCombination::Sum => unwrap_near(value - q[3], at_t(5)),
            WristCombination::Difference => unwrap_near(q[3] - value, at_t(5)),
        };
        if !robot.limits.contains(&q, 0.0) || out.iter().any(|r| (r.0 - q).amax() < 1e-9) {
            continue;
        }
        let (qd, qdd) = stencil(&q, &qa, &qb, da, db, h);
        out.push((q, qd, qdd, RateSource::Continuation));
    }
    if !any_regular {
        return Err(SolutionSpaceError::ContinuousSingularity { t_s });
    }
    Ok(())
}

/// First and second derivative at t from q(t), q(t + da·h), q(t + db·h) for the stencils
/// (da, db) = (−1, 1), (1, 2) and (−1, −2), each second-order accurate in h.
fn stencil(
    q: &JointVector,
    qa: &JointVector,
    qb: &JointVector,
    da: f64,
    db: f64,
    h: f64,
) -> (JointVector, JointVector) {
    if da * db < 0.0 {
        // Centred: qa at t − h, qb at t + h.
        ((qb - qa) / (2.0 * h), (qb - q * 2.0 + qa) / (h * h))
    } else {
        // One-sided, sign s = ±1: qa at t + s h, qb at t + 2 s h.
        let s = da.signum();
        ((qa * 4.0 - q * 3.0 - qb) * (s / (2.0 * h)), (q - qa * 2.0 + qb) / (h * h))
    }
}

/// `x + 2πk` closest to `reference`.
fn unwrap_near(x: f64, reference: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    x + tau * ((reference - x) / tau).round()
}
