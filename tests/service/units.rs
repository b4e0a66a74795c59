//! The systemd units in `systemd/`: `systemd-analyze verify` accepts them (with ExecStart
//! pointed at the binaries this build made), their exposure stays at or below 3.0, and
//! they agree with each other and with `config/orbitrig.toml` on what the two processes
//! must share (user, iceoryx2 configuration, service prefix, RT limits).

use std::path::{Path, PathBuf};
use std::process::Command;

use orbitrig::runtime::config::load_daemon_config;

use crate::runtime_support::{unit_section, unit_value};

const UNITS: [&str; 2] = ["orbitrig.service", "orbitrig-bridge-mock.service"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn systemd_analyze() -> Option<PathBuf> {
    let p = PathBuf::from("/usr/bin/systemd-analyze");
    if p.exists() {
        return Some(p);
    }
    Command::new("systemd-analyze").arg("--version").output().ok().filter(|o| o.status.success())?;
    Some(PathBuf::from("systemd-analyze"))
}

/// The units with `/usr/local/bin/` replaced by this build's binary folder.
fn units_for_this_build(dir: &Path) -> Vec<PathBuf> {
    let bin = Path::new(env!("CARGO_BIN_EXE_orbitrig")).parent().unwrap();
    UNITS
        .iter()
        .map(|u| {
            let text = std::fs::read_to_string(root().join("systemd").join(u)).unwrap();
            assert!(text.contains("ExecStart=/usr/local/bin/"), "{u}");
            let path = dir.join(u);
            std::fs::write(&path, text.replace("/usr/local/bin/", &format!("{}/", bin.display()))).unwrap();
            path
        })
        .collect()
}

#[test]
fn systemd_analyze_verifies_the_units_and_their_exposure_is_low() {
    let Some(sa) = systemd_analyze() else {
        eprintln!("SKIPPED: systemd-analyze not found; the units in systemd/ were not verified");
        return;
    };
    let dir = std::env::temp_dir().join(format!("orbitrig-units-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let units = units_for_this_build(&dir);
    let o = Command::new(&sa).args(["verify", "--man=no"]).args(&units).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "systemd-analyze verify failed:\n{stderr}");
    // verify also warns with exit 0: none of its messages may be about our units.
    for u in UNITS {
        assert!(!stderr.contains(u), "systemd-analyze verify about {u}:\n{stderr}");
    }
    for unit in &units {
        let o = Command::new(&sa).args(["security", "--offline=yes"]).arg(unit).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        let line = text
            .lines()
            .find(|l| l.contains("Overall exposure level"))
            .unwrap_or_else(|| panic!("no exposure figure: {text}{}", String::from_utf8_lossy(&o.stderr)));
        let figure: f64 = line.split(':').nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap();
        eprintln!("{}: exposure {figure}", unit.display());
        assert!(figure <= 3.0, "{line}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_units_agree_on_what_daemon_and_bridge_share() {
    let read =
        |u: &str| unit_section(&std::fs::read_to_string(root().join("systemd").join(u)).unwrap(), "Service");
    let (d, b) = (read(UNITS[0]), read(UNITS[1]));
    for key in ["User", "Group", "Environment", "RuntimeDirectory", "RuntimeDirectoryPreserve", "RemoveIPC"] {
        assert_eq!(d.get(key), b.get(key), "{key} differs between the units");
    }
    assert_eq!(unit_value(&d, "RemoveIPC"), "no");
    assert!(!d.contains_key("DynamicUser") && !b.contains_key("DynamicUser"));
    // Nothing that would give either side its own /dev/shm or IPC namespace.
    for s in [&d, &b] {
        assert!(s.get("PrivateIPC").is_none_or(|v| v.iter().all(|x| x == "no")));
    }
    // Both read the same iceoryx2 file, whose root path is in the shared runtime directory.
    let env = &d["Environment"];
    let iox = env.iter().find_map(|e| e.strip_prefix("ORBITRIG_ICEORYX2_CONFIG=")).expect("iceoryx2 config");
    assert_eq!(iox, "/etc/orbitrig/iceoryx2.toml");
    let shipped = std::fs::read_to_string(root().join("systemd/iceoryx2.toml")).unwrap();
    let cfg: iceoryx2::prelude::Config = toml::from_str(&shipped).unwrap();
    let iox_root = cfg.global.root_path().to_string();
    assert!(iox_root.starts_with(&format!("/run/{}/", unit_value(&d, "RuntimeDirectory"))), "{iox_root}");
    assert!(unit_value(&d, "ReadWritePaths").split_whitespace().any(|p| iox_root.starts_with(p)));
    // The RT priority from the shipped config; the bridge reads the same file.
    let config = load_daemon_config(&root().join("config/orbitrig.toml")).unwrap();
    let exec = unit_value(&d, "ExecStart");
    assert!(exec.ends_with("serve --config /etc/orbitrig/orbitrig.toml"), "{exec}");
    // The bridge reads the daemon's file (prefix, rate, robot): tests/polish/systemd.rs.
    let bexec = unit_value(&b, "ExecStart");
    assert!(bexec.ends_with("--config /etc/orbitrig/orbitrig.toml"), "{bexec}");
    let rtprio: i32 = unit_value(&d, "LimitRTPRIO").parse().unwrap();
    assert!(
        rtprio >= config.rt.fifo_priority,
        "LimitRTPRIO {rtprio} < rt.fifo_priority {}",
        config.rt.fifo_priority
    );
    assert_eq!(unit_value(&d, "LimitMEMLOCK"), "infinity");
    // Type=notify with a watchdog; the daemon pings at half of it.
    assert_eq!(unit_value(&d, "Type"), "notify");
    assert!(unit_value(&d, "WatchdogSec").ends_with('s'));
    assert_eq!(unit_value(&d, "Restart"), "on-failure");
}
