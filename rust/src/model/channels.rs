//! The derived channels of a sampled history (MODEL.md §1–3 and §7): body motion, per-station
//! deflections and forces, roll moments, tyre loads, and for the VKDS the half-bar torques,
//! strokes, pressures and cylinder forces; then every raw state. One walk over a sample
//! produces both the names and the values, so they cannot drift apart; a subset of channels is
//! the same walk keeping only the wanted values (and ẋ is evaluated only when a wanted channel
//! is an acceleration).

use super::{Model, GRAVITY, N_INPUTS, STATIONS, WHEEL};
use crate::error::{KdsError, Result};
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
    /// "<body>_acc": the one kind of channel read from ẋ.
    Acceleration(&'static str),
    /// The name of state k.
    State(usize),
}

const HYDRAULIC_STATES: [&str; 6] = ["P_ft", "P_fb", "P_rt", "P_rb", "P_a1", "P_a2"];

/// What [`Model::walk`] hands each channel to.
trait Visit {
    /// The next channel, `name`, whose value `value()` gives (call it only if it is wanted).
    fn put(&mut self, name: Name, value: impl FnOnce() -> f64);
    /// Whether no channel after those visited is wanted (the walk may stop).
    fn done(&self) -> bool {
        false
    }
}

/// Samples whose values [`Keep`] gathers in a block (22 KiB for every VKDS channel: it stays in
/// L1) before each channel's run is appended to its column. Writing each sample's values
/// straight to ~90 columns touches ~90 pages per sample: every channel of an 8,001-sample run
/// took 1.5× as long.
const BLOCK_SAMPLES: usize = 32;

/// Writes the values of the selected channels of a sample into a column of a block.
struct Keep<'a> {
    column_of: &'a [Option<usize>],
    /// For each selected channel, a run of `BLOCK_SAMPLES` values (one per sample).
    block: Vec<f64>,
    /// The current sample's place in the block.
    row: usize,
    /// The walk's position in the current sample.
    next: usize,
    /// One past the walk position of the last selected channel.
    end: usize,
}

impl Visit for Keep<'_> {
    // Inlined into the walk, so that an unwanted channel costs a test and its value nothing.
    #[inline(always)]
    fn put(&mut self, _: Name, value: impl FnOnce() -> f64) {
        if let Some(&Some(column)) = self.column_of.get(self.next) {
            self.block[column * BLOCK_SAMPLES + self.row] = value();
        }
        self.next += 1;
    }
    #[inline(always)]
    fn done(&self) -> bool {
        self.next >= self.end
    }
}

/// How many close matches an unknown channel's error suggests.
const MAX_SUGGESTIONS: usize = 3;

