//! `orbitrig sim-netft`: an ATI Net F/T RDT simulator (see `orbitrig::bridge::sim::netft`).
//! Prints its addresses on stderr at start and a JSON summary on stdout at exit.

use std::io::Write;
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use orbitrig::bridge::sim::krc::HOME_DEG;
use orbitrig::bridge::sim::netft::{FaultWindow, NetftConfig, run_on};
use orbitrig::bridge::sim::robot_axes::RobotAxes;
use orbitrig::config::robot::load_robot;

#[derive(Debug, Args)]
pub struct SimNetftArgs {
    /// RDT address to listen on (a real Net F/T: its own IP, port 49152).
    #[arg(long, default_value = "127.0.0.1:49152")]
    pub listen: SocketAddr,
    /// Receive sim-krc's motion feed here (without it the robot stands at --static-deg).
    #[arg(long)]
    pub motion_listen: Option<SocketAddr>,
    /// Robot file: the dynamics model, payload and sensor frame.
    #[arg(long, default_value = "config/robots/kr60.toml")]
    pub robot: PathBuf,
    /// Axis positions A1..A6 before any motion arrives (deg).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = HOME_DEG)]
    pub static_deg: Vec<f64>,
    /// IPO cycle of the motion feed (ms).
    #[arg(long, default_value_t = 4.0)]
    pub motion_cycle_ms: f64,
    /// RDT output rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// Internal sample rate counted by ft_sequence (Hz).
    #[arg(long, default_value_t = 7000.0)]
    pub internal_rate_hz: f64,
    /// Calibration: counts per N.
    #[arg(long, default_value_t = 1_000_000.0)]
    pub counts_per_force: f64,
    /// Calibration: counts per N m.
    #[arg(long, default_value_t = 1_000_000.0)]
    pub counts_per_torque: f64,
    /// Zero offset Fx,Fy,Fz,Tx,Ty,Tz added to every reading (N, N m).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [0.0; 6])]
    pub offset: Vec<f64>,
    /// Noise standard deviation, force (N).
    #[arg(long, default_value_t = 0.0)]
    pub noise_force_n: f64,
    /// Noise standard deviation, torque (N m).
    #[arg(long, default_value_t = 0.0)]
    pub noise_torque_nm: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Origin of the physical sensor frame in the model's sensor frame (mm).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [0.0; 3])]
    pub sensor_xyz_mm: Vec<f64>,
    /// Orientation of the physical sensor frame in the model's sensor frame, roll,pitch,yaw (deg).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = [0.0; 3])]
    pub sensor_rpy_deg: Vec<f64>,
    /// Status fault AT_S:DURATION_S[:WORD] (WORD decimal or 0x hex, default 0x80000000); repeatable.
    #[arg(long)]
    pub status_fault: Vec<String>,
    /// Dropout AT_S:DURATION_S: records counted but not sent; repeatable.
    #[arg(long)]
    pub dropout: Vec<String>,
    /// Truncation AT_S:DURATION_S: records sent cut to 20 bytes; repeatable.
    #[arg(long)]
    pub truncate: Vec<String>,
    /// Restart the sensor this many seconds after the first start request.
    #[arg(long)]
    pub restart_at_s: Option<f64>,
    /// How long the restart takes (s).
    #[arg(long, default_value_t = 0.5)]
    pub restart_downtime_s: f64,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration_s: Option<f64>,
}

fn window(key: &str, text: &str, with_status: bool) -> anyhow::Result<FaultWindow> {
    let bad = || {
        anyhow::anyhow!(
            "{key}: expected AT_S:DURATION_S{} ({text})",
            if with_status { "[:WORD]" } else { "" }
        )
    };
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() < 2 || parts.len() > 2 + usize::from(with_status) {
        return Err(bad());
    }
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
    let (at_s, duration_s) = (num(parts[0]).ok_or_else(bad)?, num(parts[1]).ok_or_else(bad)?);
    let status = match parts.get(2) {
        None => 0x8000_0000,
        Some(w) => {
            let w = w.trim();
            let v = match w.strip_prefix("0x") {
                Some(h) => u32::from_str_radix(h, 16).ok(),
                None => w.parse::<u32>().ok(),
            };
            v.filter(|v| *v != 0)
                .ok_or_else(|| anyhow::anyhow!("{key}: WORD must be a non-zero u32 ({w})"))?
        }
    };
    Ok(FaultWindow { at_s, duration_s, status })
}

