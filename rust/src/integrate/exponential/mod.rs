//! The exponential integrator ETDRK4 (Cox & Matthews, "Exponential time differencing for stiff
//! systems", J. Comput. Phys. 176, 2002) on the linearization about static equilibrium, for the
//! nonlinear model.
//!
//! With y = x − x_eq, ẏ = A y + B u(t) + N(y, u), N = f(x_eq + y, u) − A y − B u. The linear
//! part — where the stiffness is: the nearly undamped 1.7 kHz hydraulic and half-bar modes — is
//! integrated exactly through e^{hA} and the φ-functions ([`phi_functions`]); the input, linear
//! on each step because no step crosses one of its samples, exactly too (h φ₁ B u₀ + h² φ₂ B u̇);
//! only the remainder N goes through the four Runge–Kutta stages. N is small and slow (the
//! chamber stiffness E/V and the gas law drift with the stroke and the accumulator pressure), so
//! the step is set by the mechanical time scale, not by RK4's 2.6e-4 s stability limit.
//!
//! Only the rows where N is not zero enter the stage sums: the mechanical equations are linear
//! in the state (springs, dampers, tyres, bars, cylinder force linear in the pressures), so N
//! lives in the hydraulic block (and the work quadratures). Which rows these are is found by
//! evaluating N at a few states around equilibrium, so a model change that makes another row
//! nonlinear is picked up, not silently dropped.
//!
//! Steps are of a fixed length `h` ([`exponential_run`]) or chosen by a local error estimate
//! ([`exponential_adaptive_run`]), and end early at every sample of the input and at t_end;
//! output samples inside a step come from the method's dense output, each from the one before
//! it ([`DenseMatrices`]). The φ-functions of each distinct step length and sample spacing are
//! computed once and kept; matrix–vector products run in AVX2 registers where there are any.

use super::default_atol;
use super::system::{System, BUF};
use crate::error::Result;
use crate::linear::{phi_functions, PhiSet};
use crate::model::{Model, N_INPUTS};
use nalgebra::DMatrix;

mod run;
pub(crate) use run::{exponential_adaptive_run, exponential_run};

/// Distinct step lengths, and distinct offsets between consecutive output samples, whose
/// φ-functions are kept (a run with regular inputs needs two or three step lengths and one or
/// two offsets; an irregular series would otherwise grow the caches without bound).
const CACHE: usize = 16;
const DENSE_CACHE: usize = 64;

/// A column-major `rows × cols` matrix, for `out += M v` as axpy loops that vectorize.
#[derive(Clone)]
struct ColMajor {
    rows: usize,
    data: Vec<f64>,
}

impl ColMajor {
    /// The columns `cols` of `m`, times `scale`.
    fn columns(m: &DMatrix<f64>, cols: &[usize], scale: f64) -> Self {
        let rows = m.nrows();
        let mut data = Vec::with_capacity(rows * cols.len());
        for &j in cols {
            data.extend(m.column(j).iter().map(|v| scale * v));
        }
        ColMajor { rows, data }
    }

    fn all(m: &DMatrix<f64>, scale: f64) -> Self {
        let cols: Vec<usize> = (0..m.ncols()).collect();
        Self::columns(m, &cols, scale)
    }

