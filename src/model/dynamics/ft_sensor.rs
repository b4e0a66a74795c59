//! The six-axis force/torque sensor between flange and SITS (Eq. 9 and 11).
//!
//! Sign convention (ours, the paper's Eq. 11 being the static case): the sensor reads the
//! wrench the SITS exerts **on the sensor**, in the sensor frame, the torque taken about
//! the sensor origin. From the SITS's Newton–Euler equations, with r from the sensor
//! origin to the centroid:
//!
//! ```text
//! f = m (g − a_c)
//! n = r × f − (I_c α + ω × I_c ω)
//! ```
//!
//! At rest this is the SITS's weight and its moment about the sensor, rotated into the
//! sensor frame. The paper's Eq. 11, `(f, τ) = ((−G, 0, 0), −r_c × f)`, is the static case
//! for a pose with x6 pointing up and the sensor at the flange origin: our force is the
//! same, our torque `r_c × f` has the opposite sign (the paper's is the moment the sensor
//! exerts on the SITS, ours the moment the SITS exerts on the sensor). Eq. 9 compares two
//! readings of one convention, so the choice does not change any error.

use nalgebra::{IsometryMatrix3, Rotation3, Vector3};

use super::rnea::{Dynamics, FlangeMotion};
use crate::model::robot::{JointVector, RigidBody, Robot};

/// A force/torque reading (the paper's ^IT M), sensor frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force (N).
    pub force_n: Vector3<f64>,
    /// Torque about the sensor origin (N m).
    pub torque_nm: Vector3<f64>,
}

/// The sensor reading for a SITS with the given motion: the core of both
/// [`wrench_from_motion`] and [`Dynamics::wrench_from_joints`].
fn sensor_wrench(
    payload: &RigidBody,
    ft_sensor: &IsometryMatrix3<f64>,
    gravity_ground_m_s2: &Vector3<f64>,
    flange_rotation_ground: &Rotation3<f64>,
    centroid_acc_ground: &Vector3<f64>,
    omega_ground: &Vector3<f64>,
    alpha_ground: &Vector3<f64>,
) -> Wrench {
    // Into flange (= SITS) axes, where the inertia tensor is constant.
    let to_flange = flange_rotation_ground.inverse();
    sensor_wrench_flange(
        payload,
        ft_sensor,
        &(to_flange * omega_ground),
        &(to_flange * alpha_ground),
        &(to_flange * (gravity_ground_m_s2 - centroid_acc_ground)),
    )
}

/// The sensor reading from the SITS's motion in flange (= SITS) axes: ω, α and g − a_c
/// (gravity minus the centroid's acceleration). The common core of [`sensor_wrench`] and
/// [`Dynamics::torques_and_wrench`], whose gravity-trick recursion yields a_c − g directly.
#[inline(always)]
pub(super) fn sensor_wrench_flange(
    payload: &RigidBody,
    ft_sensor: &IsometryMatrix3<f64>,
    omega: &Vector3<f64>,
    alpha: &Vector3<f64>,
    gravity_minus_centroid_acc: &Vector3<f64>,
) -> Wrench {
    let f = gravity_minus_centroid_acc * payload.mass_kg;
    let i = &payload.inertia_kgm2;
    let euler = i * alpha + omega.cross(&(i * omega));
    let r = payload.com_m - ft_sensor.translation.vector;
    let n = r.cross(&f) - euler;
    let to_sensor = ft_sensor.rotation.inverse();
    Wrench { force_n: to_sensor * f, torque_nm: to_sensor * n }
}

/// The sensor reading for a given SITS motion (the paper's ^IT M_IT): flange (= SIT)
/// rotation, centroid acceleration, angular velocity and acceleration, all in the
/// ground frame, exactly what the target-motion model provides.
pub fn wrench_from_motion(
    robot: &Robot,
    flange_rotation_ground: &Rotation3<f64>,
    centroid_acc_ground: &Vector3<f64>,
    omega_ground: &Vector3<f64>,
    alpha_ground: &Vector3<f64>,
) -> Wrench {
    sensor_wrench(
        &robot.payload,
        &robot.ft_sensor,
        &robot.gravity_m_s2,
        flange_rotation_ground,
        centroid_acc_ground,
        omega_ground,
        alpha_ground,
    )
}

/// The sensor reading along a joint trajectory (the paper's ^IT M_ITa). Builds the
/// [`Dynamics`] each call; in a loop use [`Dynamics::wrench_from_joints`].
pub fn wrench_from_joints(robot: &Robot, q: &JointVector, qd: &JointVector, qdd: &JointVector) -> Wrench {
    Dynamics::new(robot).wrench_from_joints(q, qd, qdd)
}

impl Dynamics {
    /// The sensor reading at joint state (q, q̇, q̈): the flange motion from the outward
    /// Newton–Euler recursion, then the SITS's Newton–Euler equations.
    pub fn wrench_from_joints(&self, q: &JointVector, qd: &JointVector, qdd: &JointVector) -> Wrench {
        self.wrench_of(&self.flange_motion(q, qd, qdd))
    }

    /// The sensor reading for the flange motion `m` (the SITS's Newton–Euler equations).
    pub fn wrench_of(&self, m: &FlangeMotion) -> Wrench {
        sensor_wrench(
            &self.payload,
            &self.ft_sensor,
            &self.gravity_ground_m_s2,
            &m.rotation_ground,
            &m.centroid_acc_ground,
            &m.omega_ground,
            &m.alpha_ground,
        )
    }
}

/// One of the six sensor axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WrenchAxis {
    /// Force along x.
    Fx,
    /// Force along y.
    Fy,
    /// Force along z.
    Fz,
    /// Torque about x.
    Mx,
    /// Torque about y.
    My,
    /// Torque about z.
    Mz,
}

