//! Time integration of the model: fixed-step RK4 (refused above its stability limit), the
//! Dormand–Prince 5(4) pair with error control and dense output, and the exact discretization
//! of the linear model (via [`crate::linear::Discretized`], first-order hold).
//!
//! Every loop is bounded (`max_steps`); a state that stops being finite, empties a chamber or
//! drives a pressure to zero ends the run with [`KdsError::Integration`] naming the time and the
//! cause. The hot loops work on stack buffers: no allocation per step.

use crate::error::{KdsError, Result};
use crate::linear::{balance, Discretized, Hold};
#[cfg(test)]
use crate::model::BETA as BETA_A;
use crate::model::{Model, MAX_STATES, N_INPUTS, P_A1};
use crate::signal::{Cursor, InputSignal};
use nalgebra::DMatrix;

/// Extra states that integrate the power balance: input work, dissipated work, and the
/// compressibility flux (J).
pub const N_WORK: usize = 3;
const BUF: usize = MAX_STATES + N_WORK;

/// Which integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Classical fourth-order Runge–Kutta with a fixed step.
    Rk4,
    /// Dormand–Prince 5(4), error per step below `atol + rtol |x|`, dense output.
    Adaptive,
    /// Exact discretization of the linear model (first-order hold of the input).
    Exact,
}

impl Method {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "rk4" => Ok(Method::Rk4),
            "adaptive" | "dopri5" => Ok(Method::Adaptive),
            "exact" => Ok(Method::Exact),
            other => Err(KdsError::invalid_input(
                "method",
                format!("must be 'rk4', 'adaptive' or 'exact', got '{other}'"),
            )),
        }
    }
}

/// Which equations are integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dynamics {
    /// MODEL.md's nonlinear right-hand side ([`Model::rhs`]).
    Nonlinear,
    /// ẋ = A (x − x_eq) + B u about static equilibrium.
    Linear,
}

impl Dynamics {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "nonlinear" => Ok(Dynamics::Nonlinear),
            "linear" => Ok(Dynamics::Linear),
            other => Err(KdsError::invalid_input(
                "model",
                format!("must be 'nonlinear' or 'linear', got '{other}'"),
            )),
        }
    }
}

/// Options of one run. Times in s.
#[derive(Clone, Debug)]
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
            rtol: 1e-6,
            atol: Vec::new(),
            max_steps: 50_000_000,
            track_energy: false,
            x0: None,
        }
    }
}

/// The largest stable RK4 step of a linear system and the mode that sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimit {
    /// Largest dt (s) with |R(dt λ)| ≤ 1 for every eigenvalue λ.
    pub dt_max: f64,
    /// |λ| / 2π of the limiting eigenvalue (Hz).
    pub fastest_hz: f64,
    /// The limiting eigenvalue (re, im), 1/s.
    pub eigenvalue: (f64, f64),
}

/// Something worth knowing about a run that did not stop it.
#[derive(Clone, Debug, PartialEq)]
pub struct SimWarning {
    pub t: f64,
    pub message: String,
}

/// Work counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub steps: usize,
    pub rejected: usize,
    pub rhs_evaluations: usize,
    pub dt_min: f64,
    pub dt_max: f64,
}

/// Energy bookkeeping along a run (J), per sample: stored energy and the integrated terms of
/// dE/dt = input − dissipation − compressibility_flux.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnergyTrack {
    pub stored: Vec<f64>,
    pub work_input: Vec<f64>,
    pub work_dissipated: Vec<f64>,
    pub work_compressibility: Vec<f64>,
}

/// A simulated history, sampled at `t`. Row-major arrays, one row per sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub n_states: usize,
    pub t: Vec<f64>,
    /// Absolute states (pressures in Pa absolute, also for the linear model).
    pub states: Vec<f64>,
    /// ẋ at the samples (from the integrated equations).
    pub derivatives: Vec<f64>,
    pub inputs: Vec<f64>,
    /// Derivative of the input interpolant (road velocities m/s, moment rate N m/s).
    pub input_rates: Vec<f64>,
    pub energy: Option<EnergyTrack>,
    pub warnings: Vec<SimWarning>,
    pub stats: Stats,
    /// The RK4 stability limit checked before a fixed-step run.
    pub stability: Option<StabilityLimit>,
}

// ---- stability -------------------------------------------------------------------------------

/// |R(z)| of RK4, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
fn rk4_amplification(re: f64, im: f64) -> f64 {
    // Horner in complex arithmetic.
    let c = [1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0];
    let (mut pr, mut pi) = (c[0], 0.0);
    for &ck in &c[1..] {
        let (nr, ni) = (pr * re - pi * im + ck, pr * im + pi * re);
        pr = nr;
        pi = ni;
    }
    (pr * pr + pi * pi).sqrt()
}