    /// out[..rows] += M v (v has one entry per column), in AVX2 registers where the
    /// processor has them: the same IEEE operations in the same order either way (no fused
    /// multiply–add), so the result does not depend on the machine.
    #[inline(always)]
    fn mul_add(&self, v: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor supports AVX2 (checked just above).
                return unsafe { self.mul_add_avx2(v, out) };
            }
        }
        self.mul_add_any(v, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mul_add_avx2(&self, v: &[f64], out: &mut [f64]) {
        self.mul_add_any(v, out)
    }

    #[inline(always)]
    fn mul_add_any(&self, v: &[f64], out: &mut [f64]) {
        // The sizes that occur — the VCS and VKDS states (14, 32), each with the four work
        // quadratures (18, 36), and the VKDS's nonlinear rows (10, 14) — get the sum held in
        // registers across all columns; any other size the column-blocked loop.
        match self.rows {
            10 => self.mul_add_fixed::<10>(v, out),
            14 => self.mul_add_fixed::<14>(v, out),
            18 => self.mul_add_fixed::<18>(v, out),
            32 => self.mul_add_fixed::<32>(v, out),
            36 => self.mul_add_fixed::<36>(v, out),
            _ => self.mul_add_blocked(v, out),
        }
    }

    /// `mul_add` for `R` rows: out[i] + Σ_j M[i, j] v[j], summed column by column in
    /// registers (one load and store of `out` in all).
    #[inline(always)]
    fn mul_add_fixed<const R: usize>(&self, v: &[f64], out: &mut [f64]) {
        let Some(out) = out.first_chunk_mut::<R>() else {
            return self.mul_add_blocked(v, out);
        };
        let mut acc = *out;
        for (col, &vj) in self.data.chunks_exact(R).zip(v) {
            for i in 0..R {
                acc[i] += col[i] * vj;
            }
        }
        *out = acc;
    }

    #[inline(always)]
    fn mul_add_blocked(&self, v: &[f64], out: &mut [f64]) {
        let rows = self.rows;
        if rows == 0 {
            return;
        }
        let cols = self.data.len() / rows;
        let out = &mut out[..rows];
        let v = &v[..cols];
        // Four columns a pass (one load and store of `out` per four products); slices of
        // exactly `rows`, so the loops have no bounds checks and vectorize.
        let mut j = 0;
        while j + 4 <= cols {
            let c = &self.data[j * rows..][..4 * rows];
            let (c0, c1, c2, c3) = (
                &c[..rows],
                &c[rows..2 * rows],
                &c[2 * rows..3 * rows],
                &c[3 * rows..],
            );
            let (v0, v1, v2, v3) = (v[j], v[j + 1], v[j + 2], v[j + 3]);
            for i in 0..rows {
                out[i] += c0[i] * v0 + c1[i] * v1 + c2[i] * v2 + c3[i] * v3;
            }
            j += 4;
        }
        for (j, &vj) in v.iter().enumerate().skip(j) {
            let col = &self.data[j * rows..][..rows];
            for i in 0..rows {
                out[i] += col[i] * vj;
            }
        }
    }
}

/// The matrices of one step length h: e^{hA}, e^{hA/2}, the φ-weights of the stages on the
/// rows where N lives, and the exact input terms.
struct StepMatrices {
    h: f64,
    e_full: ColMajor,
    e_half: ColMajor,
    /// (h/2) φ₁(hA/2) on the nonlinear columns: the half-step stages.
    q1: ColMajor,
    /// h (φ₁ − 3φ₂ + 4φ₃), 2h (φ₂ − 2φ₃), h (4φ₃ − φ₂) at hA: the final combination.
    f1: ColMajor,
    f2: ColMajor,
    f3: ColMajor,
    /// Input over half a step (u₀ and its rate) and over the whole one.
    half_u: ColMajor,
    half_rate: ColMajor,
    full_u: ColMajor,
    full_rate: ColMajor,
}

impl StepMatrices {
    /// From the bank's composed flows when h/2 is a whole number of its units, else from one
    /// φ-function evaluation at h.
    fn new(lin: &Linearization, bank: &mut FlowBank, h: f64) -> Result<Self> {
        if let Some(half) = bank.flow(0.5 * h) {
            let full = half.then(&half);
            return Ok(Self::of(lin, h, &full.phi(), &half.phi()));
        }
        let (full, half) = phi_functions(&lin.a, h, 3)?;
        Ok(Self::of(lin, h, &full, &half))
    }

    /// From φ₀..φ₃ at hA (`full`) and at hA/2 (`half`).
    fn of(lin: &Linearization, h: f64, full: &PhiSet, half: &PhiSet) -> Self {
        let rows = &lin.rows;
        let f1 = &full[1] - 3.0 * &full[2] + 4.0 * &full[3];
        let f2 = &full[2] - 2.0 * &full[3];
        let f3 = 4.0 * &full[3] - &full[2];
        let hh = 0.5 * h;
        StepMatrices {
            h,
            e_full: ColMajor::all(&full[0], 1.0),
            e_half: ColMajor::all(&half[0], 1.0),
            q1: ColMajor::columns(&half[1], rows, hh),
            f1: ColMajor::columns(&f1, rows, h),
            f2: ColMajor::columns(&f2, rows, 2.0 * h),
            f3: ColMajor::columns(&f3, rows, h),
            half_u: ColMajor::all(&(&half[1] * &lin.b), hh),
            half_rate: ColMajor::all(&(&half[2] * &lin.b), hh * hh),
            full_u: ColMajor::all(&(&full[1] * &lin.b), h),
            full_rate: ColMajor::all(&(&full[2] * &lin.b), h * h),
        }
    }
}

