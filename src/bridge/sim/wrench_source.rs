//! The wrench the simulated sensor feels: the dynamics model's reading (the SITS's
//! Newton–Euler equations, Eq. 9–11 with `ft_sensor.rs`'s convention) for the simulated
//! robot's measured motion, expressed in the physical sensor's frame.
//!
//! Motion samples (the simulated drives' axis positions, velocities and accelerations on
//! the controller's IPO grid) become q, q̇, q̈ through the robot file's axis mapping.
//! Between samples the state is extrapolated to the record's time with q̇ and q̈ (at most
//! two cycles); without samples for [`STANDING_AFTER_S`] the robot counts as standing.
//!
//! A sample is the robot's state at the controller's time `t_s`, not at the instant the
//! datagram happened to be read: the source maps `t_s` to its own clock by the fastest
//! delivery seen (the smallest arrival − `t_s`), so queueing and scheduling delays of the
//! feed do not shift the reading against the motion (on this VM they reach milliseconds,
//! and at 1 rad/s the wrench of the SITS turns ~0.14 N per ms — three times γ_M).

use std::time::Instant;

use nalgebra::{IsometryMatrix3, Vector6};

use super::motion_feed::MotionSample;
use super::robot_axes::RobotAxes;
use crate::model::dynamics::{Dynamics, Wrench};
use crate::model::robot::JointVector;

/// Motion silence after which the robot counts as standing (s).
pub const STANDING_AFTER_S: f64 = 0.1;

/// A delivery this much slower than the fastest seen, or a controller clock running
/// backwards, means a new controller (a restarted `sim-krc`): the clock mapping restarts (s).
const CLOCK_RESYNC_S: f64 = 0.05;
/// How fast the clock mapping may drift toward slower deliveries (s per sample), so one
/// fast outlier cannot pin it; both simulators read the same monotonic clock.
const CLOCK_CREEP_S: f64 = 1e-7;

/// The simulated robot's motion and the reading it produces.
#[derive(Debug)]
pub struct WrenchSource {
    axes: RobotAxes,
    dynamics: Dynamics,
    /// Physical sensor frame in the model's sensor frame.
    sensor_in_model: IsometryMatrix3<f64>,
    cycle_s: f64,
    q: JointVector,
    qd: JointVector,
    qdd: JointVector,
    /// Origin of the source's own clock.
    epoch: Instant,
    /// Local time (s since `epoch`) minus controller time of the fastest delivery seen.
    clock_offset_s: Option<f64>,
    /// Local time (s since `epoch`) of the newest sample's motion state.
    sample_time_s: Option<f64>,
    last_t_s: f64,
    samples: u64,
}

impl WrenchSource {
    /// A robot standing at `axes_deg` whose motion arrives every `cycle_s`.
    pub fn new(
        axes: RobotAxes,
        sensor_in_model: IsometryMatrix3<f64>,
        axes_deg: [f64; 6],
        cycle_s: f64,
    ) -> Self {
        let dynamics = Dynamics::new(axes.robot());
        let q = axes.q_rad(&axes_deg);
        Self {
            axes,
            dynamics,
            sensor_in_model,
            cycle_s,
            q,
            qd: JointVector::zeros(),
            qdd: JointVector::zeros(),
            epoch: Instant::now(),
            clock_offset_s: None,
            sample_time_s: None,
            last_t_s: f64::NEG_INFINITY,
            samples: 0,
        }
    }

    /// Motion samples taken in.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The newest joint state (q, q̇, q̈) in model coordinates.
    pub fn joint_state(&self) -> (JointVector, JointVector, JointVector) {
        (self.q, self.qd, self.qdd)
    }

    /// Takes in one motion sample received at `now`.
    pub fn push(&mut self, sample: &MotionSample, now: Instant) {
        let arrival_s = now.saturating_duration_since(self.epoch).as_secs_f64();
        let seen = arrival_s - sample.t_s;
        let offset = match self.clock_offset_s {
            Some(o) if sample.t_s > self.last_t_s && seen - o < CLOCK_RESYNC_S => seen.min(o + CLOCK_CREEP_S),
            _ => seen,
        };
        self.clock_offset_s = Some(offset);
        self.sample_time_s = Some(sample.t_s + offset);
        self.last_t_s = sample.t_s;
        let map = &self.axes.robot().axis_map;
        self.q = self.axes.q_rad(&sample.axes_deg);
        self.qd = Vector6::from(map.q_rates_rad_from_axis_rates_deg(&sample.velocity_deg_s));
        self.qdd = Vector6::from(map.q_rates_rad_from_axis_rates_deg(&sample.acceleration_deg_s2));
        self.samples += 1;
    }

