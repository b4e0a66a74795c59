//! Closed-form real roots of the scaled cubic and quartic (every step-1 family and all step-2
//! families but one are of degree <= 4): the cubic by Viète's trigonometric form (three real
//! roots) or Cardano's (one), the quartic by Ferrari's factorisation into two quadratics
//! through the largest root of the resolvent cubic. Each root is polished by Newton on the
//! original polynomial, since the depressed forms lose digits. A complex pair whose real part
//! is a near-tangent of the polynomial is reported as a double root, as isolation does at a
//! critical point. When the leading coefficient is small (monic form ill-conditioned) or a
//! polished root does not settle to rounding level, the caller's isolation solver decides.

use super::MAX_ROOTS;
use super::isolate::{self, eval};

/// Below this leading coefficient (the polynomial is normalised to a largest coefficient of 1
/// and the unknown to [-1, 1]) the monic form is too ill-conditioned for closed form.
const MIN_LEAD: f64 = 1e-6;

/// Tangent threshold of `isolate::solve` (|p| at a critical point relative to the magnitude).
const TANGENT: f64 = 1e-12;

/// Roots of the scaled polynomial d (degree n <= 4) in [lo, hi], ascending.
pub(super) fn solve(d: &[f64], n: usize, lo: f64, hi: f64, out: &mut [f64; MAX_ROOTS]) -> usize {
    if n <= 2 || d[n].abs() < MIN_LEAD {
        return isolate::solve(d, n, lo, hi, out, false);
    }
    let mut raw = [0.0; 4];
    let mut tangent = [(0.0, 0.0); 2];
    let (nr, nt) = if n == 3 {
        let (a, b, c) = (d[2] / d[3], d[1] / d[3], d[0] / d[3]);
        cubic(a, b, c, &mut raw, &mut tangent)
    } else {
        let (a, b, c, e) = (d[3] / d[4], d[2] / d[4], d[1] / d[4], d[0] / d[4]);
        quartic(a, b, c, e, &mut raw, &mut tangent)
    };
    let mut k = 0;
    let mut cand = [0.0; 6];
    // Roots beyond [lo, hi] by more than its width are dropped unpolished, but only for a
    // well-conditioned monic form: with a small leading coefficient a raw root can lie that far
    // off and still polish into the interval (the randomized cross-check and a 4M-case
    // comparison of step 1 against the previous solver found such cases).
    let margin = if d[n].abs() >= 1e-2 { (hi - lo) + 1e-9 } else { f64::INFINITY };
    for &r in &raw[..nr] {
        if r < lo - margin || r > hi + margin {
            continue;
        }
        match polish(d, n, r) {
            Some(x) => {
                cand[k] = x;
                k += 1;
            }
            None => return isolate::solve(d, n, lo, hi, out, false),
        }
    }
    // A complex pair's real part: move to the nearby critical point and accept it when the
    // polynomial (nearly) touches zero there.
    for &(r, im2) in &tangent[..nt] {
        // |p(re)| ~ lead im^2 |rest of p|, to be compared with 1e-12 of the magnitude (~1 for
        // the normalised polynomial): a pair far off the axis or outside the interval is no
        // tangent (unless the rest nearly vanishes too, a near-triple root) and is skipped.
        if im2 * d[n].abs() > 1e-9 || r < lo - 1e-3 || r > hi + 1e-3 {
            continue;
        }
        if let Some(x) = critical(d, n, r) {
            let (p, _, mag) = eval(d, n, x);
            if p.abs() <= TANGENT * mag {
                cand[k] = x;
                k += 1;
            }
        }
    }
    // Insertion sort: at most six values (the generic slice sort cost ~6 % of a call).
    let cand = &mut cand[..k];
    for i in 1..k {
        let mut m = i;
        while m > 0 && cand[m - 1] > cand[m] {
            cand.swap(m - 1, m);
            m -= 1;
        }
    }
    let mut m = 0;
    for &x in cand.iter() {
        if x >= lo && x <= hi && (m == 0 || (x - out[m - 1]).abs() > 1e-14) {
            out[m] = x;
            m += 1;
        }
    }
    m
}

/// Newton on d from x0; None unless it reaches a rounding-level residual.
#[inline]
fn polish(d: &[f64], n: usize, x0: f64) -> Option<f64> {
    let mut x = x0;
    for _ in 0..4 {
        let (p, dp, mag) = eval(d, n, x);
        if p.abs() <= 4.0 * f64::EPSILON * mag {
            return Some(x);
        }
        let step = p / dp;
        if !step.is_finite() {
            return None;
        }
        x -= step;
        // Far outside the normalised interval a root does not matter; keep it unpolished.
        if x.abs() > 4.0 {
            return Some(x);
        }
    }
    let (p, _, mag) = eval(d, n, x);
    // A multiple root converges only linearly: accept a residual at the 1e-12 level there,
    // as isolation accepts a tangent.
    (p.abs() <= TANGENT * mag).then_some(x)
}

