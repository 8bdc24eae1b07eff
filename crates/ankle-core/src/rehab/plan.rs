//! Planning the largest safe range: a rosette of out-and-back excursions ("petals") from
//! neutral in the joint-angle plane, one per direction, each with the amplitude found by
//! bisection as the largest whose prescribed motion keeps every limit (docs/rehab.md).

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::assess::{assess, Assessment, Candidate};
use super::limits::Limits;
use crate::error::{AnkleError, Result};
use crate::experiments::literature::ROM_NORMS_DEG;
use crate::inputs::Inputs;
use crate::kinematics::euler_xyz;
use crate::model::Model;
use crate::simulate::{Motion, SimulationOptions};

/// A direction of the (ankle, subtalar) joint-angle plane: dorsi-/plantarflexion,
/// inversion/eversion, or one of their four 45° combinations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Df,
    Pf,
    Inv,
    Ev,
    DfInv,
    DfEv,
    PfInv,
    PfEv,
}

impl Direction {
    pub const ALL: [Direction; 8] = [
        Direction::Df,
        Direction::Pf,
        Direction::Inv,
        Direction::Ev,
        Direction::DfInv,
        Direction::DfEv,
        Direction::PfInv,
        Direction::PfEv,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Direction::Df => "df",
            Direction::Pf => "pf",
            Direction::Inv => "inv",
            Direction::Ev => "ev",
            Direction::DfInv => "df+inv",
            Direction::DfEv => "df+ev",
            Direction::PfInv => "pf+inv",
            Direction::PfEv => "pf+ev",
        }
    }

    /// The direction a name gives (`df`, `pf`, `inv`, `ev`, `pf+inv`, …, any case).
    pub fn parse(s: &str) -> Result<Direction> {
        let s = s.trim().to_ascii_lowercase();
        let flipped = s.split_once('+').map(|(a, b)| format!("{b}+{a}"));
        Direction::ALL
            .into_iter()
            .find(|d| d.name() == s || flipped.as_deref() == Some(d.name()))
            .ok_or_else(|| {
                let names: Vec<&str> = Direction::ALL.iter().map(|d| d.name()).collect();
                AnkleError::input(
                    "directions",
                    format!(
                        "\"{s}\" is not a direction (expected one of {})",
                        names.join(", ")
                    ),
                )
            })
    }

    /// Signs of (flexion, inversion): dorsiflexion and inversion positive.
    fn signs(self) -> [f64; 2] {
        match self {
            Direction::Df => [1.0, 0.0],
            Direction::Pf => [-1.0, 0.0],
            Direction::Inv => [0.0, 1.0],
            Direction::Ev => [0.0, -1.0],
            Direction::DfInv => [1.0, 1.0],
            Direction::DfEv => [1.0, -1.0],
            Direction::PfInv => [-1.0, 1.0],
            Direction::PfEv => [-1.0, -1.0],
        }
    }

    /// Unit vector in the (qa, qs) plane.
    pub fn unit(self) -> [f64; 2] {
        let [a, b] = self.signs();
        let n = (a * a + b * b).sqrt();
        [a / n, b / n]
    }

    /// The physiological range in this direction (deg): the ROM norms (DF 20, PF 50, inversion
    /// 35, eversion 15) and, at 45°, the ellipse through its two neighbours.
    pub fn physiological_deg(self) -> f64 {
        let [df, pf, inv, ev] = ROM_NORMS_DEG;
        let [a, b] = self.signs();
        let flex = if a > 0.0 { df } else { pf };
        let side = if b > 0.0 { inv } else { ev };
        match (a != 0.0, b != 0.0) {
            (true, false) => flex,
            (false, true) => side,
            _ => (2.0 / (flex.powi(-2) + side.powi(-2))).sqrt(),
        }
    }
}

