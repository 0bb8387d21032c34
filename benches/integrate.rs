//! Criterion benches of the integrators on the paper VKDS: 1 s of the fishhook's roll-moment
//! ramp with RK4 (dt = 1e-4 s, 10 000 steps), Dormand–Prince, and the exact linear run;
//! and the spectral RK4 stability limit.
use criterion::{criterion_group, criterion_main, Criterion};
use kds::integrate::{rk4_stability_limit, simulate, Dynamics, Method, SimOptions};
use kds::signal::InputSignal;
use kds::{Model, Params, Suspension};
use std::hint::black_box;

fn fishhook_moment() -> InputSignal {
    // m_s h a_y with a_y = 0.5 g ramped in 0.3 s from t = 0.1 s, then held.
    let m_x = 1558.0 * 0.5 * 0.5 * 9.80665;
    let times = vec![0.0, 0.1, 0.4, 1.0];
    let mut values = vec![0.0; 20];
    values[14] = m_x;
    values[19] = m_x;
    InputSignal::new(times, values).expect("valid signal")
}

fn integrators(c: &mut Criterion) {
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let input = fishhook_moment();
    let mut rk4 = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 1.0, 1e-3);
    rk4.dt = Some(1e-4);
    c.bench_function("rk4_nonlinear_vkds_1s_dt1e-4", |b| {
        b.iter(|| simulate(&model, black_box(&input), &rk4).expect("runs"))
    });
    let adaptive = SimOptions::new(Method::Adaptive, Dynamics::Nonlinear, 1.0, 1e-3);
    c.bench_function("dopri5_nonlinear_vkds_1s_rtol1e-6", |b| {
        b.iter(|| simulate(&model, black_box(&input), &adaptive).expect("runs"))
    });
    let mut exact = SimOptions::new(Method::Exact, Dynamics::Linear, 1.0, 1e-3);
    exact.dt = Some(1e-3);
    c.bench_function("exact_linear_vkds_1s_dt1e-3", |b| {
        b.iter(|| simulate(&model, black_box(&input), &exact).expect("runs"))
    });
    let (a, _) = model.linearize();
    c.bench_function("rk4_stability_limit_vkds", |b| {
        b.iter(|| rk4_stability_limit(black_box(&a)).expect("eigenvalues"))
    });
}

criterion_group!(benches, integrators);
criterion_main!(benches);