/// Critical point of d near x0 (Newton on the derivative).
fn critical(d: &[f64], n: usize, x0: f64) -> Option<f64> {
    let mut dd = [0.0; 6];
    for i in 0..n {
        dd[i] = (i + 1) as f64 * d[i + 1];
    }
    let mut x = x0;
    for _ in 0..3 {
        let (p, dp, _) = eval(&dd, n - 1, x);
        let step = p / dp;
        if !step.is_finite() {
            break;
        }
        x -= step;
    }
    x.is_finite().then_some(x)
}

/// Real roots of x^3 + a x^2 + b x + c (into `roots`) and the real part and squared
/// imaginary part of a complex pair (into `tangent`). Returns both counts.
pub(super) fn cubic(
    a: f64,
    b: f64,
    c: f64,
    roots: &mut [f64; 4],
    tangent: &mut [(f64, f64); 2],
) -> (usize, usize) {
    let a3 = a / 3.0;
    let q = a3 * a3 - b / 3.0;
    let r = a3 * a3 * a3 - 0.5 * a3 * b + 0.5 * c;
    let q3 = q * q * q;
    if r * r < q3 {
        // Three real roots: x = -2 sqrt(q) cos((theta + 2 pi k) / 3) - a/3.
        let sq = q.sqrt();
        let ct = (r / (sq * q)).clamp(-1.0, 1.0);
        let c1 = (ct.acos() / 3.0).cos();
        let s1 = (1.0 - c1 * c1).max(0.0).sqrt();
        let h = 3.0f64.sqrt() / 2.0;
        roots[0] = -2.0 * sq * c1 - a3;
        roots[1] = -2.0 * sq * (-0.5 * c1 - h * s1) - a3;
        roots[2] = -2.0 * sq * (-0.5 * c1 + h * s1) - a3;
        (3, 0)
    } else {
        let big_a = -r.signum() * cbrt_fast(r.abs() + (r * r - q3).sqrt());
        let big_b = if big_a == 0.0 { 0.0 } else { q / big_a };
        roots[0] = big_a + big_b - a3;
        let im = 0.5 * 3.0f64.sqrt() * (big_a - big_b);
        tangent[0] = (-0.5 * (big_a + big_b) - a3, im * im);
        (1, 1)
    }
}

/// Cube root of x >= 0 to a few ulps: a bit-level first guess (the exponent divided by three)
/// and Newton steps. std's correctly rounded `cbrt` was ~4 % of a 6-DOF calculation, and
/// every root is polished on its polynomial afterwards anyway.
#[inline]
fn cbrt_fast(x: f64) -> f64 {
    if !(x.is_normal() && x > 0.0) {
        return x.cbrt();
    }
    // ~3 % relative error; four Newton steps square it each time (3e-2 -> 1e-3 -> 1e-6 ->
    // 1e-12 -> rounding).
    let mut y = f64::from_bits(x.to_bits() / 3 + 0x2A9F_7893_782D_A1CE);
    for _ in 0..4 {
        y -= (y - x / (y * y)) / 3.0;
    }
    y
}

