//! Input signals: the five model inputs u(t) = [z_gA, z_gB, z_gC, z_gD, M_x] given as samples
//! at increasing times and interpolated linearly. The road velocities the energy balance needs
//! are the derivative of that interpolant (piecewise constant).
//!
//! Integrators evaluate the signal through a [`Cursor`]: the time only moves forward, so finding
//! the segment is amortized O(1) and a step uses one segment for all its stages (the one holding
//! the step's midpoint). With steps aligned to the sample grid this is exact; it also makes the
//! road velocity seen by every stage of a step the same, so the integrated input work has the
//! integrator's order.

use crate::error::{KdsError, Result};
use crate::lanes::Lanes;
use crate::model::N_INPUTS;

/// A piecewise-linear input history (SI: m for road heights, N m for the roll moment).
///
/// Outside `[times[0], times[last]]` the first or last value is held.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSignal {
    times: Vec<f64>,
    /// Row-major, one row of `N_INPUTS` values per time.
    values: Vec<f64>,
    /// Slope of segment k (between times k and k+1), row-major; the last row is zero.
    slopes: Vec<f64>,
}

impl InputSignal {
    /// A signal from sample times (strictly increasing, finite) and row-major values
    /// (`times.len()` rows of 5).
    pub fn new(times: Vec<f64>, values: Vec<f64>) -> Result<Self> {
        let n = times.len();
        if n < 2 {
            return Err(KdsError::invalid_input(
                "input signal",
                format!("needs at least 2 samples, got {n}"),
            ));
        }
        if values.len() != n * N_INPUTS {
            return Err(KdsError::invalid_input(
                "input signal",
                format!(
                    "needs {n} rows of {N_INPUTS} values for {n} times, got {} values",
                    values.len()
                ),
            ));
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(KdsError::invalid_input(
                "input signal times",
                format!("must be finite, got {} at index {i}", times[i]),
            ));
        }
        if let Some(i) = (1..n).find(|&i| times[i] <= times[i - 1]) {
            return Err(KdsError::invalid_input(
                "input signal times",
                format!(
                    "must increase strictly, got {} after {} at index {i}",
                    times[i],
                    times[i - 1]
                ),
            ));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(KdsError::invalid_input(
                format!("input {}", crate::model::INPUT_NAMES[i % N_INPUTS]),
                format!(
                    "must be finite, got {} at t = {} s",
                    values[i],
                    times[i / N_INPUTS]
                ),
            ));
        }
        let mut slopes = vec![0.0; n * N_INPUTS];
        for k in 0..n - 1 {
            let h = times[k + 1] - times[k];
            for c in 0..N_INPUTS {
                slopes[k * N_INPUTS + c] =
                    (values[(k + 1) * N_INPUTS + c] - values[k * N_INPUTS + c]) / h;
            }
        }
        Ok(InputSignal {
            times,
            values,
            slopes,
        })
    }

    /// A signal sampled every `dt` from t = `t0`.
    pub fn uniform(t0: f64, dt: f64, values: Vec<f64>) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(KdsError::invalid_input(
                "input signal dt",
                format!("must be finite and > 0 s, got {dt}"),
            ));
        }
        let n = values.len() / N_INPUTS;
        InputSignal::new((0..n).map(|k| t0 + k as f64 * dt).collect(), values)
    }

    /// All-zero input on [t0, t1].
    pub fn zero(t0: f64, t1: f64) -> Result<Self> {
        InputSignal::new(vec![t0, t1], vec![0.0; 2 * N_INPUTS])
    }

    pub fn start(&self) -> f64 {
        self.times[0]
    }
    pub fn end(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Value at `t` (linear interpolation; held outside the sampled range).
    pub fn value(&self, t: f64) -> [f64; N_INPUTS] {
        let mut c = self.cursor();
        c.seek(t);
        c.value(t)
    }

    /// Derivative of the interpolant at `t` (the right derivative at a sample time).
    pub fn rate(&self, t: f64) -> [f64; N_INPUTS] {
        let mut c = self.cursor();
        c.seek(t);
        c.rate()
    }

    /// The first sample time strictly after `t` (None past the last one). An integrator that
    /// never steps across it sees every kink and pulse of the interpolant.
    pub fn next_sample_after(&self, t: f64) -> Option<f64> {
        let k = self.times.partition_point(|&s| s <= t);
        self.times.get(k).copied()
    }

    pub fn cursor(&self) -> Cursor<'_> {
        Cursor {
            signal: self,
            segment: 0,
            before: true,
        }
    }
}

