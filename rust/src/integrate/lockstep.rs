//! Fixed-step RK4 on the nonlinear model for `W` runs in lockstep ([`Lanes`]): the product's
//! hot loop, for one run (`W = 1`) and for batches (`W = LANES`, one vector register group),
//! and [`simulate_many`], which groups a batch's jobs into such lanes.
//!
//! What the loop does not pay for, and how that stays safe:
//! - fixed-size state arrays of the model's own size (14 or 32): no run-time loop lengths, no
//!   bounds checks, no copies between slices;
//! - the health check (finite, chambers not emptied, pressures positive) runs every
//!   [`CHECK_EVERY`] steps, not every step. The state at the last passing check is kept; a run
//!   that fails a check is replayed alone from there, checking every step, so its error names
//!   the first failing step exactly as a per-step check would (the replay is bit-identical);
//! - the precharge watch is two comparisons per lane and step.
//!
//! Every lane runs the same IEEE operations as the run alone, so a run in a batch is
//! bit-identical to the run by itself. The loop is compiled twice, for the baseline and for
//! AVX2 (with the explicit AVX lanes of [`crate::lanes`] for batches), and
//! [`rk4_dispatched`] runs the one the processor can: the same bits either way.

use super::recorder::Recorder;
use super::system::Nonlinear;
use super::trajectory::{Stats, Trajectory};
use super::{
    checked_rk4_step, fixed_step_grid, integration_error, is_lockstep, prepare, simulate,
    trajectory_bytes, SimOptions, Span,
};
use crate::error::{KdsError, Result};
use crate::interrupt::CHECK_EVERY;
use crate::lanes::Lanes;
use crate::model::kernel::{Constants, N_KDS, N_VCS};
use crate::model::{Model, N_INPUTS, P_A1};
use crate::params::Suspension;
use crate::signal::{Cursor, InputSignal, SharedSignals};

/// Runs per batch group: four f64 fill one 256-bit register.
pub const LANES: usize = 4;

/// One run of a lockstep group.
pub(crate) struct Lane<'a> {
    pub model: &'a Model,
    pub input: &'a InputSignal,
    pub x0: &'a [f64],
}

/// The model's equations for the state size `N` (14: VCS, 32: VKDS).
trait Equations<const W: usize, const AVX: bool, const N: usize> {
    fn rhs(
        c: &Constants<W, AVX>,
        x: &[Lanes<W, AVX>; N],
        u: &[Lanes<W, AVX>; N_INPUTS],
        dx: &mut [Lanes<W, AVX>; N],
    );
}

struct Vcs;
struct Kds;

impl<const W: usize, const AVX: bool> Equations<W, AVX, N_VCS> for Vcs {
    #[inline(always)]
    fn rhs(
        c: &Constants<W, AVX>,
        x: &[Lanes<W, AVX>; N_VCS],
        u: &[Lanes<W, AVX>; N_INPUTS],
        dx: &mut [Lanes<W, AVX>; N_VCS],
    ) {
        c.rhs_vcs(x, u, dx)
    }
}

impl<const W: usize, const AVX: bool> Equations<W, AVX, N_KDS> for Kds {
    #[inline(always)]
    fn rhs(
        c: &Constants<W, AVX>,
        x: &[Lanes<W, AVX>; N_KDS],
        u: &[Lanes<W, AVX>; N_INPUTS],
        dx: &mut [Lanes<W, AVX>; N_KDS],
    ) {
        c.rhs_kds(x, u, dx)
    }
}

