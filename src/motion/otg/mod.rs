//! Ruckig-style time-optimal jerk-limited online trajectory generation, written from the
//! method of Berscheid & Kröger, "Jerk-limited Real-time Trajectory Generation with Arbitrary
//! Target States", RSS 2021 (not from its code).
//!
//! Per DOF a profile is a list of constant-jerk phases (`profile`); the time-optimal one is
//! found in closed form by `position` (Step 1, or `velocity` for the velocity interface) after
//! an out-of-limit start has been braked (`brake`); Step 1 also gives the blocked duration
//! intervals, `step2` the profile of a prescribed duration, and `trajectory` synchronises all
//! DOFs to the earliest duration none blocks. `generator` is the allocation-free per-cycle API.

pub mod bracket;
pub mod brake;
pub mod durations;
pub mod error;
pub mod generator;
pub mod phase;
pub mod polys;
pub mod position;
pub mod profile;
pub mod roots;
pub mod step2;
pub mod step2_cruise;
pub mod step2_hold;
pub mod trajectory;
pub mod vc;
pub mod velocity;

pub use error::OtgError;
pub use generator::{Otg, OutputParameter, Status};
pub use position::DofLimits;
pub use profile::{Extrema, Phase, Profile, State};
pub use trajectory::{Calculator, InputParameter, Interface, Synchronization, Trajectory, calculate};
