//! The plan file of Example 1 (N_dis = 60, fixed to keep the test fast) written, read back
//! and checked against every constraint of Eq. 9 by recomputations that do not go through
//! the planner: joint limits, the energy trapezoid, the centroid and angular velocity by
//! finite differences of the forward kinematics, the F/T force from the centroid's
//! acceleration; and the file's guards: determinism, tampering, truncation, NaN, lengths,
//! time order, a changed scenario.

use std::path::Path;

use nalgebra::Vector3;
use orbitrig::config::plan_file::{
    AtomicFile, FileIdentity, PlanFile, SealError, checksum_of, parse_plan_file, plan_file_from_outcome,
    read_plan_file, render, sealed_plan, to_json_text, verify_plan_file, write_plan_file, write_sealed_plan,
};
use orbitrig::config::robot::load_robot;
use orbitrig::config::scenario::{Scenario, load_scenario};
use orbitrig::model::dynamics::Dynamics;
use orbitrig::model::{JointVector, Robot};
use orbitrig::plan::{PlanOutcome, Planner};
use serde_json::Value;

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/scenarios/example1.toml");
const N_DIS: usize = 60;

/// What sealing a plan of `scenario` takes: the scenario, the robot, the plan at N_dis =
/// 60 and the two files' identities.
fn planned(scenario: &Path) -> (Scenario, Robot, PlanOutcome, FileIdentity, FileIdentity) {
    let s = load_scenario(scenario).unwrap();
    let robot = load_robot(&s.robot_file).unwrap();
    let outcome =
        Planner::new(&robot, &s.motion, s.t_p_s, s.tolerances, s.planner).plan_fixed(N_DIS).unwrap();
    let sid = FileIdentity::of(scenario, &std::fs::read(scenario).unwrap());
    let rid = FileIdentity::of(&s.robot_file, &std::fs::read(&s.robot_file).unwrap());
    (s, robot, outcome, sid, rid)
}

/// Plans `scenario` at N_dis = 60 and returns the plan file.
fn plan(scenario: &Path) -> PlanFile {
    let (s, robot, outcome, sid, rid) = planned(scenario);
    plan_file_from_outcome(&outcome, &s, &robot, &sid, &rid).unwrap()
}

fn v6(a: &[f64; 6]) -> JointVector {
    JointVector::from_column_slice(a)
}

/// Centroid position for joint position q (ground frame).
fn centroid(robot: &Robot, q: &JointVector) -> Vector3<f64> {
    let f = robot.fk(q);
    f.translation.vector + f.rotation * robot.r_c_m()
}