/// RK4 with step `dt` on `W` runs of one suspension sharing `span`: one result per run (an
/// interrupt ends them all). Inlined, so that a caller compiled for wider vectors
/// ([`rk4_dispatched`]'s AVX2 build) compiles the whole loop for them.
#[inline(always)]
pub(crate) fn rk4_lockstep<const W: usize, const AVX: bool>(
    lanes: [Lane<'_>; W],
    span: &Span,
    dt: f64,
) -> Result<[Result<Trajectory>; W]> {
    match lanes[0].model.suspension {
        Suspension::Conventional => run::<W, AVX, N_VCS, Vcs>(lanes, span, dt),
        Suspension::Kds => run::<W, AVX, N_KDS, Kds>(lanes, span, dt),
    }
}

/// Where a group's stepping reads its inputs: one interleaved table when the lanes' signals
/// share their sample times (the usual batch: one scenario or one road grid), else one cursor
/// per lane. A lone run keeps its cursor (a copy would buy it nothing).
enum GroupInputs<'a, const W: usize, const AVX: bool> {
    Shared(SharedSignals<'a, W, AVX>),
    PerLane([Cursor<'a>; W]),
}

impl<'a, const W: usize, const AVX: bool> GroupInputs<'a, W, AVX> {
    fn new(lanes: &[Lane<'a>; W]) -> Self {
        let signals: [&'a InputSignal; W] = std::array::from_fn(|l| lanes[l].input);
        match (W > 1).then(|| SharedSignals::new(signals)).flatten() {
            Some(shared) => GroupInputs::Shared(shared),
            None => GroupInputs::PerLane(signals.map(InputSignal::cursor)),
        }
    }

    #[inline(always)]
    fn at(&mut self, t: f64) -> [Lanes<W, AVX>; N_INPUTS] {
        match self {
            GroupInputs::Shared(shared) => shared.value(t),
            GroupInputs::PerLane(cursors) => inputs_at(cursors, t),
        }
    }
}

/// The inputs of every lane at `t` from their cursors (each seeks the segment holding `t`).
#[inline(always)]
fn inputs_at<const W: usize, const AVX: bool>(
    cursors: &mut [Cursor<'_>; W],
    t: f64,
) -> [Lanes<W, AVX>; N_INPUTS] {
    let mut u = [Lanes::ZERO; N_INPUTS];
    for (l, cursor) in cursors.iter_mut().enumerate() {
        cursor.seek(t);
        let v = cursor.value(t);
        for c in 0..N_INPUTS {
            u[c].0[l] = v[c];
        }
    }
    u
}

fn lane_state<const W: usize, const AVX: bool, const N: usize>(
    x: &[Lanes<W, AVX>; N],
    l: usize,
) -> [f64; N] {
    let mut state = [0.0; N];
    for i in 0..N {
        state[i] = x[i].0[l];
    }
    state
}

/// The stage derivatives and stage state of one RK4 step, kept across steps (every entry is
/// written before it is read, so they are never cleared).
struct Work<const W: usize, const AVX: bool, const N: usize> {
    k: [[Lanes<W, AVX>; N]; 4],
    stage: [Lanes<W, AVX>; N],
}

impl<const W: usize, const AVX: bool, const N: usize> Work<W, AVX, N> {
    fn new() -> Self {
        Work {
            k: [[Lanes::ZERO; N]; 4],
            stage: [Lanes::ZERO; N],
        }
    }
}

/// One RK4 step of all lanes from `x` at `t` (inputs `u0` at t, `uh` at t + dt/2, `u1` at
/// t + dt), in the arithmetic order of [`super::rk4`].
#[inline(always)]
fn step<const W: usize, const AVX: bool, const N: usize, E: Equations<W, AVX, N>>(
    c: &Constants<W, AVX>,
    x: &mut [Lanes<W, AVX>; N],
    inputs: [&[Lanes<W, AVX>; N_INPUTS]; 3],
    dt: f64,
    work: &mut Work<W, AVX, N>,
) {
    let [u0, uh, u1] = inputs;
    let (half, sixth) = (0.5 * dt, dt / 6.0);
    let [k1, k2, k3, k4] = &mut work.k;
    let stage = &mut work.stage;
    E::rhs(c, x, u0, k1);
    for i in 0..N {
        stage[i] = x[i] + half * k1[i];
    }
    E::rhs(c, stage, uh, k2);
    for i in 0..N {
        stage[i] = x[i] + half * k2[i];
    }
    E::rhs(c, stage, uh, k3);
    for i in 0..N {
        stage[i] = x[i] + dt * k3[i];
    }
    E::rhs(c, stage, u1, k4);
    for i in 0..N {
        x[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

#[inline(always)]
fn run<
    const W: usize,
    const AVX: bool,
    const N: usize,
    E: Equations<W, AVX, N> + Equations<1, false, N>,
>(
    lanes: [Lane<'_>; W],
    span: &Span,
    dt: f64,
) -> Result<[Result<Trajectory>; W]> {
    let (steps, stride) = fixed_step_grid(span.t_end, dt, span.sample_dt, span.max_steps)?;
    let models: [&Model; W] = std::array::from_fn(|l| lanes[l].model);
    let c = Constants::<W, AVX>::new(models);
    let suspension = models[0].suspension;
    let systems: [Nonlinear<'_>; W] = std::array::from_fn(|l| Nonlinear::new(models[l], false));
    let mut recorders: [Recorder; W] =
        std::array::from_fn(|l| Recorder::new(N, steps / stride + 2, false, models[l].params.P_p));
    let mut cursors: [Cursor<'_>; W] = std::array::from_fn(|l| lanes[l].input.cursor());
    let mut x: [Lanes<W, AVX>; N] =
        std::array::from_fn(|i| Lanes(std::array::from_fn(|l| lanes[l].x0[i])));
    for l in 0..W {
        recorders[l].record(&systems[l], 0.0, &lane_state(&x, l), &mut cursors[l]);
    }
    // Precharge watch: the accumulator pressures' index (VKDS) and each lane's precharge.
    let accumulator = (suspension == Suspension::Kds).then_some(2 * 11 + P_A1);
    let precharge: [f64; W] = std::array::from_fn(|l| models[l].params.P_p);
    let mut below_precharge = [[false; 2]; W];
    let mut failed: [Option<KdsError>; W] = std::array::from_fn(|_| None);
    let mut checkpoint = (0usize, x);
    // The recorders read the inputs through `cursors`; the steps through `inputs`.
    let mut inputs = GroupInputs::new(&lanes);
    let mut u0 = inputs.at(0.0);
    let mut work = Work::new();
    for step_index in 0..steps {
        if step_index % CHECK_EVERY == 0 {
            crate::interrupt::check()?;
            check_lanes::<W, AVX, N, E>(
                &c,
                &lanes,
                &mut x,
                &mut checkpoint,
                step_index,
                dt,
                &mut failed,
            );
        }
        let t = step_index as f64 * dt;
        let (tm, t1) = (t + 0.5 * dt, (step_index + 1) as f64 * dt);
        let uh = inputs.at(tm);
        // The step's own segment gives the input at its end (as rk4.rs: seek t1 after tm).
        let u1 = inputs.at(t1);
        step::<W, AVX, N, E>(&c, &mut x, [&u0, &uh, &u1], dt, &mut work);
        u0 = u1;
        if let Some(a) = accumulator {
            for l in 0..W {
                let below = [x[a].0[l] < precharge[l], x[a + 1].0[l] < precharge[l]];
                if (below[0] && !below_precharge[l][0]) || (below[1] && !below_precharge[l][1]) {
                    recorders[l].watch(&systems[l], t1, &lane_state(&x, l));
                    below_precharge[l][0] |= below[0];
                    below_precharge[l][1] |= below[1];
                }
            }
        }
        if (step_index + 1) % stride == 0 || step_index + 1 == steps {
            for l in 0..W {
                if failed[l].is_none() {
                    recorders[l].record(&systems[l], t1, &lane_state(&x, l), &mut cursors[l]);
                }
            }
        }
    }
    check_lanes::<W, AVX, N, E>(&c, &lanes, &mut x, &mut checkpoint, steps, dt, &mut failed);
    let mut failed_lanes = failed.into_iter();
    Ok(recorders.map(|recorder| {
        let mut traj = recorder.traj;
        match failed_lanes.next().flatten() {
            Some(error) => Err(error),
            None => {
                traj.stats = Stats {
                    steps,
                    rejected: 0,
                    rhs_evaluations: 4 * steps + traj.stats.rhs_evaluations,
                    dt_min: dt,
                    dt_max: dt,
                };
                Ok(traj)
            }
        }
    }))
}

/// The periodic health check at step `now`: each lane that fails it is replayed from the last
/// checkpoint to find the first failing step (its error), and is then parked at its
/// equilibrium so that its arithmetic stays tame while the others go on. The checkpoint
/// moves to `now`.
fn check_lanes<const W: usize, const AVX: bool, const N: usize, E: Equations<1, false, N>>(
    c: &Constants<W, AVX>,
    lanes: &[Lane<'_>; W],
    x: &mut [Lanes<W, AVX>; N],
    checkpoint: &mut (usize, [Lanes<W, AVX>; N]),
    now: usize,
    dt: f64,
    failed: &mut [Option<KdsError>; W],
) {
    let health = c.healthy(lanes[0].model.suspension, x);
    for l in 0..W {
        if health[l] || failed[l].is_some() {
            continue;
        }
        let (from, start) = (checkpoint.0, lane_state(&checkpoint.1, l));
        failed[l] = Some(replay::<N, E>(&lanes[l], start, from, now, dt));
        let equilibrium = lanes[l].model.equilibrium();
        for i in 0..N {
            x[i].0[l] = equilibrium[i];
        }
    }
    *checkpoint = (now, *x);
}

/// Step one lane alone from `x` at step `from` to `to`, checking every step, and return the
/// error of the first step whose state fails the check.
fn replay<const N: usize, E: Equations<1, false, N>>(
    lane: &Lane<'_>,
    x: [f64; N],
    from: usize,
    to: usize,
    dt: f64,
) -> KdsError {
    let model = lane.model;
    let c = Constants::<1>::new([model]);
    let sys = Nonlinear::new(model, false);
    let mut cursor = [lane.input.cursor()];
    let mut xl: [Lanes<1>; N] = std::array::from_fn(|i| Lanes([x[i]]));
    let mut u0 = inputs_at(&mut cursor, from as f64 * dt);
    let mut work = Work::new();
    for step_index in from..to {
        let t = step_index as f64 * dt;
        let (tm, t1) = (t + 0.5 * dt, (step_index + 1) as f64 * dt);
        let uh = inputs_at(&mut cursor, tm);
        let u1 = inputs_at(&mut cursor, t1);
        step::<1, false, N, E>(&c, &mut xl, [&u0, &uh, &u1], dt, &mut work);
        u0 = u1;
        if !c.healthy(model.suspension, &xl)[0] {
            let state = lane_state(&xl, 0);
            return integration_error(t1, dt, super::system::System::diagnose(&sys, &state));
        }
    }
    // The replay is deterministic and reproduces the failure; should it not, say where the
    // check saw it.
    integration_error(
        to as f64 * dt,
        dt,
        "the state left the model's domain (seen at a periodic check)",
    )
}

// ---- batches ----------------------------------------------------------------------------------

/// Run many independent simulations in parallel, in a rayon pool of `threads` threads of its
/// own (None: `RAYON_NUM_THREADS` or every core); one result per job, in order.
///
/// Nonlinear RK4 runs without the power balance that share a suspension, a step and a span are
/// stepped [`LANES`] at a time in lockstep (vector instructions; AVX2 where the processor has
/// it): each result is bit-identical to the run alone.
pub fn simulate_many(
    jobs: &[(Model, InputSignal, SimOptions)],
    threads: Option<usize>,
) -> Result<Vec<Result<Trajectory>>> {
    use rayon::prelude::*;
    // Every trajectory of the batch is held at once: the limit bounds their sum.
    let total: f64 = jobs
        .iter()
        .map(|(model, _, opts)| trajectory_bytes(model, opts))
        .sum();
    crate::limits::reserve("batch trajectories", total, 1)?;
    let groups = lockstep_groups(jobs);
    let done: Vec<Vec<(usize, Result<Trajectory>)>> = crate::parallel::in_pool(threads, || {
        groups
            .par_iter()
            .map(|group| {
                // Groups not yet started when Ctrl-C came do not start.
                if let Err(e) = crate::interrupt::check() {
                    return group.iter().map(|&j| (j, Err(e.clone()))).collect();
                }
                run_group(jobs, group)
            })
            .collect()
    })?;
    let mut results: Vec<Option<Result<Trajectory>>> = (0..jobs.len()).map(|_| None).collect();
    for (j, result) in done.into_iter().flatten() {
        results[j] = Some(result);
    }
    Ok(results
        .into_iter()
        .map(|r| r.unwrap_or(Err(KdsError::Interrupted)))
        .collect())
}

/// The jobs in groups: up to [`LANES`] lockstep runs with equal suspension, step and span, and
/// every other job alone. Groups keep the jobs' order within them.
pub(super) fn lockstep_groups(jobs: &[(Model, InputSignal, SimOptions)]) -> Vec<Vec<usize>> {
    type Key = (bool, u64, u64, u64, usize);
    let mut open: Vec<(Key, Vec<usize>)> = Vec::new();
    let mut groups = Vec::new();
    for (j, (model, _, opts)) in jobs.iter().enumerate() {
        let Some(dt) = opts.dt.filter(|_| is_lockstep(opts)) else {
            groups.push(vec![j]);
            continue;
        };
        let key = (
            model.is_kds(),
            dt.to_bits(),
            opts.t_end.to_bits(),
            opts.sample_dt.to_bits(),
            opts.max_steps,
        );
        match open.iter_mut().position(|(k, _)| *k == key) {
            Some(i) => {
                open[i].1.push(j);
                if open[i].1.len() == LANES {
                    groups.push(open.swap_remove(i).1);
                }
            }
            None => open.push((key, vec![j])),
        }
    }
    groups.extend(open.into_iter().map(|(_, g)| g));
    groups
}

/// The results of one group of [`lockstep_groups`]: a lone job runs by itself; a lockstep
/// group checks each job as `simulate` does, then steps the ones that pass together, padding
/// the lanes with copies of the first (their results dropped).
fn run_group(
    jobs: &[(Model, InputSignal, SimOptions)],
    group: &[usize],
) -> Vec<(usize, Result<Trajectory>)> {
    if let [j] = group {
        let (model, input, opts) = &jobs[*j];
        return vec![(*j, simulate(model, input, opts))];
    }
    let mut out = Vec::with_capacity(group.len());
    let mut ready = Vec::with_capacity(LANES);
    for &j in group {
        let (model, input, opts) = &jobs[j];
        match prepare(model, input, opts).and_then(|(x0, span)| {
            let (dt, limit) = checked_rk4_step(model, opts)?;
            Ok((x0, span, dt, limit))
        }) {
            Ok(prepared) => ready.push((j, prepared)),
            Err(e) => out.push((j, Err(e))),
        }
    }
    let Some((_, (_, span, dt, _))) = ready.first() else {
        return out;
    };
    // The lanes share the span (the grouping key); each watches its own model's precharge.
    let (span, dt) = (*span, *dt);
    let lane = |k: usize| {
        let (j, (x0, _, _, _)) = &ready[k.min(ready.len() - 1)];
        let (model, input, _) = &jobs[*j];
        Lane {
            model,
            input,
            x0: x0.as_slice(),
        }
    };
    let lanes: [Lane<'_>; LANES] = std::array::from_fn(lane);
    match rk4_dispatched(lanes, &span, dt) {
        Ok(results) => {
            for ((j, (_, _, _, limit)), result) in ready.iter().zip(results) {
                out.push((
                    *j,
                    result.map(|mut traj| {
                        traj.stability = Some(*limit);
                        traj
                    }),
                ));
            }
        }
        Err(e) => out.extend(ready.iter().map(|(j, _)| (*j, Err(e.clone())))),
    }
    out
}

/// [`rk4_lockstep`] on `W` runs, compiled for AVX2 where the processor has it (with the
/// explicit AVX lanes for a batch of [`LANES`]), else portable. The same IEEE operations either
/// way (no fused multiply–add: Rust never contracts, and FMA is not enabled), so the results do
/// not depend on which; the AVX2 build is what makes the hot loop fast: the compiler packs a
/// run's four stations into one register (a run alone 226 → 205 ns a step).
pub(crate) fn rk4_dispatched<const W: usize>(
    lanes: [Lane<'_>; W],
    span: &Span,
    dt: f64,
) -> Result<[Result<Trajectory>; W]> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            return unsafe { rk4_avx2(lanes, span, dt) };
        }
    }
    rk4_lockstep::<W, false>(lanes, span, dt)
}

/// The only place `Lanes<_, true>` is computed with (the contract in [`crate::lanes`]): reached
/// from [`rk4_dispatched`] after its AVX2 check.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rk4_avx2<const W: usize>(
    lanes: [Lane<'_>; W],
    span: &Span,
    dt: f64,
) -> Result<[Result<Trajectory>; W]> {
    rk4_lockstep::<W, true>(lanes, span, dt)
}
