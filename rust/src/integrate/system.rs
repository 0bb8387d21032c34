//! The equations the integrators march: the [`System`] trait and its two implementations, the
//! nonlinear model (with the optional work quadratures of the power balance) and the linear
//! model about static equilibrium.

use super::Dynamics;
use crate::error::KdsError;
use crate::model::kernel::Constants;
use crate::model::{Model, MAX_STATES, N_INPUTS, P_A1};

/// Extra states that integrate the power balance: input work, dissipated work, and the
/// compressibility flux (J).
pub const N_WORK: usize = 3;
/// Stack buffers hold the largest state plus the work quadratures.
pub(crate) const BUF: usize = MAX_STATES + N_WORK;

/// What the integrators need of a set of equations.
pub(crate) trait System {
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
    /// Which equations these are (what a trajectory evaluates its derivatives with).
    fn dynamics(&self) -> Dynamics;
    fn energy(&self, _x: &[f64], _u: &[f64; N_INPUTS]) -> Option<f64> {
        None
    }
}

/// MODEL.md's nonlinear right-hand side ([`Model::rhs`]), optionally with the power balance.
pub(crate) struct Nonlinear<'a> {
    pub model: &'a Model,
    pub energy: bool,
    pub n_model: usize,
    /// The RHS kernel's constants, built once per run rather than per call.
    kernel: Constants<1>,
}

impl<'a> Nonlinear<'a> {
    pub fn new(model: &'a Model, energy: bool) -> Self {
        Nonlinear {
            model,
            energy,
            n_model: model.n_states(),
            kernel: Constants::new([model]),
        }
    }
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
        self.kernel
            .rhs_slices(self.model.suspension, &x[..n], u, &mut dx[..n]);
        if self.energy {
            let pb = self.model.power_balance(&x[..n], u, rate);
            dx[n] = pb.input;
            dx[n + 1] = pb.dissipation;
            dx[n + 2] = pb.compressibility_flux;
        }
    }
    #[inline(always)]
    fn healthy(&self, x: &[f64]) -> bool {
        let n = self.n_model;
        self.kernel
            .lane_healthy(self.model.suspension, 0, n, |i| x[i])
    }
    fn diagnose(&self, x: &[f64]) -> String {
        match self.model.check_state(&x[..self.n_model]) {
            Err(KdsError::InvalidInput { what, reason }) => format!("{what} {reason}"),
            Err(e) => e.to_string(),
            Ok(()) => "the state left the model's domain".into(),
        }
    }
    fn dynamics(&self) -> Dynamics {
        Dynamics::Nonlinear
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
pub(crate) struct Linear {
    pub n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    x_eq: Vec<f64>,
    names: Vec<String>,
}

impl Linear {
    pub fn new(model: &Model) -> Self {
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
    fn dynamics(&self) -> Dynamics {
        Dynamics::Linear
    }
    fn accumulators(&self, _x: &[f64]) -> Option<[f64; 2]> {
        None
    }
}
