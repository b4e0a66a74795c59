//! The planner's pipeline (§4.2–4.3, Fig. 6): solution space → energy graph → exact
//! optimum and k-best alternatives → Step 7's choice by smallest maximum jerk → fitting →
//! the checks of Eq. 9; the shortest-displacement baseline π_SL on the same graph; and the
//! N_dis search that grows the discretisation until every tolerance holds.

use super::checks::{GivenSamples, Verification, WrenchRow};
use super::edges::{EdgeContext, EnergyGraph, RejectionCounts};
use super::graph::GraphPath;
use super::settings::{PlannerOptions, Tolerances};
use super::solution_space::{SolutionSpace, SolutionSpaceError};
use super::spline::SplineError;
use super::trajectory::{JointSplines, JointTrajectory};
use crate::model::dynamics::Dynamics;
use crate::model::robot::Robot;
use crate::model::target::TargetMotion;

/// Whether an attempt of the N_dis search is no longer needed; once true it stays true.
pub(super) type Abandon<'a> = dyn Fn() -> bool + Sync + 'a;

/// Why no plan came out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The solution space could not be built.
    #[error(transparent)]
    SolutionSpace(#[from] SolutionSpaceError),
    /// No path through the graph.
    #[error(
        "N_dis = {n_dis}: no feasible path: layer {layer} (t = {t_s:.4} s) cannot be reached from layer {}; \
         most edges into it were cut by: {reason} ({counts:?})",
        layer.saturating_sub(1)
    )]
    Disconnected {
        /// N_dis of the attempt.
        n_dis: usize,
        /// The first unreachable layer.
        layer: usize,
        /// Its time (s).
        t_s: f64,
        /// The dominant rejection reason in words.
        reason: &'static str,
        /// Rejections between the two layers.
        counts: RejectionCounts,
    },
    /// The fit failed.
    #[error(transparent)]
    Spline(#[from] SplineError),
}

/// One candidate path with its fitted trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The graph path and its cost.
    pub path: GraphPath,
    /// Largest joint jerk of its spline (rad/s^3).
    pub max_jerk_rad_s3: f64,
    /// Its fitted, resampled trajectory.
    pub trajectory: JointTrajectory,
}

/// A planning attempt at one N_dis.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanAtNdis {
    /// N_dis.
    pub n_dis: usize,
    /// The solution space.
    pub space: SolutionSpace,
    /// The graph (energy and displacement costs).
    pub graph: EnergyGraph,
    /// Step 6's alternatives, by graph cost, the optimum first.
    pub alternatives: Vec<Candidate>,
    /// Index of Step 7's choice π_Opt in `alternatives`.
    pub chosen: usize,
    /// The least-displacement baseline π_SL on the same graph.
    pub baseline_sl: Candidate,
    /// The checks of π_Opt.
    pub verification: Verification,
    /// The planned and given F/T wrench at every sample of π_Opt as its checks computed
    /// them, kept when they passed (the accepted attempt of the search); `None`: not kept,
    /// compute them from the trajectory.
    pub wrench_rows: Option<Vec<WrenchRow>>,
}

impl PlanAtNdis {
    /// π_Opt.
    pub fn optimal(&self) -> &Candidate {
        &self.alternatives[self.chosen]
    }
}

/// A planning attempt before its baseline is fitted.
pub(super) struct Attempt {
    n_dis: usize,
    space: SolutionSpace,
    graph: EnergyGraph,
    alternatives: Vec<Candidate>,
    chosen: usize,
    /// The checks of π_Opt.
    pub(super) verification: Verification,
    /// Their wrench rows, if they passed.
    wrench_rows: Option<Vec<WrenchRow>>,
    /// π_SL, once fitted ([`Attempt::fit_baseline`]); [`Planner::complete`] fits it if not.
    baseline_sl: Option<Result<Candidate, PlanError>>,
}

impl Attempt {
    /// Fits π_SL now with `planner`'s threads (the search does so where the attempt is
    /// accepted, while the other lane stops).
    pub(super) fn fit_baseline(&mut self, planner: &Planner<'_>) {
        self.baseline_sl = Some(planner.baseline(self.n_dis, &self.space, &self.graph, &self.alternatives));
    }
}

