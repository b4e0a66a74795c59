//! The plan file (`"format": "orbitrig-plan/2"`, DESIGN.md): everything the planner decided
//! and everything needed to check it without re-planning — the scenario and robot files
//! themselves (their text, embedded with its sha256, so a plan copied anywhere on its own
//! verifies there; the paths they were read from are kept for information), the chosen graph path, the fitted trajectory sampled at N_traj points
//! with torques, power and the planned and given F/T wrench, the Eq. 1, 2 and 9 errors
//! against γ_v, γ_ω, γ_M, the alternatives of Step 6, the baseline π_SL, Table 2's
//! comparison, the branch table and the N_dis search (Fig. 6, Fig. 11).
//!
//! `checksum` is `"sha256:<hex>"` of the canonical JSON (sorted keys, shortest round-trip
//! floats) of every other key; `section_sha256` holds the same hash per top-level key, so
//! a changed file names the section that changed. SI units throughout, as the key names.
//!
//! `orbitrig-plan/1` files recorded only the paths of the scenario and robot (relative to
//! where `orbitrig plan` ran), so they could not be verified elsewhere; they are refused
//! with a message that says to plan again.

mod build;
mod direct;
mod json;
mod render;
mod seal;
mod verify;

use serde::{Deserialize, Serialize};

pub use build::{
    FileIdentity, SealedPlan, plan_file_from_outcome, sealed_plan, sha256_hex, with_singular,
    write_sealed_plan,
};
pub use json::{
    AtomicFile, NotFinite, checksum_of, parse_plan_file, read_plan_file, render, to_json_text, write_atomic,
    write_plan_file,
};
pub use seal::SealError;
pub use verify::{PlanCheck, embedded_inputs, verify_plan, verify_plan_file};

/// The format string every plan file carries.
pub const PLAN_FORMAT: &str = "orbitrig-plan/2";

/// The previous format, read only to say why it is refused.
pub const PLAN_FORMAT_V1: &str = "orbitrig-plan/1";

/// A plan file, as written and read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    /// [`PLAN_FORMAT`].
    pub format: String,
    /// The scenario the plan was made for.
    pub scenario: FileRecord,
    /// The robot file the scenario named.
    pub robot: FileRecord,
    /// Motion time t_p (s).
    pub t_p_s: f64,
    /// N_dis of the accepted attempt.
    pub n_dis: usize,
    /// N_traj: samples of the fitted trajectory.
    pub n_traj: usize,
    /// The tolerances the errors are checked against (SI).
    pub tolerances: TolerancesRecord,
    /// π_Opt through the graph.
    pub path: PathRecord,
    /// π_Opt's fitted trajectory.
    pub trajectory: TrajectoryRecord,
    /// ∫ Σ|τ·q̇| dt over the trajectory samples, trapezoid (J).
    pub energy_j: f64,
    /// The planned and the given F/T wrench per sample (sensor frame).
    pub wrench: WrenchRecord,
    /// Eq. 1, 2, 9 errors of π_Opt.
    pub errors: ErrorsRecord,
    /// Every missed tolerance or limit of π_Opt (empty for an acceptable plan).
    pub violations: Vec<ViolationRecord>,
    /// Step 6's alternatives, by graph cost, the optimum first.
    pub alternatives: Vec<CandidateRecord>,
    /// Index of Step 7's choice (π_Opt) in `alternatives`.
    pub chosen: usize,
    /// Baselines on the same graph.
    pub baselines: Baselines,
    /// Table 2: π_Opt against π_SL.
    pub comparison: ComparisonRecord,
    /// Every branch sequence that carries the whole motion, cheapest first.
    pub branch_table: Vec<BranchRouteRecord>,
    /// The N_dis attempts and what came of each.
    pub n_dis_sweep: Vec<SweepRecord>,
    /// The continuous-singularity decoupling (§4.4), for plans through one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub singular: Option<SingularRecord>,
    /// sha256 of each top-level key's canonical JSON (all but these two).
    pub section_sha256: std::collections::BTreeMap<String, String>,
    /// `"sha256:<hex>"` over the canonical JSON of every key but this one.
    pub checksum: String,
}

/// An input file embedded in the plan: its text and that text's hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRecord {
    /// The path as the planner was given it: information only, never read back.
    pub path: String,
    /// sha256 of the file's bytes (= `content`), hex.
    pub sha256: String,
    /// The file's text, as read by the planner.
    pub content: String,
}