/// The linear part of the integrated system (the model's A and B, zero rows and columns for
/// the work quadratures), its equilibrium and the rows of the nonlinear remainder.
struct Linearization {
    n: usize,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    x_eq: [f64; BUF],
    /// Rows where N(y, u) is not identically zero.
    rows: Vec<usize>,
    /// −A and −B on those rows (the linear part N subtracts).
    minus_a_rows: ColMajor,
    minus_b_rows: ColMajor,
}

impl Linearization {
    fn new<S: System>(sys: &S, model: &Model) -> Self {
        let n = sys.n();
        let nm = sys.n_model();
        let (a0, b0) = model.linearize();
        let a = DMatrix::from_fn(n, n, |i, j| if i < nm && j < nm { a0[(i, j)] } else { 0.0 });
        let b = DMatrix::from_fn(n, N_INPUTS, |i, k| if i < nm { b0[(i, k)] } else { 0.0 });
        let mut x_eq = [0.0; BUF];
        x_eq[..nm].copy_from_slice(&model.equilibrium());
        let mut lin = Linearization {
            n,
            a,
            b,
            x_eq,
            rows: Vec::new(),
            minus_a_rows: ColMajor {
                rows: 0,
                data: Vec::new(),
            },
            minus_b_rows: ColMajor {
                rows: 0,
                data: Vec::new(),
            },
        };
        let rows = lin.nonlinear_rows(sys, model);
        lin.set_rows(rows);
        lin
    }

    fn set_rows(&mut self, rows: Vec<usize>) {
        let on_rows = |m: &DMatrix<f64>| {
            let picked = DMatrix::from_fn(rows.len(), m.ncols(), |k, j| m[(rows[k], j)]);
            ColMajor::all(&picked, -1.0)
        };
        self.minus_a_rows = on_rows(&self.a);
        self.minus_b_rows = on_rows(&self.b);
        self.rows = rows;
    }

    /// The hydraulic block and the work quadratures, and any other row where f − A y − B u
    /// exceeds rounding at one of a few states spread around equilibrium (state scales of
    /// [`default_atol`]: 1 cm, 0.1 m/s, 1 bar, 1e-5 m³/s).
    fn nonlinear_rows<S: System>(&self, sys: &S, model: &Model) -> Vec<usize> {
        let (n, nm) = (self.n, sys.n_model());
        let mut nonlinear = vec![false; n];
        nonlinear[nm..].fill(true);
        if model.is_kds() {
            nonlinear[model.hydraulic_offset()..nm].fill(true);
        }
        let scale = default_atol(model, 1.0);
        // A fixed, deterministic spread of signs and sizes (a linear congruential sequence).
        let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _probe in 0..4 {
            let mut y = [0.0; BUF];
            let mut x = self.x_eq;
            for i in 0..nm {
                y[i] = 0.5 * scale[i] * next();
                x[i] += y[i];
            }
            let u: [f64; N_INPUTS] =
                std::array::from_fn(|k| if k < 4 { 0.01 * next() } else { 3e3 * next() });
            if !sys.healthy(&x) {
                continue;
            }
            let mut f = [0.0; BUF];
            sys.rhs(&x[..n], &u, &[0.0; N_INPUTS], &mut f[..n]);
            for r in 0..nm {
                let (mut lin, mut size) = (0.0, f[r].abs());
                for (j, yj) in y[..nm].iter().enumerate() {
                    lin += self.a[(r, j)] * yj;
                    size += (self.a[(r, j)] * yj).abs();
                }
                for (k, uk) in u.iter().enumerate() {
                    lin += self.b[(r, k)] * uk;
                    size += (self.b[(r, k)] * uk).abs();
                }
                if (f[r] - lin).abs() > 1e-10 * size {
                    nonlinear[r] = true;
                }
            }
        }
        (0..n).filter(|&r| nonlinear[r]).collect()
    }
}

