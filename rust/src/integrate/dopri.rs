//! Adaptive Dormand–Prince 5(4) with a PI step-size controller and 4th-order dense output at
//! the sample times, on any [`System`].

use super::recorder::Recorder;
use super::system::{System, BUF};
use super::trajectory::{Stats, Trajectory};
use super::{integration_error, sample_times, Span};
use crate::error::{KdsError, Result};
use crate::model::N_INPUTS;
use crate::signal::{Cursor, InputSignal};

/// Error control of an adaptive run.
pub(crate) struct Control<'a> {
    pub rtol: f64,
    pub atol: &'a [f64],
    pub h0: Option<f64>,
    /// The largest step (s); infinite when only the input's samples bound it.
    pub max_step: f64,
    pub max_steps: usize,
    /// Reuse the last stage as the next first one (not when the work quadratures need the
    /// road velocity's right-hand value at a sample time).
    pub fsal: bool,
}

impl Control<'_> {
    /// The root mean square over `n` states of e_i / (atol_i + rtol max(|x_i|, |x_new,i|)),
    /// `state(i)` giving (e_i, x_i, x_new,i): a step is accepted when it is at most 1.
    pub(super) fn error_norm(&self, n: usize, state: impl Fn(usize) -> (f64, f64, f64)) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            let (e, x, x_new) = state(i);
            let sc = self.atol[i] + self.rtol * x.abs().max(x_new.abs());
            sum += (e / sc).powi(2);
        }
        (sum / n as f64).sqrt()
    }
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

fn eval(t: f64, cursor: &mut Cursor<'_>) -> ([f64; N_INPUTS], [f64; N_INPUTS]) {
    cursor.seek(t);
    (cursor.value(t), cursor.rate())
}

/// The stage buffers of one Dormand–Prince step (on the stack: no allocation per step).
struct Stepper<'s, S: System> {
    sys: &'s S,
    n: usize,
    k: [[f64; BUF]; 7],
    stage: [f64; BUF],
    /// The 5th-order solution of the last attempt.
    x_new: [f64; BUF],
    /// Coefficients of the dense output of the last accepted step.
    dense: [[f64; BUF]; 5],
    evals: usize,
}

impl<'s, S: System> Stepper<'s, S> {
    fn new(sys: &'s S) -> Self {
        Stepper {
            sys,
            n: sys.n(),
            k: [[0.0; BUF]; 7],
            stage: [0.0; BUF],
            x_new: [0.0; BUF],
            dense: [[0.0; BUF]; 5],
            evals: 0,
        }
    }

    /// k₁ = f(t, x).
    fn first_stage(&mut self, x: &[f64; BUF], t: f64, cursor: &mut Cursor<'_>) {
        let (u, r) = eval(t, cursor);
        let n = self.n;
        self.sys.rhs(&x[..n], &u, &r, &mut self.k[0][..n]);
        self.evals += 1;
    }

