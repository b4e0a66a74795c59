//! The scenario's optional `[singular]` table: settings of the continuous-singularity
//! planner (§4.4; the grid of method 1, the λ sweep of method 2, the GA of method 3). Every
//! key is optional and defaults to [`SingularSettings::default`]; the paper gives none of
//! them but the GA's population (300) and generations (800).

use serde::Deserialize;

use super::error::{ConfigError, Validator};
use crate::plan::singular::{GaSettings, SingularSettings};

/// Upper bounds that keep a typo from asking for hours of computation.
const MAX_LEVELS: u32 = 20_001;
const MAX_POPULATION: u32 = 100_000;
const MAX_GENERATIONS: u32 = 1_000_000;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SingularFile {
    nominal_split: Option<f64>,
    sigma_range: Option<[f64; 2]>,
    dp_levels: Option<Vec<u32>>,
    lambda_cap: Option<f64>,
    lambda_step: Option<f64>,
    min_continuous_samples: Option<u32>,
    ga: Option<GaFile>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GaFile {
    population: Option<u32>,
    generations: Option<u32>,
    control_points: Option<u32>,
    seed: Option<u64>,
    tournament: Option<u32>,
    crossover: Option<f64>,
    blend_alpha: Option<f64>,
    mutation: Option<f64>,
    mutation_sd: Option<f64>,
    elite: Option<u32>,
    penalty_j: Option<f64>,
}

fn real(v: &Validator<'_>, key: &str, x: Option<f64>, lo: f64, hi: f64, d: f64) -> Result<f64, ConfigError> {
    x.map_or(Ok(d), |x| v.in_range(key, x, lo, hi))
}

/// Validates the table (absent: the defaults).
pub(super) fn singular(v: &Validator<'_>, f: Option<&SingularFile>) -> Result<SingularSettings, ConfigError> {
    let d = SingularSettings::default();
    let Some(f) = f else { return Ok(d) };
    let sigma_range = match f.sigma_range {
        None => d.sigma_range,
        Some(r) => {
            let [lo, hi] = v.finite_array("singular.sigma_range", r)?;
            if lo >= hi {
                return Err(v.error(
                    "singular.sigma_range",
                    "must be [min, max] with min < max",
                    format!("[{lo}, {hi}]"),
                ));
            }
            (lo, hi)
        }
    };
    let dp_levels = match &f.dp_levels {
        None => d.dp_levels.clone(),
        Some(l) => {
            let shown = format!("{l:?}");
            if l.is_empty() || l.len() > 16 {
                return Err(v.error("singular.dp_levels", "must list 1 to 16 grid sizes", shown));
            }
            if l.iter().any(|&n| !(2..=MAX_LEVELS).contains(&n)) {
                return Err(v.error(
                    "singular.dp_levels",
                    &format!("each must be in [2, {MAX_LEVELS}]"),
                    shown,
                ));
            }
            // Nested grids: each one's points contain the previous one's, so the
            // convergence curve of method 1 cannot rise (Fig. 16a).
            if l.windows(2).any(|w| w[1] <= w[0] || (w[1] - 1) % (w[0] - 1) != 0) {
                return Err(v.error(
                    "singular.dp_levels",
                    "must grow with each (size − 1) a multiple of the previous one's (nested grids)",
                    shown,
                ));
            }
            l.iter().map(|&n| n as usize).collect()
        }
    };
    let lambda_cap = real(v, "singular.lambda_cap", f.lambda_cap, 1e-6, 1e6, d.lambda_cap)?;
    let lambda_step = real(v, "singular.lambda_step", f.lambda_step, 1e-9, lambda_cap, d.lambda_step)?;
    if lambda_cap / lambda_step > 1e7 {
        return Err(v.error("singular.lambda_step", "sweeps more than 1e7 values of λ", lambda_step));
    }
    let g = f.ga.as_ref();
    let dg = d.ga;
    let pick = |get: fn(&GaFile) -> Option<u32>| g.and_then(get);
    let pickf = |get: fn(&GaFile) -> Option<f64>| g.and_then(get);
    let population =
        v.count_or("singular.ga.population", pick(|g| g.population), 2, MAX_POPULATION, dg.population)?;
    let ga = GaSettings {
        population,
        generations: v.count_or(
            "singular.ga.generations",
            pick(|g| g.generations),
            1,
            MAX_GENERATIONS,
            dg.generations,
        )?,
        control_points: v.count_or(
            "singular.ga.control_points",
            pick(|g| g.control_points),
            2,
            10_000,
            dg.control_points,
        )?,
        sigma_range,
        seed: g.and_then(|g| g.seed).unwrap_or(dg.seed),
        tournament: v.count_or(
            "singular.ga.tournament",
            pick(|g| g.tournament),
            1,
            population as u32,
            dg.tournament,
        )?,
        crossover: real(v, "singular.ga.crossover", pickf(|g| g.crossover), 0.0, 1.0, dg.crossover)?,
        blend_alpha: real(v, "singular.ga.blend_alpha", pickf(|g| g.blend_alpha), 0.0, 10.0, dg.blend_alpha)?,
        mutation: real(v, "singular.ga.mutation", pickf(|g| g.mutation), 0.0, 1.0, dg.mutation)?,
        mutation_sd: real(
            v,
            "singular.ga.mutation_sd",
            pickf(|g| g.mutation_sd),
            1e-9,
            10.0,
            dg.mutation_sd,
        )?,
        elite: v.count_or("singular.ga.elite", pick(|g| g.elite), 0, population as u32 - 1, dg.elite)?,
        penalty_j: real(v, "singular.ga.penalty_j", pickf(|g| g.penalty_j), 1e-9, 1e12, dg.penalty_j)?,
    };
    Ok(SingularSettings {
        nominal_split: real(v, "singular.nominal_split", f.nominal_split, 0.0, 1.0, d.nominal_split)?,
        sigma_range,
        dp_levels,
        lambda_cap,
        lambda_step,
        ga,
        min_continuous_samples: v.count_or(
            "singular.min_continuous_samples",
            f.min_continuous_samples,
            2,
            1_000_000,
            d.min_continuous_samples,
        )?,
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::config::scenario::parse_scenario;

    const BASE: &str = include_str!("../../config/scenarios/example3.toml");

    fn with(table: &str) -> Result<crate::config::scenario::Scenario, String> {
        parse_scenario(Path::new("s.toml"), &format!("{BASE}\n[singular]\n{table}\n"))
            .map_err(|e| e.to_string())
    }

    #[test]
    fn absent_keys_take_the_defaults_and_given_ones_are_used() {
        let s = with("lambda_step = 0.05\n[singular.ga]\npopulation = 40\nseed = 7").unwrap();
        let d = crate::plan::singular::SingularSettings::default();
        assert_eq!(s.singular.lambda_step, 0.05);
        assert_eq!((s.singular.ga.population, s.singular.ga.seed), (40, 7));
        assert_eq!(s.singular.ga.generations, d.ga.generations);
        assert_eq!(s.singular.dp_levels, d.dp_levels);
    }

    #[test]
    fn example2_shows_the_defaults_as_it_says() {
        let text = include_str!("../../config/scenarios/example2.toml");
        let s = parse_scenario(Path::new("example2.toml"), text).unwrap();
        assert_eq!(s.singular, crate::plan::singular::SingularSettings::default());
    }

    #[test]
    fn bad_values_name_their_key() {
        for (table, key) in [
            ("dp_levels = [11, 20]", "singular.dp_levels"),
            ("dp_levels = []", "singular.dp_levels"),
            ("sigma_range = [1.0, 0.0]", "singular.sigma_range"),
            ("sigma_range = [nan, 1.0]", "singular.sigma_range"),
            ("lambda_step = 0.0", "singular.lambda_step"),
            ("nominal_split = 2.0", "singular.nominal_split"),
            ("[singular.ga]\npopulation = 1", "singular.ga.population"),
            ("[singular.ga]\nelite = 300", "singular.ga.elite"),
            ("[singular.ga]\nmutation = inf", "singular.ga.mutation"),
            ("colour = 1", "colour"),
        ] {
            let e = with(table).unwrap_err();
            assert!(e.starts_with("s.toml:") && e.contains(key), "{table}: {e}");
        }
    }
}
