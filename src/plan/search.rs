//! The N_dis search of Fig. 6: from N_d0, grow N_dis by about 25 % ([`super::next_n_dis`])
//! until every tolerance holds or `n_dis_max` is passed; every attempt is recorded.
//!
//! Each attempt is a pure function of its N_dis, and the attempts are cheap but many
//! (Example 1 tries 20, 25, 32, 40, 50), so with more than one thread the search runs
//! [`SEARCH_LANES`] attempts at once, each on its own share of the threads, instead of
//! spreading every stage of one attempt over them: a handful of thread joins for the
//! whole search instead of several per attempt, and a stage never waits for a thread the
//! machine has not scheduled (on a loaded machine the per-stage joins made the search
//! slower on two threads than on one). The results are consumed in the search's order,
//! exactly as the sequential loop would: the first accepted attempt (or an unreachable
//! pose) ends it, and attempts started beyond it are abandoned and forgotten. The outcome
//! is the same for any thread count. The attempts share one thing: the given side of
//! their checks ([`super::checks::GivenSamples`]), which depends only on the sample times
//! that all their trajectories have in common.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::checks::GivenSamples;
use super::planner::{Attempt, PlanError, PlanOutcome, Planner};
use super::solution_space::SolutionSpaceError;

/// Attempts in flight at once: the one the search is waiting for and the next, which it
/// needs unless the first is accepted.
pub const SEARCH_LANES: usize = 2;

/// What the search does with one attempt's result, in order.
enum Step {
    /// Record it and go on.
    Next,
    /// Accepted: the search ends here.
    Done,
    /// An unreachable pose: no more points make it reachable; the search fails.
    Fail(PlanError),
}

/// Whether an attempt's result ends the search: it is accepted, or its pose is
/// unreachable (more points do not make it reachable).
fn ends_search(r: &Result<Attempt, PlanError>) -> bool {
    match r {
        Ok(p) => p.verification.ok(),
        Err(e) => matches!(e, PlanError::SolutionSpace(SolutionSpaceError::Unreachable { .. })),
    }
}

/// The search's bookkeeping, fed with the attempts' results in order.
#[derive(Default)]
struct Sweep {
    sweep: Vec<(usize, Result<super::checks::Verification, PlanError>)>,
    last: Option<Attempt>,
    last_err: Option<PlanError>,
}

impl Sweep {
    fn take(&mut self, n: usize, r: Result<Attempt, PlanError>) -> Step {
        match r {
            Ok(p) => {
                let ok = p.verification.ok();
                self.sweep.push((n, Ok(p.verification.clone())));
                self.last = Some(p);
                if ok { Step::Done } else { Step::Next }
            }
            Err(e @ PlanError::SolutionSpace(SolutionSpaceError::Unreachable { .. })) => Step::Fail(e),
            Err(e) => {
                self.sweep.push((n, Err(e.clone())));
                self.last_err = Some(e);
                Step::Next
            }
        }
    }

    /// The outcome: the last attempt made (the accepted one if any) with its baseline.
    fn outcome(self, planner: &Planner<'_>) -> Result<PlanOutcome, PlanError> {
        match self.last {
            Some(attempt) => Ok(PlanOutcome { plan: planner.complete(attempt)?, sweep: self.sweep }),
            None => Err(self.last_err.unwrap_or(PlanError::SolutionSpace(SolutionSpaceError::TooFewPoints(
                planner.options.n_dis_start,
            )))),
        }
    }
}

