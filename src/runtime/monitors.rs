//! Per-cycle monitors of the bridge's state: the F/T error of the measured wrench against
//! the planned one vs γ_M (Eq. 9), the tracking error, and a stale or silent bridge. Each
//! has a configured [`Reaction`] and counters; the servo acts on what they return.

use super::config::{MonitorConfig, Reaction};
use crate::model::robot::N_JOINTS;

/// What a monitor found, with the value that tripped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Alarm {
    /// F/T axis (0..2 force, 3..5 torque) whose |error| is the largest multiple of γ_M.
    FtExcursion {
        /// Axis index.
        axis: usize,
        /// |error| / γ_M.
        ratio: f64,
    },
    /// Joint with the largest tracking error (rad).
    Tracking {
        /// Joint index.
        joint: usize,
        /// |q_measured − q_setpoint| (rad).
        error_rad: f64,
    },
    /// Cycles without a new state.
    Stale {
        /// Cycles since the last new state.
        cycles: u32,
    },
    /// States keep coming, but the setpoint they name as applied is far behind the newest
    /// sent while the servo moves: the robot does not take the setpoints (it stands while
    /// the plan runs on).
    NotFollowing {
        /// How far the named setpoint is behind the newest sent (ms).
        behind_ms: f64,
    },
}

/// Counters of every monitor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MonitorCounters {
    /// Cycles with the F/T error beyond γ_M.
    pub ft_excursions: u64,
    /// Cycles with the tracking error beyond the bound.
    pub tracking_excursions: u64,
    /// Transitions into "stale".
    pub stale_events: u64,
    /// Transitions into "not following" (see [`Alarm::NotFollowing`]).
    pub not_following_events: u64,
}

/// The monitors' state.
#[derive(Debug, Clone)]
pub struct Monitors {
    cfg: MonitorConfig,
    ft_run: u32,
    cycles_since_state: u32,
    stale: bool,
    armed: bool,
    /// Counters.
    pub counters: MonitorCounters,
}

impl Monitors {
    /// Monitors with the configured thresholds.
    pub fn new(cfg: MonitorConfig) -> Self {
        Self {
            cfg,
            ft_run: 0,
            cycles_since_state: 0,
            stale: false,
            armed: false,
            counters: MonitorCounters::default(),
        }
    }

    /// Eq. 9 on one measurement: forces within `gamma_force_n`, torques within
    /// `gamma_torque_nm`. Reacts after `ft_cycles` consecutive excursions.
    pub fn ft(
        &mut self,
        measured: &[f64; 6],
        planned: &[f64; 6],
        gamma_force_n: f64,
        gamma_torque_nm: f64,
    ) -> Option<(Reaction, Alarm)> {
        let mut worst = (0, 0.0f64);
        for k in 0..6 {
            let gamma = if k < 3 { gamma_force_n } else { gamma_torque_nm };
            let r = (measured[k] - planned[k]).abs() / gamma;
            let r = if r.is_nan() { f64::INFINITY } else { r };
            if r > worst.1 {
                worst = (k, r);
            }
        }
        if worst.1 <= 1.0 {
            self.ft_run = 0;
            return None;
        }
        self.counters.ft_excursions += 1;
        self.ft_run += 1;
        (self.ft_run >= self.cfg.ft_cycles)
            .then_some((self.cfg.ft_reaction, Alarm::FtExcursion { axis: worst.0, ratio: worst.1 }))
    }

    /// Tracking error of the measured position against the setpoint it answers.
    pub fn tracking(
        &mut self,
        measured: &[f64; N_JOINTS],
        setpoint: &[f64; N_JOINTS],
    ) -> Option<(Reaction, Alarm)> {
        let mut worst = (0, 0.0f64);
        for i in 0..N_JOINTS {
            let e = (measured[i] - setpoint[i]).abs();
            let e = if e.is_nan() { f64::INFINITY } else { e };
            if e > worst.1 {
                worst = (i, e);
            }
        }
        if worst.1 <= self.cfg.tracking_max_rad {
            return None;
        }
        self.counters.tracking_excursions += 1;
        Some((self.cfg.tracking_reaction, Alarm::Tracking { joint: worst.0, error_rad: worst.1 }))
    }

