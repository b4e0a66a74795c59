//! `orbitrig serve`: the controller daemon until SIGINT/SIGTERM (then a jerk-limited stop).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use clap::Args;
use orbitrig::config::robot::load_robot;
use orbitrig::runtime::config::load_daemon_config;
use orbitrig::runtime::daemon::{DaemonOptions, DaemonReport, install_signal_handler, run as run_daemon};
use orbitrig::runtime::iox_config::apply_selected as apply_iceoryx2_config;
use orbitrig::runtime::plan::ScenarioPlanSource;
use orbitrig_ipc::ServoMode;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Daemon configuration.
    #[arg(long, default_value = "config/orbitrig.toml")]
    pub config: PathBuf,
    /// Override the configured service prefix.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Plan this scenario at start.
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// Start the plan as soon as the bridge reports a state.
    #[arg(long)]
    pub start: bool,
    /// Exit once the started plan has been replayed and the robot holds.
    #[arg(long)]
    pub exit_when_finished: bool,
    /// Run the loop this many times faster than real time (setpoints keep the nominal period).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Write the per-cycle record to this CSV file (overrides `[record]`; `orbitrig report` reads it).
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// Logs through `tracing` (RUST_LOG overrides the `info` default); see [`init_tracing_at`].
pub fn init_tracing() {
    init_tracing_at("info");
}

/// Logs through `tracing` at `level` unless RUST_LOG says otherwise: to journald, with the
/// event's fields as journal fields (`ORBITRIG_<NAME>=`), when stderr is the journal
/// stream systemd connected (`JOURNAL_STREAM`, systemd.exec(5)); otherwise, or when the
/// journald socket cannot be reached, human-readable text on stderr, coloured only when
/// stderr is a terminal.
pub fn init_tracing_at(level: &str) {
    let filter = || {
        tracing_subscriber::EnvFilter::try_from_default_env()
            .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level))
    };
    let mut journald_error = None;
    if stderr_is_journal() {
        match tracing_journald::layer() {
            Ok(layer) => {
                let layer = layer.with_field_prefix(Some("ORBITRIG".into()));
                if tracing_subscriber::registry().with(filter()).with(layer).try_init().is_ok() {
                    return;
                }
            }
            Err(e) => journald_error = Some(e),
        }
    }
    // Colour only on a terminal: a log file or a pipe (`2> serve.log`, `| tee`) gets plain text.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter())
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
    if let Some(e) = journald_error {
        tracing::warn!("stderr is the journal but its socket is not reachable ({e}): logging text to stderr");
    }
}

/// Whether stderr is the stream named by `JOURNAL_STREAM` (device:inode), as systemd.exec(5)
/// advises: the variable alone may have been inherited by a process whose stderr was redirected.
fn stderr_is_journal() -> bool {
    use std::os::fd::AsFd;
    use std::os::unix::fs::MetadataExt;
    let Some((dev, ino)) = std::env::var("JOURNAL_STREAM").ok().as_deref().and_then(parse_journal_stream)
    else {
        return false;
    };
    let Ok(fd) = std::io::stderr().as_fd().try_clone_to_owned() else {
        return false;
    };
    std::fs::File::from(fd).metadata().is_ok_and(|m| m.dev() == dev && m.ino() == ino)
}

/// `JOURNAL_STREAM`'s `<device>:<inode>`, both decimal.
fn parse_journal_stream(v: &str) -> Option<(u64, u64)> {
    let (dev, ino) = v.split_once(':')?;
    Some((dev.parse().ok()?, ino.parse().ok()?))
}

pub fn run(args: &ServeArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    init_tracing();
    let mut config = load_daemon_config(&args.config)?;
    if let Some(p) = &args.prefix {
        config.service_prefix = p.clone();
    }
    if let Some(path) = &args.record {
        config.record.enabled = true;
        config.record.path = path.clone();
    }
    if !(args.speed > 0.0 && args.speed.is_finite()) {
        anyhow::bail!("--speed must be > 0 ({})", args.speed);
    }
    let robot = load_robot(&config.robot_file)?;
    // Before any iceoryx2 node exists (the daemon's threads create them).
    if let Some((file, root)) = apply_iceoryx2_config(Some(&args.config))? {
        tracing::info!(file = %file.display(), root_path = %root, "iceoryx2 configuration");
    }
    let shutdown = install_signal_handler()?;
    tracing::info!(
        prefix = %config.service_prefix,
        rate_hz = config.servo.rate_hz,
        "orbitrig serve: {}",
        args.config.display()
    );
    let opts = DaemonOptions {
        config,
        robot,
        initial_plan: None,
        initial_request: args.plan.as_ref().map(|p| p.display().to_string()),
        autostart: args.start,
        exit_when_finished: args.exit_when_finished,
        speed: args.speed,
    };
    let report = run_daemon(opts, Box::new(ScenarioPlanSource), shutdown)?;
    write_report(&report, out)?;
    if report.final_mode == ServoMode::Fault {
        anyhow::bail!("the servo ended in fault");
    }
    Ok(())
}

/// The cycle statistics of a run.
pub fn write_report(r: &DaemonReport, out: &mut dyn Write) -> std::io::Result<()> {
    let us = |ns: u64| ns as f64 / 1e3;
    writeln!(
        out,
        "servo: {} cycles at {:.1} us, final state {}",
        r.cycles,
        us(r.period_ns),
        r.final_mode.name()
    )?;
    writeln!(
        out,
        "lateness: p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; missed cycles {}",
        us(r.lateness_ns[0]),
        us(r.lateness_ns[1]),
        us(r.lateness_ns[2]),
        us(r.lateness_ns[3]),
        r.missed_cycles
    )?;
    let c = &r.counters;
    writeln!(
        out,
        "setpoints {}; limit rejections {}; gamma_M excursions {}; tracking excursions {}; stale events {}; \
         not-following events {}; rejected bridge states {}",
        c.setpoints,
        c.limit_rejections,
        c.monitors.ft_excursions,
        c.monitors.tracking_excursions,
        c.monitors.stale_events,
        c.monitors.not_following_events,
        c.rejected_states
    )?;
    writeln!(
        out,
        "bridge: round trip p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms; stops on a disabled bridge {}; gamma_M \
         suspended cycles {}",
        r.round_trip_ns[0] as f64 / 1e6,
        r.round_trip_ns[1] as f64 / 1e6,
        r.round_trip_ns[2] as f64 / 1e6,
        c.bridge_disabled_stops,
        c.ft_suspended_cycles
    )?;
    writeln!(out, "RT: {}", r.rt)
}

#[cfg(test)]
mod tests {
    use super::parse_journal_stream;

    #[test]
    fn journal_stream_is_device_colon_inode() {
        assert_eq!(parse_journal_stream("8:12345"), Some((8, 12345)));
        assert_eq!(parse_journal_stream("8:"), None);
        assert_eq!(parse_journal_stream("8"), None);
        assert_eq!(parse_journal_stream("x:1"), None);
    }
}
