//! The drivers of the exponential method: fixed steps ([`exponential_run`]) and steps chosen
//! by an error estimate ([`exponential_adaptive_run`]). Both end a step at every sample of the
//! input, so no pulse or kink of it is stepped over (the trap of error control from rest, where
//! the estimate is zero and the step grows across the whole manoeuvre).

use super::super::dopri::{collapsed, Control};
use super::super::recorder::Recorder;
use super::super::system::{System, BUF};
use super::super::trajectory::{Stats, Trajectory};
use super::super::{integration_error, sample_times, Span};
use super::{Linearization, Stepper};
use crate::error::Result;
use crate::model::Model;
use crate::signal::{Cursor, InputSignal};

/// The end of the step from `t`: `end`, or earlier at the next input sample or t_end.
/// Stops within `tol` of each other are one (the later), so rounding of the sample grids
/// never leaves a step of a few ulps.
fn step_end(t: f64, end: f64, input: &InputSignal, t_end: f64, tol: f64) -> f64 {
    let mut stops = [end, t_end, f64::INFINITY];
    if let Some(b) = input.next_sample_after(t + tol) {
        stops[2] = b;
    }
    let first = stops.iter().copied().fold(f64::INFINITY, f64::min);
    stops
        .iter()
        .copied()
        .filter(|&s| s <= first + tol)
        .fold(first, f64::max)
        .min(t_end)
}

/// The output of a run: the recorder, the sample times and the next one due.
struct Output<'i> {
    rec: Recorder,
    times: Vec<f64>,
    next: usize,
    cursor: Cursor<'i>,
}

impl<'i> Output<'i> {
    fn new<S: System>(sys: &S, input: &'i InputSignal, span: &Span, x: &[f64; BUF]) -> Self {
        let times = sample_times(span.t_end, span.sample_dt);
        let rec = Recorder::new(
            sys.n_model(),
            times.len(),
            sys.n() > sys.n_model(),
            span.precharge,
        );
        let mut out = Output {
            rec,
            times,
            next: 1,
            cursor: input.cursor(),
        };
        out.rec.record(sys, 0.0, &x[..], &mut out.cursor);
        out
    }

    /// The accepted step from deviation `start` at t to the absolute state `x` at t1: its
    /// samples in (t, t1] — the one at t1 as it is, the others from the dense output, each
    /// from the one before it (from the second on as a series when there are enough of them) —
    /// then the precharge watch at its end.
    #[allow(clippy::too_many_arguments)]
    fn accepted<S: System>(
        &mut self,
        sys: &S,
        st: &mut Stepper<'_, S>,
        t: f64,
        t1: f64,
        start: [f64; BUF],
        x: &[f64; BUF],
        tol: f64,
    ) -> Result<()> {
        let first = self.next;
        let mut end = first;
        while self.times.get(end).is_some_and(|&ts| ts <= t1 + tol) {
            end += 1;
        }
        let at_end = end > first && (t1 - self.times[end - 1]).abs() <= tol;
        let inside = if at_end { end - 1 } else { end };
        let x_eq = st.lin.x_eq;
        let (mut anchor_tau, mut anchor) = (0.0, start);
        let mut k = first;
        while k < inside {
            let tau = self.times[k] - t;
            if k > first && inside - k >= SERIES_FROM {
                // The rest are evenly spaced: one series.
                let spacing = tau - anchor_tau;
                let times = &self.times[k..inside];
                let (rec, cursor) = (&mut self.rec, &mut self.cursor);
                st.dense_series(anchor_tau, &mut anchor, spacing, times.len(), |j, y| {
                    record_dense(sys, rec, cursor, times[j], y, &x_eq, t1 - t)
                })?;
                break;
            }
            st.dense(anchor_tau, &mut anchor, tau)?;
            anchor_tau = tau;
            record_dense(
                sys,
                &mut self.rec,
                &mut self.cursor,
                self.times[k],
                &anchor,
                &x_eq,
                t1 - t,
            )?;
            k += 1;
        }
        if at_end {
            self.rec
                .record(sys, self.times[end - 1], &x[..], &mut self.cursor);
        }
        self.next = end;
        self.rec.watch(sys, t1, &x[..]);
        Ok(())
    }

    fn finish(mut self, stats: Stats, evals: usize) -> Trajectory {
        let mut stats = stats;
        stats.rhs_evaluations = evals + self.rec.traj.stats.rhs_evaluations;
        self.rec.traj.stats = stats;
        self.rec.traj
    }
}

