//! The fitted joint trajectory (§4.2, §5.1): a clamped C2 cubic spline per joint through
//! the chosen nodes, resampled to N_traj points with q, q̇, q̈, jerk, torques and power;
//! its energy is ∫ Σ|τ·q̇| dt of these samples (trapezoid), the figure every report uses.

use std::ops::Range;

use super::solution_space::SolutionSpace;
use super::spline::{CubicSpline, SplineError};
use crate::model::dynamics::{Dynamics, joint_power_w};
use crate::model::robot::{JointVector, N_JOINTS};

/// A joint trajectory sampled at N_traj evenly spaced times.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// Joint positions (rad).
    pub q_rad: Vec<JointVector>,
    /// Joint velocities (rad/s).
    pub qd_rad_s: Vec<JointVector>,
    /// Joint accelerations (rad/s^2).
    pub qdd_rad_s2: Vec<JointVector>,
    /// Joint jerks (rad/s^3), constant between knots.
    pub jerk_rad_s3: Vec<JointVector>,
    /// Joint torques, friction included (N m).
    pub tau_nm: Vec<JointVector>,
    /// Σ|τ_i q̇_i| (W).
    pub power_w: Vec<f64>,
    /// ∫ power dt by the trapezoid rule (J).
    pub energy_j: f64,
}

/// The spline of every joint through a path of the solution space.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSplines {
    splines: Vec<CubicSpline>,
}

impl JointSplines {
    /// Splines through the nodes `path[j]` of layer j, clamped to the end nodes' velocities.
    pub fn through(space: &SolutionSpace, path: &[usize]) -> Result<Self, SplineError> {
        let t: Vec<f64> = space.layers.iter().map(|l| l.t_s).collect();
        let nodes: Vec<_> = path.iter().zip(&space.layers).map(|(&k, l)| &l.nodes[k]).collect();
        let (first, last) = (nodes[0], nodes[nodes.len() - 1]);
        let splines = (0..N_JOINTS)
            .map(|i| {
                let y: Vec<f64> = nodes.iter().map(|n| n.q[i]).collect();
                CubicSpline::clamped(&t, &y, first.qd[i], last.qd[i])
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { splines })
    }

    /// (q, q̇, q̈, jerk) at time `t`.
    pub fn state(&self, t: f64) -> [JointVector; 4] {
        let mut out = [JointVector::zeros(); 4];
        // Every joint's spline has the same knots (the layer times), so one search finds
        // the segment for all six.
        let seg = self.splines[0].segment(t);
        for (i, s) in self.splines.iter().enumerate() {
            let v = s.sample_in(seg, t);
            out[0][i] = v.p;
            out[1][i] = v.v;
            out[2][i] = v.a;
            out[3][i] = v.j;
        }
        out
    }

    /// Largest |jerk| of any joint (rad/s^3): Step 7's smoothness measure. The jerk is
    /// constant on each knot interval, so the knots' right-hand values are exact.
    pub fn max_jerk(&self) -> f64 {
        let knots = self.splines[0].knots();
        let mut m: f64 = 0.0;
        for &t in &knots[..knots.len() - 1] {
            for s in &self.splines {
                m = m.max(s.sample(t).j.abs());
            }
        }
        m
    }

    /// Resamples at `n_traj` evenly spaced times of [t_0, t_end], with torques and power.
    pub fn sample(&self, dynamics: &Dynamics, n_traj: usize) -> JointTrajectory {
        let n = n_traj.max(2);
        JointTrajectory::joined(vec![self.sample_range(dynamics, n, 0..n)])
    }

    /// The samples `range` of [`JointSplines::sample`]`(dynamics, n_traj)`, without the
    /// energy (which needs them all: [`JointTrajectory::joined`]). Each sample depends only
    /// on its index, so the ranges of one trajectory can be computed on different threads.
    pub fn sample_range(&self, dynamics: &Dynamics, n_traj: usize, range: Range<usize>) -> JointTrajectory {
        let knots = self.splines[0].knots();
        let (t0, t1) = (knots[0], knots[knots.len() - 1]);
        let n = n_traj.max(2);
        let m = range.len();
        let mut tr = JointTrajectory {
            t_s: Vec::with_capacity(m),
            q_rad: Vec::with_capacity(m),
            qd_rad_s: Vec::with_capacity(m),
            qdd_rad_s2: Vec::with_capacity(m),
            jerk_rad_s3: Vec::with_capacity(m),
            tau_nm: Vec::with_capacity(m),
            power_w: Vec::with_capacity(m),
            energy_j: 0.0,
        };
        for k in range {
            let t = t0 + (t1 - t0) * k as f64 / (n - 1) as f64;
            let [q, qd, qdd, jerk] = self.state(t);
            let tau = dynamics.inverse_dynamics(&q, &qd, &qdd).total_nm;
            tr.t_s.push(t);
            tr.q_rad.push(q);
            tr.qd_rad_s.push(qd);
            tr.qdd_rad_s2.push(qdd);
            tr.jerk_rad_s3.push(jerk);
            tr.tau_nm.push(tau);
            tr.power_w.push(joint_power_w(&tau, &qd));
        }
        tr
    }
}

impl JointTrajectory {
    /// Consecutive sample ranges of one trajectory joined, with its energy (trapezoid over
    /// all samples, in order).
    pub fn joined(parts: Vec<JointTrajectory>) -> JointTrajectory {
        let mut parts = parts.into_iter();
        let mut tr = parts.next().unwrap_or_else(|| JointTrajectory {
            t_s: Vec::new(),
            q_rad: Vec::new(),
            qd_rad_s: Vec::new(),
            qdd_rad_s2: Vec::new(),
            jerk_rad_s3: Vec::new(),
            tau_nm: Vec::new(),
            power_w: Vec::new(),
            energy_j: 0.0,
        });
        for p in parts {
            tr.t_s.extend(p.t_s);
            tr.q_rad.extend(p.q_rad);
            tr.qd_rad_s.extend(p.qd_rad_s);
            tr.qdd_rad_s2.extend(p.qdd_rad_s2);
            tr.jerk_rad_s3.extend(p.jerk_rad_s3);
            tr.tau_nm.extend(p.tau_nm);
            tr.power_w.extend(p.power_w);
        }
        tr.energy_j = trapezoid(&tr.t_s, &tr.power_w);
        tr
    }
}

/// ∫ y dt by the trapezoid rule.
pub fn trapezoid(t: &[f64], y: &[f64]) -> f64 {
    t.windows(2).zip(y.windows(2)).map(|(t, y)| 0.5 * (t[1] - t[0]) * (y[0] + y[1])).sum()
}

impl JointTrajectory {
    /// Largest |τ_i| over the samples (N m).
    pub fn max_abs_torque_nm(&self) -> f64 {
        self.tau_nm.iter().map(|t| t.amax()).fold(0.0, f64::max)
    }

    /// Largest |jerk_i| over the samples (rad/s^3).
    pub fn max_abs_jerk_rad_s3(&self) -> f64 {
        self.jerk_rad_s3.iter().map(|j| j.amax()).fold(0.0, f64::max)
    }

    /// Total joint displacement Σ_i ∫|q̇_i| dt over the samples (rad).
    pub fn path_length_rad(&self) -> f64 {
        self.q_rad.windows(2).map(|w| (w[1] - w[0]).abs().sum()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_integrates_a_line_exactly() {
        let t = [0.0, 0.5, 2.0, 3.0];
        let y: Vec<f64> = t.iter().map(|x| 2.0 * x + 1.0).collect();
        assert!((trapezoid(&t, &y) - 12.0).abs() < 1e-12);
    }
}
