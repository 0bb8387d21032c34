//! The ride system: the vertical acceleration of a body point as an output of the linear
//! model, its frequency response to the four wheel inputs, and its slowest decay.

use crate::error::{KdsError, Result};
use crate::linear::{balance, Eigen};
use crate::Model;
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The acceleration output of a body point and its road-input matrix.
#[derive(Clone, Debug)]
pub struct RideSystem {
    pub a: DMatrix<f64>,
    /// The four road columns of B (n × 4).
    pub b: DMatrix<f64>,
    /// y = c·x + d·u (m/s² per state, per m of road).
    pub c: Vec<f64>,
    pub d: [f64; 4],
    /// Wheelbase a + b (m): the rear delay is wheelbase / v.
    pub wheelbase: f64,
}

impl RideSystem {
    /// Vertical acceleration of the body point (x, y) (m, from the CG; None = the CG).
    pub fn new(model: &Model, point: Option<(f64, f64)>) -> Result<Self> {
        let (px, py) = point.unwrap_or((0.0, 0.0));
        if !(px.is_finite() && py.is_finite()) {
            return Err(KdsError::invalid_input(
                "point",
                format!("must be finite (x, y) in m, got ({px}, {py})"),
            ));
        }
        let (a, b_full) = model.linearize();
        let nq = model.n_q();
        let n = a.nrows();
        let w = [1.0, px, py];
        let c = (0..n)
            .map(|j| (0..3).map(|r| w[r] * a[(nq + r, j)]).sum())
            .collect();
        let mut d = [0.0; 4];
        for (i, di) in d.iter_mut().enumerate() {
            *di = (0..3).map(|r| w[r] * b_full[(nq + r, i)]).sum();
        }
        let b = b_full.columns(0, 4).into_owned();
        Ok(RideSystem {
            a,
            b,
            c,
            d,
            wheelbase: model.params.a + model.params.b,
        })
    }
}

/// Frequencies evaluated together by [`FrequencyResponse::at_batch`] (a Gauss–Legendre panel).
pub const BATCH: usize = 8;

/// H(jω) of the output to each wheel input: the modal (residue) sum H = d + Σ_k r_k / (jω − λ_k)
/// from one eigen-decomposition of A, O(n) a frequency, when the eigenvectors are well
/// conditioned and the sum reproduces the solve; else a balanced Hessenberg solve, O(n²).
pub struct FrequencyResponse {
    solve: HessenbergResponse,
    modal: Option<Residues>,
}

impl FrequencyResponse {
    pub fn new(sys: &RideSystem) -> Self {
        let scale = balance(&sys.a);
        let solve = HessenbergResponse::new(sys, &scale);
        let modal = Residues::new(sys, scale).filter(|r| r.agrees_with(&solve));
        FrequencyResponse { solve, modal }
    }

    /// The Hessenberg solve alone, whatever A (the reference the modal sum is checked against).
    pub fn by_solve(sys: &RideSystem) -> Self {
        FrequencyResponse {
            solve: HessenbergResponse::new(sys, &balance(&sys.a)),
            modal: None,
        }
    }

    /// Whether the modal sum is in use (else the Hessenberg solve).
    pub fn is_modal(&self) -> bool {
        self.modal.is_some()
    }

    /// [H_A, H_B, H_C, H_D](j 2π f). `work` is scratch for the solve (reused).
    #[inline]
    pub fn at(&self, f: f64, work: &mut Vec<Complex64>) -> Result<[Complex64; 4]> {
        match &self.modal {
            Some(modal) => {
                let h = modal.at_many(&[f])?;
                Ok(std::array::from_fn(|c| {
                    Complex64::new(h.re[c][0], h.im[c][0])
                }))
            }
            None => self.solve.at(f, work),
        }
    }

    /// The responses at [`BATCH`] frequencies at once (the modal sum runs them in lanes).
    #[inline(always)]
    pub fn at_batch(
        &self,
        f: &[f64; BATCH],
        work: &mut Vec<Complex64>,
    ) -> Result<Responses<BATCH>> {
        match &self.modal {
            Some(modal) => modal.at_many(f),
            None => {
                let mut h = Responses::zero();
                for (k, &fk) in f.iter().enumerate() {
                    for (c, z) in self.solve.at(fk, work)?.into_iter().enumerate() {
                        (h.re[c][k], h.im[c][k]) = (z.re, z.im);
                    }
                }
                Ok(h)
            }
        }
    }
}

