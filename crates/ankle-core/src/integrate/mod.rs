//! Time integrators written against [`OdeSystem`]: an explicit Dormand–Prince 5(4)
//! ([`Dopri5`]) and an implicit Radau IIA of order 5 ([`Radau5`]), both after Hairer's codes.
//!
//! Both stop exactly at the problem's knots (times where the right-hand side may have a kink
//! or a jump) and report at the output times through their dense output. At a knot the step
//! ending there evaluates its end-point stages at the float just below the knot (the left
//! limit), and the next step starts from `f(knot, y)`, so a right-hand side that switches at
//! `t >= knot` is integrated without any smearing of the switch.

pub mod bordered;
pub mod dopri5;
pub mod linalg;
pub mod radau5;

pub use bordered::Structure;
pub use dopri5::Dopri5;
pub use linalg::{ComplexLu, Lu, RealLu, Singular};
pub use radau5::Radau5;

use std::fmt;
use std::str::FromStr;

use nalgebra::DMatrix;

use crate::error::{AnkleError, IntegrationFailure, Result};

/// A first-order ODE y' = f(t, y). Implementations must not allocate in `rhs`.
pub trait OdeSystem {
    fn dim(&self) -> usize;
    /// dy = f(t, y). Non-finite values in dy are detected by the integrator.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
    /// `dy[k] = f(t[k], y[k])` for the three stages of an implicit Runge–Kutta iteration,
    /// which a system may evaluate side by side; the same values as three [`Self::rhs`].
    fn rhs_stages(&mut self, t: [f64; 3], y: [&[f64]; 3], dy: [&mut [f64]; 3]) {
        for ((t, y), dy) in t.into_iter().zip(y).zip(dy) {
            self.rhs(t, y, dy);
        }
    }
    /// Optional sparsity of the Jacobian (bordered block-diagonal) for a faster LU.
    fn structure(&self) -> Option<Structure> {
        None
    }
    /// Optional analytic Jacobian df/dy into `jac` (dim×dim). Return false to let the
    /// integrator use finite differences. `jac` holds what the integration's last call left
    /// there (zero before its first), so a system with a [`Self::structure`] that writes the
    /// same entries inside it every time need not clear the rest.
    fn jacobian(&mut self, _t: f64, _y: &[f64], _f: &[f64], _jac: &mut DMatrix<f64>) -> bool {
        false
    }
    /// Number of switching functions: scalars of (t, y) whose sign changes mark kinks of f
    /// (an element going slack or taut, a force reaching its cap).
    fn n_switches(&self) -> usize {
        0
    }
    /// Values of the switching functions at (t, y). Both integrators end a step where one
    /// changes sign (located on the step's dense output), so no step straddles a kink.
    fn switches(&mut self, _t: f64, _y: &[f64], _s: &mut [f64]) {}
}

/// Whether steps stop at kinks (sign changes of the switching functions) at relative
/// tolerance `rtol`. Straddling a kink costs a local error the error estimate does not see,
/// which matters at tight tolerances: at rtol 1e-8 on the ankle model the global error
/// of DOPRI5 drops from 2.1e-7 to 2e-10-1.2e-9 and of Radau5 from 1.1e-7 to 8e-9-1.1e-8
/// (`examples/tight_probe`: rtol 0.95e-8 to 1.05e-8 against a 1e-12 reference). At ordinary
/// tolerances the kinks are many (fibre velocities cross zero often) and the straddling
/// error is below the tolerance, while stopping at each would cost 3.6× the work of one
/// simulated second at rtol 1e-5.
pub fn locates_kinks(rtol: f64) -> bool {
    rtol < 1e-6
}

/// Which integrator [`solve`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Explicit Dormand–Prince 5(4) ([`Dopri5`]).
    Rk45,
    /// Implicit Radau IIA of order 5 ([`Radau5`]), for stiff systems.
    Implicit,
}

impl FromStr for Method {
    type Err = AnkleError;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rk45" | "dopri5" => Ok(Self::Rk45),
            "implicit" | "radau5" => Ok(Self::Implicit),
            other => Err(AnkleError::input(
                "method",
                format!(
                    "unknown integration method `{other}`; expected `rk45` (alias `dopri5`) \
                     or `implicit` (alias `radau5`)"
                ),
            )),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Rk45 => "rk45",
            Self::Implicit => "implicit",
        })
    }
}

