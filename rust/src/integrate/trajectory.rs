//! What a run returns: the sampled history, its work counters and warnings, and the derived
//! channels of that history (computed on request, so a run that never reads them pays nothing).

use super::stability::StabilityLimit;
use super::system::{Linear, System};
use super::Dynamics;
use crate::error::Result;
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

impl Stats {
    /// Count an accepted step of length `h`.
    pub(crate) fn accept(&mut self, h: f64) {
        self.steps += 1;
        self.dt_min = self.dt_min.min(h);
        self.dt_max = self.dt_max.max(h);
    }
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

/// How an energy channel is read from the track.
type EnergyColumn = fn(&EnergyTrack) -> Vec<f64>;

/// The energy channels, in the order [`Trajectory::channels`] appends them, and how each is
/// read from the track.
const ENERGY_COLUMNS: [(&str, EnergyColumn); 5] = [
    ("energy_stored", |e| e.stored.clone()),
    ("work_input", |e| e.work_input.clone()),
    ("work_dissipated", |e| e.work_dissipated.clone()),
    ("work_compressibility", |e| e.work_compressibility.clone()),
    ("energy_residual", EnergyTrack::residual),
];

/// Names of the energy channels, in the order [`Trajectory::channels`] appends them.
pub const ENERGY_CHANNELS: [&str; 5] = {
    let mut names = [""; 5];
    let mut k = 0;
    while k < names.len() {
        names[k] = ENERGY_COLUMNS[k].0;
        k += 1;
    }
    names
};

impl Trajectory {
    /// The channels `wanted` names (all when None) of this history for the `model` that
    /// produced it: the model's derived channels ([`Model::channels`]) and, when the energy was
    /// tracked, the energy channels ([`channels_of`]).
    pub fn channels(&self, model: &Model, wanted: Option<&[&str]>) -> Result<Channels> {
        channels_of(
            model,
            self.dynamics,
            &self.states,
            &self.inputs,
            self.energy.as_ref(),
            wanted,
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

/// Names of the channels [`channels_of`] derives for `model`, with `energy` tracked or not.
pub fn channel_names_of(model: &Model, energy: bool) -> Vec<String> {
    let mut names = model.channel_names();
    if energy {
        names.extend(ENERGY_CHANNELS.map(String::from));
    }
    names
}

/// [`Trajectory::channels`] of sampled arrays held elsewhere (the binding keeps them in NumPy):
/// every channel when `wanted` is None (the model's, then the energy channels), otherwise the
/// named ones in the order asked, each once. ẋ is evaluated only for a wanted acceleration, the
/// energy residual only when asked for.
///
/// # Errors
/// [`crate::KdsError::UnknownChannel`] for a name that is no channel of this run.
pub fn channels_of(
    model: &Model,
    dynamics: Dynamics,
    states: &[f64],
    inputs: &[f64],
    energy: Option<&EnergyTrack>,
    wanted: Option<&[&str]>,
) -> Result<Channels> {
    let every = channel_names_of(model, energy.is_some());
    let mut unique: Vec<&str> = Vec::new();
    match wanted {
        Some(names) => names.iter().for_each(|&n| {
            if !unique.contains(&n) {
                unique.push(n);
            }
        }),
        None => unique.extend(every.iter().map(String::as_str)),
    }
    let (mut of_model, mut of_energy) = (Vec::new(), Vec::new());
    for &name in &unique {
        let energy_column = ENERGY_COLUMNS.iter().find(|(n, _)| *n == name);
        match (energy, energy_column) {
            (Some(track), Some((_, column))) => of_energy.push((name, track, column)),
            _ if every.iter().any(|n| n == name) => of_model.push(name),
            _ => {
                let hint = energy_column
                    .map(|_| "an energy channel: the run did not track the energy (energy=True)");
                return Err(model.unknown_channel(name, &every, hint));
            }
        }
    }
    // The columns returned, and ẋ while they are derived.
    let samples = states.len().checked_div(model.n_states()).unwrap_or(0);
    let scratch = if model.channels_read_derivatives(&of_model) {
        model.n_states()
    } else {
        0
    };
    let count = (unique.len() + scratch) as f64 * samples as f64;
    crate::limits::reserve("trajectory channels", count, 8)?;
    let derived = model.channels(states, inputs, Some(&of_model), || {
        derivatives_of(model, dynamics, states, inputs)
    })?;
    // In the order asked.
    let mut columns: Vec<(&str, Vec<f64>)> = derived
        .names
        .iter()
        .map(String::as_str)
        .zip(derived.columns)
        .collect();
    columns.extend(
        of_energy
            .into_iter()
            .map(|(name, track, column)| (name, column(track))),
    );
    let mut ch = Channels::default();
    for name in unique {
        if let Some(k) = columns.iter().position(|(n, _)| *n == name) {
            let (_, column) = columns.swap_remove(k);
            ch.names.push(name.to_string());
            ch.columns.push(column);
        }
    }
    Ok(ch)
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
            let rhs = model.evaluator();
            for ((x, u), dx) in rows {
                rhs.rhs(x, u, dx);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::KdsError;
    use crate::integrate::{simulate, Method, SimOptions};
    use crate::params::{Params, Suspension};
    use crate::signal::InputSignal;

    /// A 0.1 s run of `suspension` under a roll-moment pulse and a left-front road bump.
    fn run(suspension: Suspension, dynamics: Dynamics, energy: bool) -> (Model, Trajectory) {
        let model = Model::new(suspension, Params::paper()).unwrap();
        let mut values = vec![0.0; 3 * N_INPUTS];
        values[N_INPUTS] = 0.01;
        values[N_INPUTS + 4] = 3000.0;
        let input = InputSignal::uniform(0.0, 0.05, values).unwrap();
        let mut o = SimOptions::new(Method::Rk4, dynamics, 0.1, 1e-3);
        o.dt = Some(1e-4);
        o.track_energy = energy;
        let t = simulate(&model, &input, &o).unwrap();
        (model, t)
    }

    fn bits(column: &[f64]) -> Vec<u64> {
        column.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn subsets_are_the_full_derivation_bit_for_bit_with_and_without_energy() {
        let runs = [
            (Suspension::Kds, Dynamics::Nonlinear, true),
            (Suspension::Kds, Dynamics::Nonlinear, false),
            (Suspension::Kds, Dynamics::Linear, false),
            (Suspension::Conventional, Dynamics::Nonlinear, true),
            (Suspension::Conventional, Dynamics::Linear, false),
        ];
        for (suspension, dynamics, energy) in runs {
            let (model, t) = run(suspension, dynamics, energy);
            let full = t.channels(&model, None).unwrap();
            assert_eq!(full.names, channel_names_of(&model, energy));
            assert!(full.columns.iter().all(|c| c.len() == t.len()));
            // Every channel alone, and all of them in reverse order in one call.
            for (name, column) in full.names.iter().zip(&full.columns) {
                let one = t.channels(&model, Some(&[name.as_str()])).unwrap();
                assert_eq!(bits(&one.columns[0]), bits(column), "{name}");
            }
            let reversed: Vec<&str> = full.names.iter().rev().map(String::as_str).collect();
            let all = t.channels(&model, Some(&reversed)).unwrap();
            assert_eq!(
                all.names.iter().rev().collect::<Vec<_>>(),
                full.names.iter().collect::<Vec<_>>()
            );
            for name in &full.names {
                assert_eq!(
                    bits(all.get(name).unwrap()),
                    bits(full.get(name).unwrap()),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn an_energy_channel_of_an_untracked_run_says_how_to_track_it() {
        let (model, t) = run(Suspension::Kds, Dynamics::Nonlinear, false);
        let err = t
            .channels(&model, Some(&["roll", "energy_residual"]))
            .unwrap_err();
        let KdsError::UnknownChannel { name, reason } = &err else {
            panic!("{err:?}");
        };
        assert_eq!(name, "energy_residual");
        assert!(
            reason.contains("did not track the energy (energy=True)"),
            "{reason}"
        );
        let (model, t) = run(Suspension::Kds, Dynamics::Nonlinear, true);
        let err = t
            .channels(&model, Some(&["work_inptu"]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("did you mean work_input?"), "{err}");
        assert!(
            err.ends_with("work_compressibility, energy_residual"),
            "{err}"
        );
        let ch = t
            .channels(&model, Some(&["energy_residual", "roll"]))
            .unwrap();
        assert_eq!(ch.columns[0], t.energy.as_ref().unwrap().residual());
    }
}
