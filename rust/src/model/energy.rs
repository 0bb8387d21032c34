//! The energy of the vehicle by store and the terms of its power balance (MODEL.md §4): what
//! the energy track of a run integrates and checks.

use super::{Model, N_CHAMBERS, P_A1, P_FT, Q_FT, WHEEL};
use crate::params::Suspension;

/// Energy stored in the vehicle, by store (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    pub kinetic: f64,
    pub springs: f64,
    pub tyres: f64,
    pub bars: f64,
    pub line_kinetic: f64,
    pub fluid: f64,
    pub gas: f64,
}

impl Energy {
    pub fn total(&self) -> f64 {
        self.kinetic
            + self.springs
            + self.tyres
            + self.bars
            + self.line_kinetic
            + self.fluid
            + self.gas
    }
}

/// The terms of dE/dt = input - dissipation - compressibility_flux (W).
///
/// `compressibility_flux` = Σ_j q_j (E(e^{p_j/E} − 1) − p_j) ≈ Σ q_j p_j²/2E: the compression
/// energy the fluid leaving a chamber carries into the lines and accumulators, which MODEL.md
/// treats as incompressible. It is the exact, small price of that modelling choice.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PowerBalance {
    pub input: f64,
    pub dissipation: f64,
    pub compressibility_flux: f64,
}

impl Model {
    /// Energy stored at state `x` with road heights `u[0..4]`.
    pub fn energy(&self, x: &[f64], u: &[f64]) -> Energy {
        let nq = self.n_q();
        let (q, v) = (&x[..nq], &x[nq..2 * nq]);
        let mass: Vec<f64> = self.inverse_mass[..nq].iter().map(|m| 1.0 / m).collect();
        let delta = self.compressions(q);
        let mut e = Energy {
            kinetic: 0.5 * (0..nq).map(|j| mass[j] * v[j] * v[j]).sum::<f64>(),
            springs: 0.5
                * (0..4)
                    .map(|i| self.spring_rate[i] * delta[i] * delta[i])
                    .sum::<f64>(),
            tyres: 0.5
                * (0..4)
                    .map(|i| self.tyre_rate * (q[WHEEL + i] - u[i]).powi(2))
                    .sum::<f64>(),
            ..Energy::default()
        };
        match self.suspension {
            Suspension::Conventional => {
                e.bars = 0.5
                    * (0..2)
                        .map(|a| self.bar_rate[a] * (delta[2 * a] - delta[2 * a + 1]).powi(2))
                        .sum::<f64>();
            }
            Suspension::Kds => {
                let tau = self.half_bar_torques(q, &delta);
                e.bars = 0.5
                    * (0..4)
                        .map(|i| tau[i] * tau[i] / self.half_bar_stiffness[i])
                        .sum::<f64>();
                let hy = &self.hydraulics;
                let hs = &x[2 * nq..];
                e.line_kinetic =
                    0.5 * hy.inertance * hs[Q_FT..Q_FT + 4].iter().map(|f| f * f).sum::<f64>();
                for axle in 0..2 {
                    let volumes = hy.chamber_volumes(self.stroke(x, axle));
                    for (side, volume) in volumes.iter().enumerate() {
                        let gauge = hs[P_FT + 2 * axle + side] - hy.mean_pressure;
                        let ratio = gauge / hy.bulk_modulus;
                        // Barotropic fluid ρ ∝ exp(p/E): internal energy V E (e^{p/E} − 1 − p/E).
                        e.fluid += volume * hy.bulk_modulus * (ratio.exp_m1() - ratio);
                    }
                }
                for acc in 0..2 {
                    e.gas += self.gas_energy(hs[P_A1 + acc]);
                }
            }
        }
        e
    }

    /// Work done on one accumulator's gas from V_g0 at P_0, less the P_0 ΔV of the reference.
    pub fn gas_energy(&self, pressure: f64) -> f64 {
        let hy = &self.hydraulics;
        let (p0, v0, n) = (hy.mean_pressure, hy.gas_volume, hy.polytropic_index);
        let v = hy.gas_volume_at(pressure);
        let compression_work = if (n - 1.0).abs() < 1e-9 {
            p0 * v0 * (pressure / p0).ln()
        } else {
            (pressure * v - p0 * v0) / (n - 1.0)
        };
        compression_work - p0 * (v0 - v)
    }

    /// Input power, dissipation and compressibility flux at state `x`, with inputs `u` and input
    /// rates `u_rate` (road velocities; the roll-moment rate is not used).
    pub fn power_balance(&self, x: &[f64], u: &[f64], u_rate: &[f64]) -> PowerBalance {
        let nq = self.n_q();
        let (q, v) = (&x[..nq], &x[nq..2 * nq]);
        let delta_rate = self.compressions(v);
        let mut pb = PowerBalance {
            input: u[4] * v[2]
                + (0..4)
                    .map(|i| self.tyre_rate * (u[i] - q[WHEEL + i]) * u_rate[i])
                    .sum::<f64>(),
            dissipation: (0..4)
                .map(|i| self.damping[i] * delta_rate[i] * delta_rate[i])
                .sum(),
            compressibility_flux: 0.0,
        };
        if self.is_kds() {
            let hy = &self.hydraulics;
            let hs = &x[2 * nq..];
            let effort = |j: usize| hy.effort(hs[P_FT + j] - hy.mean_pressure);
            for j in 0..N_CHAMBERS {
                let flow = hs[Q_FT + j];
                pb.dissipation +=
                    hy.resistance * flow * flow + hy.quadratic_loss * flow.abs().powi(3);
                pb.compressibility_flux += flow * (effort(j) - (hs[P_FT + j] - hy.mean_pressure));
            }
            for axle in 0..2 {
                let (top, bottom) = (2 * axle, 2 * axle + 1);
                let leak = (hs[top] - hs[bottom]) * hy.leak_conductance;
                pb.dissipation += leak * (effort(top) - effort(bottom));
            }
        }
        pb
    }
}
