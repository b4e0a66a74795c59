//! A [`PlanFile`] from the planner's outcome: a pure function of the outcome, the scenario
//! and robot it was planned for, and those files' identities.

use std::path::Path;

use sha2::{Digest, Sha256};

use super::json::NotFinite;
use super::seal::{SealError, seal, seal_into};
use super::{
    AxisRecord, Baselines, BranchRouteRecord, CandidateRecord, ComparisonRecord, DecouplingRecord,
    ErrorsRecord, FileRecord, MetricsRecord, PLAN_FORMAT, PathNodeRecord, PathRecord, PlanFile,
    ReferenceRecord, SingularRecord, SpanRecord, StretchRecord, SweepRecord, TolerancesRecord,
    TrajectoryRecord, ViolationRecord, WrenchRecord,
};
use crate::config::scenario::Scenario;
use crate::model::dynamics::{Dynamics, wrench_from_motion};
use crate::model::kinematics::WristCombination;
use crate::model::robot::{JointVector, Robot};
use crate::plan::branches::{branch_table, stretches};
use crate::plan::checks::{AxisErrors, MotionErrors, Verification, Violation};
use crate::plan::report::{Comparison, PathMetrics, tie_reason};
use crate::plan::settings::Tolerances;
use crate::plan::singular::{SingularCase, SingularSummary};
use crate::plan::{Candidate, PlanAtNdis, PlanOutcome};

/// An input file as the plan embeds it: the path it was read from (information only), the
/// sha256 of its bytes and its text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileIdentity {
    /// The path.
    pub path: String,
    /// Hex sha256 of the content.
    pub sha256: String,
    /// The content as text (config files are UTF-8; any invalid byte becomes U+FFFD, and
    /// the hash then no longer matches, so such a plan is refused when verified).
    pub content: String,
}

impl FileIdentity {
    /// The identity of `bytes` read from `path`.
    pub fn of(path: &Path, bytes: &[u8]) -> Self {
        Self {
            path: path.display().to_string(),
            sha256: sha256_hex(bytes),
            content: String::from_utf8_lossy(bytes).into_owned(),
        }
    }

    fn record(&self) -> FileRecord {
        FileRecord { path: self.path.clone(), sha256: self.sha256.clone(), content: self.content.clone() }
    }
}

/// Lower-case hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Lower-case hex of `bytes`.
pub(super) fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(2 * bytes.len());
    for &b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 15)] as char);
    }
    s
}

fn arr6(v: &JointVector) -> [f64; 6] {
    std::array::from_fn(|i| v[i])
}

fn arr3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The tolerances in the file's form.
pub fn tolerances_record(t: &Tolerances) -> TolerancesRecord {
    TolerancesRecord {
        gamma_v_m_s: t.gamma_v_m_s,
        gamma_omega_rad_s: t.gamma_omega_rad_s,
        gamma_m_force_n: t.gamma_m_force_n,
        gamma_m_torque_nm: t.gamma_m_torque_nm,
    }
}

fn axis(a: &AxisErrors, tolerance: f64) -> AxisRecord {
    AxisRecord { max: a.max, at_s: a.at_s, tolerance }
}

/// Motion errors with the tolerance each is checked against.
pub fn errors_record(e: &MotionErrors, t: &Tolerances) -> ErrorsRecord {
    ErrorsRecord {
        centroid_velocity_m_s: axis(&e.centroid_velocity_m_s, t.gamma_v_m_s),
        omega_body_rad_s: axis(&e.omega_body_rad_s, t.gamma_omega_rad_s),
        force_n: axis(&e.force_n, t.gamma_m_force_n),
        torque_nm: axis(&e.torque_nm, t.gamma_m_torque_nm),
    }
}

/// A violation in the file's form.
pub fn violation_record(v: &Violation) -> ViolationRecord {
    ViolationRecord {
        what: v.what.clone(),
        t_s: v.t_s,
        value: v.value,
        limit: v.limit,
        excess: v.value - v.limit,
    }
}

fn candidate(plan: &PlanAtNdis, c: &Candidate) -> CandidateRecord {
    let m = PathMetrics::of(plan, c);
    CandidateRecord {
        nodes: c.path.nodes.clone(),
        graph_cost_j: plan.graph.energy.path_cost(&c.path.nodes),
        energy_j: c.trajectory.energy_j,
        max_jerk_rad_s3: c.max_jerk_rad_s3,
        max_abs_torque_nm: m.max_abs_torque_nm,
        path_length_deg: m.path_length_deg,
        branches: stretches(&plan.space, &c.path.nodes).iter().map(|s| s.branch.to_string()).collect(),
    }
}

