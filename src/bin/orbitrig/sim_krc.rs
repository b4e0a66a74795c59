//! `orbitrig sim-krc`: a KR C4 RSI simulator (see `orbitrig::bridge::sim::krc`). Prints a
//! JSON summary at exit; exits non-zero when RSI stopped with an error (timeout,
//! correction limit, software limit switch).

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use orbitrig::bridge::sim::krc::{HOME_DEG, KrcConfig, run};
use orbitrig::bridge::sim::robot_axes::RobotAxes;
use orbitrig::config::robot::load_robot;

#[derive(Debug, Args)]
pub struct SimKrcArgs {
    /// The sensor (bridge) address: the Ethernet config's IP_NUMBER:PORT.
    #[arg(long, default_value = "127.0.0.1:49152")]
    pub sensor: SocketAddr,
    /// Local address to send from (port 0 = ephemeral, like the KRC).
    #[arg(long, default_value = "0.0.0.0:0")]
    pub bind: SocketAddr,
    /// IPO cycle in ms: 4 (IPO_FAST) or 12 (IPO).
    #[arg(long, default_value_t = 4)]
    pub cycle_ms: u64,
    /// SENTYPE: the Type the reply must carry.
    #[arg(long, default_value = "ImFree")]
    pub sentype: String,
    /// Axis positions where RSI is switched on, A1..A6 (deg).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = HOME_DEG)]
    pub start_deg: Vec<f64>,
    /// Robot file: axis speeds, software limits and the kinematics for RIst.
    #[arg(long, default_value = "config/robots/kr60.toml")]
    pub robot: PathBuf,
    /// Maximum axis speeds A1..A6 (deg/s); default: the robot file's joint speeds.
    #[arg(long, value_delimiter = ',')]
    pub speed_deg_s: Option<Vec<f64>>,
    /// IPO cycles AIPos trails the speed-limited setpoint.
    #[arg(long, default_value_t = 1)]
    pub lag_cycles: usize,
    /// Consecutive late packets that stop RSI (the Ethernet object's Timeout).
    #[arg(long, default_value_t = 100)]
    pub max_late_packets: u32,
    /// Count late packets in total since RSI_ON against --max-late-packets, not only consecutive ones.
    #[arg(long)]
    pub late_limit_total: bool,
    /// AXISCORRMON: |AK| bound per axis A1..A6 (deg); beyond it RSI stops.
    #[arg(long, value_delimiter = ',')]
    pub corr_max_deg: Option<Vec<f64>>,
    /// Do not stop at the robot file's software limit switches.
    #[arg(long)]
    pub no_software_limits: bool,
    /// IPOC of the first cycle (ms).
    #[arg(long, default_value_t = 100_000)]
    pub ipoc_start: u64,
    /// Digits after the decimal point in the documents (RSI's Precision).
    #[arg(long, default_value_t = 4)]
    pub precision: usize,
    /// Stop after this many IPO cycles.
    #[arg(long)]
    pub cycles: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Drives off (E-stop, RSI stops sending) this many seconds after start.
    #[arg(long)]
    pub drives_off_at_s: Option<f64>,
    /// Drives on again this many seconds after they went off (RSI restarts where the robot stands).
    #[arg(long)]
    pub drives_on_after_s: Option<f64>,
    /// Send the motion feed (measured axes every cycle) to this address (sim-netft --motion-listen).
    #[arg(long)]
    pub motion_feed: Option<SocketAddr>,
    /// Run the controller's clock under SCHED_FIFO at this priority (1..99; 0 = normal
    /// scheduling). A KRC is hard real time; on a shared machine a simulator at normal
    /// priority falls silent whenever real-time processes take the cores.
    #[arg(long, default_value_t = 0)]
    pub fifo_priority: i32,
}

