//! Sine and cosine of one angle from one range reduction: the edge checks of the graph
//! (§4.3.2) take ~100 000 of them per plan for the closed-form FK, and libm's `sincos`
//! cost more than the FK itself. For |x| < 10⁵ (every joint angle)
//! this is the fdlibm/musl algorithm: x = n·π/2 + r with a two-part Cody–Waite π/2 (the
//! first product exact), then the minimax kernels `__sin`/`__cos` on |r| ≤ π/4. Within an
//! ulp or two of libm, not bit-equal to it: use it where the values decide something (a
//! tolerance test), not where they are written out (the plan file keeps libm's bits).

/// The first 33 bits of π/2: n · PIO2_1 is exact for |n| < 2²⁰.
const PIO2_1: f64 = 1.5707963267341256;
/// π/2 − PIO2_1.
const PIO2_1T: f64 = 6.077100506506192e-11;
/// 1.5 · 2⁵²: adding and subtracting it rounds to the nearest integer (|v| < 2⁵¹).
const ROUND: f64 = 6_755_399_441_055_744.0;

/// sin(r) for |r| ≤ π/4 (musl `__sin` with no tail).
#[inline(always)]
fn kernel_sin(r: f64) -> f64 {
    const S1: f64 = -0.16666666666666632;
    const S2: f64 = 0.00833333333332249;
    const S3: f64 = -0.0001984126982985795;
    const S4: f64 = 2.755731370707007e-06;
    const S5: f64 = -2.5050760253406863e-08;
    const S6: f64 = 1.58969099521155e-10;
    let z = r * r;
    let w = z * z;
    let rr = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    r + z * r * (S1 + z * rr)
}

/// cos(r) for |r| ≤ π/4 (musl `__cos` with no tail).
#[inline(always)]
fn kernel_cos(r: f64) -> f64 {
    const C1: f64 = 0.0416666666666666;
    const C2: f64 = -0.001388888888887411;
    const C3: f64 = 2.480158728947673e-05;
    const C4: f64 = -2.7557314351390663e-07;
    const C5: f64 = 2.087572321298175e-09;
    const C6: f64 = -1.1359647557788195e-11;
    let z = r * r;
    let w = z * z;
    let rr = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus_hz = 1.0 - hz;
    one_minus_hz + (((1.0 - one_minus_hz) - hz) + z * rr)
}

/// (sin x, cos x), each within ~1 ulp of libm's; libm's own for |x| ≥ 10⁵ and NaN.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    let n = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = (x - n * PIO2_1) - n * PIO2_1T;
    let (s, c) = (kernel_sin(r), kernel_cos(r));
    // n is an integer below 10⁵ in magnitude, so the cast is exact.
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_a_few_ulp_of_libm_over_every_quadrant() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            worst = worst.max((s - ws).abs()).max((c - wc).abs());
        };
        for _ in 0..1_000_000 {
            check(rng.random_range(-25.0..25.0));
        }
        // Around the quadrant boundaries, and tiny and large angles.
        for k in -16..=16 {
            let b = f64::from(k) * std::f64::consts::FRAC_PI_2;
            for d in [0.0, 1e-300, 1e-17, 1e-12, 1e-6, 0.1, 0.78, std::f64::consts::FRAC_PI_4, 0.79] {
                check(b + d);
                check(b - d);
            }
        }
        for x in [1e-310, 99_999.9, 1e5, 1e10, -3e7] {
            check(x);
        }
        assert!(worst <= 2.3e-16, "{worst:e}");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