/// A forward-moving position in a signal: the segment in use.
#[derive(Clone, Debug)]
pub struct Cursor<'a> {
    signal: &'a InputSignal,
    segment: usize,
    /// `t` is before the first sample (value held).
    before: bool,
}

impl Cursor<'_> {
    /// Select the segment holding `t` (searching from the current one: integrators move
    /// forwards, or back by one rejected step).
    #[inline]
    pub fn seek(&mut self, t: f64) {
        let times = &self.signal.times;
        let last = times.len() - 1;
        if t < times[0] {
            self.before = true;
            self.segment = 0;
            return;
        }
        self.before = false;
        while self.segment > 0 && t < times[self.segment] {
            self.segment -= 1;
        }
        while self.segment < last && t >= times[self.segment + 1] {
            self.segment += 1;
        }
    }

    /// Value at `t` from the selected segment's line (extrapolates if `t` lies outside it).
    #[inline(always)]
    pub fn value(&self, t: f64) -> [f64; N_INPUTS] {
        let k = self.segment;
        let s = &self.signal;
        let row = &s.values[k * N_INPUTS..(k + 1) * N_INPUTS];
        let mut value = [0.0; N_INPUTS];
        value.copy_from_slice(row);
        if self.before {
            return value;
        }
        let slope = &s.slopes[k * N_INPUTS..(k + 1) * N_INPUTS];
        let dt = t - s.times[k];
        // A plain loop: `array::from_fn`'s closure is not always inlined on this hot path.
        for c in 0..N_INPUTS {
            value[c] += dt * slope[c];
        }
        value
    }

    /// Slope of the selected segment (zero where the value is held).
    #[inline(always)]
    pub fn rate(&self) -> [f64; N_INPUTS] {
        if self.before {
            return [0.0; N_INPUTS];
        }
        let k = self.segment;
        let mut rate = [0.0; N_INPUTS];
        rate.copy_from_slice(&self.signal.slopes[k * N_INPUTS..(k + 1) * N_INPUTS]);
        rate
    }
}

/// The signals of `W` lockstep runs that share their sample times, interleaved lane-innermost:
/// one segment search for all lanes and the interpolation on whole lanes. Each lane gets the
/// bits its own [`Cursor::value`] would give (the same operations in the same order).
pub(crate) struct SharedSignals<'a, const W: usize, const AVX: bool = false> {
    /// Over the first signal: its times are every lane's.
    cursor: Cursor<'a>,
    values: Vec<[Lanes<W, AVX>; N_INPUTS]>,
    slopes: Vec<[Lanes<W, AVX>; N_INPUTS]>,
}

impl<'a, const W: usize, const AVX: bool> SharedSignals<'a, W, AVX> {
    /// The interleaved copy costs 2 · 8 · W · 5 bytes per sample: above this the lanes keep
    /// their own cursors rather than double a long road's memory.
    const MAX_BYTES: usize = 32 << 20;

