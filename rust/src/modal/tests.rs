//! Tests of the modal core: the reduced determinant against a dense LU of the 32×32 matrix,
//! Jacobi's derivative against finite differences, det roots against eigenvalues, the pole
//! function, distributed → lumped lines, Â(s), the landscape and bad input.

use super::*;
use crate::error::KdsError;
use crate::model::Model;
use crate::params::{Params, Suspension};
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

fn vkds() -> Model {
    Model::new(Suspension::Kds, Params::paper()).expect("paper preset")
}
fn vcs() -> Model {
    Model::new(Suspension::Conventional, Params::paper()).expect("paper preset")
}

/// log|det(sI − A₃₂)| by a dense LU of the full matrix, the independent reference.
fn log_det_full(model: &Model, s: C64) -> f64 {
    let (a, _) = model.linearize();
    let n = a.nrows();
    let mut m = nalgebra::DMatrix::<C64>::from_fn(n, n, |i, j| C64::new(-a[(i, j)], 0.0));
    for i in 0..n {
        m[(i, i)] += s;
    }
    m.lu().determinant().norm().ln()
}

#[test]
fn reduced_determinant_matches_the_full_one_times_the_pole_factor() {
    for model in [vkds(), vcs()] {
        let sys = ModalSystem::new(&model, Lines::Lumped);
        for s in [
            C64::new(-3.0, 40.0),
            C64::new(1.0, 5.0),
            C64::new(-50.0, 300.0),
        ] {
            let mut expect = log_det_full(&model, s);
            if model.is_kds() {
                for p in lumped_poles(&model) {
                    expect -= (s - p).norm().ln();
                }
            }
            let got = sys.log_abs_det(s);
            assert!(
                (got - expect).abs() < 1e-8 * expect.abs().max(1.0),
                "{got} vs {expect}"
            );
        }
    }
}

#[test]
fn jacobi_derivative_matches_finite_differences() {
    for lines in [Lines::Lumped, Lines::Distributed] {
        let sys = ModalSystem::new(&vkds(), lines);
        let s = C64::new(-2.0, 30.0);
        let h = 1e-4;
        let e = sys.eval(s);
        // d/ds log det: real part from log|det|, along the real direction (Cauchy–Riemann).
        let fd = (sys.log_abs_det(s + h) - sys.log_abs_det(s - h)) / (2.0 * h);
        assert!(
            (e.dlog.re - fd).abs() < 1e-5 * fd.abs().max(1.0),
            "{} vs {fd}",
            e.dlog.re
        );
        let fd_im = (sys.log_abs_det(s + C64::new(0.0, h)) - sys.log_abs_det(s - C64::new(0.0, h)))
            / (2.0 * h);
        assert!((-e.dlog.im - fd_im).abs() < 1e-5 * fd_im.abs().max(1.0));
    }
}

