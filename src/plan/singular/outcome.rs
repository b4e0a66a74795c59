//! A scenario through a continuous wrist singularity as an ordinary [`PlanOutcome`], so the
//! plan file, `orbitrig plan` and the daemon treat it like any other plan (§4.4, Fig. 5).
//!
//! - Wrist singular throughout (Example 2): the planner's solution space does not exist
//!   (every IK solution is a q4 ± q6 family). The coupled search gives Q(t) (Eq. 34); the
//!   three decoupling methods of Table 3 give three splits; each becomes one node per layer
//!   and together they are the plan's solution space, on which the planner's own edge judge,
//!   C2 fit and checks of Eq. 9 run unchanged. π_Opt is method 1's split, the global optimum
//!   of F_D (Eq. 35) — by definition, not by Step 7's jerk rule; the other methods are the
//!   alternatives, π_SL the least-displacement path over all three.
//! - Singular and non-singular stretches (Example 3): the planner plans as usual and crosses
//!   the stretch with the IK continuation's split; then the continuous singular stretches of
//!   π_Opt are re-split by method 1 ([`super::mixed`]) and the re-split path joins the
//!   solution space as one more node per layer. It becomes π_Opt when its fitted trajectory
//!   meets every tolerance and costs less; otherwise the planner's path stands, and the
//!   summary says why. π_Ns (Table 4) is the cheapest path through non-singular nodes only.

use super::SingularSettings;
use super::decouple::{DecoupleError, Decoupled};
use super::fit::{ContinuousError, continuous_model_at, decoupled_space};
use super::genetic::genetic_threaded;
use super::global::{GlobalError, global_optimum};
use super::linear::linear_sweep;
use super::mixed::{MixedError, branch_words, merge, report, restricted};
use super::segment::{StageKind, segment};
use crate::model::kinematics::WristCombination;
use crate::plan::checks::verify;
use crate::plan::graph::GraphPath;
use crate::plan::planner::{Candidate, PlanAtNdis, PlanError, PlanOutcome, Planner};
use crate::plan::solution_space::{SolutionSpace, SolutionSpaceError};

/// Which of the two cases of the module doc a plan is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SingularCase {
    /// The wrist is singular over the whole motion (Example 2).
    WholeMotion,
    /// Continuous singular stretches between non-singular ones (Example 3).
    Stretches,
}

/// F_D (Eq. 35) of one decoupling of the singular samples.
#[derive(Debug, Clone, PartialEq)]
pub struct DecouplingRow {
    /// The method in words.
    pub method: String,
    /// F_D over the singular samples (J).
    pub f_d_j: f64,
    /// Whether its split keeps both ranges and the speed and acceleration limits.
    pub feasible: bool,
}

/// What the singular planning did, beside the outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularSummary {
    /// The case.
    pub case: SingularCase,
    /// The combination the wrist fixes on the (first) stretch.
    pub combination: WristCombination,
    /// The continuous singular stretches of π_Opt's branch path, (from, to) in s.
    pub stretches_s: Vec<(f64, f64)>,
    /// F_D per decoupling method, the applied one first.
    pub decoupling: Vec<DecouplingRow>,
    /// Whether π_Opt carries the optimal split (false: the planner's split stands).
    pub optimal_split_used: bool,
    /// Why the optimal split was not used, if it was not.
    pub note: String,
    /// π_Ns of Table 4 (Stretches only): its energy (J) and path length (deg).
    pub non_singular: Option<(f64, f64)>,
    /// What each alternative of the outcome is, in its order.
    pub alternatives: Vec<String>,
}

/// A plan through a continuous singularity.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularPlan {
    /// The outcome, as the planner's.
    pub outcome: PlanOutcome,
    /// What the singular planning did.
    pub summary: SingularSummary,
}