/// How the planner searches.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    pub directions: Vec<Direction>,
    /// Peak angular speed of every petal (deg/s).
    pub speed_deg_s: f64,
    /// Upper end of the amplitude search (deg of joint-plane angle).
    pub max_amplitude_deg: f64,
    /// Bisection stops when the bracket is this narrow (deg).
    pub tolerance_deg: f64,
    /// Largest sample interval of the written trajectory (s).
    pub dt: f64,
    pub simulation: SimulationOptions,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            directions: vec![Direction::Df, Direction::Pf, Direction::Inv, Direction::Ev],
            speed_deg_s: 20.0,
            max_amplitude_deg: 60.0,
            tolerance_deg: 0.25,
            dt: 0.02,
            simulation: SimulationOptions::default(),
        }
    }
}

impl PlanOptions {
    /// Trial runs of a plan, at most: per direction one at the bound and the bisection's,
    /// then the whole rosette once (more only if it must shrink).
    pub fn trial_runs(&self) -> usize {
        let per = 1
            + (self.max_amplitude_deg / self.tolerance_deg)
                .log2()
                .ceil()
                .max(0.0) as usize;
        self.directions.len() * per + 1
    }

    fn validate(&self) -> Result<()> {
        if self.directions.is_empty() {
            return Err(AnkleError::input(
                "directions",
                "needs at least one direction",
            ));
        }
        for (field, v, lo) in [
            ("speed", self.speed_deg_s, 0.0),
            ("max_amplitude_deg", self.max_amplitude_deg, 0.0),
            ("tolerance_deg", self.tolerance_deg, 0.0),
            ("dt", self.dt, 0.0),
        ] {
            if !(v.is_finite() && v > lo) {
                return Err(AnkleError::input(
                    field,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// The plan in one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionPlan {
    pub direction: Direction,
    /// Amplitude of the petal in the joint-angle plane (deg).
    pub amplitude_deg: f64,
    /// What stops a larger amplitude: a ligament's name, "moment", or "search bound".
    pub limited_by: String,
    /// Foot Euler angles at the petal's tip (deg, anatomical axes).
    pub tip_euler_deg: [f64; 3],
    /// The tip's foot rotation along the direction in the flexion-inversion plane (deg).
    pub reached_deg: f64,
    pub physiological_deg: f64,
}

/// A planned trajectory: the petals, the motion through them and its assessment.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub directions: Vec<DirectionPlan>,
    pub motion: Motion,
    pub assessment: Assessment,
}

/// Peak of p'(τ) for the petal profile p(τ) = 64 τ³ (1 − τ)³: 7.68/√5 at τ(1 − τ) = 1/5.
const PETAL_PEAK_RATE: f64 = 3.434_600_413_439_677;

fn petal_profile(tau: f64) -> f64 {
    let u = tau * (1.0 - tau);
    64.0 * u * u * u
}

/// The rosette through `petals` (direction, amplitude in deg) at peak speed `speed` (deg/s),
/// sampled at most `dt` apart; a petal of zero amplitude is left out (all zero: a 1 s hold).
pub fn rosette(petals: &[(Direction, f64)], speed: f64, dt: f64) -> Motion {
    let (mut times, mut qa, mut qs) = (vec![0.0], vec![0.0], vec![0.0]);
    for &(d, amp) in petals.iter().filter(|p| p.1 > 1e-9) {
        let duration = PETAL_PEAK_RATE * amp / speed;
        let n = (duration / dt).ceil().max(8.0) as usize;
        let (t0, u) = (*times.last().unwrap_or(&0.0), d.unit());
        for k in 1..=n {
            let tau = k as f64 / n as f64;
            let r = (amp * petal_profile(tau)).to_radians();
            times.push(t0 + tau * duration);
            qa.push(r * u[0]);
            qs.push(r * u[1]);
        }
    }
    if times.len() == 1 {
        times.push(1.0);
        qa.push(0.0);
        qs.push(0.0);
    }
    Motion { times, qa, qs }
}

fn assess_motion(
    model: &Model,
    motion: &Motion,
    limits: &Limits,
    sim: &SimulationOptions,
) -> Result<Assessment> {
    let inputs = Inputs::none(model.n_muscles());
    let candidate = Candidate::Motion(motion.clone());
    Ok(assess(model, &candidate, &inputs, &motion.times, sim, limits)?.1)
}

/// The largest amplitude in `d` (bisection), what limits it, and the evaluations it took.
fn search(
    model: &Model,
    d: Direction,
    limits: &Limits,
    opts: &PlanOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<(f64, String)> {
    let try_amp = |amp: f64| -> Result<Assessment> {
        let m = rosette(&[(d, amp)], opts.speed_deg_s, opts.dt);
        let a = assess_motion(model, &m, limits, &opts.simulation);
        tick();
        a
    };
    let top = try_amp(opts.max_amplitude_deg)?;
    if top.passes() {
        return Ok((opts.max_amplitude_deg, "search bound".into()));
    }
    let (mut lo, mut hi, mut limited_by) = (0.0, opts.max_amplitude_deg, top.worst().0);
    while hi - lo > opts.tolerance_deg {
        let mid = 0.5 * (lo + hi);
        let a = try_amp(mid)?;
        if a.passes() {
            lo = mid;
        } else {
            hi = mid;
            limited_by = a.worst().0;
        }
    }
    Ok((lo, limited_by))
}

/// Plan the largest-range rosette through `opts.directions` that keeps `limits`.
/// `progress(done, total)` is called after every trial run (from worker threads).
pub fn plan(
    model: &Model,
    limits: &Limits,
    opts: &PlanOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Plan> {
    opts.validate()?;
    limits.check_model(model)?;
    let neutral = assess_motion(model, &rosette(&[], 1.0, 0.5), limits, &opts.simulation)?;
    if !neutral.passes() {
        return Err(AnkleError::input(
            "limits",
            format!(
                "exceeded at neutral already ({}); no range is safe",
                neutral.worst().0
            ),
        ));
    }
    let total = opts.trial_runs();
    let done = AtomicUsize::new(0);
    let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    let found: Vec<(f64, String)> = opts
        .directions
        .par_iter()
        .map(|&d| search(model, d, limits, opts, &tick))
        .collect::<Result<_>>()?;
    let mut petals: Vec<(Direction, f64)> = opts
        .directions
        .iter()
        .zip(&found)
        .map(|(d, f)| (*d, f.0))
        .collect();
    // Petals in series carry a little viscoelastic memory: shrink all until the whole passes.
    for _ in 0..20 {
        let motion = rosette(&petals, opts.speed_deg_s, opts.dt);
        let assessment = assess_motion(model, &motion, limits, &opts.simulation)?;
        if assessment.passes() {
            progress(total, total);
            let directions = petals
                .iter()
                .zip(found)
                .map(|(&(d, amp), (_, by))| direction_plan(model, d, amp, by))
                .collect();
            return Ok(Plan {
                directions,
                motion,
                assessment,
            });
        }
        petals.iter_mut().for_each(|p| p.1 *= 0.98);
    }
    Err(AnkleError::Numerical {
        what: "plan".into(),
        message: "the rosette of safe petals still exceeds a limit after shrinking it".into(),
    })
}

fn direction_plan(model: &Model, d: Direction, amp: f64, limited_by: String) -> DirectionPlan {
    let u = d.unit();
    let (qa, qs) = ((amp * u[0]).to_radians(), (amp * u[1]).to_radians());
    let tip = euler_xyz(model, qa, qs).map(f64::to_degrees);
    let [a, b] = d.signs();
    let n = (a * a + b * b).sqrt();
    DirectionPlan {
        direction: d,
        amplitude_deg: amp,
        limited_by,
        tip_euler_deg: tip,
        reached_deg: (tip[0] * a + tip[1] * b) / n,
        physiological_deg: d.physiological_deg(),
    }
}