#[test]
fn det_roots_equal_eigenvalues_and_are_certified() {
    for model in [vkds(), vcs()] {
        let res = det_search(&model, Lines::Lumped, &SearchOptions::default()).expect("certified");
        let (eig, _) = eigen(&model).expect("eig");
        let want: Vec<C64> = eig
            .into_iter()
            .filter(|l| l.norm() <= 2.0 * PI * 30.0)
            .collect();
        assert_eq!(res.roots.len(), want.len());
        for r in &res.roots {
            let best = want
                .iter()
                .map(|l| (l - r).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(best <= 1e-8 * r.norm().max(1.0), "root {r} off by {best}");
        }
    }
}

#[test]
fn lumped_pole_function_vanishes_at_the_closed_form_poles() {
    let model = vkds();
    let sys = ModalSystem::new(&model, Lines::Lumped);
    let scale = sys.pole_function(C64::new(0.0, 0.0)).norm();
    for p in lumped_poles(&model) {
        assert!(sys.pole_function(p).norm() < 1e-9 * scale);
    }
}

#[test]
fn distributed_tends_to_lumped_for_short_lines() {
    let mut p = Params::paper();
    p.l_p = 0.01;
    let model = Model::new(Suspension::Kds, p).expect("valid");
    let lumped = ModalSystem::new(&model, Lines::Lumped);
    let dist = ModalSystem::new(&model, Lines::Distributed);
    for s in [C64::new(-3.0, 40.0), C64::new(-20.0, 120.0)] {
        let (a, b) = (lumped.log_abs_det(s), dist.log_abs_det(s));
        assert!((a - b).abs() < 1e-2, "{a} vs {b}");
    }
}

#[test]
fn bad_band_is_an_input_error() {
    let model = vcs();
    for (lo, hi) in [(0.0, 0.0), (-1.0, 5.0), (5.0, 2.0), (0.0, f64::NAN)] {
        let opts = SearchOptions {
            f_lo: lo,
            f_hi: hi,
            ..SearchOptions::default()
        };
        assert!(matches!(
            det_search(&model, Lines::Lumped, &opts),
            Err(KdsError::InvalidInput { .. })
        ));
    }
}

#[test]
fn without_eigenvalue_seeds_the_landscape_and_pole_seeds_still_certify() {
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset");
    let sys = ModalSystem::new(&model, Lines::Lumped);
    let opts = SearchOptions {
        grid: 16,
        ..SearchOptions::default()
    };
    let res = search(&sys, &model, &[], &opts).expect("certified");
    let (eig, _) = eigen(&model).expect("eig");
    let inside = eig.iter().filter(|l| l.norm() <= 2.0 * PI * 30.0).count();
    assert_eq!(res.roots.len(), inside);
}

#[test]
fn a_hat_has_the_reduced_determinant() {
    for model in [vkds(), vcs()] {
        for lines in Lines::ALL {
            let sys = ModalSystem::new(&model, lines);
            let s = C64::new(-3.0, 40.0);
            let a = a_hat(&model, lines, s);
            let n = a.nrows();
            assert_eq!(n, sys.dim() + model.n_q());
            let t = nalgebra::DMatrix::<C64>::from_fn(n, n, |i, j| {
                (if i == j { s } else { C64::new(0.0, 0.0) }) - a[(i, j)]
            });
            let dense = t.lu().determinant().norm().ln();
            let got = sys.log_abs_det(s);
            assert!(
                (got - dense).abs() < 1e-9 * dense.abs().max(1.0),
                "{got} vs {dense}"
            );
        }
    }
}

#[test]
fn parallel_landscape_equals_the_serial_one() {
    let model = vkds();
    let sys = ModalSystem::new(&model, Lines::Lumped);
    let n = 12;
    let par = crate::parallel::in_pool(Some(2), || Landscape::log_abs_det(&sys, 30.0, n))
        .expect("pool")
        .expect("valid");
    let ser = Landscape::of(|s| sys.log_abs_det(s), landscape::radius(30.0), n);
    assert_eq!(par.values, ser.values);
    let (re, im) = par.axes();
    assert_eq!(re[0], -par.radius);
    assert!((re[n - 1] - 0.05 * par.radius).abs() < 1e-15 * par.radius);
    assert!((im[0], im[n - 1]) == (0.0, par.radius));
    for (f_hi, n) in [
        (0.0, 10),
        (f64::NAN, 10),
        (30.0, 1),
        (30.0, landscape::MAX_GRID + 1),
    ] {
        assert!(matches!(
            Landscape::log_abs_det(&sys, f_hi, n),
            Err(KdsError::InvalidInput { .. })
        ));
    }
}

#[test]
fn names_round_trip_and_shape_dofs_are_the_models_coordinates() {
    for l in Lines::ALL {
        assert_eq!(Lines::parse(l.name()).expect("known"), l);
    }
    assert!(Lines::parse("wavy").is_err());
    for (label, name) in ModeLabel::ALL.iter().zip(ModeLabel::NAMES) {
        assert_eq!(label.name(), name);
        assert_eq!(ModeLabel::parse(name).expect("known"), *label);
    }
    assert!(ModeLabel::parse("wobble").is_err());
    let names = vkds().state_names();
    assert_eq!(&names[..7], &SHAPE_DOFS.map(String::from));
}

#[test]
fn with_eigenvalue_keeps_shape_and_label() {
    let modes = eig_modes(&vkds()).expect("eig");
    let m = modes.iter().find(|m| m.is_oscillatory()).expect("a pair");
    let z = m.eigenvalue * 1.01;
    let moved = m.with_eigenvalue(z);
    assert_eq!((moved.shape, moved.label), (m.shape, m.label));
    assert_eq!(moved.frequency_hz, z.norm() / (2.0 * PI));
    assert_eq!(moved.damping_ratio, -z.re / z.norm());
    // The zero root: a finite damping ratio, as a decaying real root's.
    assert_eq!(
        Mode::new(C64::new(0.0, 0.0), m.shape, m.label, m.energy).damping_ratio,
        1.0
    );
}

#[test]
fn too_small_a_grid_is_an_input_error() {
    let opts = SearchOptions {
        grid: MIN_GRID - 1,
        ..SearchOptions::default()
    };
    assert!(matches!(
        det_search(&vcs(), Lines::Lumped, &opts),
        Err(KdsError::InvalidInput { .. })
    ));
}

/// The det roots are the eigenvalues of A, matched one to one (a double root twice).
fn assert_roots_are_eigenvalues(model: &Model) {
    let res = det_search(model, Lines::Lumped, &SearchOptions::default()).expect("certified");
    let (lo, hi) = res.radii;
    let (eig, _) = eigen(model).expect("eig");
    let mut want: Vec<C64> = eig
        .into_iter()
        .filter(|l| l.norm() >= lo && l.norm() <= hi)
        .collect();
    assert_eq!(res.roots.len(), want.len());
    assert_eq!(res.winding + res.poles, res.roots.len() as i64);
    for r in &res.roots {
        let (k, best) = want
            .iter()
            .map(|l| (l - r).norm())
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("an eigenvalue left");
        assert!(best <= 1e-6 * r.norm().max(1.0), "root {r} off by {best}");
        want.remove(k);
    }
}

#[test]
fn lossless_lines_and_zero_springs_certify() {
    let mut lossless = Params::paper();
    lossless.R_v = 0.0;
    lossless.mu = 0.0;
    // σ stays positive (it was √(k_t R) = 0, and every evaluation infinite); the root at
    // s = 0 sits on a pole of Y.
    let model = Model::new(Suspension::Kds, lossless).expect("valid");
    assert!(ModalSystem::new(&model, Lines::Lumped)
        .eval_entire(C64::new(-1.0, 2.0))
        .log_abs
        .is_finite());
    assert_roots_are_eigenvalues(&model);
    let mut free = Params::paper();
    free.k_sf = 0.0;
    free.k_sr = 0.0;
    for suspension in [Suspension::Kds, Suspension::Conventional] {
        let model = Model::new(suspension, free.clone()).expect("valid");
        assert_roots_are_eigenvalues(&model);
    }
    // The VCS's free bounce and pitch: a double root at 0, two modes there.
    let model = Model::new(Suspension::Conventional, free).expect("valid");
    let res = det_search(&model, Lines::Lumped, &SearchOptions::default()).expect("certified");
    assert_eq!(res.roots.iter().filter(|r| r.norm() == 0.0).count(), 2);
    assert_eq!(
        res.modes
            .iter()
            .filter(|m| m.eigenvalue.norm() == 0.0)
            .count(),
        2
    );
}

/// Points over the landscape of 0–30 Hz and out to the hydraulic modes, both half-planes
/// (not s = 0: the exact root of fluid-volume conservation, where log|det| is −∞ and both
/// evaluations return rounding).
fn spread_points() -> Vec<C64> {
    let mut points = Vec::new();
    for re in [-180.0, -40.0, -3.0, -0.2, 0.0, 2.0, 9.0] {
        for im in [0.0, 0.3, 7.0, 45.0, 120.0, 188.0, 1.07e4] {
            if re != 0.0 || im != 0.0 {
                points.push(C64::new(re, im));
            }
        }
    }
    points
}

#[test]
fn pole_zero_log_det_equals_the_lu_for_lumped_lines() {
    let mut lossless = Params::paper();
    lossless.R_v = 0.0;
    lossless.mu = 0.0;
    let lossless = Model::new(Suspension::Kds, lossless).expect("valid");
    for model in [vkds(), vcs(), lossless] {
        let lu = ModalSystem::new(&model, Lines::Lumped);
        let factored = lu.clone().with_pole_zero(&model);
        assert!(factored.uses_pole_zero() && !lu.uses_pole_zero());
        for s in spread_points() {
            let (want, got) = (lu.log_abs_det(s), factored.log_abs_det(s));
            assert!(
                (got - want).abs() <= 1e-10 * want.abs().max(1.0),
                "{s}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn pole_zero_is_not_used_for_distributed_lines_and_agrees_at_a_double_root() {
    let model = vkds();
    let dist = ModalSystem::new(&model, Lines::Distributed).with_pole_zero(&model);
    assert!(!dist.uses_pole_zero());
    // Zero springs: a double root at 0 (two eigenvectors, so not defective).
    let mut free = Params::paper();
    free.k_sf = 0.0;
    free.k_sr = 0.0;
    for suspension in [Suspension::Kds, Suspension::Conventional] {
        let model = Model::new(suspension, free.clone()).expect("valid");
        let lu = ModalSystem::new(&model, Lines::Lumped);
        let factored = lu.clone().with_pole_zero(&model);
        for s in spread_points() {
            let (want, got) = (lu.log_abs_det(s), factored.log_abs_det(s));
            assert!((got - want).abs() <= 1e-10 * want.abs().max(1.0), "{s}");
        }
    }
}

#[test]
fn pole_zero_log_det_is_infinite_at_a_pole_and_minus_infinite_at_a_zero() {
    let model = vkds();
    let sys = ModalSystem::new(&model, Lines::Lumped).with_pole_zero(&model);
    for p in lumped_poles(&model) {
        assert_eq!(sys.log_abs_det(p), f64::INFINITY);
    }
    let (a, _) = model.linearize();
    let eig = crate::linear::Eigen::new(&a).expect("eig");
    let zero = eig.values.iter().find(|l| l.norm() > 1.0).expect("a root");
    assert_eq!(sys.log_abs_det(*zero), f64::NEG_INFINITY);
}