/// Tolerances and step limits shared by both integrators.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Options {
    /// Relative tolerance (Radau5 applies Hairer's internal rescaling 0.1·rtol^(2/3)).
    pub rtol: f64,
    /// Absolute tolerance, one for all components.
    pub atol: f64,
    /// First step; `None` picks it automatically.
    pub h_init: Option<f64>,
    /// Largest step.
    pub h_max: f64,
    /// Smallest step before giving up; 0 leaves only the rule h < 1e-14·max(1, |t|).
    pub h_min: f64,
    /// Maximum number of attempted steps.
    pub max_steps: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-8,
            h_init: None,
            h_max: f64::INFINITY,
            h_min: 0.0,
            max_steps: 1_000_000,
        }
    }
}

impl Options {
    /// Checks every field; the error names the offending one.
    pub fn validate(&self) -> Result<()> {
        if !self.rtol.is_finite() || self.rtol <= 0.0 {
            return Err(AnkleError::input(
                "rtol",
                format!("must be finite and > 0, got {}", self.rtol),
            ));
        }
        if self.rtol < 1e-14 {
            return Err(AnkleError::input(
                "rtol",
                format!("must be >= 1e-14, got {:e}", self.rtol),
            ));
        }
        if !self.atol.is_finite() || self.atol <= 0.0 {
            return Err(AnkleError::input(
                "atol",
                format!("must be finite and > 0, got {}", self.atol),
            ));
        }
        if let Some(h) = self.h_init {
            if !h.is_finite() || h <= 0.0 {
                return Err(AnkleError::input(
                    "h_init",
                    format!("must be finite and > 0, got {h}"),
                ));
            }
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(AnkleError::input(
                "h_max",
                format!("must be > 0, got {}", self.h_max),
            ));
        }
        if !self.h_min.is_finite() || self.h_min < 0.0 {
            return Err(AnkleError::input(
                "h_min",
                format!("must be finite and >= 0, got {}", self.h_min),
            ));
        }
        if self.h_min > self.h_max {
            return Err(AnkleError::input(
                "h_min",
                format!("must not exceed h_max ({} > {})", self.h_min, self.h_max),
            ));
        }
        if self.max_steps == 0 {
            return Err(AnkleError::input("max_steps", "must be at least 1"));
        }
        Ok(())
    }
}

/// Work counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Attempted steps (= accepted + rejected).
    pub steps: usize,
    pub accepted: usize,
    /// Rejected attempts of any cause: error test, Newton failure, non-finite values, or a
    /// step redone to end at a kink ([`locates_kinks`]).
    pub rejected: usize,
    /// Right-hand-side calls, including those of finite-difference Jacobians.
    pub rhs_evals: usize,
    pub jacobian_evals: usize,
    /// LU decompositions; a real+complex pair counts as one for Radau5, always 0 for DOPRI5.
    pub lu_decompositions: usize,
    pub newton_iterations: usize,
    /// Newton iterations abandoned (diverging, or predicted too slow to converge).
    pub newton_failures: usize,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.accepted += o.accepted;
        self.rejected += o.rejected;
        self.rhs_evals += o.rhs_evals;
        self.jacobian_evals += o.jacobian_evals;
        self.lu_decompositions += o.lu_decompositions;
        self.newton_iterations += o.newton_iterations;
        self.newton_failures += o.newton_failures;
    }
}

/// One integration problem: from (t0, y0) to the last output time.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    pub t0: f64,
    pub y0: &'a [f64],
    /// Non-decreasing, all >= t0; integration ends at the last one.
    pub t_out: &'a [f64],
    /// Increasing; knots outside (t0, t_end) are ignored. No step crosses a knot; f is taken
    /// as right-continuous there (the piece for t >= knot starts at the knot).
    pub knots: &'a [f64],
}

/// An output observer handed the system too: `observe(sys, k, t_out[k], y)`.
pub type Observer<'o, S> = dyn FnMut(&mut S, usize, f64, &[f64]) + 'o;

/// A workspace that integrates an [`OdeSystem`].
pub trait Integrator {
    /// Integrate; call `observe(sys, k, t_out[k], y)` once per output time in order, with the
    /// system itself, so an output row is evaluated by the model the integrator is using
    /// (one set of tables in cache, not two).
    fn integrate_observing<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        problem: &Problem<'_>,
        options: &Options,
        observe: &mut Observer<'_, S>,
    ) -> Result<Stats>;

    /// [`Self::integrate_observing`] for an observer that needs only (k, t, y).
    fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        problem: &Problem<'_>,
        options: &Options,
        observe: &mut dyn FnMut(usize, f64, &[f64]),
    ) -> Result<Stats> {
        self.integrate_observing(sys, problem, options, &mut |_, k, t, y| observe(k, t, y))
    }
}

