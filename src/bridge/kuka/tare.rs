//! The F/T tare (software bias) that keeps the payload's weight in the reading.
//!
//! With the robot at rest at pose q_t, `offset = mean(reading) − W_model(q_t)`, where
//! `W_model` is the dynamics model's sensor wrench at rest (the SITS's weight and its moment,
//! `model::dynamics::ft_sensor`). The published reading is `reading − offset`: at the tare
//! pose it equals the model's wrench, so the daemon's Eq. 9 check, whose planned wrench
//! includes the SITS, compares like with like; the sensor's own drift and mounting offset
//! are gone. (The sensor's bias command 0x0042 would zero the reading, weight and all.)

use super::ft_shared::FtSample;

/// Tare state: waiting, averaging, or done with an offset.
#[derive(Debug, Clone)]
pub struct Tare {
    needed: u32,
    pending: bool,
    n: u32,
    sum: [f64; 6],
    last_records: u64,
    offset: Option<[f64; 6]>,
}

impl Tare {
    /// `needed` records per tare; `at_start` requests one now; without it, the raw reading
    /// is used (offset zero) until a tare is requested.
    pub fn new(needed: u32, at_start: bool) -> Self {
        Self {
            needed: needed.max(1),
            pending: at_start,
            n: 0,
            sum: [0.0; 6],
            last_records: 0,
            offset: (!at_start).then_some([0.0; 6]),
        }
    }

    /// Requests a tare (the reading stays valid with the old offset meanwhile, if any).
    pub fn request(&mut self) {
        self.pending = true;
        self.n = 0;
        self.sum = [0.0; 6];
    }

    /// Whether a tare is being waited for or averaged.
    pub fn pending(&self) -> bool {
        self.pending
    }

    /// Whether readings are usable (tared once, or no tare wanted).
    pub fn ready(&self) -> bool {
        self.offset.is_some()
    }

    /// Feeds the newest sample; `at_rest` whether the robot stands still now, `model` the
    /// model's wrench at the current pose at rest. Returns the new offset when a tare completes.
    pub fn step(
        &mut self,
        s: &FtSample,
        at_rest: bool,
        model: impl FnOnce() -> [f64; 6],
    ) -> Option<[f64; 6]> {
        if !self.pending || s.records == self.last_records {
            return None;
        }
        self.last_records = s.records;
        if !(at_rest && s.valid) {
            // Only samples of one standstill: start again.
            self.n = 0;
            self.sum = [0.0; 6];
            return None;
        }
        for (a, x) in self.sum.iter_mut().zip(s.wrench) {
            *a += x;
        }
        self.n += 1;
        if self.n < self.needed {
            return None;
        }
        let w = model();
        let offset: [f64; 6] = core::array::from_fn(|k| self.sum[k] / self.n as f64 - w[k]);
        self.offset = Some(offset);
        self.pending = false;
        Some(offset)
    }

    /// The tared reading.
    pub fn apply(&self, raw: &[f64; 6]) -> [f64; 6] {
        let o = self.offset.unwrap_or([0.0; 6]);
        core::array::from_fn(|k| raw[k] - o[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tare_keeps_the_model_wrench_and_restarts_on_motion() {
        let model = [0.0, 0.0, -271.26, 10.0, 0.0, 0.0];
        let bias = [3.0, -2.0, 5.0, 0.1, 0.2, -0.3];
        let raw: [f64; 6] = core::array::from_fn(|k| model[k] + bias[k]);
        let mut t = Tare::new(3, true);
        assert!(!t.ready());
        let s = |k: u64, valid| FtSample { wrench: raw, valid, records: k, received_ns: 0 };
        assert_eq!(t.step(&s(1, true), true, || model), None);
        assert_eq!(t.step(&s(1, true), true, || model), None, "same record twice counts once");
        assert_eq!(t.step(&s(2, true), false, || model), None, "moving: start again");
        assert_eq!(t.step(&s(3, true), true, || model), None);
        assert_eq!(t.step(&s(4, false), true, || model), None, "invalid: start again");
        assert_eq!(t.step(&s(5, true), true, || model), None);
        assert_eq!(t.step(&s(6, true), true, || model), None);
        let off = t.step(&s(7, true), true, || model).unwrap();
        for k in 0..6 {
            assert!((off[k] - bias[k]).abs() < 1e-12);
        }
        let out = t.apply(&raw);
        for k in 0..6 {
            assert!((out[k] - model[k]).abs() < 1e-12, "the weight stays in the reading");
        }
        assert!(t.ready() && !t.pending());
        assert!(Tare::new(3, false).ready());
    }
}
