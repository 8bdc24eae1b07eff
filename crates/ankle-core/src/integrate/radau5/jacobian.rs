//! Radau's Jacobian: the system's own or forward differences, and its finiteness check.

use super::super::{all_finite, OdeSystem, Stats};
use super::Radau5;

/// True if every entry is finite: v·0 is 0 for a finite v and NaN otherwise, summed in 16
/// independent lanes: the pass vectorises, and its four vector sums do not wait on one
/// another (one chain of 400 dependent adds over a 40×40 Jacobian took ~0.6 µs).
#[inline(always)]
fn finite_sum_is_zero(v: &[f64]) -> bool {
    const LANES: usize = 16;
    let mut acc = [0.0f64; LANES];
    let chunks = v.chunks_exact(LANES);
    let rest: f64 = chunks.remainder().iter().map(|x| x * 0.0).sum();
    for c in chunks {
        for k in 0..LANES {
            acc[k] += c[k] * 0.0;
        }
    }
    acc.iter().sum::<f64>() + rest == 0.0
}

impl Radau5 {
    crate::simd::dispatch! {
        /// Whether every entry of the Jacobian is finite (in the AVX2 build, four vector sums).
        fn jacobian_is_finite(&self: Radau5, simd) -> bool => jacobian_is_finite_portable
    }

    #[inline(always)]
    fn jacobian_is_finite_portable(&self) -> bool {
        finite_sum_is_zero(self.jac.as_slice())
    }

    /// df/dy at (x, y): analytic if the system offers it, else forward differences.
    /// False if the Jacobian has non-finite entries.
    pub(super) fn jacobian<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        x: f64,
        st: &mut Stats,
    ) -> bool {
        st.jacobian_evals += 1;
        if sys.jacobian(x, &self.y, &self.y0, &mut self.jac) {
            return self.jacobian_is_finite(self.simd);
        }
        for j in 0..self.n {
            let ysafe = self.y[j];
            let mut delt = (f64::EPSILON * ysafe.abs().max(1e-5)).sqrt();
            self.y[j] = ysafe + delt;
            sys.rhs(x, &self.y, &mut self.tmp);
            st.rhs_evals += 1;
            if !all_finite(&self.tmp) {
                // As RADAU5 does: try the other side before giving up.
                delt = -delt;
                self.y[j] = ysafe + delt;
                sys.rhs(x, &self.y, &mut self.tmp);
                st.rhs_evals += 1;
            }
            self.y[j] = ysafe;
            for i in 0..self.n {
                self.jac[(i, j)] = (self.tmp[i] - self.y0[i]) / delt;
            }
            if !all_finite(&self.tmp) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_check_sees_every_entry() {
        for n in [0usize, 1, 5, 8, 1600, 1603] {
            let mut v: Vec<f64> = (0..n).map(|i| i as f64 * 1e300).collect();
            assert!(finite_sum_is_zero(&v));
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for at in [0, n / 2, n.saturating_sub(1)] {
                    if n == 0 {
                        continue;
                    }
                    let keep = v[at];
                    v[at] = bad;
                    assert!(!finite_sum_is_zero(&v), "n {n}, {bad} at {at}");
                    v[at] = keep;
                }
            }
        }
    }
}
