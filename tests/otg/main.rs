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
