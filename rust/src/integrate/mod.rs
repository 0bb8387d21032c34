//! Time integration of the model: fixed-step RK4 (refused above its stability limit), the
//! Dormand–Prince 5(4) pair with error control and dense output, ETDRK4 on the linearization,
//! and the exact discretization of the linear model (via [`crate::linear::Discretized`],
//! first-order hold).
//!
//! One file per algorithm: [`stability`] (the RK4 limit), [`system`] (the equations marched:
//! nonlinear and linear), `lockstep` (the nonlinear RK4 hot loop, one run or four in lockstep,
//! and the batch entry [`simulate_many`]), `rk4` (the generic RK4: linear model, power
//! balance), `dopri`, `exponential`, `exact`, the recorder every run samples through, and
//! [`trajectory`] (what a run returns). This file holds the options and the one entry point,
//! [`simulate`], which dispatches a method over either system.
//!
//! Every loop is bounded (`max_steps`); a state that stops being finite, empties a chamber or
//! drives a pressure to zero ends the run with [`KdsError::Integration`] naming the time and the
//! cause. The hot loops work on stack buffers: no allocation per step.

mod dopri;
mod exact;
mod exponential;
mod lockstep;
mod recorder;
mod rk4;
pub mod stability;
mod system;
pub mod trajectory;

pub use stability::{model_stability_limit, rk4_stability_limit, StabilityLimit};
pub use system::N_WORK;
pub use trajectory::{EnergyTrack, SimWarning, Stats, Trajectory, ENERGY_CHANNELS};

use crate::error::{KdsError, Result};
use crate::model::{Model, N_INPUTS};
use crate::signal::InputSignal;
use dopri::{dopri_run, Control};
use exact::exact_run;
use exponential::{exponential_adaptive_run, exponential_run};
pub use lockstep::simulate_many;
use lockstep::Lane;
use rk4::rk4_run;
use system::{Linear, Nonlinear, System, BUF};

/// Which integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Classical fourth-order Runge–Kutta with a fixed step.
    Rk4,
    /// Dormand–Prince 5(4), error per step below `atol + rtol |x|`, dense output.
    Adaptive,
    /// Exact discretization of the linear model (first-order hold of the input).
    Exact,
    /// ETDRK4 on the linearization about equilibrium (nonlinear model): the stiff linear part
    /// exactly, the nonlinear remainder by the Runge–Kutta stages; steps of at most `dt`.
    Exponential,
}

impl Method {
    /// The names [`Method::parse`] accepts (the canonical ones; "dopri5" is an alias).
    pub const NAMES: [&'static str; 4] = ["rk4", "adaptive", "exact", "exponential"];

    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "rk4" => Ok(Method::Rk4),
            "adaptive" | "dopri5" => Ok(Method::Adaptive),
            "exact" => Ok(Method::Exact),
            "exponential" | "etdrk4" => Ok(Method::Exponential),
            other => Err(KdsError::invalid_input(
                "method",
                format!("must be 'rk4', 'adaptive', 'exact' or 'exponential', got '{other}'"),
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Adaptive => "adaptive",
            Method::Exact => "exact",
            Method::Exponential => "exponential",
        }
    }
}

/// Which equations are integrated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dynamics {
    /// MODEL.md's nonlinear right-hand side ([`Model::rhs`]).
    #[default]
    Nonlinear,
    /// ẋ = A (x − x_eq) + B u about static equilibrium.
    Linear,
}

impl Dynamics {
    /// The names [`Dynamics::parse`] accepts.
    pub const NAMES: [&'static str; 2] = ["nonlinear", "linear"];

    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "nonlinear" => Ok(Dynamics::Nonlinear),
            "linear" => Ok(Dynamics::Linear),
            other => Err(KdsError::invalid_input(
                "dynamics",
                format!("must be 'nonlinear' or 'linear', got '{other}'"),
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Dynamics::Nonlinear => "nonlinear",
            Dynamics::Linear => "linear",
        }
    }
}

/// The shortest step an error-controlled run takes before it reports a collapse (s).
pub const MIN_STEP: f64 = 1e-14;
/// Default cap on the steps of one run.
pub const DEFAULT_MAX_STEPS: usize = 50_000_000;
/// Default output spacing (s).
pub const DEFAULT_SAMPLE_DT: f64 = 1e-3;
/// Default relative tolerance of the adaptive method.
pub const DEFAULT_RTOL: f64 = 1e-6;
/// The RK4 steps [`default_dt`] chooses from, largest first (s).
pub const RK4_STEPS: [f64; 12] = [
    1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 2e-5, 1e-5, 5e-6, 2.5e-6, 1e-6,
];

/// Options of one run. Times in s.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    pub method: Method,
    pub dynamics: Dynamics,
    pub t_end: f64,
    /// Step of RK4 / exact (required there); initial step guess of the adaptive method; the
    /// fixed step of the exponential method (None: steps chosen by `rtol` and `atol`).
    pub dt: Option<f64>,
    /// Output every `sample_dt` from t = 0 (and at t_end). For RK4 and exact a multiple of dt.
    pub sample_dt: f64,
    pub rtol: f64,
    /// Absolute tolerance per state (empty: [`default_atol`]).
    pub atol: Vec<f64>,
    pub max_steps: usize,
    /// Largest step of the adaptive method (None: no bound but the input's own samples, which
    /// no step crosses).
    pub max_step: Option<f64>,
    /// Integrate the power balance along the run (nonlinear model only).
    pub track_energy: bool,
    /// Initial state (None: static equilibrium).
    pub x0: Option<Vec<f64>>,
}

