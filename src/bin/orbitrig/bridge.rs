//! `orbitrig bridge-mock`: the mock robot interface, as a subcommand so the demo can spawn
//! it from its own executable on a fresh clone (same arguments as `orbitrig-bridge-mock`;
//! `--config` reads the daemon's file here, in the binary, as `orbitrig-bridge-mock` does).

use std::io::Write;

use anyhow::Context;
use orbitrig::bridge::mock::args::{BridgeMockArgs, DaemonSide};
use orbitrig::bridge::mock::run as run_mock;

pub fn run(args: &BridgeMockArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let daemon = match &args.config {
        Some(file) => {
            let c = orbitrig::runtime::config::load_daemon_config(file)?;
            orbitrig::runtime::iox_config::apply_selected(Some(file))?;
            Some(DaemonSide {
                service_prefix: c.service_prefix,
                rate_hz: c.servo.rate_hz,
                robot_file: c.robot_file,
            })
        }
        None => None,
    };
    let cfg = args.config(daemon.as_ref()).map_err(anyhow::Error::msg)?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, std::sync::atomic::Ordering::SeqCst))
        .context("signal handler")?;
    let report = run_mock(&cfg, &stop)?;
    writeln!(out, "{}", serde_json::to_string(&report)?)?;
    out.flush()?;
    Ok(())
}

/// `orbitrig bridge-kuka`: the KUKA RSI + Net F/T bridge (same arguments as `orbitrig-bridge-kuka`).
pub fn run_kuka(
    args: &orbitrig::bridge::kuka::args::BridgeKukaArgs,
    out: &mut dyn Write,
) -> anyhow::Result<()> {
    orbitrig::bridge::kuka::args::init_tracing();
    let opts = args.options().map_err(anyhow::Error::msg)?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, std::sync::atomic::Ordering::SeqCst))
        .context("signal handler")?;
    let tare = orbitrig::bridge::kuka::os::tare_on_sigusr1()?;
    let report = orbitrig::bridge::kuka::run(&opts, &stop, tare)?;
    writeln!(out, "{}", serde_json::to_string(&report)?)?;
    out.flush()?;
    Ok(())
}
