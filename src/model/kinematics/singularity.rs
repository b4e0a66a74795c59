//! Singularity classes of the KR60 (the paper's §4.1: "three singular factors extracted
//! from the joint expressions of the Jacobian"). det J factors into
//! a2 · L · sin(u) · (ρ-term) · sin(θ5): the elbow factor sin u (arm stretched or folded),
//! the shoulder factor (wrist centre on axis 1) and the wrist factor sin θ5 (axes 4 and 6
//! collinear).

use super::fk::Frames;
use crate::model::robot::{JointVector, Robot};

/// How far a configuration is from each singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityMeasures {
    /// Angle of q5 from the nearest of 0 and π (rad).
    pub wrist_rad: f64,
    /// Angle of the planar elbow u = θ3 + atan2(d4, a3) from stretched (0) or folded (π) (rad).
    pub elbow_rad: f64,
    /// Horizontal distance of the wrist centre from axis 1 (m).
    pub shoulder_m: f64,
}

/// Which singularities a configuration is in, by the robot's configured thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SingularityClass {
    /// Wrist: axes 4 and 6 (nearly) collinear.
    pub wrist: bool,
    /// Elbow: arm (nearly) stretched or folded.
    pub elbow: bool,
    /// Shoulder: wrist centre (nearly) on axis 1.
    pub shoulder: bool,
}

impl SingularityClass {
    /// Whether any class applies.
    pub fn any(&self) -> bool {
        self.wrist || self.elbow || self.shoulder
    }
}

/// Distance of an angle from the nearest multiple of π.
fn from_multiple_of_pi(x: f64) -> f64 {
    let r = x.rem_euclid(std::f64::consts::PI);
    r.min(std::f64::consts::PI - r)
}

impl Robot {
    /// The three singular factors at `q`.
    pub fn singularity_measures(&self, q: &JointVector) -> SingularityMeasures {
        self.singularity_measures_in(q, &self.fk_frames(q))
    }

    /// [`Robot::singularity_measures`] with the DH frames of `q` already computed (the
    /// solution space needs them for the Jacobian too).
    pub fn singularity_measures_in(&self, q: &JointVector, frames: &Frames) -> SingularityMeasures {
        let theta5 = self.theta(4, q[4]);
        let u = self.theta(2, q[2]) + self.dh[3].d_m.atan2(self.dh[2].a_m);
        // The wrist centre is the origin of frame 4 (d5 = 0); measure it in the base frame.
        let pw = self.base.inverse_transform_point(&frames.origin(4).into());
        SingularityMeasures {
            wrist_rad: from_multiple_of_pi(theta5),
            elbow_rad: from_multiple_of_pi(u),
            shoulder_m: pw.x.hypot(pw.y),
        }
    }

    /// The singularity classes at `q` by the thresholds in `self.singularity`.
    pub fn singularity(&self, q: &JointVector) -> SingularityClass {
        self.singularity_in(q, &self.fk_frames(q))
    }

    /// [`Robot::singularity`] with the DH frames of `q` already computed.
    pub fn singularity_in(&self, q: &JointVector, frames: &Frames) -> SingularityClass {
        let m = self.singularity_measures_in(q, frames);
        let t = &self.singularity;
        SingularityClass {
            wrist: m.wrist_rad < t.wrist_q5_rad,
            elbow: m.elbow_rad < t.elbow_rad,
            shoulder: m.shoulder_m < t.shoulder_m,
        }
    }
}
