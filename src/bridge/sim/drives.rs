//! The simulated controller's axis drives: the commanded position (`ASPos` = RSI start
//! position + `AK`) is followed at no more than each axis's maximum speed, and the
//! measured position (`AIPos`) trails the speed-limited setpoint by a fixed number of IPO
//! cycles — the following error a real servo shows. Axis positions in degrees.
//!
//! The drives are the simulation's physics, so they also know how fast the robot moves:
//! [`Drives::motion`] gives velocity and acceleration at the `AIPos` instant from the
//! measured positions on the IPO grid, by central differences when the trail already holds
//! the next measured position (lag ≥ 1 cycle), else by backward ones (a cycle late). A
//! simulated sensor reads the wrench of that motion, as a real one feels the robot's real
//! acceleration — it does not have to estimate it from positions.

use std::collections::VecDeque;

/// Drive model of six axes.
#[derive(Debug, Clone)]
pub struct Drives {
    /// Maximum axis speed (deg/s).
    speed_deg_s: [f64; 6],
    /// IPO cycle (s).
    cycle_s: f64,
    /// The interpolator's speed-limited setpoint (deg).
    setpoint_deg: [f64; 6],
    /// Setpoints not yet reached by the measured position, oldest first; its front is `AIPos`.
    trail: VecDeque<[f64; 6]>,
    /// Whether the last step had to cut an axis's speed.
    limited: bool,
    /// `AIPos` one and two cycles ago (deg).
    previous_deg: [[f64; 6]; 2],
}

/// The measured motion of the six axes at the `AIPos` instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMotion {
    /// Position (deg).
    pub position_deg: [f64; 6],
    /// Velocity (deg/s).
    pub velocity_deg_s: [f64; 6],
    /// Acceleration (deg/s²).
    pub acceleration_deg_s2: [f64; 6],
}

impl Drives {
    /// Drives standing at `axes_deg`, following `lag_cycles` cycles behind the setpoint.
    pub fn new(axes_deg: [f64; 6], speed_deg_s: [f64; 6], cycle_s: f64, lag_cycles: usize) -> Self {
        let trail = std::iter::repeat_n(axes_deg, lag_cycles + 1).collect();
        Self {
            speed_deg_s,
            cycle_s,
            setpoint_deg: axes_deg,
            trail,
            limited: false,
            previous_deg: [axes_deg; 2],
        }
    }

    /// One IPO cycle toward `commanded_deg`: each axis moves at most `speed · cycle`.
    pub fn step(&mut self, commanded_deg: &[f64; 6]) {
        self.limited = false;
        for i in 0..6 {
            let max_step = self.speed_deg_s[i] * self.cycle_s;
            let want = commanded_deg[i] - self.setpoint_deg[i];
            let step = want.clamp(-max_step, max_step);
            if step != want {
                self.limited = true;
            }
            self.setpoint_deg[i] += step;
        }
        self.previous_deg = [self.actual_deg(), self.previous_deg[0]];
        self.trail.pop_front();
        self.trail.push_back(self.setpoint_deg);
    }

    /// Velocity and acceleration at the `AIPos` instant: central differences over the
    /// previous, the current and the next measured position when the trail holds the next
    /// one (O(T²) on a smooth motion), backward differences otherwise.
    pub fn motion(&self) -> AxisMotion {
        let now = self.actual_deg();
        let t = self.cycle_s;
        let [prev, prev2] = self.previous_deg;
        let (velocity_deg_s, acceleration_deg_s2) = match self.trail.get(1) {
            Some(next) => (
                std::array::from_fn(|i| (next[i] - prev[i]) / (2.0 * t)),
                std::array::from_fn(|i| (next[i] - 2.0 * now[i] + prev[i]) / (t * t)),
            ),
            None => (
                std::array::from_fn(|i| (now[i] - prev[i]) / t),
                std::array::from_fn(|i| (now[i] - 2.0 * prev[i] + prev2[i]) / (t * t)),
            ),
        };
        AxisMotion { position_deg: now, velocity_deg_s, acceleration_deg_s2 }
    }

    /// The measured axis positions (`AIPos`, deg).
    pub fn actual_deg(&self) -> [f64; 6] {
        // `trail` always holds lag_cycles + 1 >= 1 entries.
        self.trail.front().copied().unwrap_or(self.setpoint_deg)
    }

    /// Whether the last step was speed-limited on some axis.
    pub fn speed_limited(&self) -> bool {
        self.limited
    }

    /// Stop where the robot is (drives off): the setpoint and the trail collapse onto the
    /// measured position, as brakes would hold it.
    pub fn brake(&mut self) {
        let at = self.actual_deg();
        self.setpoint_deg = at;
        for s in self.trail.iter_mut() {
            *s = at;
        }
        self.previous_deg = [at; 2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_at_the_speed_limit_then_settles() {
        let mut d = Drives::new([0.0; 6], [100.0; 6], 0.004, 1);
        let target = [2.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        d.step(&target);
        // One cycle of lag: nothing measured yet, but the setpoint moved 0.4 deg.
        assert_eq!(d.actual_deg()[0], 0.0);
        assert!(d.speed_limited());
        d.step(&target);
        assert!((d.actual_deg()[0] - 0.4).abs() < 1e-12);
        assert!((d.actual_deg()[1] + 0.4).abs() < 1e-12);
        for _ in 0..10 {
            d.step(&target);
        }
        assert!((d.actual_deg()[0] - 2.0).abs() < 1e-12);
        assert!((d.actual_deg()[1] + 1.0).abs() < 1e-12);
        assert!(!d.speed_limited());
    }

    /// On a motion sampled on the IPO grid, central differences are exact for a quadratic
    /// and backward ones (no lag) give the previous cycle's velocity and the acceleration.
    #[test]
    fn motion_is_the_measured_velocity_and_acceleration() {
        let cycle = 0.004;
        let (v0, a) = (30.0, 500.0); // deg/s, deg/s²
        let x = |k: usize| {
            let t = k as f64 * cycle;
            [v0 * t + 0.5 * a * t * t, -2.0 * t, 0.0, 0.0, 0.0, 1.0]
        };
        for lag in [0usize, 1, 3] {
            let mut d = Drives::new(x(0), [1e6; 6], cycle, lag);
            for k in 1..=20 {
                d.step(&x(k));
            }
            // AIPos is the setpoint of `lag` cycles ago: sample 20 - lag.
            let m = d.motion();
            let k = 20 - lag;
            let t = k as f64 * cycle;
            assert!((m.position_deg[0] - x(k)[0]).abs() < 1e-9);
            let v_expected = if lag == 0 { v0 + a * (t - 0.5 * cycle) } else { v0 + a * t };
            assert!((m.velocity_deg_s[0] - v_expected).abs() < 1e-6, "lag {lag}: {:?}", m.velocity_deg_s);
            assert!((m.velocity_deg_s[1] + 2.0).abs() < 1e-9);
            assert!((m.acceleration_deg_s2[0] - a).abs() < 1e-6, "lag {lag}: {:?}", m.acceleration_deg_s2);
            assert!(m.acceleration_deg_s2[1].abs() < 1e-6);
            d.brake();
            let m = d.motion();
            assert!(m.velocity_deg_s.iter().chain(&m.acceleration_deg_s2).all(|v| *v == 0.0));
        }
    }
}
