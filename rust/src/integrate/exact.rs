//! The exact run of the linear model: its discretization ([`Discretized`], first-order hold)
//! marched on the step grid.

use super::recorder::Recorder;
use super::system::{Linear, System, BUF};
use super::trajectory::{Stats, Trajectory};
use super::{fixed_step_grid, integration_error, Span};
use crate::error::Result;
use crate::linear::{Discretized, Hold};
use crate::model::Model;
use crate::signal::InputSignal;

/// The linear model's exact discretization with step `dt` and a first-order hold of the input
/// sampled on that grid (exact for the interpolant when its breakpoints lie on the grid).
pub(crate) fn exact_run(
    model: &Model,
    input: &InputSignal,
    x0: &[f64],
    span: &Span,
    dt: f64,
) -> Result<Trajectory> {
    let (steps, stride) = fixed_step_grid(span.t_end, dt, span.sample_dt, span.max_steps)?;
    let (a, b) = model.linearize();
    let disc = Discretized::new(&a, &b, dt, Hold::FirstOrder)?;
    let sys = Linear::new(model);
    let n = sys.n;
    let x_eq = model.equilibrium();
    let mut dev: Vec<f64> = (0..n).map(|i| x0[i] - x_eq[i]).collect();
    let mut next = vec![0.0; n];
    let mut absolute = [0.0; BUF];
    let mut rec = Recorder::new(n, steps / stride + 2, false, 0.0);
    let mut cursor = input.cursor();
    let mut u0 = input.value(0.0);
    rec.record(&sys, 0.0, x0, &mut cursor);
    for step in 0..steps {
        if step % crate::interrupt::CHECK_EVERY == 0 {
            crate::interrupt::check()?;
        }
        let t1 = (step + 1) as f64 * dt;
        let u1 = input.value(t1);
        disc.step(&dev, &u0, &u1, &mut next);
        std::mem::swap(&mut dev, &mut next);
        u0 = u1;
        for i in 0..n {
            absolute[i] = dev[i] + x_eq[i];
        }
        if (step + 1) % stride == 0 || step + 1 == steps {
            if !sys.healthy(&absolute[..n]) {
                return Err(integration_error(t1, dt, sys.diagnose(&absolute[..n])));
            }
            rec.record(&sys, t1, &absolute[..n], &mut cursor);
        }
    }
    rec.traj.stats = Stats {
        steps,
        rejected: 0,
        rhs_evaluations: rec.traj.stats.rhs_evaluations,
        dt_min: dt,
        dt_max: dt,
    };
    Ok(rec.traj)
}
