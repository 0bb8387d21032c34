//! Criterion benches of the ride kernels the product runs: one Monte-Carlo seed (10 s, Wk,
//! VKDS, class C, 90 km/h), the spectral RMS, the 6000 exact steps of one seed in the form the
//! Monte Carlo uses (modal when accepted) and the FFT road synthesis of one seed.
use criterion::{criterion_group, criterion_main, Criterion};
use kds::ride::{
    monte_carlo_mean_square, spectral_rms, wheel_inputs_fft, MonteCarlo, RideStepper, RideSystem,
    Weighting, DEFAULT_PANELS,
};
use kds::road::{Road, SpatialPsd, BAND};
use kds::{Model, Params, Suspension};
use std::hint::black_box;

fn ride_kernels(c: &mut Criterion) {
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let sys = RideSystem::new(&model, None).expect("CG point is valid");
    let psd = SpatialPsd::iso('C').expect("class C exists");
    let road = Road::new(psd, BAND, 25.0, None).expect("road is valid");
    let opts = MonteCarlo::default();
    let stepper = RideStepper::new(&sys, Weighting::Wk, opts.dt).expect("discretization works");
    let fft = opts.fft_plan();
    c.bench_function("mc_seed_vkds_wk_10s", |b| {
        b.iter(|| monte_carlo_mean_square(&stepper, &sys, &road, &opts, &fft, black_box(7)))
    });
    c.bench_function("spectral_rms_vkds_wk", |b| {
        b.iter(|| spectral_rms(&sys, black_box(&road), Weighting::Wk, DEFAULT_PANELS))
    });
    // The stepping of one seed alone (its 6000 steps on fixed wheel inputs).
    let z = wheel_inputs_fft(&sys, &road, opts.dt, &fft, 3).expect("road");
    c.bench_function("stepping_one_seed_6000_steps", |b| {
        b.iter(|| stepper.mean_square(black_box(&z), 1000, 5000))
    });
    c.bench_function("fft_road_one_seed", |b| {
        b.iter(|| wheel_inputs_fft(&sys, &road, opts.dt, &fft, black_box(3)))
    });
}

criterion_group!(benches, ride_kernels);
criterion_main!(benches);
