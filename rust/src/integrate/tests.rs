//! Tests of `integrate` (the entry point, the lockstep loop and its batches).

use super::lockstep::{lockstep_groups, rk4_lockstep, Lane, LANES};
use super::*;
use crate::model::{BETA as BETA_A, N_INPUTS};
use crate::params::{Params, Suspension};

fn vkds() -> Model {
    Model::new(Suspension::Kds, Params::paper()).unwrap()
}

/// A roll-moment pulse and a left-wheel road ramp, sampled every 1 ms (breakpoints on
/// every grid used below).
fn excitation(t_end: f64, scale: f64) -> InputSignal {
    let dt = 1e-3;
    let n = (t_end / dt).round() as usize + 1;
    let mut v = vec![0.0; n * N_INPUTS];
    for k in 0..n {
        let t = k as f64 * dt;
        let s = (std::f64::consts::PI * t / t_end).sin();
        v[k * N_INPUTS] = scale * 0.01 * s * s;
        v[k * N_INPUTS + 2] = scale * 0.005 * s;
        v[k * N_INPUTS + 4] = scale * 3000.0 * s;
    }
    InputSignal::uniform(0.0, dt, v).unwrap()
}

fn run(model: &Model, input: &InputSignal, method: Method, dyn_: Dynamics, dt: f64) -> Trajectory {
    let mut o = SimOptions::new(method, dyn_, 0.2, 1e-3);
    o.dt = Some(dt);
    simulate(model, input, &o).unwrap()
}

fn max_diff_of(a: &Trajectory, b: &Trajectory, i: usize) -> f64 {
    (0..a.t.len())
        .map(|k| (a.states[k * a.n_states + i] - b.states[k * b.n_states + i]).abs())
        .fold(0.0, f64::max)
}

/// Roll angle (state 2): a displacement with a clear scale.
fn max_diff(a: &Trajectory, b: &Trajectory) -> f64 {
    max_diff_of(a, b, 2)
}

#[test]
fn dt_over_the_limit_is_refused() {
    let m = vkds();
    let input = excitation(0.2, 1.0);
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.2, 1e-3);
    o.dt = Some(5e-4);
    let err = simulate(&m, &input, &o).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, KdsError::Integration { .. }));
    assert!(
        text.contains("exceeds the RK4 stability limit 2.6"),
        "{text}"
    );
    assert!(text.contains("kHz"), "{text}");
}

#[test]
fn rk4_converges_with_order_four_to_the_exact_discretization() {
    let m = vkds();
    let input = excitation(0.2, 1.0);
    // Start from a kick of the front half-bars so the fast hydraulic modes, where RK4
    // errs most, are excited; compare the front top-chamber pressure.
    let mut x0 = m.equilibrium();
    x0[11 + BETA_A] = 1.0;
    let go = |method, dt| {
        let mut o = SimOptions::new(method, Dynamics::Linear, 0.05, 1e-3);
        o.dt = Some(dt);
        o.x0 = Some(x0.clone());
        simulate(&m, &input, &o).unwrap()
    };
    let exact = go(Method::Exact, 1e-3);
    let err = |dt| max_diff_of(&go(Method::Rk4, dt), &exact, 22);
    let (e1, e2, e3) = (err(2.5e-5), err(1.25e-5), err(6.25e-6));
    let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
    assert!(
        p1 > 3.6 && p2 > 3.6,
        "orders {p1} {p2} (errors {e1:e} {e2:e} {e3:e})"
    );
}

#[test]
fn adaptive_meets_its_tolerance() {
    let m = vkds();
    let input = excitation(0.2, 1.0);
    let exact = run(&m, &input, Method::Exact, Dynamics::Linear, 1e-3);
    let scale = (0..exact.t.len())
        .map(|k| exact.states[k * 32 + 2].abs())
        .fold(0.0, f64::max);
    for rtol in [1e-5, 1e-8] {
        let mut o = SimOptions::new(Method::Adaptive, Dynamics::Linear, 0.2, 1e-3);
        o.rtol = rtol;
        let ad = simulate(&m, &input, &o).unwrap();
        let err = max_diff(&ad, &exact);
        assert!(
            err < 20.0 * rtol * scale,
            "rtol {rtol}: error {err:e}, roll scale {scale:e}"
        );
    }
}

