//! `orbitrig`: the command-line front end. `main` parses arguments and calls `run`;
//! every subcommand lives in its own file.

mod bridge;
mod check;
mod ctl;
mod demo;
mod kin;
mod kuka_sim;
mod otg;
mod place;
mod plan;
mod replay;
mod report;
mod serve;
mod sim_krc;
mod sim_netft;
mod singular;
mod target;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "orbitrig",
    version,
    about = "Energy-optimal KR60 motion simulator for tumbling space targets"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The README's first command: plan Example 1 and show what the plan buys.
    Demo(demo::DemoArgs),
    /// Forward and inverse kinematics of the robot.
    #[command(subcommand)]
    Kin(kin::KinCommand),
    /// Validate a robot or scenario file.
    Check(check::CheckArgs),
    /// Sample the target's motion and the flange motion it implies.
    Target(target::TargetArgs),
    /// Jerk-limited time-optimal trajectories, JSON lines in and out.
    Otg(otg::OtgArgs),
    /// Plan the energy-optimal joint trajectory of a scenario and write the plan file.
    Plan(plan::PlanArgs),
    /// Where to put the test: search placements of the motion for the least energy, torque or margin.
    Place(place::PlaceArgs),
    /// Continuous wrist singularity: Table 3 (decoupling methods) or Table 4 (π_Opt vs π_Ns).
    Singular(singular::SingularArgs),
    /// The controller daemon: plan, approach, replay through the robot bridge.
    Serve(serve::ServeArgs),
    /// Send a command to the daemon.
    Ctl(ctl::CtlArgs),
    /// Show the daemon's live status.
    Status(ctl::StatusArgs),
    /// Summary and SVG figures of a per-cycle record (tracking, F/T against gamma_M, lateness).
    Report(report::ReportArgs),
    /// The mock robot interface (also the `orbitrig-bridge-mock` binary).
    BridgeMock(orbitrig::bridge::mock::args::BridgeMockArgs),
    /// The KUKA RSI + ATI Net F/T bridge (also the `orbitrig-bridge-kuka` binary).
    BridgeKuka(orbitrig::bridge::kuka::args::BridgeKukaArgs),
    /// A KR C4 RSI simulator (the controller side of the KUKA bridge), for tests and dry runs.
    SimKrc(sim_krc::SimKrcArgs),
    /// An ATI Net F/T RDT simulator streaming the model's wrench for the simulated motion.
    SimNetft(sim_netft::SimNetftArgs),
}

fn run(cli: Cli, out: &mut dyn Write) -> anyhow::Result<()> {
    // `ORBITRIG_ICEORYX2_CONFIG`, before any subcommand creates an iceoryx2 node.
    orbitrig::runtime::iox_config::apply_selected(None)?;
    match cli.command {
        Command::Demo(args) => demo::run(&args, out),
        Command::Kin(cmd) => kin::run(&cmd, out),
        Command::Check(args) => check::check(&args, out),
        Command::Target(args) => target::run(&args, out),
        Command::Otg(args) => otg::run(&args, out),
        Command::Plan(args) => plan::run(&args, out),
        Command::Place(args) => place::run(&args, out),
        Command::Singular(args) => singular::run(&args, out),
        Command::Serve(args) => serve::run(&args, out),
        Command::Ctl(args) => ctl::ctl(&args, out),
        Command::Status(args) => ctl::status(&args, out),
        Command::Report(args) => report::run(&args, out),
        Command::BridgeMock(args) => bridge::run(&args, out),
        Command::BridgeKuka(args) => bridge::run_kuka(&args, out),
        Command::SimKrc(args) => sim_krc::run_cli(&args, out),
        Command::SimNetft(args) => sim_netft::run_cli(&args, out),
    }
}

/// With this environment variable set (non-empty), `orbitrig …` parses its command line with
/// the real parser, prints what it parsed (`Debug`) and exits 0 without running anything
/// (a bad command line still fails as usual): how the tests check the README's and the
/// systemd units' command lines.
pub const PARSE_ONLY_ENV: &str = "ORBITRIG_PARSE_ONLY";

fn main() -> ExitCode {
    let cli = Cli::parse();
    if std::env::var_os(PARSE_ONLY_ENV).is_some_and(|v| !v.is_empty()) {
        println!("{cli:?}");
        return ExitCode::SUCCESS;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match run(cli, &mut out) {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that stopped early (`| head`) is not an error of ours.
        Err(err)
            if err
                .downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(err) => {
            let _ = out.flush();
            eprintln!("error: {}", orbitrig::config::error::error_chain_text(err.as_ref()));
            ExitCode::FAILURE
        }
    }
}
