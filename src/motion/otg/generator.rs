//! The real-time interface: `update` once per servo cycle. It recalculates only when the input
//! changed, then samples the trajectory one cycle ahead. No heap allocation.

use super::error::OtgError;
use super::trajectory::{Calculator, InputParameter, Trajectory};

/// Whether the target has been reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Working,
    Finished,
}

/// Result of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputParameter<const N: usize> {
    pub new_position: [f64; N],
    pub new_velocity: [f64; N],
    pub new_acceleration: [f64; N],
    /// Duration of the current trajectory.
    pub duration_s: f64,
    /// Time since the current trajectory started (after this cycle).
    pub time_s: f64,
    /// Whether this cycle recalculated the trajectory.
    pub new_calculation: bool,
}

impl<const N: usize> Default for OutputParameter<N> {
    fn default() -> Self {
        Self {
            new_position: [0.0; N],
            new_velocity: [0.0; N],
            new_acceleration: [0.0; N],
            duration_s: 0.0,
            time_s: 0.0,
            new_calculation: false,
        }
    }
}

/// Online trajectory generator for N DOF with a fixed cycle time.
#[derive(Debug, Clone)]
pub struct Otg<const N: usize> {
    cycle_s: f64,
    last_input: Option<InputParameter<N>>,
    calculator: Calculator<N>,
    trajectory: Trajectory<N>,
    time_s: f64,
}

impl<const N: usize> Otg<N> {
    pub fn new(cycle_s: f64) -> Result<Self, OtgError> {
        if !(cycle_s.is_finite() && cycle_s > 0.0) {
            return Err(OtgError::InvalidCycle(cycle_s));
        }
        Ok(Self {
            cycle_s,
            last_input: None,
            calculator: Calculator::new(),
            trajectory: Trajectory::default(),
            time_s: 0.0,
        })
    }

    pub fn trajectory(&self) -> &Trajectory<N> {
        &self.trajectory
    }

    /// One servo cycle. The caller feeds the output state back as the next current state (or
    /// the measured state); a changed input triggers a recalculation from it.
    pub fn update(
        &mut self,
        input: &InputParameter<N>,
        output: &mut OutputParameter<N>,
    ) -> Result<Status, OtgError> {
        let same = self.last_input.as_ref().is_some_and(|last| {
            let mut a = *last;
            let mut b = *input;
            // The current state moves every cycle; only the target and limits define the task.
            a.current_position = b.current_position;
            a.current_velocity = b.current_velocity;
            a.current_acceleration = b.current_acceleration;
            b.current_position = a.current_position;
            a == b && self.follows(input)
        });
        output.new_calculation = !same;
        if !same {
            self.calculator.calculate_into(input, &mut self.trajectory)?;
            self.last_input = Some(*input);
            self.time_s = 0.0;
        }
        self.time_s += self.cycle_s;
        let (p, v, a) = self.trajectory.at_time(self.time_s);
        output.new_position = p;
        output.new_velocity = v;
        output.new_acceleration = a;
        output.duration_s = self.trajectory.duration_s;
        output.time_s = self.time_s;
        Ok(if self.time_s >= self.trajectory.duration_s { Status::Finished } else { Status::Working })
    }

    /// Whether the input's current state is the state this generator output last cycle.
    fn follows(&self, input: &InputParameter<N>) -> bool {
        let (p, v, a) = self.trajectory.at_time(self.time_s);
        (0..N).all(|i| {
            let tol = 1e-9;
            (input.current_position[i] - p[i]).abs() <= tol * (1.0 + p[i].abs())
                && (input.current_velocity[i] - v[i]).abs() <= tol * (1.0 + v[i].abs())
                && (input.current_acceleration[i] - a[i]).abs() <= tol * (1.0 + a[i].abs())
        })
    }
}