/// Why a singular plan failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SingularPlanError {
    /// The planner failed.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The coupled search or the F_D model failed.
    #[error(transparent)]
    Continuous(#[from] ContinuousError),
    /// Method 1 found no feasible split.
    #[error(transparent)]
    Global(#[from] GlobalError),
    /// A split broke a range.
    #[error(transparent)]
    Decouple(#[from] DecoupleError),
    /// The planner's edge judge cut π_Opt's own path: the fitted splits are not a motion
    /// the graph accepts.
    #[error("N_dis = {n_dis}: the edge judge rejects method 1's split between layers {layer} and {}", layer + 1)]
    SplitRejected {
        /// N_dis.
        n_dis: usize,
        /// The layer pair.
        layer: usize,
    },
}

/// One node per layer from each space, in order: node i of layer j is space i's node.
fn stack(spaces: &[SolutionSpace]) -> SolutionSpace {
    let mut out = spaces[0].clone();
    for s in &spaces[1..] {
        for (l, o) in out.layers.iter_mut().zip(&s.layers) {
            l.nodes.push(o.nodes[0]);
        }
    }
    out
}

fn path_of(
    planner: &Planner<'_>,
    space: &SolutionSpace,
    graph: &crate::plan::edges::EnergyGraph,
    nodes: Vec<usize>,
) -> Result<Candidate, PlanError> {
    let cost = graph.energy.path_cost(&nodes);
    Ok(planner.candidate(space, GraphPath { nodes, cost })?)
}

fn first_cut(graph: &crate::plan::edges::EnergyGraph, nodes: &[usize]) -> Option<usize> {
    (0..nodes.len().saturating_sub(1)).find(|&j| !graph.energy.cost(j, nodes[j], nodes[j + 1]).is_finite())
}

/// Plans a motion whose wrist is singular throughout at `n_dis` samples; `Ok(None)` when
/// it is not (plan it with the planner).
pub fn plan_whole_motion(
    planner: &Planner<'_>,
    n_dis: usize,
    settings: &SingularSettings,
) -> Result<Option<SingularPlan>, SingularPlanError> {
    let Some(model) = continuous_model_at(
        planner.robot,
        &planner.dynamics,
        planner.motion,
        planner.t_p_s,
        n_dis,
        settings,
    )?
    else {
        return Ok(None);
    };
    // The three methods are independent pure functions of the model: with more than one
    // thread, methods 1 and 2 run beside the GA (which keeps every core busy only while it
    // scores a generation, not while it breeds the next), with the same results as one
    // after the other; the GA scores on the planner's threads.
    let others = || {
        (
            global_optimum(&model, settings.sigma_range, &settings.dp_levels),
            linear_sweep(&model, settings.lambda_cap, settings.lambda_step),
        )
    };
    let threads = planner.threads.max(1);
    let (ga, (global, linear)) = if threads == 1 {
        (genetic_threaded(&model, &settings.ga, 1), others())
    } else {
        std::thread::scope(|scope| {
            let others = scope.spawn(others);
            let ga = genetic_threaded(&model, &settings.ga, threads);
            (ga, others.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
        })
    };
    let global = global?;
    let mut rows = vec![DecouplingRow {
        method: "global optimization (DP, method 1)".into(),
        f_d_j: global.optimum.energy_j,
        feasible: true,
    }];
    let mut splits: Vec<Decoupled> = vec![model.decouple(&global.optimum.u_rad_s)?];
    let mut labels = vec![rows[0].method.clone()];
    if let Some(l) = &linear {
        rows.push(DecouplingRow {
            method: format!("linear decoupling, best λ = {:.2} (method 2)", l.best.lambda),
            f_d_j: l.best.energy_j,
            feasible: true,
        });
        splits.push(model.decouple(&l.u_rad_s)?);
        labels.push(rows[1].method.clone());
    }
    let ga_split = model.decouple(&ga.u_rad_s);
    rows.push(DecouplingRow {
        method: format!(
            "genetic algorithm {} x {} (method 3)",
            settings.ga.population, settings.ga.generations
        ),
        f_d_j: ga.energy_j,
        feasible: ga.excess == 0.0 && ga_split.is_ok(),
    });
    if ga.excess == 0.0
        && let Ok(d) = ga_split
    {
        splits.push(d);
        labels.push(rows[rows.len() - 1].method.clone());
    }
    let (robot, dynamics, motion) = (planner.robot, &planner.dynamics, planner.motion);
    let spaces: Vec<SolutionSpace> = splits
        .iter()
        .map(|d| decoupled_space(robot, dynamics, motion, &model, d, model.stretch.branch))
        .collect();
    let space = stack(&spaces);
    let graph = planner.graph(&space);
    let n = space.layers.len();
    if let Some(layer) = first_cut(&graph, &vec![0; n]) {
        return Err(SingularPlanError::SplitRejected { n_dis: n, layer });
    }
    // A method whose split the edge judge cuts somewhere is no alternative (its row stays).
    let mut alternatives = Vec::with_capacity(splits.len());
    let mut alternative_labels = Vec::with_capacity(splits.len());
    for (i, label) in labels.into_iter().enumerate() {
        if i == 0 || first_cut(&graph, &vec![i; n]).is_none() {
            alternatives.push(path_of(planner, &space, &graph, vec![i; n])?);
            alternative_labels.push(label);
        }
    }
    let sl = graph
        .displacement
        .shortest_path()
        .map_err(|d| SingularPlanError::SplitRejected { n_dis: n, layer: d.layer.saturating_sub(1) })?;
    let sl = GraphPath { cost: graph.energy.path_cost(&sl.nodes), nodes: sl.nodes };
    let baseline_sl = planner.candidate(&space, sl).map_err(PlanError::from)?;
    let verification = verify(robot, dynamics, motion, &planner.tolerances, &alternatives[0].trajectory);
    let plan = PlanAtNdis {
        n_dis: n,
        space,
        graph,
        alternatives,
        chosen: 0,
        baseline_sl,
        verification,
        wrench_rows: None,
    };
    let t = &model.stretch.t_s;
    let summary = SingularSummary {
        case: SingularCase::WholeMotion,
        combination: model.stretch.combination,
        stretches_s: vec![(t[0], t[t.len() - 1])],
        decoupling: rows,
        optimal_split_used: true,
        note: String::new(),
        non_singular: None,
        alternatives: alternative_labels,
    };
    let sweep = vec![(n, Ok(plan.verification.clone()))];
    Ok(Some(SingularPlan { outcome: PlanOutcome { plan, sweep }, summary }))
}

/// Re-splits the continuous singular stretches of the planner's π_Opt by method 1; the
/// outcome is returned unchanged with `None` when π_Opt has no such stretch.
pub fn resplit_stretches(
    planner: &Planner<'_>,
    outcome: PlanOutcome,
    settings: &SingularSettings,
) -> Result<(PlanOutcome, Option<SingularSummary>), SingularPlanError> {
    let robot = planner.robot;
    let plan = &outcome.plan;
    let path = plan.optimal().path.nodes.clone();
    let wrist: Vec<f64> = path
        .iter()
        .zip(&plan.space.layers)
        .map(|(&k, l)| robot.singularity_measures(&l.nodes[k].q).wrist_rad)
        .collect();
    let segments = segment(&wrist, robot.singularity.wrist_q5_rad, settings.min_continuous_samples);
    let stretches: Vec<_> = segments.iter().filter(|s| s.kind == StageKind::ContinuousSingular).collect();
    let Some(first) = stretches.first() else { return Ok((outcome, None)) };
    let layers = &plan.space.layers;
    let q5 = layers[first.first].nodes[path[first.first]].q[4];
    let combination = if q5.abs() > std::f64::consts::FRAC_PI_2 {
        WristCombination::Difference
    } else {
        WristCombination::Sum
    };
    let stretches_s = stretches.iter().map(|s| (layers[s.first].t_s, layers[s.last].t_s)).collect();
    let singular = |n: &crate::plan::solution_space::Node| robot.singularity(&n.q).wrist;
    let ns_space = restricted(&plan.space, |n| !singular(n));
    let non_singular = match ns_space.layers.iter().all(|l| !l.nodes.is_empty()) {
        true => planner.graph(&ns_space).energy.shortest_path().ok().map(|p| {
            let words = branch_words(&ns_space, &p.nodes);
            report(planner, &ns_space, p, words).map(|r| (r.energy_j, r.path_length_deg))
        }),
        false => None,
    }
    .transpose()?;
    let mut summary = SingularSummary {
        case: SingularCase::Stretches,
        combination,
        stretches_s,
        decoupling: Vec::new(),
        optimal_split_used: false,
        note: String::new(),
        non_singular,
        alternatives: (0..plan.alternatives.len()).map(|i| format!("Step 6 alternative {i}")).collect(),
    };
    let (merged, fd) = match merge(robot, planner, &plan.space, &path, &segments, settings) {
        Ok(m) => m,
        Err(MixedError::Plan(e)) => return Err(e.into()),
        Err(e) => {
            summary.note = format!("the planner's split stands: {e}");
            return Ok((outcome, Some(summary)));
        }
    };
    summary.decoupling = vec![
        DecouplingRow { method: "global optimization (DP, method 1)".into(), f_d_j: fd.1, feasible: true },
        DecouplingRow {
            method: "the IK continuation's split (the planner's)".into(),
            f_d_j: fd.0,
            feasible: true,
        },
    ];
    let PlanOutcome { plan, sweep } = outcome;
    let mut space = plan.space.clone();
    let extra: Vec<usize> = space.layers.iter().map(|l| l.nodes.len()).collect();
    for (l, m) in space.layers.iter_mut().zip(&merged.layers) {
        l.nodes.push(m.nodes[0]);
    }
    let graph = planner.graph(&space);
    if let Some(layer) = first_cut(&graph, &extra) {
        summary.note = format!(
            "the planner's split stands: the edge judge rejects the optimal split between layers {layer} and {}",
            layer + 1
        );
        return Ok((PlanOutcome { plan, sweep }, Some(summary)));
    }
    let resplit = path_of(planner, &space, &graph, extra)?;
    let v = verify(robot, &planner.dynamics, planner.motion, &planner.tolerances, &resplit.trajectory);
    if !v.ok() {
        summary.note = format!(
            "the planner's split stands: the optimal split misses {} tolerance(s) or limit(s)",
            v.violations.len()
        );
        return Ok((PlanOutcome { plan, sweep }, Some(summary)));
    }
    // Step 7 decides between the splits as between any alternatives: the smallest max jerk
    // among those within the energy tolerance of the cheapest.
    let (e_old, jerk_old) = (plan.optimal().trajectory.energy_j, plan.optimal().max_jerk_rad_s3);
    let (e_new, jerk_new) = (resplit.trajectory.energy_j, resplit.max_jerk_rad_s3);
    let mut alternatives = plan.alternatives.clone();
    alternatives.push(resplit);
    let chosen = planner.choose(&alternatives);
    if chosen != alternatives.len() - 1 {
        let tol = planner.options.energy_tolerance;
        let least = alternatives.iter().map(|c| c.trajectory.energy_j).fold(f64::INFINITY, f64::min);
        let why = if e_new > least * (1.0 + tol) {
            format!("more than {} % above the cheapest alternative", 100.0 * tol)
        } else {
            format!(
                "within the {} % energy tolerance, with max jerk {jerk_new:.4} against {jerk_old:.4} rad/s^3",
                100.0 * tol
            )
        };
        summary.note = format!(
            "Step 7 keeps the planner's split: the optimal split's fitted energy is {e_new:.6} J against \
             {e_old:.6} J ({:+.1e} %), {why}",
            100.0 * (e_new - e_old) / e_old,
        );
        return Ok((PlanOutcome { plan, sweep }, Some(summary)));
    }
    let n_dis = plan.n_dis;
    let sl = graph
        .displacement
        .shortest_path()
        .map_err(|d| SingularPlanError::SplitRejected { n_dis, layer: d.layer.saturating_sub(1) })?;
    let sl = GraphPath { cost: graph.energy.path_cost(&sl.nodes), nodes: sl.nodes };
    let baseline_sl = planner.candidate(&space, sl).map_err(PlanError::from)?;
    summary.optimal_split_used = true;
    summary.alternatives.push("π_Opt's singular stretch re-split by method 1".to_string());
    let plan = PlanAtNdis {
        n_dis,
        space,
        graph,
        alternatives,
        chosen,
        baseline_sl,
        verification: v,
        wrench_rows: None,
    };
    let mut sweep = sweep;
    if let Some(last) = sweep.iter_mut().rev().find(|(n, _)| *n == n_dis) {
        last.1 = Ok(plan.verification.clone());
    }
    Ok((PlanOutcome { plan, sweep }, Some(summary)))
}

/// A scenario's plan, whatever its singularities: the planner's (at `n_dis`, or the N_dis
/// search of Fig. 6), with continuous singular stretches re-split (Example 3), or the
/// whole-motion decoupling (Example 2) where the planner finds the wrist singular throughout.
pub fn plan_scenario(
    planner: &Planner<'_>,
    n_dis: Option<usize>,
    settings: &SingularSettings,
    before_attempt: impl FnMut(usize),
) -> Result<(PlanOutcome, Option<SingularSummary>), SingularPlanError> {
    let planned = match n_dis {
        Some(n) => planner.plan_fixed(n),
        None => planner.plan_with_progress(before_attempt),
    };
    match planned {
        Ok(outcome) => resplit_stretches(planner, outcome, settings),
        Err(e @ PlanError::SolutionSpace(SolutionSpaceError::ContinuousSingularity { .. })) => {
            let n = n_dis.unwrap_or(planner.options.n_dis_start);
            match plan_whole_motion(planner, n, settings)? {
                Some(p) => Ok((p.outcome, Some(p.summary))),
                None => Err(e.into()),
            }
        }
        Err(e) => Err(e.into()),
    }
}
