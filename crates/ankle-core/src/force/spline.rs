//! Natural cubic interpolating spline with C¹ linear extrapolation.

use serde::{Deserialize, Serialize};

use crate::cpu::mul_add;
use crate::error::{AnkleError, Result};

/// Natural cubic spline through `(x[i], y[i])`.
///
/// Inside the knot range it is the usual C² cubic with zero second derivative at both
/// ends; outside it continues as a straight line with the end slope, so the function is
/// C¹ on all of ℝ. Evaluation allocates nothing and finds the interval by binary search.
/// Serialises as its knots `{x, y}` only; deserialising validates them and rebuilds the
/// second derivatives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SplineKnots", into = "SplineKnots")]
pub struct NaturalCubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots (zero at both ends).
    m: Vec<f64>,
    /// Per interval i, its left knot x[i] and the cubic `c0 + c1 t + c2 t² + c3 t³` in
    /// t = x − x[i] (value-only path; one lookup per evaluation).
    cubic: Vec<[f64; 5]>,
    /// Slopes of the linear extrapolation below the first and above the last knot.
    end_slopes: [f64; 2],
    /// The knots padded with +∞ to [`LANE_KNOTS`] (when there are at most that many), for the
    /// lane kernel's fixed-size knot count.
    lane_knots: Option<[f64; LANE_KNOTS]>,
}

/// Knots the lane kernel counts in a fixed-size, fully unrolled loop.
const LANE_KNOTS: usize = 16;

/// The serialised form of a spline: its knots.
#[derive(Serialize, Deserialize)]
struct SplineKnots {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl TryFrom<SplineKnots> for NaturalCubicSpline {
    type Error = AnkleError;
    fn try_from(k: SplineKnots) -> Result<Self> {
        Self::new(k.x, k.y)
    }
}

impl From<NaturalCubicSpline> for SplineKnots {
    fn from(s: NaturalCubicSpline) -> Self {
        Self { x: s.x, y: s.y }
    }
}

impl NaturalCubicSpline {
    /// Builds the spline; knots must be finite, strictly increasing and at least two.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        if x.len() != y.len() {
            return Err(AnkleError::model(
                "spline",
                format!(
                    "{} knot abscissae but {} ordinates; they must pair up",
                    x.len(),
                    y.len()
                ),
            ));
        }
        if x.len() < 2 {
            return Err(AnkleError::model(
                "spline.x",
                format!("a spline needs at least 2 knots, got {}", x.len()),
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(AnkleError::model(
                format!("spline.x[{i}]"),
                format!("knot abscissa must be finite, got {}", x[i]),
            ));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(AnkleError::model(
                format!("spline.y[{i}]"),
                format!("knot ordinate must be finite, got {}", y[i]),
            ));
        }
        if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
            return Err(AnkleError::model(
                format!("spline.x[{i}]"),
                format!(
                    "knots must be strictly increasing, but x[{}] = {} follows x[{}] = {}",
                    i,
                    x[i],
                    i - 1,
                    x[i - 1]
                ),
            ));
        }
        let m = natural_second_derivatives(&x, &y);
        let cubic = x
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let h = w[1] - w[0];
                let slope = (y[i + 1] - y[i]) / h - h * (2.0 * m[i] + m[i + 1]) / 6.0;
                [w[0], y[i], slope, 0.5 * m[i], (m[i + 1] - m[i]) / (6.0 * h)]
            })
            .collect();
        let lane_knots = (x.len() <= LANE_KNOTS)
            .then(|| std::array::from_fn(|i| x.get(i).copied().unwrap_or(f64::INFINITY)));
        let mut spline = Self {
            x,
            y,
            m,
            cubic,
            end_slopes: [0.0; 2],
            lane_knots,
        };
        spline.end_slopes = [spline.slope_at_first(), spline.slope_at_last()];
        Ok(spline)
    }

    /// Knot abscissae.
    pub fn knots_x(&self) -> &[f64] {
        &self.x
    }

    /// Knot ordinates.
    pub fn knots_y(&self) -> &[f64] {
        &self.y
    }

    /// Second derivatives of the spline at the knots.
    pub fn second_derivatives(&self) -> &[f64] {
        &self.m
    }

    /// Value at `x` (Horner on the interval's cubic: cheaper than [`Self::eval_d`]).
    pub fn eval(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        let n = self.x.len();
        let (x0, xn) = (self.x[0], self.x[n - 1]);
        if x <= x0 {
            return mul_add(self.end_slope_left(), x - x0, self.y[0]);
        }
        if x >= xn {
            return mul_add(self.end_slope_right(), x - xn, self.y[n - 1]);
        }
        let i = self.x.partition_point(|&k| k <= x) - 1;
        let [xi, c0, c1, c2, c3] = self.cubic[i];
        let t = x - xi;
        mul_add(t, mul_add(t, mul_add(t, c3, c2), c1), c0)
    }

    /// Value and first derivative at `x`.
    pub fn eval_d(&self, x: f64) -> (f64, f64) {
        if x.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        let n = self.x.len();
        let (x0, xn) = (self.x[0], self.x[n - 1]);
        if x <= x0 {
            let s = self.end_slope_left();
            return (self.y[0] + s * (x - x0), s);
        }
        if x >= xn {
            let s = self.end_slope_right();
            return (self.y[n - 1] + s * (x - xn), s);
        }
        // First knot strictly greater than x, so x lies in [x[i], x[i+1]).
        let i = self.x.partition_point(|&k| k <= x) - 1;
        let h = self.x[i + 1] - self.x[i];
        let a = (self.x[i + 1] - x) / h;
        let b = (x - self.x[i]) / h;
        let (mi, mj) = (self.m[i], self.m[i + 1]);
        let value = a * self.y[i]
            + b * self.y[i + 1]
            + ((a * a * a - a) * mi + (b * b * b - b) * mj) * h * h / 6.0;
        let slope = (self.y[i + 1] - self.y[i]) / h
            + ((1.0 - 3.0 * a * a) * mi + (3.0 * b * b - 1.0) * mj) * h / 6.0;
        (value, slope)
    }

    /// [`Self::eval`] in every lane, bit for bit: the interval comes from counting the knots
    /// at or below x (what the binary search finds), so the lanes need no branches.
    #[inline(always)]
    pub fn eval_lanes<const L: usize>(&self, x: [f64; L]) -> [f64; L] {
        let n = self.x.len();
        // Counted in doubles: a compare-and-add per knot and lane, which vectorises.
        let count = match &self.lane_knots {
            Some(knots) => count_fixed(knots, x),
            None => {
                let mut count = [0.0f64; L];
                for &k in &self.x {
                    for i in 0..L {
                        count[i] += if x[i] >= k { 1.0 } else { 0.0 };
                    }
                }
                count
            }
        };
        let (x0, xn) = (self.x[0], self.x[n - 1]);
        let (y0, yn) = (self.y[0], self.y[n - 1]);
        let (left, right) = (self.end_slope_left(), self.end_slope_right());
        let last = n as i64 - 1;
        let mut out = [0.0; L];
        for i in 0..L {
            let v = x[i];
            // SAFETY: the count is a whole number in [0, max(n, LANE_KNOTS)], so it converts
            // exactly (one instruction instead of `as`'s saturating conversion).
            let count = unsafe { count[i].to_int_unchecked::<i64>() };
            // NaN counts no knot: interval 0, and the value stays NaN.
            let k = (count.clamp(1, last) - 1) as usize;
            let [xk, c0, c1, c2, c3] = self.cubic[k];
            let t = v - xk;
            let inner = mul_add(t, mul_add(t, mul_add(t, c3, c2), c1), c0);
            let below = mul_add(left, v - x0, y0);
            let above = mul_add(right, v - xn, yn);
            let v_in = if v >= xn { above } else { inner };
            out[i] = if v <= x0 { below } else { v_in };
        }
        out
    }

    #[inline]
    fn end_slope_left(&self) -> f64 {
        self.end_slopes[0]
    }

    #[inline]
    fn end_slope_right(&self) -> f64 {
        self.end_slopes[1]
    }

    fn slope_at_first(&self) -> f64 {
        let h = self.x[1] - self.x[0];
        (self.y[1] - self.y[0]) / h - h * (2.0 * self.m[0] + self.m[1]) / 6.0
    }

    fn slope_at_last(&self) -> f64 {
        let n = self.x.len();
        let h = self.x[n - 1] - self.x[n - 2];
        (self.y[n - 1] - self.y[n - 2]) / h + h * (self.m[n - 2] + 2.0 * self.m[n - 1]) / 6.0
    }
}

