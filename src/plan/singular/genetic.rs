//! Method 3 (Table 3), a real-coded genetic algorithm (the paper: population 300, 800
//! generations). Genome: the split fraction σ = q̇4 / Q̇ at `control_points` evenly spaced
//! times, linearly interpolated to the samples. Fitness: the same F_D as every method plus
//! `penalty_j` per unit of relative limit excess (speed, acceleration, and the range gap
//! when no start split fits). Tournament selection, blend crossover (BLX-α), Gaussian
//! mutation, elitism. Seeded ChaCha8: the same seed gives the same run.
//!
//! The fitness is the hot part (population × generations evaluations of the same cost
//! structure the DP uses): [`GaFitness`] precomputes everything but the genome and
//! scores a genome in one pass, and the population is scored on every core, while it is
//! being bred, with the RNG kept on one thread, so the run is the same on any machine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::decouple::FdModel;

/// GA settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaSettings {
    /// Population size.
    pub population: usize,
    /// Generations.
    pub generations: usize,
    /// Genes (control points of σ).
    pub control_points: usize,
    /// Bounds of σ.
    pub sigma_range: (f64, f64),
    /// RNG seed.
    pub seed: u64,
    /// Tournament size.
    pub tournament: usize,
    /// Crossover probability.
    pub crossover: f64,
    /// BLX-α.
    pub blend_alpha: f64,
    /// Mutation probability per gene.
    pub mutation: f64,
    /// Mutation standard deviation as a fraction of the σ range.
    pub mutation_sd: f64,
    /// Elite individuals copied unchanged.
    pub elite: usize,
    /// Penalty per unit of relative limit excess (J).
    pub penalty_j: f64,
}

impl Default for GaSettings {
    /// The paper's population and generations; every other value is ours.
    fn default() -> Self {
        Self {
            population: 300,
            generations: 800,
            control_points: 16,
            sigma_range: (-0.5, 1.5),
            seed: 2021,
            tournament: 3,
            crossover: 0.9,
            blend_alpha: 0.3,
            mutation: 0.1,
            mutation_sd: 0.02,
            elite: 2,
            penalty_j: 1.0e3,
        }
    }
}

/// The GA's result.
#[derive(Debug, Clone, PartialEq)]
pub struct GaResult {
    /// Best fitness after each generation (Fig. 18a) (J).
    pub convergence: Vec<f64>,
    /// The best genome (σ at the control points).
    pub genome: Vec<f64>,
    /// Its q4 speeds (rad/s).
    pub u_rad_s: Vec<f64>,
    /// Its F_D (J).
    pub energy_j: f64,
    /// Its limit excess (0: feasible).
    pub excess: f64,
}

/// q̇4 at the samples of a genome.
pub fn expand(model: &FdModel, genome: &[f64], out: &mut [f64]) {
    let st = &model.stretch;
    let (t0, t1) = (st.t_s[0], st.t_s[st.len() - 1]);
    let m = genome.len();
    for (k, o) in out.iter_mut().enumerate() {
        let x = (st.t_s[k] - t0) / (t1 - t0) * (m - 1) as f64;
        let i = (x.floor() as usize).min(m - 2);
        let f = x - i as f64;
        *o = (genome[i] * (1.0 - f) + genome[i + 1] * f) * st.qd_comb_rad_s[k];
    }
}

/// The fitness of a genome straight from the model: F_D + `penalty_j` × (relative limit
/// excess + range gap). The reference [`GaFitness`] must match bit for bit.
pub fn fitness_direct(model: &FdModel, s: &GaSettings, genome: &[f64], u: &mut [f64]) -> (f64, f64) {
    expand(model, genome, u);
    let mut excess = model.limit_excess(u);
    let (lo, hi) = model.start_interval(u);
    if lo > hi {
        excess += lo - hi;
    }
    (model.energy_j(u) + s.penalty_j * excess, excess)
}