/// The dense output `s` after a point τ inside a step. ETDRK4's continuous extension (the
/// weights φ_k(hA) become θ^{k−1} φ_k(θhA), θ = τ/h: order 3, the classical RK4 interpolant
/// where A = 0) is the exact solution of ẏ = A y + B u(τ) + E p(τ) over the step, where u is
/// the step's linear input, E puts the nonlinear rows in place and p is the quadratic in τ
/// fitted to the stages (see [`Stepper::fit_remainder`]). So a state at τ + s follows from the
/// state at τ (y(τ + s) = e^{sA} y(τ) + Σ_k s^k φ_k(sA) g^{(k−1)}(τ), g = B u + E p): samples
/// evenly spaced by `s` share one set of these matrices whatever the step length or their
/// place in the step, so a run sampled every 1 ms computes the φ-functions once, not once per
/// sample offset.
struct DenseMatrices {
    offset: f64,
    /// e^{sA}, applied to y(τ).
    flow: ColMajor,
    /// [s φ₁(sA) B | s² φ₂(sA) B | s φ₁(sA) E | s² φ₂(sA) E | s³ φ₃(sA) E], applied to the
    /// forcing's coefficients w(τ) = [u(τ); u̇; p(τ); p′(τ); p″].
    forcing: ColMajor,
}

impl DenseMatrices {
    fn new(lin: &Linearization, bank: &mut FlowBank, offset: f64) -> Result<Self> {
        if let Some(flow) = bank.flow(offset) {
            return Ok(Self::of(lin, offset, &flow.phi()));
        }
        let (phi, _) = phi_functions(&lin.a, offset, 3)?;
        Ok(Self::of(lin, offset, &phi))
    }

    /// From φ₀..φ₃ at sA, s = `offset`.
    fn of(lin: &Linearization, offset: f64, phi: &PhiSet) -> Self {
        let n = lin.n;
        let on_rows =
            |k: usize| DMatrix::from_fn(n, lin.rows.len(), |i, j| phi[k][(i, lin.rows[j])]);
        let s = offset;
        let blocks = [
            (&phi[1] * &lin.b, s),
            (&phi[2] * &lin.b, s * s),
            (on_rows(1), s),
            (on_rows(2), s * s),
            (on_rows(3), s * s * s),
        ];
        let mut data = Vec::with_capacity(n * (2 * N_INPUTS + 3 * lin.rows.len()));
        for (block, scale) in &blocks {
            data.extend(block.iter().map(|v| scale * v));
        }
        DenseMatrices {
            offset,
            flow: ColMajor::all(&phi[0], 1.0),
            forcing: ColMajor { rows: n, data },
        }
    }
}

/// The flow of ẏ = A y + polynomial forcing over a time t: [e^{tA}, t φ₁(tA), t² φ₂(tA),
/// t³ φ₃(tA)], the first block row of exp(tW), W = [[A, I, 0, 0], [0, 0, I, 0], [0, 0, 0, I],
/// [0, 0, 0, 0]]. exp((a + b)W) = exp(aW) exp(bW) composes two flows with four products, so
/// the sets of a step and of the samples in it, whole multiples of one short time, come from
/// one φ-function evaluation (a product's rounding does not depend on the scaling of the
/// states, so no balancing is needed here).
#[derive(Clone)]
struct Flow {
    t: f64,
    p: [DMatrix<f64>; 4],
}

impl Flow {
    fn new(phi: &PhiSet, t: f64) -> Self {
        Flow {
            t,
            p: std::array::from_fn(|k| &phi[k] * t.powi(k as i32)),
        }
    }

    /// The flow over self.t, then b.t.
    fn then(&self, b: &Flow) -> Flow {
        let (pa, pb, s) = (&self.p, &b.p, b.t);
        let e = &pa[0];
        Flow {
            t: self.t + s,
            p: [
                e * &pb[0],
                e * &pb[1] + &pa[1],
                e * &pb[2] + &pa[1] * s + &pa[2],
                e * &pb[3] + &pa[1] * (0.5 * s * s) + &pa[2] * s + &pa[3],
            ],
        }
    }

    /// φ₀..φ₃ at tA.
    fn phi(&self) -> PhiSet {
        (0..4).map(|k| &self.p[k] / self.t.powi(k as i32)).collect()
    }
}

/// Flows over whole multiples k of a unit length, composed from the unit's doublings (one
/// product each; the binary digits of k summed): the φ-functions of every step length and
/// sample offset on the unit's grid for one φ-function evaluation. A composition costs about
/// 12 µs, an evaluation 200–350 µs (36 states).
struct FlowBank {
    unit: f64,
    /// The flows over unit · 2^i (the first made on first use).
    powers: Vec<Flow>,
    a: DMatrix<f64>,
}

/// Largest multiple of the unit composed (2^20: beyond, one evaluation is cheaper).
const BANK_BITS: usize = 20;

