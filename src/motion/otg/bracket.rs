//! Regula falsi with the Anderson–Björck modification: the root of a continuous function on a bracket
//! where it changes sign, for the step-2 searches that sample a family's position error
//! (`step2_cruise`, `step2_hold`). Superlinear, and never leaves the bracket.

/// Root of `g` in [a, b] with g(a) = `ga`, g(b) = `gb` of opposite signs; stops when |g| <=
/// `tol` or the bracket is a few ulps wide.
pub fn regula_falsi(
    g: impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut ga: f64,
    mut gb: f64,
    tol: f64,
) -> f64 {
    let mut side = 0;
    let mut x = a;
    for _ in 0..80 {
        x = (a * gb - b * ga) / (gb - ga);
        if !x.is_finite() || x <= a.min(b) || x >= a.max(b) {
            x = 0.5 * (a + b);
        }
        let gx = g(x);
        if gx.abs() <= tol || (b - a).abs() <= 4.0 * f64::EPSILON * (a.abs() + b.abs()) {
            break;
        }
        // Keep the bracket; when the same end moves twice, scale the stale end's value by
        // 1 - g(x)/g(old end) (Anderson–Björck; by 1/2, Illinois, when that is not positive):
        // fewer evaluations than Illinois' plain halving on the smooth g of step 2.
        if (gx <= 0.0) == (gb <= 0.0) {
            if side == -1 {
                let m = 1.0 - gx / gb;
                ga *= if m > 0.0 { m } else { 0.5 };
            }
            (b, gb) = (x, gx);
            side = -1;
        } else {
            if side == 1 {
                let m = 1.0 - gx / ga;
                gb *= if m > 0.0 { m } else { 0.5 };
            }
            (a, ga) = (x, gx);
            side = 1;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::regula_falsi;

    #[test]
    fn finds_the_root_of_a_skewed_function() {
        // x^5 - 2 on [0, 2]: plain regula falsi stalls on one end, the modified one does not.
        let g = |x: f64| x.powi(5) - 2.0;
        let x = regula_falsi(g, 0.0, 2.0, g(0.0), g(2.0), 1e-14);
        assert!((x - 2f64.powf(0.2)).abs() < 1e-13, "{x}");
    }
}