/// Samples inside one step from which the dense output runs as a series (below, sample by
/// sample is cheaper: a series costs three products of the forcing block up front).
const SERIES_FROM: usize = 4;

/// Record the dense output `y` (deviation) at `ts`, after checking the state it gives.
fn record_dense<S: System>(
    sys: &S,
    rec: &mut Recorder,
    cursor: &mut Cursor<'_>,
    ts: f64,
    y: &[f64; BUF],
    x_eq: &[f64; BUF],
    len: f64,
) -> Result<()> {
    let mut xs = [0.0; BUF];
    for i in 0..sys.n() {
        xs[i] = x_eq[i] + y[i];
    }
    if !sys.healthy(&xs[..]) {
        return Err(integration_error(ts, len, sys.diagnose(&xs[..])));
    }
    rec.record(sys, ts, &xs[..], cursor);
    Ok(())
}

/// The deviation from equilibrium of `x`, and the stepper about that equilibrium whose flows
/// are composed on the grid of `unit`.
fn start<'s, S: System>(
    sys: &'s S,
    model: &Model,
    x: &[f64; BUF],
    unit: f64,
) -> ([f64; BUF], Stepper<'s, S>) {
    let lin = Linearization::new(sys, model);
    let mut y = [0.0; BUF];
    for i in 0..lin.n {
        y[i] = x[i] - lin.x_eq[i];
    }
    (y, Stepper::new(sys, lin, unit))
}

fn max_steps_error(t: f64, h: f64, max_steps: usize, t_end: f64) -> crate::error::KdsError {
    let why = format!("max_steps = {max_steps} steps reached before t_end = {t_end} s");
    integration_error(t, h, why)
}

/// ETDRK4 from t = 0 to `span.t_end` with steps of at most `h`; `x` holds the initial state
/// (and zeroed work quadratures). Samples every `span.sample_dt` (dense output inside a step).
pub(crate) fn exponential_run<S: System>(
    sys: &S,
    model: &Model,
    input: &InputSignal,
    x: &mut [f64; BUF],
    span: &Span,
    h: f64,
) -> Result<Trajectory> {
    let t_end = span.t_end;
    let mut out = Output::new(sys, input, span, x);
    let mut cursor = input.cursor();
    // Half the step or the sample spacing: steps and sample offsets are whole multiples of it
    // when one of the two divides the other.
    let (mut y, mut st) = start(sys, model, x, 0.5 * h.min(span.sample_dt));
    let mut stats = Stats {
        dt_min: f64::INFINITY,
        ..Stats::default()
    };
    let tol = 1e-9 * h;
    let mut t = 0.0;
    while t < t_end {
        if stats.steps % crate::interrupt::CHECK_EVERY == 0 {
            crate::interrupt::check()?;
        }
        if stats.steps >= span.max_steps {
            return Err(max_steps_error(t, h, span.max_steps, t_end));
        }
        let t1 = step_end(t, t + h, input, t_end, tol);
        let len = t1 - t;
        // No input sample lies inside (t, t1): the segment holding t is linear up to t1.
        cursor.seek(t);
        let (u0, rate) = (cursor.value(t), cursor.rate());
        let before = y;
        st.step(len, &mut y, &u0, &rate, x)?;
        if !sys.healthy(&x[..]) {
            return Err(integration_error(t1, len, sys.diagnose(&x[..])));
        }
        stats.accept(len);
        out.accepted(sys, &mut st, t, t1, before, x, tol)?;
        t = t1;
    }
    Ok(out.finish(stats, st.evals))
}

/// The step lengths of the error-controlled run: the sample spacing δ times a power of two,
/// up to `top`. Steps end on multiples of their length (or earlier at an input sample), so
/// output samples fall on step ends or at whole multiples of δ inside a step, and a run needs
/// few distinct step lengths and sample offsets — each costs the φ-functions once.
pub(super) struct Ladder {
    delta: f64,
    pub(super) top: f64,
}

impl Ladder {
    pub(super) fn new(delta: f64, cap: f64) -> Self {
        let top = Ladder {
            delta,
            top: f64::INFINITY,
        }
        .floor(cap);
        Ladder { delta, top }
    }

    /// The largest rung ≤ `h` (and ≤ the top).
    pub(super) fn floor(&self, h: f64) -> f64 {
        let h = h.min(self.top);
        let mut j = (h / self.delta).log2().floor() as i32;
        // The logarithm can round up across a power of two.
        while j > -1074 && self.delta * 2f64.powi(j) > h * (1.0 + 1e-12) {
            j -= 1;
        }
        self.delta * 2f64.powi(j)
    }
}

