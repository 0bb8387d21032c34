//! Criterion benches of the model kernels: one nonlinear RHS and one RK4 step of the VKDS.
use criterion::{criterion_group, criterion_main, Criterion};
use kds::integrate::rk4_step;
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
    c.bench_function("rk4_step_vkds", |b| {
        b.iter(|| rk4_step(&model, 0.0, 1e-4, black_box(&mut x), &|_| u))
    });
}

criterion_group!(benches, model_kernels);
criterion_main!(benches);