#[test]
fn written_plan_meets_every_constraint_of_eq9() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.json");
    write_plan_file(&path, &plan(Path::new(SCENARIO))).unwrap();
    let p = read_plan_file(&path).unwrap();
    let s = load_scenario(Path::new(SCENARIO)).unwrap();
    let robot = load_robot(&s.robot_file).unwrap();
    let dynamics = Dynamics::new(&robot);
    let tr = &p.trajectory;
    let lim = &robot.limits;
    let n = tr.t_s.len();
    assert_eq!(n, s.planner.n_traj);
    assert!((tr.t_s[0]).abs() < 1e-12 && (tr.t_s[n - 1] - s.t_p_s).abs() < 1e-9);

    let mut power = Vec::with_capacity(n);
    let mut v_err = [0.0_f64; 3];
    let mut w_err = [0.0_f64; 3];
    let mut f_err_arrays = [0.0_f64; 3];
    let mut t_err_arrays = [0.0_f64; 3];
    let mut f_independent: f64 = 0.0;
    for k in 0..n {
        let (q, qd, qdd, jerk) =
            (v6(&tr.q_rad[k]), v6(&tr.qd_rad_s[k]), v6(&tr.qdd_rad_s2[k]), v6(&tr.jerk_rad_s3[k]));
        // Eq. 9 joint limits, at every sample.
        for i in 0..6 {
            assert!(q[i] >= lim.q_min_rad[i] && q[i] <= lim.q_max_rad[i], "q{} at t = {}", i + 1, tr.t_s[k]);
            assert!(qd[i].abs() <= lim.qd_max_rad_s[i], "qd{} at t = {}", i + 1, tr.t_s[k]);
            assert!(qdd[i].abs() <= lim.qdd_max_rad_s2[i], "qdd{} at t = {}", i + 1, tr.t_s[k]);
        }
        // τ is the inverse dynamics of the recorded state, friction included.
        let tau = dynamics.inverse_dynamics(&q, &qd, &qdd).total_nm;
        assert!((tau - v6(&tr.tau_nm[k])).amax() <= 1e-9 * tau.amax().max(1.0));
        let pk: f64 = (0..6).map(|i| (tr.tau_nm[k][i] * tr.qd_rad_s[k][i]).abs()).sum();
        assert!((pk - tr.power_w[k]).abs() <= 1e-12 * pk.max(1.0));
        power.push(pk);

        let given = s.motion.sample(tr.t_s[k]);
        // Eq. 1: centroid velocity = directional derivative of the FK centroid along q̇.
        let h = 1e-6;
        let v = (centroid(&robot, &(q + qd * h)) - centroid(&robot, &(q - qd * h))) / (2.0 * h);
        // Eq. 2: ω from the rotation over the same step, in the flange (= target) frame.
        let (rp, rm) = (robot.fk(&(q + qd * h)).rotation, robot.fk(&(q - qd * h)).rotation);
        // (Not `scaled_axis`: its acos loses the tiny angle; the skew part keeps it.)
        let m = (rp * rm.inverse()).into_inner();
        let omega_ground =
            Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) / (4.0 * h);
        let omega_body = robot.fk(&q).rotation.inverse() * omega_ground;
        for a in 0..3 {
            v_err[a] = v_err[a].max((v[a] - given.velocity_m_s[a]).abs());
            w_err[a] = w_err[a].max((omega_body[a] - given.omega_body_rad_s[a]).abs());
        }
        // Eq. 9 F/T: the errors straight from the recorded readings ...
        let w = &p.wrench;
        for a in 0..3 {
            f_err_arrays[a] = f_err_arrays[a].max((w.planned_force_n[k][a] - w.given_force_n[k][a]).abs());
            t_err_arrays[a] =
                t_err_arrays[a].max((w.planned_torque_nm[k][a] - w.given_torque_nm[k][a]).abs());
        }
        // ... and the planned force from the centroid's acceleration by a second difference
        // of the FK along the joint path's local Taylor expansion: f = m R_sᵀ Rᵀ (g − a_c).
        let hh = 1e-3;
        let at = |s: f64| q + qd * s + qdd * (s * s / 2.0) + jerk * (s * s * s / 6.0);
        let a_c =
            (centroid(&robot, &at(hh)) - centroid(&robot, &q) * 2.0 + centroid(&robot, &at(-hh))) / (hh * hh);
        let r = robot.fk(&q).rotation;
        let f = robot.ft_sensor.rotation.inverse()
            * (r.inverse() * (robot.gravity_m_s2 - a_c))
            * robot.payload.mass_kg;
        f_independent = f_independent.max((f - Vector3::from(w.planned_force_n[k])).amax());
    }
    // Energy: ∫ Σ|τ·q̇| dt by the trapezoid rule over the recorded samples.
    let energy: f64 = (1..n).map(|k| 0.5 * (tr.t_s[k] - tr.t_s[k - 1]) * (power[k] + power[k - 1])).sum();
    assert!((energy - p.energy_j).abs() <= 1e-9 * energy, "{energy} vs {}", p.energy_j);
    assert!(energy > 0.0);

    let e = &p.errors;
    for a in 0..3 {
        // Independent recomputations agree with the recorded maxima far below the tolerances.
        assert!(
            (v_err[a] - e.centroid_velocity_m_s.max[a]).abs() < 1e-8,
            "v {a}: {} vs {}",
            v_err[a],
            e.centroid_velocity_m_s.max[a]
        );
        assert!(
            (w_err[a] - e.omega_body_rad_s.max[a]).abs() < 1e-8,
            "ω {a}: {} vs {}",
            w_err[a],
            e.omega_body_rad_s.max[a]
        );
        assert!((f_err_arrays[a] - e.force_n.max[a]).abs() <= 1e-12);
        assert!((t_err_arrays[a] - e.torque_nm.max[a]).abs() <= 1e-12);
        // Eq. 1, 2, 9 against γ_v, γ_ω, γ_M.
        assert!(v_err[a] <= s.tolerances.gamma_v_m_s);
        assert!(w_err[a] <= s.tolerances.gamma_omega_rad_s);
        assert!(f_err_arrays[a] <= s.tolerances.gamma_m_force_n);
        assert!(t_err_arrays[a] <= s.tolerances.gamma_m_torque_nm);
    }
    assert!(f_independent < 1e-5, "planned force vs FK second difference: {f_independent} N");
    assert!(p.violations.is_empty());
    assert_eq!(e.centroid_velocity_m_s.tolerance, s.tolerances.gamma_v_m_s);
    // The library's own re-check agrees.
    let c = verify_plan_file(&path).unwrap();
    assert!(c.ok(), "{:?} {:?}", c.problems, c.verification.violations);
    assert!((c.energy_recomputed_j - energy).abs() <= 1e-9 * energy);
}

