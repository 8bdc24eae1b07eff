//! Explicit Dormand–Prince 5(4) after Hairer's DOPRI5: FSAL, PI step control with Lund
//! stabilisation, Hairer's initial step, and Shampine's 4th-order dense output.

use super::{
    all_finite, failure, fit_step, float_below, h_floor, validate, Course, Integrator, OdeSystem,
    Options, Problem, Stats, Switches,
};
use crate::error::{IntegrationFailure, Result};

const C2: f64 = 0.2;
const C3: f64 = 0.3;
const C4: f64 = 0.8;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 0.2;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// Lund stabilisation of the PI controller. Hairer's default 0.04 let steps at the stability
/// boundary (most of the ankle's steps: its fibres are stiff) alternate between accepted and
/// rejected: case (b) on imported gait2392 at rtol 1e-2 took 39,617 RHS; with 0.08 (within
/// his suggested range, ≤ 0.1) 3,843, and 3,600 → 3,007 at 1e-3 (docs/decisions.md).
const BETA: f64 = 0.08;
/// |hλ| at DOPRI5's stability boundary on the negative real axis: no step is proposed beyond
/// it ([`Dopri5::stiffness`]). Case (c) at rtol 1e-3 took 18,548 RHS without this cap
/// (steps grown past the boundary, then rejected), 4,274 with it, as at 1e-5.
const STABILITY_LIMIT: f64 = 3.3;
/// From this relative tolerance on, a step with |hλ| beyond [`UNSTABLE_H_LAMBDA`] is rejected
/// whatever its error estimate: at rtol 0.1 the estimate accepted unstable steps (every
/// random-excitation run on gait2392 blew up) and at 1e-2 it doubled the median error.
const LOOSE_RTOL: f64 = 1e-2;
const UNSTABLE_H_LAMBDA: f64 = 6.0;
/// Consecutive non-finite stages (each followed by h/10) before giving up.
const MAX_NONFINITE: usize = 5;

/// DOPRI5 workspace for one dimension; reusable across solves, allocation-free while stepping.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    n: usize,
    y: Vec<f64>,
    ynew: Vec<f64>,
    ys: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    /// Dense-output coefficients r1..r5, 5n values.
    rc: Vec<f64>,
    /// Each component's absolute tolerance (`atol` times [`OdeSystem::tolerance_scales`]).
    atol: Vec<f64>,
    yout: Vec<f64>,
}

impl Dopri5 {
    pub fn new(dim: usize) -> Self {
        let v = || vec![0.0; dim];
        Self {
            n: dim,
            y: v(),
            ynew: v(),
            ys: v(),
            k1: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            k5: v(),
            k6: v(),
            k7: v(),
            rc: vec![0.0; 5 * dim],
            atol: v(),
            yout: v(),
        }
    }

