//! The online trajectory generator (`orbitrig::motion::otg`): edge cases, the minimal duration
//! against an independent LP, phase synchronisation, random cases, step 1 against the
//! exhaustive enumeration, `orbitrig otg --batch`, out-of-limit starts (`outside_starts`,
//! against Ruckig's figures where issue 15 quotes them) and the velocity interface's
//! reachable durations (`velocity_durations`). Its allocation test is in `tests/alloc/`.

mod common;

mod cli;
mod edge;
mod optimality;
mod outside_starts;
mod phase;
mod random;
mod step1;
mod time_outside;
mod velocity_durations;

/// Case count of the random suites: `OTG_CASES`, or the default.
fn cases(default: usize) -> usize {
    std::env::var("OTG_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// `check(k, case)` for every case on the machine's cores (case k on thread k mod threads),
/// with the per-thread results in a Vec. The cases are drawn first, in order, so the RNG's
/// sequence (and every case) is the same as a sequential loop's; an assertion failing on a
/// thread fails the test with its own message.
fn on_all_cores<C: Sync, R: Send>(cases: &[C], check: impl Fn(usize, &C) -> R + Sync) -> Vec<Vec<R>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8);
    std::thread::scope(|s| {
        let check = &check;
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || (t..cases.len()).step_by(threads).map(|k| check(k, &cases[k])).collect())
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
    })
}
