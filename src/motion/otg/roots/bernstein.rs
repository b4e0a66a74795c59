//! Exclusion test: a polynomial whose Bernstein coefficients on [a, b] all have one sign has
//! no root there, since on [a, b] it is a convex combination of them. Converting costs about
//! 40 flops against ~500 instructions for a closed-form quartic with its polishing, and three
//! in four step-1 family polynomials are excluded by it.

/// Below this magnitude a Bernstein coefficient does not count as signed. The polynomial is
/// normalised to a largest coefficient of 1 on an unknown in [-1, 1], so its magnitude sum is
/// at most 7 and rounding in the conversion is ~1e-14: a polynomial that passes stays above
/// 1e-9 on [a, b], far above the 1e-12 at which the solvers report a near-tangent as a double
/// root. So the test only ever skips calls that would have returned no root.
const MARGIN: f64 = 1e-9;

/// Whether the normalised degree-n polynomial d is provably bounded away from zero on [a, b].
#[inline]
pub(super) fn clear_of_zero(d: &[f64; 7], n: usize, a: f64, b: f64) -> bool {
    // One monomorphised, fully unrolled conversion per degree.
    match n {
        1 => clear::<1>(d, a, b),
        2 => clear::<2>(d, a, b),
        3 => clear::<3>(d, a, b),
        4 => clear::<4>(d, a, b),
        5 => clear::<5>(d, a, b),
        6 => clear::<6>(d, a, b),
        _ => false,
    }
}

/// WEIGHT[n][i][k] = C(i, k) / C(n, k): the weight of the scaled monomial coefficient k in
/// Bernstein coefficient i of a degree-n polynomial.
const WEIGHT: [[[f64; 7]; 7]; 7] = {
    const fn binomial(n: usize, k: usize) -> f64 {
        let mut r = 1.0;
        let mut m = 0;
        while m < k {
            r = r * (n - m) as f64 / (m + 1) as f64;
            m += 1;
        }
        r
    }
    let mut w = [[[0.0; 7]; 7]; 7];
    let mut n = 0;
    while n < 7 {
        let mut i = 0;
        while i <= n {
            let mut k = 0;
            while k <= i {
                w[n][i][k] = binomial(i, k) / binomial(n, k);
                k += 1;
            }
            i += 1;
        }
        n += 1;
    }
    w
};

#[inline(always)]
fn clear<const N: usize>(d: &[f64; 7], a: f64, b: f64) -> bool {
    // Coefficients of q(t) = d(a + (b - a) t), t in [0, 1]: Taylor shift to a, then scaling.
    let mut e = [0.0; 7];
    e[..N + 1].copy_from_slice(&d[..N + 1]);
    for k in 0..N {
        for i in (k..N).rev() {
            e[i] += a * e[i + 1];
        }
    }
    let w = b - a;
    let mut wk = w;
    for ek in &mut e[1..N + 1] {
        *ek *= wk;
        wk *= w;
    }
    let sign = if e[0] < 0.0 { -1.0 } else { 1.0 };
    let mut ok = true;
    // Half-open ranges: LLVM leaves loops over `RangeInclusive` (`0..=i`) rolled, and these
    // nested ones were most of the test's cost; unrolled they are straight-line code with the
    // same operations in the same order.
    for i in 0..N + 1 {
        let mut bi = 0.0;
        for k in 0..i + 1 {
            bi += WEIGHT[N][i][k] * e[k];
        }
        ok &= sign * bi > MARGIN;
    }
    ok
}

#[cfg(test)]
mod tests {
    use super::clear_of_zero;

    fn value(d: &[f64; 7], u: f64) -> f64 {
        d.iter().rev().fold(0.0, |p, &c| p * u + c)
    }

    #[test]
    fn never_excludes_an_interval_with_a_root_or_a_near_zero() {
        let mut rnd = super::super::uniform_pm1(0x2545_f491_4f6c_dd1d);
        let mut excluded = 0;
        for case in 0..200_000 {
            let n = 1 + case % 6;
            let mut d = [0.0; 7];
            for dk in &mut d[..=n] {
                *dk = rnd();
            }
            let big = d.iter().fold(0.0f64, |m, c| m.max(c.abs()));
            d.iter_mut().for_each(|c| *c /= big);
            let (x, y) = (rnd(), rnd());
            let (a, b) = (x.min(y), x.max(y));
            if clear_of_zero(&d, n, a, b) {
                excluded += 1;
                // Dense sampling: no sign change and no value near zero.
                let s = value(&d, a).signum();
                for k in 0..=400 {
                    let p = value(&d, a + (b - a) * k as f64 / 400.0);
                    assert!(s * p > 1e-9, "case {case}: {d:?} on [{a}, {b}] has p = {p}");
                }
            }
        }
        // The test is useful: a good share of random intervals is excluded.
        assert!(excluded > 20_000, "{excluded}");
    }
}
