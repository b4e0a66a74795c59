//! Real roots of the family polynomials (degree <= 6) inside a physical interval. The unknown
//! is scaled to [-1, 1] and the coefficients to a largest magnitude of 1, so that limits
//! spread over many decades do not skew them. Degree <= 4 (every step-1 family, all step-2
//! families but the degree-6 cruise without holds) is solved in closed form (`closed`), higher
//! degrees by isolation between the closed-form critical points (`isolate`). The pure
//! isolation solver stays available as the reference (`roots_in_isolated`, used by the tests
//! and the benchmark). Most family polynomials have no root in their interval at all: a sign
//! test on the Bernstein coefficients (`bernstein`) proves that for three in four of step 1's
//! before anything is solved.

mod bernstein;
mod closed;
mod isolate;

/// Maximal number of real roots returned.
pub const MAX_ROOTS: usize = 6;

/// A solver: real roots of the degree-6 coefficient array in [lo, hi] into `out`, ascending.
pub type Solver = fn(&[f64; 7], f64, f64, &mut [f64; MAX_ROOTS]) -> usize;

/// Scaled form: coefficients of p(s u) / max_k |c_k s^k| in u, effective degree, scale s.
#[inline]
fn scaled(c: &[f64; 7], lo: f64, hi: f64) -> Option<([f64; 7], usize, f64)> {
    let s = if -lo > hi { -lo } else { hi };
    // Plain comparisons instead of the NaN-aware `f64::max` (which cost a fifth of a call
    // that the exclusion test then rejects); a NaN bound or coefficient is skipped the same.
    if !(s > 0.0 && s < f64::INFINITY && lo <= hi) {
        return None;
    }
    let mut d = [0.0; 7];
    let mut sk = 1.0;
    let mut big = 0.0;
    for k in 0..7 {
        d[k] = c[k] * sk;
        sk *= s;
        let m = d[k].abs();
        if m > big {
            big = m;
        }
    }
    if !(big > 0.0 && big < f64::INFINITY) {
        return None;
    }
    let mut n = 6;
    while n > 0 && d[n].abs() <= 1e-13 * big {
        n -= 1;
    }
    let inv = 1.0 / big;
    for dk in &mut d {
        *dk *= inv;
    }
    Some((d, n, s))
}

fn unscale(out: &mut [f64; MAX_ROOTS], k: usize, s: f64) -> usize {
    for r in &mut out[..k] {
        *r *= s;
    }
    k
}

/// Real roots of `c[0] + c[1] x + ... + c[6] x^6` in [lo, hi], ascending. Returns the count.
pub fn roots_in(c: &[f64; 7], lo: f64, hi: f64, out: &mut [f64; MAX_ROOTS]) -> usize {
    closed_form(c, lo, hi, out, true)
}

/// `roots_in` without the Bernstein exclusion test: the reference of the step-1 comparison
/// (`position::step1_exhaustive`), where every polynomial is solved.
pub fn roots_in_unexcluded(c: &[f64; 7], lo: f64, hi: f64, out: &mut [f64; MAX_ROOTS]) -> usize {
    closed_form(c, lo, hi, out, false)
}

#[inline]
fn closed_form(c: &[f64; 7], lo: f64, hi: f64, out: &mut [f64; MAX_ROOTS], exclude: bool) -> usize {
    let Some((d, n, s)) = scaled(c, lo, hi) else { return 0 };
    if exclude && bernstein::clear_of_zero(&d, n, lo / s, hi / s) {
        return 0;
    }
    let k = if n <= 4 {
        closed::solve(&d, n, lo / s, hi / s, out)
    } else {
        isolate::solve(&d, n, lo / s, hi / s, out, true)
    };
    unscale(out, k, s)
}

