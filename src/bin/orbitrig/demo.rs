//! `orbitrig demo`: the README's first command. Plans Example 1 (or reuses a cached plan
//! file that still re-verifies against the unchanged scenario and robot), reports what the
//! plan buys, then replays it in soft real time through the mock bridge (`replay.rs`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use orbitrig::config::plan_file::{
    FileIdentity, PlanFile, plan_file_from_outcome, sha256_hex, verify_plan_file, with_singular,
    write_plan_file,
};
use orbitrig::config::reach::unreachable_in_plan;
use orbitrig::config::robot::{load_robot, load_robot_text};
use orbitrig::config::scenario::{load_scenario, load_scenario_text};
use orbitrig::plan::Planner;
use orbitrig::plan::singular::plan_scenario;
use orbitrig::runtime::plan::{PlanSource, ScenarioPlanSource, ServoPlan, fnv1a};

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The scenario to plan.
    #[arg(long, default_value = "config/scenarios/example1.toml")]
    pub scenario: PathBuf,
    /// The daemon configuration used for the replay.
    #[arg(long, default_value = "config/orbitrig.toml")]
    pub config: PathBuf,
    /// Replay this many times faster than real time (1 = soft real time).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Plan and summarise only.
    #[arg(long)]
    pub no_replay: bool,
    /// The plan cache: reused when it re-verifies, else planned and written
    /// (default: `target/orbitrig-demo/<scenario>.plan.json`).
    #[arg(long, value_name = "FILE")]
    pub plan_cache: Option<PathBuf>,
    /// Plan again even if the cache is valid.
    #[arg(long)]
    pub replan: bool,
    /// The robot interface: the mock bridge, or `orbitrig-bridge-kuka` against the simulated
    /// KR C4 and Net F/T (real time).
    #[arg(long, value_enum, default_value = "mock")]
    pub bridge: crate::replay::DemoBridge,
    /// The KUKA bridge's settings (with `--bridge kuka-sim`).
    #[arg(long, default_value = "config/bridge-kuka.toml")]
    pub bridge_config: PathBuf,
}

fn cache_path(args: &DemoArgs) -> PathBuf {
    args.plan_cache.clone().unwrap_or_else(|| {
        let stem = args.scenario.file_stem().map_or("scenario".into(), |s| s.to_string_lossy().to_string());
        PathBuf::from("target/orbitrig-demo").join(format!("{stem}.plan.json"))
    })
}

/// The cached plan if it re-verifies (checksum, embedded scenario and robot, every limit and
/// tolerance recomputed) and was made from this scenario and robot as they are now, with its servo
/// plan; else why not. Verified once: the servo plan is built from that check.
fn cached(cache: &Path, scenario: &Path) -> Result<(PlanFile, ServoPlan), String> {
    if !cache.is_file() {
        return Err("no cached plan".into());
    }
    let check = verify_plan_file(cache).map_err(|e| e.to_string())?;
    // The plan embeds the scenario and robot it was made from: reuse it only while the files
    // on disk are still those (by sha256).
    let hash =
        |p: &Path| std::fs::read(p).map(|b| sha256_hex(&b)).map_err(|e| format!("{}: {e}", p.display()));
    if hash(scenario)? != check.plan.scenario.sha256 {
        return Err(format!(
            "made for another scenario ({}) or {} changed",
            check.scenario_file.display(),
            scenario.display()
        ));
    }
    let robot_file = load_scenario(scenario).map_err(|e| e.to_string())?.robot_file;
    if hash(&robot_file)? != check.plan.robot.sha256 {
        return Err(format!(
            "made for another robot ({}) or {} changed",
            check.robot_file.display(),
            robot_file.display()
        ));
    }
    if !check.ok() {
        return Err(format!("does not re-verify: {:?}", check.problems));
    }
    let bytes = std::fs::read(cache).map_err(|e| e.to_string())?;
    let plan = ServoPlan::from_plan_check(fnv1a(&bytes), &cache.display().to_string(), &check)
        .map_err(|e| e.to_string())?;
    Ok((check.plan, plan))
}

/// Plans the scenario and writes the plan file to `cache` (a cache that cannot be written
/// is only a warning). Files are recorded by absolute path so the cache works from any folder.
fn plan(args: &DemoArgs, cache: &Path, out: &mut dyn Write) -> anyhow::Result<PlanFile> {
    // Each file read once: the plan embeds the very text that was planned.
    let (scenario, scenario_text) = load_scenario_text(&args.scenario)?;
    let (robot, robot_text) = load_robot_text(&scenario.robot_file)?;
    let planner =
        Planner::new(&robot, &scenario.motion, scenario.t_p_s, scenario.tolerances, scenario.planner);
    writeln!(
        out,
        "orbitrig demo: planning {} (t_p = {} s) on {}",
        args.scenario.display(),
        scenario.t_p_s,
        robot.name
    )?;
    let (outcome, singular) = plan_scenario(&planner, None, &scenario.singular, |_| {}).map_err(|e| {
        match unreachable_in_plan(&scenario, &e) {
            Some(c) => anyhow::Error::new(c),
            None => anyhow::anyhow!("{}: {e}", args.scenario.display()),
        }
    })?;
    let identity = |p: &Path, text: &str| -> anyhow::Result<FileIdentity> {
        let abs = p.canonicalize().with_context(|| format!("{}: cannot resolve", p.display()))?;
        Ok(FileIdentity::of(&abs, text.as_bytes()))
    };
    let (sid, rid) =
        (identity(&args.scenario, &scenario_text)?, identity(&scenario.robot_file, &robot_text)?);
    let mut file = plan_file_from_outcome(&outcome, &scenario, &robot, &sid, &rid)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.scenario.display()))?;
    if let Some(s) = &singular {
        file = with_singular(file, s).map_err(|e| anyhow::anyhow!("{}: {e}", args.scenario.display()))?;
    }
    let written = cache.parent().map_or(Ok(()), std::fs::create_dir_all).map_err(|e| e.to_string());
    match written.and_then(|()| write_plan_file(cache, &file).map_err(|e| e.to_string())) {
        Ok(()) => writeln!(
            out,
            "plan written to {} (reused by the next demo while it re-verifies)",
            cache.display()
        )?,
        Err(e) => writeln!(out, "warning: the plan cache {} was not written: {e}", cache.display())?,
    }
    Ok(file)
}