/// The error of a disconnected graph, with the rejections that cut it.
fn disconnected(
    n_dis: usize,
    space: &SolutionSpace,
    graph: &EnergyGraph,
    d: super::graph::Disconnected,
) -> PlanError {
    let counts = graph.rejections.get(d.layer.saturating_sub(1)).copied().unwrap_or_default();
    PlanError::Disconnected {
        n_dis,
        layer: d.layer,
        t_s: space.layers.get(d.layer).map_or(0.0, |l| l.t_s),
        reason: counts.dominant(),
        counts,
    }
}

/// The outcome of the N_dis search (Fig. 6), with every attempt's errors (Fig. 11).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutcome {
    /// The accepted attempt (or the last one tried, if none met every tolerance).
    pub plan: PlanAtNdis,
    /// N_dis tried and what came of each: its checks, or why it failed.
    pub sweep: Vec<(usize, Result<Verification, PlanError>)>,
}

impl PlanOutcome {
    /// Whether the plan meets every tolerance and limit.
    pub fn ok(&self) -> bool {
        self.plan.verification.ok()
    }
}

/// The planner for one scenario and robot.
#[derive(Debug, Clone)]
pub struct Planner<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Its dynamics.
    pub dynamics: Dynamics,
    /// The given motion.
    pub motion: &'a TargetMotion,
    /// t_p (s).
    pub t_p_s: f64,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// Options.
    pub options: PlannerOptions,
    /// Threads for the independent evaluations (layers, edges, fits, checks): results are
    /// the same for any count ([`super::par`]); [`Planner::new`] takes the machine's.
    pub threads: usize,
}

/// The N_dis after `n` in the search: about 25 % more, at least one more.
pub fn next_n_dis(n: usize) -> usize {
    (n + 1).max(n.div_ceil(4) + n)
}

impl<'a> Planner<'a> {
    /// A planner.
    pub fn new(
        robot: &'a Robot,
        motion: &'a TargetMotion,
        t_p_s: f64,
        tolerances: Tolerances,
        options: PlannerOptions,
    ) -> Self {
        Self {
            robot,
            dynamics: Dynamics::new(robot),
            motion,
            t_p_s,
            tolerances,
            options,
            threads: super::par::default_threads(),
        }
    }

    /// Stage 1: the solution space at `n_dis` points.
    pub fn solution_space(&self, n_dis: usize) -> Result<SolutionSpace, SolutionSpaceError> {
        SolutionSpace::build_threaded(
            self.robot,
            &self.dynamics,
            self.motion,
            self.t_p_s,
            n_dis,
            self.threads,
        )
    }

    /// Stage 2: every edge, evaluated once.
    pub fn graph(&self, space: &SolutionSpace) -> EnergyGraph {
        match self.graph_unless(space, &|| false) {
            Some(g) => g,
            None => unreachable!("a graph that is never abandoned is always built"),
        }
    }

    /// As [`Planner::graph`], given up once `abandon()` says so.
    fn graph_unless(&self, space: &SolutionSpace, abandon: &Abandon<'_>) -> Option<EnergyGraph> {
        let ctx = EdgeContext {
            robot: self.robot,
            dynamics: &self.dynamics,
            motion: self.motion,
            tolerances: &self.tolerances,
            options: &self.options,
        };
        EnergyGraph::build_unless(&ctx, space, self.threads, abandon)
    }

    /// The fitted candidate of a graph path.
    pub fn candidate(&self, space: &SolutionSpace, path: GraphPath) -> Result<Candidate, SplineError> {
        let splines = JointSplines::through(space, &path.nodes)?;
        Ok(Candidate {
            max_jerk_rad_s3: splines.max_jerk(),
            trajectory: splines.sample(&self.dynamics, self.options.n_traj),
            path,
        })
    }

    /// Step 7: among the alternatives whose fitted energy is within `energy_tolerance` of
    /// the least, the one with the smallest maximum jerk (ties: the cheaper).
    pub fn choose(&self, alternatives: &[Candidate]) -> usize {
        let least = alternatives.iter().map(|c| c.trajectory.energy_j).fold(f64::INFINITY, f64::min);
        let bound = least * (1.0 + self.options.energy_tolerance);
        (0..alternatives.len())
            .filter(|&i| alternatives[i].trajectory.energy_j <= bound)
            .min_by(|&a, &b| {
                let (x, y) = (&alternatives[a], &alternatives[b]);
                x.max_jerk_rad_s3
                    .total_cmp(&y.max_jerk_rad_s3)
                    .then(x.trajectory.energy_j.total_cmp(&y.trajectory.energy_j))
            })
            .unwrap_or(0)
    }

