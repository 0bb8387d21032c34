//! Tests that prove the model of MODEL.md §1–3: structure of M, C, K; the linearization against
//! finite differences of the nonlinear right-hand side; the energy identity; conservation when
//! lossless; symmetry; validation.

use kds::model::{Model, MAX_STATES};
use kds::{KdsError, Params, Suspension};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn vkds(params: Params) -> Model {
    Model::new(Suspension::Kds, params).expect("valid parameters")
}

/// A characteristic size of each state, for finite-difference steps and random states.
fn state_scale(model: &Model) -> Vec<f64> {
    let nq = model.n_q();
    let mut s = vec![0.0; model.n_states()];
    for j in 0..nq {
        s[j] = 0.01; // m or rad
        s[nq + j] = 0.1; // m/s or rad/s
    }
    if model.is_kds() {
        let h = model.hydraulic_offset();
        for k in 0..6 {
            s[h + k] = 1e5; // Pa
        }
        for k in 6..10 {
            s[h + k] = 1e-5; // m^3/s
        }
    }
    s
}

/// Deterministic pseudo-random numbers in [-1, 1] (SplitMix64), so failures reproduce.
fn noise(seed: u64, n: usize) -> Vec<f64> {
    let mut z = seed;
    (0..n)
        .map(|_| {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^= x >> 31;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn random_state(model: &Model, seed: u64, amplitude: f64) -> Vec<f64> {
    let eq = model.equilibrium();
    let s = state_scale(model);
    let r = noise(seed, eq.len());
    (0..eq.len())
        .map(|i| eq[i] + amplitude * s[i] * r[i])
        .collect()
}

fn assert_symmetric_psd(name: &str, m: &DMatrix<f64>) {
    let scale = m.amax();
    assert!(
        (m - m.transpose()).amax() <= 1e-12 * scale,
        "{name} is not symmetric"
    );
    let eig = m.clone().symmetric_eigen().eigenvalues;
    assert!(
        eig.min() >= -1e-10 * scale,
        "{name} has a negative eigenvalue {}",
        eig.min()
    );
}

#[test]
fn mass_damping_stiffness_are_symmetric_and_semidefinite() {
    for suspension in [Suspension::Conventional, Suspension::Kds] {
        let model = Model::new(suspension, Params::paper()).unwrap();
        let (m, c, k) = (
            model.mass_matrix(),
            model.damping_matrix(),
            model.stiffness_matrix(),
        );
        assert!(m.diagonal().min() > 0.0);
        assert_symmetric_psd("C", &c);
        assert_symmetric_psd("K", &k);
        // K is positive definite: every coordinate is held by a spring, tyre or bar.
        assert!(k.clone().symmetric_eigen().eigenvalues.min() > 0.0);
        // G and S are power-conjugate: the hydraulic work on the bars is the fluid's.
        let (g, s) = (model.pressure_force_matrix(), model.volume_rate_matrix());
        assert!((g.transpose() + s).amax() < 1e-18);
    }
}

fn finite_difference_jacobian(
    model: &Model,
    x0: &[f64],
    u0: &[f64; 5],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = x0.len();
    let s = state_scale(model);
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 5);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-4 * s[j];
        let (mut xp, mut xm) = (x0.to_vec(), x0.to_vec());
        xp[j] += h;
        xm[j] -= h;
        model.rhs(&xp, u0, &mut fp);
        model.rhs(&xm, u0, &mut fm);
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    for k in 0..5 {
        let h = if k < 4 { 1e-6 } else { 1.0 };
        let (mut up, mut um) = (*u0, *u0);
        up[k] += h;
        um[k] -= h;
        model.rhs(x0, &up, &mut fp);
        model.rhs(x0, &um, &mut fm);
        for i in 0..n {
            b[(i, k)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    (a, b)
}

fn assert_close_columns(name: &str, analytic: &DMatrix<f64>, numeric: &DMatrix<f64>, rtol: f64) {
    for i in 0..analytic.nrows() {
        let scale = analytic.row(i).amax().max(numeric.row(i).amax());
        for j in 0..analytic.ncols() {
            let (x, y) = (analytic[(i, j)], numeric[(i, j)]);
            assert!(
                (x - y).abs() <= rtol * scale + 1e-300,
                "{name}[{i},{j}]: analytic {x:e} vs finite difference {y:e}"
            );
        }
    }
}

#[test]
fn linearization_equals_finite_differences_of_the_nonlinear_rhs() {
    for suspension in [Suspension::Conventional, Suspension::Kds] {
        let model = Model::new(suspension, Params::paper()).unwrap();
        let (a, b) = model.linearize();
        let (a_fd, b_fd) = finite_difference_jacobian(&model, &model.equilibrium(), &[0.0; 5]);
        assert_close_columns("A", &a, &a_fd, 1e-7);
        assert_close_columns("B", &b, &b_fd, 1e-7);
    }
}

#[test]
fn power_balance_is_the_time_derivative_of_the_stored_energy() {
    for suspension in [Suspension::Conventional, Suspension::Kds] {
        let mut params = Params::paper();
        params.K_v = 5e12;
        params.H = 1e10; // make leakage matter
        let model = Model::new(suspension, params).unwrap();
        for seed in 0..5 {
            let x = random_state(&model, seed, 3.0);
            let u = [0.01, -0.02, 0.005, 0.0, 1500.0];
            let mut f = vec![0.0; x.len()];
            model.rhs(&x, &u, &mut f);
            // dE/dt along the flow with u frozen, by a central difference in time.
            let h = 1e-7;
            let shifted = |sign: f64| -> f64 {
                let y: Vec<f64> = x
                    .iter()
                    .zip(&f)
                    .map(|(xi, fi)| xi + sign * h * fi)
                    .collect();
                model.energy(&y, &u).total()
            };
            let de_dt = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
            let p = model.power_balance(&x, &u, &[0.0; 5]);
            let predicted = p.input - p.dissipation - p.compressibility_flux;
            let scale = p.input.abs() + p.dissipation.abs() + 1.0;
            assert!(
                (de_dt - predicted).abs() < 1e-6 * scale,
                "{suspension:?} seed {seed}: dE/dt {de_dt:e} vs balance {predicted:e}"
            );
        }
    }
}

#[test]
fn road_input_power_matches_the_tyre_energy_rate() {
    let model = vkds(Params::paper());
    let x = random_state(&model, 11, 1.0);
    let (u, u_rate) = ([0.01, 0.02, -0.01, 0.0, 0.0], [0.3, -0.2, 0.1, 0.4, 0.0]);
    // Only the road moves: dE/dt = ∂E/∂u · u̇ is the input power of the road.
    let h = 1e-7;
    let e_at = |sign: f64| {
        let v: Vec<f64> = (0..5).map(|k| u[k] + sign * h * u_rate[k]).collect();
        model.energy(&x, &v).total()
    };
    let de = (e_at(1.0) - e_at(-1.0)) / (2.0 * h);
    let p = model.power_balance(&x, &u, &u_rate);
    let roll_power = u[4] * x[model.n_q() + 2];
    assert!((de - (p.input - roll_power)).abs() < 1e-6 * de.abs().max(1.0));
}

/// RK4 of the state augmented with W = ∫ compressibility flux, so that both are integrated to
/// the same (fourth) order. Returns the relative drift of E + W.
fn lossless_drift(dt: f64, t_end: f64) -> (f64, f64) {
    let mut params = Params::paper();
    params.c_sf = 0.0;
    params.c_sr = 0.0;
    params.R_v = 0.0;
    params.mu = 0.0;
    params.K_v = 0.0;
    params.H = 1e30;
    let model = vkds(params);
    let n = model.n_states();
    let mut x = model.equilibrium();
    let nq = model.n_q();
    x[nq + 2] = 0.3; // roll rate, rad/s
    x[nq] = 0.2; // bounce rate, m/s
    x[nq + 7] = 2.0; // a half-bar spinning: excites the hydraulics
    let u = [0.0; 5];
    let e0 = model.energy(&x, &u).total();
    let mut w = 0.0;
    let deriv = |y: &[f64], dy: &mut [f64]| -> f64 {
        model.rhs(y, &u, dy);
        model.power_balance(y, &u, &[0.0; 5]).compressibility_flux
    };
    let steps = (t_end / dt).round() as usize;
    let mut flux_total = 0.0f64;
    for _ in 0..steps {
        let mut k = [[0.0; MAX_STATES]; 4];
        let mut kw = [0.0; 4];
        let mut stage = x.clone();
        for s in 0..4 {
            let c = [0.0, 0.5, 0.5, 1.0][s];
            if s > 0 {
                for i in 0..n {
                    stage[i] = x[i] + c * dt * k[s - 1][i];
                }
            }
            kw[s] = deriv(&stage, &mut k[s][..n]);
        }
        for i in 0..n {
            x[i] += dt / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        }
        let dw = dt / 6.0 * (kw[0] + 2.0 * kw[1] + 2.0 * kw[2] + kw[3]);
        w += dw;
        flux_total += dw.abs();
    }
    let e1 = model.energy(&x, &u).total();
    ((e1 + w - e0).abs() / e0, flux_total / e0)
}

#[test]
fn lossless_vkds_conserves_energy_to_integrator_accuracy() {
    let (coarse, flux) = lossless_drift(2e-5, 0.1);
    let (fine, _) = lossless_drift(1e-5, 0.1);
    eprintln!("relative drift {coarse:e} (dt 2e-5), {fine:e} (dt 1e-5); flux {flux:e}");
    assert!(fine < 1e-7, "relative energy drift {fine:e}");
    // Fourth order: halving dt divides the drift by about 16 (while it is above round-off).
    assert!(
        coarse / fine > 8.0,
        "drift ratio {} on halving dt",
        coarse / fine
    );
    // The modelling price (compression energy carried into incompressible lines) is small.
    assert!(
        flux < 1e-2,
        "compressibility flux {flux:e} of the initial energy"
    );
}

#[test]
fn symmetric_bounce_input_produces_no_roll() {
    use kds::integrate::{simulate, Dynamics, Method, SimOptions};
    use kds::signal::InputSignal;
    // The product's RK4 path, sampled every step; the bump sampled on the half-step grid the
    // stages see.
    let (dt, t_end) = (1e-4f64, 0.2f64);
    let n = (t_end / (0.5 * dt)).round() as usize + 1;
    let mut values = vec![0.0; n * 5];
    for k in 0..n {
        let t = k as f64 * 0.5 * dt;
        let z = if t < 0.05 {
            0.03 * (1.0 - (2.0 * std::f64::consts::PI * t / 0.05).cos())
        } else {
            0.0
        };
        values[k * 5..k * 5 + 4].copy_from_slice(&[z, z, 0.5 * z, 0.5 * z]);
    }
    let input = InputSignal::uniform(0.0, 0.5 * dt, values).unwrap();
    for suspension in [Suspension::Conventional, Suspension::Kds] {
        let model = Model::new(suspension, Params::paper()).unwrap();
        let mut o = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, t_end, dt);
        o.dt = Some(dt);
        let run = simulate(&model, &input, &o).unwrap();
        let ns = run.n_states;
        let mut max_pitch = 0.0f64;
        for k in 0..run.t.len() {
            assert_eq!(run.states[k * ns + 2], 0.0, "roll appeared at sample {k}");
            max_pitch = max_pitch.max(run.states[k * ns + 1].abs());
        }
        assert!(max_pitch > 1e-4, "the input should pitch the body");
    }
}

#[test]
fn bad_parameters_are_rejected_by_name() {
    let cases: Vec<(&str, f64, &str)> = vec![
        ("m_s", -1.0, "m_s"),
        ("I_bar", 0.0, "I_bar"),
        ("E", f64::NAN, "E"),
        ("k_t", f64::INFINITY, "k_t"),
        ("P_0", 10e5, "P_0"),
        ("d", 0.06, "d"),
        ("n", 0.9, "n"),
        ("l_p", 0.0, "l_p"),
    ];
    for (name, value, culprit) in cases {
        let mut p = Params::paper();
        p.set(name, value).unwrap();
        match Model::new(Suspension::Kds, p) {
            Err(KdsError::InvalidParameter { name: got, .. }) => assert_eq!(got, culprit),
            other => panic!("{name} = {value}: expected InvalidParameter, got {other:?}"),
        }
    }
    assert!(Params::paper().set("I_xx", 1.0).is_err());
    // P_0 = P_p is allowed (MODEL.md §3).
    let mut p = Params::paper();
    p.P_0 = p.P_p;
    assert!(Model::new(Suspension::Kds, p).is_ok());
    // The VCS does not read the hydraulic parameters: unset is fine there.
    let mut p = Params::paper();
    p.E = f64::NAN;
    assert!(Model::new(Suspension::Conventional, p.clone()).is_ok());
    assert!(Model::new(Suspension::Kds, p).is_err());
}

#[test]
fn invalid_states_are_named() {
    let model = vkds(Params::paper());
    let mut x = model.equilibrium();
    x[model.hydraulic_offset() + 4] = -1.0;
    let err = model.check_state(&x).unwrap_err();
    assert!(err.to_string().contains("P_a1"), "{err}");
    let mut x = model.equilibrium();
    x[7] = 1.0; // beta_A = 1 rad: stroke 6 cm empties the top front chamber
    let err = model.check_state(&x).unwrap_err();
    assert!(err.to_string().contains("front cylinder"), "{err}");
    assert!(model.check_state(&x[..10]).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// For any plausible vehicle (each parameter scaled by 0.5–2), K stays symmetric positive
    /// definite and the linearization still matches the nonlinear RHS.
    #[test]
    fn structure_holds_for_perturbed_vehicles(scales in proptest::collection::vec(0.5f64..2.0, 39)) {
        let mut p = Params::paper();
        for (spec, s) in kds::params::PARAMETERS.iter().zip(&scales) {
            let v = p.get(spec.name).unwrap() * s;
            p.set(spec.name, v).unwrap();
        }
        p.d = 0.6 * p.D; // keep d < D
        p.P_0 = p.P_p * (1.0 + scales[0]); // keep P_0 >= P_p
        p.n = 1.0 + 0.6 * (scales[1] - 0.5) / 1.5;
        let model = vkds(p);
        let k = model.stiffness_matrix();
        prop_assert!((&k - k.transpose()).amax() <= 1e-12 * k.amax());
        prop_assert!(k.symmetric_eigen().eigenvalues.min() > 0.0);
        let (a, _) = model.linearize();
        let (a_fd, _) = finite_difference_jacobian(&model, &model.equilibrium(), &[0.0; 5]);
        for i in 0..a.nrows() {
            let scale = a.row(i).amax();
            for j in 0..a.ncols() {
                prop_assert!((a[(i, j)] - a_fd[(i, j)]).abs() <= 1e-6 * scale);
            }
        }
    }
}
