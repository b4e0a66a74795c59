//! Whole-process benchmark of `orbitrig plan` (issue 15): the wall and CPU time of
//! `orbitrig plan SCENARIO -o FILE --quiet` as a user runs it, best and median of `--runs`
//! runs, next to the same work in-process (plan + plan file + write, no process start).
//! `--baseline BIN` alternates runs of another `orbitrig` binary with ours, so a noisy
//! machine (other jobs, a host stealing a vCPU) hits both alike.
//!
//! `cargo bench --bench plan_process -- [--runs 20] [--scenario config/scenarios/example1.toml] [--baseline /tmp/orbitrig-old]`

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use orbitrig::config::plan_file::{AtomicFile, FileIdentity, write_sealed_plan};
use orbitrig::config::robot::load_robot;
use orbitrig::config::scenario::load_scenario;
use orbitrig::plan::Planner;
use orbitrig::plan::singular::plan_scenario;

/// Wall times of one binary's runs and the CPU time of all of them.
struct Stats {
    wall: Vec<Duration>,
    cpu: Duration,
}

impl Stats {
    fn new() -> Self {
        Self { wall: Vec::new(), cpu: Duration::ZERO }
    }

    fn line(&self, name: &str) -> String {
        let ms = |d: &Duration| d.as_secs_f64() * 1e3;
        let best_median = |v: &[Duration]| {
            let mut v: Vec<f64> = v.iter().map(ms).collect();
            v.sort_by(f64::total_cmp);
            (v.first().copied().unwrap_or(f64::NAN), v.get(v.len() / 2).copied().unwrap_or(f64::NAN))
        };
        let (wb, wm) = best_median(&self.wall);
        let n = self.wall.len().max(1);
        format!(
            "{name:<11} wall best {wb:7.2} ms, median {wm:7.2} ms; CPU (user + sys) mean {:6.2} ms ({n} runs)",
            ms(&self.cpu) / n as f64
        )
    }
}

/// One `orbitrig plan` run: (wall, CPU of the child).
fn run_process(bin: &Path, scenario: &Path, out: &Path) -> (Duration, Duration) {
    let t0 = Instant::now();
    let before = cpu_of_children();
    let st = Command::new(bin).arg("plan").arg(scenario).arg("-o").arg(out).arg("--quiet").status();
    let wall = t0.elapsed();
    let cpu = cpu_of_children().saturating_sub(before);
    assert!(st.is_ok_and(|s| s.success()), "{} plan {} failed", bin.display(), scenario.display());
    (wall, cpu)
}

/// User + system CPU time of the reaped children, from /proc/self/stat (cutime, cstime).
fn cpu_of_children() -> Duration {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    // cutime and cstime are fields 16 and 17 of the whole line; the first field after ')'
    // is field 3 (the state), so they are 13 and 14 here.
    let ticks: u64 = [13, 14].iter().filter_map(|&i| f.get(i)?.parse::<u64>().ok()).sum();
    // Clock ticks are 100 Hz on Linux (sysconf(_SC_CLK_TCK)): summed over all runs.
    Duration::from_millis(ticks * 10)
}

/// The stages of the in-process run, for the breakdown.
const STAGES: [&str; 4] = ["load", "plan", "plan file written", "fsync + rename"];