#[test]
fn non_finite_input_is_refused() {
    let mut v = vec![0.0; 10];
    v[4] = f64::INFINITY;
    assert!(InputSignal::new(vec![0.0, 1.0], v).is_err());
}

#[test]
fn an_emptied_chamber_is_reported_with_time_and_cause() {
    let m = vkds();
    let mut x0 = m.equilibrium();
    // Front stroke 50 mm of the 51 mm that empty the top chamber, and driving on.
    x0[BETA_A] = 0.05 / (2.0 * m.params.l_2);
    x0[BETA_A + 1] = -x0[BETA_A];
    x0[11 + BETA_A] = 200.0;
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.1, 1e-3);
    o.dt = Some(1e-5);
    o.x0 = Some(x0);
    let err = simulate(&m, &InputSignal::zero(0.0, 1.0).unwrap(), &o).unwrap_err();
    match err {
        KdsError::Integration { t, reason, .. } => {
            assert!(t > 0.0 && t < 0.1);
            assert!(
                reason.contains("empties a chamber") || reason.contains("pressure"),
                "{reason}"
            );
        }
        other => panic!("{other}"),
    }
}

#[test]
fn accumulator_below_precharge_is_warned() {
    let mut p = Params::paper();
    p.P_0 = p.P_p;
    let m = Model::new(Suspension::Kds, p).unwrap();
    let input = excitation(0.2, 1.0);
    let t = run(&m, &input, Method::Rk4, Dynamics::Nonlinear, 1e-4);
    assert!(!t.warnings.is_empty());
    assert!(
        t.warnings[0].message.contains("precharge"),
        "{:?}",
        t.warnings
    );
    // At 40 bar the same run stays above it.
    let t = run(&vkds(), &input, Method::Rk4, Dynamics::Nonlinear, 1e-4);
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
}

#[test]
fn energy_balance_closes_along_a_run() {
    let m = vkds();
    let input = excitation(0.2, 1.0);
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.2, 1e-3);
    o.dt = Some(1e-4);
    o.track_energy = true;
    let t = simulate(&m, &input, &o).unwrap();
    let e = t.energy.unwrap();
    let residual = *e.residual().last().unwrap();
    let scale = e.work_input.iter().map(|w| w.abs()).fold(0.0, f64::max);
    assert!(
        residual.abs() < 1e-6 * scale,
        "residual {residual:e} J of {scale:e} J"
    );
}

#[test]
fn a_batch_gives_the_same_runs_on_one_and_two_threads() {
    let input = excitation(0.2, 1.0);
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.2, 1e-3);
    o.dt = Some(1e-4);
    let conventional = Model::new(Suspension::Conventional, Params::paper()).unwrap();
    let jobs = vec![
        (vkds(), input.clone(), o.clone()),
        (conventional, input.clone(), o.clone()),
        (vkds(), input, o),
    ];
    let one = simulate_many(&jobs, Some(1)).unwrap();
    let two = simulate_many(&jobs, Some(2)).unwrap();
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(a.as_ref().unwrap(), b.as_ref().unwrap());
    }
    assert!(simulate_many(&jobs, Some(0)).is_err());
}

fn design(p_0: f64, k_h_f: f64) -> Model {
    let mut p = Params::paper();
    p.set("P_0", p_0).unwrap();
    p.set("K_h_f", k_h_f).unwrap();
    Model::new(Suspension::Kds, p).unwrap()
}