/// Convenience: pick by method, allocate a workspace, integrate. Validates options and the
/// problem (t_out sorted, finite, >= t0; y0 finite and of length sys.dim(); knots sorted).
pub fn solve<S: OdeSystem + ?Sized>(
    method: Method,
    sys: &mut S,
    problem: &Problem<'_>,
    options: &Options,
    observe: &mut dyn FnMut(usize, f64, &[f64]),
) -> Result<Stats> {
    solve_observing(method, sys, problem, options, &mut |_, k, t, y| {
        observe(k, t, y)
    })
}

/// [`solve`] with an observer that is also handed the system (see
/// [`Integrator::integrate_observing`]).
pub fn solve_observing<S: OdeSystem + ?Sized>(
    method: Method,
    sys: &mut S,
    problem: &Problem<'_>,
    options: &Options,
    observe: &mut Observer<'_, S>,
) -> Result<Stats> {
    validate(sys.dim(), problem, options)?;
    match method {
        Method::Rk45 => Dopri5::new(sys.dim()).integrate_observing(sys, problem, options, observe),
        Method::Implicit => {
            Radau5::new(sys.dim()).integrate_observing(sys, problem, options, observe)
        }
    }
}

/// Checks options and problem; both integrators call it before stepping.
pub(crate) fn validate(dim: usize, p: &Problem<'_>, options: &Options) -> Result<()> {
    options.validate()?;
    if !p.t0.is_finite() {
        return Err(AnkleError::input(
            "t0",
            format!("must be finite, got {}", p.t0),
        ));
    }
    if p.y0.len() != dim {
        return Err(AnkleError::input(
            "y0",
            format!(
                "has length {} but the system has dimension {dim}",
                p.y0.len()
            ),
        ));
    }
    if let Some(i) = p.y0.iter().position(|v| !v.is_finite()) {
        return Err(AnkleError::input(
            format!("y0[{i}]"),
            format!("must be finite, got {}", p.y0[i]),
        ));
    }
    let mut prev = p.t0;
    for (k, &t) in p.t_out.iter().enumerate() {
        if !t.is_finite() {
            return Err(AnkleError::input(
                format!("t_out[{k}]"),
                format!("must be finite, got {t}"),
            ));
        }
        if t < prev {
            let what = if k == 0 {
                "t0".to_string()
            } else {
                format!("t_out[{}] = {prev}", k - 1)
            };
            return Err(AnkleError::input(
                format!("t_out[{k}]"),
                format!("output times must be non-decreasing and >= t0: {t} < {what}"),
            ));
        }
        prev = t;
    }
    for (k, &t) in p.knots.iter().enumerate() {
        if !t.is_finite() {
            return Err(AnkleError::input(
                format!("knots[{k}]"),
                format!("must be finite, got {t}"),
            ));
        }
        if k > 0 && t < p.knots[k - 1] {
            return Err(AnkleError::input(
                format!("knots[{k}]"),
                format!("knots must be sorted: {t} < {}", p.knots[k - 1]),
            ));
        }
    }
    Ok(())
}

/// Builds the error of a failed integration from the last accepted state.
pub(crate) fn failure(time: f64, state: &[f64], reason: IntegrationFailure) -> AnkleError {
    AnkleError::Integration {
        time,
        state: state.to_vec(),
        reason,
    }
}

/// Largest float strictly below `x` (for finite positive or negative x); the left limit at a knot.
pub(crate) fn float_below(x: f64) -> f64 {
    if x == 0.0 {
        return -f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b - 1 } else { b + 1 })
}

pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Where the integration must stop next (knots, end) and which outputs are still due.
pub(crate) struct Course<'p> {
    t_out: &'p [f64],
    knots: &'p [f64],
    next_out: usize,
    next_knot: usize,
    pub t_end: f64,
}

impl<'p> Course<'p> {
    /// Outputs at t0 are still pending; call [`Course::due`] before stepping.
    pub fn new(p: &Problem<'p>) -> Self {
        let t_end = p.t_out.last().copied().unwrap_or(p.t0);
        let lo = p.knots.partition_point(|&k| k <= p.t0);
        let hi = p.knots.partition_point(|&k| k < t_end).max(lo);
        Self {
            t_out: p.t_out,
            knots: &p.knots[lo..hi],
            next_out: 0,
            next_knot: 0,
            t_end,
        }
    }

