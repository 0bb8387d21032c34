//! Time integration of the model.

use crate::model::{Model, MAX_STATES};

/// One classical fourth-order Runge–Kutta step of the nonlinear model from `x` at time `t`,
/// with the inputs given as a function of time. Works in place, no allocation.
pub fn rk4_step<F>(model: &Model, t: f64, dt: f64, x: &mut [f64], input: &F)
where
    F: Fn(f64) -> [f64; 5],
{
    let n = x.len();
    let mut k1 = [0.0; MAX_STATES];
    let mut k2 = [0.0; MAX_STATES];
    let mut k3 = [0.0; MAX_STATES];
    let mut k4 = [0.0; MAX_STATES];
    let mut stage = [0.0; MAX_STATES];
    let (u0, uh, u1) = (input(t), input(t + 0.5 * dt), input(t + dt));
    model.rhs(x, &u0, &mut k1[..n]);
    for i in 0..n {
        stage[i] = x[i] + 0.5 * dt * k1[i];
    }
    model.rhs(&stage[..n], &uh, &mut k2[..n]);
    for i in 0..n {
        stage[i] = x[i] + 0.5 * dt * k2[i];
    }
    model.rhs(&stage[..n], &uh, &mut k3[..n]);
    for i in 0..n {
        stage[i] = x[i] + dt * k3[i];
    }
    model.rhs(&stage[..n], &u1, &mut k4[..n]);
    for i in 0..n {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}