    /// Once per cycle: `fresh` = a new state arrived this cycle. Reacts once on entering
    /// "stale" (after `stale_cycles` cycles without news) and re-arms on the next state.
    /// Armed by the first state: a bridge not yet started is not a stale one.
    pub fn cycle(&mut self, fresh: bool) -> Option<(Reaction, Alarm)> {
        if fresh {
            self.armed = true;
            self.cycles_since_state = 0;
            self.stale = false;
            return None;
        }
        if !self.armed {
            return None;
        }
        self.cycles_since_state = self.cycles_since_state.saturating_add(1);
        if !self.stale && self.cycles_since_state >= self.cfg.stale_cycles {
            self.stale = true;
            self.counters.stale_events += 1;
            return Some((self.cfg.stale_reaction, Alarm::Stale { cycles: self.cycles_since_state }));
        }
        None
    }

    /// Whether the bridge is currently stale.
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    /// Consecutive excursive F/T states so far (0 after one within γ_M).
    pub fn ft_run(&self) -> u32 {
        self.ft_run
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> MonitorConfig {
        MonitorConfig {
            ft_reaction: Reaction::Pause,
            ft_cycles: 3,
            ft_allowance_force_n: 0.0,
            ft_allowance_torque_nm: 0.0,
            tracking_max_rad: 0.01,
            tracking_reaction: Reaction::Stop,
            tracking_lag_cycles: 0,
            stale_cycles: 5,
            stale_reaction: Reaction::Stop,
        }
    }

    #[test]
    fn ft_reacts_after_consecutive_excursions_and_names_the_axis() {
        let mut m = Monitors::new(cfg());
        let planned = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
        let mut meas = planned;
        meas[4] += 0.05; // 0.05 N m against γ 0.02: ratio 2.5
        assert_eq!(m.ft(&meas, &planned, 1.0, 0.02), None);
        assert_eq!(m.ft(&meas, &planned, 1.0, 0.02), None);
        match m.ft(&meas, &planned, 1.0, 0.02) {
            Some((Reaction::Pause, Alarm::FtExcursion { axis: 4, ratio })) => {
                assert!((ratio - 2.5).abs() < 1e-9)
            }
            other => panic!("{other:?}"),
        }
        // Within γ resets the run but not the counter.
        assert_eq!(m.ft(&planned, &planned, 1.0, 0.02), None);
        assert_eq!(m.ft(&meas, &planned, 1.0, 0.02), None);
        assert_eq!(m.counters.ft_excursions, 4);
    }

    #[test]
    fn stale_fires_once_per_silence() {
        let mut m = Monitors::new(cfg());
        // Not armed before the first state.
        assert!((0..12).all(|_| m.cycle(false).is_none()));
        assert_eq!(m.cycle(true), None);
        let fired: Vec<bool> = (0..12).map(|_| m.cycle(false).is_some()).collect();
        assert_eq!(fired.iter().filter(|f| **f).count(), 1);
        assert!(fired[4] && m.is_stale());
        assert_eq!(m.cycle(true), None);
        assert!(!m.is_stale());
        assert_eq!(m.counters.stale_events, 1);
    }

    #[test]
    fn tracking_bound_is_inclusive_and_nan_trips_it() {
        let mut m = Monitors::new(cfg());
        let sp = [0.0; 6];
        let mut q = [0.0; 6];
        q[1] = 0.01;
        assert_eq!(m.tracking(&q, &sp), None);
        q[1] = f64::NAN;
        assert!(matches!(m.tracking(&q, &sp), Some((Reaction::Stop, Alarm::Tracking { joint: 1, .. }))));
    }
}