    /// The first step when none is given: a fraction of the time a first-order move needs to
    /// change the state by its tolerance (Hairer's HINIT, first part).
    #[expect(
        clippy::needless_range_loop,
        reason = "the state index runs over several stage buffers at once"
    )]
    fn initial_step(&self, x: &[f64; BUF], ctl: &Control<'_>, sample_dt: f64) -> f64 {
        let n = self.n;
        let (mut d0, mut d1) = (0.0f64, 0.0f64);
        for i in 0..n {
            let sc = ctl.atol[i] + ctl.rtol * x[i].abs();
            d0 += (x[i] / sc).powi(2);
            d1 += (self.k[0][i] / sc).powi(2);
        }
        let (d0, d1) = ((d0 / n as f64).sqrt(), (d1 / n as f64).sqrt());
        if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            (0.01 * d0 / d1).min(sample_dt)
        }
    }

    /// Stages 2..7 of a step h from (t, x), leaving the 5th-order solution in `x_new`;
    /// returns the RMS error of the embedded 4th-order solution scaled by the tolerance.
    #[expect(
        clippy::needless_range_loop,
        reason = "the state index runs over several stage buffers at once"
    )]
    fn attempt(
        &mut self,
        x: &[f64; BUF],
        t: f64,
        h: f64,
        ctl: &Control<'_>,
        cursor: &mut Cursor<'_>,
    ) -> f64 {
        let n = self.n;
        // The input rate at the step's end is the last segment's (left) slope.
        let rows: [&[f64]; 6] = [&A2, &A3, &A4, &A5, &A6, &B5];
        let mut last_rate = [0.0; N_INPUTS];
        for s in 1..7 {
            let a = rows[s - 1];
            for i in 0..n {
                let mut acc = 0.0;
                for (j, aj) in a.iter().enumerate() {
                    acc += aj * self.k[j][i];
                }
                self.stage[i] = x[i] + h * acc;
            }
            let (u, mut r) = eval(t + C[s] * h, cursor);
            if C[s] == 1.0 {
                r = last_rate;
            } else {
                last_rate = r;
            }
            self.sys.rhs(&self.stage[..n], &u, &r, &mut self.k[s][..n]);
            if s == 6 {
                self.x_new[..n].copy_from_slice(&self.stage[..n]);
            }
        }
        self.evals += 6;
        ctl.error_norm(n, |i| {
            let mut e = 0.0;
            for (j, ej) in E.iter().enumerate() {
                e += ej * self.k[j][i];
            }
            (h * e, x[i], self.x_new[i])
        })
    }

    /// Dense output coefficients of the accepted step h from x to `x_new`.
    fn dense_coefficients(&mut self, x: &[f64; BUF], h: f64) {
        let (k, dense) = (&self.k, &mut self.dense);
        for i in 0..self.n {
            let ydiff = self.x_new[i] - x[i];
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
    }

    /// The dense output at the fraction `theta` of the accepted step.
    fn interpolate(&self, theta: f64) -> [f64; BUF] {
        let (d, theta1) = (&self.dense, 1.0 - theta);
        let mut xs = [0.0; BUF];
        for i in 0..self.n {
            xs[i] = d[0][i]
                + theta * (d[1][i] + theta1 * (d[2][i] + theta * (d[3][i] + theta1 * d[4][i])));
        }
        xs
    }

    /// After an accepted step: its last stage is the next step's first (FSAL).
    fn reuse_last_stage(&mut self) {
        let n = self.n;
        let (first, rest) = self.k.split_at_mut(1);
        first[0][..n].copy_from_slice(&rest[5][..n]);
    }
}

/// The error of a step that collapsed below the smallest meaningful size.
pub(super) fn collapsed<S: System>(sys: &S, t: f64, h: f64, x_new: &[f64]) -> Option<KdsError> {
    let h_floor = super::MIN_STEP.max(16.0 * f64::EPSILON * t.abs());
    (h < h_floor).then(|| {
        let why = if sys.healthy(x_new) {
            "the error estimate could not be met".to_string()
        } else {
            sys.diagnose(x_new)
        };
        integration_error(
            t,
            h,
            format!("step size collapsed below {h_floor:.1e} s: {why}"),
        )
    })
}

/// Hairer's DOPRI5 PI step-size controller (exponents 0.2 − 0.75·0.04 and 0.04).
struct StepSize {
    last_error_ratio: f64,
}

impl StepSize {
    /// The factor for the next step after an accepted one with scaled error `err`.
    fn after_accept(&mut self, err: f64) -> f64 {
        let err = err.max(1e-10);
        let factor = (0.9 * err.powf(-0.17) * self.last_error_ratio.powf(0.04)).clamp(0.2, 5.0);
        self.last_error_ratio = err;
        factor
    }

