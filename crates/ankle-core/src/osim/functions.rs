//! OpenSim functions the import evaluates (SimmSpline as OpenSim computes it, constants, lines).

use super::*;

/// OpenSim's SimmSpline: cubic spline with Forsythe-Malcolm-Moler end conditions (the third
/// derivative at each end matches the cubic through the four end points), as
/// `SimmSpline::calcCoefficients` and `tools/build_model.py::simm_spline`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimmSpline {
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) c: Vec<f64>,
    pub(super) d: Vec<f64>,
}

impl SimmSpline {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        let n = x.len();
        if n != y.len() {
            return Err(err("SimmSpline: x and y differ in length"));
        }
        if n < 2 {
            return Err(err("SimmSpline with fewer than 2 points"));
        }
        if x.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(err("SimmSpline: x must increase strictly"));
        }
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        if n < 4 {
            // OpenSim: fewer than 4 points is a linear (n = 2) or parabolic (n = 3) fit; we keep
            // piecewise-linear for both (no gait model uses them).
            for i in 0..n - 1 {
                b[i] = (y[i + 1] - y[i]) / (x[i + 1] - x[i]);
            }
            b[n - 1] = b[n - 2];
            return Ok(Self { x, y, b, c, d });
        }
        let m = n - 1;
        d[0] = x[1] - x[0];
        c[1] = (y[1] - y[0]) / d[0];
        for i in 1..m {
            d[i] = x[i + 1] - x[i];
            b[i] = 2.0 * (d[i - 1] + d[i]);
            c[i + 1] = (y[i + 1] - y[i]) / d[i];
            c[i] = c[i + 1] - c[i];
        }
        b[0] = -d[0];
        b[m] = -d[n - 2];
        c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0]);
        c[m] = c[n - 2] / (x[m] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4]);
        c[0] = c[0] * d[0] * d[0] / (x[3] - x[0]);
        c[m] = -c[m] * d[n - 2] * d[n - 2] / (x[m] - x[n - 4]);
        for i in 1..n {
            let t = d[i - 1] / b[i - 1];
            b[i] -= t * d[i - 1];
            c[i] -= t * c[i - 1];
        }
        c[m] /= b[m];
        for i in (0..n - 1).rev() {
            c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
        }
        b[m] = (y[m] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[m]);
        for i in 0..m {
            b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
            d[i] = (c[i + 1] - c[i]) / d[i];
            c[i] *= 3.0;
        }
        c[m] *= 3.0;
        d[m] = d[n - 2];
        Ok(Self { x, y, b, c, d })
    }

    /// Value at `t`; outside the knots, the end cubic is extended (as OpenSim does).
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        let i = self.x.partition_point(|&xi| xi < t).clamp(1, n - 1) - 1;
        let dx = t - self.x[i];
        self.y[i] + dx * (self.b[i] + dx * (self.c[i] + dx * self.d[i]))
    }
}

#[derive(Debug, Clone)]
pub(super) enum Func {
    Constant(f64),
    Linear(f64, f64),
    Spline(SimmSpline),
    Scaled(Box<Func>, f64),
}

impl Func {
    pub(super) fn eval(&self, q: f64) -> f64 {
        match self {
            Func::Constant(v) => *v,
            Func::Linear(a, b) => a * q + b,
            Func::Spline(s) => s.eval(q),
            Func::Scaled(f, s) => s * f.eval(q),
        }
    }
    pub(super) fn is_zero_constant(&self) -> bool {
        matches!(self, Func::Constant(v) if *v == 0.0)
    }
}

pub(super) fn parse_func(n: Node) -> Result<Func> {
    match n.tag_name().name() {
        "Constant" => Ok(Func::Constant(float(n, "value")?)),
        "LinearFunction" => {
            let c = floats_of(n, "coefficients")?;
            if c.len() != 2 {
                return Err(err("LinearFunction needs two coefficients"));
            }
            Ok(Func::Linear(c[0], c[1]))
        }
        "SimmSpline" | "NaturalCubicSpline" => {
            if n.tag_name().name() == "NaturalCubicSpline" {
                return Err(err("NaturalCubicSpline functions are not supported"));
            }
            Ok(Func::Spline(SimmSpline::new(
                floats_of(n, "x")?,
                floats_of(n, "y")?,
            )?))
        }
        "MultiplierFunction" => {
            let inner = child(n, "function")
                .and_then(|f| f.children().find(|c| c.is_element()))
                .ok_or_else(|| err("MultiplierFunction without a function"))?;
            let scale = float(n, "scale").unwrap_or(1.0);
            Ok(Func::Scaled(Box::new(parse_func(inner)?), scale))
        }
        other => Err(err(format!("unsupported function class {other}"))),
    }
}