/// H at `K` frequencies, real and imaginary parts apart: `re[c][k]` + j `im[c][k]` is the
/// response to input c at frequency k (the layout the modal sum's lanes produce).
#[derive(Clone, Copy, Debug)]
pub struct Responses<const K: usize> {
    pub re: [[f64; K]; 4],
    pub im: [[f64; K]; 4],
}

impl<const K: usize> Responses<K> {
    fn zero() -> Self {
        Responses {
            re: [[0.0; K]; 4],
            im: [[0.0; K]; 4],
        }
    }
}

/// The residues r_{k,c} = (c V)_k (V⁻¹ B)_{k,c} and poles λ_k of H, one record a pole. A
/// conjugate pair is one term: r/(s − λ) + r̄/(s − λ̄) = (2 Re r · s − 2 Re(r λ̄)) /
/// (s² − 2 Re λ · s + |λ|²), one reciprocal for both.
struct Residues {
    reals: Vec<RealPole>,
    pairs: Vec<PairPole>,
    d: [f64; 4],
}

/// A real pole λ and its residue per input.
#[derive(Clone, Copy)]
struct RealPole {
    lam: f64,
    r_re: [f64; 4],
    r_im: [f64; 4],
}

/// A conjugate pair: |λ|², 2 Re λ, and per input α = −2 Re(r λ̄), β = 2 Re r.
#[derive(Clone, Copy)]
struct PairPole {
    norm: f64,
    twice_re: f64,
    alpha: [f64; 4],
    beta: [f64; 4],
}

/// Frequencies the modal sum runs in lanes (its 8 accumulators of 4 fill 8 vector registers).
const LANES: usize = 4;

impl Residues {
    /// The residue form of `sys` (balanced by `scale`), or None when A has no
    /// well-conditioned eigenvector basis (κ₁(V) above
    /// [`crate::linear::MAX_EIGENVECTOR_CONDITION`]) or its spectrum is not in conjugate pairs.
    fn new(sys: &RideSystem, scale: nalgebra::DVector<f64>) -> Option<Self> {
        let n = sys.a.nrows();
        let eig = Eigen::with_balance(&sys.a, scale)
            .ok()
            .filter(Eigen::is_well_conditioned)?;
        let reps = eig.representatives()?;
        // c D V, and V⁻¹ D⁻¹ B by one solve an input (V⁻¹ itself is not needed).
        let cv = eig.modal_output(&sys.c);
        let columns = sys.b.as_slice();
        let wb = (0..4)
            .map(|c| eig.modal_coordinates(&columns[c * n..(c + 1) * n]))
            .collect::<Option<Vec<_>>>()?;
        let mut res = Residues {
            reals: Vec::new(),
            pairs: Vec::new(),
            d: sys.d,
        };
        for (k, pair) in reps {
            let lam = eig.values[k];
            let r: [Complex64; 4] = std::array::from_fn(|c| cv[k] * wb[c][k]);
            if pair {
                res.pairs.push(PairPole {
                    norm: lam.norm_sqr(),
                    twice_re: 2.0 * lam.re,
                    alpha: r.map(|r| -2.0 * (r * lam.conj()).re),
                    beta: r.map(|r| 2.0 * r.re),
                });
            } else {
                res.reals.push(RealPole {
                    lam: lam.re,
                    r_re: r.map(|r| r.re),
                    r_im: r.map(|r| r.im),
                });
            }
        }
        Some(res)
    }

