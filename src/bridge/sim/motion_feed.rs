//! The simulators' private "motion feed": `sim-krc` tells `sim-netft` where the simulated
//! robot is, once per IPO cycle, so the simulated sensor can read the wrench of the
//! robot's measured motion. Not part of any vendor protocol and never used by a bridge.
//!
//! One UDP datagram of [`MOTION_FEED_LEN`] = 168 bytes, little-endian:
//!
//! | offset | type     | field                                                        |
//! |-------:|----------|--------------------------------------------------------------|
//! | 0      | `[u8;4]` | magic `ORMF`                                                 |
//! | 4      | `u16`    | version, 2                                                   |
//! | 6      | `u16`    | flags: bit 0 = RSI active (drives on and exchanging)         |
//! | 8      | `u64`    | IPOC of the cycle (ms)                                       |
//! | 16     | `f64`    | controller time of the cycle (s since the simulator started) |
//! | 24     | `6×f64`  | `AIPos` A1..A6, measured axis positions (deg)                |
//! | 72     | `6×f64`  | axis velocities at that instant (deg/s)                      |
//! | 120    | `6×f64`  | axis accelerations at that instant (deg/s²)                  |
//!
//! The feed is sent every cycle, also while the drives are off (the robot still stands
//! somewhere). Velocity and acceleration are the simulated drives' own
//! ([`super::drives::Drives::motion`]): the simulated robot's physics, which a real sensor
//! would feel, rather than an estimate the receiver would have to differentiate (version 1
//! had positions only, and a causal differentiator lagged the robot's acceleration).

/// Length of one motion-feed datagram (bytes).
pub const MOTION_FEED_LEN: usize = 168;
/// Magic bytes at offset 0.
pub const MOTION_FEED_MAGIC: [u8; 4] = *b"ORMF";
/// Format version.
pub const MOTION_FEED_VERSION: u16 = 2;
/// Flag bit: RSI active.
pub const FLAG_RSI_ACTIVE: u16 = 1;

/// One motion sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSample {
    /// Flags (bit 0: RSI active).
    pub flags: u16,
    /// IPOC of the cycle (ms).
    pub ipoc: u64,
    /// Controller time (s).
    pub t_s: f64,
    /// Measured axis positions A1..A6 (deg).
    pub axes_deg: [f64; 6],
    /// Axis velocities (deg/s).
    pub velocity_deg_s: [f64; 6],
    /// Axis accelerations (deg/s²).
    pub acceleration_deg_s2: [f64; 6],
}

impl MotionSample {
    /// The datagram.
    pub fn encode(&self) -> [u8; MOTION_FEED_LEN] {
        let mut b = [0u8; MOTION_FEED_LEN];
        b[0..4].copy_from_slice(&MOTION_FEED_MAGIC);
        b[4..6].copy_from_slice(&MOTION_FEED_VERSION.to_le_bytes());
        b[6..8].copy_from_slice(&self.flags.to_le_bytes());
        b[8..16].copy_from_slice(&self.ipoc.to_le_bytes());
        b[16..24].copy_from_slice(&self.t_s.to_le_bytes());
        let fields = [&self.axes_deg, &self.velocity_deg_s, &self.acceleration_deg_s2];
        for (f, values) in fields.into_iter().enumerate() {
            for (i, x) in values.iter().enumerate() {
                let o = 24 + 48 * f + 8 * i;
                b[o..o + 8].copy_from_slice(&x.to_le_bytes());
            }
        }
        b
    }

    /// Reads a datagram: `None` unless it has the right length, magic and version and
    /// every number is finite.
    pub fn decode(b: &[u8]) -> Option<Self> {
        if b.len() != MOTION_FEED_LEN || b[0..4] != MOTION_FEED_MAGIC {
            return None;
        }
        let u16_at = |o: usize| u16::from_le_bytes([b[o], b[o + 1]]);
        let word = |o: usize| {
            let mut w = [0u8; 8];
            w.copy_from_slice(&b[o..o + 8]);
            w
        };
        if u16_at(4) != MOTION_FEED_VERSION {
            return None;
        }
        let t_s = f64::from_le_bytes(word(16));
        let field =
            |f: usize| -> [f64; 6] { std::array::from_fn(|i| f64::from_le_bytes(word(24 + 48 * f + 8 * i))) };
        let (axes_deg, velocity_deg_s, acceleration_deg_s2) = (field(0), field(1), field(2));
        let all = axes_deg.iter().chain(&velocity_deg_s).chain(&acceleration_deg_s2);
        if !t_s.is_finite() || all.into_iter().any(|a| !a.is_finite()) {
            return None;
        }
        Some(Self {
            flags: u16_at(6),
            ipoc: u64::from_le_bytes(word(8)),
            t_s,
            axes_deg,
            velocity_deg_s,
            acceleration_deg_s2,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejects() {
        let s = MotionSample {
            flags: 1,
            ipoc: 400,
            t_s: 0.4,
            axes_deg: [1.0, -90.0, 90.0, 0.5, -3.0, 7.25],
            velocity_deg_s: [0.1, 0.2, -0.3, 0.4, 0.5, 0.6],
            acceleration_deg_s2: [-1.0, 2.0, 3.0, 4.0, 5.5, -6.0],
        };
        let b = s.encode();
        assert_eq!(&b[0..4], b"ORMF");
        assert_eq!(MotionSample::decode(&b), Some(s));
        assert_eq!(MotionSample::decode(&b[..MOTION_FEED_LEN - 1]), None);
        for o in [24, 72, 120, 160] {
            let mut bad = b;
            bad[o..o + 8].copy_from_slice(&f64::NAN.to_le_bytes());
            assert_eq!(MotionSample::decode(&bad), None, "NaN at {o}");
        }
        let mut bad = b;
        bad[4] = 1;
        assert_eq!(MotionSample::decode(&bad), None);
    }
}