#[test]
fn lockstep_batches_are_bit_identical_to_the_runs_alone() {
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.3, 1e-3);
    o.dt = Some(1e-4);
    let mut energy = o.clone();
    energy.track_energy = true;
    let conventional = Model::new(Suspension::Conventional, Params::paper()).unwrap();
    // Six VKDS designs (a group of four and one of two, padded), two VCS runs, and a run
    // with the power balance (not lockstep), interleaved.
    let mut jobs = Vec::new();
    for k in 0..6 {
        let model = design(25e5 + 1e5 * k as f64, 15e3 + 1e3 * k as f64);
        jobs.push((model, excitation(0.3, 1.0 + 0.1 * k as f64), o.clone()));
        if k % 3 == 0 {
            jobs.push((conventional.clone(), excitation(0.3, 0.5), o.clone()));
        }
    }
    jobs.push((vkds(), excitation(0.3, 1.0), energy));
    let groups = lockstep_groups(&jobs);
    assert!(groups.iter().any(|g| g.len() == LANES), "{groups:?}");
    for threads in [1, 2] {
        let batch = simulate_many(&jobs, Some(threads)).unwrap();
        for ((model, input, opts), together) in jobs.iter().zip(&batch) {
            let alone = simulate(model, input, opts).unwrap();
            assert_eq!(together.as_ref().unwrap(), &alone);
        }
    }
}

#[test]
fn the_portable_lanes_give_the_bits_of_the_avx_ones() {
    // A processor without AVX2 steps on the portable lanes, compiled for the baseline
    // (`rk4_dispatched`'s fallback): the same results as the AVX2 build and the explicit AVX
    // lanes this machine takes, for batches and for a run alone.
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.3, 1e-3);
    o.dt = Some(1e-4);
    let models: Vec<Model> = (0..LANES)
        .map(|k| design(25e5 + 2e5 * k as f64, 15e3 + 2e3 * k as f64))
        .collect();
    let inputs: Vec<InputSignal> = (0..LANES)
        .map(|k| excitation(0.3, 1.0 + 0.2 * k as f64))
        .collect();
    let prepared: Vec<(Vec<f64>, Span)> = (0..LANES)
        .map(|k| prepare(&models[k], &inputs[k], &o).unwrap())
        .collect();
    let lanes = std::array::from_fn(|k| Lane {
        model: &models[k],
        input: &inputs[k],
        x0: prepared[k].0.as_slice(),
    });
    let portable = rk4_lockstep::<LANES, false>(lanes, &prepared[0].1, 1e-4).unwrap();
    let jobs: Vec<_> = (0..LANES)
        .map(|k| (models[k].clone(), inputs[k].clone(), o.clone()))
        .collect();
    let batch = simulate_many(&jobs, Some(1)).unwrap();
    for (portable, batch) in portable.iter().zip(&batch) {
        let (portable, batch) = (portable.as_ref().unwrap(), batch.as_ref().unwrap());
        assert_eq!(portable.t, batch.t);
        assert_eq!(portable.states, batch.states);
    }
    let lane = Lane {
        model: &models[1],
        input: &inputs[1],
        x0: prepared[1].0.as_slice(),
    };
    let [portable_alone] = rk4_lockstep::<1, false>([lane], &prepared[1].1, 1e-4).unwrap();
    let alone = simulate(&models[1], &inputs[1], &o).unwrap();
    assert_eq!(portable_alone.unwrap().states, alone.states);
}

#[test]
fn lanes_with_their_own_sample_times_are_bit_identical_too() {
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.3, 1e-3);
    o.dt = Some(1e-4);
    // A signal on a 2 ms grid (the others' is 1 ms).
    let coarse = |scale: f64| {
        let n = 151;
        let mut v = vec![0.0; n * N_INPUTS];
        for k in 0..n {
            v[k * N_INPUTS + 1] = scale * 1e-4 * k as f64;
            v[k * N_INPUTS + 4] = scale * 40.0 * k as f64;
        }
        InputSignal::uniform(0.0, 2e-3, v).unwrap()
    };
    // Group 1: the lanes' grids differ (each keeps its cursor). Group 2: all on the coarse
    // grid (one shared table).
    let mut jobs = Vec::new();
    for k in 0..4 {
        let model = design(26e5 + 1e5 * k as f64, 16e3);
        let input = if k == 2 {
            coarse(1.0)
        } else {
            excitation(0.3, 1.0 + 0.2 * k as f64)
        };
        jobs.push((model, input, o.clone()));
    }
    for k in 0..4 {
        jobs.push((
            design(30e5, 14e3 + 1e3 * k as f64),
            coarse(1.0 + 0.5 * k as f64),
            o.clone(),
        ));
    }
    assert_eq!(
        lockstep_groups(&jobs),
        vec![vec![0, 1, 2, 3], vec![4, 5, 6, 7]]
    );
    let batch = simulate_many(&jobs, Some(1)).unwrap();
    for ((model, input, opts), together) in jobs.iter().zip(&batch) {
        let alone = simulate(model, input, opts).unwrap();
        assert_eq!(together.as_ref().unwrap(), &alone);
    }
}

