//! `config/bridge-kuka.toml` → [`KukaConfig`], validated like every other file
//! (`file:key: problem (value)`, unknown keys refused).

use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use serde::Deserialize;

use crate::config::error::{ConfigError, Validator, parse_toml, read_file};
use crate::config::robot::load_robot;
use crate::model::robot::{N_JOINTS, Robot};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    service_prefix: String,
    robot: PathBuf,
    fifo_priority: i32,
    rsi: RsiFile,
    netft: Option<NetFtFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RsiFile {
    listen: String,
    krc_address: Option<String>,
    rob_type: String,
    sen_type: String,
    cycle_ms: f64,
    apply_lead_cycles: f64,
    setpoint_delay_ms: f64,
    max_step_deg: [f64; N_JOINTS],
    range_margin_deg: f64,
    stale_cycles: u32,
    krc_silence_cycles: u32,
    session_end_ms: f64,
    max_ipoc_jump_cycles: u32,
    fault_clear_cycles: u32,
    velocity_filter_ms: f64,
    latency_report_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NetFtFile {
    address: String,
    counts_per_force: f64,
    counts_per_torque: f64,
    sensor_position_mm: [f64; 3],
    sensor_rpy_deg: [f64; 3],
    max_sequence_gap: u32,
    timeout_ms: f64,
    rerequest_ms: f64,
    tare: String,
    tare_records: u32,
    tare_max_speed_deg_s: f64,
}

/// The RSI side.
#[derive(Debug, Clone, PartialEq)]
pub struct RsiConfig {
    /// Listening address for the KRC's datagrams.
    pub listen: SocketAddr,
    /// The only address accepted as the KRC's, if given.
    pub krc_address: Option<IpAddr>,
    /// Expected `<Rob Type>`.
    pub rob_type: String,
    /// `<Sen Type>` of the replies.
    pub sen_type: String,
    /// RSI cycle (s).
    pub cycle_s: f64,
    /// Cycles from a datagram's arrival to the time its reply's correction applies.
    pub apply_lead_cycles: f64,
    /// How far behind the time a correction applies the daemon's setpoints are played back
    /// (s): the jitter buffer of `playout`.
    pub setpoint_delay_s: f64,
    /// Largest AK change per cycle (deg), A1..A6.
    pub max_step_deg: [f64; N_JOINTS],
    /// Margin inside the robot file's range (deg).
    pub range_margin_deg: f64,
    /// Cycles without a new setpoint before holding.
    pub stale_cycles: u32,
    /// Cycles without a KRC datagram before `ENABLED` is cleared (the session is suspended).
    pub krc_silence_cycles: u32,
    /// Silence after which the session is over: the next datagram is a new RSI session with
    /// its own start position (s). A shorter silence resumes the same session.
    pub session_end_s: f64,
    /// Largest accepted IPOC advance, in cycles.
    pub max_ipoc_jump_cycles: u32,
    /// Cycles a FAULT stays set after its last cause.
    pub fault_clear_cycles: u32,
    /// Time constant of the velocity low-pass (s).
    pub velocity_filter_s: f64,
    /// Latency log period (s, 0 = at exit only).
    pub latency_report_s: f64,
}

/// When the F/T reading is tared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tare {
    /// Once at start-up with the robot at rest (and on SIGUSR1).
    Startup,
    /// Never (SIGUSR1 still tares).
    None,
}

/// The Net F/T side.
#[derive(Debug, Clone, PartialEq)]
pub struct NetFtConfig {
    /// The sensor's RDT address.
    pub address: SocketAddr,
    /// Counts per N.
    pub counts_per_force: f64,
    /// Counts per N m.
    pub counts_per_torque: f64,
    /// Pose of the sensor's own frame in the model's F/T sensor frame.
    pub sensor_in_model: IsometryMatrix3<f64>,
    /// Largest accepted rdt_sequence step.
    pub max_sequence_gap: u32,
    /// No record for this long clears FT_VALID (s).
    pub timeout_s: f64,
    /// Streaming re-request period while silent (s).
    pub rerequest_s: f64,
    /// Tare policy.
    pub tare: Tare,
    /// Records averaged per tare.
    pub tare_records: u32,
    /// At rest below this speed on every axis (rad/s).
    pub tare_max_speed_rad_s: f64,
}

/// Everything the bridge needs.
#[derive(Debug, Clone)]
pub struct KukaConfig {
    /// The file it came from.
    pub file: PathBuf,
    /// iceoryx2 service prefix.
    pub service_prefix: String,
    /// The robot model (axis map, ranges, dynamics for the tare).
    pub robot: Robot,
    /// SCHED_FIFO priority of the RSI thread (0 = none).
    pub fifo_priority: i32,
    /// RSI settings.
    pub rsi: RsiConfig,
    /// Net F/T settings, if a sensor is configured.
    pub netft: Option<NetFtConfig>,
}

/// Reads and validates a bridge file.
pub fn load_kuka_config(file: &Path) -> Result<KukaConfig, ConfigError> {
    let text = read_file(file)?;
    parse_kuka_config(file, &text)
}

