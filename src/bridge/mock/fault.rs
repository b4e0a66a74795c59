//! The faults the mock bridge injects, by received setpoint sequence.

/// A fault to inject once the bridge has received setpoint number `at_sequence`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// Add `offset_n` to the measured force along the sensor's x axis.
    FtExcursion {
        /// From this received sequence on.
        at_sequence: u64,
        /// Added force (N).
        offset_n: f64,
    },
    /// Keep publishing the same state (same sequence): a hung robot controller. With
    /// `periods`, it recovers after that many state periods.
    Freeze {
        /// From this received sequence on.
        at_sequence: u64,
        /// State periods until it recovers (None = never).
        periods: Option<u64>,
    },
    /// Stop publishing states; with `periods`, resume after that many state periods.
    Silence {
        /// From this received sequence on.
        at_sequence: u64,
        /// State periods until it recovers (None = never).
        periods: Option<u64>,
    },
    /// Exit at once without cleaning up (exit code 86).
    Crash {
        /// At this received sequence.
        at_sequence: u64,
    },
    /// Joint 1's measured position is NaN in every state from then on.
    Nan {
        /// From this received sequence on.
        at_sequence: u64,
    },
    /// The state sequence restarts at 1 (once) and counts on from there.
    Backwards {
        /// At this received sequence.
        at_sequence: u64,
    },
    /// Drives off (a KRC E-stop, RSI switched off): `ENABLED` cleared, the robot stands and
    /// follows no setpoint; with `periods`, the drives are on again after that many state
    /// periods.
    DrivesOff {
        /// From this received sequence on.
        at_sequence: u64,
        /// State periods until the drives are on again (None = never).
        periods: Option<u64>,
    },
    /// The robot side faults: `FAULT` set, the robot stands and follows no setpoint; with
    /// `periods`, the fault clears after that many state periods.
    RobotFault {
        /// From this received sequence on.
        at_sequence: u64,
        /// State periods until it clears (None = never).
        periods: Option<u64>,
    },
}

impl Fault {
    /// Parses `kind:sequence[:value]`: `ft:5000:0.5`, `freeze:3000[:PERIODS]`,
    /// `silence:3000[:PERIODS]`, `crash:3000`, `nan:3000`, `backwards:3000`,
    /// `drives-off:3000[:PERIODS]`, `fault:3000[:PERIODS]`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let num = |i: usize, what: &str| -> Result<u64, String> {
            parts.get(i).ok_or(format!("{s}: missing {what}"))?.parse().map_err(|e| format!("{s}: {e}"))
        };
        let optional = |i: usize| parts.get(i).map(|_| num(i, "periods")).transpose();
        let at_sequence = num(1, "sequence")?;
        let most = |n: usize| {
            if parts.len() > n { Err(format!("{s}: too many fields")) } else { Ok(()) }
        };
        match parts[0] {
            "ft" => {
                most(3)?;
                let offset_n = parts
                    .get(2)
                    .ok_or(format!("{s}: missing force"))?
                    .parse()
                    .map_err(|e| format!("{s}: {e}"))?;
                Ok(Self::FtExcursion { at_sequence, offset_n })
            }
            "freeze" => most(3).and_then(|()| Ok(Self::Freeze { at_sequence, periods: optional(2)? })),
            "silence" => most(3).and_then(|()| Ok(Self::Silence { at_sequence, periods: optional(2)? })),
            "crash" => most(2).map(|()| Self::Crash { at_sequence }),
            "nan" => most(2).map(|()| Self::Nan { at_sequence }),
            "backwards" => most(2).map(|()| Self::Backwards { at_sequence }),
            "drives-off" => most(3).and_then(|()| Ok(Self::DrivesOff { at_sequence, periods: optional(2)? })),
            "fault" => most(3).and_then(|()| Ok(Self::RobotFault { at_sequence, periods: optional(2)? })),
            k => Err(format!(
                "unknown fault {k:?} (ft, freeze, silence, crash, nan, backwards, drives-off, fault)"
            )),
        }
    }

    /// The received sequence it starts at.
    pub fn at(&self) -> u64 {
        match *self {
            Self::FtExcursion { at_sequence, .. }
            | Self::Freeze { at_sequence, .. }
            | Self::Silence { at_sequence, .. }
            | Self::Crash { at_sequence }
            | Self::Nan { at_sequence }
            | Self::Backwards { at_sequence }
            | Self::DrivesOff { at_sequence, .. }
            | Self::RobotFault { at_sequence, .. } => at_sequence,
        }
    }

    /// State periods it lasts (None = to the end).
    pub fn periods(&self) -> Option<u64> {
        match *self {
            Self::Freeze { periods, .. }
            | Self::Silence { periods, .. }
            | Self::DrivesOff { periods, .. }
            | Self::RobotFault { periods, .. } => periods,
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_bad_ones_are_named() {
        assert_eq!(Fault::parse("ft:5000:0.5"), Ok(Fault::FtExcursion { at_sequence: 5000, offset_n: 0.5 }));
        assert_eq!(Fault::parse("freeze:3"), Ok(Fault::Freeze { at_sequence: 3, periods: None }));
        assert_eq!(Fault::parse("freeze:3:40"), Ok(Fault::Freeze { at_sequence: 3, periods: Some(40) }));
        assert_eq!(Fault::parse("silence:4"), Ok(Fault::Silence { at_sequence: 4, periods: None }));
        assert_eq!(Fault::parse("silence:4:9"), Ok(Fault::Silence { at_sequence: 4, periods: Some(9) }));
        assert_eq!(Fault::parse("crash:5"), Ok(Fault::Crash { at_sequence: 5 }));
        assert_eq!(Fault::parse("nan:6"), Ok(Fault::Nan { at_sequence: 6 }));
        assert_eq!(Fault::parse("backwards:7"), Ok(Fault::Backwards { at_sequence: 7 }));
        assert_eq!(
            Fault::parse("drives-off:8:250"),
            Ok(Fault::DrivesOff { at_sequence: 8, periods: Some(250) })
        );
        assert_eq!(Fault::parse("fault:9"), Ok(Fault::RobotFault { at_sequence: 9, periods: None }));
        assert!(Fault::parse("drives-off:8:1:2").unwrap_err().contains("too many"));
        assert!(Fault::parse("ft:5").unwrap_err().contains("missing force"));
        assert!(Fault::parse("melt:5").unwrap_err().contains("unknown fault"));
        assert!(Fault::parse("freeze:x").unwrap_err().contains("freeze:x"));
        assert!(Fault::parse("nan").unwrap_err().contains("missing sequence"));
        assert!(Fault::parse("crash:5:1").unwrap_err().contains("too many"));
        assert!(Fault::parse("silence:5:z").unwrap_err().contains("silence:5:z"));
    }
}