/// γ_v, γ_ω, γ_M in SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TolerancesRecord {
    /// γ_v (m/s), Eq. 1.
    pub gamma_v_m_s: f64,
    /// γ_ω (rad/s), Eq. 2.
    pub gamma_omega_rad_s: f64,
    /// γ_M force part (N), Eq. 9.
    pub gamma_m_force_n: f64,
    /// γ_M torque part (N m), Eq. 9.
    pub gamma_m_torque_nm: f64,
}

/// The chosen graph path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathRecord {
    /// One node per discrete point.
    pub nodes: Vec<PathNodeRecord>,
    /// Its cost in the energy graph (J).
    pub graph_cost_j: f64,
}

/// One node of the chosen path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathNodeRecord {
    /// Time of the discrete point (s).
    pub t_s: f64,
    /// Node index in its layer (as in the graph dump).
    pub node: usize,
    /// IK branch label.
    pub branch: String,
    /// Joint position (rad).
    pub q_rad: [f64; 6],
}

/// The fitted trajectory, one entry per sample.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRecord {
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// Joint positions (rad).
    pub q_rad: Vec<[f64; 6]>,
    /// Joint velocities (rad/s).
    pub qd_rad_s: Vec<[f64; 6]>,
    /// Joint accelerations (rad/s^2).
    pub qdd_rad_s2: Vec<[f64; 6]>,
    /// Joint jerks (rad/s^3).
    pub jerk_rad_s3: Vec<[f64; 6]>,
    /// Joint torques, friction included (N m).
    pub tau_nm: Vec<[f64; 6]>,
    /// Σ|τ_i q̇_i| (W).
    pub power_w: Vec<f64>,
}

impl TrajectoryRecord {
    /// The recorded samples as the planner's trajectory type, with the recorded energy.
    pub fn to_joint_trajectory(&self, energy_j: f64) -> crate::plan::trajectory::JointTrajectory {
        let rows =
            |v: &[[f64; 6]]| v.iter().map(|r| crate::model::JointVector::from_column_slice(r)).collect();
        crate::plan::trajectory::JointTrajectory {
            t_s: self.t_s.clone(),
            q_rad: rows(&self.q_rad),
            qd_rad_s: rows(&self.qd_rad_s),
            qdd_rad_s2: rows(&self.qdd_rad_s2),
            jerk_rad_s3: rows(&self.jerk_rad_s3),
            tau_nm: rows(&self.tau_nm),
            power_w: self.power_w.clone(),
            energy_j,
        }
    }
}

/// F/T sensor readings per sample, sensor frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrenchRecord {
    /// Planned (from the joint motion) force (N).
    pub planned_force_n: Vec<[f64; 3]>,
    /// Planned torque (N m).
    pub planned_torque_nm: Vec<[f64; 3]>,
    /// Given (from the target motion) force (N).
    pub given_force_n: Vec<[f64; 3]>,
    /// Given torque (N m).
    pub given_torque_nm: Vec<[f64; 3]>,
}

/// Largest |error| per axis, when, and the tolerance it is checked against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisRecord {
    /// max |error| per axis x, y, z.
    pub max: [f64; 3],
    /// Time of each maximum (s).
    pub at_s: [f64; 3],
    /// The tolerance.
    pub tolerance: f64,
}

/// The errors of Eq. 1, 2 and 9.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorsRecord {
    /// Eq. 1: centroid velocity, ground frame (m/s), against γ_v.
    pub centroid_velocity_m_s: AxisRecord,
    /// Eq. 2: angular velocity in the target's frame (rad/s), against γ_ω.
    pub omega_body_rad_s: AxisRecord,
    /// Eq. 9: F/T force (N), against γ_M's force part.
    pub force_n: AxisRecord,
    /// Eq. 9: F/T torque (N m), against γ_M's torque part.
    pub torque_nm: AxisRecord,
}

/// One missed tolerance or limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViolationRecord {
    /// Which constraint and axis or joint.
    pub what: String,
    /// When (s).
    pub t_s: f64,
    /// The value reached.
    pub value: f64,
    /// The bound.
    pub limit: f64,
    /// value − limit.
    pub excess: f64,
}

/// One candidate path and its figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CandidateRecord {
    /// Node index per layer.
    pub nodes: Vec<usize>,
    /// Its cost in the energy graph (J).
    pub graph_cost_j: f64,
    /// Energy of its fitted trajectory (J).
    pub energy_j: f64,
    /// Largest joint jerk of its spline (rad/s^3).
    pub max_jerk_rad_s3: f64,
    /// Largest |τ_i| (N m).
    pub max_abs_torque_nm: f64,
    /// Σ|Δq| over its nodes (deg), Table 2's path length.
    pub path_length_deg: f64,
    /// The branches it passes through, in order.
    pub branches: Vec<String>,
}

