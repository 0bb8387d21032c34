//! Tests of `integrate::exponential`.

use super::super::system::Nonlinear;
use super::super::{simulate, Dynamics, Method, SimOptions};
use super::*;
use crate::integrate::Trajectory;
use crate::params::{Params, Suspension};
use crate::signal::InputSignal;

fn vkds() -> Model {
    Model::new(Suspension::Kds, Params::paper()).unwrap()
}

/// A roll-moment swing and a left-wheel road bump sampled every `dt` over `t_end`.
fn excitation(t_end: f64, dt: f64) -> InputSignal {
    let n = (t_end / dt).round() as usize + 1;
    let mut v = vec![0.0; n * N_INPUTS];
    for k in 0..n {
        let t = k as f64 * dt;
        let s = (std::f64::consts::PI * t / t_end).sin();
        v[k * N_INPUTS] = 0.01 * s * s;
        v[k * N_INPUTS + 4] = 3e3 * s;
    }
    InputSignal::uniform(0.0, dt, v).unwrap()
}

fn run(model: &Model, input: &InputSignal, method: Method, dt: f64, t_end: f64) -> Trajectory {
    let mut o = SimOptions::new(method, Dynamics::Nonlinear, t_end, 1e-2);
    o.dt = Some(dt);
    simulate(model, input, &o).unwrap()
}

