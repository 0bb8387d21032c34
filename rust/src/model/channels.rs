//! The derived channels of a sampled history (MODEL.md §1–3 and §7): body motion, per-station
//! deflections and forces, roll moments, tyre loads, and for the VKDS the half-bar torques,
//! strokes, pressures and cylinder forces; then every raw state. One walk over a sample
//! produces both the names and the values, so they cannot drift apart.

use super::{Model, GRAVITY, N_INPUTS, STATIONS, WHEEL};
use crate::error::Result;
use crate::params::{Params, Suspension};

/// Channels of a history: names and one column (over the samples) per name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Channels {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

impl Channels {
    /// Append one channel.
    pub fn push(&mut self, name: &str, column: &[f64]) {
        self.names.push(name.to_string());
        self.columns.push(column.to_vec());
    }

    /// The column of `name`, if there is such a channel.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[k])
    }
}

/// A channel's name, built only when names are asked for (values are produced per sample).
#[derive(Clone, Copy)]
enum Name {
    Plain(&'static str),
    /// `prefix` followed by `suffix`: "roll" + "_rate", "deflection_" + "A".
    Joined(&'static str, &'static str),
    /// The name of state k.
    State(usize),
}

const HYDRAULIC_STATES: [&str; 6] = ["P_ft", "P_fb", "P_rt", "P_rb", "P_a1", "P_a2"];

impl Model {
    /// The static load on each tyre, m_s g (b or a)/(a + b)/2 + m_u g (N).
    pub fn static_wheel_loads(&self) -> [f64; 4] {
        let p = &self.params;
        let front = p.m_s * GRAVITY * p.b / (p.a + p.b) / 2.0 + p.m_uf * GRAVITY;
        let rear = p.m_s * GRAVITY * p.a / (p.a + p.b) / 2.0 + p.m_ur * GRAVITY;
        [front, front, rear, rear]
    }

    /// Names of the channels [`Model::channels`] returns, in its order.
    pub fn channel_names(&self) -> Vec<String> {
        let states = self.state_names();
        let x = self.equilibrium();
        let dx = vec![0.0; x.len()];
        let mut names = Vec::new();
        self.walk(&x, &dx, &[0.0; N_INPUTS], &mut |name, _| {
            names.push(match name {
                Name::Plain(s) => s.to_string(),
                Name::Joined(a, b) => format!("{a}{b}"),
                Name::State(k) => states[k].clone(),
            })
        });
        names
    }

    /// Every derived channel of a history: `states` and `derivatives` row-major with
    /// `n_states()` columns, `inputs` with five, one row per sample.
    pub fn channels(&self, states: &[f64], derivatives: &[f64], inputs: &[f64]) -> Channels {
        let names = self.channel_names();
        let ns = self.n_states();
        let samples = states.len().checked_div(ns).unwrap_or(0);
        let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(samples); names.len()];
        for k in 0..samples {
            let rows = k * ns..(k + 1) * ns;
            let u = &inputs[k * N_INPUTS..(k + 1) * N_INPUTS];
            let mut c = 0;
            self.walk(
                &states[rows.clone()],
                &derivatives[rows],
                u,
                &mut |_, value| {
                    columns[c].push(value);
                    c += 1;
                },
            );
        }
        Channels { names, columns }
    }