/// One interval's constants, in the order the fitness pass reads them.
#[derive(Debug, Clone, Copy)]
struct IntervalTerms {
    dt_s: f64,
    /// 0.5 · Δt, the factor the q4 excursion's trapezoid multiplies first.
    half_dt_s: f64,
    qd_comb_mid_rad_s: f64,
    qdd_comb_rad_s2: f64,
    a4: f64,
    b4: f64,
    c4: f64,
    a6: f64,
    b6: f64,
    c6: f64,
}

/// The GA's fitness with everything that does not depend on the genome computed once: per
/// sample the genes it interpolates and their weights, per interval the affine torque
/// model and the limits. One pass per genome, no allocation, and the same arithmetic in
/// the same order as [`fitness_direct`] (so the same bits); a limit division is skipped
/// only where its term is exactly 0 (|x| ≤ limit gives |x|/limit − 1 ≤ 0).
#[derive(Debug, Clone)]
pub struct GaFitness {
    /// Per sample: first gene index, its weight 1 − f, the next one's weight f, Q̇_k, Q_k.
    samples: Vec<(usize, f64, f64, f64, f64)>,
    intervals: Vec<IntervalTerms>,
    sign: f64,
    qd_max: [f64; 2],
    qdd_max: [f64; 2],
    q_range: [[f64; 2]; 2],
    penalty_j: f64,
}

impl GaFitness {
    /// The table for `model` and genomes of `control_points` genes.
    pub fn new(model: &FdModel, s: &GaSettings) -> Self {
        let st = &model.stretch;
        let (t0, t1) = (st.t_s[0], st.t_s[st.len() - 1]);
        let m = s.control_points.max(2);
        let samples = (0..st.len())
            .map(|k| {
                // As `expand`.
                let x = (st.t_s[k] - t0) / (t1 - t0) * (m - 1) as f64;
                let i = (x.floor() as usize).min(m - 2);
                let f = x - i as f64;
                (i, 1.0 - f, f, st.qd_comb_rad_s[k], st.q_comb_rad[k])
            })
            .collect();
        let intervals = model
            .intervals
            .iter()
            .map(|iv| IntervalTerms {
                dt_s: iv.dt_s,
                half_dt_s: 0.5 * iv.dt_s,
                qd_comb_mid_rad_s: iv.qd_comb_mid_rad_s,
                qdd_comb_rad_s2: iv.qdd_comb_rad_s2,
                a4: iv.a[0],
                b4: iv.b[0],
                c4: iv.c[0],
                a6: iv.a[1],
                b6: iv.b[1],
                c6: iv.c[1],
            })
            .collect();
        Self {
            samples,
            intervals,
            sign: st.sign(),
            qd_max: model.limits.qd_rad_s,
            qdd_max: model.limits.qdd_rad_s2,
            q_range: model.limits.q_rad,
            penalty_j: s.penalty_j,
        }
    }

    /// Number of samples (the length of `u`).
    pub fn n_samples(&self) -> usize {
        self.samples.len()
    }

