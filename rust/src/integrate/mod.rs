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

pub use stability::{rk4_stability_limit, StabilityLimit};
pub use system::N_WORK;
pub use trajectory::{EnergyTrack, SimWarning, Stats, Trajectory, ENERGY_CHANNELS};

use crate::error::{KdsError, Result};
use crate::model::{Model, N_INPUTS};
use crate::signal::InputSignal;
use dopri::{dopri_run, Control};
use exact::exact_run;
use exponential::exponential_run;
pub use exponential::DEFAULT_EXPONENTIAL_DT;
pub use lockstep::simulate_many;
use lockstep::{rk4_lockstep, Lane};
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
    /// Step of RK4 / exact (required there); initial step guess of the adaptive method.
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
    let limit = rk4_stability_limit(&model.linearize().0)?.dt_max;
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
        let [result] = rk4_lockstep::<1>(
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
    let limit = rk4_stability_limit(&model.linearize().0)?;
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
    if opts.method == Method::Exponential {
        let h = opts.dt.unwrap_or(DEFAULT_EXPONENTIAL_DT);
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
mod tests {
    use super::lockstep::{lockstep_groups, LANES};
    use super::*;
    use crate::model::{BETA as BETA_A, N_INPUTS};
    use crate::params::{Params, Suspension};

    fn vkds() -> Model {
        Model::new(Suspension::Kds, Params::paper()).unwrap()
    }

    /// A roll-moment pulse and a left-wheel road ramp, sampled every 1 ms (breakpoints on
    /// every grid used below).
    fn excitation(t_end: f64, scale: f64) -> InputSignal {
        let dt = 1e-3;
        let n = (t_end / dt).round() as usize + 1;
        let mut v = vec![0.0; n * N_INPUTS];
        for k in 0..n {
            let t = k as f64 * dt;
            let s = (std::f64::consts::PI * t / t_end).sin();
            v[k * N_INPUTS] = scale * 0.01 * s * s;
            v[k * N_INPUTS + 2] = scale * 0.005 * s;
            v[k * N_INPUTS + 4] = scale * 3000.0 * s;
        }
        InputSignal::uniform(0.0, dt, v).unwrap()
    }

    fn run(
        model: &Model,
        input: &InputSignal,
        method: Method,
        dyn_: Dynamics,
        dt: f64,
    ) -> Trajectory {
        let mut o = SimOptions::new(method, dyn_, 0.2, 1e-3);
        o.dt = Some(dt);
        simulate(model, input, &o).unwrap()
    }

    fn max_diff_of(a: &Trajectory, b: &Trajectory, i: usize) -> f64 {
        (0..a.t.len())
            .map(|k| (a.states[k * a.n_states + i] - b.states[k * b.n_states + i]).abs())
            .fold(0.0, f64::max)
    }

    /// Roll angle (state 2): a displacement with a clear scale.
    fn max_diff(a: &Trajectory, b: &Trajectory) -> f64 {
        max_diff_of(a, b, 2)
    }

    #[test]
    fn dt_over_the_limit_is_refused() {
        let m = vkds();
        let input = excitation(0.2, 1.0);
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.2, 1e-3);
        o.dt = Some(5e-4);
        let err = simulate(&m, &input, &o).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, KdsError::Integration { .. }));
        assert!(
            text.contains("exceeds the RK4 stability limit 2.6"),
            "{text}"
        );
        assert!(text.contains("kHz"), "{text}");
    }

    #[test]
    fn rk4_converges_with_order_four_to_the_exact_discretization() {
        let m = vkds();
        let input = excitation(0.2, 1.0);
        // Start from a kick of the front half-bars so the fast hydraulic modes, where RK4
        // errs most, are excited; compare the front top-chamber pressure.
        let mut x0 = m.equilibrium();
        x0[11 + BETA_A] = 1.0;
        let go = |method, dt| {
            let mut o = SimOptions::new(method, Dynamics::Linear, 0.05, 1e-3);
            o.dt = Some(dt);
            o.x0 = Some(x0.clone());
            simulate(&m, &input, &o).unwrap()
        };
        let exact = go(Method::Exact, 1e-3);
        let err = |dt| max_diff_of(&go(Method::Rk4, dt), &exact, 22);
        let (e1, e2, e3) = (err(2.5e-5), err(1.25e-5), err(6.25e-6));
        let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
        assert!(
            p1 > 3.6 && p2 > 3.6,
            "orders {p1} {p2} (errors {e1:e} {e2:e} {e3:e})"
        );
    }

    #[test]
    fn adaptive_meets_its_tolerance() {
        let m = vkds();
        let input = excitation(0.2, 1.0);
        let exact = run(&m, &input, Method::Exact, Dynamics::Linear, 1e-3);
        let scale = (0..exact.t.len())
            .map(|k| exact.states[k * 32 + 2].abs())
            .fold(0.0, f64::max);
        for rtol in [1e-5, 1e-8] {
            let mut o = SimOptions::new(Method::Adaptive, Dynamics::Linear, 0.2, 1e-3);
            o.rtol = rtol;
            let ad = simulate(&m, &input, &o).unwrap();
            let err = max_diff(&ad, &exact);
            assert!(
                err < 20.0 * rtol * scale,
                "rtol {rtol}: error {err:e}, roll scale {scale:e}"
            );
        }
    }

    #[test]
    fn non_finite_input_is_refused() {
        let mut v = vec![0.0; 10];
        v[4] = f64::INFINITY;
        assert!(InputSignal::new(vec![0.0, 1.0], v).is_err());
    }

    #[test]
    fn an_emptied_chamber_is_reported_with_time_and_cause() {
        let m = vkds();
        let mut x0 = m.equilibrium();
        // Front stroke 50 mm of the 51 mm that empty the top chamber, and driving on.
        x0[BETA_A] = 0.05 / (2.0 * m.params.l_2);
        x0[BETA_A + 1] = -x0[BETA_A];
        x0[11 + BETA_A] = 200.0;
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.1, 1e-3);
        o.dt = Some(1e-5);
        o.x0 = Some(x0);
        let err = simulate(&m, &InputSignal::zero(0.0, 1.0).unwrap(), &o).unwrap_err();
        match err {
            KdsError::Integration { t, reason, .. } => {
                assert!(t > 0.0 && t < 0.1);
                assert!(
                    reason.contains("empties a chamber") || reason.contains("pressure"),
                    "{reason}"
                );
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn accumulator_below_precharge_is_warned() {
        let mut p = Params::paper();
        p.P_0 = p.P_p;
        let m = Model::new(Suspension::Kds, p).unwrap();
        let input = excitation(0.2, 1.0);
        let t = run(&m, &input, Method::Rk4, Dynamics::Nonlinear, 1e-4);
        assert!(!t.warnings.is_empty());
        assert!(
            t.warnings[0].message.contains("precharge"),
            "{:?}",
            t.warnings
        );
        // At 40 bar the same run stays above it.
        let t = run(&vkds(), &input, Method::Rk4, Dynamics::Nonlinear, 1e-4);
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    }

    #[test]
    fn energy_balance_closes_along_a_run() {
        let m = vkds();
        let input = excitation(0.2, 1.0);
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.2, 1e-3);
        o.dt = Some(1e-4);
        o.track_energy = true;
        let t = simulate(&m, &input, &o).unwrap();
        let e = t.energy.unwrap();
        let residual = *e.residual().last().unwrap();
        let scale = e.work_input.iter().map(|w| w.abs()).fold(0.0, f64::max);
        assert!(
            residual.abs() < 1e-6 * scale,
            "residual {residual:e} J of {scale:e} J"
        );
    }

    #[test]
    fn a_batch_gives_the_same_runs_on_one_and_two_threads() {
        let input = excitation(0.2, 1.0);
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.2, 1e-3);
        o.dt = Some(1e-4);
        let conventional = Model::new(Suspension::Conventional, Params::paper()).unwrap();
        let jobs = vec![
            (vkds(), input.clone(), o.clone()),
            (conventional, input.clone(), o.clone()),
            (vkds(), input, o),
        ];
        let one = simulate_many(&jobs, Some(1)).unwrap();
        let two = simulate_many(&jobs, Some(2)).unwrap();
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.as_ref().unwrap(), b.as_ref().unwrap());
        }
        assert!(simulate_many(&jobs, Some(0)).is_err());
    }

    fn design(p_0: f64, k_h_f: f64) -> Model {
        let mut p = Params::paper();
        p.set("P_0", p_0).unwrap();
        p.set("K_h_f", k_h_f).unwrap();
        Model::new(Suspension::Kds, p).unwrap()
    }

    #[test]
    fn lockstep_batches_are_bit_identical_to_the_runs_alone() {
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.3, 1e-3);
        o.dt = Some(1e-4);
        let mut energy = o.clone();
        energy.track_energy = true;
        let conventional = Model::new(Suspension::Conventional, Params::paper()).unwrap();
        // Six VKDS designs (a group of four and one of two, padded), two VCS runs, and a run
        // with the power balance (not lockstep), interleaved.
        let mut jobs = Vec::new();
        for k in 0..6 {
            let model = design(25e5 + 1e5 * k as f64, 15e3 + 1e3 * k as f64);
            jobs.push((model, excitation(0.3, 1.0 + 0.1 * k as f64), o.clone()));
            if k % 3 == 0 {
                jobs.push((conventional.clone(), excitation(0.3, 0.5), o.clone()));
            }
        }
        jobs.push((vkds(), excitation(0.3, 1.0), energy));
        let groups = lockstep_groups(&jobs);
        assert!(groups.iter().any(|g| g.len() == LANES), "{groups:?}");
        for threads in [1, 2] {
            let batch = simulate_many(&jobs, Some(threads)).unwrap();
            for ((model, input, opts), together) in jobs.iter().zip(&batch) {
                let alone = simulate(model, input, opts).unwrap();
                assert_eq!(together.as_ref().unwrap(), &alone);
            }
        }
    }

    #[test]
    fn lanes_with_their_own_sample_times_are_bit_identical_too() {
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.3, 1e-3);
        o.dt = Some(1e-4);
        // A signal on a 2 ms grid (the others' is 1 ms).
        let coarse = |scale: f64| {
            let n = 151;
            let mut v = vec![0.0; n * N_INPUTS];
            for k in 0..n {
                v[k * N_INPUTS + 1] = scale * 1e-4 * k as f64;
                v[k * N_INPUTS + 4] = scale * 40.0 * k as f64;
            }
            InputSignal::uniform(0.0, 2e-3, v).unwrap()
        };
        // Group 1: the lanes' grids differ (each keeps its cursor). Group 2: all on the coarse
        // grid (one shared table).
        let mut jobs = Vec::new();
        for k in 0..4 {
            let model = design(26e5 + 1e5 * k as f64, 16e3);
            let input = if k == 2 {
                coarse(1.0)
            } else {
                excitation(0.3, 1.0 + 0.2 * k as f64)
            };
            jobs.push((model, input, o.clone()));
        }
        for k in 0..4 {
            jobs.push((
                design(30e5, 14e3 + 1e3 * k as f64),
                coarse(1.0 + 0.5 * k as f64),
                o.clone(),
            ));
        }
        assert_eq!(
            lockstep_groups(&jobs),
            vec![vec![0, 1, 2, 3], vec![4, 5, 6, 7]]
        );
        let batch = simulate_many(&jobs, Some(1)).unwrap();
        for ((model, input, opts), together) in jobs.iter().zip(&batch) {
            let alone = simulate(model, input, opts).unwrap();
            assert_eq!(together.as_ref().unwrap(), &alone);
        }
    }

    #[test]
    fn a_failing_lane_gets_the_error_of_a_per_step_check_and_spares_the_others() {
        // A roll moment far beyond any manoeuvre strokes a cylinder until a chamber empties.
        let mut v = vec![0.0; 2 * N_INPUTS];
        v[4] = 2e6;
        v[N_INPUTS + 4] = 2e6;
        let violent = InputSignal::new(vec![0.0, 1.0], v).unwrap();
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 1.0, 1e-3);
        o.dt = Some(1e-4);
        let alone = simulate(&vkds(), &violent, &o).unwrap_err();
        let KdsError::Integration { t, .. } = &alone else {
            panic!("{alone:?}");
        };
        assert!(*t > 0.0 && *t < 1.0, "{alone}");
        // The generic RK4 (with the power balance) checks every step: the same first failure.
        let mut checked = o.clone();
        checked.track_energy = true;
        assert_eq!(simulate(&vkds(), &violent, &checked).unwrap_err(), alone);
        let calm = excitation(1.0, 1.0);
        let jobs = vec![
            (vkds(), calm.clone(), o.clone()),
            (vkds(), violent, o.clone()),
            (design(28e5, 16e3), calm.clone(), o.clone()),
        ];
        let batch = simulate_many(&jobs, Some(1)).unwrap();
        assert_eq!(batch[1].as_ref().unwrap_err(), &alone);
        for k in [0, 2] {
            let (model, input, opts) = &jobs[k];
            assert_eq!(
                batch[k].as_ref().unwrap(),
                &simulate(model, input, opts).unwrap()
            );
        }
    }

    #[test]
    fn the_default_step_is_the_largest_safe_divisor_of_the_sample_step() {
        assert_eq!(default_dt(&vkds(), DEFAULT_SAMPLE_DT).unwrap(), 1e-4);
        let err = default_dt(&vkds(), 1.234_567e-7).unwrap_err();
        assert!(err.to_string().contains("give dt"), "{err}");
    }

    #[test]
    fn a_huge_run_is_refused_with_its_true_size_before_allocating() {
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 1e300, 1e-3);
        o.dt = Some(1e-4);
        match simulate(&vkds(), &InputSignal::zero(0.0, 1.0).unwrap(), &o) {
            Err(KdsError::TooLarge { what, bytes, .. }) => {
                assert_eq!(what, "trajectory samples");
                // t, 32 states, 5 inputs, 5 rates and the adaptive method's sample time.
                assert!(bytes >= 1e303 * 8.0 * 44.0, "{bytes:e}");
            }
            other => panic!("{other:?}"),
        }
        // The step count is the float one, not a saturated usize.
        let err = fixed_step_grid(1e300, 1e-4, 1e-3, 1000)
            .unwrap_err()
            .to_string();
        assert!(err.contains("1.0000e304 steps needed"), "{err}");
    }

    #[test]
    fn options_are_checked_by_name() {
        let mut o = SimOptions::new(Method::Exact, Dynamics::Nonlinear, 1.0, 1e-3);
        assert!(o
            .validate()
            .unwrap_err()
            .to_string()
            .contains("dynamics='linear'"));
        o.method = Method::Rk4;
        o.rtol = -1.0;
        assert!(o.validate().unwrap_err().to_string().starts_with("rtol"));
        o.rtol = 1e-6;
        o.sample_dt = 0.0;
        assert!(o
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("sample_dt"));
    }
}