/// The channels a request keeps: their names in the order asked and, for each channel of the
/// walk, the output column it goes to (None: not wanted).
struct Selection {
    names: Vec<String>,
    column_of: Vec<Option<usize>>,
}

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
        self.channel_specs()
            .into_iter()
            .map(|(name, _)| name)
            .collect()
    }

    /// Each channel's name and whether its value is read from ẋ, in the walk's order.
    fn channel_specs(&self) -> Vec<(String, bool)> {
        /// Names the channels; evaluates no value.
        struct Specs(Vec<(String, bool)>, Vec<String>);
        impl Visit for Specs {
            fn put(&mut self, name: Name, _: impl FnOnce() -> f64) {
                self.0.push(match name {
                    Name::Plain(s) => (s.to_string(), false),
                    Name::Joined(a, b) => (format!("{a}{b}"), false),
                    Name::Acceleration(body) => (format!("{body}_acc"), true),
                    Name::State(k) => (self.1[k].clone(), false),
                })
            }
        }
        let x = self.equilibrium();
        let mut specs = Specs(Vec::new(), self.state_names());
        self.walk(&x, &x, &[0.0; N_INPUTS], &mut specs);
        specs.0
    }

    /// The channels `wanted` names of a history — every one when None, in the order of
    /// [`Model::channel_names`]; otherwise in the order asked, each once. `states` row-major
    /// with `n_states()` columns, `inputs` with five, one row per sample. `derivatives` gives ẋ
    /// at the samples (row-major like `states`): it is called once, and only when a wanted
    /// channel is an acceleration. Every value is the full derivation's, bit for bit: the same
    /// walk, with the unwanted values dropped.
    ///
    /// # Errors
    /// [`KdsError::UnknownChannel`] for a name that is not a channel of this model.
    pub fn channels(
        &self,
        states: &[f64],
        inputs: &[f64],
        wanted: Option<&[&str]>,
        derivatives: impl FnOnce() -> Vec<f64>,
    ) -> Result<Channels> {
        let specs = self.channel_specs();
        let selection = self.select(&specs, wanted)?;
        let needs_derivatives = reads_derivatives(&specs, |k| selection.column_of[k].is_some());
        let ns = self.n_states();
        let samples = states.len().checked_div(ns).unwrap_or(0);
        // Without a wanted acceleration, every sample reads one row of zeros (values dropped).
        let derivatives = if needs_derivatives {
            derivatives()
        } else {
            vec![0.0; ns]
        };
        let width = selection.names.len();
        // Grown, not allocated at their final size up front: with exact capacities a pandas
        // frame built next from all ~90 columns took twice as long (glibc then returned the
        // freed columns to the system, and the next call faulted them in again).
        let mut columns: Vec<Vec<f64>> = (0..width).map(|_| Vec::new()).collect();
        let mut keep = Keep {
            column_of: &selection.column_of,
            block: vec![0.0; BLOCK_SAMPLES * width],
            row: 0,
            next: 0,
            end: selection
                .column_of
                .iter()
                .rposition(Option::is_some)
                .map_or(0, |k| k + 1),
        };
        for first in (0..samples).step_by(BLOCK_SAMPLES) {
            let block = first..samples.min(first + BLOCK_SAMPLES);
            for (row, k) in block.clone().enumerate() {
                let rows = k * ns..(k + 1) * ns;
                let dx = if needs_derivatives {
                    &derivatives[rows.clone()]
                } else {
                    &derivatives[..]
                };
                (keep.row, keep.next) = (row, 0);
                let u = &inputs[k * N_INPUTS..(k + 1) * N_INPUTS];
                self.walk(&states[rows], dx, u, &mut keep);
            }
            for (c, column) in columns.iter_mut().enumerate() {
                let start = c * BLOCK_SAMPLES;
                column.extend_from_slice(&keep.block[start..start + block.len()]);
            }
        }
        Ok(Channels {
            names: selection.names,
            columns,
        })
    }

    /// Whether one of the `wanted` channels is read from ẋ (an acceleration); unknown names
    /// read nothing.
    pub fn channels_read_derivatives(&self, wanted: &[&str]) -> bool {
        let specs = self.channel_specs();
        reads_derivatives(&specs, |k| wanted.contains(&specs[k].0.as_str()))
    }

    /// Where each channel of the walk (`specs`) goes among the `wanted` ones (all when None).
    fn select(&self, specs: &[(String, bool)], wanted: Option<&[&str]>) -> Result<Selection> {
        let Some(wanted) = wanted else {
            return Ok(Selection {
                names: specs.iter().map(|(name, _)| name.clone()).collect(),
                column_of: (0..specs.len()).map(Some).collect(),
            });
        };
        let mut column_of = vec![None; specs.len()];
        let mut names = Vec::with_capacity(wanted.len());
        for &name in wanted {
            let Some(k) = specs.iter().position(|(n, _)| n == name) else {
                let available: Vec<String> = specs.iter().map(|(n, _)| n.clone()).collect();
                return Err(self.unknown_channel(name, &available, None));
            };
            if column_of[k].is_none() {
                column_of[k] = Some(names.len());
                names.push(name.to_string());
            }
        }
        Ok(Selection { names, column_of })
    }

    /// The error for `name`, which is not among the `available` channels of a run of this
    /// model: why (`hint`, or that it is a hydraulic channel asked of a conventional vehicle),
    /// the closest names, and every available one.
    pub(crate) fn unknown_channel(
        &self,
        name: &str,
        available: &[String],
        hint: Option<&str>,
    ) -> KdsError {
        let hydraulic = || {
            !self.is_kds()
                && channel_names(Suspension::Kds).is_ok_and(|kds| kds.iter().any(|n| n == name))
        };
        let why = match hint {
            Some(hint) => Some(hint),
            None if hydraulic() => {
                Some("a hydraulic channel: the conventional vehicle has no KDS circuits")
            }
            None => None,
        };
        let close = close_matches(name, available);
        let suggestion = (!close.is_empty()).then(|| format!("did you mean {}?", close.join(", ")));
        let notes: Vec<String> = why
            .map(String::from)
            .into_iter()
            .chain(suggestion)
            .collect();
        let mut reason = format!(
            "not a channel of this {} vehicle's run",
            self.suspension.name()
        );
        if !notes.is_empty() {
            reason.push_str(&format!(" ({})", notes.join("; ")));
        }
        reason.push_str(&format!("; available: {}", available.join(", ")));
        KdsError::UnknownChannel {
            name: name.to_string(),
            reason,
        }
    }

    /// Offer every channel of one sample (state x, derivative dx, input u) in order to
    /// `visit`, each value as a closure (evaluated only for a wanted channel), stopping after a
    /// group of channels once `visit` is done: a subset of the first groups costs only them.
    /// The quantities a group shares are computed eagerly — cheaper than lazy cells.
    fn walk(&self, x: &[f64], dx: &[f64], u: &[f64], visit: &mut impl Visit) {
        let nq = self.n_q();
        let (q, v, acc) = (&x[..nq], &x[nq..2 * nq], &dx[nq..2 * nq]);
        for (i, body) in ["bounce", "pitch", "roll"].into_iter().enumerate() {
            visit.put(Name::Plain(body), || q[i]);
            visit.put(Name::Joined(body, "_rate"), || v[i]);
            visit.put(Name::Acceleration(body), || acc[i]);
        }
        if visit.done() {
            return;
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
            visit.put(Name::Joined("deflection_", s), || delta[i]);
            visit.put(Name::Joined("deflection_rate_", s), || delta_rate[i]);
            visit.put(Name::Joined("spring_force_", s), || spring[i]);
            visit.put(Name::Joined("damper_force_", s), || damper[i]);
            visit.put(Name::Joined("bar_force_", s), || bar[i]);
            visit.put(Name::Joined("tyre_force_", s), || tyre[i]);
            visit.put(Name::Joined("tyre_load_ratio_", s), || tyre[i] / load[i]);
            visit.put(Name::Joined("z_g_", s), || u[i]);
        }
        if visit.done() {
            return;
        }
        let roll_moment = |f: &[f64; 4]| (0..4).map(|i| f[i] * self.station_y[i]).sum::<f64>();
        visit.put(Name::Plain("M_spring"), || roll_moment(&spring));
        visit.put(Name::Plain("M_damper"), || roll_moment(&damper));
        visit.put(Name::Plain("M_bar"), || roll_moment(&bar));
        let p = &self.params;
        visit.put(Name::Plain("warp_moment"), || {
            let total: [f64; 4] = std::array::from_fn(|i| spring[i] + damper[i] + bar[i]);
            0.5 * (p.t_f * (total[0] - total[1]) - p.t_r * (total[2] - total[3]))
        });
        visit.put(Name::Plain("M_x"), || u[4]);
        // a_y = M_x / (m_s h) is undefined without a roll-centre height.
        visit.put(Name::Plain("lateral_acceleration"), || {
            if p.h != 0.0 {
                u[4] / (p.m_s * p.h)
            } else {
                f64::NAN
            }
        });
        if self.is_kds() {
            self.walk_hydraulics(x, &tau, visit);
        }
        if visit.done() {
            return;
        }
        // The states not yet given as channels (the pressures were, as hydraulic channels).
        let (h, pressures) = if self.is_kds() {
            (self.hydraulic_offset(), HYDRAULIC_STATES.len())
        } else {
            (x.len(), 0)
        };
        for (k, &value) in x.iter().enumerate().take(h) {
            visit.put(Name::State(k), || value);
        }
        for (k, &value) in x.iter().enumerate().skip(h + pressures) {
            visit.put(Name::State(k), || value);
        }
    }

    /// The VKDS channels: half-bar torques, pressures, strokes, cylinder forces and M_h.
    fn walk_hydraulics(&self, x: &[f64], tau: &[f64; 4], visit: &mut impl Visit) {
        for (i, s) in STATIONS.into_iter().enumerate() {
            visit.put(Name::Joined("half_bar_torque_", s), || tau[i]);
        }
        let h = self.hydraulic_offset();
        for (k, name) in HYDRAULIC_STATES.into_iter().enumerate() {
            visit.put(Name::Plain(name), || x[h + k]);
        }
        visit.put(Name::Plain("stroke_front"), || self.stroke(x, 0));
        visit.put(Name::Plain("stroke_rear"), || self.stroke(x, 1));
        let front = self.cylinder_force(x[h], x[h + 1]);
        let rear = self.cylinder_force(x[h + 2], x[h + 3]);
        visit.put(Name::Plain("force_cylinder_front"), || front);
        visit.put(Name::Plain("force_cylinder_rear"), || rear);
        let p = &self.params;
        visit.put(Name::Plain("M_h"), || {
            2.0 * (p.l_2 / p.l_1) * (p.t_f * front + p.t_r * rear)
        });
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

/// Whether a channel of the walk (`specs`) that `wanted` (by index) keeps is read from ẋ.
fn reads_derivatives(specs: &[(String, bool)], wanted: impl Fn(usize) -> bool) -> bool {
    (0..specs.len()).any(|k| specs[k].1 && wanted(k))
}

/// Up to [`MAX_SUGGESTIONS`] names of `available` close to `name`: equal but for case, a few
/// edits away (at most a third of its length, at least one), or starting with it — the
/// closest first.
fn close_matches(name: &str, available: &[String]) -> Vec<String> {
    let wanted = name.to_lowercase();
    let most = (wanted.chars().count() / 3).max(1);
    let mut scored: Vec<(usize, &String)> = available
        .iter()
        .filter_map(|candidate| {
            let lower = candidate.to_lowercase();
            let d = edit_distance(&wanted, &lower);
            let extends = wanted.chars().count() >= 3 && lower.starts_with(&wanted);
            (d <= most || extends).then_some((d, candidate))
        })
        .collect();
    scored.sort_by_key(|&(d, _)| d); // stable: ties keep the channels' order
    scored
        .into_iter()
        .take(MAX_SUGGESTIONS)
        .map(|(_, n)| n.clone())
        .collect()
}

/// Levenshtein distance (insertions, deletions, substitutions) between `a` and `b`, in chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        current[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != cb);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        std::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    fn models() -> [Model; 2] {
        [Suspension::Kds, Suspension::Conventional].map(|s| Model::new(s, Params::paper()).unwrap())
    }

    /// Two samples off equilibrium (every state moved, pressures kept positive), an input, and
    /// distinct derivatives, so a value read from the wrong place shows.
    fn history(m: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let x0 = m.equilibrium();
        let n = x0.len();
        let states: Vec<f64> = (0..2 * n)
            .map(|i| x0[i % n] * (1.0 + 1e-3 * i as f64) + 1e-3 * (i as f64).sin())
            .collect();
        let derivatives: Vec<f64> = (0..2 * n).map(|i| 0.5 + i as f64).collect();
        let inputs: Vec<f64> = (0..2 * N_INPUTS).map(|i| 1e-3 * i as f64).collect();
        (states, derivatives, inputs)
    }

    #[test]
    fn names_and_values_agree_and_states_appear_once() {
        for m in models() {
            let x = m.equilibrium();
            let names = m.channel_names();
            let ch = m
                .channels(&x, &[0.0; N_INPUTS], None, || vec![0.0; x.len()])
                .unwrap();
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

    #[test]
    fn every_subset_of_one_channel_is_the_full_derivation_bit_for_bit() {
        for m in models() {
            let (states, derivatives, inputs) = history(&m);
            let full = m
                .channels(&states, &inputs, None, || derivatives.clone())
                .unwrap();
            for (name, column) in full.names.iter().zip(&full.columns) {
                let one = m
                    .channels(&states, &inputs, Some(&[name.as_str()]), || {
                        derivatives.clone()
                    })
                    .unwrap();
                assert_eq!(&one.names, std::slice::from_ref(name));
                let (a, b): (Vec<u64>, Vec<u64>) = (
                    one.columns[0].iter().map(|v| v.to_bits()).collect(),
                    column.iter().map(|v| v.to_bits()).collect(),
                );
                assert_eq!(a, b, "{name} of the {} vehicle", m.suspension.name());
            }
        }
    }

    #[test]
    fn derivatives_are_evaluated_only_for_an_acceleration() {
        for m in models() {
            let (states, derivatives, inputs) = history(&m);
            let calls = Cell::new(0);
            let counted = || {
                calls.set(calls.get() + 1);
                derivatives.clone()
            };
            let some = ["roll", "tyre_force_A", "deflection_rate_D", "M_bar"];
            m.channels(&states, &inputs, Some(&some), counted).unwrap();
            assert_eq!(calls.get(), 0, "no acceleration asked for");
            assert!(!m.channels_read_derivatives(&some));
            let ch = m
                .channels(&states, &inputs, Some(&["roll", "roll_acc"]), || {
                    calls.set(calls.get() + 1);
                    derivatives.clone()
                })
                .unwrap();
            assert_eq!(calls.get(), 1);
            assert!(m.channels_read_derivatives(&["roll_acc"]));
            // roll_acc is φ̈, the derivative of the roll rate φ̇ (state n_q + 2), per sample.
            let n = m.n_states();
            let expected = [derivatives[m.n_q() + 2], derivatives[n + m.n_q() + 2]];
            assert_eq!(ch.get("roll_acc"), Some(&expected[..]));
        }
    }

    #[test]
    fn a_subset_comes_in_the_order_asked_each_name_once() {
        let [m, _] = models();
        let (states, derivatives, inputs) = history(&m);
        let wanted = ["P_a2", "roll", "bounce_acc", "roll", "z_s"];
        let ch = m
            .channels(&states, &inputs, Some(&wanted), || derivatives.clone())
            .unwrap();
        assert_eq!(ch.names, ["P_a2", "roll", "bounce_acc", "z_s"]);
        let n = m.n_states();
        // z_s is state 0 and bounce its channel: the same column.
        assert_eq!(ch.columns[3], [states[0], states[n]]);
        assert_eq!(ch.get("roll"), Some(&[states[2], states[n + 2]][..]));
        let none = m
            .channels(&states, &inputs, Some(&[]), || derivatives.clone())
            .unwrap();
        assert!(none.names.is_empty() && none.columns.is_empty());
    }

    #[test]
    fn an_unknown_channel_is_named_with_close_matches_and_the_available_ones() {
        let [kds, vcs] = models();
        let (states, derivatives, inputs) = history(&kds);
        let err = kds
            .channels(&states, &inputs, Some(&["roll", "Roll_rte"]), || {
                derivatives.clone()
            })
            .unwrap_err();
        let KdsError::UnknownChannel { name, reason } = &err else {
            panic!("{err:?}");
        };
        assert_eq!(name, "Roll_rte");
        assert!(reason.contains("did you mean roll_rate?"), "{reason}");
        assert!(
            reason.contains("; available: bounce, bounce_rate, bounce_acc"),
            "{reason}"
        );
        let text = err.to_string();
        assert!(
            text.starts_with("channel \"Roll_rte\": not a channel"),
            "{text}"
        );

        let (states, derivatives, inputs) = history(&vcs);
        let err = vcs
            .channels(&states, &inputs, Some(&["P_ft"]), || derivatives.clone())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("conventional vehicle has no KDS circuits"),
            "{err}"
        );
        assert!(
            !err.contains("P_fb"),
            "a VCS lists no hydraulic channel: {err}"
        );
        let err = vcs
            .channels(&states, &inputs, Some(&["tyre_force"]), || {
                derivatives.clone()
            })
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("did you mean tyre_force_A, tyre_force_B, tyre_force_C?"),
            "{err}"
        );
    }

    #[test]
    fn edit_distance_counts_insertions_deletions_and_substitutions() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "roll"), 4);
        assert_eq!(edit_distance("roll", "roll"), 0);
        assert_eq!(edit_distance("rol_rate", "roll_rate"), 1);
        assert_eq!(edit_distance("φ", "phi"), 3);
    }
}