fn metrics(m: &PathMetrics) -> MetricsRecord {
    MetricsRecord {
        path_length_deg: m.path_length_deg,
        energy_j: m.energy_j,
        max_abs_torque_nm: m.max_abs_torque_nm,
        max_jerk_rad_s3: m.max_jerk_rad_s3,
    }
}

fn sweep(outcome: &PlanOutcome, t: &Tolerances) -> Vec<SweepRecord> {
    outcome
        .sweep
        .iter()
        .map(|(n, r)| match r {
            Ok(v) => SweepRecord {
                n_dis: *n,
                ok: v.ok(),
                errors: Some(errors_record(&v.errors, t)),
                n_violations: Some(v.violations.len()),
                error: None,
            },
            Err(e) => SweepRecord {
                n_dis: *n,
                ok: false,
                errors: None,
                n_violations: None,
                error: Some(e.to_string()),
            },
        })
        .collect()
}

/// The trajectory arrays and the planned and given wrench at every sample.
fn trajectory_and_wrench(
    plan: &PlanAtNdis,
    scenario: &Scenario,
    robot: &Robot,
) -> (TrajectoryRecord, WrenchRecord) {
    let tr = &plan.optimal().trajectory;
    let n = tr.t_s.len();
    // The checks of an accepted plan kept each sample's wrenches (the same calls on the
    // same samples); otherwise each depends on its sample only: computed on the planner's
    // threads, in order.
    let computed;
    let rows: &[crate::plan::checks::WrenchRow] = match &plan.wrench_rows {
        Some(rows) if rows.len() == n => rows,
        _ => {
            computed = wrench_rows(tr, &Dynamics::new(robot), scenario, robot);
            &computed
        }
    };
    let column = |i: usize| rows.iter().map(|r| r[i]).collect::<Vec<_>>();
    let w = WrenchRecord {
        planned_force_n: column(0),
        planned_torque_nm: column(1),
        given_force_n: column(2),
        given_torque_nm: column(3),
    };
    let rows = |v: &[JointVector]| v.iter().map(arr6).collect::<Vec<_>>();
    let t = TrajectoryRecord {
        t_s: tr.t_s.clone(),
        q_rad: rows(&tr.q_rad),
        qd_rad_s: rows(&tr.qd_rad_s),
        qdd_rad_s2: rows(&tr.qdd_rad_s2),
        jerk_rad_s3: rows(&tr.jerk_rad_s3),
        tau_nm: rows(&tr.tau_nm),
        power_w: tr.power_w.clone(),
    };
    (t, w)
}

/// The planned and given wrench at every sample of `tr` (on the planner's threads, in order).
fn wrench_rows(
    tr: &crate::plan::trajectory::JointTrajectory,
    dynamics: &Dynamics,
    scenario: &Scenario,
    robot: &Robot,
) -> Vec<crate::plan::checks::WrenchRow> {
    crate::plan::par::map_indexed(tr.t_s.len(), crate::plan::par::default_threads(), |k| {
        let planned = dynamics.wrench_from_joints(&tr.q_rad[k], &tr.qd_rad_s[k], &tr.qdd_rad_s2[k]);
        let g = scenario.motion.sample(tr.t_s[k]);
        let given = wrench_from_motion(
            robot,
            &g.pose.rotation,
            &g.acceleration_m_s2,
            &g.omega_rad_s,
            &g.alpha_rad_s2,
        );
        [arr3(&planned.force_n), arr3(&planned.torque_nm), arr3(&given.force_n), arr3(&given.torque_nm)]
    })
}

/// The plan file of `outcome`, checksummed. Fails only if a number is not finite (a plan
/// file must read back).
pub fn plan_file_from_outcome(
    outcome: &PlanOutcome,
    scenario: &Scenario,
    robot: &Robot,
    scenario_id: &FileIdentity,
    robot_id: &FileIdentity,
) -> Result<PlanFile, NotFinite> {
    seal(unsealed(outcome, scenario, robot, scenario_id, robot_id))
}

/// A sealed plan file and its text, exactly what [`super::write_plan_file`] writes for
/// `file` (write it with [`super::write_atomic`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SealedPlan {
    /// The plan file, checksummed.
    pub file: PlanFile,
    /// Its text.
    pub text: Vec<u8>,
}

/// The plan file of `outcome` with the record of its singular planning, if any, sealed
/// once and rendered in the same pass: the same file as [`plan_file_from_outcome`]
/// followed by [`with_singular`], and the same text as [`super::write_plan_file`] of it.
pub fn sealed_plan(
    outcome: &PlanOutcome,
    scenario: &Scenario,
    robot: &Robot,
    scenario_id: &FileIdentity,
    robot_id: &FileIdentity,
    singular: Option<&SingularSummary>,
) -> Result<SealedPlan, NotFinite> {
    let mut text = Vec::new();
    let file = write_sealed_plan(outcome, scenario, robot, scenario_id, robot_id, singular, &mut text)
        .map_err(SealError::in_memory)?;
    Ok(SealedPlan { file, text })
}

