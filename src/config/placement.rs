//! The scenario's optional `[placement]` table (issue 13): where the prescribed motion is
//! put in the robot's workspace (`offset_mm`, `yaw_deg`; [`Placement`]) and, in
//! `[placement.search]`, what `orbitrig place` may vary and what a placement must meet
//! ([`SearchSettings`]). Every key is optional; absent, the placement is the identity and
//! the search uses [`SearchSettings::default`].

use nalgebra::Vector3;
use serde::Deserialize;

use super::error::{ConfigError, Validator};
use crate::model::target::Placement;
use crate::plan::placement::settings::{Range, SearchSettings};

const MM: f64 = 1e-3;
/// Most grid cells a search may ask for (a typo must not ask for days of planning).
pub const MAX_CELLS: usize = 200_000;
/// Largest |offset| on any axis (mm): far beyond any industrial robot's reach.
const MAX_OFFSET_MM: f64 = 1e5;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PlacementFile {
    offset_mm: Option<[f64; 3]>,
    yaw_deg: Option<f64>,
    /// Not offered: named so the error can say why.
    allow_tilt: Option<toml::Value>,
    /// Not offered: named so the error can say why.
    tilt_deg: Option<toml::Value>,
    search: Option<SearchFile>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SearchFile {
    x_mm: Option<[f64; 2]>,
    y_mm: Option<[f64; 2]>,
    z_mm: Option<[f64; 2]>,
    yaw_deg: Option<[f64; 2]>,
    step_mm: Option<f64>,
    yaw_step_deg: Option<f64>,
    n_dis: Option<u32>,
    prune_samples: Option<u32>,
    refine_starts: Option<u32>,
    min_joint_margin_deg: Option<f64>,
    min_q5_deg: Option<f64>,
    min_shoulder_mm: Option<f64>,
    min_elbow_deg: Option<f64>,
    singular_stretches_s: Option<Vec<[f64; 2]>>,
}

const TILT: &str = "a tilt is not offered: gravity would then act on the target from another side, which changes \
                    what the test means (the F/T sensor of Eq. 9 would see another load); only offset_mm and \
                    yaw_deg keep the test's meaning";

/// The yaw in (−180°, 180°] as radians: a whole turn is no turn, exactly.
fn yaw_rad(deg: f64) -> f64 {
    let r = deg.rem_euclid(360.0);
    let r = if r > 180.0 { r - 360.0 } else { r };
    if r == 0.0 { 0.0 } else { r.to_radians() }
}

/// Validates `[placement]`; absent: the identity and the default search.
pub(super) fn placement(
    v: &Validator<'_>,
    f: Option<&PlacementFile>,
    t_p_s: f64,
) -> Result<(Placement, SearchSettings), ConfigError> {
    let Some(f) = f else { return Ok((Placement::IDENTITY, SearchSettings::default())) };
    if let Some(x) = &f.allow_tilt {
        return Err(v.error("placement.allow_tilt", TILT, x));
    }
    if let Some(x) = &f.tilt_deg {
        return Err(v.error("placement.tilt_deg", TILT, x));
    }
    let offset = match f.offset_mm {
        Some(o) => {
            let o = v.finite_array("placement.offset_mm", o)?;
            for (i, x) in o.iter().enumerate() {
                v.in_range(&format!("placement.offset_mm[{i}]"), *x, -MAX_OFFSET_MM, MAX_OFFSET_MM)?;
            }
            // -0.0 is no offset either.
            Vector3::from(o.map(|x| if x == 0.0 { 0.0 } else { x * MM }))
        }
        None => Vector3::zeros(),
    };
    let yaw = match f.yaw_deg {
        Some(y) => yaw_rad(v.in_range("placement.yaw_deg", y, -1e6, 1e6)?),
        None => 0.0,
    };
    let search = search(v, f.search.as_ref(), t_p_s)?;
    Ok((Placement::new(offset, yaw), search))
}

fn range(
    v: &Validator<'_>,
    key: &str,
    r: Option<[f64; 2]>,
    unit: f64,
    step: f64,
    default: Range,
) -> Result<Range, ConfigError> {
    let Some(r) = r else { return Ok(Range { step, ..default }) };
    let [lo, hi] = v.finite_array(key, r)?;
    if lo > hi {
        return Err(v.error(
            key,
            "must be [min, max] with min <= max (inverted range)",
            format!("[{lo}, {hi}]"),
        ));
    }
    for x in [lo, hi] {
        v.in_range(key, x, -MAX_OFFSET_MM, MAX_OFFSET_MM)?;
    }
    Ok(Range::new(lo * unit, hi * unit, step))
}

fn search(v: &Validator<'_>, f: Option<&SearchFile>, t_p_s: f64) -> Result<SearchSettings, ConfigError> {
    let d = SearchSettings::default();
    let Some(f) = f else { return Ok(d) };
    let step = match f.step_mm {
        Some(s) => v.in_range("placement.search.step_mm", s, 1e-3, MAX_OFFSET_MM)? * MM,
        None => d.x_m.step,
    };
    let yaw_step = match f.yaw_step_deg {
        Some(s) => v.in_range("placement.search.yaw_step_deg", s, 1e-3, 360.0)?.to_radians(),
        None => d.yaw_rad.step,
    };
    let x_m = range(v, "placement.search.x_mm", f.x_mm, MM, step, d.x_m)?;
    let y_m = range(v, "placement.search.y_mm", f.y_mm, MM, step, d.y_m)?;
    let z_m = range(v, "placement.search.z_mm", f.z_mm, MM, step, d.z_m)?;
    let yaw_rad = match f.yaw_deg {
        Some(r) => {
            let key = "placement.search.yaw_deg";
            let [lo, hi] = v.finite_array(key, r)?;
            if lo > hi {
                return Err(v.error(
                    key,
                    "must be [min, max] with min <= max (inverted range)",
                    format!("[{lo}, {hi}]"),
                ));
            }
            if hi - lo > 360.0 || lo < -360.0 || hi > 360.0 {
                return Err(v.error(
                    key,
                    "must lie in [-360, 360] and span at most 360 deg",
                    format!("[{lo}, {hi}]"),
                ));
            }
            Range::new(lo.to_radians(), hi.to_radians(), yaw_step)
        }
        None => Range { step: yaw_step, ..d.yaw_rad },
    };
    let mut c = d.constraints.clone();
    let angle = |key: &str, x: Option<f64>, d: f64| -> Result<f64, ConfigError> {
        x.map_or(Ok(d), |x| {
            v.in_range(&format!("placement.search.{key}"), x, 0.0, 180.0).map(f64::to_radians)
        })
    };
    c.min_joint_margin_rad = angle("min_joint_margin_deg", f.min_joint_margin_deg, c.min_joint_margin_rad)?;
    c.min_q5_rad = angle("min_q5_deg", f.min_q5_deg, c.min_q5_rad)?;
    c.min_elbow_rad = angle("min_elbow_deg", f.min_elbow_deg, c.min_elbow_rad)?;
    if let Some(s) = f.min_shoulder_mm {
        c.min_shoulder_m = v.in_range("placement.search.min_shoulder_mm", s, 0.0, MAX_OFFSET_MM)? * MM;
    }
    if let Some(list) = &f.singular_stretches_s {
        c.singular_stretches_s.clear();
        for (i, r) in list.iter().enumerate() {
            let key = format!("placement.search.singular_stretches_s[{i}]");
            let [a, b] = v.finite_array(&key, *r)?;
            if a > b || a < 0.0 || b > t_p_s {
                let problem = format!("must be [from, to] with 0 <= from <= to <= t_p ({t_p_s} s)");
                return Err(v.error(&key, &problem, format!("[{a}, {b}]")));
            }
            c.singular_stretches_s.push((a, b));
        }
    }
    let s = SearchSettings {
        x_m,
        y_m,
        z_m,
        yaw_rad,
        n_dis: v.count_or("placement.search.n_dis", f.n_dis, 2, 10_000, d.n_dis)?,
        prune_samples: v.count_or(
            "placement.search.prune_samples",
            f.prune_samples,
            2,
            10_000,
            d.prune_samples,
        )?,
        refine_starts: v.count_or(
            "placement.search.refine_starts",
            f.refine_starts,
            0,
            100,
            d.refine_starts,
        )?,
        refine_min_step_fraction: d.refine_min_step_fraction,
        constraints: c,
    };
    // Count without overflow: a tiny step over a long range is a typo, not a search.
    let cells = s.ranges().iter().map(|r| r.n_points() as f64).product::<f64>();
    if cells > MAX_CELLS as f64 {
        return Err(v.error(
            "placement.search.step_mm",
            &format!("the ranges and steps make more than {MAX_CELLS} grid cells"),
            format!("{cells:.0} cells"),
        ));
    }
    Ok(s)
}