    /// Plans at one N_dis.
    pub fn plan_at(&self, n_dis: usize) -> Result<PlanAtNdis, PlanError> {
        let attempt = self.attempt(n_dis, None)?;
        self.complete(attempt)
    }

    /// Fitted candidates of `paths`, in order, on the planner's threads (the first fit
    /// error by path order, as a sequential loop would return). The splines are cheap; the
    /// N_traj samples (one RNEA each) are what costs, so each trajectory's samples are cut
    /// into one range per thread and every (path, range) is one work item: a handful of
    /// paths then still spreads evenly over the threads.
    fn candidates(
        &self,
        space: &SolutionSpace,
        paths: Vec<GraphPath>,
    ) -> Result<Vec<Candidate>, SplineError> {
        match self.candidates_unless(space, paths, &|| false) {
            Some(r) => r,
            None => unreachable!("fits that are never abandoned always finish"),
        }
    }

    /// As [`Planner::candidates`], given up (`None`) between work items once `abandon()`
    /// says so.
    fn candidates_unless(
        &self,
        space: &SolutionSpace,
        paths: Vec<GraphPath>,
        abandon: &Abandon<'_>,
    ) -> Option<Result<Vec<Candidate>, SplineError>> {
        let splines =
            match paths.iter().map(|p| JointSplines::through(space, &p.nodes)).collect::<Result<Vec<_>, _>>()
            {
                Ok(s) => s,
                Err(e) => return Some(Err(e)),
            };
        let n = self.options.n_traj.max(2);
        let ranges = super::par::chunks(n, self.threads, 128);
        let items: Vec<(usize, std::ops::Range<usize>)> =
            (0..splines.len()).flat_map(|i| ranges.iter().map(move |r| (i, r.clone()))).collect();
        let parts = super::par::map_dynamic(items.len(), self.threads, |k| {
            if abandon() {
                return None;
            }
            let (i, r) = &items[k];
            Some(splines[*i].sample_range(&self.dynamics, n, r.clone()))
        });
        if abandon() {
            return None;
        }
        // Not abandoned: every item was computed (`abandon` stays true once it is).
        let mut parts = parts.into_iter().flatten();
        Some(Ok(paths
            .into_iter()
            .zip(&splines)
            .map(|(path, s)| Candidate {
                path,
                max_jerk_rad_s3: s.max_jerk(),
                trajectory: JointTrajectory::joined(parts.by_ref().take(ranges.len()).collect()),
            })
            .collect()))
    }

    /// Everything of one N_dis but the baseline π_SL, which only the accepted attempt needs.
    pub(super) fn attempt(&self, n_dis: usize, given: Option<&GivenSamples>) -> Result<Attempt, PlanError> {
        match self.attempt_unless(n_dis, given, &|| false) {
            Some(r) => r,
            None => unreachable!("an attempt that is never abandoned always finishes"),
        }
    }

    /// As [`Planner::attempt`], abandoned (`None`) within its stages once `abandon()`
    /// says so: the N_dis search stops an attempt it has started ahead when an earlier one
    /// is accepted. `given`: the given side of the checks, shared by the search's attempts.
    pub(super) fn attempt_unless(
        &self,
        n_dis: usize,
        given: Option<&GivenSamples>,
        abandon: &Abandon<'_>,
    ) -> Option<Result<Attempt, PlanError>> {
        let space = SolutionSpace::build_unless(
            self.robot,
            &self.dynamics,
            self.motion,
            self.t_p_s,
            n_dis,
            self.threads,
            abandon,
        )?;
        let space = match space {
            Ok(s) => s,
            Err(e) => return Some(Err(e.into())),
        };
        let graph = self.graph_unless(&space, abandon)?;
        self.finish_attempt(n_dis, space, graph, given, abandon)
    }