/// As [`sealed_plan`], the text written to `out` as it is rendered instead of returned
/// (to an [`super::AtomicFile`]: no copy of the whole text in memory); the sealed file.
pub fn write_sealed_plan(
    outcome: &PlanOutcome,
    scenario: &Scenario,
    robot: &Robot,
    scenario_id: &FileIdentity,
    robot_id: &FileIdentity,
    singular: Option<&SingularSummary>,
    out: &mut (dyn std::io::Write + Send),
) -> Result<PlanFile, SealError> {
    let mut file = unsealed(outcome, scenario, robot, scenario_id, robot_id);
    if let Some(s) = singular {
        file.singular = Some(singular_record(s));
    }
    seal_into(file, out)
}

/// The plan file of `outcome` before its hashes are filled in.
fn unsealed(
    outcome: &PlanOutcome,
    scenario: &Scenario,
    robot: &Robot,
    scenario_id: &FileIdentity,
    robot_id: &FileIdentity,
) -> PlanFile {
    let plan = &outcome.plan;
    let tol = &scenario.tolerances;
    let opt = plan.optimal();
    let (trajectory, wrench) = trajectory_and_wrench(plan, scenario, robot);
    let nodes = plan
        .space
        .layers
        .iter()
        .zip(&opt.path.nodes)
        .map(|(l, &k)| PathNodeRecord {
            t_s: l.t_s,
            node: k,
            branch: l.nodes[k].branch.to_string(),
            q_rad: arr6(&l.nodes[k].q),
        })
        .collect();
    let cmp = Comparison::of(plan);
    let Verification { errors, violations } = &plan.verification;
    let routes = branch_table(&plan.space, &plan.graph);
    let branch_table = routes
        .iter()
        .map(|r| BranchRouteRecord {
            route: r.to_string(),
            stretches: r
                .stretches
                .iter()
                .map(|s| StretchRecord { branch: s.branch.to_string(), from_s: s.from_s, to_s: s.to_s })
                .collect(),
            graph_cost_j: r.path.cost,
            path_length_deg: r.displacement_rad.to_degrees(),
            nodes: r.path.nodes.clone(),
        })
        .collect();
    PlanFile {
        format: PLAN_FORMAT.to_string(),
        scenario: scenario_id.record(),
        robot: robot_id.record(),
        t_p_s: scenario.t_p_s,
        n_dis: plan.n_dis,
        n_traj: trajectory.t_s.len(),
        tolerances: tolerances_record(tol),
        path: PathRecord { nodes, graph_cost_j: opt.path.cost },
        energy_j: opt.trajectory.energy_j,
        trajectory,
        wrench,
        errors: errors_record(errors, tol),
        violations: violations.iter().map(violation_record).collect(),
        alternatives: plan.alternatives.iter().map(|c| candidate(plan, c)).collect(),
        chosen: plan.chosen,
        baselines: Baselines { shortest_path: candidate(plan, &plan.baseline_sl) },
        comparison: ComparisonRecord {
            optimal: metrics(&cmp.optimal),
            shortest: metrics(&cmp.shortest),
            energy_saving: cmp.energy_saving(),
            tie: cmp.tie(),
            tie_reason: cmp.tie().then(|| tie_reason(plan, &routes)),
        },
        branch_table,
        n_dis_sweep: sweep(outcome, tol),
        singular: None,
        section_sha256: Default::default(),
        checksum: String::new(),
    }
}

/// `file` with the record of its singular planning, sealed again.
pub fn with_singular(mut file: PlanFile, s: &SingularSummary) -> Result<PlanFile, NotFinite> {
    file.singular = Some(singular_record(s));
    seal(file)
}

/// The record of a singular planning.
fn singular_record(s: &SingularSummary) -> SingularRecord {
    SingularRecord {
        case: match s.case {
            SingularCase::WholeMotion => "whole_motion",
            SingularCase::Stretches => "stretches",
        }
        .to_string(),
        combination: match s.combination {
            WristCombination::Sum => "q4+q6",
            WristCombination::Difference => "q4-q6",
        }
        .to_string(),
        stretches: s.stretches_s.iter().map(|&(from_s, to_s)| SpanRecord { from_s, to_s }).collect(),
        decoupling: s
            .decoupling
            .iter()
            .map(|r| DecouplingRecord { method: r.method.clone(), f_d_j: r.f_d_j, feasible: r.feasible })
            .collect(),
        optimal_split_used: s.optimal_split_used,
        note: s.note.clone(),
        alternatives: s.alternatives.clone(),
        non_singular: s
            .non_singular
            .map(|(energy_j, path_length_deg)| ReferenceRecord { path_length_deg, energy_j }),
    }
}