    /// The robot's state (q, q̇, q̈) at `now`: the newest sample carried forward from its
    /// controller time (at most two cycles), or standing after [`STANDING_AFTER_S`].
    pub fn state_at(&self, now: Instant) -> (JointVector, JointVector, JointVector) {
        let now_s = now.saturating_duration_since(self.epoch).as_secs_f64();
        let since = self.sample_time_s.map_or(f64::INFINITY, |t| (now_s - t).max(0.0));
        if since > STANDING_AFTER_S {
            (self.q, JointVector::zeros(), JointVector::zeros())
        } else {
            let dt = since.min(2.0 * self.cycle_s);
            (self.q + self.qd * dt + self.qdd * (0.5 * dt * dt), self.qd + self.qdd * dt, self.qdd)
        }
    }

    /// The reading at `now`, in the physical sensor's frame (torque about its origin).
    pub fn wrench_at(&mut self, now: Instant) -> Wrench {
        let (q, qd, qdd) = self.state_at(now);
        let w = self.dynamics.wrench_from_joints(&q, &qd, &qdd);
        in_frame(&w, &self.sensor_in_model)
    }
}

/// A wrench about the model sensor's origin, model axes, re-expressed about the origin
/// of `frame` (given in the model sensor's frame) in `frame`'s axes.
pub fn in_frame(w: &Wrench, frame: &IsometryMatrix3<f64>) -> Wrench {
    let p = frame.translation.vector;
    let torque_about_p = w.torque_nm - p.cross(&w.force_n);
    let to_frame = frame.rotation.inverse();
    Wrench { force_n: to_frame * w.force_n, torque_nm: to_frame * torque_about_p }
}

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::time::Duration;

    use super::*;
    use crate::config::robot::load_robot;

    fn sample(t_s: f64, a1_deg: f64, v1_deg_s: f64) -> MotionSample {
        let mut axes_deg = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];
        axes_deg[0] = a1_deg;
        let mut velocity_deg_s = [0.0; 6];
        velocity_deg_s[0] = v1_deg_s;
        MotionSample { flags: 1, ipoc: 0, t_s, axes_deg, velocity_deg_s, acceleration_deg_s2: [0.0; 6] }
    }

    /// A sample read late (queued while the reader was busy) still stands for the state at
    /// its controller time: the fastest delivery fixes the clock mapping.
    #[test]
    fn a_late_read_sample_counts_at_its_controller_time() {
        let robot =
            load_robot(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config/robots/kr60.toml")).unwrap();
        let a1_sign = robot.axis_map.sign[0];
        let mut src = WrenchSource::new(
            RobotAxes::new(robot),
            IsometryMatrix3::identity(),
            [0.0, -90.0, 90.0, 0.0, 0.0, 0.0],
            0.004,
        );
        let t0 = src.epoch;
        let ms = |x: f64| t0 + Duration::from_secs_f64(x * 1e-3);
        let v = 50.0; // deg/s on A1
        // Delivered 0.2 ms after its controller time 10 ms, then one read 3 ms late.
        src.push(&sample(0.010, 0.5, v), ms(10.2));
        src.push(&sample(0.014, 0.7, v), ms(17.2));
        // At 17.5 ms local the robot is 3.3 ms past the second sample's instant (less the
        // mapping's allowed creep of one sample).
        let (q, qd, _) = src.state_at(ms(17.5));
        let want = (0.7 + v * (3.3e-3 - CLOCK_CREEP_S)).to_radians() * a1_sign;
        assert!((q[0] - want).abs() < 1e-9, "{} vs {want}", q[0]);
        assert!((qd[0] - v.to_radians() * a1_sign).abs() < 1e-12);
        // A restarted controller (its clock starts again) maps afresh.
        src.push(&sample(0.000, 2.0, 0.0), ms(30.0));
        let (q, _, _) = src.state_at(ms(30.0));
        assert!((q[0] - 2f64.to_radians() * a1_sign).abs() < 1e-12);
    }
}
