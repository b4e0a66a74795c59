//! The energy-optimal planner (the paper's §4): solution space, directed energy graph,
//! exact and k-best search, fitting, checks and reports. Pure computation: no clock, no
//! file; independent evaluations may run on scoped threads ([`par`]) with results that do
//! not depend on the thread count.

pub mod branches;
pub mod checks;
pub mod edges;
pub mod graph;
pub mod par;
pub mod placement;
pub mod planner;
pub mod report;
pub mod search;
pub mod settings;
pub mod singular;
pub mod solution_space;
pub mod spline;
pub mod trajectory;

pub use graph::{Disconnected, GraphPath, LayeredGraph};
pub use planner::{Candidate, PlanAtNdis, PlanError, PlanOutcome, Planner};
pub use settings::{PlannerOptions, Tolerances};
