//! The demo's replay: spawn the mock bridge (this executable's `bridge-mock` subcommand) or
//! the simulated KUKA rig (`kuka_sim.rs`), run the daemon in-process on the plan (fresh or
//! reused from the cache), show progress, print the statistics. Every child is killed on
//! every exit path (a guard with `Drop`).

use std::io::Write;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use orbitrig::model::robot::Robot;
use orbitrig::runtime::config::load_daemon_config;
use orbitrig::runtime::daemon::{DaemonOptions, install_signal_handler, run as run_daemon};
use orbitrig::runtime::plan::{ScenarioPlanSource, ServoPlan};
use orbitrig_ipc::{ClientPorts, ServiceNames, ServoMode};

use crate::kuka_sim::KukaSimRig;

/// Kills and reaps the child when dropped.
pub(crate) struct ChildGuard(pub(crate) Option<Child>);

impl ChildGuard {
    /// Sends `signal` ("TERM", "INT"), then waits up to `limit` for the report on stdout;
    /// SIGKILL after that.
    pub(crate) fn finish(mut self, signal: &str, limit: Duration) -> anyhow::Result<String> {
        let mut child = self.0.take().context("child already gone")?;
        let _ = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status();
        let end = Instant::now() + limit;
        while child.try_wait()?.is_none() {
            if Instant::now() > end {
                let _ = child.kill();
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let out = child.wait_with_output()?;
        Ok(String::from_utf8_lossy(&out.stdout).to_string())
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Which robot interface the demo replays through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DemoBridge {
    /// The mock bridge: tracks setpoints, F/T from the dynamics model.
    Mock,
    /// `orbitrig-bridge-kuka` against the simulated KR C4 (RSI) and Net F/T, real time only.
    KukaSim,
}

/// The robot side of a replay.
enum Rig {
    Mock(ChildGuard),
    Kuka(KukaSimRig),
}

/// Replays `plan` through `bridge`; the KUKA path takes its settings from `kuka_config`.
pub fn replay(
    plan: ServoPlan,
    robot: &Robot,
    config_file: &Path,
    speed: f64,
    bridge: DemoBridge,
    kuka_config: &Path,
    out: &mut dyn Write,
) -> anyhow::Result<()> {
    if !(speed.is_finite() && speed > 0.0) {
        anyhow::bail!("--speed must be > 0 ({speed})");
    }
    if bridge == DemoBridge::KukaSim && speed != 1.0 {
        anyhow::bail!(
            "--bridge kuka-sim replays in real time (the KRC is the clock): --speed must be 1 ({speed})"
        );
    }
    let mut config = load_daemon_config(config_file)?;
    // Our own prefix: a daemon already serving on the default one is left alone.
    config.service_prefix = format!("orbitrig-demo-{}/", std::process::id());
    let duration = plan.duration_s();
    let start_s = plan.track.start_s();
    let shutdown = install_signal_handler()?;

    let rig = match bridge {
        DemoBridge::Mock => {
            let exe = std::env::current_exe().context("locating this executable to spawn the mock bridge")?;
            let child = Command::new(&exe)
                .args(["bridge-mock", "--prefix", &config.service_prefix, "--robot"])
                .arg(&config.robot_file)
                .args(["--rate-hz", &config.servo.rate_hz.to_string(), "--speed", &speed.to_string()])
                .stdout(Stdio::piped())
                .stderr(Stdio::inherit())
                .spawn()
                .with_context(|| format!("spawning {} bridge-mock", exe.display()))?;
            let mock = ChildGuard(Some(child));
            writeln!(
                out,
                "\nReplay: {:.0} s plan at {} Hz through the mock bridge (pid {}), speed x{speed}{}",
                duration,
                config.servo.rate_hz,
                mock.0.as_ref().map_or(0, |c| c.id()),
                if speed == 1.0 { " (soft real time)" } else { " (faster than real time: a quick look)" }
            )?;
            Rig::Mock(mock)
        }
        DemoBridge::KukaSim => {
            // The KRC runs a little longer than the approach and the plan need.
            let rig = KukaSimRig::start(&config.service_prefix, kuka_config, duration + 120.0)?;
            writeln!(
                out,
                "\nReplay: {:.0} s plan at {} Hz through orbitrig-bridge-kuka ({}) to the simulated KR C4 \
                 (RSI on {}) and Net F/T, in real time",
                duration,
                config.servo.rate_hz,
                kuka_config.display(),
                rig.rsi()
            )?;
            Rig::Kuka(rig)
        }
    };
    out.flush()?;

    let done = Arc::new(AtomicBool::new(false));
    let progress = {
        let (done, prefix) = (done.clone(), config.service_prefix.clone());
        std::thread::spawn(move || progress_bar(&prefix, &done))
    };
    let opts = DaemonOptions {
        config,
        robot: robot.clone(),
        initial_plan: Some(Box::new(plan)),
        initial_request: None,
        autostart: true,
        exit_when_finished: true,
        speed,
    };
    let result = run_daemon(opts, Box::new(ScenarioPlanSource), shutdown.clone());
    done.store(true, Ordering::SeqCst);
    let _ = progress.join();
    let report = result?;
    let (b, kuka) = match rig {
        Rig::Mock(mock) => {
            let text = mock.finish("TERM", Duration::from_secs(5))?;
            (serde_json::from_str(text.trim()).unwrap_or_default(), None)
        }
        Rig::Kuka(rig) => (serde_json::Value::default(), Some(rig)),
    };

    let us = |ns: u64| ns as f64 / 1e3;
    let reached = report.plan_time_s - start_s;
    let how = if shutdown.load(Ordering::SeqCst) {
        "interrupted (Ctrl-C): stopped with a jerk-limited ramp"
    } else if reached >= duration {
        "finished"
    } else if report.counters.bridge_disabled_stops > 0 {
        "stopped before the end: the bridge reported the robot disabled or faulted (see below; `ctl resume` would go on)"
    } else {
        "stopped before the end by a monitor (see below)"
    };
    writeln!(
        out,
        "\nReplay {how}: plan time reached {reached:.2} / {duration:.2} s, final state {}",
        report.final_mode.name()
    )?;
    writeln!(
        out,
        "  cycles {} at {:.1} us wall period; lateness p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; \
         missed cycles {}",
        report.cycles,
        us(report.period_ns),
        us(report.lateness_ns[0]),
        us(report.lateness_ns[1]),
        us(report.lateness_ns[2]),
        us(report.lateness_ns[3]),
        report.missed_cycles
    )?;
    let c = report.counters;
    if let Some(rig) = kuka {
        writeln!(
            out,
            "  setpoints sent {}; limit violations refused by the daemon {}; stops on a disabled robot {}; \
             gamma_M suspended cycles {}",
            c.setpoints, c.limit_rejections, c.bridge_disabled_stops, c.ft_suspended_cycles
        )?;
        rig.finish(out)?;
    } else {
        writeln!(out, "  {}", setpoint_accounting(c.setpoints, &b))?;
        writeln!(
            out,
            "  limit violations: {} counted by the bridge, {} refused by the daemon",
            b["limit_violations"], c.limit_rejections
        )?;
    }
    writeln!(
        out,
        "  monitors: gamma_M (Eq. 9) excursions {}, tracking excursions {}, stale events {}, not-following events {}",
        c.monitors.ft_excursions,
        c.monitors.tracking_excursions,
        c.monitors.stale_events,
        c.monitors.not_following_events
    )?;
    writeln!(out, "  RT set-up: {}", report.rt)?;
    if report.final_mode == ServoMode::Fault {
        anyhow::bail!("the servo faulted during the replay");
    }
    Ok(())
}

/// Where every setpoint the daemon sent went, from the mock's report: received, sent before
/// the mock subscribed, overwritten in its receive buffer (iceoryx2 keeps the newest
/// `CYCLIC_BUFFER` samples; a mock descheduled for longer loses the oldest, one gap each
/// time), or sent after its last read.
fn setpoint_accounting(sent: u64, b: &serde_json::Value) -> String {
    let n = |k: &str| b[k].as_u64().unwrap_or(0);
    let (received, skipped, gaps, first, last) =
        (n("received"), n("skipped"), n("gaps"), n("first_sequence"), n("last_sequence"));
    let before = first.saturating_sub(1);
    let after = sent.saturating_sub(last);
    let missing = sent.saturating_sub(received);
    let mut text = format!("setpoints sent {sent}, received by the bridge {received}");
    if missing == 0 {
        return text;
    }
    text += &format!("; not received {missing}:");
    if before + skipped + after == missing && n("daemon_sessions") <= 1 {
        text += &format!(
            " {before} sent before the bridge subscribed, {skipped} overwritten in its {}-setpoint receive buffer \
             ({gaps} gap(s): the bridge was descheduled for longer than the buffer lasts), {after} after its last read",
            orbitrig_ipc::ports::CYCLIC_BUFFER
        );
    } else {
        text += &format!(
            " {skipped} skipped in {gaps} gap(s); the bridge saw {} daemon session(s), so the rest is not split",
            n("daemon_sessions")
        );
    }
    text
}

/// Draws `[#####.....] 42.0 %  t = 25.2 / 60.0 s  replaying` on stderr from the status service.
fn progress_bar(prefix: &str, done: &AtomicBool) {
    let Ok(names) = ServiceNames::new(prefix) else { return };
    let Ok((node, _)) = orbitrig_ipc::ports::node(&format!("orbitrig-demo-progress-{}", std::process::id()))
    else {
        return;
    };
    let Ok(ports) = ClientPorts::open(&node, &names) else { return };
    let mut err = std::io::stderr();
    let mut drawn = false;
    while !done.load(Ordering::SeqCst) {
        let mut last = None;
        while let Ok(Some(s)) = ports.status.receive() {
            last = Some(*s.payload());
        }
        if let Some(s) = last {
            let frac = if s.plan_duration_s > 0.0 {
                (s.plan_time_s / s.plan_duration_s).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let n = (frac * 40.0).round() as usize;
            let state = ServoMode::from_u32(s.state).map_or("?", |m| m.name());
            let _ = write!(
                err,
                "\r  [{}{}] {:5.1} %  t = {:5.1} / {:.1} s  {:<12}",
                "#".repeat(n),
                ".".repeat(40 - n),
                100.0 * frac,
                s.plan_time_s,
                s.plan_duration_s,
                state
            );
            let _ = err.flush();
            drawn = true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    if drawn {
        let _ = writeln!(err);
    }
}
