//! The RK4 hot path, timed without a harness (and small enough for callgrind): the paper's 8 s
//! fishhook on the nonlinear VKDS, RK4 dt = 1e-4 s (80 000 steps), samples every 1 ms.
//!
//! `cargo bench --bench hotpath [-- REPEATS]` prints min and median ns/step and the peak roll;
//! `-- batch` times 64 runs through `simulate_many` on 1 and 2 threads against the runs alone,
//! `-- batch-only` the batch on one thread without them (for `perf stat -e task-clock`);
//! `valgrind --tool=callgrind target/release/deps/hotpath-* 1` counts one run's instructions.
use kds::integrate::{simulate, Dynamics, Method, SimOptions};
use kds::signal::InputSignal;
use kds::{Model, Params, Suspension};
use std::time::Instant;

/// The fishhook of `kds.scenarios.fishhook()`: a_y through (1, 0), (1.3, A), (1.8, A),
/// (2.4, −A), (5.4, −A), (6.4, 0) with A = 0.5 g, as the roll moment m_s h a_y.
fn fishhook(model: &Model) -> InputSignal {
    let a = 0.5 * kds::model::GRAVITY;
    let breaks = [
        (0.0, 0.0),
        (1.0, 0.0),
        (1.3, a),
        (1.8, a),
        (2.4, -a),
        (5.4, -a),
        (6.4, 0.0),
        (8.0, 0.0),
    ];
    let times = breaks.iter().map(|b| b.0).collect();
    let mut values = vec![0.0; 5 * breaks.len()];
    for (k, b) in breaks.iter().enumerate() {
        values[5 * k + 4] = model.roll_moment(b.1);
    }
    InputSignal::new(times, values).expect("valid signal")
}

/// 64 fishhooks of VKDS designs (P_0, V_p, K_h_f varied) through `simulate_many`, against
/// the same runs one at a time: time per run and the largest difference.
fn batch(repeats: usize, threads: usize, count: usize, compare: bool) {
    let designs: Vec<Model> = (0..count)
        .map(|k| {
            let mut p = Params::paper();
            let f = k as f64 / 63.0;
            p.set("P_0", p.P_0 * (1.0 + 0.3 * f)).expect("P_0");
            p.set("V_p", p.V_p * (1.2 - 0.4 * f)).expect("V_p");
            p.set(
                "K_h_f",
                p.K_h_f * (0.8 + 0.4 * ((k * 7) % 64) as f64 / 63.0),
            )
            .expect("K_h_f");
            Model::new(Suspension::Kds, p).expect("valid design")
        })
        .collect();
    let mut opts = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 8.0, 1e-3);
    opts.dt = Some(1e-4);
    let jobs: Vec<_> = designs
        .iter()
        .map(|m| (m.clone(), fishhook(m), opts.clone()))
        .collect();
    let mut times = Vec::new();
    let mut results = Vec::new();
    for _ in 0..repeats {
        let start = Instant::now();
        results = kds::integrate::simulate_many(&jobs, Some(threads)).expect("batch");
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let mut worst = 0.0f64;
    for ((model, input, opts), result) in jobs.iter().zip(&results).filter(|_| compare) {
        let alone = simulate(model, input, opts).expect("runs");
        let together = result.as_ref().expect("runs");
        for (a, b) in alone.states.iter().zip(&together.states) {
            worst = worst.max((a - b).abs());
        }
    }
    println!(
        "{count} fishhooks, simulate_many, {threads} thread(s): min {:.3} s, median {:.3} s of \
         {repeats}; largest |batch − alone| over all states {worst:e}",
        times[0],
        times[repeats / 2]
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let repeats: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(20);
    if args.iter().any(|a| a == "batch") {
        for threads in [1, 2] {
            batch(repeats.min(5), threads, 64, true);
        }
        return;
    }
    if args.iter().any(|a| a == "batch-only") {
        // The batch alone on one thread (for `perf stat -e task-clock`: CPU time, not wall).
        batch(repeats.min(5), 1, 64, false);
        return;
    }
    if args.iter().any(|a| a == "batch4") {
        // Four runs, one lane group, one thread: small enough for callgrind.
        batch(1, 1, 4, true);
        return;
    }
    let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset is valid");
    let input = fishhook(&model);
    let mut opts = SimOptions::new(Method::Rk4, Dynamics::Nonlinear, 8.0, 1e-3);
    opts.dt = Some(1e-4);
    let mut times = Vec::with_capacity(repeats);
    let mut peak = 0.0f64;
    for _ in 0..repeats {
        let start = Instant::now();
        let traj = simulate(&model, &input, &opts).expect("runs");
        times.push(start.elapsed().as_secs_f64());
        let n = traj.n_states;
        peak = (0..traj.len())
            .map(|k| traj.states[k * n + 2].abs())
            .fold(0.0, f64::max);
    }
    times.sort_by(f64::total_cmp);
    let steps = 80_000.0;
    println!(
        "fishhook 8 s, RK4 dt 1e-4: min {:.1} ms ({:.0} ns/step), median {:.1} ms of {repeats}; \
         peak |roll| {:.15e} rad",
        times[0] * 1e3,
        times[0] / steps * 1e9,
        times[repeats / 2] * 1e3,
        peak
    );
}