    /// (fitness, excess) of `genome`; `u` (one entry per sample) receives its q̇4 profile.
    pub fn eval(&self, genome: &[f64], u: &mut [f64]) -> (f64, f64) {
        /// (|x|/l − 1)⁺, the division only when it can be positive.
        #[inline(always)]
        fn over(x: f64, l: f64) -> f64 {
            let ax = x.abs();
            if ax <= l { 0.0 } else { (ax / l - 1.0).max(0.0) }
        }
        let n = self.samples.len();
        let u = &mut u[..n];
        let (qd4, qd6_max) = (self.qd_max[0], self.qd_max[1]);
        // q̇4 at a sample (as `expand`) and its speed excess (as `speed_excess`).
        let speed = |&(i, w0, w1, qd, _): &(usize, f64, f64, f64, f64)| {
            let uk = (genome[i] * w0 + genome[i + 1] * w1) * qd;
            (uk, over(uk, qd4) + over(qd - uk, qd6_max))
        };
        // Per interval: acceleration excess, F_D, and the q4 excursion for the ranges (as
        // `acceleration_excess`, `interval_energy_j` and `start_interval`). The range
        // bounds are a max and a min of exactly computed terms, which no order changes;
        // the q6 bound base − q6_hi is base + (−q6_hi) exactly, so one form serves both
        // signs; a comparison stands in for `f64::max` (no term is NaN for finite genes,
        // and a NaN term is skipped by both).
        let s = self.sign;
        let [[q4_lo, q4_hi], [q6_lo, q6_hi]] = self.q_range;
        let (lo_off, hi_off) = if s > 0.0 { (-q6_hi, -q6_lo) } else { (q6_lo, q6_hi) };
        let (qdd4, qdd6) = (self.qdd_max[0], self.qdd_max[1]);
        let (mut a_excess, mut energy, mut d) = (0.0, 0.0, 0.0);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut bound = |q: f64, d: f64| {
            let base = q - d;
            let (l1, h1, l2, h2) = (q4_lo - d, q4_hi - d, base + lo_off, base + hi_off);
            lo = if l1 > lo { l1 } else { lo };
            lo = if l2 > lo { l2 } else { lo };
            hi = if h1 < hi { h1 } else { hi };
            hi = if h2 < hi { h2 } else { hi };
        };
        // One pass: sample k and then the interval that ends at it. Every sum still adds
        // its terms in sample (interval) order, so the bits are those of the two loops of
        // `fitness_direct`.
        let (u0, mut v_excess) = speed(&self.samples[0]);
        u[0] = u0;
        bound(self.samples[0].4, 0.0);
        let mut prev = u0;
        for ((uk, sample), m) in u[1..].iter_mut().zip(&self.samples[1..]).zip(&self.intervals) {
            let (u1, v) = speed(sample);
            *uk = u1;
            v_excess += v;
            let x = (u1 - prev) / m.dt_s;
            a_excess += over(x, qdd4) + over(m.qdd_comb_rad_s2 - x, qdd6);
            let um = 0.5 * (prev + u1);
            let qd6 = s * (m.qd_comb_mid_rad_s - um);
            let t4 = m.a4 * x + m.b4 * um + m.c4;
            let t6 = m.a6 * x + m.b6 * um + m.c6;
            energy += m.dt_s * ((t4 * um).abs() + (t6 * qd6).abs());
            d += m.half_dt_s * (prev + u1);
            bound(sample.4, d);
            prev = u1;
        }
        let mut excess = v_excess + a_excess;
        if lo > hi {
            excess += lo - hi;
        }
        (energy + self.penalty_j * excess, excess)
    }
}

/// Genomes scored per job: small enough that the workers start while the breeding thread
/// is still breeding the rest of the generation, large enough that the queue is no cost.
const BLOCK: usize = 20;

/// A block of genomes to score: its index in the generation and the genomes.
type Job = (usize, Vec<Vec<f64>>);

/// A scored block: its index, the genomes and their fitness (or the worker's panic).
type Scored = (usize, Vec<Vec<f64>>, std::thread::Result<Vec<f64>>);

/// Genomes and their fitness, in order.
type Generation = (Vec<Vec<f64>>, Vec<f64>);

/// The fitness evaluation of one generation, overlapped with its breeding: each block of
/// [`BLOCK`] bred genomes goes into one queue at once; the workers and, when it has bred
/// the whole generation, the breeding thread take blocks from it, and the scores go back
/// to their block's place. Every score is the same pure function of its genome, so the
/// generation is the same whoever scores what.
struct Scorer<'a> {
    table: &'a GaFitness,
    jobs: crossbeam_channel::Sender<Job>,
    queue: crossbeam_channel::Receiver<Job>,
    results: crossbeam_channel::Receiver<Scored>,
    /// Blocks sent this generation.
    sent: usize,
    /// Genomes bred but not yet sent.
    pending: Vec<Vec<f64>>,
}

