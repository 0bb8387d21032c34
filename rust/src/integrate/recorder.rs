//! The recorder every integrator writes its samples through: states, inputs and input rates at
//! a sample time, the energy track, and the precharge warning of MODEL.md §3. Derivatives are
//! not stored: they are ẋ = f(x, u) of what is, and [`Trajectory::derivatives`] evaluates them
//! when asked (a third of a sample's memory saved, and no RHS call per sample).

use super::system::System;
use super::trajectory::{EnergyTrack, SimWarning, Trajectory};
use crate::model::N_INPUTS;
use crate::signal::Cursor;

pub(crate) struct Recorder {
    pub traj: Trajectory,
    n_model: usize,
    track_energy: bool,
    below_precharge: [bool; 2],
    precharge: f64,
}

impl Recorder {
    /// A recorder for `samples` samples of `n_model` states; `track_energy` when the system
    /// integrates the work quadratures after the model states.
    pub fn new(n_model: usize, samples: usize, track_energy: bool, precharge: f64) -> Self {
        let mut traj = Trajectory {
            n_states: n_model,
            ..Trajectory::default()
        };
        // Exactly what the run will record: no doubling of a growing Vec on a long run.
        traj.t.reserve_exact(samples);
        traj.states.reserve_exact(samples * n_model);
        traj.inputs.reserve_exact(samples * N_INPUTS);
        traj.input_rates.reserve_exact(samples * N_INPUTS);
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

    /// Record the sample (t, x) with the inputs there.
    pub fn record<S: System>(&mut self, sys: &S, t: f64, x: &[f64], cursor: &mut Cursor<'_>) {
        cursor.seek(t);
        let (u, rate) = (cursor.value(t), cursor.rate());
        self.traj.dynamics = sys.dynamics();
        let n = self.n_model;
        self.traj.t.push(t);
        self.traj.states.extend_from_slice(&x[..n]);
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
    pub fn watch<S: System>(&mut self, sys: &S, t: f64, x: &[f64]) {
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