/// Parses and validates bridge TOML; the robot path is resolved against `file`'s folder.
pub fn parse_kuka_config(file: &Path, text: &str) -> Result<KukaConfig, ConfigError> {
    let raw: File = parse_toml(file, text)?;
    let v = Validator::new(file);
    if raw.service_prefix.is_empty() {
        return Err(v.error("service_prefix", "must not be empty", "\"\""));
    }
    if !(0..=99).contains(&raw.fifo_priority) {
        return Err(v.error("fifo_priority", "must be in [0, 99]", raw.fifo_priority));
    }
    let robot_path = file.parent().unwrap_or(Path::new(".")).join(&raw.robot);
    let robot = load_robot(&robot_path)?;
    let rsi = rsi(&v, &raw.rsi)?;
    let netft = raw.netft.as_ref().map(|n| netft(&v, n)).transpose()?;
    Ok(KukaConfig {
        file: file.to_path_buf(),
        service_prefix: raw.service_prefix,
        robot,
        fifo_priority: raw.fifo_priority,
        rsi,
        netft,
    })
}

fn socket_addr(v: &Validator<'_>, key: &str, s: &str) -> Result<SocketAddr, ConfigError> {
    s.parse().map_err(|_| v.error(key, "must be IP:PORT", format!("{s:?}")))
}

fn count(v: &Validator<'_>, key: &str, n: u32, lo: u32, hi: u32) -> Result<u32, ConfigError> {
    if (lo..=hi).contains(&n) { Ok(n) } else { Err(v.error(key, &format!("must be in [{lo}, {hi}]"), n)) }
}

fn rsi(v: &Validator<'_>, r: &RsiFile) -> Result<RsiConfig, ConfigError> {
    let krc_address = r
        .krc_address
        .as_deref()
        .map(|s| {
            s.parse::<IpAddr>()
                .map_err(|_| v.error("rsi.krc_address", "must be an IP address", format!("{s:?}")))
        })
        .transpose()?;
    for (key, s) in [("rsi.rob_type", &r.rob_type), ("rsi.sen_type", &r.sen_type)] {
        // It goes into an XML attribute verbatim: plain characters only.
        if s.is_empty()
            || s.len() > 32
            || !s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        {
            return Err(v.error(key, "must be 1..32 letters, digits, '_' or '-'", format!("{s:?}")));
        }
    }
    let cycle_ms = v.in_range("rsi.cycle_ms", r.cycle_ms, 1.0, 100.0)?;
    let mut max_step_deg = v.finite_array("rsi.max_step_deg", r.max_step_deg)?;
    for (i, s) in max_step_deg.iter_mut().enumerate() {
        *s = v.in_range(&format!("rsi.max_step_deg[{i}]"), *s, 1e-6, 10.0)?;
    }
    Ok(RsiConfig {
        listen: socket_addr(v, "rsi.listen", &r.listen)?,
        krc_address,
        rob_type: r.rob_type.clone(),
        sen_type: r.sen_type.clone(),
        cycle_s: cycle_ms * 1e-3,
        apply_lead_cycles: v.in_range("rsi.apply_lead_cycles", r.apply_lead_cycles, 0.0, 4.0)?,
        setpoint_delay_s: v.in_range("rsi.setpoint_delay_ms", r.setpoint_delay_ms, 0.0, 100.0)? * 1e-3,
        max_step_deg,
        range_margin_deg: v.in_range("rsi.range_margin_deg", r.range_margin_deg, 0.0, 30.0)?,
        stale_cycles: count(v, "rsi.stale_cycles", r.stale_cycles, 1, 10_000)?,
        krc_silence_cycles: count(v, "rsi.krc_silence_cycles", r.krc_silence_cycles, 1, 10_000)?,
        session_end_s: {
            // Never shorter than the silence that suspends the session.
            let floor_ms = f64::from(r.krc_silence_cycles) * cycle_ms;
            v.in_range("rsi.session_end_ms", r.session_end_ms, floor_ms, 600_000.0)? * 1e-3
        },
        max_ipoc_jump_cycles: count(v, "rsi.max_ipoc_jump_cycles", r.max_ipoc_jump_cycles, 1, 1_000_000)?,
        fault_clear_cycles: count(v, "rsi.fault_clear_cycles", r.fault_clear_cycles, 0, 1_000_000)?,
        velocity_filter_s: v.in_range("rsi.velocity_filter_ms", r.velocity_filter_ms, 0.0, 1000.0)? * 1e-3,
        latency_report_s: v.in_range("rsi.latency_report_s", r.latency_report_s, 0.0, 86_400.0)?,
    })
}

