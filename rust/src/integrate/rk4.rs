//! Fixed-step classical Runge–Kutta (the paper's integrator), on any [`System`].

use super::recorder::Recorder;
use super::system::{System, BUF};
use super::trajectory::{Stats, Trajectory};
use super::{fixed_step_grid, integration_error, Span};
use crate::error::Result;
use crate::signal::InputSignal;

/// Fixed-step RK4 from t = 0 with step `dt`; `x` holds the initial state (and zeroed work
/// quadratures). Every step is checked (`System::healthy`); samples every `span.sample_dt`.
pub(crate) fn rk4_run<S: System>(
    sys: &S,
    input: &InputSignal,
    x: &mut [f64; BUF],
    span: &Span,
    dt: f64,
) -> Result<Trajectory> {
    let (steps, stride) = fixed_step_grid(span.t_end, dt, span.sample_dt, span.max_steps)?;
    let n = sys.n();
    let mut rec = Recorder::new(
        sys.n_model(),
        steps / stride + 2,
        n > sys.n_model(),
        span.precharge,
    );
    let mut cursor = input.cursor();
    rec.record(sys, 0.0, &x[..], &mut cursor);
    let (mut k1, mut k2, mut k3, mut k4, mut stage) =
        ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
    for step in 0..steps {
        if step % crate::interrupt::CHECK_EVERY == 0 {
            crate::interrupt::check()?;
        }
        let t = step as f64 * dt;
        let (tm, t1) = (t + 0.5 * dt, (step + 1) as f64 * dt);
        cursor.seek(t);
        let (u0, r0) = (cursor.value(t), cursor.rate());
        cursor.seek(tm);
        let (uh, rh) = (cursor.value(tm), cursor.rate());
        cursor.seek(t1);
        // The step's own segment gives the road velocity at its end (left derivative).
        let u1 = cursor.value(t1);
        sys.rhs(&x[..n], &u0, &r0, &mut k1[..n]);
        for i in 0..n {
            stage[i] = x[i] + 0.5 * dt * k1[i];
        }
        sys.rhs(&stage[..n], &uh, &rh, &mut k2[..n]);
        for i in 0..n {
            stage[i] = x[i] + 0.5 * dt * k2[i];
        }
        sys.rhs(&stage[..n], &uh, &rh, &mut k3[..n]);
        for i in 0..n {
            stage[i] = x[i] + dt * k3[i];
        }
        sys.rhs(&stage[..n], &u1, &rh, &mut k4[..n]);
        for i in 0..n {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        if !sys.healthy(&x[..]) {
            return Err(integration_error(t1, dt, sys.diagnose(&x[..])));
        }
        rec.watch(sys, t1, &x[..]);
        if (step + 1) % stride == 0 || step + 1 == steps {
            rec.record(sys, t1, &x[..], &mut cursor);
        }
    }
    rec.traj.stats = Stats {
        steps,
        rejected: 0,
        rhs_evaluations: 4 * steps + rec.traj.stats.rhs_evaluations,
        dt_min: dt,
        dt_max: dt,
    };
    Ok(rec.traj)
}
