//! The GA's fitness (method 3, Table 3): F_D of Eq. 35 plus the penalty of the limit
//! excess, for a genome of split fractions σ at the control points. [`GaFitness`]
//! precomputes everything that does not depend on the genome; [`GaFitness::eval`] scores
//! one genome, [`GaFitness::eval_lanes`] several at once in one pass over the samples
//! (the GA's population × generations evaluations are its hot part).
//!
//! Every score is the same IEEE arithmetic in the same order as
//! [`super::genetic::fitness_direct`], so the bits are the same whichever way a genome is
//! scored: the GA's run (selection compares fitness values) cannot depend on it.

use super::decouple::FdModel;
use super::genetic::GaSettings;

/// (|x|/l − 1)⁺, the relative excess of a limit: the division only when it can be
/// positive (|x| ≤ l gives |x|/l − 1 ≤ 0).
#[inline(always)]
fn over(x: f64, l: f64) -> f64 {
    let ax = x.abs();
    if ax <= l { 0.0 } else { (ax / l - 1.0).max(0.0) }
}

/// Whether `over(a[j], la) + over(b[j], lb)` can be non-zero in some lane: the test
/// [`over`] makes, for every lane at once (no branch per lane, so it vectorises).
#[inline(always)]
fn any_over<const L: usize>(a: &[f64; L], la: f64, b: &[f64; L], lb: f64) -> bool {
    let mut any = false;
    for j in 0..L {
        // Not `>`: a NaN is outside, as `over` sees it.
        let inside = (a[j].abs() <= la) & (b[j].abs() <= lb);
        any |= !inside;
    }
    any
}

/// Genomes [`GaFitness::eval_lanes`] scores in one pass in the GA: eight f64 lanes, four
/// SSE2 registers per operation on the baseline x86-64 target. Measured on this kernel
/// (`benches/singular.rs`, `method3_ga_fitness_block_*`, work buffer still cleared per
/// pass): 0.76 µs per genome with eight lanes, 0.74 µs with four, against 1.9 µs one
/// genome at a time (0.68 µs with eight once the buffer was reused); eight also took
/// fewer instructions than four or two in an earlier one-sweep form (callgrind).
pub const LANES: usize = 8;

/// What [`GaFitness::eval_many`] reuses from call to call: the genes of [`LANES`] genomes
/// lane by lane and [`GaFitness::eval_lanes`]'s work buffer.
#[derive(Debug, Clone, Default)]
pub struct LaneScratch {
    genes: Vec<[f64; LANES]>,
    work: Vec<[f64; LANES]>,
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
/// the same order as [`super::genetic::fitness_direct`] (so the same bits); a limit division is skipped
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