pub fn run(args: &DemoArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let cache = cache_path(args);
    let reuse = if args.replan { Err("--replan".to_string()) } else { cached(&cache, &args.scenario) };
    let (file, servo_plan) = match reuse {
        Ok(reused) => {
            writeln!(
                out,
                "orbitrig demo: reusing {} (checksum ok, scenario and robot unchanged, every limit and \
                 tolerance re-verified; --replan plans again)",
                cache.display()
            )?;
            (reused.0, Some(reused.1))
        }
        Err(why) => {
            if cache.is_file() {
                writeln!(out, "orbitrig demo: the cached plan {} is not reused: {why}", cache.display())?;
            }
            (plan(args, &cache, out)?, None)
        }
    };
    summary(&file, out)?;
    if args.no_replay {
        return Ok(());
    }
    if !file.violations.is_empty() {
        anyhow::bail!("the plan misses {} constraint(s): it is not replayed", file.violations.len());
    }
    // A fresh plan goes through the daemon's own loader (checksum, re-verification), so the
    // demo streams exactly what `orbitrig serve` would stream from the file it wrote.
    let servo_plan = match servo_plan {
        Some(p) => p,
        None => ScenarioPlanSource
            .load(&cache.display().to_string())
            .with_context(|| format!("loading {}", cache.display()))?,
    };
    let robot = load_robot(&load_scenario(&args.scenario)?.robot_file)?;
    // Errors only: the progress bar and the summary report overruns and alarms.
    crate::serve::init_tracing_at("error");
    crate::replay::replay(servo_plan, &robot, &args.config, args.speed, args.bridge, &args.bridge_config, out)
}

fn summary(file: &PlanFile, out: &mut dyn Write) -> anyhow::Result<()> {
    writeln!(out, "\nN_dis search (Fig. 6):")?;
    for r in &file.n_dis_sweep {
        match (&r.errors, &r.error) {
            (Some(e), _) => {
                writeln!(
                    out,
                    "  N_dis {:>4}: v {:.4} mm/s, omega {:.4} deg/s, F {:.4} N, M {:.5} N m -> {}",
                    r.n_dis,
                    worst(&e.centroid_velocity_m_s) * 1e3,
                    worst(&e.omega_body_rad_s).to_degrees(),
                    worst(&e.force_n),
                    worst(&e.torque_nm),
                    if r.ok { "all tolerances met" } else { "not yet" }
                )?;
            }
            (None, Some(e)) => writeln!(out, "  N_dis {:>4}: {e}", r.n_dis)?,
            (None, None) => writeln!(out, "  N_dis {:>4}: ?", r.n_dis)?,
        }
    }
    let t = &file.tolerances;
    writeln!(
        out,
        "  tolerances: gamma_v {} mm/s, gamma_omega {} deg/s, gamma_M {} N / {} N m",
        t.gamma_v_m_s * 1e3,
        t.gamma_omega_rad_s.to_degrees(),
        t.gamma_m_force_n,
        t.gamma_m_torque_nm
    )?;
    let cmp = file.comparison.comparison();
    writeln!(out, "\npi_Opt against the least-displacement path pi_SL (Table 2), N_dis = {}:\n", file.n_dis)?;
    write!(out, "{}", cmp.markdown())?;
    writeln!(out, "\nIK branches that carry the whole motion (cheapest path on each):")?;
    for r in &file.branch_table {
        writeln!(out, "  {}: {:.2} J, {:.1} deg", r.route, r.graph_cost_j, r.path_length_deg)?;
    }
    match &file.comparison.tie_reason {
        Some(why) if file.comparison.tie => writeln!(out, "\npi_Opt and pi_SL tie: {why}.")?,
        _ => writeln!(out, "\nEnergy saving of pi_Opt against pi_SL: {:.2} %", -100.0 * cmp.energy_saving())?,
    }
    if !file.violations.is_empty() {
        writeln!(out, "\nThe plan misses {} constraint(s):", file.violations.len())?;
        for v in &file.violations {
            writeln!(out, "  {} at t = {:.3} s: {:e} > {:e}", v.what, v.t_s, v.value, v.limit)?;
        }
    }
    Ok(())
}

fn worst(a: &orbitrig::config::plan_file::AxisRecord) -> f64 {
    a.max.iter().fold(0.0, |m: f64, x| m.max(*x))
}
