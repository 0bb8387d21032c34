//! The spectral ride RMS, timed by stage without a harness (and small enough for callgrind):
//! VKDS at the CG, class C, 90 km/h, Wk, the default 256 panels × 8 nodes.
//!
//! `cargo bench --bench spectral [-- REPEATS]` prints min and median µs of each stage and of
//! the whole `spectral_rms` (`-- REPEATS --only`: the whole call alone, for `perf record`);
//! `valgrind --tool=callgrind target/release/deps/spectral-* 1` counts one call's instructions
//! (with the model's construction and linearization).
use kds::linear::Eigen;
use kds::ride::{spectral_rms, FrequencyResponse, RideSystem, Weighting, DEFAULT_PANELS};
use kds::road::{Road, SpatialPsd, BAND};
use kds::{Model, Params, Suspension};
use std::hint::black_box;
use std::time::Instant;

/// Min and median µs of `repeats` calls of `f`.
fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, f64) {
    let mut t: Vec<f64> = (0..repeats)
        .map(|_| {
            let start = Instant::now();
            black_box(f());
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn main() {
    let repeats: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200);
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let road = Road::new(SpatialPsd::iso('C').expect("class C"), BAND, 25.0, None).expect("road");
    let sys = RideSystem::new(&model, None).expect("CG point is valid");
    let rms = spectral_rms(&sys, &road, Weighting::Wk, DEFAULT_PANELS).expect("rms");
    if std::env::args().any(|a| a == "--only") {
        // Only the whole call, for a profiler.
        let (min, median) = time(repeats, || {
            spectral_rms(&sys, &road, Weighting::Wk, DEFAULT_PANELS)
        });
        println!("spectral_rms min {min:.1} µs, median {median:.1} µs");
        return;
    }
    if repeats <= 1 {
        // One call for callgrind.
        println!("rms {rms:.15}");
        return;
    }
    let n = sys.a.nrows();
    let ab = faer::Mat::<f64>::from_fn(n, n, |i, j| sys.a[(i, j)]);
    // The eigen-decomposition alone (faer, no balancing): the floor under `Eigen::new`.
    let evd = time(repeats, || {
        faer::linalg::solvers::Eigen::new_from_real(ab.as_ref()).map(|_| ())
    });
    println!(
        "{:48} min {:8.1} µs, median {:8.1} µs",
        "faer eigen-decomposition of A", evd.0, evd.1
    );
    let balancing = time(repeats, || kds::linear::balance(&sys.a));
    println!(
        "{:48} min {:8.1} µs, median {:8.1} µs",
        "balance", balancing.0, balancing.1
    );
    let stages: [(&str, (f64, f64)); 5] = [
        (
            "RideSystem::new (linearize)",
            time(repeats, || RideSystem::new(&model, None)),
        ),
        ("Eigen::new of A", time(repeats, || Eigen::new(&sys.a))),
        (
            "FrequencyResponse::new (eig, residues, checks)",
            time(repeats, || FrequencyResponse::new(&sys)),
        ),
        (
            "FrequencyResponse::by_solve (Hessenberg)",
            time(repeats, || FrequencyResponse::by_solve(&sys)),
        ),
        (
            "spectral_rms (all of it)",
            time(repeats, || {
                spectral_rms(&sys, &road, Weighting::Wk, DEFAULT_PANELS)
            }),
        ),
    ];
    for (name, (min, median)) in stages {
        println!("{name:48} min {min:8.1} µs, median {median:8.1} µs");
    }
    println!("rms {rms:.15}");
}