impl FlowBank {
    fn new(a: &DMatrix<f64>, unit: f64) -> Self {
        FlowBank {
            unit,
            powers: Vec::new(),
            a: a.clone(),
        }
    }

    /// The flow over `len` when it is a whole multiple of the unit (to 1e-9), else None (and
    /// None if the unit's evaluation fails: the caller's own evaluation then reports it).
    fn flow(&mut self, len: f64) -> Option<Flow> {
        let k = (len / self.unit).round();
        if !(k >= 1.0 && k < (1u64 << BANK_BITS) as f64) || (k * self.unit - len).abs() > 1e-9 * len
        {
            return None;
        }
        let k = k as usize;
        let bits = usize::BITS as usize - k.leading_zeros() as usize;
        if self.powers.is_empty() {
            let (phi, _) = phi_functions(&self.a, self.unit, 3).ok()?;
            self.powers.push(Flow::new(&phi, self.unit));
        }
        while self.powers.len() < bits {
            let last = &self.powers[self.powers.len() - 1];
            let doubled = last.then(last);
            self.powers.push(doubled);
        }
        let mut total: Option<Flow> = None;
        for (i, power) in self.powers.iter().enumerate().take(bits) {
            if k >> i & 1 == 1 {
                total = Some(match total {
                    Some(f) => f.then(power),
                    None => power.clone(),
                });
            }
        }
        total
    }
}

/// Find the entry of `cache` whose key is within 1e-9 of `key`, or add `make()` (dropping
/// the oldest entry of a full cache).
fn cached<T>(
    cache: &mut Vec<T>,
    limit: usize,
    key: f64,
    key_of: impl Fn(&T) -> f64,
    make: impl FnOnce() -> Result<T>,
) -> Result<usize> {
    if let Some(k) = cache
        .iter()
        .position(|m| (key_of(m) - key).abs() <= 1e-9 * key)
    {
        return Ok(k);
    }
    if cache.len() == limit {
        cache.remove(0);
    }
    cache.push(make()?);
    Ok(cache.len() - 1)
}

/// The ETDRK4 stepper: the system, its linearization, the matrices of each step length and
/// of each sample spacing, and the last step (start, input, remainder) for the dense output.
struct Stepper<'s, S: System> {
    sys: &'s S,
    lin: Linearization,
    cache: Vec<StepMatrices>,
    dense: Vec<DenseMatrices>,
    bank: FlowBank,
    evals: usize,
    /// The last step: its matrices, input u₀ and rate, and N at the four stages.
    key: usize,
    u0: [f64; N_INPUTS],
    rate: [f64; N_INPUTS],
    stages: [[f64; BUF]; 4],
    /// The remainder over the last step as p(τ) = c₀ + c₁ τ + c₂ τ²/2 (nonlinear rows).
    poly: [[f64; BUF]; 3],
}

/// Room for the forcing's coefficients [u; u̇; p; p′; p″] of [`DenseMatrices`].
const FORCING: usize = 3 * BUF + 2 * N_INPUTS;

impl<'s, S: System> Stepper<'s, S> {
    /// The stepper whose step lengths and sample offsets on the grid of `unit` are composed
    /// from one φ-function evaluation ([`FlowBank`]).
    fn new(sys: &'s S, lin: Linearization, unit: f64) -> Self {
        Stepper {
            sys,
            bank: FlowBank::new(&lin.a, unit),
            lin,
            cache: Vec::new(),
            dense: Vec::new(),
            evals: 0,
            key: 0,
            u0: [0.0; N_INPUTS],
            rate: [0.0; N_INPUTS],
            stages: [[0.0; BUF]; 4],
            poly: [[0.0; BUF]; 3],
        }
    }

    /// N(y, u) on the nonlinear rows; `x` receives the absolute state x_eq + y.
    #[inline(always)]
    fn remainder(&mut self, y: &[f64; BUF], u: &[f64; N_INPUTS], x: &mut [f64; BUF], stage: usize) {
        let (n, lin) = (self.lin.n, &self.lin);
        for i in 0..n {
            x[i] = lin.x_eq[i] + y[i];
        }
        let mut f = [0.0; BUF];
        self.sys.rhs(&x[..n], u, &self.rate, &mut f[..n]);
        self.evals += 1;
        let out = &mut self.stages[stage];
        for (k, &r) in lin.rows.iter().enumerate() {
            out[k] = f[r];
        }
        lin.minus_a_rows.mul_add(&y[..n], out);
        lin.minus_b_rows.mul_add(u, out);
    }