/// The radius where the ray from 0 with direction (cos, sin) leaves RK4's stability region.
fn rk4_ray_radius(cos: f64, sin: f64) -> f64 {
    // The region lies inside |z| < 3; scan for the first exit, then bisect.
    const SCAN: usize = 600;
    let r_max = 3.0;
    let outside = |r: f64| rk4_amplification(r * cos, r * sin) > 1.0;
    let mut lo = 0.0;
    let mut hi = r_max;
    for k in 1..=SCAN {
        let r = r_max * k as f64 / SCAN as f64;
        if outside(r) {
            hi = r;
            break;
        }
        lo = r;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if outside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// The RK4 step limit of ẋ = A x from the eigenvalues of A (balanced first: the VKDS matrix
/// mixes Pa, m and m³/s), on the exact boundary |R(hλ)| = 1 along each eigenvalue's ray.
pub fn rk4_stability_limit(a: &DMatrix<f64>) -> Result<StabilityLimit> {
    let n = a.nrows();
    let d = balance(a);
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let eig = m.eigenvalues().map_err(|e| KdsError::Convergence {
        region: "RK4 stability limit".into(),
        reason: format!("eigenvalues of the linear model failed: {e:?}"),
    })?;
    let mut best = StabilityLimit {
        dt_max: f64::INFINITY,
        fastest_hz: 0.0,
        eigenvalue: (0.0, 0.0),
    };
    let scale = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
    for l in &eig {
        let modulus = l.norm();
        if modulus <= 1e-12 * scale.max(1.0) {
            continue;
        }
        let mut re = l.re;
        // An undamped mode (re = 0 up to rounding) sits on the imaginary axis.
        if re.abs() <= 1e-10 * modulus {
            re = 0.0;
        }
        if re > 0.0 {
            // A growing mode grows under any step; it does not bound dt.
            continue;
        }
        let h = rk4_ray_radius(re / modulus, l.im.abs() / modulus) / modulus;
        if h < best.dt_max {
            best = StabilityLimit {
                dt_max: h,
                fastest_hz: modulus / (2.0 * std::f64::consts::PI),
                eigenvalue: (l.re, l.im),
            };
        }
    }
    Ok(best)
}

// ---- the systems integrated ------------------------------------------------------------------

/// What the integrators need of a set of equations.
trait System {
    /// Number of integrated states (may include the work quadratures).
    fn n(&self) -> usize;
    /// Number of model states (without the quadratures).
    fn n_model(&self) -> usize;
    fn rhs(&self, x: &[f64], u: &[f64; N_INPUTS], rate: &[f64; N_INPUTS], dx: &mut [f64]);
    /// Cheap test run every step.
    fn healthy(&self, x: &[f64]) -> bool;
    /// Why `x` is not healthy (only called after `healthy` said no).
    fn diagnose(&self, x: &[f64]) -> String;
    /// Accumulator pressures (nonlinear VKDS) for the precharge warning.
    fn accumulators(&self, x: &[f64]) -> Option<[f64; 2]>;
    fn energy(&self, _x: &[f64], _u: &[f64; N_INPUTS]) -> Option<f64> {
        None
    }
}

struct Nonlinear<'a> {
    model: &'a Model,
    energy: bool,
    n_model: usize,
}

impl System for Nonlinear<'_> {
    fn n(&self) -> usize {
        self.n_model + if self.energy { N_WORK } else { 0 }
    }
    fn n_model(&self) -> usize {
        self.n_model
    }
    #[inline(always)]
    fn rhs(&self, x: &[f64], u: &[f64; N_INPUTS], rate: &[f64; N_INPUTS], dx: &mut [f64]) {
        let n = self.n_model;
        self.model.rhs(&x[..n], u, &mut dx[..n]);
        if self.energy {
            let pb = self.model.power_balance(&x[..n], u, rate);
            dx[n] = pb.input;
            dx[n + 1] = pb.dissipation;
            dx[n + 2] = pb.compressibility_flux;
        }
    }
    #[inline(always)]
    fn healthy(&self, x: &[f64]) -> bool {
        let x = &x[..self.n_model];
        // NaN and ±Inf propagate through a sum (physical states cannot overflow it): one
        // reduction instead of a branch per entry on the hot path.
        if !x.iter().sum::<f64>().is_finite() {
            return false;
        }
        if self.model.is_kds() {
            let h = self.model.hydraulic_offset();
            let hy = &self.model.hydraulics;
            for axle in 0..2 {
                let [top, bottom] = hy.chamber_volumes(self.model.stroke(x, axle));
                if top <= 0.0 || bottom <= 0.0 {
                    return false;
                }
            }
            if x[h..h + 6].iter().any(|&p| p <= 0.0) {
                return false;
            }
        }
        true
    }
    fn diagnose(&self, x: &[f64]) -> String {
        match self.model.check_state(&x[..self.n_model]) {
            Err(KdsError::InvalidInput { what, reason }) => format!("{what} {reason}"),
            Err(e) => e.to_string(),
            Ok(()) => "the state left the model's domain".into(),
        }
    }
    fn accumulators(&self, x: &[f64]) -> Option<[f64; 2]> {
        if self.model.is_kds() {
            let h = self.model.hydraulic_offset() + P_A1;
            Some([x[h], x[h + 1]])
        } else {
            None
        }
    }
    fn energy(&self, x: &[f64], u: &[f64; N_INPUTS]) -> Option<f64> {
        self.energy
            .then(|| self.model.energy(&x[..self.n_model], u).total())
    }
}