#[test]
fn same_input_gives_a_byte_identical_plan_that_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    write_plan_file(&a, &plan(Path::new(SCENARIO))).unwrap();
    write_plan_file(&b, &plan(Path::new(SCENARIO))).unwrap();
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ba, bb);
    // Read back and written again: the same bytes (floats re-parse exactly).
    let back = read_plan_file(&a).unwrap();
    assert_eq!(to_json_text(&back).as_bytes(), &ba[..]);
    // No temporary file left beside the plan.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn one_seal_gives_the_file_and_the_text_of_sealing_then_writing() {
    // `orbitrig plan` seals once and writes the text of that pass: it must be the file
    // `plan_file_from_outcome` seals and the bytes `write_plan_file` writes for it.
    let (s, robot, outcome, sid, rid) = planned(Path::new(SCENARIO));
    let file = plan_file_from_outcome(&outcome, &s, &robot, &sid, &rid).unwrap();
    let sealed = sealed_plan(&outcome, &s, &robot, &sid, &rid, None).unwrap();
    assert_eq!(sealed.file, file);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.json");
    write_plan_file(&path, &file).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), sealed.text);
    assert_eq!(to_json_text(&file).as_bytes(), &sealed.text[..]);

    // The same seal streamed into a file as it is rendered (what `orbitrig plan` does):
    // the same file and bytes, in place only once committed.
    let streamed = dir.path().join("streamed.json");
    let mut target = AtomicFile::create(&streamed).unwrap();
    let again = write_sealed_plan(&outcome, &s, &robot, &sid, &rid, None, &mut target).unwrap();
    assert_eq!(again, file);
    assert!(!streamed.exists(), "visible before the commit");
    target.commit().unwrap();
    assert_eq!(std::fs::read(&streamed).unwrap(), sealed.text);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "a temporary file was left behind");
}

/// A writer that fails once `room` bytes are written.
struct FullDisk {
    room: usize,
}

impl std::io::Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() > self.room {
            return Err(std::io::Error::other("no space left on device"));
        }
        self.room -= buf.len();
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_value_that_is_not_finite_outside_the_big_sections_is_named_and_nothing_is_written() {
    // The trajectory and wrench stay finite, so the file takes the common path, whose
    // second thread renders and writes beside this one: it must end, and write nothing.
    let (s, robot, mut outcome, sid, rid) = planned(Path::new(SCENARIO));
    let chosen = outcome.plan.chosen;
    outcome.plan.alternatives[chosen].trajectory.energy_j = f64::NAN;
    let mut written = Vec::new();
    let err = write_sealed_plan(&outcome, &s, &robot, &sid, &rid, None, &mut written).unwrap_err();
    assert!(matches!(err, SealError::NotFinite(_)), "{err}");
    assert!(err.to_string().contains("energy_j"), "{err}");
    assert!(written.is_empty(), "{} bytes written", written.len());
}

#[test]
fn a_failed_write_is_an_error_and_an_uncommitted_file_leaves_the_old_one() {
    let (s, robot, outcome, sid, rid) = planned(Path::new(SCENARIO));
    // A disk that fills up part way through the big sections, and one at the very end.
    let size = sealed_plan(&outcome, &s, &robot, &sid, &rid, None).unwrap().text.len();
    for room in [100_000, size - 1] {
        let err =
            write_sealed_plan(&outcome, &s, &robot, &sid, &rid, None, &mut FullDisk { room }).unwrap_err();
        assert!(matches!(err, SealError::Io(_)), "{room}: {err}");
        assert!(err.to_string().contains("no space left"), "{err}");
    }
    // An AtomicFile dropped before its commit (an error on the way) removes its
    // temporary file and leaves the file it was to replace as it was.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.json");
    std::fs::write(&path, b"old plan").unwrap();
    let mut target = AtomicFile::create(&path).unwrap();
    std::io::Write::write_all(&mut target, b"half a new pl").unwrap();
    drop(target);
    assert_eq!(std::fs::read(&path).unwrap(), b"old plan");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "the temporary file was left behind");
}

/// A written plan's text.
fn plan_text() -> String {
    to_json_text(&plan(Path::new(SCENARIO)))
}

/// The text with the value re-checksummed after `edit`: passes the checksum, so the
/// semantic checks must catch what `edit` broke.
fn resealed(text: &str, edit: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(text).unwrap();
    edit(&mut v);
    v["checksum"] = Value::String(checksum_of(&v));
    render(&v)
}

