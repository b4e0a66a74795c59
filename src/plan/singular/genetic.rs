//! Method 3 (Table 3), a real-coded genetic algorithm (the paper: population 300, 800
//! generations). Genome: the split fraction σ = q̇4 / Q̇ at `control_points` evenly spaced
//! times, linearly interpolated to the samples. Fitness: the same F_D as every method plus
//! `penalty_j` per unit of relative limit excess (speed, acceleration, and the range gap
//! when no start split fits). Tournament selection, blend crossover (BLX-α), Gaussian
//! mutation, elitism. Seeded ChaCha8: the same seed gives the same run.
//!
//! The fitness is the hot part (population × generations evaluations of the same cost
//! structure the DP uses): [`GaFitness`] precomputes everything but the genome and
//! scores eight genomes per pass ([`super::ga_fitness`]), and the population is scored on
//! every core while it is being bred. The seeded RNG stays on one thread, which draws each
//! generation's numbers ahead of the breeding (`breed.rs`): the run is the same on
//! any machine and for any thread count, bit for bit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::breed::{Draws, genome_copy};
use super::decouple::FdModel;
pub use super::ga_fitness::GaFitness;
use super::ga_fitness::{LANES, LaneScratch};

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

/// Genomes scored per job: small enough that the workers start while the breeding thread
/// is still breeding the rest of the generation, large enough that the queue is no cost,
/// and a multiple of [`LANES`], so that only a generation's last block has a part pass.
const BLOCK: usize = 4 * LANES;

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
    /// Buffers of [`GaFitness::eval_many`].
    scratch: LaneScratch,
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
            let mut f = Vec::with_capacity(genomes.len());
            self.table.eval_many(&genomes, &mut self.scratch, u, &mut f);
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
        let n = blocks.iter().flatten().map(|(g, _)| g.len()).sum();
        let (mut pop, mut fit) = (Vec::with_capacity(n), Vec::with_capacity(n));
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

/// Generations of draws the drawing thread may be ahead of the breeding.
const DRAWN_AHEAD: usize = 2;

