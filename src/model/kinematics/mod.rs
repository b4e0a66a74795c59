//! Forward kinematics, geometric Jacobian and its derivative, closed-form inverse
//! kinematics with every branch, and singularity classes (the paper's Eq. 4–7, §4.1).

pub mod fk;
pub mod ik;
pub mod jacobian;
pub mod singularity;

pub use fk::{Frames, dh_transform};
pub use ik::{
    Branch, Elbow, IkError, IkSolution, IkSolutions, Shoulder, Wrist, WristCombination, WristFamily,
};
pub use singularity::{SingularityClass, SingularityMeasures};
