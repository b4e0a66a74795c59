//! `config/robots/*.toml` → [`Robot`]. Lengths in the file are in mm and angles in
//! degrees (as the key names say); the model is SI throughout.

use std::path::Path;

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};
use serde::Deserialize;

use super::error::{ConfigError, Validator, parse_toml, read_file};
use crate::model::robot::{AxisMap, DhRow, JointLimits, N_JOINTS, RigidBody, Robot, SingularityThresholds};

const MM: f64 = 1e-3;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: String,
    base: BaseFile,
    joints: Vec<JointFile>,
    payload: PayloadFile,
    ft_sensor: FrameFile,
    singularity: SingularityFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BaseFile {
    position_mm: [f64; 3],
    rpy_deg: [f64; 3],
    gravity_m_s2: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: String,
    a_mm: f64,
    alpha_deg: f64,
    d_mm: f64,
    theta_offset_deg: f64,
    /// A_i = axis_sign · q_i + axis_offset_deg (deg): +1 or -1.
    axis_sign: i64,
    axis_offset_deg: f64,
    q_min_deg: f64,
    q_max_deg: f64,
    qd_max_deg_s: f64,
    qdd_max_deg_s2: f64,
    qddd_max_deg_s3: f64,
    viscous_friction_nms_rad: f64,
    link_mass_kg: f64,
    link_com_mm: [f64; 3],
    link_inertia_kgm2: [f64; 6],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadFile {
    mass_kg: f64,
    centroid_mm: [f64; 3],
    inertia_kgm2: [f64; 6],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameFile {
    position_mm: [f64; 3],
    rpy_deg: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SingularityFile {
    wrist_q5_deg: f64,
    elbow_deg: f64,
    shoulder_mm: f64,
}

/// Reads and validates a robot file.
pub fn load_robot(file: &Path) -> Result<Robot, ConfigError> {
    load_robot_text(file).map(|(robot, _)| robot)
}

/// As [`load_robot`], with the text the robot was parsed from (read once, for the plan
/// file to embed: see [`super::scenario::load_scenario_text`]).
pub fn load_robot_text(file: &Path) -> Result<(Robot, String), ConfigError> {
    let text = read_file(file)?;
    Ok((parse_robot(file, &text)?, text))
}

/// Parses and validates robot TOML text; `file` only names the source in errors.
pub fn parse_robot(file: &Path, text: &str) -> Result<Robot, ConfigError> {
    let raw: RobotFile = parse_toml(file, text)?;
    let v = Validator::new(file);
    if raw.joints.len() != N_JOINTS {
        return Err(v.error("joints", "must list exactly 6 joints", raw.joints.len()));
    }
    let mut dh = [DhRow::new(0.0, 0.0, 0.0, 0.0); N_JOINTS];
    let mut limits = JointLimits {
        q_min_rad: [0.0; N_JOINTS],
        q_max_rad: [0.0; N_JOINTS],
        qd_max_rad_s: [0.0; N_JOINTS],
        qdd_max_rad_s2: [0.0; N_JOINTS],
        qddd_max_rad_s3: [0.0; N_JOINTS],
    };
    let mut links =
        [RigidBody { mass_kg: 0.0, com_m: Vector3::zeros(), inertia_kgm2: Matrix3::zeros() }; N_JOINTS];
    let mut friction = [0.0; N_JOINTS];
    let mut axis_map = AxisMap::IDENTITY;
    for (i, j) in raw.joints.iter().enumerate() {
        let k = |field: &str| format!("joints[{i}].{field}");
        dh[i] = DhRow::new(
            v.finite(&k("a_mm"), j.a_mm)? * MM,
            v.finite(&k("alpha_deg"), j.alpha_deg)?.to_radians(),
            v.finite(&k("d_mm"), j.d_mm)? * MM,
            v.finite(&k("theta_offset_deg"), j.theta_offset_deg)?.to_radians(),
        );
        axis_map.sign[i] = match j.axis_sign {
            1 => 1.0,
            -1 => -1.0,
            other => return Err(v.error(&k("axis_sign"), "must be 1 or -1", other)),
        };
        axis_map.offset_deg[i] = v.in_range(&k("axis_offset_deg"), j.axis_offset_deg, -360.0, 360.0)?;
        let q_min = v.in_range(&k("q_min_deg"), j.q_min_deg, -720.0, 720.0)?;
        let q_max = v.in_range(&k("q_max_deg"), j.q_max_deg, -720.0, 720.0)?;
        if q_min >= q_max {
            return Err(v.error(&k("q_max_deg"), "must be greater than q_min_deg", q_max));
        }
        limits.q_min_rad[i] = q_min.to_radians();
        limits.q_max_rad[i] = q_max.to_radians();
        limits.qd_max_rad_s[i] = v.positive(&k("qd_max_deg_s"), j.qd_max_deg_s)?.to_radians();
        limits.qdd_max_rad_s2[i] = v.positive(&k("qdd_max_deg_s2"), j.qdd_max_deg_s2)?.to_radians();
        limits.qddd_max_rad_s3[i] = v.positive(&k("qddd_max_deg_s3"), j.qddd_max_deg_s3)?.to_radians();
        friction[i] = v.non_negative(&k("viscous_friction_nms_rad"), j.viscous_friction_nms_rad)?;
        links[i] = rigid_body(
            &v,
            &k("link_mass_kg"),
            j.link_mass_kg,
            &k("link_com_mm"),
            j.link_com_mm,
            &k("link_inertia_kgm2"),
            j.link_inertia_kgm2,
        )?;
        if j.name.trim().is_empty() {
            return Err(v.error(&k("name"), "must not be empty", "\"\""));
        }
    }
    check_spherical_wrist(&v, &dh)?;

    let payload = rigid_body(
        &v,
        "payload.mass_kg",
        raw.payload.mass_kg,
        "payload.centroid_mm",
        raw.payload.centroid_mm,
        "payload.inertia_kgm2",
        raw.payload.inertia_kgm2,
    )?;
    let base = frame(&v, "base", raw.base.position_mm, raw.base.rpy_deg)?;
    let ft_sensor = frame(&v, "ft_sensor", raw.ft_sensor.position_mm, raw.ft_sensor.rpy_deg)?;
    let g = v.finite_array("base.gravity_m_s2", raw.base.gravity_m_s2)?;
    let s = &raw.singularity;
    let singularity = SingularityThresholds {
        wrist_q5_rad: v.in_range("singularity.wrist_q5_deg", s.wrist_q5_deg, 0.0, 45.0)?.to_radians(),
        elbow_rad: v.in_range("singularity.elbow_deg", s.elbow_deg, 0.0, 45.0)?.to_radians(),
        shoulder_m: v.in_range("singularity.shoulder_mm", s.shoulder_mm, 0.0, 1000.0)? * MM,
    };
    Ok(Robot {
        name: raw.name,
        dh,
        limits,
        links,
        viscous_friction_nms_rad: friction,
        payload,
        ft_sensor,
        base,
        gravity_m_s2: Vector3::from(g),
        singularity,
        axis_map,
    })
}

fn rigid_body(
    v: &Validator<'_>,
    mass_key: &str,
    mass_kg: f64,
    com_key: &str,
    com_mm: [f64; 3],
    inertia_key: &str,
    inertia: [f64; 6],
) -> Result<RigidBody, ConfigError> {
    let mass_kg = v.non_negative(mass_key, mass_kg)?;
    let com = v.finite_array(com_key, com_mm)?;
    let [ixx, iyy, izz, ixy, ixz, iyz] = v.finite_array(inertia_key, inertia)?;
    let inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    // A physical inertia tensor is positive semi-definite and obeys the triangle
    // inequality on its principal moments.
    let eig = inertia.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    // The largest moment scales the tolerance (a sum could overflow and accept anything).
    let tol = 1e-9 * a.abs().max(b.abs()).max(c.abs()).max(1e-12);
    if !(a.is_finite() && b.is_finite() && c.is_finite() && tol.is_finite())
        || a < -tol
        || b < -tol
        || c < -tol
        || a + b < c - tol
        || a + c < b - tol
        || b + c < a - tol
    {
        return Err(v.error(
            inertia_key,
            "is not a physical inertia tensor (principal moments must be >= 0 and obey the triangle inequality)",
            format!("{ixx}, {iyy}, {izz}, {ixy}, {ixz}, {iyz}"),
        ));
    }
    Ok(RigidBody { mass_kg, com_m: Vector3::from(com) * MM, inertia_kgm2: inertia })
}

fn frame(
    v: &Validator<'_>,
    key: &str,
    position_mm: [f64; 3],
    rpy_deg: [f64; 3],
) -> Result<IsometryMatrix3<f64>, ConfigError> {
    let p = v.finite_array(&format!("{key}.position_mm"), position_mm)?;
    let r = v.finite_array(&format!("{key}.rpy_deg"), rpy_deg)?;
    let rot = Rotation3::from_euler_angles(r[0].to_radians(), r[1].to_radians(), r[2].to_radians());
    Ok(IsometryMatrix3::from_parts(Translation3::from(Vector3::from(p) * MM), rot))
}

/// The closed-form IK of [`crate::model::kinematics::ik`] is written for the KR60's
/// structure: an offset shoulder, a planar arm and a spherical wrist. Refuse any other
/// table instead of returning wrong joint angles.
fn check_spherical_wrist(v: &Validator<'_>, dh: &[DhRow; N_JOINTS]) -> Result<(), ConfigError> {
    let deg = |x: f64| x.to_degrees();
    let near = |x: f64, y: f64| (x - y).abs() < 1e-9;
    let expect_alpha = [-90.0, 0.0, -90.0, 90.0, -90.0, 0.0];
    for (i, (row, want)) in dh.iter().zip(expect_alpha).enumerate() {
        if !near(deg(row.alpha_rad), want) {
            return Err(v.error(
                &format!("joints[{i}].alpha_deg"),
                &format!("the closed-form IK needs the KR60 twist pattern (-90, 0, -90, 90, -90, 0); joint {} must be {want}", i + 1),
                deg(row.alpha_rad),
            ));
        }
    }
    let zero_a = [3, 4, 5];
    for i in zero_a {
        if dh[i].a_m != 0.0 {
            return Err(v.error(
                &format!("joints[{i}].a_mm"),
                "must be 0 for a spherical wrist",
                dh[i].a_m / MM,
            ));
        }
    }
    for i in [1, 2, 4] {
        if dh[i].d_m != 0.0 {
            return Err(v.error(
                &format!("joints[{i}].d_mm"),
                "must be 0 for the closed-form IK",
                dh[i].d_m / MM,
            ));
        }
    }
    if dh[1].a_m <= 0.0 {
        return Err(v.error("joints[1].a_mm", "upper arm length must be > 0", dh[1].a_m / MM));
    }
    if dh[2].a_m.hypot(dh[3].d_m) <= 0.0 {
        return Err(v.error("joints[3].d_mm", "forearm length must be > 0", dh[3].d_m / MM));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const KR60: &str = include_str!("../../config/robots/kr60.toml");

    #[test]
    fn kr60_loads_with_published_numbers() {
        let r = parse_robot(Path::new("kr60.toml"), KR60).unwrap();
        assert!((r.dh[0].a_m - 0.350).abs() < 1e-12);
        assert!((r.dh[5].d_m - 0.170).abs() < 1e-12);
        assert!((r.limits.q_max_rad[3].to_degrees() - 350.0).abs() < 1e-9);
        let moving: f64 = r.links.iter().map(|l| l.mass_kg).sum();
        assert!((moving + 120.0 - 665.0).abs() < 1e-9, "link masses + fixed base = 665 kg");
        let weight = r.payload.mass_kg * r.gravity_m_s2.norm();
        assert!((weight - 271.26).abs() < 1e-3, "G_SITS = {weight}");
    }

    fn kr60() -> Robot {
        parse_robot(Path::new("kr60.toml"), KR60).unwrap()
    }

    const HOME_DEG: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 0.0, 0.0];

    fn fk_axes(r: &Robot, axes_deg: [f64; 6]) -> IsometryMatrix3<f64> {
        let q = r.axis_map.q_rad_from_axes_deg(&axes_deg);
        r.fk(&crate::model::robot::JointVector::from_column_slice(&q))
    }

    #[test]
    fn axis_map_is_the_documented_one_and_round_trips_both_ways() {
        let r = kr60();
        assert_eq!(r.axis_map.sign, [-1.0, 1.0, 1.0, -1.0, 1.0, -1.0]);
        assert_eq!(r.axis_map.offset_deg, [0.0; 6]);
        let q = [0.3, -1.2, 0.7, -2.5, 0.4, 3.0];
        let a = r.axis_map.axes_deg_from_q_rad(&q);
        let want_a = [-0.3f64, -1.2, 0.7, 2.5, 0.4, -3.0].map(f64::to_degrees);
        for i in 0..6 {
            assert!((a[i] - want_a[i]).abs() < 1e-12, "A{} = {}", i + 1, a[i]);
        }
        let back = r.axis_map.q_rad_from_axes_deg(&a);
        for i in 0..6 {
            assert!((back[i] - q[i]).abs() < 1e-15);
        }
        // And from the controller's side, with offsets that are not zero.
        let m = AxisMap {
            sign: [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0],
            offset_deg: [10.0, -90.0, 0.5, 0.0, 180.0, -7.0],
        };
        let axes = [12.0, -45.0, 100.0, -300.0, 33.0, 0.0];
        let q = m.q_rad_from_axes_deg(&axes);
        assert!((q[1] - 45f64.to_radians()).abs() < 1e-15, "A2 -45 with offset -90 is q2 = +45 deg");
        assert!((q[0] - (-2f64).to_radians()).abs() < 1e-15, "A1 12 with sign -1, offset 10 is q1 = -2 deg");
        let again = m.axes_deg_from_q_rad(&q);
        for i in 0..6 {
            assert!((again[i] - axes[i]).abs() < 1e-12);
        }
    }

    /// HOME {0, -90, 90, 0, 0, 0}: upper arm up, forearm horizontal, the flange centre at the
    /// KR 60-3's dimensions (350 + 820 + 170 forward, 815 + 850 + 145 up), its normal forward.
    #[test]
    fn home_puts_the_flange_where_the_kr60_data_sheet_does() {
        let r = kr60();
        let q = r.axis_map.q_rad_from_axes_deg(&HOME_DEG);
        assert!((q[1].to_degrees() + 90.0).abs() < 1e-12 && (q[2].to_degrees() - 90.0).abs() < 1e-12);
        let frames = r.fk_frames(&crate::model::robot::JointVector::from_column_slice(&q));
        // Upper arm straight up: elbow (origin of frame 2) above the shoulder (origin of frame 1).
        let (o1, o2) = (frames.origin(1), frames.origin(2));
        assert!((o2 - o1 - Vector3::new(0.0, 0.0, 0.850)).norm() < 1e-12, "{o1} {o2}");
        // Forearm horizontal: wrist centre at the elbow's height + 145 mm.
        let wc = frames.origin(4);
        assert!((wc - Vector3::new(1.170, 0.0, 1.810)).norm() < 1e-12, "wrist centre {wc}");
        let f = frames.flange();
        assert!((f.translation.vector - Vector3::new(1.340, 0.0, 1.810)).norm() < 1e-12, "{f}");
        let z6 = f.rotation.matrix().column(2).into_owned();
        let x6 = f.rotation.matrix().column(0).into_owned();
        assert!((z6 - Vector3::x()).norm() < 1e-12, "flange normal forward: {z6}");
        assert!((x6 - Vector3::z()).norm() < 1e-12, "x6 up at A6 = 0: {x6}");
    }

    /// Each positive axis turns the way kr60.toml says (about -z, +y, +y, -x, +y, -x).
    #[test]
    fn positive_axis_moves_turn_the_documented_way() {
        let r = kr60();
        let home = fk_axes(&r, HOME_DEG);
        let moved = |axis: usize, by: f64, base: [f64; 6]| {
            let mut a = base;
            a[axis] += by;
            fk_axes(&r, a)
        };
        // A1 +30: clockwise from above, the flange swings to the right (-y).
        let a1 = moved(0, 30.0, HOME_DEG).translation.vector;
        assert!(a1.y < -0.6 && (a1.z - 1.810).abs() < 1e-12, "{a1}");
        // A2 +10 (about +y): the upper arm tilts forward, the flange comes forward and down.
        let a2 = moved(1, 10.0, HOME_DEG).translation.vector;
        assert!(a2.x > 1.340 + 0.1 && a2.z < 1.810 - 0.1 && a2.y.abs() < 1e-12, "{a2}");
        // A3 +10 (about +y): the forearm tilts down (the wrist drops by ~ 1 m * sin 10 deg).
        let a3 = moved(2, 10.0, HOME_DEG).translation.vector;
        assert!(a3.z < 1.810 - 0.1 && a3.y.abs() < 1e-12, "{a3}");
        // A5 +30 (about +y): the flange normal tilts down.
        let z6 = moved(4, 30.0, HOME_DEG).rotation.matrix().column(2).into_owned();
        assert!(z6.z < -0.4 && z6.y.abs() < 1e-12, "{z6}");
        // A4 +30 with A5 = 90 (flange facing down), about -x: the flange swings to -y.
        let down = [0.0, -90.0, 90.0, 0.0, 90.0, 0.0];
        let (f0, f4) = (fk_axes(&r, down).translation.vector, moved(3, 30.0, down).translation.vector);
        assert!(f4.y < f0.y - 0.05, "{f0} -> {f4}");
        // A6 +30 about -x (the normal, forward at HOME): x6 turns from up toward +y.
        let x6 = moved(5, 30.0, HOME_DEG).rotation.matrix().column(0).into_owned();
        assert!(x6.y > 0.4 && (x6.z - 30f64.to_radians().cos()).abs() < 1e-12, "{x6}");
        // The flange position does not depend on A6.
        assert!((moved(5, 30.0, HOME_DEG).translation.vector - home.translation.vector).norm() < 1e-12);
    }

    fn mutated(from: &str, to: &str) -> String {
        assert!(KR60.contains(from), "{from}");
        KR60.replacen(from, to, 1)
    }

    #[test]
    fn bad_values_name_file_key_and_value() {
        let cases = [
            (
                mutated("qd_max_deg_s = 102.0", "qd_max_deg_s = -1.0"),
                "kr60.toml:joints[1].qd_max_deg_s: must be > 0 (-1)",
            ),
            (
                mutated("q_max_deg = 35.0", "q_max_deg = -140.0"),
                "kr60.toml:joints[1].q_max_deg: must be greater than q_min_deg (-140)",
            ),
            (mutated("alpha_deg = 90.0", "alpha_deg = 45.0"), "kr60.toml:joints[3].alpha_deg:"),
            (
                mutated("mass_kg = 27.6514", "mass_kg = nan"),
                "kr60.toml:payload.mass_kg: must be a finite number (NaN)",
            ),
            (
                mutated("inertia_kgm2 = [1.17, 0.91, 1.39", "inertia_kgm2 = [1.17, 0.91, 5.0"),
                "kr60.toml:payload.inertia_kgm2: is not a physical inertia tensor",
            ),
            (mutated("wrist_q5_deg = 0.5", "wrist_q5_deg = 0.5\nextra = 1"), "kr60.toml:line "),
            (
                mutated("axis_sign = -1", "axis_sign = 2"),
                "kr60.toml:joints[0].axis_sign: must be 1 or -1 (2)",
            ),
            (
                mutated("axis_offset_deg = 0.0", "axis_offset_deg = 400.0"),
                "kr60.toml:joints[0].axis_offset_deg: must be in [-360, 360] (400)",
            ),
            (mutated("axis_sign = -1\n", ""), "kr60.toml:line "),
        ];
        for (text, want) in cases {
            let err = parse_robot(Path::new("kr60.toml"), &text).unwrap_err().to_string();
            assert!(err.starts_with(want), "got {err:?}, want prefix {want:?}");
        }
    }
}
