//! `orbitrig plan <scenario> -o plan.json`: the energy-optimal plan (the paper's §4), written
//! as the plan file of DESIGN.md, with optional graph dump, CSV tables and SVG figures.

mod summary;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::bail;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use orbitrig::config::plan_file::{
    AtomicFile, FileIdentity, SealError, SealedPlan, sealed_plan, write_sealed_plan,
};
use orbitrig::config::reach::unreachable_in_plan;
use orbitrig::config::robot::load_robot_text;
use orbitrig::config::scenario::load_scenario_text;
use orbitrig::model::kinematics::WristCombination;
use orbitrig::plan::PlanOutcome;
use orbitrig::plan::Planner;
use orbitrig::plan::singular::{SingularSummary, plan_scenario};
use orbitrig::report::csv::write_csv;
use orbitrig::report::figures::{write_coupled_wrist_figure, write_figures};
use orbitrig::report::graph_dump::write_graph_dump;

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The scenario (`config/scenarios/*.toml`).
    pub scenario: PathBuf,
    /// Where to write the plan file (JSON, `orbitrig-plan/2`, self-contained).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Also write the solution space and every edge of the graph (JSON) here.
    #[arg(long, value_name = "FILE")]
    pub dump_graph: Option<PathBuf>,
    /// Also write CSV tables into this folder.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Also write SVG figures into this folder.
    #[arg(long, value_name = "DIR")]
    pub figures: Option<PathBuf>,
    /// Plan at this N_dis only, skipping the search of Fig. 6.
    #[arg(long, value_name = "N")]
    pub n_dis: Option<usize>,
    /// Write the plan even if it misses a tolerance or limit.
    #[arg(long)]
    pub allow_violations: bool,
    /// No progress bar and no text summary (errors still go to stderr; `--json` still prints).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Print the summary as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn progress(args: &PlanArgs, total: u64) -> ProgressBar {
    if args.quiet || !std::io::stdout().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template("planning {bar:30} {pos}/{len} attempts  {msg}  {elapsed}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

pub fn run(args: &PlanArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    // Before any planner thread: one heap for all of them (see `one_malloc_arena`).
    orbitrig::rt::one_malloc_arena();
    // Each file read once: the plan file embeds the very text that was planned.
    let (scenario, scenario_text) = load_scenario_text(&args.scenario)?;
    let (robot, robot_text) = load_robot_text(&scenario.robot_file)?;
    let scenario_id = FileIdentity::of(&args.scenario, scenario_text.as_bytes());
    let robot_id = FileIdentity::of(&scenario.robot_file, robot_text.as_bytes());
    let planner =
        Planner::new(&robot, &scenario.motion, scenario.t_p_s, scenario.tolerances, scenario.planner);
    let steps = match args.n_dis {
        Some(_) => 1,
        None => planner.n_dis_steps().len(),
    };
    let bar = progress(args, steps as u64);
    if let Some(n) = args.n_dis {
        bar.set_message(format!("N_dis = {n}"));
    }
    let planned = plan_scenario(&planner, args.n_dis, &scenario.singular, |n| {
        if n != scenario.planner.n_dis_start {
            bar.inc(1);
        }
        bar.set_message(format!("N_dis = {n}"));
    });
    bar.finish_and_clear();
    let (outcome, singular) = planned.map_err(|e| match unreachable_in_plan(&scenario, &e) {
        Some(c) => anyhow::Error::new(c),
        None => anyhow::anyhow!("{}: {e}", args.scenario.display()),
    })?;
    let not_written = |e: &dyn std::fmt::Display| {
        anyhow::anyhow!("{}: {e}; the plan is not written", args.scenario.display())
    };
    let violations = &outcome.plan.verification.violations;
    if !violations.is_empty() && !args.allow_violations {
        if !args.quiet || args.json {
            let SealedPlan { file, .. } =
                sealed_plan(&outcome, &scenario, &robot, &scenario_id, &robot_id, singular.as_ref())
                    .map_err(|e| not_written(&e))?;
            summary::print(out, args, &scenario, &outcome, &file, &[], args.json)?;
        }
        let list: Vec<String> = violations.iter().map(|v| format!("  {v}")).collect();
        bail!(
            "{}: the plan at N_dis = {} misses {} tolerance(s) or limit(s), so {} is not written \
             (--allow-violations writes it anyway):\n{}",
            args.scenario.display(),
            outcome.plan.n_dis,
            violations.len(),
            args.output.display(),
            list.join("\n")
        );
    }
    // One seal, its text written to the file as it is rendered; the file is in place only
    // once all of it is on disk (a value that is not finite is found before anything is
    // written, and the temporary file is removed).
    let mut target = AtomicFile::create(&args.output)?;
    let file = write_sealed_plan(
        &outcome,
        &scenario,
        &robot,
        &scenario_id,
        &robot_id,
        singular.as_ref(),
        &mut target,
    )
    .map_err(|e| match e {
        SealError::Io(e) => anyhow::Error::new(target.error(&e)),
        e @ SealError::NotFinite(_) => not_written(&e),
    })?;
    target.commit()?;
    let mut written = vec![args.output.clone()];
    if let Some(path) = &args.dump_graph {
        write_graph_dump(path, &outcome.plan, &scenario.motion)?;
        written.push(path.clone());
    }
    if let Some(dir) = &args.csv {
        let plan = &outcome.plan;
        written.extend(write_csv(dir, &file, &plan.optimal().trajectory, &plan.baseline_sl.trajectory)?);
    }
    if let Some(dir) = &args.figures {
        written.extend(write_figures(dir, &outcome, &scenario.tolerances)?);
        if let Some(s) = &singular {
            written.push(coupled_figure(dir, &outcome, s)?);
        }
    }
    if !args.quiet || args.json {
        summary::print(out, args, &scenario, &outcome, &file, &written, args.json)?;
    }
    // The process ends right after this: the plan's allocations go back with its memory,
    // without a free each (≈ 0.6 ms of a 25 ms run, BENCHMARKS.md).
    std::mem::forget((outcome, file));
    Ok(())
}

/// The coupled-wrist figure, its alternatives named as the singular planner named them.
fn coupled_figure(dir: &Path, outcome: &PlanOutcome, s: &SingularSummary) -> anyhow::Result<PathBuf> {
    let sign = match s.combination {
        WristCombination::Sum => 1.0,
        WristCombination::Difference => -1.0,
    };
    Ok(write_coupled_wrist_figure(dir, outcome, sign, &s.alternatives, &s.stretches_s)?)
}
