//! Criterion benches of the ride kernels: one Monte-Carlo seed (10 s, Wk, VKDS, class C,
//! 90 km/h), the spectral RMS, one exact step and the FFT road synthesis of one seed.
use criterion::{criterion_group, criterion_main, Criterion};
use kds::ride::{
    monte_carlo_mean_square, spectral_rms, wheel_inputs_fft, ModalStepper, MonteCarlo, RideSystem,
    RoadInput, Stepper, Weighting, DEFAULT_PANELS,
};
use kds::road::{SpatialPsd, BAND};
use kds::{Model, Params, Suspension};
use std::hint::black_box;

fn ride_kernels(c: &mut Criterion) {
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let sys = RideSystem::new(&model, None).expect("CG point is valid");
    let road = RoadInput {
        psd: SpatialPsd::iso('C').expect("class C exists"),
        band: BAND,
        speed: 25.0,
        coherence: None,
    };
    let opts = MonteCarlo {
        dt: 0.002,
        duration: 10.0,
        warmup: 2.0,
    };
    let stepper = Stepper::new(&sys, Weighting::Wk, opts.dt).expect("discretization works");
    let modal = ModalStepper::new(&stepper);
    c.bench_function("mc_seed_vkds_wk_10s", |b| {
        b.iter(|| {
            monte_carlo_mean_square(&stepper, modal.as_ref(), &sys, &road, &opts, black_box(7))
        })
    });
    c.bench_function("spectral_rms_vkds_wk", |b| {
        b.iter(|| spectral_rms(&sys, black_box(&road), Weighting::Wk, DEFAULT_PANELS))
    });
    let x = vec![1e-3; stepper.n_states()];
    let mut out = vec![0.0; stepper.n_states()];
    let uu = [0.01, 0.02, 0.0, -0.01, 0.01, 0.02, 0.01, -0.01];
    c.bench_function("exact_step_vkds_wk", |b| {
        b.iter(|| stepper.step(black_box(&x), black_box(&uu), &mut out))
    });
    c.bench_function("fft_road_one_seed", |b| {
        b.iter(|| wheel_inputs_fft(&sys, &road, 0.002, 6001, black_box(3)))
    });
}

criterion_group!(benches, ride_kernels);
criterion_main!(benches);