    /// The fitness of `L` genomes at once, `genes[i][j]` being gene i of genome j (at
    /// least as many genes as the table's control points): `(fitness, excess)` per
    /// genome, bit for bit those of [`GaFitness::eval`]. Every lane runs the same
    /// operations in the same order as the one-genome pass, so the compiler keeps the
    /// lanes in vector registers. The pass is cut into three sweeps over the samples
    /// (q̇4 and its speed excess; the accelerations, F_D and the q4 excursion; the range
    /// bounds), each with few running sums, so that the lanes' sums stay in registers;
    /// `work` keeps q̇4 and the excursion between them. The rare limit excess is summed
    /// only at the samples and intervals where some lane has one, which changes no bit:
    /// the skipped terms are exactly +0, and adding +0 to a sum of non-negative terms
    /// leaves it as it is.
    pub fn eval_lanes<const L: usize>(
        &self,
        genes: &[[f64; L]],
        work: &mut Vec<[f64; L]>,
    ) -> ([f64; L], [f64; L]) {
        let n = self.samples.len();
        let last_gene = self.samples.iter().map(|s| s.0 + 1).max().unwrap_or(1);
        assert!(genes.len() > last_gene, "{} genes for a table of {}", genes.len(), last_gene + 1);
        let (qd4, qd6_max) = (self.qd_max[0], self.qd_max[1]);
        let (qdd4, qdd6) = (self.qdd_max[0], self.qdd_max[1]);
        let s = self.sign;
        // Every entry is written below before it is read (q̇4 at each sample in sweep 1,
        // the excursion at each in sweep 2), so a buffer of the right length is reused as
        // it is, without clearing it for every pass.
        if work.len() != 2 * n {
            work.clear();
            work.resize(2 * n, [0.0; L]);
        }
        let (u, d) = work.split_at_mut(n);
        // Sweep 1: q̇4 at the samples (as `expand`) and its speed excess.
        let mut v_excess = [0.0; L];
        for (uk, &(i, w0, w1, qd, _)) in u.iter_mut().zip(&self.samples) {
            let (g0, g1) = (&genes[i], &genes[i + 1]);
            *uk = std::array::from_fn(|j| (g0[j] * w0 + g1[j] * w1) * qd);
            let q6: [f64; L] = std::array::from_fn(|j| qd - uk[j]);
            if any_over(uk, qd4, &q6, qd6_max) {
                for j in 0..L {
                    v_excess[j] += over(uk[j], qd4) + over(q6[j], qd6_max);
                }
            }
        }
        // Sweep 2: per interval the acceleration excess, F_D and the q4 excursion.
        let (mut a_excess, mut energy, mut dk) = ([0.0; L], [0.0; L], [0.0; L]);
        d[0] = dk;
        for ((w, dk1), m) in u.windows(2).zip(&mut d[1..]).zip(&self.intervals) {
            let (u0, u1) = (&w[0], &w[1]);
            let x: [f64; L] = std::array::from_fn(|j| (u1[j] - u0[j]) / m.dt_s);
            let y: [f64; L] = std::array::from_fn(|j| m.qdd_comb_rad_s2 - x[j]);
            if any_over(&x, qdd4, &y, qdd6) {
                for j in 0..L {
                    a_excess[j] += over(x[j], qdd4) + over(y[j], qdd6);
                }
            }
            for j in 0..L {
                let um = 0.5 * (u0[j] + u1[j]);
                let qd6 = s * (m.qd_comb_mid_rad_s - um);
                let t4 = m.a4 * x[j] + m.b4 * um + m.c4;
                let t6 = m.a6 * x[j] + m.b6 * um + m.c6;
                energy[j] += m.dt_s * ((t4 * um).abs() + (t6 * qd6).abs());
                dk[j] += m.half_dt_s * (u0[j] + u1[j]);
            }
            *dk1 = dk;
        }
        // Sweep 3: the range bounds of `eval`, lane by lane.
        let [[q4_lo, q4_hi], [q6_lo, q6_hi]] = self.q_range;
        let (lo_off, hi_off) = if s > 0.0 { (-q6_hi, -q6_lo) } else { (q6_lo, q6_hi) };
        let (mut lo, mut hi) = ([f64::NEG_INFINITY; L], [f64::INFINITY; L]);
        for (dk, sample) in d.iter().zip(&self.samples) {
            let q = sample.4;
            for j in 0..L {
                let base = q - dk[j];
                let (l1, h1, l2, h2) = (q4_lo - dk[j], q4_hi - dk[j], base + lo_off, base + hi_off);
                lo[j] = if l1 > lo[j] { l1 } else { lo[j] };
                lo[j] = if l2 > lo[j] { l2 } else { lo[j] };
                hi[j] = if h1 < hi[j] { h1 } else { hi[j] };
                hi[j] = if h2 < hi[j] { h2 } else { hi[j] };
            }
        }
        let mut fitness = [0.0; L];
        let mut excess = [0.0; L];
        for j in 0..L {
            excess[j] = v_excess[j] + a_excess[j];
            if lo[j] > hi[j] {
                excess[j] += lo[j] - hi[j];
            }
            fitness[j] = energy[j] + self.penalty_j * excess[j];
        }
        (fitness, excess)
    }

