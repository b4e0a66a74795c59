//! What an operator reads when something is wrong, from the real binaries: every cause once,
//! a missing or empty file named as such, and a daemon reply cut at a word with "…".

use std::process::Command;
use std::time::Duration;

use super::support::{Guard, ORBITRIG, daemon_config, orbitrig_in, prefix, root, text, wait_for_daemon};

/// The `error: …` line of a failed run.
fn error_line(o: &std::process::Output) -> String {
    assert!(!o.status.success(), "expected a failure:\n{}", text(&o.stdout));
    let stderr = text(&o.stderr);
    stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line:\n{stderr}"))
        .to_string()
}

#[test]
fn serve_with_a_bad_plan_names_the_problem_once() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nt_p_s = -1.0\n").unwrap();
    let config = daemon_config(dir.path(), &prefix("badplan"), 250.0);
    let config = config.to_str().unwrap();
    let o = orbitrig_in(dir.path(), &["serve", "--config", config, "--plan", "bad.toml"]);
    let line = error_line(&o);
    assert!(line.starts_with("error: initial plan: bad.toml:"), "{line}");
    let problem = line.strip_prefix("error: initial plan: ").unwrap();
    assert_eq!(line.matches(problem).count(), 1, "printed twice: {line}");
    // A plan file that is not there: the same single statement, in plain words.
    let o = orbitrig_in(dir.path(), &["serve", "--config", config, "--plan", "gone.json"]);
    let line = error_line(&o);
    let cwd = dir.path().canonicalize().unwrap();
    assert_eq!(
        line,
        format!(
            "error: initial plan: gone.json: no such file (relative to the working directory {})",
            cwd.display()
        )
    );
}

#[test]
fn a_missing_file_says_no_such_file_and_where_it_was_looked_for() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path().canonicalize().unwrap();
    // The README's `serve` run from outside a clone: the relative default is not there.
    let o = orbitrig_in(dir.path(), &["serve"]);
    assert_eq!(
        error_line(&o),
        format!(
            "error: config/orbitrig.toml: no such file (relative to the working directory {})",
            cwd.display()
        )
    );
    // An absolute path needs no working directory.
    let missing = cwd.join("robots/none.toml");
    let o = orbitrig_in(dir.path(), &["check", missing.to_str().unwrap()]);
    assert_eq!(error_line(&o), format!("error: {}: no such file", missing.display()));
}

#[test]
fn an_empty_file_is_called_empty() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["plan.json", "scenario.toml"] {
        std::fs::write(dir.path().join(name), "").unwrap();
        let o = orbitrig_in(dir.path(), &["check", name]);
        assert_eq!(error_line(&o), format!("error: {name}: empty file (0 bytes)"));
    }
    std::fs::write(dir.path().join("blank.json"), "\n\n  \n").unwrap();
    let o = orbitrig_in(dir.path(), &["check", "blank.json"]);
    assert_eq!(error_line(&o), "error: blank.json: empty file (5 bytes of white space)");
    // As an initial plan of the daemon.
    let config = daemon_config(dir.path(), &prefix("empty"), 250.0);
    let o = orbitrig_in(dir.path(), &["serve", "--config", config.to_str().unwrap(), "--plan", "plan.json"]);
    assert_eq!(error_line(&o), "error: initial plan: plan.json: empty file (0 bytes)");
}

#[test]
fn a_long_rejection_is_cut_at_a_word_and_the_log_keeps_it_whole() {
    // The daemon resolves a relative plan path against its own working directory and says
    // which: a deep one makes the answer longer than the reply's 496 bytes.
    let dir = tempfile::tempdir().unwrap();
    let mut deep = dir.path().canonicalize().unwrap();
    for _ in 0..3 {
        deep.push("d".repeat(90));
    }
    std::fs::create_dir_all(&deep).unwrap();
    let p = prefix("cut");
    let config = daemon_config(dir.path(), &p, 250.0);
    let mut daemon = Guard::spawn(
        "orbitrig serve",
        Command::new(ORBITRIG).current_dir(&deep).arg("serve").arg("--config").arg(&config),
    );
    wait_for_daemon(&p, &mut daemon);
    let argument = format!("{}/missing.toml", "plans".repeat(40));
    let o = Command::new(ORBITRIG)
        .current_dir(root())
        .args(["ctl", "--prefix", &p, "load", &argument])
        .output()
        .unwrap();
    daemon.signal("INT");
    let d = daemon.wait(Duration::from_secs(60));
    let line = error_line(&o);
    let reply = line.strip_prefix("error: rejected while idle: ").unwrap_or_else(|| panic!("{line}"));
    let full = format!("{argument}: no such file (relative to the working directory {})", deep.display());
    assert!(full.len() > 496, "the test needs a message longer than the reply field");
    assert!(reply.len() <= 496, "{} bytes", reply.len());
    let kept = reply.strip_suffix('…').unwrap_or_else(|| panic!("no ellipsis: {reply}"));
    assert!(full.starts_with(kept), "not a prefix of the message:\n{reply}\n{full}");
    assert!(full[kept.len()..].starts_with(' '), "cut inside a word: {reply}");
    assert!(kept.ends_with("relative to the working directory"), "{reply}");
    // The daemon's log has the whole text.
    let log = text(&d.stderr);
    assert!(log.contains(&format!("control request rejected: {full}")), "{log}");
}