/// Real roots of x^4 + a x^3 + b x^2 + c x + e by Ferrari's method.
fn quartic(
    a: f64,
    b: f64,
    c: f64,
    e: f64,
    roots: &mut [f64; 4],
    tangent: &mut [(f64, f64); 2],
) -> (usize, usize) {
    // Depressed: x = y - a/4, y^4 + p y^2 + q y + r.
    let a4 = 0.25 * a;
    let a42 = a4 * a4;
    let p = b - 6.0 * a42;
    let q = c - 2.0 * b * a4 + 8.0 * a42 * a4;
    let r = e - c * a4 + b * a42 - 3.0 * a42 * a42;
    let (mut nr, mut nt) = (0, 0);
    let mut quad = |lin: f64, cst: f64, nr: &mut usize, nt: &mut usize| {
        // y^2 + lin y + cst = 0, shifted back.
        let disc = 0.25 * lin * lin - cst;
        let mid = -0.5 * lin - a4;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            roots[*nr] = mid - sq;
            roots[*nr + 1] = mid + sq;
            *nr += 2;
        } else {
            tangent[*nt] = (mid, -disc);
            *nt += 1;
        }
    };
    // Resolvent: m^3 - (p/2) m^2 - r m + (p r / 2 - q^2 / 8) = 0; its largest root has
    // 2m - p >= 0, and then the quartic is (y^2 + m)^2 - (s y - q/(2s))^2 with s^2 = 2m - p.
    let mut ms = [0.0; 4];
    let mut mt = [(0.0, 0.0); 2];
    let (nm, _) = cubic(-0.5 * p, -r, 0.5 * p * r - 0.125 * q * q, &mut ms, &mut mt);
    let mut m = ms[..nm].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // One Newton step of m on the resolvent (s = sqrt(2m - p) cancels otherwise; the roots
    // are polished on the quartic itself afterwards).
    for _ in 0..1 {
        let f = ((m - 0.5 * p) * m - r) * m + 0.5 * p * r - 0.125 * q * q;
        let df = (3.0 * m - p) * m - r;
        if df == 0.0 || !f.is_finite() {
            break;
        }
        let next = m - f / df;
        if !next.is_finite() {
            break;
        }
        m = next;
    }
    let s2 = 2.0 * m - p;
    if s2 <= 1e-14 * (p.abs() + m.abs()) {
        // q ~ 0: biquadratic y^4 + p y^2 + r = (y^2 + p/2)^2 - (p^2/4 - r).
        // z = y^2 from z^2 + p z + r = 0. A negative real z puts a pair on y = 0 (im^2 = |z|);
        // a complex pair z0 ± i e (dz < 0) gives y ≈ ±sqrt(z0) with im^2 ≈ e^2 / (4 z0).
        let dz = 0.25 * p * p - r;
        if dz >= 0.0 {
            let sq = dz.sqrt();
            for z in [-0.5 * p - sq, -0.5 * p + sq] {
                if z >= 0.0 {
                    let y = z.sqrt();
                    roots[nr] = -y - a4;
                    roots[nr + 1] = y - a4;
                    nr += 2;
                } else if nt == 0 {
                    tangent[0] = (-a4, -z);
                    nt = 1;
                }
            }
        } else if p < 0.0 {
            let z0 = -0.5 * p;
            let y = z0.sqrt();
            let im2 = -dz / (4.0 * z0);
            tangent[0] = (-y - a4, im2);
            tangent[1] = (y - a4, im2);
            nt = 2;
        }
        return (nr, nt);
    }
    let s = s2.sqrt();
    let t = 0.5 * q / s;
    quad(-s, m + t, &mut nr, &mut nt);
    quad(s, m - t, &mut nr, &mut nt);
    (nr, nt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_cube_root_matches_std() {
        let mut x = 1e-300;
        while x < 1e300 {
            for m in [1.0, 1.7, 2.9, 5.3, 7.99] {
                let v = x * m;
                let (fast, exact) = (cbrt_fast(v), v.cbrt());
                assert!((fast - exact).abs() <= 4.0 * f64::EPSILON * exact, "{v}: {fast} vs {exact}");
            }
            x *= 1e3;
        }
        assert_eq!(cbrt_fast(0.0), 0.0);
    }

    #[test]
    fn cubic_and_quartic_reproduce_their_roots() {
        let mut roots = [0.0; 4];
        let mut t = [(0.0, 0.0); 2];
        // (x - 1)(x + 2)(x - 0.5) = x^3 + 0.5 x^2 - 2.5 x + 1.
        let (n, _) = cubic(0.5, -2.5, 1.0, &mut roots, &mut t);
        let mut r = roots[..n].to_vec();
        r.sort_by(f64::total_cmp);
        assert_eq!(n, 3);
        for (a, b) in r.iter().zip([-2.0, 0.5, 1.0]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // (x^2 + 1)(x - 3): one real root, complex pair with real part 0.
        let (n, nt) = cubic(-3.0, 1.0, -3.0, &mut roots, &mut t);
        assert_eq!((n, nt), (1, 1));
        assert!((roots[0] - 3.0).abs() < 1e-12 && t[0].0.abs() < 1e-12 && (t[0].1 - 1.0).abs() < 1e-12);
        // (x - 1)(x - 2)(x + 0.5)(x + 3) = x^4 + 0.5 x^3 - 7 x^2 + 2.5 x + 3.
        let (n, _) = quartic(0.5, -7.0, 2.5, 3.0, &mut roots, &mut t);
        let mut r = roots[..n].to_vec();
        r.sort_by(f64::total_cmp);
        assert_eq!(n, 4);
        for (a, b) in r.iter().zip([-3.0, -0.5, 1.0, 2.0]) {
            assert!((a - b).abs() < 1e-10, "{r:?}");
        }
    }
}
