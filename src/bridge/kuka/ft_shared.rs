//! The newest F/T reading, handed from the Net F/T thread to the RSI thread without a lock:
//! a sequence lock over atomics (one writer; a reader retries while a write is in progress),
//! so neither side ever blocks or allocates.

use std::sync::atomic::{AtomicU64, Ordering};

/// One reading in the model's sensor frame (not tared).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FtSample {
    /// Fx, Fy, Fz (N), Mx, My, Mz (N m).
    pub wrench: [f64; 6],
    /// Whether it is a valid reading (status 0, no gap, not timed out).
    pub valid: bool,
    /// Records received so far (a new value means a new record).
    pub records: u64,
    /// `CLOCK_MONOTONIC` time the newest record arrived (ns): the reading's instant.
    pub received_ns: u64,
}

/// The shared slot plus the F/T side's cumulative counters.
#[derive(Debug, Default)]
pub struct FtShared {
    version: AtomicU64,
    wrench: [AtomicU64; 6],
    valid: AtomicU64,
    records: AtomicU64,
    received_ns: AtomicU64,
    /// Times the reading became invalid.
    pub invalid_events: AtomicU64,
    /// Datagrams rejected (truncated, from another address).
    pub rejected: AtomicU64,
}

impl FtShared {
    /// Publishes a sample (the only writer is the Net F/T thread).
    pub fn write(&self, s: &FtSample) {
        let v = self.version.load(Ordering::Relaxed);
        self.version.store(v.wrapping_add(1), Ordering::Relaxed);
        std::sync::atomic::fence(Ordering::Release);
        for (slot, x) in self.wrench.iter().zip(s.wrench) {
            slot.store(x.to_bits(), Ordering::Relaxed);
        }
        self.valid.store(s.valid as u64, Ordering::Relaxed);
        self.records.store(s.records, Ordering::Relaxed);
        self.received_ns.store(s.received_ns, Ordering::Relaxed);
        self.version.store(v.wrapping_add(2), Ordering::Release);
    }

    /// The newest complete sample.
    pub fn read(&self) -> FtSample {
        loop {
            let v0 = self.version.load(Ordering::Acquire);
            if v0 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let wrench = core::array::from_fn(|i| f64::from_bits(self.wrench[i].load(Ordering::Relaxed)));
            let valid = self.valid.load(Ordering::Relaxed) != 0;
            let records = self.records.load(Ordering::Relaxed);
            let received_ns = self.received_ns.load(Ordering::Relaxed);
            std::sync::atomic::fence(Ordering::Acquire);
            if self.version.load(Ordering::Relaxed) == v0 {
                return FtSample { wrench, valid, records, received_ns };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reader never sees a torn sample: every field of a read comes from one write.
    #[test]
    fn reads_are_never_torn() {
        let shared = std::sync::Arc::new(FtShared::default());
        let w = shared.clone();
        let writer = std::thread::spawn(move || {
            for k in 1..=200_000u64 {
                let x = k as f64;
                w.write(&FtSample { wrench: [x; 6], valid: k % 2 == 0, records: k, received_ns: 3 * k });
            }
        });
        let mut last = 0;
        while last < 200_000 {
            let s = shared.read();
            assert!(s.wrench.iter().all(|&x| x == s.records as f64), "{s:?}");
            assert_eq!(s.valid, s.records % 2 == 0 && s.records != 0);
            assert_eq!(s.received_ns, 3 * s.records);
            assert!(s.records >= last);
            last = s.records;
        }
        writer.join().unwrap();
    }
}