    /// Steps 6–7 and the checks of an attempt whose graph is built.
    fn finish_attempt(
        &self,
        n_dis: usize,
        space: SolutionSpace,
        graph: EnergyGraph,
        given: Option<&GivenSamples>,
        abandon: &Abandon<'_>,
    ) -> Option<Result<Attempt, PlanError>> {
        let disconnected = |d: super::graph::Disconnected| disconnected(n_dis, &space, &graph, d);
        let paths =
            match graph.energy.k_best_by_class_blocking(self.options.k_best, &space.physical_classes()) {
                Ok(p) => p,
                Err(d) => return Some(Err(disconnected(d))),
            };
        let alternatives = match self.candidates_unless(&space, paths, abandon)? {
            Ok(a) => a,
            Err(e) => return Some(Err(e.into())),
        };
        let chosen = self.choose(&alternatives);
        let (verification, rows) = super::checks::verify_keeping_wrench_unless(
            self.robot,
            &self.dynamics,
            self.motion,
            &self.tolerances,
            &alternatives[chosen].trajectory,
            self.threads,
            given,
            abandon,
        )?;
        // Only an accepted attempt's plan file needs them; a rejected one's are freed here,
        // for the next attempt to reuse.
        let wrench_rows = verification.ok().then_some(rows);
        Some(Ok(Attempt {
            n_dis,
            space,
            graph,
            alternatives,
            chosen,
            verification,
            wrench_rows,
            baseline_sl: None,
        }))
    }

    /// The attempt with its baseline π_SL. The displacement graph has the same edges as the
    /// energy graph and the fit the same knot times, so this fails only where the attempt
    /// itself would have.
    pub(super) fn complete(&self, a: Attempt) -> Result<PlanAtNdis, PlanError> {
        let Attempt { n_dis, space, graph, alternatives, chosen, verification, wrench_rows, baseline_sl } = a;
        let baseline_sl =
            baseline_sl.unwrap_or_else(|| self.baseline(n_dis, &space, &graph, &alternatives))?;
        Ok(PlanAtNdis { n_dis, space, graph, alternatives, chosen, baseline_sl, verification, wrench_rows })
    }

    /// π_SL: the least-displacement path on the attempt's graph, fitted. A fit depends on
    /// the path's nodes alone, so where π_SL runs through the same nodes as one of the
    /// alternatives already fitted (on example 1 it is π_Opt itself) that fit is taken
    /// as it is, with π_SL's own graph cost, instead of being computed again.
    fn baseline(
        &self,
        n_dis: usize,
        space: &SolutionSpace,
        graph: &EnergyGraph,
        alternatives: &[Candidate],
    ) -> Result<Candidate, PlanError> {
        let sl = graph.displacement.shortest_path().map_err(|d| disconnected(n_dis, space, graph, d))?;
        if let Some(same) = alternatives.iter().find(|c| c.path.nodes == sl.nodes) {
            return Ok(Candidate {
                path: sl,
                max_jerk_rad_s3: same.max_jerk_rad_s3,
                trajectory: same.trajectory.clone(),
            });
        }
        Ok(self.candidates(space, vec![sl])?.remove(0))
    }

    /// The N_dis values the search of Fig. 6 may try, in order.
    pub fn n_dis_steps(&self) -> Vec<usize> {
        let mut v = Vec::new();
        let mut n = self.options.n_dis_start;
        while n <= self.options.n_dis_max {
            v.push(n);
            n = next_n_dis(n);
        }
        v
    }

    /// Fig. 6: from N_d0 grow N_dis until every tolerance holds or `n_dis_max` is passed.
    pub fn plan(&self) -> Result<PlanOutcome, PlanError> {
        self.plan_with_progress(|_| {})
    }

    /// As [`Planner::plan`], calling `before_attempt(n_dis)` before each attempt, in the
    /// search's order (for a progress display; the planner itself never touches a clock or
    /// a terminal). With more than one thread the attempts run ahead of the search
    /// ([`super::search`]); the outcome is the same.
    pub fn plan_with_progress(&self, before_attempt: impl FnMut(usize)) -> Result<PlanOutcome, PlanError> {
        super::search::search(self, before_attempt)
    }

    /// Plans at a fixed N_dis, without the search.
    pub fn plan_fixed(&self, n_dis: usize) -> Result<PlanOutcome, PlanError> {
        let plan = self.plan_at(n_dis)?;
        Ok(PlanOutcome { sweep: vec![(n_dis, Ok(plan.verification.clone()))], plan })
    }
}
