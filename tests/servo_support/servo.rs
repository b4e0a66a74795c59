//! The servo both allocation tests drive: 1 kHz, warn on F/T and tracking, stop when stale,
//! with the sine plan loaded.

use orbitrig::model::robot::{N_JOINTS, Robot};
use orbitrig::motion::limits::SetpointLimits;
use orbitrig::runtime::config::{MonitorConfig, Reaction};
use orbitrig::runtime::servo::{Servo, ServoCommand, ServoSettings};

use super::sine::{SinePlan, sine_plan};

/// Servo period (s).
const DT_S: f64 = 1e-3;

/// A servo with the 101-sample sine plan loaded, tracking alarm at `tracking_max_rad`, and
/// the middle of every joint range (rad).
pub fn loaded_servo(robot: &Robot, tracking_max_rad: f64) -> (Servo, [f64; N_JOINTS]) {
    let SinePlan { plan, mid_rad, .. } = sine_plan(robot, 101);
    let monitors = MonitorConfig {
        ft_reaction: Reaction::Warn,
        ft_cycles: 1,
        ft_allowance_force_n: 0.0,
        ft_allowance_torque_nm: 0.0,
        tracking_max_rad,
        tracking_reaction: Reaction::Warn,
        tracking_lag_cycles: 0,
        stale_cycles: 20,
        stale_reaction: Reaction::Stop,
    };
    let settings = ServoSettings {
        period_s: DT_S,
        approach_scale: 0.5,
        stop_scale: 1.0,
        limits: SetpointLimits::new(robot.limits, 0.01, DT_S),
        monitors,
    };
    let mut servo = Servo::new(settings).unwrap();
    servo.command(ServoCommand::Load(Box::new(plan))).unwrap();
    (servo, mid_rad)
}