    /// H at the frequencies `f`, [`LANES`] frequencies at a time.
    #[inline(always)]
    fn at_many<const K: usize>(&self, f: &[f64; K]) -> Result<Responses<K>> {
        let mut out = Responses::zero();
        for start in (0..K).step_by(LANES) {
            let len = LANES.min(K - start);
            // A short last chunk repeats its last frequency in the spare lanes.
            let mut omega = [0.0; LANES];
            for (l, w) in omega.iter_mut().enumerate() {
                *w = 2.0 * PI * f[start + l.min(len - 1)];
            }
            let (h_re, h_im) = self.sum_lanes(&omega);
            for c in 0..4 {
                for l in 0..len {
                    out.re[c][start + l] = self.d[c] + h_re[c][l];
                    out.im[c][start + l] = h_im[c][l];
                }
            }
        }
        let mut finite = [true; K];
        for (re, im) in out.re.iter().zip(&out.im) {
            for ((ok, a), b) in finite.iter_mut().zip(re).zip(im) {
                *ok &= a.is_finite() & b.is_finite();
            }
        }
        match finite.iter().position(|&ok| !ok) {
            Some(k) => Err(singular(f[k])),
            None => Ok(out),
        }
    }

    /// Σ_k r_k / (jω − λ_k) at [`LANES`] angular frequencies, per input, as (Re, Im)[input][lane]:
    /// per pole one reciprocal a lane and 4 complex products, the lanes in vector registers.
    #[inline(always)]
    fn sum_lanes(&self, omega: &[f64; LANES]) -> ([[f64; LANES]; 4], [[f64; LANES]; 4]) {
        let mut h_re = [[0.0; LANES]; 4];
        let mut h_im = [[0.0; LANES]; 4];
        for pole in &self.reals {
            // 1 / (jω − λ) = (a − j b) / (a² + b²), a + j b = jω − λ.
            let mut q_re = [0.0; LANES];
            let mut q_im = [0.0; LANES];
            for l in 0..LANES {
                let (a, b) = (-pole.lam, omega[l]);
                let inv = 1.0 / (a * a + b * b);
                q_re[l] = a * inv;
                q_im[l] = -b * inv;
            }
            for c in 0..4 {
                let (rr, ri) = (pole.r_re[c], pole.r_im[c]);
                for l in 0..LANES {
                    h_re[c][l] += rr * q_re[l] - ri * q_im[l];
                    h_im[c][l] += rr * q_im[l] + ri * q_re[l];
                }
            }
        }
        for pole in &self.pairs {
            // 1 / (|λ|² − ω² − j 2 Re λ ω), then times (α + j β ω) per input.
            let mut q_re = [0.0; LANES];
            let mut q_im = [0.0; LANES];
            for l in 0..LANES {
                let (a, b) = (pole.norm - omega[l] * omega[l], -pole.twice_re * omega[l]);
                let d2 = a * a + b * b;
                // Far above every pole (ω² overflows) the term is 0, not ∞ · 0.
                let finite = d2.is_finite();
                let inv = 1.0 / d2;
                q_re[l] = if finite { a * inv } else { 0.0 };
                q_im[l] = if finite { -b * inv } else { 0.0 };
            }
            for c in 0..4 {
                let (alpha, beta) = (pole.alpha[c], pole.beta[c]);
                for l in 0..LANES {
                    let ni = beta * omega[l];
                    h_re[c][l] += alpha * q_re[l] - ni * q_im[l];
                    h_im[c][l] += alpha * q_im[l] + ni * q_re[l];
                }
            }
        }
        (h_re, h_im)
    }

    /// Compare with the solve on log-spaced frequencies over the vehicle's modes (0.05 Hz to
    /// 5 kHz, past the hydraulic modes near 1.7 kHz): accept when every response agrees to 1e-10
    /// of the responses' peak. (Relative to each value the two differ by up to ~1e-9 below
    /// 0.1 Hz, where the acceleration vanishes like ω² and both forms lose digits to the
    /// cancellation; that part of the band adds nothing measurable to an RMS.)
    fn agrees_with(&self, solve: &HessenbergResponse) -> bool {
        let mut work = Vec::new();
        let checks = 8;
        let (mut err, mut peak) = (0.0f64, 0.0f64);
        for k in 0..checks {
            let f = 0.05 * 1e5f64.powf(k as f64 / (checks - 1) as f64);
            let (Ok(m), Ok(h)) = (self.at_many(&[f]), solve.at(f, &mut work)) else {
                return false;
            };
            for (c, b) in h.iter().enumerate() {
                err = err.max((Complex64::new(m.re[c][0], m.im[c][0]) - b).norm());
                peak = peak.max(b.norm());
            }
        }
        err <= 1e-10 * peak
    }
}