impl SimOptions {
    pub fn new(method: Method, dynamics: Dynamics, t_end: f64, sample_dt: f64) -> Self {
        SimOptions {
            method,
            dynamics,
            t_end,
            dt: None,
            sample_dt,
            rtol: DEFAULT_RTOL,
            atol: Vec::new(),
            max_steps: DEFAULT_MAX_STEPS,
            max_step: None,
            track_energy: false,
            x0: None,
        }
    }

    /// Check what can be checked without a vehicle, naming the option at fault.
    pub fn validate(&self) -> Result<()> {
        positive(self.t_end, "t_end")?;
        positive(self.sample_dt, "sample_dt")?;
        if let Some(dt) = self.dt {
            positive(dt, "dt")?;
        }
        if let Some(h) = self.max_step {
            positive(h, "max_step")?;
            if h < MIN_STEP {
                return Err(KdsError::invalid_input(
                    "max_step",
                    format!("must be >= {MIN_STEP:e} s (the shortest step taken), got {h:e}"),
                ));
            }
        }
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return Err(KdsError::invalid_input(
                "rtol",
                format!("must be finite and > 0, got {}", self.rtol),
            ));
        }
        if let Some(a) = self.atol.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
            return Err(KdsError::invalid_input(
                "atol",
                format!("must be finite and >= 0, got {a}"),
            ));
        }
        if self.max_steps == 0 {
            return Err(KdsError::invalid_input("max_steps", "must be >= 1, got 0"));
        }
        if self.method == Method::Exact && self.dynamics == Dynamics::Nonlinear {
            return Err(KdsError::invalid_input(
                "method",
                "'exact' discretizes the linear model only: pass dynamics='linear', or use \
                 method='rk4' or 'adaptive' for the nonlinear model",
            ));
        }
        if self.method == Method::Exponential && self.dynamics == Dynamics::Linear {
            return Err(KdsError::invalid_input(
                "method",
                "'exponential' integrates the nonlinear model about its linearization; the \
                 linear model itself is solved exactly by method='exact'",
            ));
        }
        if self.track_energy && self.dynamics == Dynamics::Linear {
            return Err(KdsError::invalid_input(
                "energy",
                "the energy balance is tracked for the nonlinear model only",
            ));
        }
        Ok(())
    }
}

/// The RK4 step used when none is given: the largest of [`RK4_STEPS`] at most half the
/// stability limit that divides `sample_dt` (1e-4 s for the paper VKDS).
pub fn default_dt(model: &Model, sample_dt: f64) -> Result<f64> {
    let sample_dt = positive(sample_dt, "sample_dt")?;
    let limit = model_stability_limit(model)?.dt_max;
    RK4_STEPS
        .iter()
        .copied()
        .find(|&step| {
            let ratio = sample_dt / step;
            step <= 0.5 * limit && (ratio - ratio.round()).abs() < 1e-9 * ratio
        })
        .ok_or_else(|| {
            KdsError::invalid_input(
                "dt",
                format!(
                    "no default RK4 step for sample_dt = {sample_dt} s and stability limit \
                     {limit:.2e} s; give dt"
                ),
            )
        })
}

/// The time frame of a run: end, output spacing, step cap, and the accumulator precharge the
/// recorder warns at (Pa).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Span {
    pub t_end: f64,
    pub sample_dt: f64,
    pub max_steps: usize,
    pub precharge: f64,
}

pub(crate) fn integration_error(t: f64, dt: f64, reason: impl Into<String>) -> KdsError {
    KdsError::Integration {
        t,
        dt,
        reason: reason.into(),
    }
}

