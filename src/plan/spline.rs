//! The C2 cubic spline that turns the chosen graph nodes into a joint trajectory (the
//! paper's "cubic polynomial fitting", §4.2, §5.1): per joint, through the node positions
//! at the discrete times, clamped to the node velocities at both ends.

/// Why a spline cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SplineError {
    /// Fewer than two knots.
    #[error("a spline needs at least two knots ({0} given)")]
    TooFewKnots(usize),
    /// Knot times not strictly increasing or not finite.
    #[error("knot times must be finite and strictly increasing (index {0})")]
    BadTimes(usize),
    /// Times and values differ in length.
    #[error("{times} knot times but {values} values")]
    LengthMismatch {
        /// Number of times.
        times: usize,
        /// Number of values.
        values: usize,
    },
}

/// A clamped C2 cubic spline of one scalar.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivative at each knot.
    m: Vec<f64>,
}

/// Position, velocity, acceleration and jerk of a spline at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SplineSample {
    /// Value.
    pub p: f64,
    /// First derivative.
    pub v: f64,
    /// Second derivative.
    pub a: f64,
    /// Third derivative (constant on each segment; the right-hand value at a knot).
    pub j: f64,
}

impl CubicSpline {
    /// The C2 cubic through `(t_i, y_i)` with first derivative `v0` at the start and `vn`
    /// at the end (clamped end conditions), solved by the Thomas algorithm.
    pub fn clamped(t: &[f64], y: &[f64], v0: f64, vn: f64) -> Result<Self, SplineError> {
        let n = t.len();
        if n != y.len() {
            return Err(SplineError::LengthMismatch { times: n, values: y.len() });
        }
        if n < 2 {
            return Err(SplineError::TooFewKnots(n));
        }
        for i in 0..n {
            if !t[i].is_finite() || (i > 0 && t[i] <= t[i - 1]) {
                return Err(SplineError::BadTimes(i));
            }
        }
        // Tridiagonal system for the knot second derivatives m_i:
        // h_{i-1} m_{i-1} + 2(h_{i-1} + h_i) m_i + h_i m_{i+1} = 6 (s_i − s_{i-1}),
        // with the clamped rows 2 h_0 m_0 + h_0 m_1 = 6 (s_0 − v0) and
        // h_{n-2} m_{n-2} + 2 h_{n-2} m_{n-1} = 6 (vn − s_{n-2}).
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let s: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        let mut diag = vec![0.0; n];
        let mut upper = vec![0.0; n];
        let mut lower = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        diag[0] = 2.0 * h[0];
        upper[0] = h[0];
        rhs[0] = 6.0 * (s[0] - v0);
        for i in 1..n - 1 {
            lower[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            upper[i] = h[i];
            rhs[i] = 6.0 * (s[i] - s[i - 1]);
        }
        lower[n - 1] = h[n - 2];
        diag[n - 1] = 2.0 * h[n - 2];
        rhs[n - 1] = 6.0 * (vn - s[n - 2]);
        // The system is strictly diagonally dominant, so elimination without pivoting is stable.
        for i in 1..n {
            let w = lower[i] / diag[i - 1];
            diag[i] -= w * upper[i - 1];
            rhs[i] -= w * rhs[i - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = rhs[n - 1] / diag[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i];
        }
        Ok(Self { t: t.to_vec(), y: y.to_vec(), m })
    }

    /// The knot times.
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// Index of the segment containing `t` (clamped to the first and last).
    pub(super) fn segment(&self, t: f64) -> usize {
        let n = self.t.len();
        self.t.partition_point(|&k| k <= t).clamp(1, n - 1) - 1
    }

    /// Value and derivatives at `t` (extrapolates the end segments outside the knots).
    pub fn sample(&self, t: f64) -> SplineSample {
        self.sample_in(self.segment(t), t)
    }

    /// Segment `i`'s cubic evaluated at `t` (`sample(t)` is `sample_in(segment(t), t)`).
    pub(super) fn sample_in(&self, i: usize, t: f64) -> SplineSample {
        let h = self.t[i + 1] - self.t[i];
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (y0, y1) = (self.y[i], self.y[i + 1]);
        let a = t - self.t[i];
        let b = self.t[i + 1] - t;
        let p = m0 * b.powi(3) / (6.0 * h)
            + m1 * a.powi(3) / (6.0 * h)
            + (y0 / h - m0 * h / 6.0) * b
            + (y1 / h - m1 * h / 6.0) * a;
        let v = -m0 * b * b / (2.0 * h) + m1 * a * a / (2.0 * h) + (y1 - y0) / h - (m1 - m0) * h / 6.0;
        let acc = m0 * b / h + m1 * a / h;
        let j = (m1 - m0) / h;
        SplineSample { p, v, a: acc, j }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_cubic_exactly() {
        let f = |t: f64| 0.5 - 1.2 * t + 0.3 * t * t - 0.07 * t.powi(3);
        let df = |t: f64| -1.2 + 0.6 * t - 0.21 * t * t;
        let t: Vec<f64> = vec![0.0, 0.7, 1.1, 2.0, 3.5, 4.0];
        let y: Vec<f64> = t.iter().map(|&x| f(x)).collect();
        let s = CubicSpline::clamped(&t, &y, df(0.0), df(4.0)).unwrap();
        for k in 0..=80 {
            let x = 4.0 * f64::from(k) / 80.0;
            let smp = s.sample(x);
            assert!((smp.p - f(x)).abs() < 1e-12, "p at {x}");
            assert!((smp.v - df(x)).abs() < 1e-11, "v at {x}");
            assert!((smp.a - (0.6 - 0.42 * x)).abs() < 1e-10, "a at {x}");
            assert!((smp.j + 0.42).abs() < 1e-9, "j at {x}");
        }
    }

    #[test]
    fn interpolates_and_is_c2_at_the_knots() {
        let t = [0.0, 1.0, 1.5, 3.0, 4.0];
        let y = [0.0, 2.0, -1.0, 0.5, 0.0];
        let s = CubicSpline::clamped(&t, &y, 1.0, -0.5).unwrap();
        for (k, (&tk, &yk)) in t.iter().zip(&y).enumerate() {
            assert!((s.sample(tk).p - yk).abs() < 1e-12);
            if k > 0 && k < t.len() - 1 {
                // Both neighbouring cubics evaluated at the shared knot.
                let (l, r) = (s.sample_in(k - 1, tk), s.sample_in(k, tk));
                assert!((l.p - r.p).abs() < 1e-12 && (l.v - r.v).abs() < 1e-12 && (l.a - r.a).abs() < 1e-11);
            }
        }
        assert!((s.sample(0.0).v - 1.0).abs() < 1e-12);
        assert!((s.sample(4.0).v + 0.5).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_knots() {
        assert_eq!(CubicSpline::clamped(&[0.0], &[1.0], 0.0, 0.0), Err(SplineError::TooFewKnots(1)));
        assert_eq!(CubicSpline::clamped(&[0.0, 0.0], &[1.0, 2.0], 0.0, 0.0), Err(SplineError::BadTimes(1)));
        assert!(CubicSpline::clamped(&[0.0, f64::NAN], &[1.0, 2.0], 0.0, 0.0).is_err());
        assert!(matches!(
            CubicSpline::clamped(&[0.0, 1.0], &[1.0], 0.0, 0.0),
            Err(SplineError::LengthMismatch { .. })
        ));
    }
}
