//! Criterion benches of the model kernels: one nonlinear RHS of the VKDS (constants built per
//! call, and once), 100 RK4 steps of it through the product's integrator
//! (`integrate::simulate`), and the derived channels of a recorded second (all of them, and
//! the roll alone).
use criterion::{criterion_group, criterion_main, Criterion};
use kds::integrate::{simulate, Dynamics, Method, SimOptions};
use kds::signal::InputSignal;
use kds::{Model, Params, Suspension};
use std::hint::black_box;

fn model_kernels(c: &mut Criterion) {
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let mut x = model.equilibrium();
    x[2] = 0.01;
    x[7] = 0.02;
    let u = [0.0, 0.0, 0.0, 0.0, 3000.0];
    let mut dx = vec![0.0; x.len()];
    c.bench_function("rhs_vkds", |b| {
        b.iter(|| model.rhs(black_box(&x), black_box(&u), &mut dx))
    });
    // The constants (gas-law tables) built once, as an integrator and the binding do.
    let evaluator = model.evaluator();
    c.bench_function("rhs_vkds_evaluator", |b| {
        b.iter(|| evaluator.rhs(black_box(&x), black_box(&u), &mut dx))
    });
    let mut values = vec![0.0; 10];
    values[4] = 3000.0;
    values[9] = 3000.0;
    let input = InputSignal::new(vec![0.0, 1.0], values).expect("valid signal");
    let mut opts = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 0.01, 0.01);
    opts.dt = Some(1e-4);
    opts.x0 = Some(x.clone());
    c.bench_function("rk4_100_steps_vkds", |b| {
        b.iter(|| simulate(&model, black_box(&input), &opts).expect("runs"))
    });
    let mut second = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 1.0, 1e-3);
    second.dt = Some(1e-4);
    let run = simulate(&model, &input, &second).expect("runs");
    c.bench_function("channels_vkds_1001_samples", |b| {
        b.iter(|| {
            run.channels(black_box(&model), None)
                .expect("channels of the run")
        })
    });
    c.bench_function("channels_vkds_roll_1001_samples", |b| {
        b.iter(|| {
            run.channels(black_box(&model), Some(&["roll"]))
                .expect("the roll")
        })
    });
}

criterion_group!(benches, model_kernels);
criterion_main!(benches);