/// Absolute tolerances scaled to typical magnitudes of each kind of state, times `rtol`:
/// 1e-2 m (rad) for displacements, 1e-1 m/s for velocities, 1e5 Pa for pressures and
/// 1e-5 m³/s for flows; 1 J for the work quadratures.
pub fn default_atol(model: &Model, rtol: f64) -> Vec<f64> {
    let nq = model.n_q();
    let mut atol = vec![1e-2 * rtol; nq];
    atol.resize(atol.len() + nq, 1e-1 * rtol);
    if model.is_kds() {
        atol.resize(atol.len() + 6, 1e5 * rtol);
        atol.resize(atol.len() + 4, 1e-5 * rtol);
    }
    atol.resize(atol.len() + N_WORK, rtol);
    atol
}

/// Sample times k sample_dt up to t_end, and t_end itself when it is off the grid.
pub(crate) fn sample_times(t_end: f64, sample_dt: f64) -> Vec<f64> {
    let k_max = (t_end / sample_dt + 1e-9).floor() as usize;
    let mut t: Vec<f64> = (0..=k_max).map(|k| k as f64 * sample_dt).collect();
    if t_end - k_max as f64 * sample_dt > 1e-9 * sample_dt {
        t.push(t_end);
    }
    t
}

/// The whole number n (as a float, so a huge one is not saturated) with n·unit = span (to
/// 1e-9 relative), or an error naming both.
fn whole_multiple(span: f64, unit: f64, what: &str, of: &str) -> Result<f64> {
    let n = (span / unit).round();
    if !n.is_finite() || n < 1.0 || (n * unit - span).abs() > 1e-9 * span.abs().max(unit) {
        return Err(KdsError::invalid_input(
            what,
            format!("{span:e} s must be a whole multiple of {of} = {unit:e} s"),
        ));
    }
    Ok(n)
}

/// Steps to t_end and steps per output sample of a fixed-step run, refused up front when the
/// run would exceed `max_steps`.
pub(crate) fn fixed_step_grid(
    t_end: f64,
    dt: f64,
    sample_dt: f64,
    max_steps: usize,
) -> Result<(usize, usize)> {
    let steps = whole_multiple(t_end, dt, "t_end", "dt")?;
    let stride = whole_multiple(sample_dt, dt, "sample_dt", "dt")?;
    // Compared as floats: `t_end = 1e300` needs 1e304 steps, not usize::MAX.
    if steps > max_steps as f64 {
        return Err(integration_error(
            0.0,
            dt,
            format!("{steps:.4e} steps needed, more than max_steps = {max_steps}"),
        ));
    }
    Ok((steps as usize, stride as usize))
}

/// The samples a run to `t_end` recorded every `sample_dt` holds (t = 0, the grid, t_end), as
/// a float: it is estimated before anything is allocated.
pub fn sample_count(t_end: f64, sample_dt: f64) -> f64 {
    (t_end / sample_dt).floor() + 2.0
}

/// Bytes one sample of a run of `model` costs at its peak: t, states, inputs, input rates and
/// the energy track (held once: Python reads the run's own arrays, and derivatives are
/// evaluated on request), plus the adaptive method's list of sample times.
pub fn bytes_per_sample(model: &Model, track_energy: bool) -> usize {
    let energy = if track_energy { 4 } else { 0 };
    let row = 1 + model.n_states() + 2 * N_INPUTS + energy;
    8 * (row + 1)
}

/// The peak bytes of the trajectory of the run `opts` asks of `model` (see
/// [`bytes_per_sample`]).
pub fn trajectory_bytes(model: &Model, opts: &SimOptions) -> f64 {
    sample_count(opts.t_end, opts.sample_dt) * bytes_per_sample(model, opts.track_energy) as f64
}

/// Refuse, before anything is allocated, a run whose trajectory exceeds the memory limit.
fn reserve_trajectory(model: &Model, opts: &SimOptions) -> Result<usize> {
    crate::limits::reserve(
        "trajectory samples",
        sample_count(opts.t_end, opts.sample_dt),
        bytes_per_sample(model, opts.track_energy),
    )
}

fn positive(value: f64, what: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(KdsError::invalid_input(
            what,
            format!("must be finite and > 0 s, got {value}"),
        ))
    }
}

/// What every run checks before it starts: the options, the memory its samples take, the
/// input's span and the initial state (None: static equilibrium). Returns x0 and the span.
fn prepare(model: &Model, input: &InputSignal, opts: &SimOptions) -> Result<(Vec<f64>, Span)> {
    opts.validate()?;
    reserve_trajectory(model, opts)?;
    let t_end = opts.t_end;
    if input.start() > 0.0 || input.end() < t_end * (1.0 - 1e-12) {
        return Err(KdsError::invalid_input(
            "input signal",
            format!(
                "covers [{:e}, {:e}] s but the run needs [0, {t_end:e}] s",
                input.start(),
                input.end()
            ),
        ));
    }
    let x0 = match &opts.x0 {
        Some(x0) => {
            model.check_state(x0)?;
            x0.clone()
        }
        None => model.equilibrium(),
    };
    let span = Span {
        t_end,
        sample_dt: opts.sample_dt,
        max_steps: opts.max_steps,
        precharge: model.params.P_p,
    };
    Ok((x0, span))
}