/// Fig. 6 for `planner`, calling `before_attempt(n_dis)` before each attempt's result is
/// taken, in order.
pub(super) fn search(
    planner: &Planner<'_>,
    mut before_attempt: impl FnMut(usize),
) -> Result<PlanOutcome, PlanError> {
    let steps = planner.n_dis_steps();
    let lanes = planner.threads.min(SEARCH_LANES).min(steps.len());
    let mut sweep = Sweep::default();
    // The checks' given side at the trajectories' sample times, the same for every attempt.
    let given = GivenSamples::default();
    if lanes <= 1 {
        for &n in &steps {
            before_attempt(n);
            match sweep.take(n, planner.attempt(n, Some(&given))) {
                Step::Next => {}
                Step::Done => break,
                Step::Fail(e) => return Err(e),
            }
        }
        return sweep.outcome(planner);
    }
    // Each lane plans its attempts on its share of the threads.
    let lane = Planner { threads: (planner.threads / lanes).max(1), ..planner.clone() };
    // The next step to start, and the last one still needed (everything beyond an accepted
    // or failed attempt is abandoned).
    let next = AtomicUsize::new(0);
    let needed = AtomicUsize::new(steps.len() - 1);
    let (done_tx, done_rx) = crossbeam_channel::unbounded();
    std::thread::scope(|scope| {
        for _ in 0..lanes {
            let (lane, steps, next, needed, given, done_tx) =
                (&lane, &steps, &next, &needed, &given, done_tx.clone());
            scope.spawn(move || {
                loop {
                    // Relaxed: the counters order nothing but themselves.
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i > needed.load(Ordering::Relaxed) {
                        return;
                    }
                    let abandon = || i > needed.load(Ordering::Relaxed);
                    let Some(mut r) = lane.attempt_unless(steps[i], Some(given), &abandon) else { return };
                    // An accepted attempt or an unreachable pose ends the search at `i`
                    // whatever the earlier attempts give, so nothing after it is needed:
                    // the other lane stops now, not once the search has taken every
                    // earlier result (on two busy cores that thread may wait its turn),
                    // and the accepted attempt's baseline is fitted here on every thread.
                    if ends_search(&r) {
                        needed.fetch_min(i, Ordering::Relaxed);
                        if let Ok(a) = &mut r {
                            a.fit_baseline(planner);
                        }
                    }
                    if done_tx.send((i, r)).is_err() {
                        return;
                    }
                }
            });
        }
        drop(done_tx);
        // Results arrive in any order; they are taken in the search's.
        let mut arrived = BTreeMap::new();
        for (k, &n) in steps.iter().enumerate() {
            before_attempt(n);
            let r = loop {
                if let Some(r) = arrived.remove(&k) {
                    break r;
                }
                match done_rx.recv() {
                    Ok((i, r)) => {
                        arrived.insert(i, r);
                    }
                    // Every lane has stopped early: only a panic in one does that, and the
                    // scope passes it on when it ends.
                    Err(_) => return sweep.outcome(planner),
                }
            };
            match sweep.take(n, r) {
                Step::Next => {}
                Step::Done => {
                    needed.store(k, Ordering::Relaxed);
                    break;
                }
                Step::Fail(e) => {
                    needed.store(k, Ordering::Relaxed);
                    return Err(e);
                }
            }
        }
        // The accepted attempt's baseline is fitted by now (or, after an earlier
        // unreachable pose, is not needed).
        sweep.outcome(planner)
    })
}

#[cfg(test)]
mod tests {
    use crate::config::robot::load_robot;
    use crate::config::scenario::load_scenario;
    use crate::plan::Planner;

    #[test]
    fn the_search_is_the_same_for_any_thread_count() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/scenarios/example1.toml");
        let s = load_scenario(std::path::Path::new(path)).unwrap();
        let robot = load_robot(&s.robot_file).unwrap();
        let mut planner = Planner::new(&robot, &s.motion, s.t_p_s, s.tolerances, s.planner);
        planner.threads = 1;
        let mut seen = Vec::new();
        let one = planner.plan_with_progress(|n| seen.push(n)).unwrap();
        // Example 1 is accepted after several attempts, so lanes run ahead and are abandoned.
        assert!(one.sweep.len() > 2 && one.ok());
        assert_eq!(seen, one.sweep.iter().map(|(n, _)| *n).collect::<Vec<_>>());
        for threads in [2, 3, 4] {
            planner.threads = threads;
            let mut again = Vec::new();
            assert_eq!(planner.plan_with_progress(|n| again.push(n)).unwrap(), one, "{threads} threads");
            assert_eq!(again, seen);
        }
    }
}