/// Runs the GA with its fitness evaluated on `threads` threads. The population is drawn
/// from the one seeded RNG first; then, with more than one thread, a thread of its own
/// draws each generation's selection, crossover and mutation numbers (`breed::Draws`) in the
/// order one breeding loop would, ahead of the breeding, which only applies them; the
/// (pure) fitness evaluations are spread over the threads. So the run is the same for any
/// count, and the same as one loop that draws, breeds and scores in turn.
pub fn genetic_threaded(model: &FdModel, s: &GaSettings, threads: usize) -> GaResult {
    let table = GaFitness::new(model, s);
    let (jobs, queue) = crossbeam_channel::unbounded::<Job>();
    let (scored, results) = crossbeam_channel::unbounded::<Scored>();
    let (lo, hi) = s.sigma_range;
    let genes = s.control_points.max(2);
    let pop_n = s.population.max(2);
    let children = pop_n - s.elite.min(pop_n);
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let first: Vec<Vec<f64>> =
        (0..pop_n).map(|_| (0..genes).map(|_| rng.random_range(lo..=hi)).collect()).collect();
    std::thread::scope(|scope| {
        for _ in 1..threads.max(1) {
            let (queue, scored, table) = (queue.clone(), scored.clone(), &table);
            scope.spawn(move || {
                let mut u = vec![0.0; table.n_samples()];
                let mut scratch = LaneScratch::default();
                // Ends when the breeding thread drops the queue's sender.
                for (b, genomes) in queue {
                    // A panic in the fitness (a bug) goes to the breeding thread, which would
                    // otherwise wait for this block for ever while other workers live on.
                    let f = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        let mut f = Vec::with_capacity(genomes.len());
                        table.eval_many(&genomes, &mut scratch, &mut u, &mut f);
                        f
                    }));
                    if scored.send((b, genomes, f)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(scored);
        let scorer = Scorer {
            table: &table,
            jobs,
            queue,
            results,
            sent: 0,
            pending: Vec::with_capacity(BLOCK),
            scratch: LaneScratch::default(),
        };
        if threads <= 1 {
            return run(model, s, scorer, first, || Draws::draw(&mut rng, s, pop_n, genes, children));
        }
        let (drawn, draws) = crossbeam_channel::bounded(DRAWN_AHEAD);
        scope.spawn(move || {
            for _ in 0..s.generations {
                // The breeding thread has stopped (a panic) when nobody receives.
                if drawn.send(Draws::draw(&mut rng, s, pop_n, genes, children)).is_err() {
                    return;
                }
            }
        });
        // The drawing thread sends every generation unless it panicked; the scope then
        // passes its panic on.
        run(model, s, scorer, first, || {
            draws.recv().unwrap_or_else(|_| std::panic::panic_any("GA draw thread stopped"))
        })
    })
}

/// The generations: the elite and the children of `next_draws()`'s draws, scored.
fn run(
    model: &FdModel,
    s: &GaSettings,
    mut scorer: Scorer<'_>,
    first: Vec<Vec<f64>>,
    mut next_draws: impl FnMut() -> Draws,
) -> GaResult {
    let pop_n = first.len();
    let mut u = vec![0.0; model.n_samples()];
    for genome in first {
        scorer.push(genome);
    }
    let (mut pop, mut fit) = scorer.finish(&mut u);
    let mut convergence = Vec::with_capacity(s.generations);
    // Sorted anew each generation from the last one's order (the stable sort keeps ties
    // in that order, as it always has).
    let mut order: Vec<usize> = (0..pop_n).collect();
    // The genome buffers of the generation before the current one, for its children.
    let mut spare: Vec<Vec<f64>> = Vec::with_capacity(pop_n);
    for _ in 0..s.generations {
        order.sort_by(|&a, &b| fit[a].total_cmp(&fit[b]));
        for &i in order.iter().take(s.elite.min(pop_n)) {
            scorer.push(genome_copy(&pop[i], &mut spare));
        }
        let draws = next_draws();
        debug_assert_eq!(draws.children(), pop_n - s.elite.min(pop_n));
        draws.breed(s, &pop, &fit, &mut spare, |child| scorer.push(child));
        let (next, next_fit) = scorer.finish(&mut u);
        spare.extend(std::mem::replace(&mut pop, next));
        fit = next_fit;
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
    use rand::Rng;

    use super::*;
    use crate::plan::singular::ga_fitness::tests::example2;

    /// The GA as one loop that draws while it breeds and scores each genome straight from
    /// the model (the code before the draws were split off and the fitness precomputed):
    /// the reference the run must equal.
    fn reference_run(model: &FdModel, s: &GaSettings) -> GaResult {
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let (lo, hi) = s.sigma_range;
        let m = s.control_points.max(2);
        let pop_n = s.population.max(2);
        let mut u = vec![0.0; model.n_samples()];
        let mut score = |pop: &[Vec<f64>]| -> Vec<f64> {
            pop.iter().map(|g| fitness_direct(model, s, g, &mut u).0).collect()
        };
        let mut pop: Vec<Vec<f64>> =
            (0..pop_n).map(|_| (0..m).map(|_| rng.random_range(lo..=hi)).collect()).collect();
        let mut fit = score(&pop);
        let mut convergence = Vec::with_capacity(s.generations);
        let sd = s.mutation_sd * (hi - lo);
        let mut order: Vec<usize> = (0..pop_n).collect();
        for _ in 0..s.generations {
            order.sort_by(|&a, &b| fit[a].total_cmp(&fit[b]));
            let elite = s.elite.min(pop_n);
            let mut next: Vec<Vec<f64>> = order.iter().take(elite).map(|&i| pop[i].clone()).collect();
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
                next.push(child);
                bred += 1;
            }
            fit = score(&next);
            pop = next;
            convergence.push(fit.iter().copied().fold(f64::INFINITY, f64::min));
        }
        let best = (0..pop_n).min_by(|&a, &b| fit[a].total_cmp(&fit[b])).unwrap_or(0);
        let genome = pop[best].clone();
        let mut u = vec![0.0; model.n_samples()];
        let (_, excess) = fitness_direct(model, s, &genome, &mut u);
        let energy_j = model.energy_j(&u);
        GaResult { convergence, genome, u_rad_s: u, energy_j, excess }
    }

    #[test]
    fn the_run_is_that_of_one_loop_drawing_breeding_and_scoring_in_turn() {
        let model = example2();
        for s in [
            GaSettings { population: 60, generations: 40, ..GaSettings::default() },
            // Odd sizes: a part block, a part lane pass, a larger tournament, no elite.
            GaSettings { population: 37, generations: 25, tournament: 4, elite: 0, ..GaSettings::default() },
            GaSettings { population: 120, generations: 60, mutation: 0.4, seed: 5, ..GaSettings::default() },
        ] {
            let reference = reference_run(&model, &s);
            for threads in [1, 2, 3] {
                assert_eq!(genetic_threaded(&model, &s, threads), reference, "{threads} threads, {s:?}");
            }
        }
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