/// The baselines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baselines {
    /// π_SL: the least joint displacement path on the same graph.
    pub shortest_path: CandidateRecord,
}

/// Table 2's figures of one path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsRecord {
    /// Path length (deg).
    pub path_length_deg: f64,
    /// Energy (J).
    pub energy_j: f64,
    /// Largest |τ_i| (N m).
    pub max_abs_torque_nm: f64,
    /// Largest jerk (rad/s^3).
    pub max_jerk_rad_s3: f64,
}

/// Table 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonRecord {
    /// π_Opt.
    pub optimal: MetricsRecord,
    /// π_SL.
    pub shortest: MetricsRecord,
    /// (E_Opt − E_SL) / E_SL (negative: a saving).
    pub energy_saving: f64,
    /// Whether the two are the same motion as far as energy goes.
    pub tie: bool,
    /// Why they tie, read off the branch table (only when they do).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tie_reason: Option<String>,
}

impl ComparisonRecord {
    /// The comparison as the planner's report type (Table 2's markdown and figures).
    pub fn comparison(&self) -> crate::plan::report::Comparison {
        let m = |r: &MetricsRecord| crate::plan::report::PathMetrics {
            path_length_deg: r.path_length_deg,
            energy_j: r.energy_j,
            max_abs_torque_nm: r.max_abs_torque_nm,
            max_jerk_rad_s3: r.max_jerk_rad_s3,
        };
        crate::plan::report::Comparison { optimal: m(&self.optimal), shortest: m(&self.shortest) }
    }
}

/// One stretch of a route on one branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StretchRecord {
    /// The branch label.
    pub branch: String,
    /// First time on it (s).
    pub from_s: f64,
    /// Last time on it (s).
    pub to_s: f64,
}

/// One row of the branch table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BranchRouteRecord {
    /// The branch sequence in words.
    pub route: String,
    /// When each branch is held.
    pub stretches: Vec<StretchRecord>,
    /// Its cheapest path's energy-graph cost (J).
    pub graph_cost_j: f64,
    /// Joint displacement along that path (deg).
    pub path_length_deg: f64,
    /// That path's node per layer.
    pub nodes: Vec<usize>,
}

/// One attempt of the N_dis search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRecord {
    /// N_dis tried.
    pub n_dis: usize,
    /// Whether every tolerance and limit held.
    pub ok: bool,
    /// Its errors, when a trajectory came out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<ErrorsRecord>,
    /// How many constraints it missed, when a trajectory came out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_violations: Option<usize>,
    /// Why no trajectory came out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A time span (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpanRecord {
    /// Start (s).
    pub from_s: f64,
    /// End (s).
    pub to_s: f64,
}

/// F_D (Eq. 35) of one decoupling method on the singular samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecouplingRecord {
    /// The method in words.
    pub method: String,
    /// F_D (J).
    pub f_d_j: f64,
    /// Whether its split keeps both ranges and the speed and acceleration limits.
    pub feasible: bool,
}

/// Path length and energy of a reference path (Table 4's π_Ns).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceRecord {
    /// Σ|Δq| over its nodes (deg).
    pub path_length_deg: f64,
    /// Energy of its fitted trajectory (J).
    pub energy_j: f64,
}

/// How a plan went through a continuous wrist singularity (§4.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingularRecord {
    /// `"whole_motion"` (the wrist singular throughout, Example 2) or `"stretches"` (Example 3).
    pub case: String,
    /// `"q4+q6"` or `"q4-q6"`: the combination the wrist fixes.
    pub combination: String,
    /// The continuous singular stretches of π_Opt.
    pub stretches: Vec<SpanRecord>,
    /// F_D per decoupling method (Table 3), the applied one first.
    pub decoupling: Vec<DecouplingRecord>,
    /// Whether π_Opt carries method 1's split.
    pub optimal_split_used: bool,
    /// Why not, if not.
    pub note: String,
    /// What each entry of `alternatives` is, in order.
    pub alternatives: Vec<String>,
    /// π_Ns, the cheapest path through non-singular nodes only (Table 4), if one exists.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub non_singular: Option<ReferenceRecord>,
}