    /// One ETDRK4 step of length h from y (deviation from equilibrium) with the input
    /// u₀ + rate (t − t₀) on it; y becomes the new deviation, `x` the new absolute state.
    fn step(
        &mut self,
        h: f64,
        y: &mut [f64; BUF],
        u0: &[f64; N_INPUTS],
        rate: &[f64; N_INPUTS],
        x: &mut [f64; BUF],
    ) -> Result<()> {
        let lin = &self.lin;
        self.key = cached(
            &mut self.cache,
            CACHE,
            h,
            |m| m.h,
            || StepMatrices::new(lin, &mut self.bank, h),
        )?;
        let (n, r) = (self.lin.n, self.lin.rows.len());
        let h = self.cache[self.key].h;
        self.u0 = *u0;
        self.rate = *rate;
        let um: [f64; N_INPUTS] = std::array::from_fn(|k| u0[k] + 0.5 * h * rate[k]);
        let u1: [f64; N_INPUTS] = std::array::from_fn(|k| u0[k] + h * rate[k]);
        self.remainder(y, u0, x, 0);
        // e^{hA/2} y plus the exact input over the first half: shared by stages a and b.
        let m = &self.cache[self.key];
        let mut base = [0.0; BUF];
        m.e_half.mul_add(&y[..], &mut base);
        m.half_u.mul_add(u0, &mut base);
        m.half_rate.mul_add(rate, &mut base);
        let mut a = base;
        m.q1.mul_add(&self.stages[0], &mut a);
        self.remainder(&a, &um, x, 1);
        let m = &self.cache[self.key];
        let mut b = base;
        m.q1.mul_add(&self.stages[1], &mut b);
        self.remainder(&b, &um, x, 2);
        let m = &self.cache[self.key];
        let [na, _, nc, _] = &self.stages;
        let mut c = [0.0; BUF];
        m.e_half.mul_add(&a[..], &mut c);
        m.half_u.mul_add(&um, &mut c);
        m.half_rate.mul_add(rate, &mut c);
        let mut mix = [0.0; BUF];
        for k in 0..r {
            mix[k] = 2.0 * nc[k] - na[k];
        }
        m.q1.mul_add(&mix, &mut c);
        self.remainder(&c, &u1, x, 3);
        let m = &self.cache[self.key];
        let [na, nb, nc, nd] = &self.stages;
        let mut next = [0.0; BUF];
        m.e_full.mul_add(&y[..], &mut next);
        m.full_u.mul_add(u0, &mut next);
        m.full_rate.mul_add(rate, &mut next);
        m.f1.mul_add(na, &mut next);
        for k in 0..r {
            mix[k] = nb[k] + nc[k];
        }
        m.f2.mul_add(&mix, &mut next);
        m.f3.mul_add(nd, &mut next);
        y[..n].copy_from_slice(&next[..n]);
        for i in 0..n {
            x[i] = self.lin.x_eq[i] + y[i];
        }
        self.fit_remainder(h);
        Ok(())
    }

    /// The local error estimate of the last step on every state: its result minus that of the
    /// second-order exponential method h φ₁ N_a + h φ₂ (N_d − N_a) from the same stages, which
    /// is 2h (φ₂ − 2φ₃)(N_b + N_c − N_a − N_d) (the input is exact in both).
    fn error_estimate(&self, out: &mut [f64; BUF]) {
        let [na, nb, nc, nd] = &self.stages;
        let mut mix = [0.0; BUF];
        for k in 0..self.lin.rows.len() {
            mix[k] = nb[k] + nc[k] - na[k] - nd[k];
        }
        *out = [0.0; BUF];
        self.cache[self.key].f2.mul_add(&mix, out);
    }

    /// The quadratic p(τ) = c₀ + c₁ τ + c₂ τ²/2 whose exact integration with the linear part
    /// is the ETDRK4 step: h φ₁ c₀ + h² φ₂ c₁ + h³ φ₃ c₂ equals the step's weights
    /// h (φ₁ − 3φ₂ + 4φ₃) N_a + 2h (φ₂ − 2φ₃)(N_b + N_c) + h (4φ₃ − φ₂) N_d.
    fn fit_remainder(&mut self, h: f64) {
        let [na, nb, nc, nd] = &self.stages;
        let [c0, c1, c2] = &mut self.poly;
        let (inv_h, inv_h2) = (1.0 / h, 1.0 / (h * h));
        for k in 0..self.lin.rows.len() {
            let mid = nb[k] + nc[k];
            c0[k] = na[k];
            c1[k] = (2.0 * mid - 3.0 * na[k] - nd[k]) * inv_h;
            c2[k] = 4.0 * (na[k] - mid + nd[k]) * inv_h2;
        }
    }