impl Scorer<'_> {
    /// Adds a bred genome; a full block goes to the queue.
    fn push(&mut self, genome: Vec<f64>) {
        self.pending.push(genome);
        if self.pending.len() == BLOCK {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let block = std::mem::replace(&mut self.pending, Vec::with_capacity(BLOCK));
        // The queue's receiver lives in `self`, so sending cannot fail.
        let _ = self.jobs.send((self.sent, block));
        self.sent += 1;
    }

    /// The generation bred so far with its fitness, in breeding order: scores what is left
    /// in the queue here, then waits for the workers' blocks.
    fn finish(&mut self, u: &mut [f64]) -> Generation {
        self.flush();
        let mut blocks: Vec<Option<Generation>> = (0..self.sent).map(|_| None).collect();
        let mut done = 0;
        while let Ok((b, genomes)) = self.queue.try_recv() {
            let f = genomes.iter().map(|g| self.table.eval(g, u).0).collect();
            blocks[b] = Some((genomes, f));
            done += 1;
        }
        while done < self.sent {
            match self.results.recv() {
                Ok((b, genomes, Ok(f))) => blocks[b] = Some((genomes, f)),
                Ok((_, _, Err(panic))) => std::panic::resume_unwind(panic),
                Err(_) => std::panic::panic_any("GA fitness worker stopped"),
            }
            done += 1;
        }
        self.sent = 0;
        let (mut pop, mut fit) = (Vec::new(), Vec::new());
        for (genomes, f) in blocks.into_iter().flatten() {
            pop.extend(genomes);
            fit.extend(f);
        }
        (pop, fit)
    }
}

/// Runs the GA on the machine's cores; the same result for any thread count.
pub fn genetic(model: &FdModel, s: &GaSettings) -> GaResult {
    genetic_threaded(model, s, crate::plan::par::default_threads())
}

