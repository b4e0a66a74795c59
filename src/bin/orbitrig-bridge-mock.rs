//! `orbitrig-bridge-mock`: the mock robot interface process (also `orbitrig bridge-mock`).
//! Parses arguments and calls [`orbitrig::bridge::mock::run`]; prints its report
//! as one JSON line at exit.

use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use orbitrig::bridge::mock::args::{BridgeMockArgs, DaemonSide};
use orbitrig::bridge::mock::run;

#[derive(Debug, Parser)]
#[command(
    name = "orbitrig-bridge-mock",
    version,
    about = "Mock KR60 robot interface for the orbitrig daemon"
)]
struct Cli {
    #[command(flatten)]
    args: BridgeMockArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // As `orbitrig`: parse, print what was parsed, run nothing (tests of documented commands).
    if std::env::var_os("ORBITRIG_PARSE_ONLY").is_some_and(|v| !v.is_empty()) {
        println!("{cli:?}");
        return ExitCode::SUCCESS;
    }
    match real_main(&cli.args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", orbitrig::config::error::error_chain_text(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

/// Runs the mock until SIGINT/SIGTERM (or its idle timeout), then prints the report.
pub fn real_main(args: &BridgeMockArgs) -> anyhow::Result<()> {
    // The handler first: a SIGTERM that arrives while the files are read must still end in
    // the report, not kill the process silently.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, std::sync::atomic::Ordering::SeqCst))
        .context("signal handler")?;
    let cfg = args.config(daemon_side(args)?.as_ref()).map_err(anyhow::Error::msg)?;
    // `ORBITRIG_ICEORYX2_CONFIG` or the iceoryx2.toml beside `--config`: the same iceoryx2
    // root path as the daemon's.
    orbitrig::runtime::iox_config::apply_selected(args.config.as_deref())?;
    let report = run(&cfg, &stop)?;
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

/// Prefix, servo rate and robot file of the daemon configuration `--config` names.
fn daemon_side(args: &BridgeMockArgs) -> anyhow::Result<Option<DaemonSide>> {
    let Some(file) = &args.config else { return Ok(None) };
    let c = orbitrig::runtime::config::load_daemon_config(file)?;
    Ok(Some(DaemonSide {
        service_prefix: c.service_prefix,
        rate_hz: c.servo.rate_hz,
        robot_file: c.robot_file,
    }))
}
