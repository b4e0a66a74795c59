//! `config/scenarios/*.toml` → [`Scenario`]: the target's given motion (the paper's §2.1),
//! the motion time t_p, the accuracy tolerances (Eq. 1, 2, 9) and the planner options.
//!
//! Values in the file are in the units their keys name (`_deg`, `_deg_s`, `_mm`, `_mm_s`,
//! `_s`, `_rad_s`); the [`Scenario`] is SI. The schema is documented in
//! `config/scenarios/example1.toml`.

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;

use super::error::{ConfigError, Validator, parse_toml, read_file};
use crate::model::target::centroid::MAX_PATH_POLY_TERMS;
use crate::model::target::rate::{MAX_POLY_TERMS, MAX_SIN_TERMS};
use crate::model::target::{
    Attitude, CentroidPath, Helix, Line, Placement, PolynomialPath, RateLaw, SinTerm, TargetError,
    TargetMotion,
};
use crate::plan::placement::settings::SearchSettings;
pub use crate::plan::settings::{PlannerOptions, Tolerances};
use crate::plan::singular::SingularSettings;

const MM: f64 = 1e-3;
/// Upper bounds of the planner's sizes: far beyond the paper's (N_traj = 1000, N_dis in the
/// hundreds), low enough that a typo cannot make the planner allocate gigabytes.
const MAX_N_TRAJ: u32 = 100_000;
const MAX_N_DIS: u32 = 10_000;
const MAX_K_BEST: u32 = 1000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    robot: PathBuf,
    t_p_s: f64,
    attitude: AttitudeFile,
    centroid: CentroidFile,
    tolerances: TolerancesFile,
    planner: PlannerFile,
    #[serde(default)]
    singular: Option<super::singular::SingularFile>,
    #[serde(default)]
    placement: Option<super::placement::PlacementFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AttitudeFile {
    r0_rpy_deg: [f64; 3],
    precession: AngleFile,
    nutation: AngleFile,
    spin: AngleFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AngleFile {
    initial_deg: f64,
    #[serde(default)]
    rate_poly_deg_s: Vec<f64>,
    #[serde(default)]
    rate_sin: Vec<SinFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SinFile {
    amplitude_deg_s: f64,
    omega_rad_s: f64,
    #[serde(default)]
    phase_rad: f64,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
enum CentroidFile {
    Helix(HelixFile),
    Line(LineFile),
    Polynomial(PolynomialFile),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HelixFile {
    centre_start_mm: [f64; 3],
    axis: [f64; 3],
    start_direction: [f64; 3],
    radius_mm: f64,
    turns: f64,
    advance_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LineFile {
    start_mm: [f64; 3],
    end_mm: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolynomialFile {
    x_mm: Vec<f64>,
    y_mm: Vec<f64>,
    z_mm: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TolerancesFile {
    gamma_v_mm_s: f64,
    gamma_omega_deg_s: f64,
    gamma_m_force_n: f64,
    gamma_m_torque_nm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlannerFile {
    n_traj: u32,
    n_dis_start: u32,
    n_dis_max: u32,
    /// Optional: how many alternatives Step 6 collects (default 5).
    k_best: Option<u32>,
    /// Optional: relative energy margin within which Step 7 prefers the smoothest path (default 0.01).
    energy_tolerance: Option<f64>,
    /// Optional: edge tracking tolerance as a multiple of γ·Δt (default 20).
    edge_tolerance_factor: Option<f64>,
}

/// A validated scenario, SI throughout.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Human-readable name.
    pub name: String,
    /// The scenario file it was read from.
    pub file: PathBuf,
    /// The robot file it names, resolved relative to the scenario file's folder.
    pub robot_file: PathBuf,
    /// Motion time t_p (s).
    pub t_p_s: f64,
    /// The target's motion as the robot must produce it: the motion the file prescribes,
    /// moved by `placement`.
    pub motion: TargetMotion,
    /// The motion as the file prescribes it, before `placement`.
    pub given_motion: TargetMotion,
    /// Where the prescribed motion is put (`[placement]`; identity when absent).
    pub placement: Placement,
    /// The robot base origin in the ground frame, the pivot of the placement's yaw (m;
    /// read from the robot file only when the placement is not the identity, else zero).
    pub placement_base_m: Vector3<f64>,
    /// What `orbitrig place` may vary (`[placement.search]`; defaults when absent).
    pub placement_search: SearchSettings,
    /// Accuracy tolerances.
    pub tolerances: Tolerances,
    /// Planner options.
    pub planner: PlannerOptions,
    /// Settings of the continuous-singularity planner (`[singular]`, optional).
    pub singular: SingularSettings,
}

/// Reads and validates a scenario file; also checks that the robot file it names exists.
pub fn load_scenario(file: &Path) -> Result<Scenario, ConfigError> {
    load_scenario_text(file).map(|(scenario, _)| scenario)
}

/// As [`load_scenario`], with the text the scenario was parsed from. A plan file embeds and
/// hashes that text, so it is read once: what the file records is what was planned, even
/// if the file changes meanwhile.
pub fn load_scenario_text(file: &Path) -> Result<(Scenario, String), ConfigError> {
    let text = read_file(file)?;
    let scenario = parse_scenario(file, &text)?;
    if !scenario.robot_file.is_file() {
        return Err(ConfigError::new(file, "robot", "no such file", scenario.robot_file.display()));
    }
    Ok((scenario, text))
}

/// Parses and validates scenario TOML text; `file` names the source in errors and is the
/// base the robot path is resolved against. Touches no file, except that a `[placement]`
/// other than the identity reads the robot file for the base its yaw turns about.
pub fn parse_scenario(file: &Path, text: &str) -> Result<Scenario, ConfigError> {
    let raw: ScenarioFile = parse_toml(file, text)?;
    let v = Validator::new(file);
    if raw.name.trim().is_empty() {
        return Err(v.error("name", "must not be empty", "\"\""));
    }
    if raw.robot.as_os_str().is_empty() {
        return Err(v.error("robot", "must name a robot file", "\"\""));
    }
    let robot_file = file.parent().unwrap_or(Path::new("")).join(&raw.robot);
    let t_p_s = v.positive("t_p_s", raw.t_p_s)?;
    let attitude = attitude(&v, &raw.attitude)?;
    let centroid = centroid(&v, &raw.centroid, t_p_s)?;
    let tolerances = tolerances(&v, &raw.tolerances)?;
    let planner = planner(&v, &raw.planner)?;
    let motion = TargetMotion::new(attitude, centroid);
    super::motion_check::check_motion_finite(&v, &motion, t_p_s)?;
    let singular = super::singular::singular(&v, raw.singular.as_ref())?;
    let (placement, placement_search) = super::placement::placement(&v, raw.placement.as_ref(), t_p_s)?;
    let placement_base_m = if placement.is_identity() {
        Vector3::zeros()
    } else {
        super::robot::load_robot(&robot_file)?.base.translation.vector
    };
    let given_motion = motion;
    let motion = placement.apply(&given_motion, &placement_base_m);
    if !placement.is_identity() {
        super::motion_check::check_motion_finite(&v, &motion, t_p_s)?;
    }
    Ok(Scenario {
        name: raw.name,
        file: file.to_path_buf(),
        robot_file,
        t_p_s,
        motion,
        given_motion,
        placement,
        placement_base_m,
        placement_search,
        tolerances,
        planner,
        singular,
    })
}

fn attitude(v: &Validator<'_>, a: &AttitudeFile) -> Result<Attitude, ConfigError> {
    let r = v.finite_array("attitude.r0_rpy_deg", a.r0_rpy_deg)?;
    let r0 = Rotation3::from_euler_angles(r[0].to_radians(), r[1].to_radians(), r[2].to_radians());
    let precession = angle(v, "attitude.precession", &a.precession)?;
    let nutation = angle(v, "attitude.nutation", &a.nutation)?;
    let spin = angle(v, "attitude.spin", &a.spin)?;
    Attitude::new(r0, precession, nutation, spin).map_err(|e| model_error(v, "attitude", e))
}

fn angle(v: &Validator<'_>, key: &str, a: &AngleFile) -> Result<RateLaw, ConfigError> {
    let initial = v.finite(&format!("{key}.initial_deg"), a.initial_deg)?.to_radians();
    let poly_key = format!("{key}.rate_poly_deg_s");
    if a.rate_poly_deg_s.len() > MAX_POLY_TERMS {
        let problem = format!("at most {MAX_POLY_TERMS} coefficients");
        return Err(v.error(&poly_key, &problem, a.rate_poly_deg_s.len()));
    }
    let mut poly = [0.0; MAX_POLY_TERMS];
    for (k, c) in a.rate_poly_deg_s.iter().enumerate() {
        poly[k] = v.finite(&format!("{poly_key}[{k}]"), *c)?.to_radians();
    }
    let sin_key = format!("{key}.rate_sin");
    if a.rate_sin.len() > MAX_SIN_TERMS {
        return Err(v.error(&sin_key, &format!("at most {MAX_SIN_TERMS} terms"), a.rate_sin.len()));
    }
    let mut sin = [SinTerm { amplitude_rad_s: 0.0, omega_rad_s: 0.0, phase_rad: 0.0 }; MAX_SIN_TERMS];
    for (j, s) in a.rate_sin.iter().enumerate() {
        let k = |field: &str| format!("{sin_key}[{j}].{field}");
        sin[j] = SinTerm {
            amplitude_rad_s: v.finite(&k("amplitude_deg_s"), s.amplitude_deg_s)?.to_radians(),
            omega_rad_s: v.finite(&k("omega_rad_s"), s.omega_rad_s)?,
            phase_rad: v.finite(&k("phase_rad"), s.phase_rad)?,
        };
    }
    RateLaw::new(initial, &poly[..a.rate_poly_deg_s.len()], &sin[..a.rate_sin.len()])
        .map_err(|e| model_error(v, key, e))
}

fn centroid(v: &Validator<'_>, c: &CentroidFile, t_p_s: f64) -> Result<CentroidPath, ConfigError> {
    match c {
        CentroidFile::Helix(h) => {
            let centre = mm_vector(v, "centroid.centre_start_mm", h.centre_start_mm)?;
            let axis = v.finite_array("centroid.axis", h.axis)?;
            if Vector3::from(axis).norm() < 1e-12 {
                return Err(v.error("centroid.axis", "must not be the zero vector", fmt3(axis)));
            }
            let dir = v.finite_array("centroid.start_direction", h.start_direction)?;
            let radius_m = v.positive("centroid.radius_mm", h.radius_mm)? * MM;
            let turns = v.finite("centroid.turns", h.turns)?;
            let advance_m = v.finite("centroid.advance_mm", h.advance_mm)? * MM;
            let helix = Helix::new(
                centre,
                Vector3::from(axis),
                Vector3::from(dir),
                radius_m,
                turns * std::f64::consts::TAU / t_p_s,
                advance_m / t_p_s,
            );
            match helix {
                Ok(h) => Ok(CentroidPath::Helix(h)),
                Err(TargetError::DirectionAlongAxis) => Err(v.error(
                    "centroid.start_direction",
                    "must not be parallel to centroid.axis (or zero)",
                    fmt3(dir),
                )),
                Err(e) => Err(model_error(v, "centroid", e)),
            }
        }
        CentroidFile::Line(l) => {
            let start = mm_vector(v, "centroid.start_mm", l.start_mm)?;
            let end = mm_vector(v, "centroid.end_mm", l.end_mm)?;
            Ok(CentroidPath::Line(Line { start_m: start, velocity_m_s: (end - start) / t_p_s }))
        }
        CentroidFile::Polynomial(p) => {
            let mut coeffs = [[0.0; MAX_PATH_POLY_TERMS]; 3];
            for (i, (name, c)) in
                [("x_mm", &p.x_mm), ("y_mm", &p.y_mm), ("z_mm", &p.z_mm)].into_iter().enumerate()
            {
                let key = format!("centroid.{name}");
                if c.len() > MAX_PATH_POLY_TERMS {
                    let problem = format!("at most {MAX_PATH_POLY_TERMS} coefficients");
                    return Err(v.error(&key, &problem, c.len()));
                }
                for (k, ck) in c.iter().enumerate() {
                    coeffs[i][k] = v.finite(&format!("{key}[{k}]"), *ck)? * MM;
                }
            }
            let path = PolynomialPath::new(&coeffs[0], &coeffs[1], &coeffs[2])
                .map_err(|e| model_error(v, "centroid", e))?;
            Ok(CentroidPath::Polynomial(path))
        }
    }
}

fn tolerances(v: &Validator<'_>, t: &TolerancesFile) -> Result<Tolerances, ConfigError> {
    Ok(Tolerances {
        gamma_v_m_s: v.positive("tolerances.gamma_v_mm_s", t.gamma_v_mm_s)? * MM,
        gamma_omega_rad_s: v.positive("tolerances.gamma_omega_deg_s", t.gamma_omega_deg_s)?.to_radians(),
        gamma_m_force_n: v.positive("tolerances.gamma_m_force_n", t.gamma_m_force_n)?,
        gamma_m_torque_nm: v.positive("tolerances.gamma_m_torque_nm", t.gamma_m_torque_nm)?,
    })
}

fn planner(v: &Validator<'_>, p: &PlannerFile) -> Result<PlannerOptions, ConfigError> {
    if !(2..=MAX_N_TRAJ).contains(&p.n_traj) {
        return Err(v.error("planner.n_traj", &format!("must be in [2, {MAX_N_TRAJ}]"), p.n_traj));
    }
    if p.n_dis_start < 2 {
        return Err(v.error("planner.n_dis_start", "must be >= 2", p.n_dis_start));
    }
    if p.n_dis_max < p.n_dis_start {
        return Err(v.error("planner.n_dis_max", "must be >= planner.n_dis_start", p.n_dis_max));
    }
    if p.n_dis_max > MAX_N_DIS {
        return Err(v.error("planner.n_dis_max", &format!("must be <= {MAX_N_DIS}"), p.n_dis_max));
    }
    if p.k_best.is_some_and(|k| k > MAX_K_BEST) {
        return Err(v.error("planner.k_best", &format!("must be <= {MAX_K_BEST}"), p.k_best.unwrap_or(0)));
    }
    let d = PlannerOptions::default();
    Ok(PlannerOptions {
        n_traj: p.n_traj as usize,
        n_dis_start: p.n_dis_start as usize,
        n_dis_max: p.n_dis_max as usize,
        k_best: match p.k_best {
            Some(0) => return Err(v.error("planner.k_best", "must be >= 1", 0)),
            Some(k) => k as usize,
            None => d.k_best,
        },
        energy_tolerance: match p.energy_tolerance {
            Some(e) => v.in_range("planner.energy_tolerance", e, 0.0, 1.0)?,
            None => d.energy_tolerance,
        },
        edge_tolerance_factor: match p.edge_tolerance_factor {
            Some(e) => v.in_range("planner.edge_tolerance_factor", e, 1.0, 1e4)?,
            None => d.edge_tolerance_factor,
        },
    })
}

fn mm_vector(v: &Validator<'_>, key: &str, mm: [f64; 3]) -> Result<Vector3<f64>, ConfigError> {
    Ok(Vector3::from(v.finite_array(key, mm)?) * MM)
}

fn fmt3(a: [f64; 3]) -> String {
    format!("{}, {}, {}", a[0], a[1], a[2])
}

/// The model re-checks what the reader already checked; should it still refuse, name the
/// section.
fn model_error(v: &Validator<'_>, key: &str, e: TargetError) -> ConfigError {
    v.error(key, &e.to_string(), "")
}
