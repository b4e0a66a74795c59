//! Numbers as `report` and `singular` print them: with units and digits that show the
//! value (significant digits; scientific notation when tiny), never a raw float dump.

use std::process::Command;
use std::time::Duration;

use super::support::{BRIDGE_MOCK, Guard, ORBITRIG, daemon_config, orbitrig_in, prefix, root, text};

/// Numeric tokens of `line` (a trailing `,;)` stripped): none may carry more than
/// `max_digits` significant digits, the mark of a raw `{:e}`/`{}` of an f64.
fn assert_digits(line: &str, max_digits: usize) {
    for token in line.split_whitespace() {
        let t = token.trim_end_matches([',', ';', ')', ':']).trim_start_matches('(');
        // Counts are integers; only fractional or scientific numbers can be float dumps.
        if t.parse::<f64>().is_err() || !t.contains(['.', 'e']) {
            continue;
        }
        let mantissa = t.split(['e', 'E']).next().unwrap();
        let digits =
            mantissa.trim_start_matches(['-', '+', '0', '.']).chars().filter(char::is_ascii_digit).count();
        assert!(digits <= max_digits, "{t} has {digits} significant digits in: {line}");
    }
}

/// The number after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let at = text.find(key).unwrap_or_else(|| panic!("{key:?} not in {text}")) + key.len();
    let s: String = text[at..].chars().take_while(|c| c.is_ascii_digit() || ".e-+".contains(*c)).collect();
    s.parse().unwrap_or_else(|_| panic!("{key:?} followed by {s:?}"))
}

#[test]
fn singular_example_3_shows_the_stretch_energies() {
    let o = orbitrig_in(&root(), &["singular", "config/scenarios/example3.toml"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let line = out.lines().find(|l| l.starts_with("F_D of q4 and q6 on the singular stretch")).expect(&out);
    let (ik, opt) = (number_after(line, "IK split "), number_after(line, "optimal split "));
    let o = orbitrig_in(&root(), &["singular", "config/scenarios/example3.toml", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (ik_j, opt_j) =
        (v["stretch_fd_ik_split_j"].as_f64().unwrap(), v["stretch_fd_optimal_split_j"].as_f64().unwrap());
    // Four significant digits of each, whatever their size, and the relative change the
    // line states follows from the two printed values.
    for (printed, exact) in [(ik, ik_j), (opt, opt_j)] {
        assert!(exact > 0.0 && (printed - exact).abs() <= 5e-4 * exact, "{printed} for {exact}: {line}");
    }
    let pct = number_after(line, "J (");
    let pct = if line.contains("J (-") { -number_after(line, "J (-") } else { pct };
    assert!((pct - 100.0 * (opt - ik) / ik).abs() < 0.1, "{pct} % from {ik} and {opt}: {line}");
    assert_digits(line, 4);
}

#[test]
fn report_prints_units_and_sensible_digits_and_says_where_the_figures_are() {
    let dir = tempfile::tempdir().unwrap();
    // The scenario by absolute path: the plan file records it so, and serve runs elsewhere.
    let scenario = root().join("config/scenarios/example1.toml");
    let o = orbitrig_in(
        dir.path(),
        &["plan", scenario.to_str().unwrap(), "-o", "plan.json", "--n-dis", "50", "--quiet"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let p = prefix("report");
    let config = daemon_config(dir.path(), &p, 250.0);
    let mock = Guard::spawn(
        "orbitrig-bridge-mock",
        Command::new(BRIDGE_MOCK).arg("--config").arg(&config).args([
            "--fifo-priority",
            "0",
            "--speed",
            "20",
        ]),
    );
    let daemon = Guard::spawn(
        "orbitrig serve",
        Command::new(ORBITRIG).current_dir(dir.path()).arg("serve").arg("--config").arg(&config).args([
            "--plan",
            "plan.json",
            "--start",
            "--exit-when-finished",
            "--speed",
            "20",
            "--record",
            "run.csv",
        ]),
    );
    let d = daemon.wait(Duration::from_secs(300));
    assert!(d.status.success(), "{}", text(&d.stderr));
    mock.signal("INT");
    let _ = mock.wait(Duration::from_secs(30));

    let o = orbitrig_in(dir.path(), &["report", "run.csv"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let line =
        |start: &str| out.lines().find(|l| l.starts_with(start)).unwrap_or_else(|| panic!("{start}: {out}"));
    let tracking = line("tracking error vs applied setpoint: max ");
    assert!(tracking.contains(" mrad") && !tracking.contains(" rad"), "{tracking}");
    let ft = line("F/T error (Eq. 9): ");
    assert!(ft.contains(" N, max torque ") && ft.contains(" N m, max ratio to gamma_M "), "{ft}");
    // Lateness keeps the CLI's 0.1 us (`serve`, `status`): up to 7 digits for a long stall;
    // a raw f64 dump has 15 or more.
    for l in out.lines() {
        assert_digits(l, 7);
    }
    assert_digits(tracking, 3);
    assert_digits(ft, 3);
    // No --out: the figures went beside the record, and the output says where.
    assert!(
        out.contains("figures in run_report (beside the record; --out DIR for another folder): tracking.svg, ft_error.svg, lateness.svg"),
        "{out}"
    );
    for f in ["tracking.svg", "ft_error.svg", "lateness.svg"] {
        assert!(dir.path().join("run_report").join(f).is_file(), "{f}");
    }
}

#[test]
fn the_demo_accounts_for_every_setpoint() {
    let dir = tempfile::tempdir().unwrap();
    let o = orbitrig_in(
        &root(),
        &["demo", "--speed", "10", "--plan-cache", dir.path().join("example1.plan.json").to_str().unwrap()],
    );
    assert!(o.status.success(), "{}{}", text(&o.stdout), text(&o.stderr));
    let out = text(&o.stdout);
    let line = out.lines().find(|l| l.trim_start().starts_with("setpoints sent ")).expect(&out).trim();
    let sent = number_after(line, "setpoints sent ");
    let received = number_after(line, "received by the bridge ");
    assert!(received > 0.9 * sent, "{line}");
    if sent == received {
        assert!(!line.contains("not received"), "{line}");
        return;
    }
    // Each setpoint not received is named: before the bridge subscribed, overwritten in its
    // receive buffer, or after its last read; the three add up.
    let missing = number_after(line, "not received ");
    let before = number_after(line, ": ");
    let overwritten = number_after(line, "subscribed, ");
    let after = number_after(line, "), ");
    assert_eq!(sent - received, missing, "{line}");
    assert_eq!(before + overwritten + after, missing, "{line}");
    assert!(line.contains("-setpoint receive buffer (") && line.contains("gap(s)"), "{line}");
}
