//! Recursive Newton–Euler dynamics with the SITS payload and viscous friction, and the
//! six-axis F/T sensor model (the paper's Eq. 8–11, §3.2).
//!
//! - [`Dynamics`]: precomputed model; [`Dynamics::inverse_dynamics`] gives τ(q, q̇, q̈)
//!   split into rigid-body and friction parts (Eq. 10 plus viscous friction).
//! - [`joint_power_w`]: Σ |τ_i q̇_i|, the integrand of Eq. 8.
//! - [`mechanical_energy`]: kinetic + potential energy from the kinematics alone.
//! - [`wrench_from_motion`], [`wrench_from_joints`], [`WrenchError`]: the sensor reading
//!   for a given SITS motion and for a joint trajectory, and their error against γ_M (Eq. 9, 11).
//! - [`Dynamics::torques_and_wrench`]: τ and the sensor reading from one recursion
//!   ([`TorquesAndWrench`]).

pub mod energy;
pub mod ft_sensor;
pub mod one_pass;
pub mod power;
pub mod rnea;

pub use energy::{MechanicalEnergy, mechanical_energy};
pub use ft_sensor::{WorstAxis, Wrench, WrenchAxis, WrenchError, wrench_from_joints, wrench_from_motion};
pub use one_pass::TorquesAndWrench;
pub use power::joint_power_w;
pub use rnea::{Dynamics, FlangeMotion, FlangeState, JointTorques, combine_bodies};
