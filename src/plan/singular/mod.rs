//! Continuous wrist singularity (§4.4, §5.2–5.3): segmentation of a path into the stages of
//! Fig. 5 ([`segment`]), the coupled solution space and search on Q = q4 ± q6 (Eq. 32, 34;
//! [`coupled`]), and the decoupling of Q into q4 and q6 by minimising F_D (Eq. 35;
//! [`decouple`]) with three methods compared like Table 3: the global optimum by dynamic
//! programming ([`global`]), linear decoupling with a λ sweep (Eq. 33; [`linear`]) and a
//! genetic algorithm ([`genetic`]). Pure computation: the binary times the methods.

mod breed;
pub mod coupled;
pub mod decouple;
pub mod fit;
pub mod ga_fitness;
pub mod genetic;
pub mod global;
pub mod joined;
pub mod linear;
pub mod mixed;
pub mod outcome;
pub mod segment;

pub use coupled::{CoupledError, CoupledLayer, CoupledNode, combined_range, coupled_layers, coupled_path};
pub use decouple::{CoupledStretch, DecoupleError, Decoupled, FdModel};
pub use genetic::{GaResult, GaSettings, genetic};
pub use global::{
    GlobalError, GlobalResult, SplitGrid, dp_optimum, dp_optimum_to, global_optimum, local_refine,
};
pub use linear::{LinearResult, linear_sweep};
pub use outcome::{
    DecouplingRow, SingularCase, SingularPlan, SingularPlanError, SingularSummary, plan_scenario,
    plan_whole_motion, resplit_stretches,
};
pub use segment::{Segment, StageKind, segment};

/// Settings of the singular planner; every value is ours (the paper gives none).
#[derive(Debug, Clone, PartialEq)]
pub struct SingularSettings {
    /// Fraction of Q̇ given to q4 in the probe configuration of the affine torque model
    /// and in the uncoupled joints' power of the coupled search (positions only).
    pub nominal_split: f64,
    /// Range of split fractions σ = q̇4 / Q̇ searched by the DP and the GA.
    pub sigma_range: (f64, f64),
    /// DP grid levels, coarse to fine, nested (2^k m + 1 over the same range, so each grid
    /// contains the previous one and the curve cannot rise); the last is the result (Fig. 16a).
    pub dp_levels: Vec<usize>,
    /// Largest λ of the linear sweep and its step.
    pub lambda_cap: f64,
    /// Step of the λ sweep.
    pub lambda_step: f64,
    /// The GA.
    pub ga: GaSettings,
    /// A run of at least this many wrist-singular samples is a continuous stretch.
    pub min_continuous_samples: usize,
}

impl Default for SingularSettings {
    fn default() -> Self {
        Self {
            nominal_split: 0.5,
            sigma_range: (-0.5, 1.5),
            dp_levels: vec![11, 21, 41, 81, 161],
            lambda_cap: 5.0,
            lambda_step: 0.01,
            ga: GaSettings::default(),
            min_continuous_samples: 3,
        }
    }
}