#[test]
fn a_failing_lane_gets_the_error_of_a_per_step_check_and_spares_the_others() {
    // A roll moment far beyond any manoeuvre strokes a cylinder until a chamber empties.
    let mut v = vec![0.0; 2 * N_INPUTS];
    v[4] = 2e6;
    v[N_INPUTS + 4] = 2e6;
    let violent = InputSignal::new(vec![0.0, 1.0], v).unwrap();
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 1.0, 1e-3);
    o.dt = Some(1e-4);
    let alone = simulate(&vkds(), &violent, &o).unwrap_err();
    let KdsError::Integration { t, .. } = &alone else {
        panic!("{alone:?}");
    };
    assert!(*t > 0.0 && *t < 1.0, "{alone}");
    // The generic RK4 (with the power balance) checks every step: the same first failure.
    let mut checked = o.clone();
    checked.track_energy = true;
    assert_eq!(simulate(&vkds(), &violent, &checked).unwrap_err(), alone);
    let calm = excitation(1.0, 1.0);
    let jobs = vec![
        (vkds(), calm.clone(), o.clone()),
        (vkds(), violent, o.clone()),
        (design(28e5, 16e3), calm.clone(), o.clone()),
    ];
    let batch = simulate_many(&jobs, Some(1)).unwrap();
    assert_eq!(batch[1].as_ref().unwrap_err(), &alone);
    for k in [0, 2] {
        let (model, input, opts) = &jobs[k];
        assert_eq!(
            batch[k].as_ref().unwrap(),
            &simulate(model, input, opts).unwrap()
        );
    }
}

#[test]
fn the_default_step_is_the_largest_safe_divisor_of_the_sample_step() {
    assert_eq!(default_dt(&vkds(), DEFAULT_SAMPLE_DT).unwrap(), 1e-4);
    let err = default_dt(&vkds(), 1.234_567e-7).unwrap_err();
    assert!(err.to_string().contains("give dt"), "{err}");
}

#[test]
fn a_huge_run_is_refused_with_its_true_size_before_allocating() {
    let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 1e300, 1e-3);
    o.dt = Some(1e-4);
    match simulate(&vkds(), &InputSignal::zero(0.0, 1.0).unwrap(), &o) {
        Err(KdsError::TooLarge { what, bytes, .. }) => {
            assert_eq!(what, "trajectory samples");
            // t, 32 states, 5 inputs, 5 rates and the adaptive method's sample time.
            assert!(bytes >= 1e303 * 8.0 * 44.0, "{bytes:e}");
        }
        other => panic!("{other:?}"),
    }
    // The step count is the float one, not a saturated usize.
    let err = fixed_step_grid(1e300, 1e-4, 1e-3, 1000)
        .unwrap_err()
        .to_string();
    assert!(err.contains("1.0000e304 steps needed"), "{err}");
}

#[test]
fn options_are_checked_by_name() {
    let mut o = SimOptions::new(Method::Exact, Dynamics::Nonlinear, 1.0, 1e-3);
    assert!(o
        .validate()
        .unwrap_err()
        .to_string()
        .contains("dynamics='linear'"));
    o.method = Method::Rk4;
    o.rtol = -1.0;
    assert!(o.validate().unwrap_err().to_string().starts_with("rtol"));
    o.rtol = 1e-6;
    o.sample_dt = 0.0;
    assert!(o
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("sample_dt"));
}