/// Fixed-step RK4 on the nonlinear model without the power balance: the hot loop
/// ([`lockstep`]), alone or in groups of [`lockstep::LANES`].
fn is_lockstep(opts: &SimOptions) -> bool {
    opts.method == Method::Rk4 && opts.dynamics == Dynamics::Nonlinear && !opts.track_energy
}

/// Simulate `model` driven by `input` from t = 0 to `opts.t_end`.
pub fn simulate(model: &Model, input: &InputSignal, opts: &SimOptions) -> Result<Trajectory> {
    let (x0, span) = prepare(model, input, opts)?;
    if opts.method == Method::Exact {
        let dt = needs_step(opts)?;
        return exact_run(model, input, &x0, &span, dt);
    }
    if is_lockstep(opts) {
        let (dt, limit) = checked_rk4_step(model, opts)?;
        let [result] = lockstep::rk4_dispatched(
            [Lane {
                model,
                input,
                x0: &x0,
            }],
            &span,
            dt,
        )?;
        let mut traj = result?;
        traj.stability = Some(limit);
        return Ok(traj);
    }
    // One generic path over the two systems: only the equations differ.
    match opts.dynamics {
        Dynamics::Nonlinear => {
            let sys = Nonlinear::new(model, opts.track_energy);
            march(&sys, model, input, &x0, &span, opts)
        }
        Dynamics::Linear => march(&Linear::new(model), model, input, &x0, &span, opts),
    }
}

/// The RK4 step of `opts`, refused above the model's stability limit, and that limit.
fn checked_rk4_step(model: &Model, opts: &SimOptions) -> Result<(f64, StabilityLimit)> {
    let dt = needs_step(opts)?;
    let limit = model_stability_limit(model)?;
    if dt > limit.dt_max {
        return Err(integration_error(
            0.0,
            dt,
            format!(
                "dt = {dt:e} s exceeds the RK4 stability limit {:.2e} s of this vehicle \
                 (fastest mode {:.2} kHz)",
                limit.dt_max,
                limit.fastest_hz / 1e3
            ),
        ));
    }
    Ok((dt, limit))
}

fn needs_step(opts: &SimOptions) -> Result<f64> {
    opts.dt.ok_or_else(|| {
        KdsError::invalid_input(
            "dt",
            format!("method '{}' needs a step dt", opts.method.name()),
        )
    })
}

/// RK4 (checked against the stability limit first) or Dormand–Prince on `sys` from `x0`.
fn march<S: System>(
    sys: &S,
    model: &Model,
    input: &InputSignal,
    x0: &[f64],
    span: &Span,
    opts: &SimOptions,
) -> Result<Trajectory> {
    let mut x = [0.0; BUF];
    x[..x0.len()].copy_from_slice(x0);
    if let (Method::Exponential, Some(h)) = (opts.method, opts.dt) {
        return exponential_run(sys, model, input, &mut x, span, h);
    }
    if opts.method == Method::Rk4 {
        let (dt, limit) = checked_rk4_step(model, opts)?;
        let mut traj = rk4_run(sys, input, &mut x, span, dt)?;
        traj.stability = Some(limit);
        return Ok(traj);
    }
    let atol = tolerances(model, opts, sys.n())?;
    let ctl = Control {
        rtol: opts.rtol,
        atol: &atol,
        h0: opts.dt,
        max_step: opts.max_step.unwrap_or(f64::INFINITY),
        max_steps: opts.max_steps,
        fsal: !opts.track_energy,
    };
    if opts.method == Method::Exponential {
        return exponential_adaptive_run(sys, model, input, &mut x, span, &ctl);
    }
    dopri_run(sys, input, &mut x, span, &ctl)
}

/// The absolute tolerance of each of the `n_aug` integrated states: the default, a scalar for
/// all, or one per model state (the work quadratures then get `rtol` J).
fn tolerances(model: &Model, opts: &SimOptions, n_aug: usize) -> Result<Vec<f64>> {
    let ns = model.n_states();
    match opts.atol.len() {
        0 => {
            let mut a = default_atol(model, opts.rtol);
            a.truncate(n_aug);
            Ok(a)
        }
        1 => Ok(vec![opts.atol[0]; n_aug]),
        len if len == ns => {
            let mut a = opts.atol.clone();
            a.resize(n_aug, opts.rtol);
            Ok(a)
        }
        len => Err(KdsError::invalid_input(
            "atol",
            format!("must be a scalar or have {ns} entries, got {len}"),
        )),
    }
}

#[cfg(test)]
mod tests;
