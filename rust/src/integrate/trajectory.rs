//! What a run returns: the sampled history, its work counters and warnings, and the derived
//! channels of that history (computed on request, so a run that never reads them pays nothing).

use super::stability::StabilityLimit;
use super::system::{Linear, System};
use super::Dynamics;
use crate::model::kernel::Constants;
use crate::model::{Channels, Model, N_INPUTS};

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

impl EnergyTrack {
    /// ΔE − W_in + W_diss + W_comp at each sample: zero up to the integrator's error.
    pub fn residual(&self) -> Vec<f64> {
        let e0 = self.stored.first().copied().unwrap_or(0.0);
        (0..self.stored.len())
            .map(|k| {
                self.stored[k] - e0 - self.work_input[k]
                    + self.work_dissipated[k]
                    + self.work_compressibility[k]
            })
            .collect()
    }
}

/// A simulated history, sampled at `t`. Row-major arrays, one row per sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    pub n_states: usize,
    pub t: Vec<f64>,
    /// Absolute states (pressures in Pa absolute, also for the linear model).
    pub states: Vec<f64>,
    pub inputs: Vec<f64>,
    /// Derivative of the input interpolant (road velocities m/s, moment rate N m/s).
    pub input_rates: Vec<f64>,
    pub energy: Option<EnergyTrack>,
    pub warnings: Vec<SimWarning>,
    pub stats: Stats,
    /// The RK4 stability limit checked before a fixed-step run.
    pub stability: Option<StabilityLimit>,
    /// The equations integrated (the derivatives are those of these).
    pub dynamics: Dynamics,
}

/// Names of the energy channels, in the order [`Trajectory::channels`] appends them.
pub const ENERGY_CHANNELS: [&str; 5] = [
    "energy_stored",
    "work_input",
    "work_dissipated",
    "work_compressibility",
    "energy_residual",
];

impl Trajectory {
    /// Every channel of this history for the `model` that produced it: the model's derived
    /// channels ([`Model::channels`]) and, when the energy was tracked, the energy channels.
    pub fn channels(&self, model: &Model) -> Channels {
        channels_of(
            model,
            self.dynamics,
            &self.states,
            &self.inputs,
            self.energy.as_ref(),
        )
    }

    /// ẋ at the samples, row-major like `states`: the integrated equations (`dynamics`) at
    /// each sample's state and input, the same values the integrator's own evaluation there
    /// gives.
    pub fn derivatives(&self, model: &Model) -> Vec<f64> {
        derivatives_of(model, self.dynamics, &self.states, &self.inputs)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// [`Trajectory::channels`] of sampled arrays held elsewhere (the binding keeps them in NumPy).
pub fn channels_of(
    model: &Model,
    dynamics: Dynamics,
    states: &[f64],
    inputs: &[f64],
    energy: Option<&EnergyTrack>,
) -> Channels {
    let derivatives = derivatives_of(model, dynamics, states, inputs);
    let mut ch = model.channels(states, &derivatives, inputs);
    if let Some(e) = energy {
        let residual = e.residual();
        let columns = [
            &e.stored,
            &e.work_input,
            &e.work_dissipated,
            &e.work_compressibility,
            &residual,
        ];
        for (name, column) in ENERGY_CHANNELS.iter().zip(columns) {
            ch.push(name, column);
        }
    }
    ch
}

/// [`Trajectory::derivatives`] of sampled arrays held elsewhere.
pub fn derivatives_of(
    model: &Model,
    dynamics: Dynamics,
    states: &[f64],
    inputs: &[f64],
) -> Vec<f64> {
    let n = model.n_states();
    let mut out = vec![0.0; states.len()];
    let rows = states
        .chunks_exact(n)
        .zip(inputs.chunks_exact(N_INPUTS))
        .zip(out.chunks_exact_mut(n));
    match dynamics {
        Dynamics::Nonlinear => {
            let kernel = Constants::new([model]);
            for ((x, u), dx) in rows {
                kernel.rhs_slices(model.suspension, x, u, dx);
            }
        }
        Dynamics::Linear => {
            let linear = Linear::new(model);
            for ((x, u), dx) in rows {
                let mut input = [0.0; N_INPUTS];
                input.copy_from_slice(u);
                linear.rhs(x, &input, &[0.0; N_INPUTS], dx);
            }
        }
    }
    out
}