    /// The fitness of each genome of `genomes` into `out` (cleared first): [`LANES`] at a
    /// time through [`GaFitness::eval_lanes`]; a last group of fewer than [`LANES`] fills
    /// its empty lanes with copies of its last genome (one pass costs less than two
    /// genomes scored alone) and keeps only its own scores; a single genome is scored
    /// alone. `scratch` holds the genes lane by lane and `u` a profile, both reused from
    /// call to call.
    pub fn eval_many(
        &self,
        genomes: &[Vec<f64>],
        scratch: &mut LaneScratch,
        u: &mut [f64],
        out: &mut Vec<f64>,
    ) {
        out.clear();
        for group in genomes.chunks(LANES) {
            if group.len() == 1 {
                out.push(self.eval(&group[0], u).0);
                continue;
            }
            let lane = |j: usize| &group[j.min(group.len() - 1)];
            let m = group.iter().map(Vec::len).min().unwrap_or(0);
            scratch.genes.clear();
            scratch.genes.extend((0..m).map(|i| std::array::from_fn(|j| lane(j)[i])));
            out.extend_from_slice(&self.eval_lanes(&scratch.genes, &mut scratch.work).0[..group.len()]);
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::config::robot::load_robot;
    use crate::config::scenario::load_scenario;
    use crate::model::dynamics::Dynamics;
    use crate::plan::singular::genetic::fitness_direct;
    use crate::plan::singular::{coupled_layers, coupled_path};

    /// Example 2's decoupling model at N_d0 samples.
    pub(in crate::plan::singular) fn example2() -> FdModel {
        let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/config/scenarios"));
        let s = load_scenario(&dir.join("example2.toml")).unwrap();
        let r = load_robot(&s.robot_file).unwrap();
        let d = Dynamics::new(&r);
        let n = s.planner.n_dis_start;
        let times: Vec<f64> = (0..n).map(|k| s.t_p_s * k as f64 / (n - 1) as f64).collect();
        let layers = coupled_layers(&r, &d, &s.motion, &times).unwrap();
        FdModel::new(&r, &d, coupled_path(&r, &layers).unwrap(), 0.5).unwrap()
    }

    /// Random genomes inside the σ range and `spread` beyond it on both sides.
    fn genomes(rng: &mut ChaCha8Rng, s: &GaSettings, n: usize, spread: f64) -> Vec<Vec<f64>> {
        let (lo, hi) = (s.sigma_range.0 - spread, s.sigma_range.1 + spread);
        (0..n).map(|_| (0..s.control_points).map(|_| rng.random_range(lo..=hi)).collect()).collect()
    }

    #[test]
    fn several_genomes_per_pass_give_the_bits_of_one_at_a_time() {
        let model = example2();
        let s = GaSettings::default();
        let table = GaFitness::new(&model, &s);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut u1, mut u2) = (vec![0.0; model.n_samples()], vec![0.0; model.n_samples()]);
        let (mut penalised, mut mixed) = (0, 0);
        let mut work = Vec::new();
        // Inside the σ range (mostly feasible), slightly and far outside it (speed,
        // acceleration and range penalties), so lanes with and without an excess meet in
        // one pass.
        for spread in [0.0, 0.3, 3.0, 20.0] {
            for _ in 0..100 {
                let group = genomes(&mut rng, &s, LANES, spread);
                let genes: Vec<[f64; LANES]> =
                    (0..s.control_points).map(|i| std::array::from_fn(|j| group[j][i])).collect();
                let (f, e) = table.eval_lanes(&genes, &mut work);
                for (j, g) in group.iter().enumerate() {
                    let (f1, e1) = fitness_direct(&model, &s, g, &mut u1);
                    let (f2, e2) = table.eval(g, &mut u2);
                    assert_eq!(f[j].to_bits(), f1.to_bits(), "{g:?}");
                    assert_eq!(e[j].to_bits(), e1.to_bits(), "{g:?}");
                    assert_eq!((f2.to_bits(), e2.to_bits()), (f1.to_bits(), e1.to_bits()));
                }
                let n_pen = e.iter().filter(|&&x| x > 0.0).count();
                penalised += n_pen;
                mixed += usize::from(n_pen > 0 && n_pen < LANES);
            }
        }
        assert!(penalised > 400, "the penalty path must be exercised ({penalised})");
        assert!(mixed > 20, "passes with feasible and penalised lanes together ({mixed})");
    }

    #[test]
    fn eval_many_scores_every_genome_in_order_whatever_the_count() {
        let model = example2();
        let s = GaSettings::default();
        let table = GaFitness::new(&model, &s);
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut u = vec![0.0; model.n_samples()];
        let (mut scratch, mut out) = (LaneScratch::default(), vec![1.0; 3]);
        for n in [0, 1, 2, LANES - 1, LANES, LANES + 1, 3 * LANES + 2] {
            let pop = genomes(&mut rng, &s, n, 1.0);
            table.eval_many(&pop, &mut scratch, &mut u, &mut out);
            let one: Vec<u64> =
                pop.iter().map(|g| fitness_direct(&model, &s, g, &mut u).0.to_bits()).collect();
            assert_eq!(out.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), one, "{n} genomes");
        }
    }
}