impl WrenchAxis {
    /// All axes, forces first.
    pub const ALL: [WrenchAxis; 6] = [Self::Fx, Self::Fy, Self::Fz, Self::Mx, Self::My, Self::Mz];

    /// Whether this is a force axis (else a torque axis).
    pub fn is_force(self) -> bool {
        matches!(self, Self::Fx | Self::Fy | Self::Fz)
    }
}

/// The worst axis of a [`WrenchError`] measured against γ_M.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorstAxis {
    /// Which axis.
    pub axis: WrenchAxis,
    /// Its absolute error (N or N m).
    pub abs_error: f64,
    /// Its error relative to the given reading (see [`WrenchError::rel`]).
    pub rel_error: f64,
    /// `abs_error / γ` of its kind: above 1 violates Eq. 9.
    pub ratio_to_tolerance: f64,
}

/// Error of a planned sensor reading (^IT M_ITa) against the given one (^IT M_IT), per
/// axis (Eq. 9).
///
/// γ_M carries units (0.05 N, 0.015 N m) and the paper reports its errors in N and N m,
/// so [`WrenchError::within`] checks the absolute error per axis; the relative error of
/// Eq. 9's literal form is kept for reporting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchError {
    /// |planned − given| per force axis (N).
    pub abs_force_n: Vector3<f64>,
    /// |planned − given| per torque axis (N m).
    pub abs_torque_nm: Vector3<f64>,
    /// abs / |given| per force axis (0 if both are 0, infinite if only the given is 0).
    pub rel_force: Vector3<f64>,
    /// abs / |given| per torque axis (same rule).
    pub rel_torque: Vector3<f64>,
}

fn relative(abs: f64, given: f64) -> f64 {
    if abs == 0.0 {
        0.0
    } else if given == 0.0 {
        f64::INFINITY
    } else {
        abs / given.abs()
    }
}

impl WrenchError {
    /// Error of `planned` against `given`.
    pub fn between(planned: &Wrench, given: &Wrench) -> Self {
        let abs_force_n = (planned.force_n - given.force_n).abs();
        let abs_torque_nm = (planned.torque_nm - given.torque_nm).abs();
        Self {
            abs_force_n,
            abs_torque_nm,
            rel_force: abs_force_n.zip_map(&given.force_n, relative),
            rel_torque: abs_torque_nm.zip_map(&given.torque_nm, relative),
        }
    }

    /// Absolute and relative error of one axis.
    pub fn axis(&self, axis: WrenchAxis) -> (f64, f64) {
        let k = WrenchAxis::ALL.iter().position(|&a| a == axis).unwrap_or(0);
        if k < 3 {
            (self.abs_force_n[k], self.rel_force[k])
        } else {
            (self.abs_torque_nm[k - 3], self.rel_torque[k - 3])
        }
    }

    /// Whether every axis is within γ_M: forces within `gamma_force_n`, torques within
    /// `gamma_torque_nm` (false if any error is NaN).
    pub fn within(&self, gamma_force_n: f64, gamma_torque_nm: f64) -> bool {
        self.abs_force_n.iter().all(|e| *e <= gamma_force_n)
            && self.abs_torque_nm.iter().all(|e| *e <= gamma_torque_nm)
    }

    /// The axis whose error is largest relative to its tolerance (a NaN error counts as worst).
    pub fn worst(&self, gamma_force_n: f64, gamma_torque_nm: f64) -> WorstAxis {
        let mut worst: Option<WorstAxis> = None;
        for axis in WrenchAxis::ALL {
            let (abs_error, rel_error) = self.axis(axis);
            let gamma = if axis.is_force() { gamma_force_n } else { gamma_torque_nm };
            let ratio = abs_error / gamma;
            let ratio_to_tolerance = if ratio.is_nan() { f64::INFINITY } else { ratio };
            let candidate = WorstAxis { axis, abs_error, rel_error, ratio_to_tolerance };
            if worst.is_none_or(|w| ratio_to_tolerance > w.ratio_to_tolerance) {
                worst = Some(candidate);
            }
        }
        // ALL is non-empty, so `worst` is set.
        worst.unwrap_or(WorstAxis {
            axis: WrenchAxis::Fx,
            abs_error: 0.0,
            rel_error: 0.0,
            ratio_to_tolerance: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wrench(f: [f64; 3], n: [f64; 3]) -> Wrench {
        Wrench { force_n: Vector3::from(f), torque_nm: Vector3::from(n) }
    }

    #[test]
    fn error_per_axis_against_gamma_m() {
        let given = wrench([0.0, 2.0, -271.26], [1.0, 0.0, 0.5]);
        let planned = wrench([0.01, 2.04, -271.26], [1.0, 0.02, 0.5]);
        let e = WrenchError::between(&planned, &given);
        // 0.04 N < 0.05 N but 0.02 N m > 0.015 N m (γ_M of Table 1).
        assert!(!e.within(0.05, 0.015));
        assert!(e.within(0.05, 0.025));
        let w = e.worst(0.05, 0.015);
        assert_eq!(w.axis, WrenchAxis::My);
        assert!((w.abs_error - 0.02).abs() < 1e-12);
        assert!(w.rel_error.is_infinite());
        assert!((e.rel_force[1] - 0.02).abs() < 1e-12);
        assert_eq!(e.rel_force[2], 0.0);
    }

    #[test]
    fn nan_is_never_within() {
        let given = wrench([0.0; 3], [0.0; 3]);
        let planned = wrench([f64::NAN, 0.0, 0.0], [0.0; 3]);
        let e = WrenchError::between(&planned, &given);
        assert!(!e.within(0.05, 0.015));
        assert_eq!(e.worst(0.05, 0.015).axis, WrenchAxis::Fx);
    }
}
