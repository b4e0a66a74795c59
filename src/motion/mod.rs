//! Motion generation for the servo thread: interpolation of the plan at the servo rate,
//! the Ruckig-style jerk-limited online trajectory generator, and the check of a setpoint
//! stream against the robot's limits (the daemon's and every bridge's).

pub mod interpolate;
pub mod limits;
pub mod otg;