    /// The time the next step must not cross: the next knot after `t`, else t_end.
    pub fn target(&mut self, t: f64) -> f64 {
        while self.next_knot < self.knots.len() && self.knots[self.next_knot] <= t {
            self.next_knot += 1;
        }
        self.knots
            .get(self.next_knot)
            .copied()
            .unwrap_or(self.t_end)
    }

    /// True when `t` is an interior knot (not t_end).
    pub fn is_knot(&self, t: f64) -> bool {
        t < self.t_end && self.knots.get(self.next_knot).is_some_and(|&k| k == t)
    }

    /// The next output (index, time) with time <= t, if any; mark it done with [`Course::done`].
    pub fn due(&self, t: f64) -> Option<(usize, f64)> {
        let k = self.next_out;
        self.t_out.get(k).filter(|&&tk| tk <= t).map(|&tk| (k, tk))
    }

    pub fn done(&mut self) {
        self.next_out += 1;
    }

    pub fn finished(&self) -> bool {
        self.next_out >= self.t_out.len()
    }
}

/// Locates sign changes of a system's switching functions inside a step.
pub(crate) struct Switches {
    before: Vec<f64>,
    after: Vec<f64>,
    probe: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// `before`, with the switches that flip just after the step's start taken on their
    /// new side ([`Self::locate`]).
    reference: Vec<f64>,
    y: Vec<f64>,
}

/// The sign a switching function is classed by (zero counts as "off", as slack is ε <= 0).
#[inline]
fn on(v: f64) -> bool {
    v > 0.0
}

/// Below this magnitude on both sides a sign change is round-off (a state resting on a
/// kink), not a crossing; switching functions are dimensionless (strains, force fractions).
const SWITCH_NOISE: f64 = 1e-12;

#[inline]
fn flipped(a: f64, b: f64) -> bool {
    on(a) != on(b) && (a.abs() > SWITCH_NOISE || b.abs() > SWITCH_NOISE)
}

/// Whether any switch has changed sign between the values `from` and `to`.
fn any_flipped(from: &[f64], to: &[f64]) -> bool {
    from.iter().zip(to).any(|(a, b)| flipped(*a, *b))
}

impl Switches {
    /// Buffers for `sys` (allocated once per integration); none watched unless `locate`.
    pub fn new<S: OdeSystem + ?Sized>(sys: &S, locate: bool) -> Self {
        let m = if locate { sys.n_switches() } else { 0 };
        Self {
            before: vec![0.0; m],
            after: vec![0.0; m],
            probe: vec![0.0; m],
            lo: vec![0.0; m],
            hi: vec![0.0; m],
            reference: vec![0.0; m],
            y: vec![0.0; sys.dim()],
        }
    }

    pub fn is_empty(&self) -> bool {
        self.before.is_empty()
    }