#[test]
fn a_changed_number_fails_the_checksum_naming_the_section() {
    let text = plan_text();
    let v: Value = serde_json::from_str(&text).unwrap();
    let q = v["trajectory"]["q_rad"][10][2].as_f64().unwrap();
    let old = format!("{}", v["trajectory"]["q_rad"][10][2]);
    let new = format!("{}", Value::from(q + 1e-9));
    assert_eq!(text.matches(&old).count(), 1, "the number must be unique to edit it by text");
    let err = parse_plan_file(Path::new("p.json"), &text.replace(&old, &new)).unwrap_err();
    assert_eq!(err.key, "trajectory", "{err}");
    assert!(err.problem.contains("checksum"), "{err}");
    // Untouched text reads.
    assert!(parse_plan_file(Path::new("p.json"), &text).is_ok());
}

#[test]
fn truncation_nan_and_wrong_format_are_named() {
    let text = plan_text();
    let f = Path::new("p.json");
    let err = parse_plan_file(f, &text[..text.len() / 2]).unwrap_err();
    assert!(err.problem.contains("truncated"), "{err}");
    // A literal NaN is not JSON: located by line and column.
    let v: Value = serde_json::from_str(&text).unwrap();
    let old = format!("{}", v["trajectory"]["qd_rad_s"][7][1]);
    let err = parse_plan_file(f, &text.replacen(&old, "NaN", 1)).unwrap_err();
    assert!(err.key.starts_with("line "), "{err}");
    // NaN as serde_json writes it (null): named by key.
    let bad = resealed(&text, |v| v["trajectory"]["qd_rad_s"][7][1] = Value::Null);
    let err = parse_plan_file(f, &bad).unwrap_err();
    assert_eq!(err.key, "trajectory.qd_rad_s[7][1]", "{err}");
    assert!(err.problem.contains("finite"), "{err}");
    let bad = resealed(&text, |v| v["format"] = Value::from("orbitrig-plan/0"));
    let err = parse_plan_file(f, &bad).unwrap_err();
    assert_eq!(err.key, "format", "{err}");
    let err = parse_plan_file(f, "[1, 2]").unwrap_err();
    assert!(err.problem.contains("object"), "{err}");
}

#[test]
fn wrong_lengths_and_time_order_are_named() {
    let text = plan_text();
    let f = Path::new("p.json");
    let bad = resealed(&text, |v| {
        v["trajectory"]["power_w"].as_array_mut().unwrap().pop();
    });
    let err = parse_plan_file(f, &bad).unwrap_err();
    assert_eq!(err.key, "trajectory.power_w", "{err}");
    let bad = resealed(&text, |v| {
        v["wrench"]["given_force_n"].as_array_mut().unwrap().push(serde_json::json!([0.0, 0.0, 0.0]));
    });
    assert_eq!(parse_plan_file(f, &bad).unwrap_err().key, "wrench.given_force_n");
    let bad = resealed(&text, |v| {
        v["trajectory"]["q_rad"][3].as_array_mut().unwrap().pop();
    });
    let err = parse_plan_file(f, &bad).unwrap_err();
    assert!(err.key.starts_with("trajectory.q_rad[3]"), "{err}");
    let bad = resealed(&text, |v| {
        let t = v["trajectory"]["t_s"].as_array_mut().unwrap();
        t.swap(5, 6);
    });
    let err = parse_plan_file(f, &bad).unwrap_err();
    assert_eq!(err.key, "trajectory.t_s[6]", "{err}");
    assert!(err.problem.contains("increase"), "{err}");
}