/// Largest difference of state `i` over the common samples, relative to its range.
fn error(a: &Trajectory, b: &Trajectory, i: usize) -> f64 {
    let n = a.n_states;
    let scale = (0..b.t.len())
        .map(|k| b.states[k * n + i].abs())
        .fold(0.0, f64::max);
    (0..a.t.len())
        .map(|k| (a.states[k * n + i] - b.states[k * n + i]).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn agrees_with_fine_rk4_on_the_roll_at_mechanical_steps() {
    // Roll: RK4 at 2.5e-5 s is good to ~1e-13 there. (Not on the pressures: it gets their
    // nearly undamped 1.7 kHz component out of phase, ~1e-5 rad a step.) Between ωh ≈ 50
    // and ≈ 5 for that mode the explicit stages leave an error of ~1e-8 that halving h
    // does not shrink (the stiff part of N); below, it converges again.
    let m = vkds();
    let input = excitation(1.0, 0.1);
    let rk4 = run(&m, &input, Method::Rk4, 2.5e-5, 1.0);
    for (h, tolerance) in [(2e-2, 1e-5), (1e-2, 1e-6), (5e-3, 1e-7), (2.5e-3, 1e-7)] {
        let e = run(&m, &input, Method::Exponential, h, 1.0);
        let err = error(&e, &rk4, 2);
        assert!(err < tolerance, "h = {h}: roll error {err:e}");
    }
}

#[test]
fn the_linear_conventional_vehicle_is_integrated_exactly_with_any_step() {
    // The VCS equations are linear: N = 0 and ETDRK4 is the exact solution for the
    // piecewise-linear input, as the exact discretization of the linear model is.
    let m = Model::new(Suspension::Conventional, Params::paper()).unwrap();
    let input = excitation(1.0, 0.05);
    let e = run(&m, &input, Method::Exponential, 0.05, 1.0);
    let mut o = SimOptions::new(Method::Exact, Dynamics::Linear, 1.0, 1e-2);
    o.dt = Some(1e-2);
    let exact = simulate(&m, &input, &o).unwrap();
    for i in [0, 2, 3] {
        let err = error(&e, &exact, i);
        assert!(err < 1e-10, "state {i}: {err:e}");
    }
}

#[test]
fn a_pulse_inside_one_long_step_is_not_stepped_over() {
    // From rest, a 20 ms roll-moment pulse at 0.5 s, inside a step asked to be 1 s long
    // (from rest N = 0 and a step-size control would see no error to stop it).
    let times = vec![0.0, 0.5, 0.51, 0.52, 1.0];
    let mut v = vec![0.0; times.len() * N_INPUTS];
    v[2 * N_INPUTS + 4] = 5e3;
    let input = InputSignal::new(times, v).unwrap();
    let m = vkds();
    let reference = run(&m, &input, Method::Rk4, 1e-5, 1.0);
    let last = |t: &Trajectory| t.states[(t.t.len() - 1) * t.n_states + 2];
    let want = last(&reference);
    assert!(want.abs() > 1e-3, "the pulse rolls the body: {want:e}");
    for (dt, steps, tolerance) in [(1.0, 4, 0.05), (0.1, 12, 1e-3)] {
        let mut o = SimOptions::new(Method::Exponential, Dynamics::Nonlinear, 1.0, 0.25);
        o.dt = Some(dt);
        let e = simulate(&m, &input, &o).unwrap();
        // Every input sample ends a step: 0 → 0.5 → 0.51 → 0.52 → 1 (and the 0.1 grid).
        assert_eq!(e.stats.steps, steps, "{:?}", e.stats);
        let err = (last(&e) - want).abs() / want.abs();
        println!("{dt} {err:e}");
        assert!(err < tolerance, "dt {dt}: {:e} vs {want:e}", last(&e));
    }
}

/// A kicked, stroked deviation from equilibrium (the remainder is far from zero), and an
/// input and its rate on the step.
fn kicked(m: &Model) -> ([f64; BUF], [f64; N_INPUTS], [f64; N_INPUTS]) {
    let mut y = [0.0; BUF];
    y[m.hydraulic_offset()] = 3e5;
    y[11 + crate::model::BETA] = 2.0;
    y[crate::model::BETA] = 0.02;
    (y, [0.0, 0.01, 0.0, 0.0, 2e3], [0.0, 0.1, 0.0, 0.0, 1e4])
}

#[test]
fn the_dense_output_continued_sample_to_sample_ends_on_the_step() {
    // The dense output is the exact solution with the fitted quadratic remainder, so
    // chaining it over a whole step, in unequal pieces, lands on the ETDRK4 step itself
    // (up to rounding); a wrong fit of p(τ) would miss by the size of N's contribution.
    let m = vkds();
    let sys = Nonlinear::new(&m, false);
    let lin = Linearization::new(&sys, &m);
    let n = lin.n;
    let (mut y, u0, rate) = kicked(&m);
    let h = 0.02;
    let mut st = Stepper::new(&sys, lin, 1e-3);
    let start = y;
    let mut x = [0.0; BUF];
    st.step(h, &mut y, &u0, &rate, &mut x).unwrap();
    let size = (0..n).map(|i| (y[i] - start[i]).abs()).fold(0.0, f64::max);
    let (mut tau, mut chained) = (0.0, start);
    for tau1 in [0.003, 0.004, 0.011, 0.02] {
        st.dense(tau, &mut chained, tau1).unwrap();
        tau = tau1;
    }
    for i in 0..n {
        let scale = y[i].abs().max(start[i].abs()).max(1e-12 * size);
        assert!(
            (chained[i] - y[i]).abs() <= 1e-9 * scale,
            "state {i}: chained {:e}, step {:e}",
            chained[i],
            y[i]
        );
    }
}

#[test]
fn the_dense_series_is_the_dense_output_sample_by_sample() {
    // Ten samples 1.5 ms apart from τ = 2 ms inside a 20 ms step of a kicked, stroked state:
    // the series (the forcing's image as a quadratic in the sample index) against ten single
    // jumps, to rounding.
    let m = vkds();
    let sys = Nonlinear::new(&m, false);
    let lin = Linearization::new(&sys, &m);
    let n = lin.n;
    let (mut y, u0, rate) = kicked(&m);
    let mut st = Stepper::new(&sys, lin, 5e-4);
    let start = y;
    let mut x = [0.0; BUF];
    st.step(0.02, &mut y, &u0, &rate, &mut x).unwrap();
    let (tau0, s) = (0.002, 0.0015);
    let mut single = start;
    st.dense(0.0, &mut single, tau0).unwrap();
    let mut by_sample = Vec::new();
    let mut y_k = single;
    for j in 0..10 {
        let tau = tau0 + j as f64 * s;
        st.dense(tau, &mut y_k, tau + s).unwrap();
        by_sample.push(y_k);
    }
    let mut series = Vec::new();
    let mut y_s = single;
    st.dense_series(tau0, &mut y_s, s, 10, |_, y| {
        series.push(*y);
        Ok(())
    })
    .unwrap();
    assert_eq!(series.len(), 10);
    for (j, (a, b)) in series.iter().zip(&by_sample).enumerate() {
        let moved = (0..n).map(|i| (b[i] - start[i]).abs()).fold(0.0, f64::max);
        for i in 0..n {
            let scale = b[i].abs().max(1e-9 * moved);
            assert!(
                (a[i] - b[i]).abs() <= 1e-10 * scale,
                "sample {j}, state {i}: series {:e}, single {:e}",
                a[i],
                b[i]
            );
        }
    }
}

#[test]
fn composed_flows_are_the_phi_functions_of_the_sum() {
    // 25 and 488 units of 1 ms (the bank's doublings and sums) against one evaluation,
    // normwise per φ_k (the stiff modes turn about 270 times in 25 ms); off the grid, none.
    let m = vkds();
    let sys = Nonlinear::new(&m, false);
    let lin = Linearization::new(&sys, &m);
    let mut bank = FlowBank::new(&lin.a, 1e-3);
    for (len, tolerance) in [(0.025, 1e-12), (0.488, 1e-11)] {
        let composed = bank.flow(len).unwrap();
        assert!((composed.t - len).abs() < 1e-15);
        let (direct, _) = phi_functions(&lin.a, len, 3).unwrap();
        for (k, (c, d)) in composed.phi().iter().zip(&direct).enumerate() {
            let err = (c - d).norm() / d.norm();
            assert!(err < tolerance, "{len} s, phi_{k}: {err:e}");
        }
    }
    assert!(bank.flow(0.0125).is_none() && bank.flow(0.0).is_none());
}

#[test]
fn the_remainder_lives_in_the_hydraulic_rows_only() {
    let m = vkds();
    let sys = Nonlinear::new(&m, false);
    let lin = Linearization::new(&sys, &m);
    let h = m.hydraulic_offset();
    assert!(lin.rows.iter().all(|&r| r >= h), "{:?}", lin.rows);
    let conventional = Model::new(Suspension::Conventional, Params::paper()).unwrap();
    let sys = Nonlinear::new(&conventional, false);
    assert!(Linearization::new(&sys, &conventional).rows.is_empty());
}

#[test]
fn linear_dynamics_are_refused_with_the_method_to_use() {
    let o = SimOptions::new(Method::Exponential, Dynamics::Linear, 1.0, 1e-3);
    let err = o.validate().unwrap_err().to_string();
    assert!(err.contains("method='exact'"), "{err}");
}

#[test]
fn warns_below_precharge_and_closes_the_energy_balance() {
    let mut p = Params::paper();
    p.P_0 = p.P_p;
    let m = Model::new(Suspension::Kds, p).unwrap();
    let input = excitation(0.5, 0.05);
    let mut o = SimOptions::new(Method::Exponential, Dynamics::Nonlinear, 0.5, 1e-3);
    o.dt = Some(1e-3);
    o.track_energy = true;
    let t = simulate(&m, &input, &o).unwrap();
    assert!(
        t.warnings.iter().any(|w| w.message.contains("precharge")),
        "{:?}",
        t.warnings
    );
    let e = t.energy.unwrap();
    let residual = *e.residual().last().unwrap();
    let scale = e.work_input.iter().map(|w| w.abs()).fold(0.0, f64::max);
    assert!(
        residual.abs() < 1e-6 * scale,
        "{residual:e} J of {scale:e} J"
    );
}

#[test]
fn max_steps_bounds_the_run() {
    let m = vkds();
    let input = excitation(1.0, 0.1);
    let mut o = SimOptions::new(Method::Exponential, Dynamics::Nonlinear, 1.0, 1e-2);
    o.max_steps = 10;
    let err = simulate(&m, &input, &o).unwrap_err().to_string();
    assert!(err.contains("max_steps = 10"), "{err}");
}

fn adaptive(
    model: &Model,
    input: &InputSignal,
    rtol: f64,
    t_end: f64,
    sample_dt: f64,
) -> Trajectory {
    let mut o = SimOptions::new(Method::Exponential, Dynamics::Nonlinear, t_end, sample_dt);
    o.rtol = rtol;
    simulate(model, input, &o).unwrap()
}

#[test]
fn error_control_tightens_with_rtol_and_stays_within_it() {
    // Without a step the method picks its own from the error estimate: a tighter rtol takes
    // more steps and lands closer to the fine RK4 roll, and the error stays below rtol.
    let m = vkds();
    let input = excitation(1.0, 0.1);
    let rk4 = run(&m, &input, Method::Rk4, 2.5e-5, 1.0);
    let mut last_steps = 0;
    for rtol in [1e-4, 1e-6, 1e-8] {
        let e = adaptive(&m, &input, rtol, 1.0, 1e-2);
        let err = error(&e, &rk4, 2);
        assert!(
            err < rtol,
            "rtol {rtol:e}: roll error {err:e} ({:?})",
            e.stats
        );
        assert!(e.stats.steps > last_steps, "rtol {rtol:e}: {:?}", e.stats);
        last_steps = e.stats.steps;
    }
}

#[test]
fn the_error_estimate_is_the_difference_to_the_second_order_method() {
    // Against the second-order method built by hand from the step's stages and φ-functions.
    let m = vkds();
    let sys = Nonlinear::new(&m, false);
    let lin = Linearization::new(&sys, &m);
    let (n, rows) = (lin.n, lin.rows.clone());
    let (full, _) = phi_functions(&lin.a, 0.02, 3).unwrap();
    let mut y = [0.0; BUF];
    y[m.hydraulic_offset()] = 3e5;
    y[crate::model::BETA] = 0.02;
    let (u0, rate) = ([0.0, 0.01, 0.0, 0.0, 2e3], [0.0; N_INPUTS]);
    let (h, start) = (0.02, y);
    let mut st = Stepper::new(&sys, lin, 1e-3);
    let mut x = [0.0; BUF];
    st.step(h, &mut y, &u0, &rate, &mut x).unwrap();
    let mut estimate = [0.0; BUF];
    st.error_estimate(&mut estimate);
    // y₂ = e^{hA} y + h φ₁ B u₀ + h φ₁ N_a + h φ₂ (N_d − N_a) on the nonlinear rows.
    let [na, _, _, nd] = &st.stages;
    let lin = &st.lin;
    let mut largest = 0.0f64;
    for i in 0..n {
        let mut y2 = 0.0;
        for j in 0..n {
            y2 += full[0][(i, j)] * start[j];
        }
        for (k, &uk) in u0.iter().enumerate() {
            let bu: f64 = (0..n).map(|j| full[1][(i, j)] * lin.b[(j, k)]).sum();
            y2 += h * bu * uk;
        }
        for (k, &r) in rows.iter().enumerate() {
            y2 += h * full[1][(i, r)] * na[k] + h * full[2][(i, r)] * (nd[k] - na[k]);
        }
        // y4 − y2 cancels: rounding of the state's own size.
        let rounding = 1e-11 * (y[i].abs() + y2.abs() + start[i].abs());
        let want = y[i] - y2;
        assert!(
            (estimate[i] - want).abs() <= 1e-6 * want.abs() + rounding,
            "state {i}: estimate {:e}, y4 − y2 {want:e}",
            estimate[i]
        );
        largest = largest.max(want.abs() / (rounding + 1e-300));
    }
    assert!(
        largest > 1e3,
        "the stroked state has a remainder to estimate: {largest:e}"
    );
}

#[test]
fn error_control_from_rest_still_sees_a_late_pulse() {
    // The trap of error control from rest: zero input until 0.5 s, zero estimate, steps
    // growing — yet the pulse's samples end steps, so it is integrated, not stepped over.
    let times = vec![0.0, 0.5, 0.51, 0.52, 1.0];
    let mut v = vec![0.0; times.len() * N_INPUTS];
    v[2 * N_INPUTS + 4] = 5e3;
    let input = InputSignal::new(times, v).unwrap();
    let m = vkds();
    let reference = run(&m, &input, Method::Rk4, 1e-5, 1.0);
    let e = adaptive(&m, &input, 1e-6, 1.0, 0.25);
    let last = |t: &Trajectory| t.states[(t.t.len() - 1) * t.n_states + 2];
    let want = last(&reference);
    assert!(want.abs() > 1e-3, "the pulse rolls the body: {want:e}");
    let err = (last(&e) - want).abs() / want.abs();
    assert!(err < 1e-5, "{:e} vs {want:e} ({:?})", last(&e), e.stats);
    assert!(
        e.stats.dt_max >= 0.25,
        "steps grew on the quiet stretch: {:?}",
        e.stats
    );
}

#[test]
fn steps_are_rungs_of_the_sample_spacing() {
    let ladder = run::Ladder::new(1e-3, 0.05);
    assert_eq!(ladder.top, 0.032);
    assert_eq!(ladder.floor(0.01), 0.008);
    assert_eq!(ladder.floor(0.008), 0.008);
    assert_eq!(ladder.floor(1.0), 0.032);
    assert_eq!(ladder.floor(3e-4), 2.5e-4);
    assert_eq!(run::lattice_after(0.016, 0.008, 1e-12), 0.024);
    assert_eq!(run::lattice_after(0.0165, 0.008, 1e-12), 0.024);
    // Rungs near 1 ms that divide the sample spacing.
    assert_eq!(run::ladder_base(1e-2), 1e-3);
    assert_eq!(run::ladder_base(2.5e-3), 2.5e-3 / 3.0);
    assert_eq!(run::ladder_base(1e-4), 1e-4);
}
