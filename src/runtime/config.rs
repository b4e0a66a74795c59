//! `config/orbitrig.toml` → [`DaemonConfig`]: servo rate, service prefix, RT set-up,
//! monitor thresholds and reactions. Unknown keys are errors; every problem is reported as
//! `file:key: problem (value)`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::config::error::{ConfigError, Validator, parse_toml, read_file};

/// What a monitor does when its condition holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reaction {
    /// Count and log (at most once a second).
    Warn,
    /// Jerk-limited stop that can be resumed.
    Pause,
    /// Jerk-limited stop that ends the plan.
    Stop,
}

/// The servo thread's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoConfig {
    /// Servo rate (Hz).
    pub rate_hz: f64,
    /// Fraction of the robot's velocity/acceleration/jerk limits the approach may use.
    pub approach_scale: f64,
    /// Fraction of the limits a stop may use.
    pub stop_scale: f64,
    /// Relative slack of the setpoint check over the robot's limits (covers rounding and
    /// the interpolant's acceleration jumps at sample times).
    pub limit_slack: f64,
    /// Publish a status message every this many cycles.
    pub status_every_cycles: u32,
}

impl ServoConfig {
    /// Servo period (s).
    pub fn period_s(&self) -> f64 {
        1.0 / self.rate_hz
    }
}

pub use crate::rt::RtConfig;

/// Monitor thresholds and reactions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorConfig {
    /// Reaction to an F/T error beyond γ_M (Eq. 9).
    pub ft_reaction: Reaction,
    /// Consecutive cycles beyond γ_M before reacting (1 = at once).
    pub ft_cycles: u32,
    /// Added to the plan's force γ_M for the runtime check (N): what a real sensor's noise
    /// and calibration error need; γ_M (Table 1) is a planning tolerance.
    pub ft_allowance_force_n: f64,
    /// Added to the plan's torque γ_M for the runtime check (N m).
    pub ft_allowance_torque_nm: f64,
    /// Largest |q_measured − q_applied setpoint| (rad).
    pub tracking_max_rad: f64,
    /// Reaction to a tracking error beyond the bound.
    pub tracking_reaction: Reaction,
    /// The robot's following delay in servo cycles (`tracking_lag_ms` at the servo rate): a
    /// measured position is compared with the closest of the setpoints from this many cycles
    /// before the one its state names up to that one (0: only the named one).
    pub tracking_lag_cycles: u32,
    /// Cycles without a new bridge state before it counts as stale.
    pub stale_cycles: u32,
    /// Reaction to a stale or silent bridge.
    pub stale_reaction: Reaction,
}

/// The per-cycle record (`[record]`, optional; see [`crate::runtime::record`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordConfig {
    /// Write the record.
    pub enabled: bool,
    /// The CSV file (resolved against the config file's folder), truncated at start.
    pub path: PathBuf,
    /// Records the ring between the servo and the writer holds (cycles of slack).
    pub ring_capacity: usize,
}

/// Smallest and largest ring: 16 cycles; 2²⁰ cycles (≈ 0.6 GB of records).
pub const RECORD_RING_RANGE: (usize, usize) = (16, 1 << 20);

impl Default for RecordConfig {
    fn default() -> Self {
        Self { enabled: false, path: PathBuf::from("/var/log/orbitrig/cycles.csv"), ring_capacity: 4096 }
    }
}

/// Everything the daemon reads from `orbitrig.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonConfig {
    /// The file read.
    pub file: PathBuf,
    /// Service name prefix (default `orbitrig/`).
    pub service_prefix: String,
    /// Robot file (resolved against the config file's folder).
    pub robot_file: PathBuf,
    /// Servo settings.
    pub servo: ServoConfig,
    /// RT settings.
    pub rt: RtConfig,
    /// Monitors.
    pub monitors: MonitorConfig,
    /// The per-cycle record.
    pub record: RecordConfig,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default = "default_prefix")]
    service_prefix: String,
    robot: PathBuf,
    servo: ServoFile,
    #[serde(default)]
    rt: RtFile,
    monitors: MonitorFile,
    #[serde(default)]
    record: Option<RecordFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordFile {
    enabled: bool,
    path: PathBuf,
    #[serde(default = "default_ring")]
    ring_capacity: usize,
}

fn default_ring() -> usize {
    RecordConfig::default().ring_capacity
}