    /// Hairer's HINIT: an explicit Euler probe sizes the first step for order 5.
    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        hmax: f64,
        o: &Options,
    ) -> f64 {
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..self.n {
            let sk = self.atol[i] + o.rtol * self.y[i].abs();
            dnf += (self.k1[i] / sk).powi(2);
            dny += (self.y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(hmax);
        for i in 0..self.n {
            self.ys[i] = self.y[i] + h * self.k1[i];
        }
        sys.rhs(t + h, &self.ys, &mut self.k2);
        let mut der2 = 0.0;
        for i in 0..self.n {
            let sk = self.atol[i] + o.rtol * self.y[i].abs();
            der2 += ((self.k2[i] - self.k1[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.abs().max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        let hh = (100.0 * h).min(h1).min(hmax);
        // A non-finite probe leaves the first guess; the step control copes with the rest.
        if hh.is_finite() && hh > 0.0 {
            hh
        } else {
            h
        }
    }

    /// Hairer's stiffness estimate |hλ| ≈ h‖f(ynew) − f(y6)‖ / ‖ynew − y6‖ of the step just
    /// computed (y6 the sixth stage's state); `None` when the two states coincide.
    fn stiffness(&self, h: f64) -> Option<f64> {
        let n = self.n;
        let (k6, k7, ys, yn) = (&self.k6[..n], &self.k7[..n], &self.ys[..n], &self.ynew[..n]);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            num += (k7[i] - k6[i]).powi(2);
            den += (yn[i] - ys[i]).powi(2);
        }
        let hlamb = h * (num / den).sqrt();
        (den > 0.0 && hlamb > 0.0 && hlamb.is_finite()).then_some(hlamb)
    }

    /// Fills `yout` with the dense output at `t` in the last step [t_old, t_old + h].
    fn dense(&mut self, t: f64, t_old: f64, h: f64) {
        dense_into(&self.rc, self.n, t, t_old, h, &mut self.yout);
    }
}

/// The continuous extension of the step (t_old, h) stored in `rc`, at t, into `out`.
fn dense_into(rc: &[f64], n: usize, t: f64, t_old: f64, h: f64, out: &mut [f64]) {
    let th = (t - t_old) / h;
    let th1 = 1.0 - th;
    for i in 0..n {
        out[i] = rc[i]
            + th * (rc[n + i] + th1 * (rc[2 * n + i] + th * (rc[3 * n + i] + th1 * rc[4 * n + i])));
    }
}

impl Integrator for Dopri5 {
    fn integrate_observing<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        problem: &Problem<'_>,
        o: &Options,
        observe: &mut super::Observer<'_, S>,
    ) -> Result<Stats> {
        let n = sys.dim();
        validate(n, problem, o)?;
        if self.n != n {
            *self = Self::new(n);
        }
        let mut stats = Stats::default();
        sys.tolerance_scales(&mut self.atol);
        self.atol.iter_mut().for_each(|a| *a *= o.atol);
        let mut course = Course::new(problem, super::stops_at_knots(problem, o));
        let mut t = problem.t0;
        self.y.copy_from_slice(problem.y0);
        while let Some((k, tk)) = course.due(t) {
            observe(sys, k, tk, &self.y);
            course.done();
        }
        if course.finished() {
            return Ok(stats);
        }

        self.restart_fsal(sys, t, &mut stats)?;
        let mut target = course.target(t);
        let mut h = match o.h_init {
            Some(h) => h,
            None => {
                stats.rhs_evals += 1;
                self.initial_step(sys, t, o.h_max.min(target - t), o)
            }
        }
        .max(o.h_min);

        let mut switches = Switches::new(sys, super::locates_kinks(o.rtol));
        switches.start(sys, t, &self.y);
        // A stop just past a located kink (cleared when a step lands there).
        let mut event_target: Option<f64> = None;
        let mut facold: f64 = 1e-4;
        let mut reject = false;
        let mut nonfinite = 0usize;
        let mut last_nonfinite = false;
        loop {
            let (hh, lands) = fit_step(t, h, o.h_max, event_target.unwrap_or(target));
            let at_event = lands && event_target.is_some();
            let stop = event_target.unwrap_or(target);
            h = hh;
            if !lands && h < h_floor(t, o) {
                let why = if last_nonfinite {
                    IntegrationFailure::NonFiniteState
                } else {
                    IntegrationFailure::StepSizeUnderflow
                };
                return Err(failure(t, &self.y, why));
            }
            if stats.steps >= o.max_steps {
                return Err(failure(t, &self.y, IntegrationFailure::TooManySteps));
            }
            if sys.cancelled() {
                return Err(failure(t, &self.y, IntegrationFailure::Cancelled));
            }
            stats.steps += 1;
            let t_new = if lands { stop } else { t + h };
            // End-point stages of a step that lands on a knot see the left limit of f.
            let t_last = if lands && course.is_knot(stop) {
                float_below(stop)
            } else {
                t_new
            };

            let ok = self.stages(sys, t, h, t_last, &mut stats);
            if !ok {
                stats.rejected += 1;
                nonfinite += 1;
                if nonfinite > MAX_NONFINITE {
                    return Err(failure(t, &self.y, IntegrationFailure::NonFiniteState));
                }
                last_nonfinite = true;
                reject = true;
                h /= 10.0;
                continue;
            }

            let (err, mut hnew) = match self.judge(h, hh, o.rtol, facold) {
                Verdict::Accept { err, h_next } => (err, h_next),
                Verdict::Retry { h: h_retry, error } => {
                    stats.rejected += 1;
                    reject = true;
                    // An error-test failure is a finite one; a stability retry keeps the reason.
                    last_nonfinite &= !error;
                    h = h_retry;
                    continue;
                }
            };
            self.store_dense(h);
            if switches.changed(sys, t_new, &self.ynew) && !at_event {
                // A kink inside the step: redo it up to just past the first one.
                let (rc, n) = (&self.rc, n);
                let mut dense = |tm: f64, out: &mut [f64]| dense_into(rc, n, tm, t, h, out);
                if let Some(tb) = switches.locate(sys, t, t_new, &mut dense, &mut stats) {
                    stats.rejected += 1;
                    event_target = Some(tb);
                    h = tb - t;
                    continue;
                }
            }
            switches.advance();
            event_target = None;
            facold = err.max(1e-4);
            stats.accepted += 1;
            let t_old = t;
            t = t_new;
            std::mem::swap(&mut self.y, &mut self.ynew);
            std::mem::swap(&mut self.k1, &mut self.k7);
            self.observe_due(sys, &mut course, observe, (t_old, t, h));
            if course.finished() {
                return Ok(stats);
            }
            if lands && course.is_knot(t) {
                // The right-hand side may jump here: restart FSAL from the right limit.
                self.restart_fsal(sys, t, &mut stats)?;
            }
            target = course.target(t);
            hnew = hnew.min(o.h_max);
            if reject {
                hnew = hnew.min(h);
            }
            reject = false;
            nonfinite = 0;
            last_nonfinite = false;
            h = hnew;
        }
    }
}

/// What the error and stability tests make of a computed step.
enum Verdict {
    /// Accept it; `h_next` is the controller's next step size.
    Accept { err: f64, h_next: f64 },
    /// Redo it with step `h`; `error`: the error test failed (else the stability test).
    Retry { h: f64, error: bool },
}

impl Dopri5 {
    /// The error test with Lund's PI controller (Hairer's DOPRI5), then the stiffness test:
    /// outside the stability region a loose relative test would accept a growing state.
    /// `h_fitted`: the step before any cut, `facold`: the previous accepted error (≥ 1e-4).
    fn judge(&self, h: f64, h_fitted: f64, rtol: f64, facold: f64) -> Verdict {
        let expo1 = 0.2 - BETA * 0.75;
        let err = self.error_norm(h, rtol);
        let fac11 = err.powf(expo1);
        let fac = (fac11 / facold.powf(BETA) / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
        let mut h_next = h / fac;
        if err.is_nan() || err > 1.0 {
            let mut h = h / (fac11 / SAFE).min(1.0 / FAC_MIN);
            if !h.is_finite() {
                h = h_fitted / 10.0;
            }
            return Verdict::Retry { h, error: true };
        }
        if let Some(hlamb) = self.stiffness(h) {
            if rtol >= LOOSE_RTOL && hlamb > UNSTABLE_H_LAMBDA {
                return Verdict::Retry {
                    h: h * (STABILITY_LIMIT / hlamb),
                    error: false,
                };
            }
            h_next = h_next.min(h * STABILITY_LIMIT / hlamb);
        }
        Verdict::Accept { err, h_next }
    }

    /// k1 = f(t, y) (first-same-as-last restarted); a non-finite value ends the run.
    fn restart_fsal<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        stats: &mut Stats,
    ) -> Result<()> {
        sys.rhs(t, &self.y, &mut self.k1);
        stats.rhs_evals += 1;
        if !all_finite(&self.k1) {
            return Err(failure(t, &self.y, IntegrationFailure::NonFiniteState));
        }
        Ok(())
    }

    /// The RMS of the embedded error estimate of the step just computed, scaled by the tolerances.
    fn error_norm(&self, h: f64, rtol: f64) -> f64 {
        let n = self.n;
        let mut err = 0.0;
        let (k1, k3, k4) = (&self.k1[..n], &self.k3[..n], &self.k4[..n]);
        let (k5, k6, k7) = (&self.k5[..n], &self.k6[..n], &self.k7[..n]);
        let (y, ynew, atol) = (&self.y[..n], &self.ynew[..n], &self.atol[..n]);
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = atol[i] + rtol * y[i].abs().max(ynew[i].abs());
            err += (e / sk).powi(2);
        }
        (err / n.max(1) as f64).sqrt()
    }

    /// Hands every output time of the accepted step (t_old, t = t_old + h) to `observe`.
    fn observe_due<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        course: &mut Course<'_>,
        observe: &mut super::Observer<'_, S>,
        (t_old, t, h): (f64, f64, f64),
    ) {
        while let Some((k, tk)) = course.due(t) {
            if tk == t {
                observe(sys, k, tk, &self.y);
            } else {
                self.dense(tk, t_old, h);
                observe(sys, k, tk, &self.yout);
            }
            course.done();
        }
    }

    /// Stages 2..7 of one step from (t, y, k1); false if any value is non-finite.
    fn stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        t_last: f64,
        st: &mut Stats,
    ) -> bool {
        let n = self.n;
        // Slices of one length: no bounds checks, and the loops vectorise.
        let (y, ys) = (&self.y[..n], &mut self.ys[..n]);
        let (k1, k2, k3, k4, k5, k6, k7) = (
            &self.k1[..n],
            &mut self.k2[..n],
            &mut self.k3[..n],
            &mut self.k4[..n],
            &mut self.k5[..n],
            &mut self.k6[..n],
            &mut self.k7[..n],
        );
        for i in 0..n {
            ys[i] = y[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, ys, k2);
        st.rhs_evals += 1;
        if !all_finite(k2) {
            return false;
        }
        for i in 0..n {
            ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, ys, k3);
        st.rhs_evals += 1;
        if !all_finite(k3) {
            return false;
        }
        for i in 0..n {
            ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, ys, k4);
        st.rhs_evals += 1;
        if !all_finite(k4) {
            return false;
        }
        for i in 0..n {
            ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, ys, k5);
        st.rhs_evals += 1;
        if !all_finite(k5) {
            return false;
        }
        for i in 0..n {
            ys[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t_last, ys, k6);
        st.rhs_evals += 1;
        if !all_finite(k6) {
            return false;
        }
        let yn = &mut self.ynew[..n];
        for i in 0..n {
            yn[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        if !all_finite(yn) {
            return false;
        }
        sys.rhs(t_last, yn, k7);
        st.rhs_evals += 1;
        all_finite(k7)
    }

    /// Shampine's continuous extension coefficients for the step just computed.
    fn store_dense(&mut self, h: f64) {
        let n = self.n;
        let (r0, rest) = self.rc[..5 * n].split_at_mut(n);
        let (r1, rest) = rest.split_at_mut(n);
        let (r2, rest) = rest.split_at_mut(n);
        let (r3, r4) = rest.split_at_mut(n);
        let (k1, k3, k4) = (&self.k1[..n], &self.k3[..n], &self.k4[..n]);
        let (k5, k6, k7) = (&self.k5[..n], &self.k6[..n], &self.k7[..n]);
        let (y, ynew) = (&self.y[..n], &self.ynew[..n]);
        for i in 0..n {
            let ydiff = ynew[i] - y[i];
            let bspl = h * k1[i] - ydiff;
            r0[i] = y[i];
            r1[i] = ydiff;
            r2[i] = bspl;
            r3[i] = ydiff - h * k7[i] - bspl;
            r4[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }
}