    /// The deviation `y` at τ (an earlier point of the last step: its start, or the previous
    /// sample) becomes the deviation at τ₁ inside the same step (dense output).
    fn dense(&mut self, tau: f64, y: &mut [f64; BUF], tau1: f64) -> Result<()> {
        let k = self.dense_matrices(tau1 - tau)?;
        let w = self.forcing_at(tau);
        let d = &self.dense[k];
        let mut next = [0.0; BUF];
        d.flow.mul_add(&y[..], &mut next);
        d.forcing.mul_add(&w[..], &mut next);
        *y = next;
        Ok(())
    }

    /// `count` dense outputs of the last step at τ + s, τ + 2s, … from the deviation `y` at
    /// τ, each handed to `each` (its index and the deviation there). The forcing's
    /// coefficients are a quadratic in τ, so their image G w(τ + j s) = g₀ + j g₁ + j² g₂
    /// comes from three products for the series: a sample then costs e^{sA} y alone (n × n
    /// instead of n × (n + 2·5 + 3r)). Worth it from about five samples.
    fn dense_series(
        &mut self,
        tau: f64,
        y: &mut [f64; BUF],
        s: f64,
        count: usize,
        mut each: impl FnMut(usize, &[f64; BUF]) -> Result<()>,
    ) -> Result<()> {
        let k = self.dense_matrices(s)?;
        let r = self.lin.rows.len();
        let w0 = self.forcing_at(tau);
        // w(τ + σ) − w(τ) = σ w′(τ) + σ²/2 w″: u moves with its rate, p with p′ and p″.
        let (mut w1, mut w2) = ([0.0; FORCING], [0.0; FORCING]);
        let (p, dp, ddp) = (2 * N_INPUTS, 2 * N_INPUTS + r, 2 * N_INPUTS + 2 * r);
        for (w, rate) in w1.iter_mut().zip(&self.rate) {
            *w = s * rate;
        }
        for j in 0..r {
            w1[p + j] = s * w0[dp + j];
            w1[dp + j] = s * w0[ddp + j];
            w2[p + j] = 0.5 * s * s * w0[ddp + j];
        }
        let d = &self.dense[k];
        let mut g = [[0.0; BUF]; 3];
        for (gi, wi) in g.iter_mut().zip([&w0, &w1, &w2]) {
            d.forcing.mul_add(&wi[..], gi);
        }
        let n = self.lin.n;
        for j in 0..count {
            let (jf, mut next) = (j as f64, [0.0; BUF]);
            d.flow.mul_add(&y[..], &mut next);
            for i in 0..n {
                next[i] += g[0][i] + jf * (g[1][i] + jf * g[2][i]);
            }
            *y = next;
            each(j, y)?;
        }
        Ok(())
    }

    /// The index of the dense matrices of offset `s` (made on first use).
    fn dense_matrices(&mut self, s: f64) -> Result<usize> {
        let lin = &self.lin;
        cached(
            &mut self.dense,
            DENSE_CACHE,
            s,
            |d| d.offset,
            || DenseMatrices::new(lin, &mut self.bank, s),
        )
    }

    /// The forcing's coefficients w(τ) = [u(τ); u̇; p(τ); p′(τ); p″] of the last step.
    fn forcing_at(&self, tau: f64) -> [f64; FORCING] {
        let r = self.lin.rows.len();
        let mut w = [0.0; FORCING];
        for c in 0..N_INPUTS {
            w[c] = self.u0[c] + tau * self.rate[c];
            w[N_INPUTS + c] = self.rate[c];
        }
        let [c0, c1, c2] = &self.poly;
        let at = 2 * N_INPUTS;
        for j in 0..r {
            w[at + j] = c0[j] + tau * (c1[j] + 0.5 * tau * c2[j]);
            w[at + r + j] = c1[j] + tau * c2[j];
            w[at + 2 * r + j] = c2[j];
        }
        w
    }
}

#[cfg(test)]
mod tests;
