//! Piecewise-linear input tables: muscle excitations and the external moment over time.

use crate::error::{AnkleError, Result};

/// Inputs of a forward simulation, sampled at `times` and interpolated linearly between them
/// (held constant outside). Row-major: `excitation[k * n_muscles + m]`, `moment[k * 3 + i]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Inputs {
    pub times: Vec<f64>,
    pub n_muscles: usize,
    /// Excitation u ∈ [0, 1] of every muscle at every time (empty: all zero).
    pub excitation: Vec<f64>,
    /// External moment on the foot (N·m), anatomical axes of `O` (x DF+, y inv+, z add+)
    /// (empty: zero).
    pub moment: Vec<f64>,
}

impl Inputs {
    /// No excitation and no moment.
    pub fn none(n_muscles: usize) -> Inputs {
        Inputs {
            times: vec![0.0],
            n_muscles,
            excitation: vec![],
            moment: vec![],
        }
    }

    /// Constant excitations and moment.
    pub fn constant(excitation: &[f64], moment: [f64; 3]) -> Inputs {
        Inputs {
            times: vec![0.0],
            n_muscles: excitation.len(),
            excitation: excitation.to_vec(),
            moment: moment.to_vec(),
        }
    }

    /// One sample time: the same inputs at every t.
    pub fn is_constant(&self) -> bool {
        self.times.len() == 1
    }

    /// Check shapes, finiteness and ranges; errors name the field and index.
    pub fn validate(&self, n_muscles: usize) -> Result<()> {
        if self.n_muscles != n_muscles {
            return Err(AnkleError::input(
                "excitation",
                format!(
                    "has {} muscle columns, the model has {n_muscles} muscles",
                    self.n_muscles
                ),
            ));
        }
        if self.times.is_empty() {
            return Err(AnkleError::input("time", "needs at least one sample"));
        }
        for (k, t) in self.times.iter().enumerate() {
            if !t.is_finite() {
                return Err(AnkleError::input(format!("time[{k}]"), "not finite"));
            }
            if k > 0 && *t <= self.times[k - 1] {
                return Err(AnkleError::input(
                    format!("time[{k}]"),
                    format!(
                        "times must increase strictly ({} after {})",
                        t,
                        self.times[k - 1]
                    ),
                ));
            }
        }
        let nt = self.times.len();
        if !self.excitation.is_empty() {
            if self.excitation.len() != nt * n_muscles {
                return Err(AnkleError::input(
                    "excitation",
                    format!(
                        "has {} values, expected {nt} times × {n_muscles} muscles",
                        self.excitation.len()
                    ),
                ));
            }
            for (i, u) in self.excitation.iter().enumerate() {
                if !u.is_finite() || !(0.0..=1.0).contains(u) {
                    return Err(AnkleError::input(
                        format!(
                            "excitation[{}, {}]",
                            i / n_muscles.max(1),
                            i % n_muscles.max(1)
                        ),
                        format!("must be in [0, 1] (got {u})"),
                    ));
                }
            }
        }
        if !self.moment.is_empty() {
            if self.moment.len() != nt * 3 {
                return Err(AnkleError::input(
                    "moment",
                    format!(
                        "has {} values, expected {nt} times × 3 axes",
                        self.moment.len()
                    ),
                ));
            }
            for (i, m) in self.moment.iter().enumerate() {
                if !m.is_finite() {
                    return Err(AnkleError::input(
                        format!("moment[{}, {}]", i / 3, i % 3),
                        format!("not finite (got {m})"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Sample times where some input changes slope: the integrators stop there. Samples on a
    /// straight line (for instance constant inputs given at every output time) are not kinks.
    pub fn knots(&self) -> Vec<f64> {
        let n = self.times.len();
        let nm = self.n_muscles;
        let mut out = Vec::new();
        for k in 1..n.saturating_sub(1) {
            let (t0, t1, t2) = (self.times[k - 1], self.times[k], self.times[k + 1]);
            let bends = |v: &[f64], width: usize, c: usize| {
                let (a, b, d) = (
                    v[(k - 1) * width + c],
                    v[k * width + c],
                    v[(k + 1) * width + c],
                );
                let s1 = (b - a) / (t1 - t0);
                let s2 = (d - b) / (t2 - t1);
                (s2 - s1).abs() > 1e-12 * (1.0 + s1.abs().max(s2.abs()))
            };
            let exc =
                !self.excitation.is_empty() && (0..nm).any(|c| bends(&self.excitation, nm, c));
            let mom = !self.moment.is_empty() && (0..3).any(|c| bends(&self.moment, 3, c));
            if exc || mom {
                out.push(t1);
            }
        }
        out
    }

    /// Interval index and weight for time `t` (hold outside the table).
    #[inline]
    fn locate(&self, t: f64) -> (usize, usize, f64) {
        let ts = &self.times;
        let n = ts.len();
        if n == 1 || t <= ts[0] {
            return (0, 0, 0.0);
        }
        if t >= ts[n - 1] {
            return (n - 1, n - 1, 0.0);
        }
        let k = ts.partition_point(|&x| x <= t) - 1;
        let w = (t - ts[k]) / (ts[k + 1] - ts[k]);
        (k, k + 1, w)
    }

    /// Excitations and moment at `t` into caller buffers (no allocation).
    #[inline]
    pub fn sample(&self, t: f64, excitation: &mut [f64], moment: &mut [f64; 3]) {
        let (i0, i1, w) = self.locate(t);
        let nm = self.n_muscles;
        if self.excitation.is_empty() {
            excitation.iter_mut().for_each(|u| *u = 0.0);
        } else {
            // Whole rows: no bounds check per muscle.
            let (r0, r1) = (
                &self.excitation[i0 * nm..(i0 + 1) * nm],
                &self.excitation[i1 * nm..(i1 + 1) * nm],
            );
            for ((u, &a), &b) in excitation.iter_mut().zip(r0).zip(r1) {
                *u = a + w * (b - a);
            }
        }
        if self.moment.is_empty() {
            *moment = [0.0; 3];
        } else {
            for (i, v) in moment.iter_mut().enumerate() {
                let a = self.moment[i0 * 3 + i];
                let b = self.moment[i1 * 3 + i];
                *v = a + w * (b - a);
            }
        }
    }
}