/// ẋ = A (x − x_eq) + B u with row-major A and B.
struct Linear {
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    x_eq: Vec<f64>,
    names: Vec<String>,
}

impl Linear {
    fn new(model: &Model) -> Self {
        let (a, b) = model.linearize();
        let n = a.nrows();
        Linear {
            n,
            a: (0..n * n).map(|k| a[(k / n, k % n)]).collect(),
            b: (0..n * N_INPUTS)
                .map(|k| b[(k / N_INPUTS, k % N_INPUTS)])
                .collect(),
            x_eq: model.equilibrium(),
            names: model.state_names(),
        }
    }
}

impl System for Linear {
    fn n(&self) -> usize {
        self.n
    }
    fn n_model(&self) -> usize {
        self.n
    }
    #[inline(always)]
    fn rhs(&self, x: &[f64], u: &[f64; N_INPUTS], _rate: &[f64; N_INPUTS], dx: &mut [f64]) {
        let n = self.n;
        let mut dev = [0.0; MAX_STATES];
        for i in 0..n {
            dev[i] = x[i] - self.x_eq[i];
        }
        for (i, out) in dx.iter_mut().enumerate().take(n) {
            let row = &self.a[i * n..(i + 1) * n];
            let mut acc = 0.0;
            for j in 0..n {
                acc += row[j] * dev[j];
            }
            let brow = &self.b[i * N_INPUTS..(i + 1) * N_INPUTS];
            for k in 0..N_INPUTS {
                acc += brow[k] * u[k];
            }
            *out = acc;
        }
    }
    fn healthy(&self, x: &[f64]) -> bool {
        x[..self.n].iter().all(|v| v.is_finite())
    }
    fn diagnose(&self, x: &[f64]) -> String {
        match x[..self.n].iter().position(|v| !v.is_finite()) {
            Some(i) => format!("state {} must be finite, got {}", self.names[i], x[i]),
            None => "the state left the model's domain".into(),
        }
    }
    fn accumulators(&self, _x: &[f64]) -> Option<[f64; 2]> {
        None
    }
}

// ---- recording -------------------------------------------------------------------------------

struct Recorder {
    traj: Trajectory,
    n_model: usize,
    track_energy: bool,
    below_precharge: [bool; 2],
    precharge: f64,
}

impl Recorder {
    fn new(n_model: usize, samples: usize, track_energy: bool, precharge: f64) -> Self {
        let mut traj = Trajectory {
            n_states: n_model,
            ..Trajectory::default()
        };
        traj.t.reserve(samples);
        traj.states.reserve(samples * n_model);
        traj.derivatives.reserve(samples * n_model);
        traj.inputs.reserve(samples * N_INPUTS);
        traj.input_rates.reserve(samples * N_INPUTS);
        if track_energy {
            traj.energy = Some(EnergyTrack::default());
        }
        Recorder {
            traj,
            n_model,
            track_energy,
            below_precharge: [false; 2],
            precharge,
        }
    }

    fn record<S: System>(&mut self, sys: &S, t: f64, x: &[f64], cursor: &mut Cursor<'_>) {
        cursor.seek(t);
        let (u, rate) = (cursor.value(t), cursor.rate());
        let mut dx = [0.0; BUF];
        sys.rhs(x, &u, &rate, &mut dx[..sys.n()]);
        self.traj.stats.rhs_evaluations += 1;
        let n = self.n_model;
        self.traj.t.push(t);
        self.traj.states.extend_from_slice(&x[..n]);
        self.traj.derivatives.extend_from_slice(&dx[..n]);
        self.traj.inputs.extend_from_slice(&u);
        self.traj.input_rates.extend_from_slice(&rate);
        if self.track_energy {
            let stored = sys.energy(x, &u).unwrap_or(f64::NAN);
            if let Some(e) = self.traj.energy.as_mut() {
                e.stored.push(stored);
                e.work_input.push(x[n]);
                e.work_dissipated.push(x[n + 1]);
                e.work_compressibility.push(x[n + 2]);
            }
        }
    }