    /// The factor for the retry after a step rejected with scaled error `err` > 1.
    fn after_reject(err: f64) -> f64 {
        (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
    }
}

/// The output times still to be recorded, in order.
struct Samples {
    times: Vec<f64>,
    next: usize,
}

impl Samples {
    /// The next output time inside the accepted step ending at `t_new`, if any.
    fn due(&mut self, t_new: f64) -> Option<f64> {
        let ts = *self.times.get(self.next)?;
        (ts <= t_new * (1.0 + 1e-14)).then(|| {
            self.next += 1;
            ts
        })
    }
}

/// Adaptive Dormand–Prince 5(4) from t = 0 to `span.t_end`; `x` holds the initial state (and
/// zeroed work quadratures). Samples every `span.sample_dt` from the dense output.
pub(crate) fn dopri_run<S: System>(
    sys: &S,
    input: &InputSignal,
    x: &mut [f64; BUF],
    span: &Span,
    ctl: &Control<'_>,
) -> Result<Trajectory> {
    let (n, t_end) = (sys.n(), span.t_end);
    let times = sample_times(t_end, span.sample_dt);
    let mut rec = Recorder::new(
        sys.n_model(),
        times.len(),
        n > sys.n_model(),
        span.precharge,
    );
    let (mut cursor, mut out_cursor) = (input.cursor(), input.cursor());
    rec.record(sys, 0.0, &x[..], &mut out_cursor);
    let mut samples = Samples { times, next: 1 };
    let mut st = Stepper::new(sys);
    let mut stats = Stats {
        dt_min: f64::INFINITY,
        ..Stats::default()
    };
    let mut t = 0.0;
    st.first_stage(x, t, &mut cursor);
    let mut h = ctl
        .h0
        .unwrap_or_else(|| st.initial_step(x, ctl, span.sample_dt))
        .min(t_end);
    let (mut fresh_k1, mut attempts) = (false, 0usize);
    let mut step_size = StepSize {
        last_error_ratio: 1e-4,
    };
    while t < t_end {
        if attempts % crate::interrupt::CHECK_EVERY == 0 {
            crate::interrupt::check()?;
        }
        attempts += 1;
        if attempts > ctl.max_steps {
            let why = format!(
                "max_steps = {} steps reached before t_end = {t_end} s",
                ctl.max_steps
            );
            return Err(integration_error(t, h, why));
        }
        if let Some(e) = collapsed(sys, t, h, &st.x_new[..]) {
            return Err(e);
        }
        if t + h > t_end || t + 1.01 * h > t_end {
            h = t_end - t;
        }
        h = h.min(ctl.max_step);
        // Never step across a sample of the input: from rest the error estimate is zero and
        // the step would grow over a pulse or a kink it never saw (a silent zero response).
        let proposal = h;
        let stop = input.next_sample_after(t).filter(|&b| b < t + h);
        if let Some(b) = stop {
            h = b - t;
        }
        if fresh_k1 {
            st.first_stage(x, t, &mut cursor);
            fresh_k1 = false;
        }
        let err = st.attempt(x, t, h, ctl, &mut cursor);
        if !(err.is_finite() && sys.healthy(&st.x_new[..])) {
            // A step that leaves the domain (or overflows) is retried much shorter.
            stats.rejected += 1;
            h *= 0.25;
            fresh_k1 = !ctl.fsal;
            continue;
        }
        if err > 1.0 {
            stats.rejected += 1;
            h *= StepSize::after_reject(err);
            continue;
        }
        // Accepted: dense output coefficients, then the samples inside (t, t + h].
        st.dense_coefficients(x, h);
        let t_new = if t + h >= t_end { t_end } else { t + h };
        while let Some(ts) = samples.due(t_new) {
            let xs = st.interpolate(((ts - t) / h).clamp(0.0, 1.0));
            rec.record(sys, ts, &xs[..], &mut out_cursor);
        }
        x[..n].copy_from_slice(&st.x_new[..n]);
        t = t_new;
        stats.accept(h);
        rec.watch(sys, t, &x[..]);
        if ctl.fsal {
            st.reuse_last_stage();
        } else {
            fresh_k1 = true;
        }
        let grown = h * step_size.after_accept(err);
        // A step cut short at an input sample does not shrink the next one.
        h = if stop.is_some() {
            grown.max(proposal)
        } else {
            grown
        };
    }
    stats.rhs_evaluations = st.evals + rec.traj.stats.rhs_evaluations;
    rec.traj.stats = stats;
    Ok(rec.traj)
}