/// `roots_in` by recursive isolation at every degree (the previous solver, kept as the
/// independent reference for tests and benchmarks).
pub fn roots_in_isolated(c: &[f64; 7], lo: f64, hi: f64, out: &mut [f64; MAX_ROOTS]) -> usize {
    let Some((d, n, s)) = scaled(c, lo, hi) else { return 0 };
    let k = isolate::solve(&d, n, lo / s, hi / s, out, false);
    unscale(out, k, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(rs: &[f64]) -> [f64; 7] {
        let mut c = [0.0; 7];
        c[0] = 1.0;
        for (m, &r) in rs.iter().enumerate() {
            for k in (0..=m + 1).rev() {
                let prev = if k > 0 { c[k - 1] } else { 0.0 };
                c[k] = prev - r * c[k];
            }
        }
        c
    }

    #[test]
    fn finds_the_roots_of_products() {
        let cases: [&[f64]; 4] =
            [&[0.3], &[-0.5, 0.25], &[-0.9, -0.1, 0.2, 0.7], &[-0.8, -0.3, 0.0, 0.1, 0.5, 0.95]];
        for rs in cases {
            let c = from_roots(rs);
            let mut out = [0.0; MAX_ROOTS];
            let k = roots_in(&c, -1.0, 1.0, &mut out);
            assert_eq!(k, rs.len(), "{rs:?} -> {:?}", &out[..k]);
            for (a, b) in out[..k].iter().zip(rs) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn reports_a_double_root_and_respects_the_interval() {
        let c = from_roots(&[0.4, 0.4, -0.2]);
        let mut out = [0.0; MAX_ROOTS];
        let k = roots_in(&c, -1.0, 1.0, &mut out);
        assert!(out[..k].iter().any(|r| (r - 0.4).abs() < 1e-7), "{:?}", &out[..k]);
        assert!(out[..k].iter().any(|r| (r + 0.2).abs() < 1e-12));
        let k = roots_in(&c, 0.0, 1.0, &mut out);
        assert!(out[..k].iter().all(|&r| r >= 0.0));
        // Scaling: the same roots at 1e-4 scale.
        let c = from_roots(&[3e-5, -7e-5]);
        let k = roots_in(&c, -1e-4, 1e-4, &mut out);
        assert_eq!(k, 2);
        assert!((out[0] + 7e-5).abs() < 1e-17 && (out[1] - 3e-5).abs() < 1e-17);
    }
}

/// Uniform numbers in [-1, 1) from a xorshift generator (the randomized solver tests).
#[cfg(test)]
fn uniform_pm1(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[cfg(test)]
mod cross_check {
    use super::*;

    /// Whether x is a root of c at rounding level, or a near-tangent (|p| and |p'| both small):
    /// the only roots on which two correct solvers may disagree.
    fn ambiguous(c: &[f64; 7], x: f64) -> bool {
        let (mut p, mut dp, mut mag) = (0.0, 0.0, 0.0);
        for k in (0..7).rev() {
            dp = dp * x + p;
            p = p * x + c[k];
            mag = mag * x.abs() + c[k].abs();
        }
        p.abs() <= 1e-9 * mag && dp.abs() <= 1e-4 * mag
    }

    #[test]
    fn closed_form_agrees_with_isolation_on_random_polynomials() {
        let mut rnd = uniform_pm1(0x9e37_79b9_7f4a_7c15);
        let (mut fast, mut reference) = ([0.0; MAX_ROOTS], [0.0; MAX_ROOTS]);
        for case in 0..40_000 {
            let deg = 3 + case % 4;
            let mut c = [0.0; 7];
            // Half the cases from products of roots (many roots inside), half random.
            if case % 2 == 0 {
                c[0] = rnd();
                for m in 0..deg {
                    let r = rnd() * 1.2;
                    for k in (0..=m + 1).rev() {
                        let prev = if k > 0 { c[k - 1] } else { 0.0 };
                        c[k] = prev - r * c[k];
                    }
                }
            } else {
                for ck in &mut c[..=deg] {
                    *ck = rnd() * 10f64.powf(2.0 * rnd());
                }
            }
            let scale = 10f64.powf(4.0 * rnd());
            let mut cs = c;
            for (k, ck) in cs.iter_mut().enumerate() {
                *ck /= scale.powi(k as i32);
            }
            let (lo, hi) = (-scale, scale * (0.5 + 0.5 * rnd().abs()));
            let nf = roots_in(&cs, lo, hi, &mut fast);
            let nr = roots_in_isolated(&cs, lo, hi, &mut reference);
            for (a, na, b, nb) in [(&fast, nf, &reference, nr), (&reference, nr, &fast, nf)] {
                for &x in &a[..na] {
                    let matched = b[..nb].iter().any(|&y| (x - y).abs() <= 1e-7 * scale);
                    assert!(
                        matched || ambiguous(&c, x / scale),
                        "case {case}: {x} of {:?} unmatched in {:?}; c = {cs:?} on [{lo}, {hi}]",
                        &a[..na],
                        &b[..nb]
                    );
                }
            }
        }
    }
}