/// H(jω) from a balanced Hessenberg form of A: O(n²) a frequency, for any A.
struct HessenbergResponse {
    n: usize,
    /// Upper Hessenberg H = Qᵀ D⁻¹ A D Q, row-major.
    h: Vec<f64>,
    /// Qᵀ D⁻¹ B, row-major n × 4.
    qb: Vec<f64>,
    /// c D Q.
    cq: Vec<f64>,
    d: [f64; 4],
}

impl HessenbergResponse {
    fn new(sys: &RideSystem, scale: &nalgebra::DVector<f64>) -> Self {
        let n = sys.a.nrows();
        let mut ab = sys.a.clone();
        for i in 0..n {
            for j in 0..n {
                ab[(i, j)] *= scale[j] / scale[i];
            }
        }
        let (q, h) = ab.hessenberg().unpack();
        let mut db = sys.b.clone();
        for i in 0..n {
            for k in 0..4 {
                db[(i, k)] /= scale[i];
            }
        }
        let qb = q.transpose() * db;
        let cd = DMatrix::from_fn(1, n, |_, j| sys.c[j] * scale[j]);
        let cq = cd * &q;
        HessenbergResponse {
            n,
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            qb: (0..n * 4).map(|k| qb[(k / 4, k % 4)]).collect(),
            cq: cq.iter().copied().collect(),
            d: sys.d,
        }
    }

    /// [H_A, H_B, H_C, H_D](j 2π f). `work` is scratch of length ≥ n (n + 4) (reused).
    fn at(&self, f: f64, work: &mut Vec<Complex64>) -> Result<[Complex64; 4]> {
        let n = self.n;
        let s = Complex64::new(0.0, 2.0 * PI * f);
        work.resize(n * (n + 4), Complex64::new(0.0, 0.0));
        let (t, x) = work.split_at_mut(n * n);
        // T = sI − H on and above the subdiagonal (nothing below it is ever read).
        for (i, (row, h)) in t
            .chunks_exact_mut(n)
            .zip(self.h.chunks_exact(n))
            .enumerate()
        {
            let from = i.saturating_sub(1);
            for (tij, &hij) in row[from..].iter_mut().zip(&h[from..]) {
                *tij = Complex64::new(-hij, 0.0);
            }
            row[i] += s;
        }
        for (xi, &b) in x.iter_mut().zip(&self.qb) {
            *xi = Complex64::new(b, 0.0);
        }
        // Gaussian elimination of the one subdiagonal entry per column, with row pivoting.
        for k in 0..n.saturating_sub(1) {
            let (upper, lower) = t.split_at_mut((k + 1) * n);
            let (row_k, next) = (&mut upper[k * n..], &mut lower[..n]);
            let (x_upper, x_lower) = x.split_at_mut((k + 1) * 4);
            let (x_k, x_next) = (&mut x_upper[k * 4..], &mut x_lower[..4]);
            if next[k].norm_sqr() > row_k[k].norm_sqr() {
                row_k[k..].swap_with_slice(&mut next[k..]);
                x_k.swap_with_slice(x_next);
            }
            let pivot = row_k[k];
            if pivot.norm_sqr() == 0.0 {
                return Err(singular(f));
            }
            let m = next[k] / pivot;
            for (a, &b) in next[k + 1..].iter_mut().zip(&row_k[k + 1..]) {
                *a -= m * b;
            }
            for (a, &b) in x_next.iter_mut().zip(x_k.iter()) {
                *a -= m * b;
            }
        }
        // Back substitution, the four inputs together.
        for i in (0..n).rev() {
            let row = &t[i * n..(i + 1) * n];
            let pivot = row[i];
            if pivot.norm_sqr() == 0.0 {
                return Err(singular(f));
            }
            let (x_head, x_tail) = x.split_at_mut((i + 1) * 4);
            let x_i = &mut x_head[i * 4..];
            let mut acc = [x_i[0], x_i[1], x_i[2], x_i[3]];
            for (tij, x_j) in row[i + 1..].iter().zip(x_tail.chunks_exact(4)) {
                for (a, xjc) in acc.iter_mut().zip(x_j) {
                    *a -= tij * xjc;
                }
            }
            for (xic, a) in x_i.iter_mut().zip(acc) {
                *xic = a / pivot;
            }
        }
        let mut out = [Complex64::new(0.0, 0.0); 4];
        for (c, o) in out.iter_mut().enumerate() {
            *o = Complex64::new(self.d[c], 0.0)
                + (0..n).map(|i| self.cq[i] * x[i * 4 + c]).sum::<Complex64>();
        }
        Ok(out)
    }
}