/// The rung the ladder is built on: the sample spacing when it is at most 1 ms, else the whole
/// fraction of it nearest 1 ms (output samples then still fall on a few offsets inside a
/// step). Not the sample spacing itself: the paper VKDS's nearly undamped modes (1.68 and
/// 1.70 kHz, 299 and 188 Hz) make ETDRK4 unstable in narrow bands of the step (fixed-step
/// scan: 0.55–0.60, 0.85, 1.25 ms; 2.5 ms loses three digits), and the powers of two of a
/// 10 ms spacing — 5, 2.5, 1.25, 0.625 ms — hit them, so the control fell to 80 µs steps in
/// the fishhook (30,590 steps, 62 ms); on 1 ms rungs 844 steps.
pub(super) fn ladder_base(sample_dt: f64) -> f64 {
    const NEAR: f64 = 1e-3;
    sample_dt / (sample_dt / NEAR).round().max(1.0)
}

/// The next multiple of `h` after `t` (lattice of the step length from t = 0).
pub(super) fn lattice_after(t: f64, h: f64, tol: f64) -> f64 {
    (((t + tol) / h).floor() + 1.0) * h
}

/// ETDRK4 with the step chosen so that the local error estimate — the difference to the
/// second-order exponential method from the same stages, 2h (φ₂ − 2φ₃)(N_b + N_c − N_a − N_d)
/// — stays within `atol + rtol |x|` per state (root mean square, as the adaptive
/// Dormand–Prince); the solution advances with the fourth-order result. Steps are rungs of
/// a [`Ladder`] on [`ladder_base`], at most `ctl.max_step`, and end at every input sample.
pub(crate) fn exponential_adaptive_run<S: System>(
    sys: &S,
    model: &Model,
    input: &InputSignal,
    x: &mut [f64; BUF],
    span: &Span,
    ctl: &Control<'_>,
) -> Result<Trajectory> {
    let t_end = span.t_end;
    let mut out = Output::new(sys, input, span, x);
    let mut cursor = input.cursor();
    let base = ladder_base(span.sample_dt);
    let (mut y, mut st) = start(sys, model, x, 0.5 * base);
    let n = st.lin.n;
    let ladder = Ladder::new(base, ctl.max_step.min(t_end));
    let mut ideal = ctl.h0.unwrap_or(span.sample_dt);
    let mut stats = Stats {
        dt_min: f64::INFINITY,
        ..Stats::default()
    };
    let (mut t, mut attempts) = (0.0, 0usize);
    let mut error = [0.0; BUF];
    while t < t_end {
        if attempts % crate::interrupt::CHECK_EVERY == 0 {
            crate::interrupt::check()?;
        }
        attempts += 1;
        let h = ladder.floor(ideal);
        if attempts > ctl.max_steps {
            return Err(max_steps_error(t, h, ctl.max_steps, t_end));
        }
        if let Some(e) = collapsed(sys, t, h, &x[..]) {
            return Err(e);
        }
        let tol = 1e-9 * h;
        let t1 = step_end(t, lattice_after(t, h, tol), input, t_end, tol);
        let len = t1 - t;
        cursor.seek(t);
        let (u0, rate) = (cursor.value(t), cursor.rate());
        let before = y;
        st.step(len, &mut y, &u0, &rate, x)?;
        st.error_estimate(&mut error);
        let err = ctl.error_norm(n, |i| (error[i], st.lin.x_eq[i] + before[i], x[i]));
        let healthy = sys.healthy(&x[..]);
        if !(err.is_finite() && healthy) || err > 1.0 {
            // Rejected: back to the step's start, shorter (much shorter out of the domain).
            stats.rejected += 1;
            y = before;
            for i in 0..n {
                x[i] = st.lin.x_eq[i] + y[i];
            }
            ideal = if err.is_finite() && healthy {
                len * (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 1.0)
            } else {
                0.25 * len
            };
            continue;
        }
        stats.accept(len);
        out.accepted(sys, &mut st, t, t1, before, x, tol)?;
        t = t1;
        // The estimate is of the second-order method: error ∝ h³. A step cut short (at an
        // input sample or the lattice) does not shrink the next one.
        let grown = len * (0.9 * err.max(1e-12).powf(-1.0 / 3.0)).min(4.0);
        ideal = if len < h * (1.0 - 1e-9) {
            grown.max(ideal)
        } else {
            grown
        };
    }
    Ok(out.finish(stats, st.evals))
}
