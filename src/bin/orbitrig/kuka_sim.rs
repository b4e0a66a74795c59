//! `orbitrig demo --bridge kuka-sim`: the replay through the KUKA path — the real
//! `orbitrig-bridge-kuka` code (this executable's `bridge-kuka` subcommand) against the
//! simulated KR C4 (`sim-krc`) and the simulated Net F/T (`sim-netft`, fed the simulated
//! robot's motion), on 127.0.0.1 ports of the OS's choosing. Started in the commissioning
//! order: sensor, bridge, then RSI switched on; every child is stopped on every exit path.

use std::io::Write;
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use orbitrig::bridge::kuka::os::udp_listening;

use crate::replay::ChildGuard;

/// The three processes of the simulated rig.
pub struct KukaSimRig {
    netft: ChildGuard,
    bridge: ChildGuard,
    krc: ChildGuard,
    rsi: SocketAddr,
}

/// A free UDP port on 127.0.0.1 (bound, then released for the child to take).
fn free_port() -> anyhow::Result<SocketAddr> {
    Ok(UdpSocket::bind("127.0.0.1:0")?.local_addr()?)
}

fn spawn(exe: &Path, args: &[&str]) -> anyhow::Result<ChildGuard> {
    let child = Command::new(exe)
        .args(args)
        .env("RUST_LOG", std::env::var("RUST_LOG").unwrap_or_else(|_| "warn".into()))
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("spawning {} {}", exe.display(), args[0]))?;
    Ok(ChildGuard(Some(child)))
}

impl KukaSimRig {
    /// Starts the sensor, the bridge on `prefix` (settings from `bridge_config`) and, once the
    /// bridge listens, the KRC, which runs for `duration_s`.
    pub fn start(prefix: &str, bridge_config: &Path, duration_s: f64) -> anyhow::Result<Self> {
        let exe = std::env::current_exe().context("locating this executable to spawn the simulated rig")?;
        let (rsi, ft, motion) = (free_port()?, free_port()?, free_port()?);
        let (rsi_s, ft_s, motion_s) = (rsi.to_string(), ft.to_string(), motion.to_string());
        let netft = spawn(&exe, &["sim-netft", "--listen", &ft_s, "--motion-listen", &motion_s])?;
        let config = bridge_config.to_string_lossy().to_string();
        let bridge = spawn(
            &exe,
            &[
                "bridge-kuka",
                "--config",
                &config,
                "--prefix",
                prefix,
                "--rsi-listen",
                &rsi_s,
                "--netft",
                &ft_s,
            ],
        )?;
        let end = Instant::now() + Duration::from_secs(30);
        let mut bridge = bridge;
        while !udp_listening(rsi) {
            if let Some(status) = bridge.0.as_mut().and_then(|c| c.try_wait().ok().flatten()) {
                bail!("orbitrig bridge-kuka exited before it listened ({status})");
            }
            if Instant::now() > end {
                bail!("orbitrig bridge-kuka did not listen on {rsi} within 30 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let run_s = format!("{}", duration_s.ceil());
        let krc = spawn(
            &exe,
            &[
                "sim-krc",
                "--sensor",
                &rsi_s,
                "--motion-feed",
                &motion_s,
                "--duration-s",
                &run_s,
                // The controller's clock above the daemon (SCHED_FIFO 80), if allowed.
                "--fifo-priority",
                "85",
            ],
        )?;
        Ok(Self { netft, bridge, krc, rsi })
    }

    /// Where the bridge listens for the KRC.
    pub fn rsi(&self) -> SocketAddr {
        self.rsi
    }

    /// Stops the KRC (RSI off), then the bridge and the sensor, and prints what each saw.
    pub fn finish(self, out: &mut dyn Write) -> anyhow::Result<()> {
        let json = |text: String| -> serde_json::Value {
            text.lines().last().and_then(|l| serde_json::from_str(l).ok()).unwrap_or_default()
        };
        let krc = json(self.krc.finish("INT", Duration::from_secs(5))?);
        let bridge = json(self.bridge.finish("TERM", Duration::from_secs(5))?);
        let _ = self.netft.finish("INT", Duration::from_secs(5))?;
        let n = |v: &serde_json::Value, k: &str| v[k].as_u64().unwrap_or(0);
        let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        writeln!(
            out,
            "  KRC (simulated, {} ms IPO): {} cycles, {} replies in time, {} late ({} in cycles the simulator \
             itself sent late), IPOC mismatches {}, RSI starts {}, stop: {}",
            n(&krc, "cycle_ms"),
            n(&krc, "cycles"),
            n(&krc, "replies"),
            n(&krc, "late_replies"),
            n(&krc, "late_after_sim_overrun"),
            n(&krc, "ipoc_mismatches"),
            n(&krc, "rsi_starts"),
            krc["stop_reason"].as_str().unwrap_or("?"),
        )?;
        writeln!(
            out,
            "  KUKA bridge: reply latency p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; {} later than \
             the cycle; {} left unanswered behind a newer datagram; setpoints received {}, limit violations {}, \
             corrections refused {}, tares {}",
            f(&bridge, "latency_p50_us"),
            f(&bridge, "latency_p99_us"),
            f(&bridge, "latency_p999_us"),
            f(&bridge, "latency_max_us"),
            n(&bridge, "late_replies"),
            n(&bridge, "superseded"),
            n(&bridge, "setpoints"),
            n(&bridge, "limit_violations"),
            n(&bridge, "refused"),
            n(&bridge, "tares"),
        )?;
        Ok(())
    }
}