    /// Values at the start of the next step.
    pub fn start<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, y: &[f64]) {
        if !self.is_empty() {
            sys.switches(t, y, &mut self.before);
        }
    }

    /// Evaluates the switches at a candidate step end; true if any changed sign.
    pub fn changed<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, y: &[f64]) -> bool {
        if self.is_empty() {
            return false;
        }
        sys.switches(t, y, &mut self.after);
        any_flipped(&self.before, &self.after)
    }

    /// The candidate end becomes the next step's start.
    pub fn advance(&mut self) {
        std::mem::swap(&mut self.before, &mut self.after);
    }

    /// First time in (t0, t1] at which some switch has changed sign, on the step's dense
    /// output `dense(t, y)`: the far end of a bracket of width ≤ 1e-3·(t1 − t0), by a secant
    /// guess on the earliest crossing, probes half a tolerance either side, then bisection.
    /// A switch that has flipped already two bracket widths into the step is round-off of
    /// the previous stop (the redone step ends a hair short of the crossing it located) and
    /// is watched from its new side, so it cannot hide another switch's kink later in the
    /// step. `None` when no other crossing is left, or it is within a bracket width of the
    /// step's end (one there is already a stop).
    pub fn locate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        dense: &mut dyn FnMut(f64, &mut [f64]),
        stats: &mut Stats,
    ) -> Option<f64> {
        let tol = 1e-3 * (t1 - t0);
        let start = t0 + 2.0 * tol;
        dense(start, &mut self.y);
        sys.switches(start, &self.y, &mut self.probe);
        stats.rhs_evals += 1;
        self.reference.copy_from_slice(&self.before);
        for (r, p) in self.reference.iter_mut().zip(&self.probe) {
            if flipped(*r, *p) {
                *r = *p;
            }
        }
        if !any_flipped(&self.reference, &self.after) {
            return None;
        }
        let (mut lo, mut hi) = (start, t1);
        self.lo.copy_from_slice(&self.probe);
        self.hi.copy_from_slice(&self.after);
        for round in 0..60 {
            if hi - lo <= tol {
                break;
            }
            let guess = if round % 2 == 0 {
                // Earliest linear-interpolation root among the switches that change in [lo, hi].
                let mut g = hi;
                for (a, b) in self.lo.iter().zip(&self.hi) {
                    if flipped(*a, *b) {
                        g = g.min(lo + a / (a - b) * (hi - lo));
                    }
                }
                g
            } else {
                0.5 * (lo + hi)
            };
            let probes = if round % 2 == 0 {
                [guess - 0.5 * tol, guess + 0.5 * tol]
            } else {
                [guess, f64::NAN]
            };
            for tm in probes {
                if !(tm > lo && tm < hi) || hi - lo <= tol {
                    continue;
                }
                dense(tm, &mut self.y);
                sys.switches(tm, &self.y, &mut self.probe);
                stats.rhs_evals += 1;
                if any_flipped(&self.reference, &self.probe) {
                    hi = tm;
                    self.hi.copy_from_slice(&self.probe);
                } else {
                    lo = tm;
                    self.lo.copy_from_slice(&self.probe);
                }
            }
        }
        (hi < t1 - tol).then_some(hi)
    }
}

/// Fits a proposed step `h` from `t` to the stopping point `target`: returns (h, lands).
/// Within 1 % of the target the step is stretched to land on it exactly.
pub(crate) fn fit_step(t: f64, h: f64, h_max: f64, target: f64) -> (f64, bool) {
    let h = h.min(h_max);
    if t + 1.01 * h >= target {
        (target - t, true)
    } else {
        (h, false)
    }
}

/// Smallest acceptable step at `t` (Hairer-style relative floor, or the user's h_min).
pub(crate) fn h_floor(t: f64, options: &Options) -> f64 {
    options.h_min.max(1e-14 * t.abs().max(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = t, with switches y − c for the given crossings c.
    struct Clock(Vec<f64>);

    impl OdeSystem for Clock {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
            dy[0] = 1.0;
        }
        fn n_switches(&self) -> usize {
            self.0.len()
        }
        fn switches(&mut self, _t: f64, y: &[f64], s: &mut [f64]) {
            for (s, c) in s.iter_mut().zip(&self.0) {
                *s = y[0] - c;
            }
        }
    }

    fn locate_on(crossings: Vec<f64>, t0: f64, t1: f64) -> Option<f64> {
        let mut sys = Clock(crossings);
        let mut sw = Switches::new(&sys, true);
        sw.start(&mut sys, t0, &[t0]);
        assert!(sw.changed(&mut sys, t1, &[t1]));
        let mut dense = |t: f64, y: &mut [f64]| y[0] = t;
        sw.locate(&mut sys, t0, t1, &mut dense, &mut Stats::default())
    }

    #[test]
    fn a_stop_just_short_of_a_crossing_does_not_hide_a_later_kink() {
        // The last stop ended 1e-9 before switch 0's crossing; switch 1 crosses mid-step.
        let tb = locate_on(vec![0.5 + 1e-9, 0.7], 0.5, 1.0).expect("the kink at 0.7");
        assert!((0.7..=0.7 + 1e-3 * 0.5).contains(&tb), "stop at {tb}");
    }

    #[test]
    fn round_off_of_the_last_stop_alone_lets_the_step_stand() {
        assert_eq!(locate_on(vec![0.5 + 1e-9], 0.5, 1.0), None);
        // A crossing within a bracket width of the end: that end is already a stop.
        assert_eq!(locate_on(vec![1.0 - 1e-4], 0.5, 1.0), None);
        // An ordinary crossing is found, just past it.
        let tb = locate_on(vec![0.6], 0.5, 1.0).unwrap();
        assert!((0.6..=0.6 + 5e-4).contains(&tb), "stop at {tb}");
    }
}