/// Solves the tridiagonal system for the knot second derivatives with M₀ = Mₙ = 0.
fn natural_second_derivatives(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Thomas algorithm on the interior unknowns M₁..M_{n−2}; diagonally dominant, no pivoting needed.
    let mut c_prime = vec![0.0; n];
    let mut d_prime = vec![0.0; n];
    for i in 1..n - 1 {
        let h0 = x[i] - x[i - 1];
        let h1 = x[i + 1] - x[i];
        let sub = h0 / 6.0;
        let diag = (h0 + h1) / 3.0;
        let sup = h1 / 6.0;
        let rhs = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        let denom = diag - sub * c_prime[i - 1];
        c_prime[i] = sup / denom;
        d_prime[i] = (rhs - sub * d_prime[i - 1]) / denom;
    }
    for i in (1..n - 1).rev() {
        m[i] = d_prime[i] - c_prime[i] * m[i + 1];
    }
    m
}

/// Knots at or below x in every lane, in four partial counts (exact: small whole numbers) so
/// the additions form four short chains instead of one long one; +∞ padding counts nothing
/// (except at x = +∞, which lands above the last knot either way).
#[inline(always)]
fn count_fixed<const L: usize>(knots: &[f64; LANE_KNOTS], x: [f64; L]) -> [f64; L] {
    let mut partial = [[0.0f64; L]; 4];
    for q in 0..LANE_KNOTS / 4 {
        for (j, p) in partial.iter_mut().enumerate() {
            let k = knots[4 * q + j];
            for i in 0..L {
                p[i] += if x[i] >= k { 1.0 } else { 0.0 };
            }
        }
    }
    std::array::from_fn(|i| (partial[0][i] + partial[1][i]) + (partial[2][i] + partial[3][i]))
}