fn seconds(key: &str, v: Option<f64>) -> anyhow::Result<Option<Duration>> {
    match v {
        None => Ok(None),
        Some(s) if s.is_finite() && s >= 0.0 => Ok(Some(Duration::from_secs_f64(s))),
        Some(s) => bail!("{key}: must be a non-negative number of seconds ({s})"),
    }
}

fn six(key: &str, v: &[f64], positive: bool) -> anyhow::Result<[f64; 6]> {
    let a: [f64; 6] =
        v.try_into().map_err(|_| anyhow::anyhow!("{key}: needs 6 comma-separated values ({})", v.len()))?;
    if let Some(x) = a.iter().find(|x| !x.is_finite() || (positive && **x <= 0.0)) {
        bail!("{key}: every value must be {} ({x})", if positive { "positive" } else { "finite" });
    }
    Ok(a)
}

/// The simulator's configuration from the arguments.
pub fn config(a: &SimKrcArgs) -> anyhow::Result<KrcConfig> {
    if !(1..=1000).contains(&a.cycle_ms) {
        bail!("--cycle-ms: must be 1..=1000 ms ({})", a.cycle_ms);
    }
    if a.max_late_packets == 0 {
        bail!("--max-late-packets: must be at least 1 (0)");
    }
    if a.lag_cycles > 1000 {
        bail!("--lag-cycles: at most 1000 cycles ({})", a.lag_cycles);
    }
    if a.precision > 12 {
        bail!("--precision: at most 12 digits ({})", a.precision);
    }
    if a.sentype.is_empty() || a.sentype.contains(['"', '<', '>', '&']) {
        bail!("--sentype: must be a plain non-empty name ({:?})", a.sentype);
    }
    let robot = load_robot(&a.robot)?;
    let axes = RobotAxes::new(robot);
    let speed_deg_s = match &a.speed_deg_s {
        Some(v) => six("--speed-deg-s", v, true)?,
        None => axes.speed_deg_s(),
    };
    let corr_max_deg = a.corr_max_deg.as_deref().map(|v| six("--corr-max-deg", v, true)).transpose()?;
    Ok(KrcConfig {
        sensor: a.sensor,
        bind: a.bind,
        cycle_ms: a.cycle_ms,
        sentype: a.sentype.clone(),
        start_deg: six("--start-deg", &a.start_deg, false)?,
        speed_deg_s,
        lag_cycles: a.lag_cycles,
        max_late_packets: a.max_late_packets,
        late_limit_total: a.late_limit_total,
        corr_max_deg,
        axis_range_deg: (!a.no_software_limits).then(|| axes.axis_range_deg()),
        ipoc_start: a.ipoc_start,
        decimals: a.precision,
        cycles: a.cycles,
        duration: seconds("--duration-s", a.duration_s)?,
        drives_off_at: seconds("--drives-off-at-s", a.drives_off_at_s)?,
        drives_on_after: seconds("--drives-on-after-s", a.drives_on_after_s)?,
        motion_feed: a.motion_feed,
        robot: Some(axes),
    })
}

pub fn run_cli(a: &SimKrcArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let cfg = config(a)?;
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::SeqCst)).context("signal handler")?;
    if !(0..=99).contains(&a.fifo_priority) {
        bail!("--fifo-priority: must be in [0, 99] ({})", a.fifo_priority);
    }
    if a.fifo_priority > 0
        && let Err(e) = orbitrig::rt::fifo(a.fifo_priority)
    {
        eprintln!("sim-krc: SCHED_FIFO {} refused ({e}): running at normal priority", a.fifo_priority);
    }
    eprintln!("sim-krc: RSI to {} every {} ms, SENTYPE {}", cfg.sensor, cfg.cycle_ms, cfg.sentype);
    let summary = run(&cfg, &stop)?;
    writeln!(out, "{}", serde_json::to_string(&summary)?)?;
    out.flush()?;
    if summary.stop_reason.is_error() {
        bail!("{}", summary.message);
    }
    Ok(())
}