/// The plan does not depend on its source files any more: it embeds them. Edited or
/// deleted afterwards, they change nothing; the recorded paths are only information.
#[test]
fn a_plan_verifies_against_what_it_embeds_not_the_files_on_disk() {
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("kr60.toml");
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/config/robots/kr60.toml"), &robot).unwrap();
    let scenario = dir.path().join("example1.toml");
    let text = std::fs::read_to_string(SCENARIO).unwrap().replace("\"../robots/kr60.toml\"", "\"kr60.toml\"");
    std::fs::write(&scenario, &text).unwrap();
    let path = dir.path().join("plan.json");
    write_plan_file(&path, &plan(&scenario)).unwrap();
    std::fs::write(&scenario, text.replace("gamma_v_mm_s = 0.3", "gamma_v_mm_s = 0.01")).unwrap();
    std::fs::remove_file(&robot).unwrap();
    let c = verify_plan_file(&path).unwrap();
    assert!(c.ok(), "{:?}", c.problems);
    assert_eq!(c.scenario_file, scenario);
    assert_eq!(c.scenario.tolerances, load_scenario(Path::new(SCENARIO)).unwrap().tolerances);
    assert_eq!(c.plan.scenario.content, text);
    assert_eq!(
        c.robot.name,
        load_robot(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/robots/kr60.toml"))).unwrap().name
    );
}

/// `orbitrig plan` run from the repository with relative paths, the plan copied on its own
/// into an empty folder: `orbitrig check` there (a real process) verifies it, and the
/// daemon's plan source (what `serve --plan` and `ctl load` call) accepts it the same way.
#[test]
fn a_plan_copied_alone_to_another_directory_verifies_there() {
    let bin = env!("CARGO_BIN_EXE_orbitrig");
    let made = tempfile::tempdir().unwrap();
    let out = made.path().join("plan.json");
    let planned = std::process::Command::new(bin)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["plan", "config/scenarios/example1.toml", "--n-dis", "60", "--quiet", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(planned.status.success(), "{}", String::from_utf8_lossy(&planned.stderr));
    let alone = tempfile::tempdir().unwrap();
    let copy = alone.path().join("plan.json");
    std::fs::copy(&out, &copy).unwrap();
    let checked = std::process::Command::new(bin)
        .current_dir(alone.path())
        .args(["check", "plan.json"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&checked.stdout);
    assert!(checked.status.success(), "{stdout}{}", String::from_utf8_lossy(&checked.stderr));
    assert!(stdout.contains("embedded scenario config/scenarios/example1.toml"), "{stdout}");
    assert!(stdout.lines().last().is_some_and(|l| l == "plan.json: ok"), "{stdout}");
    // The daemon's loader: the same checks, the same trajectory.
    use orbitrig::runtime::plan::{PlanSource, ScenarioPlanSource};
    let loaded = ScenarioPlanSource.load(copy.to_str().unwrap()).unwrap();
    let p = read_plan_file(&copy).unwrap();
    assert_eq!(loaded.duration_s(), p.trajectory.t_s[p.n_traj - 1] - p.trajectory.t_s[0]);
    assert_eq!(loaded.track.times(), &p.trajectory.t_s[..]);
}

/// An edited embedded scenario or robot is refused, naming what was edited: by the
/// checksum when only the text changed, by the embedded hash when the checksum was redone,
/// by the tolerances when the hash was redone too.
#[test]
fn a_tampered_embedded_scenario_or_robot_is_refused_with_a_clear_message() {
    let text = plan_text();
    let f = Path::new("p.json");
    let v: Value = serde_json::from_str(&text).unwrap();
    let scenario = v["scenario"]["content"].as_str().unwrap().to_string();
    let edited = scenario.replace("gamma_v_mm_s = 0.3", "gamma_v_mm_s = 3.0");
    assert_ne!(edited, scenario);
    let mut raw = v.clone();
    raw["scenario"]["content"] = Value::from(edited.clone());
    let err = parse_plan_file(f, &render(&raw)).unwrap_err();
    assert_eq!(err.key, "scenario", "{err}");
    assert!(err.problem.contains("checksum"), "{err}");

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.json");
    std::fs::write(&path, resealed(&text, |v| v["scenario"]["content"] = Value::from(edited.clone())))
        .unwrap();
    let err = verify_plan_file(&path).unwrap_err();
    assert_eq!(err.key, "scenario.content", "{err}");
    assert!(err.to_string().contains("does not match its recorded sha256"), "{err}");

    let robot = v["robot"]["content"].as_str().unwrap().replace("name", "name ");
    std::fs::write(&path, resealed(&text, |v| v["robot"]["content"] = Value::from(robot))).unwrap();
    assert_eq!(verify_plan_file(&path).unwrap_err().key, "robot.content");

    let hash = orbitrig::config::plan_file::sha256_hex(edited.as_bytes());
    std::fs::write(
        &path,
        resealed(&text, |v| {
            v["scenario"]["content"] = Value::from(edited.clone());
            v["scenario"]["sha256"] = Value::from(hash);
        }),
    )
    .unwrap();
    let err = verify_plan_file(&path).unwrap_err();
    assert_eq!(err.key, "tolerances", "{err}");
}

/// `orbitrig-plan/1` files named their inputs by path only: refused, saying what to do.
#[test]
fn a_format_1_plan_is_refused_with_what_to_do() {
    let bad = resealed(&plan_text(), |v| v["format"] = Value::from("orbitrig-plan/1"));
    let err = parse_plan_file(Path::new("old.json"), &bad).unwrap_err();
    assert_eq!(err.key, "format", "{err}");
    assert!(err.problem.contains("plan again") && err.problem.contains("orbitrig-plan/2"), "{err}");
}