/// The same work in-process: load, plan (the N_dis search), plan file (written as it is
/// rendered), fsync + rename; the time of
/// each stage. `threads` overrides the planner's thread count.
fn in_process(scenario: &Path, out: &Path, threads: Option<usize>) -> [Duration; 4] {
    let t0 = Instant::now();
    let s = load_scenario(scenario).unwrap();
    let robot = load_robot(&s.robot_file).unwrap();
    let mut planner = Planner::new(&robot, &s.motion, s.t_p_s, s.tolerances, s.planner);
    if let Some(n) = threads {
        planner.threads = n;
    }
    let sid = FileIdentity::of(scenario, &std::fs::read(scenario).unwrap());
    let rid = FileIdentity::of(&s.robot_file, &std::fs::read(&s.robot_file).unwrap());
    let t1 = Instant::now();
    let (outcome, singular) = plan_scenario(&planner, None, &s.singular, |_| {}).unwrap();
    let t2 = Instant::now();
    // As `orbitrig plan`: one seal, its text streamed into the temporary file as it is
    // rendered, then fsync and rename.
    let mut target = AtomicFile::create(out).unwrap();
    write_sealed_plan(&outcome, &s, &robot, &sid, &rid, singular.as_ref(), &mut target).unwrap();
    let t3 = Instant::now();
    target.commit().unwrap();
    let t4 = Instant::now();
    [t1 - t0, t2 - t1, t3 - t2, t4 - t3]
}

/// Median of each stage over the runs, in ms.
fn stage_medians(runs: &[[Duration; 4]]) -> String {
    (0..STAGES.len())
        .map(|i| {
            let mut v: Vec<f64> = runs.iter().map(|r| r[i].as_secs_f64() * 1e3).collect();
            v.sort_by(f64::total_cmp);
            format!("{} {:.2}", STAGES[i], v.get(v.len() / 2).copied().unwrap_or(f64::NAN))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn main() {
    // As `orbitrig plan`, before any thread: one malloc arena (`rt::one_malloc_arena`).
    orbitrig::rt::one_malloc_arena();
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let runs: usize = value("--runs").and_then(|v| v.parse().ok()).unwrap_or(20);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario =
        value("--scenario").map_or_else(|| root.join("config/scenarios/example1.toml"), PathBuf::from);
    let ours = PathBuf::from(env!("CARGO_BIN_EXE_orbitrig"));
    let baseline = value("--baseline").map(PathBuf::from);
    let dir = std::env::temp_dir().join(format!("orbitrig-plan-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("plan.json");
    println!(
        "orbitrig plan {} -o {} --quiet: {runs} runs{}",
        scenario.display(),
        out.display(),
        baseline.as_ref().map_or(String::new(), |b| format!(", alternating with {}", b.display()))
    );
    // One warm-up of each (page cache, dynamic loader).
    run_process(&ours, &scenario, &out);
    if let Some(b) = &baseline {
        run_process(b, &scenario, &out);
    }
    let (mut mine, mut theirs, mut inproc) = (Stats::new(), Stats::new(), Stats::new());
    for _ in 0..runs {
        if let Some(b) = &baseline {
            let (w, c) = run_process(b, &scenario, &out);
            theirs.wall.push(w);
            theirs.cpu += c;
        }
        let (w, c) = run_process(&ours, &scenario, &out);
        mine.wall.push(w);
        mine.cpu += c;
    }
    let mut stages = Vec::with_capacity(runs);
    for _ in 0..runs {
        let st = in_process(&scenario, &out, None);
        inproc.wall.push(st.iter().sum());
        stages.push(st);
    }
    // The planner on one thread (the plan file's sections still use every core).
    let (mut single, mut single_stages) = (Stats::new(), Vec::with_capacity(runs));
    for _ in 0..runs {
        let st = in_process(&scenario, &out, Some(1));
        single.wall.push(st.iter().sum());
        single_stages.push(st);
    }
    if baseline.is_some() {
        println!("{}", theirs.line("baseline"));
    }
    println!("{}", mine.line("process"));
    let mut l = inproc.line("in-process");
    l.truncate(l.find("; CPU").unwrap_or(l.len()));
    println!("{l} (load + plan + plan file + write, one process)");
    println!("  stage medians (ms): {}", stage_medians(&stages));
    let mut l = single.line("1 thread");
    l.truncate(l.find("; CPU").unwrap_or(l.len()));
    println!("{l} (in-process, the planner on one thread)");
    println!("  stage medians (ms): {}", stage_medians(&single_stages));
    println!("(CPU: the children's cutime + cstime in 10 ms ticks, summed over the runs, per run)");
    let _ = std::fs::remove_dir_all(&dir);
}