fn netft(v: &Validator<'_>, n: &NetFtFile) -> Result<NetFtConfig, ConfigError> {
    let p = v.finite_array("netft.sensor_position_mm", n.sensor_position_mm)?;
    let r = v.finite_array("netft.sensor_rpy_deg", n.sensor_rpy_deg)?;
    let rot = Rotation3::from_euler_angles(r[0].to_radians(), r[1].to_radians(), r[2].to_radians());
    let tare = match n.tare.as_str() {
        "startup" => Tare::Startup,
        "none" => Tare::None,
        other => return Err(v.error("netft.tare", "must be \"startup\" or \"none\"", format!("{other:?}"))),
    };
    let timeout_ms = v.in_range("netft.timeout_ms", n.timeout_ms, 0.1, 10_000.0)?;
    let rerequest_ms = v.in_range("netft.rerequest_ms", n.rerequest_ms, 1.0, 60_000.0)?;
    Ok(NetFtConfig {
        address: socket_addr(v, "netft.address", &n.address)?,
        counts_per_force: v.positive("netft.counts_per_force", n.counts_per_force)?,
        counts_per_torque: v.positive("netft.counts_per_torque", n.counts_per_torque)?,
        sensor_in_model: IsometryMatrix3::from_parts(Translation3::from(Vector3::from(p) * 1e-3), rot),
        max_sequence_gap: count(v, "netft.max_sequence_gap", n.max_sequence_gap, 1, 1_000_000)?,
        timeout_s: timeout_ms * 1e-3,
        rerequest_s: rerequest_ms * 1e-3,
        tare,
        tare_records: count(v, "netft.tare_records", n.tare_records, 1, 1_000_000)?,
        tare_max_speed_rad_s: v.positive("netft.tare_max_speed_deg_s", n.tare_max_speed_deg_s)?.to_radians(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHIPPED: &str = include_str!("../../../config/bridge-kuka.toml");

    fn parse(text: &str) -> Result<KukaConfig, ConfigError> {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/bridge-kuka.toml");
        parse_kuka_config(&file, text)
    }

    fn mutated(from: &str, to: &str) -> String {
        assert!(SHIPPED.contains(from), "{from}");
        SHIPPED.replacen(from, to, 1)
    }

    #[test]
    fn shipped_file_loads_with_its_documented_defaults() {
        let c = parse(SHIPPED).unwrap();
        assert_eq!(c.rsi.listen, "0.0.0.0:49152".parse().unwrap());
        assert_eq!(c.rsi.sen_type, "ImFree");
        assert!((c.rsi.cycle_s - 0.004).abs() < 1e-15);
        assert_eq!(c.rsi.krc_address, None);
        let n = c.netft.unwrap();
        assert_eq!(n.address, "192.168.1.1:49152".parse().unwrap());
        assert_eq!(n.tare, Tare::Startup);
        assert_eq!(c.robot.axis_map.sign[0], -1.0);
        // The per-cycle step bound covers the robot's speed over one cycle with margin.
        for i in 0..N_JOINTS {
            let per_cycle = c.robot.limits.qd_max_rad_s[i].to_degrees() * c.rsi.cycle_s;
            assert!(c.rsi.max_step_deg[i] > per_cycle, "A{}", i + 1);
        }
    }

    #[test]
    fn bad_values_name_file_key_and_value() {
        let cases = [
            (mutated("cycle_ms = 4.0", "cycle_ms = 0.0"), "rsi.cycle_ms: must be in [1, 100] (0)"),
            (
                mutated("listen = \"0.0.0.0:49152\"", "listen = \"localhost\""),
                "rsi.listen: must be IP:PORT (\"localhost\")",
            ),
            (mutated("sen_type = \"ImFree\"", "sen_type = \"Im\\\"Free\""), "rsi.sen_type: must be 1..32"),
            (
                mutated("max_step_deg = [0.62", "max_step_deg = [-1.0"),
                "rsi.max_step_deg[0]: must be in [0.000001, 10] (-1)",
            ),
            (mutated("stale_cycles = 5", "stale_cycles = 0"), "rsi.stale_cycles: must be in [1, 10000] (0)"),
            (
                mutated("tare = \"startup\"", "tare = \"later\""),
                "netft.tare: must be \"startup\" or \"none\" (\"later\")",
            ),
            (
                mutated("counts_per_force = 1000000.0", "counts_per_force = 0.0"),
                "netft.counts_per_force: must be > 0 (0)",
            ),
            (
                mutated("# krc_address = \"192.168.1.10\"", "krc_address = \"krc\""),
                "rsi.krc_address: must be an IP address (\"krc\")",
            ),
            (mutated("fifo_priority = 80", "fifo_priority = 80\nbogus = 1"), "line "),
        ];
        for (text, want) in cases {
            let err = parse(&text).unwrap_err().to_string();
            let (file, rest) = err.split_once("bridge-kuka.toml:").expect(&err);
            assert!(!file.is_empty() && rest.starts_with(want), "got {err:?}, want {want:?}");
        }
    }

    #[test]
    fn netft_table_is_optional() {
        let start = SHIPPED.find("\n[netft]").unwrap();
        let c = parse(&SHIPPED[..start]).unwrap();
        assert!(c.netft.is_none());
    }
}
