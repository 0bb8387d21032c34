//! Criterion benches of the modal kernels: one log|det(sI − Â(s))| (reduced 15×15 stack LU),
//! the same with Jacobi's derivative, the search's 48 × 48 landscape, the dense alternatives it
//! replaces (faer and nalgebra LU of the 32×32 sI − A), and the complete certified root search
//! of the VKDS.
use criterion::{criterion_group, criterion_main, Criterion};
use kds::modal::{det_search, eig_modes, landscape, Landscape, Lines, ModalSystem, SearchOptions};
use kds::{Model, Params, Suspension};
use num_complex::Complex64;
use std::hint::black_box;

fn modal_kernels(c: &mut Criterion) {
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let s = Complex64::new(-3.0, 40.0);
    let lumped = ModalSystem::new(&model, Lines::Lumped);
    let distributed = ModalSystem::new(&model, Lines::Distributed);
    c.bench_function("log_abs_det_vkds_lumped", |b| {
        b.iter(|| lumped.log_abs_det(black_box(s)))
    });
    c.bench_function("log_abs_det_vkds_distributed", |b| {
        b.iter(|| distributed.log_abs_det(black_box(s)))
    });
    c.bench_function("eval_with_jacobi_derivative", |b| {
        b.iter(|| lumped.eval(black_box(s)))
    });
    let (a, _) = model.linearize();
    let n = a.nrows();
    c.bench_function("faer_lu_det_32x32", |b| {
        b.iter(|| {
            let t = faer::Mat::<Complex64>::from_fn(n, n, |i, j| {
                let d = if i == j {
                    black_box(s)
                } else {
                    Complex64::new(0.0, 0.0)
                };
                d - a[(i, j)]
            });
            t.partial_piv_lu();
        })
    });
    c.bench_function("nalgebra_lu_det_32x32", |b| {
        b.iter(|| {
            let t = nalgebra::DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                let d = if i == j {
                    black_box(s)
                } else {
                    Complex64::new(0.0, 0.0)
                };
                d - a[(i, j)]
            });
            t.lu().determinant()
        })
    });
    c.bench_function("eig_modes_vkds", |b| {
        b.iter(|| eig_modes(black_box(&model)))
    });
    let r = landscape::radius(30.0);
    c.bench_function("landscape_vkds_48x48", |b| {
        b.iter(|| Landscape::of(|z| lumped.log_abs_det(z), black_box(r), 48))
    });
    let opts = SearchOptions::default();
    c.bench_function("certified_search_vkds_0_30hz", |b| {
        b.iter(|| det_search(black_box(&model), Lines::Lumped, &opts))
    });
}

criterion_group!(benches, modal_kernels);
criterion_main!(benches);