    /// Visit every channel of one sample (state x, derivative dx, input u) in order.
    fn walk(&self, x: &[f64], dx: &[f64], u: &[f64], put: &mut impl FnMut(Name, f64)) {
        let nq = self.n_q();
        let (q, v, acc) = (&x[..nq], &x[nq..2 * nq], &dx[nq..2 * nq]);
        for (i, body) in ["bounce", "pitch", "roll"].into_iter().enumerate() {
            put(Name::Plain(body), q[i]);
            put(Name::Joined(body, "_rate"), v[i]);
            put(Name::Joined(body, "_acc"), acc[i]);
        }
        let delta = self.compressions(q);
        let delta_rate = self.compressions(v);
        let spring: [f64; 4] = std::array::from_fn(|i| self.spring_rate[i] * delta[i]);
        let damper: [f64; 4] = std::array::from_fn(|i| self.damping[i] * delta_rate[i]);
        let tau = self.half_bar_torques_or_zero(q, &delta);
        let bar = self.bar_forces(&delta, &tau);
        let tyre: [f64; 4] = std::array::from_fn(|i| self.tyre_rate * (u[i] - q[WHEEL + i]));
        let load = self.static_wheel_loads();
        for (i, s) in STATIONS.into_iter().enumerate() {
            put(Name::Joined("deflection_", s), delta[i]);
            put(Name::Joined("deflection_rate_", s), delta_rate[i]);
            put(Name::Joined("spring_force_", s), spring[i]);
            put(Name::Joined("damper_force_", s), damper[i]);
            put(Name::Joined("bar_force_", s), bar[i]);
            put(Name::Joined("tyre_force_", s), tyre[i]);
            put(Name::Joined("tyre_load_ratio_", s), tyre[i] / load[i]);
            put(Name::Joined("z_g_", s), u[i]);
        }
        let roll_moment = |f: &[f64; 4]| (0..4).map(|i| f[i] * self.station_y[i]).sum::<f64>();
        put(Name::Plain("M_spring"), roll_moment(&spring));
        put(Name::Plain("M_damper"), roll_moment(&damper));
        put(Name::Plain("M_bar"), roll_moment(&bar));
        let total: [f64; 4] = std::array::from_fn(|i| spring[i] + damper[i] + bar[i]);
        let p = &self.params;
        let warp = 0.5 * (p.t_f * (total[0] - total[1]) - p.t_r * (total[2] - total[3]));
        put(Name::Plain("warp_moment"), warp);
        put(Name::Plain("M_x"), u[4]);
        // a_y = M_x / (m_s h) is undefined without a roll-centre height.
        let a_y = if p.h != 0.0 {
            u[4] / (p.m_s * p.h)
        } else {
            f64::NAN
        };
        put(Name::Plain("lateral_acceleration"), a_y);
        if self.is_kds() {
            self.walk_hydraulics(x, &tau, put);
        }
        let skip = if self.is_kds() {
            let h = self.hydraulic_offset();
            h..h + HYDRAULIC_STATES.len()
        } else {
            0..0
        };
        for (k, &value) in x.iter().enumerate() {
            if !skip.contains(&k) {
                put(Name::State(k), value);
            }
        }
    }

    /// The VKDS channels: half-bar torques, pressures, strokes, cylinder forces and M_h.
    fn walk_hydraulics(&self, x: &[f64], tau: &[f64; 4], put: &mut impl FnMut(Name, f64)) {
        for (i, s) in STATIONS.into_iter().enumerate() {
            put(Name::Joined("half_bar_torque_", s), tau[i]);
        }
        let h = self.hydraulic_offset();
        for (k, name) in HYDRAULIC_STATES.into_iter().enumerate() {
            put(Name::Plain(name), x[h + k]);
        }
        put(Name::Plain("stroke_front"), self.stroke(x, 0));
        put(Name::Plain("stroke_rear"), self.stroke(x, 1));
        let front = self.cylinder_force(x[h], x[h + 1]);
        let rear = self.cylinder_force(x[h + 2], x[h + 3]);
        put(Name::Plain("force_cylinder_front"), front);
        put(Name::Plain("force_cylinder_rear"), rear);
        let p = &self.params;
        let m_h = 2.0 * (p.l_2 / p.l_1) * (p.t_f * front + p.t_r * rear);
        put(Name::Plain("M_h"), m_h);
    }

    fn half_bar_torques_or_zero(&self, q: &[f64], delta: &[f64; 4]) -> [f64; 4] {
        if self.is_kds() {
            self.half_bar_torques(q, delta)
        } else {
            [0.0; 4]
        }
    }

    /// The bar's vertical force at each wheel: VCS ±k_a (δ_l − δ_r), VKDS τ_i / l_1 (N).
    fn bar_forces(&self, delta: &[f64; 4], tau: &[f64; 4]) -> [f64; 4] {
        match self.suspension {
            Suspension::Kds => std::array::from_fn(|i| tau[i] / self.params.l_1),
            Suspension::Conventional => {
                let mut bar = [0.0; 4];
                for axle in 0..2 {
                    let w = self.bar_rate[axle] * (delta[2 * axle] - delta[2 * axle + 1]);
                    bar[2 * axle] = w;
                    bar[2 * axle + 1] = -w;
                }
                bar
            }
        }
    }
}

/// The channel names of a `suspension` (the paper preset's: names do not depend on values).
pub fn channel_names(suspension: Suspension) -> Result<Vec<String>> {
    Ok(Model::new(suspension, Params::paper())?.channel_names())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_values_agree_and_states_appear_once() {
        for suspension in [Suspension::Kds, Suspension::Conventional] {
            let m = Model::new(suspension, Params::paper()).unwrap();
            let x = m.equilibrium();
            let names = m.channel_names();
            let ch = m.channels(&x, &vec![0.0; x.len()], &[0.0; N_INPUTS]);
            assert_eq!(ch.names, names);
            assert_eq!(ch.columns.len(), names.len());
            let unique: std::collections::HashSet<_> = names.iter().collect();
            assert_eq!(unique.len(), names.len(), "a channel is named twice");
            for s in m.state_names() {
                assert!(names.contains(&s), "{s}");
            }
            assert_eq!(ch.get("tyre_load_ratio_A"), Some(&[0.0][..]));
        }
    }
}
