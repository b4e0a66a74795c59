//! criterion benches of the singular decoupling on the paper's Example 2 (Table 3): the
//! coupled search, method 1 (the DP at every grid of the convergence curve, 11 … 161
//! levels, as `orbitrig singular` runs it, and at the finest grid alone), the linear λ
//! sweep, the GA (population 300, 800 generations), and Example 3's whole mixed plan.
//! Single-threaded except the GA's default run (its fitness on every core).
//!
//! `cargo bench --bench singular`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use orbitrig::config::robot::load_robot;
use orbitrig::config::scenario::load_scenario;
use orbitrig::model::dynamics::Dynamics;
use orbitrig::plan::singular::ga_fitness::{LANES, LaneScratch};
use orbitrig::plan::singular::genetic::{GaFitness, fitness_direct, genetic_threaded};
use orbitrig::plan::singular::mixed::plan_mixed;
use orbitrig::plan::singular::{
    FdModel, SingularSettings, SplitGrid, coupled_layers, coupled_path, dp_optimum, genetic, global_optimum,
    linear_sweep,
};

fn singular(c: &mut Criterion) {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/scenarios"));
    let s = load_scenario(&dir.join("example2.toml")).unwrap();
    let r = load_robot(&s.robot_file).unwrap();
    let d = Dynamics::new(&r);
    let st = SingularSettings::default();
    let n = s.planner.n_dis_start;
    let times: Vec<f64> = (0..n).map(|k| s.t_p_s * k as f64 / (n - 1) as f64).collect();
    let build = || {
        let layers = coupled_layers(&r, &d, &s.motion, &times).unwrap();
        FdModel::new(&r, &d, coupled_path(&r, &layers).unwrap(), st.nominal_split).unwrap()
    };
    let model = build();
    let finest = *st.dp_levels.last().unwrap();

    let mut g = c.benchmark_group("example2");
    g.bench_function("coupled_search_and_fd_model", |b| b.iter(build));
    g.bench_function("method1_global_convergence_curve", |b| {
        b.iter(|| global_optimum(black_box(&model), st.sigma_range, &st.dp_levels).unwrap())
    });
    g.bench_function("method1_dp_finest_grid", |b| {
        let grid = SplitGrid { sigma_min: st.sigma_range.0, sigma_max: st.sigma_range.1, levels: finest };
        b.iter(|| dp_optimum(black_box(&model), grid).unwrap())
    });
    g.bench_function("method2_linear_sweep", |b| {
        b.iter(|| linear_sweep(black_box(&model), st.lambda_cap, st.lambda_step).unwrap())
    });
    // The GA's fitness of one genome: straight from the model (as before issue 15) and by the
    // precomputed table the GA uses (bit-identical results, see the unit tests).
    let genome: Vec<f64> = (0..st.ga.control_points).map(|i| 0.3 + 0.02 * i as f64).collect();
    let mut u = vec![0.0; model.n_samples()];
    g.bench_function("method3_ga_fitness_direct", |b| {
        b.iter(|| fitness_direct(black_box(&model), &st.ga, black_box(&genome), &mut u))
    });
    let table = GaFitness::new(&model, &st.ga);
    g.bench_function("method3_ga_fitness_precomputed", |b| b.iter(|| table.eval(black_box(&genome), &mut u)));
    // A block of the GA's size (BLOCK = 4 × LANES genomes, as a generation is scored), one
    // genome at a time and LANES per pass (same bits, see the unit tests); criterion's
    // time is per block, so divide by its length for a genome.
    let block: Vec<Vec<f64>> = (0..4 * LANES)
        .map(|k| {
            (0..st.ga.control_points).map(|i| 0.1 + 0.9 * ((k * 7 + i * 3) % 11) as f64 / 11.0).collect()
        })
        .collect();
    g.bench_function("method3_ga_fitness_block_one_at_a_time", |b| {
        b.iter(|| black_box(&block).iter().map(|x| table.eval(x, &mut u).0).sum::<f64>())
    });
    let (mut scratch, mut out) = (LaneScratch::default(), Vec::new());
    g.bench_function("method3_ga_fitness_block_lanes", |b| {
        b.iter(|| table.eval_many(black_box(&block), &mut scratch, &mut u, &mut out))
    });
    g.sample_size(10);
    g.bench_function("method3_ga_300x800", |b| b.iter(|| genetic(black_box(&model), &st.ga)));
    g.bench_function("method3_ga_300x800_one_thread", |b| {
        b.iter(|| genetic_threaded(black_box(&model), &st.ga, 1))
    });
    g.finish();

    let s3 = load_scenario(&dir.join("example3.toml")).unwrap();
    let mut g = c.benchmark_group("example3");
    g.sample_size(20);
    g.bench_function("plan_mixed", |b| b.iter(|| plan_mixed(&r, black_box(&s3), &st).unwrap()));
    g.finish();
}

criterion_group!(benches, singular);
criterion_main!(benches);