fn default_prefix() -> String {
    orbitrig_ipc::DEFAULT_SERVICE_PREFIX.to_string()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoFile {
    rate_hz: f64,
    approach_scale: f64,
    stop_scale: f64,
    limit_slack: f64,
    status_every_cycles: u32,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RtFile {
    #[serde(default)]
    fifo_priority: i32,
    #[serde(default)]
    lock_memory: bool,
    #[serde(default)]
    cpus: Vec<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MonitorFile {
    ft_reaction: Reaction,
    ft_cycles: u32,
    #[serde(default)]
    ft_allowance_force_n: f64,
    #[serde(default)]
    ft_allowance_torque_nm: f64,
    tracking_max_rad: f64,
    tracking_reaction: Reaction,
    #[serde(default)]
    tracking_lag_ms: f64,
    stale_cycles: u32,
    stale_reaction: Reaction,
}

/// Largest `monitors.ft_allowance_force_n` (N) and `ft_allowance_torque_nm` (N m): a
/// typo must not switch the Eq. 9 check off (the SITS weighs 271 N).
pub const MAX_FT_ALLOWANCE: (f64, f64) = (50.0, 10.0);

/// Largest `monitors.tracking_lag_ms`: far beyond any robot interface's delay.
pub const MAX_TRACKING_LAG_MS: f64 = 100.0;
/// Largest following delay in servo cycles (the servo keeps more setpoints than this).
pub const MAX_TRACKING_LAG_CYCLES: u32 = 256;

/// Reads and validates a daemon configuration file.
pub fn load_daemon_config(file: &Path) -> Result<DaemonConfig, ConfigError> {
    parse_daemon_config(file, &read_file(file)?)
}

/// Parses and validates daemon configuration text read from `file`.
pub fn parse_daemon_config(file: &Path, text: &str) -> Result<DaemonConfig, ConfigError> {
    let f: File = parse_toml(file, text)?;
    let v = Validator::new(file);
    let s = &f.servo;
    v.in_range("servo.rate_hz", s.rate_hz, 1.0, 20_000.0)?;
    v.in_range("servo.approach_scale", s.approach_scale, 1e-3, 1.0)?;
    v.in_range("servo.stop_scale", s.stop_scale, 1e-3, 1.0)?;
    v.in_range("servo.limit_slack", s.limit_slack, 0.0, 0.5)?;
    if s.status_every_cycles == 0 {
        return Err(v.error("servo.status_every_cycles", "must be >= 1", 0));
    }
    if !(0..=99).contains(&f.rt.fifo_priority) {
        return Err(v.error("rt.fifo_priority", "must be in [0, 99] (0 = do not ask)", f.rt.fifo_priority));
    }
    let m = &f.monitors;
    v.positive("monitors.tracking_max_rad", m.tracking_max_rad)?;
    // A bound beyond half a turn catches nothing: a typo must not switch the monitor off.
    v.in_range("monitors.tracking_max_rad", m.tracking_max_rad, 0.0, std::f64::consts::PI)?;
    v.in_range("monitors.tracking_lag_ms", m.tracking_lag_ms, 0.0, MAX_TRACKING_LAG_MS)?;
    let tracking_lag_cycles = (m.tracking_lag_ms * 1e-3 * s.rate_hz).round() as u32;
    if tracking_lag_cycles > MAX_TRACKING_LAG_CYCLES {
        return Err(v.error(
            "monitors.tracking_lag_ms",
            &format!(
                "is {tracking_lag_cycles} servo cycles at {} Hz, more than the {MAX_TRACKING_LAG_CYCLES} kept",
                s.rate_hz
            ),
            m.tracking_lag_ms,
        ));
    }
    if m.ft_cycles == 0 {
        return Err(v.error("monitors.ft_cycles", "must be >= 1", 0));
    }
    v.in_range("monitors.ft_allowance_force_n", m.ft_allowance_force_n, 0.0, MAX_FT_ALLOWANCE.0)?;
    v.in_range("monitors.ft_allowance_torque_nm", m.ft_allowance_torque_nm, 0.0, MAX_FT_ALLOWANCE.1)?;
    if m.stale_cycles < 2 {
        return Err(v.error(
            "monitors.stale_cycles",
            "must be >= 2 (one cycle of transport delay is normal)",
            m.stale_cycles,
        ));
    }
    if f.service_prefix.is_empty() || orbitrig_ipc::ServiceNames::new(&f.service_prefix).is_err() {
        return Err(v.error(
            "service_prefix",
            "is not a valid iceoryx2 service name prefix",
            &f.service_prefix,
        ));
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let record = match f.record {
        None => RecordConfig::default(),
        Some(r) => {
            if r.path.as_os_str().is_empty() {
                return Err(v.error("record.path", "must name a file", "\"\""));
            }
            let (lo, hi) = RECORD_RING_RANGE;
            if !(lo..=hi).contains(&r.ring_capacity) {
                return Err(v.error(
                    "record.ring_capacity",
                    &format!("must be in [{lo}, {hi}]"),
                    r.ring_capacity,
                ));
            }
            RecordConfig { enabled: r.enabled, path: dir.join(r.path), ring_capacity: r.ring_capacity }
        }
    };
    Ok(DaemonConfig {
        file: file.to_path_buf(),
        service_prefix: f.service_prefix,
        robot_file: dir.join(&f.robot),
        servo: ServoConfig {
            rate_hz: s.rate_hz,
            approach_scale: s.approach_scale,
            stop_scale: s.stop_scale,
            limit_slack: s.limit_slack,
            status_every_cycles: s.status_every_cycles,
        },
        rt: RtConfig { fifo_priority: f.rt.fifo_priority, lock_memory: f.rt.lock_memory, cpus: f.rt.cpus },
        monitors: MonitorConfig {
            ft_reaction: m.ft_reaction,
            ft_cycles: m.ft_cycles,
            ft_allowance_force_n: m.ft_allowance_force_n,
            ft_allowance_torque_nm: m.ft_allowance_torque_nm,
            tracking_max_rad: m.tracking_max_rad,
            tracking_reaction: m.tracking_reaction,
            tracking_lag_cycles,
            stale_cycles: m.stale_cycles,
            stale_reaction: m.stale_reaction,
        },
        record,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../../config/orbitrig.toml");

    #[test]
    fn shipped_config_loads_with_defaults() {
        let c = parse_daemon_config(Path::new("config/orbitrig.toml"), GOOD).unwrap();
        assert_eq!(c.service_prefix, "orbitrig/");
        assert_eq!(c.servo.rate_hz, 1000.0);
        assert_eq!(c.robot_file, Path::new("config/robots/kr60.toml"));
        // Off in the shipped file; an absolute path stays as it is.
        assert!(!c.record.enabled);
        // 12 ms at 1 kHz.
        assert_eq!(c.monitors.tracking_lag_cycles, 12);
        let without = GOOD.replace("tracking_lag_ms = 12.0", "");
        let c = parse_daemon_config(Path::new("x.toml"), &without).unwrap();
        assert_eq!(c.monitors.tracking_lag_cycles, 0, "optional, default 0");
        let without =
            GOOD.replace("ft_allowance_force_n = 0.0", "").replace("ft_allowance_torque_nm = 0.0", "");
        let c = parse_daemon_config(Path::new("x.toml"), &without).unwrap();
        assert_eq!((c.monitors.ft_allowance_force_n, c.monitors.ft_allowance_torque_nm), (0.0, 0.0));
        assert_eq!(c.record.path, Path::new("/var/log/orbitrig/cycles.csv"));
    }

    #[test]
    fn errors_name_file_key_and_value() {
        let bad = GOOD.replace("rate_hz = 1000.0", "rate_hz = 0.5");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert_eq!(e, "x.toml:servo.rate_hz: must be in [1, 20000] (0.5)");
        let bad = GOOD.replace("stale_reaction = \"stop\"", "stale_reaction = \"explode\"");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert!(e.starts_with("x.toml:line ") && e.contains("explode"), "{e}");
        let bad = GOOD.replace("ring_capacity = 4096", "ring_capacity = 4");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert_eq!(e, "x.toml:record.ring_capacity: must be in [16, 1048576] (4)");
        let bad = GOOD.replace("tracking_lag_ms = 12.0", "tracking_lag_ms = 250.0");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert_eq!(e, "x.toml:monitors.tracking_lag_ms: must be in [0, 100] (250)");
        let bad = GOOD.replace("rate_hz = 1000.0", "rate_hz = 4000.0");
        let e = parse_daemon_config(
            Path::new("x.toml"),
            &bad.replace("tracking_lag_ms = 12.0", "tracking_lag_ms = 80.0"),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "x.toml:monitors.tracking_lag_ms: is 320 servo cycles at 4000 Hz, more than the 256 kept (80)"
        );
        let bad = GOOD.replace("ft_allowance_force_n = 0.0", "ft_allowance_force_n = -0.1");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert_eq!(e, "x.toml:monitors.ft_allowance_force_n: must be in [0, 50] (-0.1)");
        let bad = GOOD.replace("ft_allowance_torque_nm = 0.0", "ft_allowance_torque_nm = 1e9");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert_eq!(e, "x.toml:monitors.ft_allowance_torque_nm: must be in [0, 10] (1000000000)");
        let bad = format!("{GOOD}\nsurprise = 1\n");
        let e = parse_daemon_config(Path::new("x.toml"), &bad).unwrap_err().to_string();
        assert!(e.contains("unknown field") && e.contains("surprise"), "{e}");
    }
}
