//! Command-line arguments of the mock bridge, shared by the `orbitrig-bridge-mock` binary
//! and the `orbitrig bridge-mock` subcommand (which the demo spawns, so it is always found).

use std::path::{Path, PathBuf};

use super::{Fault, MockConfig};
use crate::config::robot::load_robot;

/// Default setpoint rate when neither `--rate-hz` nor `--config` gives one (Hz).
pub const DEFAULT_RATE_HZ: f64 = 1000.0;
/// Default robot file when neither `--robot` nor `--config` gives one.
pub const DEFAULT_ROBOT: &str = "config/robots/kr60.toml";

/// What the mock takes from the daemon's configuration file (`--config`) unless its own
/// flag says otherwise: the binaries read the file (a bridge does not read runtime types).
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonSide {
    /// `service_prefix`.
    pub service_prefix: String,
    /// `servo.rate_hz`.
    pub rate_hz: f64,
    /// `robot`, resolved against the configuration's folder.
    pub robot_file: PathBuf,
}

/// Arguments of the mock bridge.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeMockArgs {
    /// The daemon's configuration (`orbitrig.toml`): service prefix, servo rate and robot
    /// file from there, so the two sides agree (a flag below overrides its value).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Service prefix [default: from --config, else "orbitrig/"].
    #[arg(long)]
    pub prefix: Option<String>,
    /// Robot file (dynamics model and limits) [default: from --config, else config/robots/kr60.toml].
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Nominal setpoint rate (Hz) [default: servo.rate_hz from --config, else 1000].
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// Wall-clock speed-up, as given to the daemon.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Delay from a setpoint to the state reaching it (setpoints).
    #[arg(long, default_value_t = 2)]
    pub lag_cycles: usize,
    /// F/T noise standard deviation: force (N).
    #[arg(long, default_value_t = 0.0)]
    pub noise_force_n: f64,
    /// F/T noise standard deviation: torque (N m).
    #[arg(long, default_value_t = 0.0)]
    pub noise_torque_nm: f64,
    /// F/T bias Fx,Fy,Fz,Mx,My,Mz (N, N m).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [0.0; 6])]
    pub bias: Vec<f64>,
    /// Periods without a new setpoint before holding position.
    #[arg(long, default_value_t = 20)]
    pub stale_cycles: u32,
    /// Relative slack of the limit count.
    #[arg(long, default_value_t = 0.01)]
    pub limit_slack: f64,
    /// Start position, degrees, 6 values.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true,
          default_values_t = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0])]
    pub q0_deg: Vec<f64>,
    /// Fault from received setpoint SEQ on: ft:SEQ:NEWTONS, freeze:SEQ[:PERIODS],
    /// silence:SEQ[:PERIODS], crash:SEQ, nan:SEQ (q1 NaN), backwards:SEQ (state sequence restarts),
    /// drives-off:SEQ[:PERIODS] (ENABLED cleared, the robot stands), fault:SEQ[:PERIODS] (FAULT set).
    #[arg(long)]
    pub fault: Option<String>,
    /// Write the received setpoints as CSV at exit.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Exit after this many seconds without setpoints (once some came).
    #[arg(long)]
    pub exit_after_idle_s: Option<f64>,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// SCHED_FIFO priority (0 = normal scheduling).
    #[arg(long, default_value_t = 70)]
    pub fifo_priority: i32,
    /// Busy-poll for setpoints (latency benchmarks; keeps one core busy).
    #[arg(long)]
    pub spin: bool,
}

impl BridgeMockArgs {
    /// The mock's configuration, each of prefix, rate and robot from its flag, else from
    /// `daemon` (the file `--config` names, read by the caller), else the default; errors
    /// name the argument and value.
    pub fn config(&self, daemon: Option<&DaemonSide>) -> Result<MockConfig, String> {
        let prefix = self
            .prefix
            .clone()
            .or_else(|| daemon.map(|d| d.service_prefix.clone()))
            .unwrap_or_else(|| orbitrig_ipc::DEFAULT_SERVICE_PREFIX.to_string());
        let rate_hz = self.rate_hz.or(daemon.map(|d| d.rate_hz)).unwrap_or(DEFAULT_RATE_HZ);
        let robot_file: &Path = match (&self.robot, daemon) {
            (Some(r), _) => r,
            (None, Some(d)) => &d.robot_file,
            (None, None) => Path::new(DEFAULT_ROBOT),
        };
        let robot = load_robot(robot_file).map_err(|e| e.to_string())?;
        let fault = self.fault.as_deref().map(Fault::parse).transpose()?;
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(format!("--rate-hz must be > 0 ({rate_hz})"));
        }
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(format!("--speed must be > 0 ({})", self.speed));
        }
        if self.q0_deg.len() != 6 || self.bias.len() != 6 {
            return Err(format!(
                "--q0-deg and --bias take 6 comma-separated values ({} and {} given)",
                self.q0_deg.len(),
                self.bias.len()
            ));
        }
        if self.noise_force_n < 0.0 || self.noise_torque_nm < 0.0 {
            return Err("--noise-* must be >= 0".to_string());
        }
        Ok(MockConfig {
            service_prefix: prefix,
            robot,
            period_s: 1.0 / rate_hz,
            speed: self.speed,
            lag_cycles: self.lag_cycles,
            noise_sigma: [self.noise_force_n, self.noise_torque_nm],
            bias: core::array::from_fn(|i| self.bias[i]),
            stale_cycles: self.stale_cycles,
            limit_slack: self.limit_slack,
            q0_rad: core::array::from_fn(|i| self.q0_deg[i].to_radians()),
            fault,
            record: self.record.clone(),
            exit_after_idle_s: self.exit_after_idle_s,
            seed: self.seed,
            fifo_priority: self.fifo_priority,
            spin: self.spin,
        })
    }
}