    /// None unless every signal has the first one's sample times (and the copy is small).
    pub fn new(signals: [&'a InputSignal; W]) -> Option<Self> {
        let first = signals[0];
        let n = first.times.len();
        if n * 2 * 8 * W * N_INPUTS > Self::MAX_BYTES
            || signals.iter().any(|s| s.times != first.times)
        {
            return None;
        }
        let interleave = |rows: &dyn Fn(&InputSignal) -> &[f64]| {
            (0..n)
                .map(|k| {
                    let mut row = [Lanes::ZERO; N_INPUTS];
                    for (l, signal) in signals.iter().enumerate() {
                        for (c, lane) in row.iter_mut().enumerate() {
                            lane.0[l] = rows(signal)[k * N_INPUTS + c];
                        }
                    }
                    row
                })
                .collect()
        };
        Some(SharedSignals {
            cursor: first.cursor(),
            values: interleave(&|s| &s.values),
            slopes: interleave(&|s| &s.slopes),
        })
    }

    /// Every lane's input at `t` ([`Cursor::seek`], then [`Cursor::value`]).
    #[inline(always)]
    pub fn value(&mut self, t: f64) -> [Lanes<W, AVX>; N_INPUTS] {
        self.cursor.seek(t);
        let k = self.cursor.segment;
        let mut value = self.values[k];
        if self.cursor.before {
            return value;
        }
        let slope = &self.slopes[k];
        let dt = t - self.cursor.signal.times[k];
        for c in 0..N_INPUTS {
            value[c] += dt * slope[c];
        }
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> InputSignal {
        let mut v = vec![0.0; 3 * N_INPUTS];
        v[N_INPUTS] = 1.0; // z_gA: 0, 1, 1 at t = 0, 1, 3
        v[2 * N_INPUTS] = 1.0;
        v[2 * N_INPUTS + 4] = 4.0; // M_x: 0, 0, 4
        InputSignal::new(vec![0.0, 1.0, 3.0], v).unwrap()
    }

    #[test]
    fn interpolates_linearly_and_holds_outside() {
        let s = ramp();
        assert_eq!(s.value(0.25)[0], 0.25);
        assert_eq!(s.value(2.0)[4], 2.0);
        assert_eq!(s.value(-1.0)[0], 0.0);
        assert_eq!(s.value(10.0)[4], 4.0);
        assert_eq!(s.rate(0.5)[0], 1.0);
        assert_eq!(s.rate(1.0)[0], 0.0);
        assert_eq!(s.rate(1.5)[4], 2.0);
        assert_eq!(s.rate(5.0)[4], 0.0);
    }

    #[test]
    fn rejects_bad_series() {
        assert!(InputSignal::new(vec![0.0], vec![0.0; 5]).is_err());
        assert!(InputSignal::new(vec![0.0, 0.0], vec![0.0; 10]).is_err());
        assert!(InputSignal::new(vec![0.0, 1.0], vec![0.0; 9]).is_err());
        let mut v = vec![0.0; 10];
        v[7] = f64::NAN;
        let err = InputSignal::new(vec![0.0, 1.0], v).unwrap_err();
        assert!(err.to_string().contains("z_gC"), "{err}");
    }

    #[test]
    fn next_sample_after_is_strictly_later() {
        let s = ramp();
        let times = s.times.clone();
        assert_eq!(s.next_sample_after(times[0] - 1.0), Some(times[0]));
        assert_eq!(s.next_sample_after(times[0]), Some(times[1]));
        assert_eq!(s.next_sample_after(*times.last().unwrap()), None);
    }

    #[test]
    fn shared_signals_give_each_lane_its_own_cursors_bits() {
        let scaled = |f: f64| {
            let r = ramp();
            let values = r.values.iter().map(|v| v * f).collect();
            InputSignal::new(r.times.clone(), values).unwrap()
        };
        let signals = [scaled(1.0), scaled(-0.3), scaled(7.0), scaled(1e-3)];
        let mut shared = SharedSignals::<4>::new(std::array::from_fn(|l| &signals[l])).unwrap();
        let mut cursors = signals.each_ref().map(InputSignal::cursor);
        // Before the first sample, within, on sample times, past the last, and one step back.
        for t in [-1.0, 0.0, 0.3, 1.0, 1.7, 2.999, 3.0, 5.0, 2.5] {
            let lanes = shared.value(t);
            for (l, cursor) in cursors.iter_mut().enumerate() {
                cursor.seek(t);
                let alone = cursor.value(t);
                for c in 0..N_INPUTS {
                    assert_eq!(
                        lanes[c].0[l].to_bits(),
                        alone[c].to_bits(),
                        "t {t}, lane {l}"
                    );
                }
            }
        }
        // Other sample times: no shared table.
        let other = InputSignal::new(vec![0.0, 1.0, 3.5], ramp().values).unwrap();
        assert!(SharedSignals::<2>::new([&signals[0], &other]).is_none());
    }

    #[test]
    fn cursor_moves_forward_and_restarts() {
        let s = ramp();
        let mut c = s.cursor();
        c.seek(2.5);
        assert_eq!(c.value(2.5)[4], 3.0);
        c.seek(0.5);
        assert_eq!(c.value(0.5)[0], 0.5);
    }
}