/// Runs the GA with its fitness evaluated on `threads` threads. Selection, crossover and
/// mutation draw from the one seeded RNG on the calling thread in the same order as ever;
/// only the (pure) fitness evaluations are spread, so the run is the same for any count.
pub fn genetic_threaded(model: &FdModel, s: &GaSettings, threads: usize) -> GaResult {
    let table = GaFitness::new(model, s);
    let (jobs, queue) = crossbeam_channel::unbounded::<Job>();
    let (scored, results) = crossbeam_channel::unbounded::<Scored>();
    std::thread::scope(|scope| {
        for _ in 1..threads.max(1) {
            let (queue, scored, table) = (queue.clone(), scored.clone(), &table);
            scope.spawn(move || {
                let mut u = vec![0.0; table.n_samples()];
                // Ends when the breeding thread drops the queue's sender.
                for (b, genomes) in queue {
                    // A panic in the fitness (a bug) goes to the breeding thread, which would
                    // otherwise wait for this block for ever while other workers live on.
                    let f = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        genomes.iter().map(|g| table.eval(g, &mut u).0).collect::<Vec<f64>>()
                    }));
                    if scored.send((b, genomes, f)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(scored);
        let scorer =
            Scorer { table: &table, jobs, queue, results, sent: 0, pending: Vec::with_capacity(BLOCK) };
        run(model, s, scorer)
    })
}

fn run(model: &FdModel, s: &GaSettings, mut scorer: Scorer<'_>) -> GaResult {
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let (lo, hi) = s.sigma_range;
    let m = s.control_points.max(2);
    let pop_n = s.population.max(2);
    let mut u = vec![0.0; model.n_samples()];
    for _ in 0..pop_n {
        scorer.push((0..m).map(|_| rng.random_range(lo..=hi)).collect());
    }
    let (mut pop, mut fit) = scorer.finish(&mut u);
    let mut convergence = Vec::with_capacity(s.generations);
    let sd = s.mutation_sd * (hi - lo);
    let mut order: Vec<usize> = (0..pop_n).collect();
    for _ in 0..s.generations {
        order.sort_by(|&a, &b| fit[a].total_cmp(&fit[b]));
        let elite = s.elite.min(pop_n);
        for &i in order.iter().take(elite) {
            scorer.push(pop[i].clone());
        }
        let mut bred = elite;
        let pick = |rng: &mut ChaCha8Rng| {
            (0..s.tournament.max(1))
                .map(|_| rng.random_range(0..pop_n))
                .min_by(|&a, &b| fit[a].total_cmp(&fit[b]))
                .unwrap_or(0)
        };
        while bred < pop_n {
            let (a, b) = (pick(&mut rng), pick(&mut rng));
            let mut child = pop[a].clone();
            if rng.random::<f64>() < s.crossover {
                for (g, (x, y)) in child.iter_mut().zip(pop[a].iter().zip(&pop[b])) {
                    let (c_lo, c_hi) = (x.min(*y), x.max(*y));
                    let span = (c_hi - c_lo) * s.blend_alpha;
                    *g = rng.random_range((c_lo - span)..=(c_hi + span));
                }
            }
            for g in &mut child {
                if rng.random::<f64>() < s.mutation {
                    // Box–Muller normal deviate.
                    let (r1, r2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                    *g += sd * (-2.0 * r1.ln()).sqrt() * (std::f64::consts::TAU * r2).cos();
                }
                *g = g.clamp(lo, hi);
            }
            scorer.push(child);
            bred += 1;
        }
        (pop, fit) = scorer.finish(&mut u);
        convergence.push(fit.iter().copied().fold(f64::INFINITY, f64::min));
    }
    let best = (0..pop_n).min_by(|&a, &b| fit[a].total_cmp(&fit[b])).unwrap_or(0);
    let genome = pop[best].clone();
    let (_, excess) = fitness_direct(model, s, &genome, &mut u);
    let energy_j = model.energy_j(&u);
    GaResult { convergence, genome, u_rad_s: u, energy_j, excess }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::robot::load_robot;
    use crate::config::scenario::load_scenario;
    use crate::model::dynamics::Dynamics;
    use crate::plan::singular::{coupled_layers, coupled_path};

    /// Example 2's decoupling model at N_d0 samples.
    fn example2() -> FdModel {
        let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/scenarios"));
        let s = load_scenario(&dir.join("example2.toml")).unwrap();
        let r = load_robot(&s.robot_file).unwrap();
        let d = Dynamics::new(&r);
        let n = s.planner.n_dis_start;
        let times: Vec<f64> = (0..n).map(|k| s.t_p_s * k as f64 / (n - 1) as f64).collect();
        let layers = coupled_layers(&r, &d, &s.motion, &times).unwrap();
        FdModel::new(&r, &d, coupled_path(&r, &layers).unwrap(), 0.5).unwrap()
    }

    #[test]
    fn precomputed_fitness_matches_the_model_bit_for_bit() {
        let model = example2();
        let s = GaSettings::default();
        let table = GaFitness::new(&model, &s);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut u1, mut u2) = (vec![0.0; model.n_samples()], vec![0.0; model.n_samples()]);
        let mut penalised = 0;
        // Inside the σ range and far outside it (limit and range penalties active).
        for spread in [0.0, 3.0, 20.0] {
            for _ in 0..300 {
                let genome: Vec<f64> = (0..s.control_points)
                    .map(|_| rng.random_range((s.sigma_range.0 - spread)..=(s.sigma_range.1 + spread)))
                    .collect();
                let (f1, e1) = fitness_direct(&model, &s, &genome, &mut u1);
                let (f2, e2) = table.eval(&genome, &mut u2);
                assert_eq!(f1.to_bits(), f2.to_bits(), "{genome:?}");
                assert_eq!(e1.to_bits(), e2.to_bits());
                assert_eq!(u1, u2);
                penalised += usize::from(e1 > 0.0);
            }
        }
        assert!(penalised > 100, "the penalty path must be exercised ({penalised})");
    }

    #[test]
    fn the_run_is_the_same_for_any_thread_count() {
        let model = example2();
        let s = GaSettings { population: 60, generations: 40, ..GaSettings::default() };
        let one = genetic_threaded(&model, &s, 1);
        for threads in [2, 3, 5] {
            assert_eq!(genetic_threaded(&model, &s, threads), one, "{threads} threads");
        }
        // The best fitness never gets worse (elitism) and the result is its genome's F_D.
        assert!(one.convergence.windows(2).all(|w| w[1] <= w[0]));
        let mut u = vec![0.0; model.n_samples()];
        let (f, excess) = fitness_direct(&model, &s, &one.genome, &mut u);
        assert_eq!(f.to_bits(), one.convergence.last().unwrap().to_bits());
        assert_eq!(excess, one.excess);
        assert_eq!(model.energy_j(&u), one.energy_j);
    }
}
