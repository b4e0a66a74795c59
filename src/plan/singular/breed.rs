//! The GA's breeding (method 3, Table 3): tournament selection, blend crossover (BLX-α) and
//! Gaussian mutation, split into the random draws and their use.
//!
//! How many numbers a generation draws from the seeded RNG, and which, depends on the RNG
//! alone: the tournament entrants, the crossover and mutation coin flips, the blend
//! fractions and the Gaussian steps are drawn whatever the parents' fitness and genes
//! (only where a blend fraction lands between two parents' genes depends on them, and that
//! is arithmetic done after the draw). So [`Draws::draw`] can draw a generation before the
//! previous one is scored, on a thread of its own, while [`Draws::breed`] later turns the
//! draws into the same children, bit for bit, as one loop that drew as it bred.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::genetic::GaSettings;

/// The random draws of one generation's bred children (the elite aside), in the order
/// the breeding loop draws them: per child the tournament entrants of both parents, the
/// crossover coin, m blend fractions if it is a crossover, then per gene the mutation coin
/// and, where it comes up, the two uniforms of a Box–Muller step.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Draws {
    /// Tournament entrants, 2 × tournament size per child (first parent's, then second's).
    picks: Vec<usize>,
    /// Per child: whether it is a crossover.
    crossover: Vec<bool>,
    /// The blend fractions in [0, 1) of the crossover children, one per gene.
    blend: Vec<f64>,
    /// (gene, step) of each mutation, children in order.
    mutations: Vec<(usize, f64)>,
    /// Per child, the end of its mutations in `mutations`.
    mutation_end: Vec<usize>,
}

impl Draws {
    /// The draws of `children` children of genomes with `genes` genes, from a population
    /// of `pop_n`.
    pub(super) fn draw(
        rng: &mut ChaCha8Rng,
        s: &GaSettings,
        pop_n: usize,
        genes: usize,
        children: usize,
    ) -> Self {
        let t = s.tournament.max(1);
        let sd = s.mutation_sd * (s.sigma_range.1 - s.sigma_range.0);
        let mut d = Self {
            picks: Vec::with_capacity(2 * t * children),
            crossover: Vec::with_capacity(children),
            blend: Vec::with_capacity(genes * children),
            mutations: Vec::new(),
            mutation_end: Vec::with_capacity(children),
        };
        for _ in 0..children {
            d.picks.extend((0..2 * t).map(|_| rng.random_range(0..pop_n)));
            let crossover = rng.random::<f64>() < s.crossover;
            d.crossover.push(crossover);
            if crossover {
                // One u64 each, as `random_range(low..=high)` draws: its value is
                // fraction · (high − low) + low with this very fraction (the range 0..=1
                // scales by exactly 1 and shifts by exactly 0), so `breed` gets the bits
                // the loop that drew with the parents' range got.
                d.blend.extend((0..genes).map(|_| rng.random_range(0.0..=1.0)));
            }
            for gene in 0..genes {
                if rng.random::<f64>() < s.mutation {
                    // Box–Muller normal deviate.
                    let (r1, r2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                    let step = sd * (-2.0 * r1.ln()).sqrt() * (std::f64::consts::TAU * r2).cos();
                    d.mutations.push((gene, step));
                }
            }
            d.mutation_end.push(d.mutations.len());
        }
        d
    }

    /// Number of children drawn for.
    pub(super) fn children(&self) -> usize {
        self.crossover.len()
    }

    /// The children of the generation `pop` with fitness `fit`, in order, each handed to
    /// `push`: the tournament winner is the first of the fittest entrants (as `min_by`),
    /// the crossover gene fraction · (high − low) + low over the parents' BLX-α range,
    /// every gene clamped to the σ range after its mutation. Each child is written into a
    /// genome buffer taken from `spare` (a dead generation's) while there is one.
    pub(super) fn breed(
        &self,
        s: &GaSettings,
        pop: &[Vec<f64>],
        fit: &[f64],
        spare: &mut Vec<Vec<f64>>,
        mut push: impl FnMut(Vec<f64>),
    ) {
        let t = s.tournament.max(1);
        let (lo, hi) = s.sigma_range;
        let winner = |entrants: &[usize]| {
            entrants.iter().copied().min_by(|&a, &b| fit[a].total_cmp(&fit[b])).unwrap_or(0)
        };
        let (mut blend, mut mutation) = (0, 0);
        for (k, entrants) in self.picks.chunks_exact(2 * t).enumerate() {
            let (a, b) = (winner(&entrants[..t]), winner(&entrants[t..]));
            let mut child = genome_copy(&pop[a], spare);
            if self.crossover[k] {
                for (g, (x, y)) in child.iter_mut().zip(pop[a].iter().zip(&pop[b])) {
                    let (c_lo, c_hi) = (x.min(*y), x.max(*y));
                    let span = (c_hi - c_lo) * s.blend_alpha;
                    let (low, high) = (c_lo - span, c_hi + span);
                    *g = self.blend[blend] * (high - low) + low;
                    blend += 1;
                }
            }
            // Each gene's mutation and clamp touch that gene alone, so mutating every gene
            // first and clamping them all after gives the gene-by-gene loop's genome.
            for &(gene, step) in &self.mutations[mutation..self.mutation_end[k]] {
                child[gene] += step;
            }
            mutation = self.mutation_end[k];
            for g in &mut child {
                *g = g.clamp(lo, hi);
            }
            push(child);
        }
    }
}

/// A copy of `genome`, in a buffer from `spare` if it has one: the GA makes a genome per
/// child and generation (about 240 000 on example 2), and the buffers of the generation
/// before serve again instead of each being freed and allocated anew (on one shared heap,
/// `orbitrig plan`'s threads would queue for its lock at that rate).
pub(super) fn genome_copy(genome: &[f64], spare: &mut Vec<Vec<f64>>) -> Vec<f64> {
    match spare.pop() {
        Some(mut buf) => {
            buf.clear();
            buf.extend_from_slice(genome);
            buf
        }
        None => genome.to_vec(),
    }
}