    /// MODEL.md §3: below its precharge a real accumulator would be empty; say when.
    #[inline(always)]
    fn watch<S: System>(&mut self, sys: &S, t: f64, x: &[f64]) {
        if let Some(p) = sys.accumulators(x) {
            for (k, &pk) in p.iter().enumerate() {
                if pk < self.precharge && !self.below_precharge[k] {
                    self.below_precharge[k] = true;
                    self.traj.warnings.push(SimWarning {
                        t,
                        message: format!(
                            "accumulator {} fell below its precharge P_p = {:.4e} Pa at t = {t:.4} s \
                             (P_a{} = {:.4e} Pa): a real accumulator would be empty there and the \
                             gas law used beyond it is not physical",
                            k + 1,
                            self.precharge,
                            k + 1,
                            pk
                        ),
                    });
                }
            }
        }
    }
}

// ---- the run ---------------------------------------------------------------------------------

fn integration_error(t: f64, dt: f64, reason: impl Into<String>) -> KdsError {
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
fn sample_times(t_end: f64, sample_dt: f64) -> Vec<f64> {
    let k_max = (t_end / sample_dt + 1e-9).floor() as usize;
    let mut t: Vec<f64> = (0..=k_max).map(|k| k as f64 * sample_dt).collect();
    if t_end - k_max as f64 * sample_dt > 1e-9 * sample_dt {
        t.push(t_end);
    }
    t
}

/// Integer n with n·unit = span (to 1e-9 relative), or an error naming both.
fn whole_multiple(span: f64, unit: f64, what: &str, of: &str) -> Result<usize> {
    let n = (span / unit).round();
    if n < 1.0 || (n * unit - span).abs() > 1e-9 * span.abs().max(unit) {
        return Err(KdsError::invalid_input(
            what,
            format!("{span:e} s must be a whole multiple of {of} = {unit:e} s"),
        ));
    }
    Ok(n as usize)
}

/// Steps to t_end and steps per output sample of a fixed-step run, refused up front when the
/// run would exceed `max_steps`.
fn fixed_step_grid(
    t_end: f64,
    dt: f64,
    sample_dt: f64,
    max_steps: usize,
) -> Result<(usize, usize)> {
    let steps = whole_multiple(t_end, dt, "t_end", "dt")?;
    let stride = whole_multiple(sample_dt, dt, "sample_dt", "dt")?;
    if steps > max_steps {
        return Err(integration_error(
            0.0,
            dt,
            format!("{steps} steps needed, more than max_steps = {max_steps}"),
        ));
    }
    Ok((steps, stride))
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

/// Simulate `model` driven by `input` from t = 0 to `opts.t_end`.
pub fn simulate(model: &Model, input: &InputSignal, opts: &SimOptions) -> Result<Trajectory> {
    let t_end = positive(opts.t_end, "t_end")?;
    let sample_dt = positive(opts.sample_dt, "sample_dt")?;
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
    let ns = model.n_states();
    let x0 = match &opts.x0 {
        Some(x0) => {
            model.check_state(x0)?;
            x0.clone()
        }
        None => model.equilibrium(),
    };
    if opts.track_energy && opts.dynamics == Dynamics::Linear {
        return Err(KdsError::invalid_input(
            "energy",
            "the energy balance is tracked for the nonlinear model only",
        ));
    }
    let n_aug = ns + if opts.track_energy { N_WORK } else { 0 };
    let atol = if opts.atol.is_empty() {
        let mut a = default_atol(model, opts.rtol);
        a.truncate(n_aug);
        a
    } else if opts.atol.len() == 1 {
        vec![opts.atol[0]; n_aug]
    } else if opts.atol.len() == ns {
        let mut a = opts.atol.clone();
        a.resize(a.len() + n_aug - ns, opts.rtol);
        a
    } else {
        return Err(KdsError::invalid_input(
            "atol",
            format!(
                "must be a scalar or have {ns} entries, got {}",
                opts.atol.len()
            ),
        ));
    };
    let mut x = [0.0; BUF];
    x[..ns].copy_from_slice(&x0);
    let precharge = model.params.P_p;
    let needs_step = |what: &str| -> Result<f64> {
        match opts.dt {
            Some(dt) => positive(dt, "dt"),
            None => Err(KdsError::invalid_input(
                "dt",
                format!("method '{what}' needs a step dt"),
            )),
        }
    };
    match (opts.method, opts.dynamics) {
        (Method::Exact, Dynamics::Nonlinear) => Err(KdsError::invalid_input(
            "method",
            "'exact' discretizes the linear model only: use model='linear' (or method 'rk4' / \
             'adaptive' for the nonlinear model)",
        )),
        (Method::Exact, Dynamics::Linear) => {
            let dt = needs_step("exact")?;
            exact_run(model, input, &x0, t_end, dt, sample_dt, opts.max_steps)
        }
        (Method::Rk4, dynamics) => {
            let dt = needs_step("rk4")?;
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
            let mut traj = match dynamics {
                Dynamics::Nonlinear => {
                    let sys = Nonlinear {
                        model,
                        energy: opts.track_energy,
                        n_model: ns,
                    };
                    rk4_run(
                        &sys,
                        input,
                        &mut x,
                        t_end,
                        dt,
                        sample_dt,
                        opts.max_steps,
                        precharge,
                    )?
                }
                Dynamics::Linear => {
                    let sys = Linear::new(model);
                    rk4_run(
                        &sys,
                        input,
                        &mut x,
                        t_end,
                        dt,
                        sample_dt,
                        opts.max_steps,
                        precharge,
                    )?
                }
            };
            traj.stability = Some(limit);
            Ok(traj)
        }
        (Method::Adaptive, dynamics) => {
            let rtol = opts.rtol;
            if !(rtol.is_finite() && rtol > 0.0)
                || atol.iter().any(|a| !(a.is_finite() && *a >= 0.0))
            {
                return Err(KdsError::invalid_input(
                    "rtol, atol",
                    format!("rtol must be > 0 and atol >= 0, finite; got rtol = {rtol}"),
                ));
            }
            let h0 = opts.dt.map(|h| positive(h, "dt")).transpose()?;
            let ctl = Control {
                rtol,
                atol: &atol,
                h0,
                max_steps: opts.max_steps,
                fsal: !opts.track_energy,
            };
            match dynamics {
                Dynamics::Nonlinear => {
                    let sys = Nonlinear {
                        model,
                        energy: opts.track_energy,
                        n_model: ns,
                    };
                    dopri_run(&sys, input, &mut x, t_end, sample_dt, &ctl, precharge)
                }
                Dynamics::Linear => {
                    let sys = Linear::new(model);
                    dopri_run(&sys, input, &mut x, t_end, sample_dt, &ctl, precharge)
                }
            }
        }
    }
}

/// Fixed-step RK4 from t = 0; `x` holds the initial state (and zeroed work quadratures).
#[allow(clippy::too_many_arguments)]
fn rk4_run<S: System>(
    sys: &S,
    input: &InputSignal,
    x: &mut [f64; BUF],
    t_end: f64,
    dt: f64,
    sample_dt: f64,
    max_steps: usize,
    precharge: f64,
) -> Result<Trajectory> {
    let (steps, stride) = fixed_step_grid(t_end, dt, sample_dt, max_steps)?;
    let n = sys.n();
    let mut rec = Recorder::new(sys.n_model(), steps / stride + 2, false, precharge);
    rec.track_energy = n > sys.n_model();
    if rec.track_energy {
        rec.traj.energy = Some(EnergyTrack::default());
    }
    let mut cursor = input.cursor();
    rec.record(sys, 0.0, &x[..], &mut cursor);
    let (mut k1, mut k2, mut k3, mut k4, mut stage) =
        ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
    for step in 0..steps {
        let t = step as f64 * dt;
        let (tm, t1) = (t + 0.5 * dt, (step + 1) as f64 * dt);
        cursor.seek(t);
        let (u0, r0) = (cursor.value(t), cursor.rate());
        cursor.seek(tm);
        let (uh, rh) = (cursor.value(tm), cursor.rate());
        cursor.seek(t1);
        // The step's own segment gives the road velocity at its end (left derivative).
        let u1 = cursor.value(t1);
        sys.rhs(&x[..n], &u0, &r0, &mut k1[..n]);
        for i in 0..n {
            stage[i] = x[i] + 0.5 * dt * k1[i];
        }
        sys.rhs(&stage[..n], &uh, &rh, &mut k2[..n]);
        for i in 0..n {
            stage[i] = x[i] + 0.5 * dt * k2[i];
        }
        sys.rhs(&stage[..n], &uh, &rh, &mut k3[..n]);
        for i in 0..n {
            stage[i] = x[i] + dt * k3[i];
        }
        sys.rhs(&stage[..n], &u1, &rh, &mut k4[..n]);
        for i in 0..n {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        if !sys.healthy(&x[..]) {
            return Err(integration_error(t1, dt, sys.diagnose(&x[..])));
        }
        rec.watch(sys, t1, &x[..]);
        if (step + 1) % stride == 0 || step + 1 == steps {
            rec.record(sys, t1, &x[..], &mut cursor);
        }
    }
    rec.traj.stats = Stats {
        steps,
        rejected: 0,
        rhs_evaluations: 4 * steps + rec.traj.stats.rhs_evaluations,
        dt_min: dt,
        dt_max: dt,
    };
    Ok(rec.traj)
}

struct Control<'a> {
    rtol: f64,
    atol: &'a [f64],
    h0: Option<f64>,
    max_steps: usize,
    /// Reuse the last stage as the next first one (not when the work quadratures need the
    /// road velocity's right-hand value at a sample time).
    fsal: bool,
}

// Dormand–Prince 5(4) tableau (Hairer, Nørsett & Wanner, Solving ODEs I, p. 178) and the
// coefficients of its 4th-order continuous extension (Hairer's DOPRI5 code, CONTD5).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A2: [f64; 1] = [0.2];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
const B5: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// b5 − b4 (the error estimate), for stages 1..7.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Adaptive Dormand–Prince 5(4) with dense output at the sample times.
fn dopri_run<S: System>(
    sys: &S,
    input: &InputSignal,
    x: &mut [f64; BUF],
    t_end: f64,
    sample_dt: f64,
    ctl: &Control<'_>,
    precharge: f64,
) -> Result<Trajectory> {
    let n = sys.n();
    let samples = sample_times(t_end, sample_dt);
    let mut rec = Recorder::new(sys.n_model(), samples.len(), n > sys.n_model(), precharge);
    let mut cursor = input.cursor();
    let mut out_cursor = input.cursor();
    rec.record(sys, 0.0, &x[..], &mut out_cursor);
    let mut next_sample = 1;
    let mut k = [[0.0; BUF]; 7];
    let mut stage = [0.0; BUF];
    let mut x_new = [0.0; BUF];
    let mut dense = [[0.0; BUF]; 5];
    let mut stats = Stats {
        dt_min: f64::INFINITY,
        ..Stats::default()
    };
    let mut evals = 0usize;
    let eval = |t: f64, cursor: &mut Cursor<'_>| {
        cursor.seek(t);
        (cursor.value(t), cursor.rate())
    };
    let mut t = 0.0;
    let (u, r) = eval(t, &mut cursor);
    sys.rhs(&x[..n], &u, &r, &mut k[0][..n]);
    evals += 1;
    // Initial step: the user's guess, or a fraction of the time a first-order move needs to
    // change the state by its tolerance (Hairer's HINIT, first part).
    let mut h = match ctl.h0 {
        Some(h) => h,
        None => {
            let (mut d0, mut d1) = (0.0f64, 0.0f64);
            for i in 0..n {
                let sc = ctl.atol[i] + ctl.rtol * x[i].abs();
                d0 += (x[i] / sc).powi(2);
                d1 += (k[0][i] / sc).powi(2);
            }
            let (d0, d1) = ((d0 / n as f64).sqrt(), (d1 / n as f64).sqrt());
            if d0 < 1e-5 || d1 < 1e-5 {
                1e-6
            } else {
                (0.01 * d0 / d1).min(sample_dt)
            }
        }
    }
    .min(t_end);
    let mut fresh_k1 = false;
    let mut attempts = 0usize;
    let mut last_error_ratio = 1e-4f64;
    while t < t_end {
        attempts += 1;
        if attempts > ctl.max_steps {
            return Err(integration_error(
                t,
                h,
                format!(
                    "max_steps = {} steps reached before t_end = {t_end} s",
                    ctl.max_steps
                ),
            ));
        }
        let h_floor = 1e-14f64.max(16.0 * f64::EPSILON * t.abs());
        if h < h_floor {
            let why = if sys.healthy(&x_new[..]) {
                "the error estimate could not be met".to_string()
            } else {
                sys.diagnose(&x_new[..])
            };
            return Err(integration_error(
                t,
                h,
                format!("step size collapsed below {h_floor:.1e} s: {why}"),
            ));
        }
        if t + h > t_end || t + 1.01 * h > t_end {
            h = t_end - t;
        }
        if fresh_k1 {
            let (u, r) = eval(t, &mut cursor);
            sys.rhs(&x[..n], &u, &r, &mut k[0][..n]);
            evals += 1;
            fresh_k1 = false;
        }
        // Stages 2..7; the input rate at the step's end is the last segment's (left) slope.
        let rows: [&[f64]; 6] = [&A2, &A3, &A4, &A5, &A6, &B5];
        let mut last_rate = [0.0; N_INPUTS];
        for s in 1..7 {
            let a = rows[s - 1];
            for i in 0..n {
                let mut acc = 0.0;
                for (j, aj) in a.iter().enumerate() {
                    acc += aj * k[j][i];
                }
                stage[i] = x[i] + h * acc;
            }
            let ts = t + C[s] * h;
            let (u, mut r) = eval(ts, &mut cursor);
            if C[s] == 1.0 {
                r = last_rate;
            } else {
                last_rate = r;
            }
            let tail = &mut k[s..];
            sys.rhs(&stage[..n], &u, &r, &mut tail[0][..n]);
            if s == 6 {
                x_new[..n].copy_from_slice(&stage[..n]);
            }
        }
        evals += 6;
        // Error of the embedded 4th-order solution, RMS over states scaled by the tolerance.
        let mut err = 0.0;
        for i in 0..n {
            let mut e = 0.0;
            for (j, ej) in E.iter().enumerate() {
                e += ej * k[j][i];
            }
            let sc = ctl.atol[i] + ctl.rtol * x[i].abs().max(x_new[i].abs());
            err += (h * e / sc).powi(2);
        }
        let err = (err / n as f64).sqrt();
        let ok = err.is_finite() && sys.healthy(&x_new[..]);
        if !ok {
            // A step that leaves the domain (or overflows) is retried much shorter.
            stats.rejected += 1;
            h *= 0.25;
            fresh_k1 = !ctl.fsal;
            continue;
        }
        if err > 1.0 {
            stats.rejected += 1;
            h *= (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
            continue;
        }
        // Accepted: dense output coefficients, then the samples inside (t, t + h].
        for i in 0..n {
            let ydiff = x_new[i] - x[i];
            let bspl = h * k[0][i] - ydiff;
            dense[0][i] = x[i];
            dense[1][i] = ydiff;
            dense[2][i] = bspl;
            dense[3][i] = ydiff - h * k[6][i] - bspl;
            let mut acc = 0.0;
            for (j, dj) in D.iter().enumerate() {
                acc += dj * k[j][i];
            }
            dense[4][i] = h * acc;
        }
        let t_new = if t + h >= t_end { t_end } else { t + h };
        while next_sample < samples.len() && samples[next_sample] <= t_new * (1.0 + 1e-14) {
            let ts = samples[next_sample];
            let theta = ((ts - t) / h).clamp(0.0, 1.0);
            let theta1 = 1.0 - theta;
            let mut xs = [0.0; BUF];
            for i in 0..n {
                xs[i] = dense[0][i]
                    + theta
                        * (dense[1][i]
                            + theta1
                                * (dense[2][i] + theta * (dense[3][i] + theta1 * dense[4][i])));
            }
            rec.record(sys, ts, &xs[..], &mut out_cursor);
            next_sample += 1;
        }
        x[..n].copy_from_slice(&x_new[..n]);
        t = t_new;
        stats.steps += 1;
        stats.dt_min = stats.dt_min.min(h);
        stats.dt_max = stats.dt_max.max(h);
        rec.watch(sys, t, &x[..]);
        if ctl.fsal {
            let (first, rest) = k.split_at_mut(1);
            first[0][..n].copy_from_slice(&rest[5][..n]);
        } else {
            fresh_k1 = true;
        }
        // PI step-size controller (Hairer's DOPRI5: exponents 0.2 − 0.75·0.04 and 0.04).
        let err = err.max(1e-10);
        let factor = (0.9 * err.powf(-0.17) * last_error_ratio.powf(0.04)).clamp(0.2, 5.0);
        last_error_ratio = err;
        h *= factor;
    }
    stats.rhs_evaluations = evals + rec.traj.stats.rhs_evaluations;
    rec.traj.stats = stats;
    Ok(rec.traj)
}

/// The linear model's exact discretization with step `dt` and a first-order hold of the input
/// sampled on that grid (exact for the interpolant when its breakpoints lie on the grid).
fn exact_run(
    model: &Model,
    input: &InputSignal,
    x0: &[f64],
    t_end: f64,
    dt: f64,
    sample_dt: f64,
    max_steps: usize,
) -> Result<Trajectory> {
    let (steps, stride) = fixed_step_grid(t_end, dt, sample_dt, max_steps)?;
    let (a, b) = model.linearize();
    let disc = Discretized::new(&a, &b, dt, Hold::FirstOrder)?;
    let sys = Linear::new(model);
    let n = sys.n;
    let x_eq = model.equilibrium();
    let mut dev: Vec<f64> = (0..n).map(|i| x0[i] - x_eq[i]).collect();
    let mut next = vec![0.0; n];
    let mut absolute = [0.0; BUF];
    let mut rec = Recorder::new(n, steps / stride + 2, false, 0.0);
    let mut cursor = input.cursor();
    let mut u0 = input.value(0.0);
    rec.record(&sys, 0.0, x0, &mut cursor);
    for step in 0..steps {
        let t1 = (step + 1) as f64 * dt;
        let u1 = input.value(t1);
        disc.step(&dev, &u0, &u1, &mut next);
        std::mem::swap(&mut dev, &mut next);
        u0 = u1;
        for i in 0..n {
            absolute[i] = dev[i] + x_eq[i];
        }
        if (step + 1) % stride == 0 || step + 1 == steps {
            if !sys.healthy(&absolute[..n]) {
                return Err(integration_error(t1, dt, sys.diagnose(&absolute[..n])));
            }
            rec.record(&sys, t1, &absolute[..n], &mut cursor);
        }
    }
    rec.traj.stats = Stats {
        steps,
        rejected: 0,
        rhs_evaluations: rec.traj.stats.rhs_evaluations,
        dt_min: dt,
        dt_max: dt,
    };
    Ok(rec.traj)
}

/// Run many independent simulations in parallel (rayon's pool: `RAYON_NUM_THREADS` applies).
pub fn simulate_many(jobs: &[(Model, InputSignal, SimOptions)]) -> Vec<Result<Trajectory>> {
    use rayon::prelude::*;
    jobs.par_iter()
        .map(|(model, input, opts)| simulate(model, input, opts))
        .collect()
}

/// One classical fourth-order Runge–Kutta step of the nonlinear model from `x` at time `t`,
/// with the inputs given as a function of time. Works in place, no allocation.
pub fn rk4_step<F>(model: &Model, t: f64, dt: f64, x: &mut [f64], input: &F)
where
    F: Fn(f64) -> [f64; 5],
{
    let n = x.len();
    let mut k1 = [0.0; MAX_STATES];
    let mut k2 = [0.0; MAX_STATES];
    let mut k3 = [0.0; MAX_STATES];
    let mut k4 = [0.0; MAX_STATES];
    let mut stage = [0.0; MAX_STATES];
    let (u0, uh, u1) = (input(t), input(t + 0.5 * dt), input(t + dt));
    model.rhs(x, &u0, &mut k1[..n]);
    for i in 0..n {
        stage[i] = x[i] + 0.5 * dt * k1[i];
    }
    model.rhs(&stage[..n], &uh, &mut k2[..n]);
    for i in 0..n {
        stage[i] = x[i] + 0.5 * dt * k2[i];
    }
    model.rhs(&stage[..n], &uh, &mut k3[..n]);
    for i in 0..n {
        stage[i] = x[i] + dt * k3[i];
    }
    model.rhs(&stage[..n], &u1, &mut k4[..n]);
    for i in 0..n {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
    fn stability_limit_of_the_paper_vkds() {
        let m = vkds();
        let (a, _) = m.linearize();
        let lim = rk4_stability_limit(&a).unwrap();
        assert!((lim.dt_max - 2.6e-4).abs() < 0.15e-4, "{lim:?}");
        assert!((lim.fastest_hz - 1700.0).abs() < 30.0, "{lim:?}");
        // On the exact boundary, not the 2.83 approximation.
        let (re, im) = lim.eigenvalue;
        let g = rk4_amplification(lim.dt_max * re, lim.dt_max * im);
        assert!((g - 1.0).abs() < 1e-9, "|R| = {g}");
    }

    #[test]
    fn ray_radius_matches_known_boundary_points() {
        // Imaginary axis: |R(iy)| = 1 at y = 2√2; real axis: z ≈ −2.785293563.
        assert!((rk4_ray_radius(0.0, 1.0) - 8f64.sqrt()).abs() < 1e-9);
        assert!((rk4_ray_radius(-1.0, 0.0) - 2.785293563405282).abs() < 1e-9);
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
        eprintln!("RK4 orders {p1:.3} {p2:.3}");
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
        let last = e.stored.len() - 1;
        let residual = e.stored[last] - e.stored[0] - e.work_input[last]
            + e.work_dissipated[last]
            + e.work_compressibility[last];
        let scale = e.work_input.iter().map(|w| w.abs()).fold(0.0, f64::max);
        assert!(
            residual.abs() < 1e-6 * scale,
            "residual {residual:e} J of {scale:e} J"
        );
    }
}