fn finite<const N: usize>(key: &str, v: &[f64]) -> anyhow::Result<[f64; N]> {
    let a: [f64; N] =
        v.try_into().map_err(|_| anyhow::anyhow!("{key}: needs {N} comma-separated values ({})", v.len()))?;
    if let Some(x) = a.iter().find(|x| !x.is_finite()) {
        bail!("{key}: every value must be finite ({x})");
    }
    Ok(a)
}

fn positive(key: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { bail!("{key}: must be positive ({v})") }
}

/// The simulator's configuration from the arguments.
pub fn config(a: &SimNetftArgs) -> anyhow::Result<NetftConfig> {
    let rate_hz = positive("--rate-hz", a.rate_hz)?;
    if rate_hz > 7000.0 {
        bail!("--rate-hz: the Net F/T streams at most 7000 Hz ({rate_hz})");
    }
    for (key, v) in [("--noise-force-n", a.noise_force_n), ("--noise-torque-nm", a.noise_torque_nm)] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{key}: must be >= 0 ({v})");
        }
    }
    if !(a.restart_downtime_s.is_finite() && a.restart_downtime_s >= 0.0) {
        bail!("--restart-downtime-s: must be >= 0 ({})", a.restart_downtime_s);
    }
    if let Some(t) = a.restart_at_s.filter(|t| !(t.is_finite() && *t >= 0.0)) {
        bail!("--restart-at-s: must be >= 0 ({t})");
    }
    let xyz = finite::<3>("--sensor-xyz-mm", &a.sensor_xyz_mm)?;
    let rpy = finite::<3>("--sensor-rpy-deg", &a.sensor_rpy_deg)?;
    let sensor_in_model = IsometryMatrix3::from_parts(
        Translation3::from(Vector3::from(xyz) * 1e-3),
        Rotation3::from_euler_angles(rpy[0].to_radians(), rpy[1].to_radians(), rpy[2].to_radians()),
    );
    let duration = match a.duration_s {
        None => None,
        Some(d) => Some(Duration::from_secs_f64(positive("--duration-s", d)?)),
    };
    Ok(NetftConfig {
        listen: a.listen,
        motion_listen: a.motion_listen,
        static_axes_deg: finite::<6>("--static-deg", &a.static_deg)?,
        motion_cycle_s: positive("--motion-cycle-ms", a.motion_cycle_ms)? * 1e-3,
        rate_hz,
        internal_rate_hz: positive("--internal-rate-hz", a.internal_rate_hz)?,
        counts_per_force: positive("--counts-per-force", a.counts_per_force)?,
        counts_per_torque: positive("--counts-per-torque", a.counts_per_torque)?,
        offset: finite::<6>("--offset", &a.offset)?,
        noise_sigma: [a.noise_force_n, a.noise_torque_nm],
        seed: a.seed,
        sensor_in_model,
        status_faults: a
            .status_fault
            .iter()
            .map(|t| window("--status-fault", t, true))
            .collect::<Result<_, _>>()?,
        dropouts: a.dropout.iter().map(|t| window("--dropout", t, false)).collect::<Result<_, _>>()?,
        truncations: a.truncate.iter().map(|t| window("--truncate", t, false)).collect::<Result<_, _>>()?,
        restart_at_s: a.restart_at_s,
        restart_downtime_s: a.restart_downtime_s,
        duration,
        robot: RobotAxes::new(load_robot(&a.robot)?),
    })
}

pub fn run_cli(a: &SimNetftArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let cfg = config(a)?;
    let socket = UdpSocket::bind(cfg.listen).with_context(|| format!("--listen {}", cfg.listen))?;
    socket.set_nonblocking(true)?;
    let motion = match cfg.motion_listen {
        Some(m) => {
            let s = UdpSocket::bind(m).with_context(|| format!("--motion-listen {m}"))?;
            s.set_nonblocking(true)?;
            Some(s)
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::SeqCst)).context("signal handler")?;
    let motion_addr = match &motion {
        Some(m) => m.local_addr()?.to_string(),
        None => "off".to_string(),
    };
    eprintln!("sim-netft: RDT on {}, motion feed on {motion_addr}", socket.local_addr()?);
    let summary = run_on(&cfg, &socket, motion.as_ref(), &stop)?;
    writeln!(out, "{}", serde_json::to_string(&summary)?)?;
    out.flush()?;
    Ok(())
}