fn singular(f: f64) -> KdsError {
    KdsError::invalid_input(
        "frequency response",
        format!("jωI − A is singular at f = {f} Hz (an undamped mode on the band)"),
    )
}

/// The slowest decay time 1/|Re λ| (s) among the modes of A that are not (numerically) at
/// zero — what a warm-up must outlast. The exact zero root (conserved fluid volume) is not
/// excited by the road.
pub fn slowest_decay_time(sys: &RideSystem) -> f64 {
    let lam = sys.a.complex_eigenvalues();
    let scale = lam.iter().map(|l| l.norm()).fold(0.0, f64::max);
    lam.iter()
        .filter(|l| l.norm() > 1e-9 * scale)
        .map(|l| 1.0 / l.re.abs().max(1e-300))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Params, Suspension};

    fn vkds() -> Model {
        Model::new(Suspension::Kds, Params::paper()).unwrap()
    }

    #[test]
    fn modal_and_hessenberg_responses_equal_a_dense_solve() {
        let sys = RideSystem::new(&vkds(), Some((0.8, 0.4))).unwrap();
        let modal = FrequencyResponse::new(&sys);
        let solve = FrequencyResponse::by_solve(&sys);
        assert!(modal.is_modal() && !solve.is_modal());
        let n = sys.a.nrows();
        let mut work = Vec::new();
        for (fr, f) in [0.2, 1.3, 11.0, 70.0, 1700.0]
            .into_iter()
            .flat_map(|f| [(&modal, f), (&solve, f)])
        {
            let s = Complex64::new(0.0, 2.0 * PI * f);
            let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                (if i == j { s } else { Complex64::new(0.0, 0.0) }) - sys.a[(i, j)]
            });
            let b = DMatrix::<Complex64>::from_fn(n, 4, |i, k| sys.b[(i, k)].into());
            let x = m.lu().solve(&b).unwrap();
            let h = fr.at(f, &mut work).unwrap();
            for k in 0..4 {
                let dense: Complex64 =
                    (0..n).map(|i| sys.c[i] * x[(i, k)]).sum::<Complex64>() + sys.d[k];
                assert!(
                    (h[k] - dense).norm() < 1e-8 * dense.norm().max(1e-12),
                    "{f} {k}"
                );
            }
        }
    }

    #[test]
    fn a_defective_a_takes_the_solve() {
        // A Jordan block (one eigenvector) driven by the four inputs.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 4, &[0.0, 1.0, 0.0, 0.5, 1.0, 0.0, 2.0, 0.0]);
        let sys = RideSystem {
            a,
            b,
            c: vec![1.0, -0.5],
            d: [0.0; 4],
            wheelbase: 2.0,
        };
        let fr = FrequencyResponse::new(&sys);
        assert!(!fr.is_modal());
        let h = fr.at(0.3, &mut Vec::new()).unwrap();
        // H = c (sI − A)⁻¹ B with (sI − A)⁻¹ = [[1/(s+1), 1/(s+1)²], [0, 1/(s+1)]].
        let s = Complex64::new(0.0, 2.0 * PI * 0.3);
        let (p, q) = (1.0 / (s + 1.0), 1.0 / ((s + 1.0) * (s + 1.0)));
        let want = [q - 0.5 * p, p, 2.0 * q - p, 0.5 * p];
        for (got, want) in h.iter().zip(want) {
            assert!((got - want).norm() < 1e-14, "{got} vs {want}");
        }
    }
}
