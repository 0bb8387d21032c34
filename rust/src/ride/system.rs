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
        let solve = HessenbergResponse::new(sys);
        let modal = Residues::new(sys).filter(|r| r.agrees_with(&solve));
        FrequencyResponse { solve, modal }
    }

    /// The Hessenberg solve alone, whatever A (the reference the modal sum is checked against).
    pub fn by_solve(sys: &RideSystem) -> Self {
        FrequencyResponse {
            solve: HessenbergResponse::new(sys),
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
                let mut h = [[Complex64::new(0.0, 0.0); 4]; 1];
                modal.at_many(&[f], &mut h)?;
                Ok(h[0])
            }
            None => self.solve.at(f, work),
        }
    }

    /// The responses at [`BATCH`] frequencies at once (the modal sum runs them in lanes).
    #[inline]
    pub fn at_batch(
        &self,
        f: &[f64; BATCH],
        work: &mut Vec<Complex64>,
    ) -> Result<[[Complex64; 4]; BATCH]> {
        let mut h = [[Complex64::new(0.0, 0.0); 4]; BATCH];
        match &self.modal {
            Some(modal) => modal.at_many(f, &mut h)?,
            None => {
                for (hk, &fk) in h.iter_mut().zip(f) {
                    *hk = self.solve.at(fk, work)?;
                }
            }
        }
        Ok(h)
    }
}

/// The residues r_{k,c} = (c V)_k (V⁻¹ B)_{k,c} and poles λ_k of H, structure of arrays. A
/// conjugate pair is one term: r/(s − λ) + r̄/(s − λ̄) = (2 Re r · s − 2 Re(r λ̄)) /
/// (s² − 2 Re λ · s + |λ|²), one reciprocal for both.
struct Residues {
    /// Real poles and their residues r_{k,c} at 4 k + c.
    real_lam: Vec<f64>,
    real_r_re: Vec<f64>,
    real_r_im: Vec<f64>,
    /// Pairs: |λ|², 2 Re λ, and per input −2 Re(r λ̄), 2 Re r at 4 k + c.
    pair_norm: Vec<f64>,
    pair_twice_re: Vec<f64>,
    pair_alpha: Vec<f64>,
    pair_beta: Vec<f64>,
    d: [f64; 4],
}

impl Residues {
    /// The residue form of `sys`, or None when A has no well-conditioned eigenvector basis
    /// (κ₁(V) above [`crate::linear::MAX_EIGENVECTOR_CONDITION`]) or its spectrum is not in
    /// conjugate pairs.
    fn new(sys: &RideSystem) -> Option<Self> {
        let n = sys.a.nrows();
        let eig = Eigen::new(&sys.a).ok().filter(Eigen::is_well_conditioned)?;
        let (v, w, scale) = (&eig.vectors, eig.inverse.as_ref()?, &eig.scale);
        let mut res = Residues {
            real_lam: Vec::new(),
            real_r_re: Vec::new(),
            real_r_im: Vec::new(),
            pair_norm: Vec::new(),
            pair_twice_re: Vec::new(),
            pair_alpha: Vec::new(),
            pair_beta: Vec::new(),
            d: sys.d,
        };
        for (k, pair) in eig.representatives()? {
            // In balanced coordinates: c D and D⁻¹ B.
            let cv: Complex64 = (0..n).map(|i| v[(i, k)] * (sys.c[i] * scale[i])).sum();
            let lam = eig.values[k];
            if pair {
                res.pair_norm.push(lam.norm_sqr());
                res.pair_twice_re.push(2.0 * lam.re);
            } else {
                res.real_lam.push(lam.re);
            }
            for c in 0..4 {
                let wb: Complex64 = (0..n).map(|i| w[(k, i)] * (sys.b[(i, c)] / scale[i])).sum();
                let r = cv * wb;
                if pair {
                    res.pair_alpha.push(-2.0 * (r * lam.conj()).re);
                    res.pair_beta.push(2.0 * r.re);
                } else {
                    res.real_r_re.push(r.re);
                    res.real_r_im.push(r.im);
                }
            }
        }
        Some(res)
    }

    /// H at the frequencies `f` (at most [`BATCH`]) into `out`: per pole, the frequencies in
    /// lanes (one reciprocal and 4 complex products each), so the loop vectorizes.
    #[inline]
    fn at_many<const K: usize>(&self, f: &[f64; K], out: &mut [[Complex64; 4]; K]) -> Result<()> {
        let omega: [f64; K] = std::array::from_fn(|l| 2.0 * PI * f[l]);
        let mut h_re = [[0.0; K]; 4];
        let mut h_im = [[0.0; K]; 4];
        let reals = self
            .real_r_re
            .chunks_exact(4)
            .zip(self.real_r_im.chunks_exact(4));
        for (lr, (rr, ri)) in self.real_lam.iter().zip(reals) {
            for l in 0..K {
                // 1 / (jω − λ) = (a − j b) / (a² + b²), a + j b = jω − λ.
                let (a, b) = (-lr, omega[l]);
                let inv = 1.0 / (a * a + b * b);
                let (qr, qi) = (a * inv, -b * inv);
                for c in 0..4 {
                    h_re[c][l] += rr[c] * qr - ri[c] * qi;
                    h_im[c][l] += rr[c] * qi + ri[c] * qr;
                }
            }
        }
        let pairs = self.pair_norm.iter().zip(&self.pair_twice_re);
        let numerators = self
            .pair_alpha
            .chunks_exact(4)
            .zip(self.pair_beta.chunks_exact(4));
        for ((norm, twice_re), (alpha, beta)) in pairs.zip(numerators) {
            for l in 0..K {
                // 1 / (|λ|² − ω² − j 2 Re λ ω), then times (α + j β ω) per input.
                let (a, b) = (norm - omega[l] * omega[l], -twice_re * omega[l]);
                let d2 = a * a + b * b;
                // Far above every pole (ω² overflows) the term is 0, not ∞ · 0.
                let inv = if d2.is_finite() { 1.0 / d2 } else { 0.0 };
                let (qr, qi) = if d2.is_finite() {
                    (a * inv, -b * inv)
                } else {
                    (0.0, 0.0)
                };
                for c in 0..4 {
                    let (nr, ni) = (alpha[c], beta[c] * omega[l]);
                    h_re[c][l] += nr * qr - ni * qi;
                    h_im[c][l] += nr * qi + ni * qr;
                }
            }
        }
        for (l, o) in out.iter_mut().enumerate() {
            *o = std::array::from_fn(|c| Complex64::new(self.d[c] + h_re[c][l], h_im[c][l]));
            if !o.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
                return Err(singular(f[l]));
            }
        }
        Ok(())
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
            let mut m = [[Complex64::new(0.0, 0.0); 4]; 1];
            let (Ok(()), Ok(h)) = (self.at_many(&[f], &mut m), solve.at(f, &mut work)) else {
                return false;
            };
            let m = m[0];
            for (a, b) in m.iter().zip(&h) {
                err = err.max((a - b).norm());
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
    fn new(sys: &RideSystem) -> Self {
        let n = sys.a.nrows();
        let scale = balance(&sys.a);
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
        work.clear();
        work.resize(n * (n + 4), Complex64::new(0.0, 0.0));
        let (t, x) = work.split_at_mut(n * n);
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                t[i * n + j] = Complex64::new(-self.h[i * n + j], 0.0);
            }
            t[i * n + i] += s;
            for k in 0..4 {
                x[i * 4 + k] = Complex64::new(self.qb[i * 4 + k], 0.0);
            }
        }
        // Gaussian elimination of the one subdiagonal entry per column, with row pivoting.
        for k in 0..n.saturating_sub(1) {
            if t[(k + 1) * n + k].norm_sqr() > t[k * n + k].norm_sqr() {
                for j in k..n {
                    t.swap(k * n + j, (k + 1) * n + j);
                }
                for c in 0..4 {
                    x.swap(k * 4 + c, (k + 1) * 4 + c);
                }
            }
            let pivot = t[k * n + k];
            if pivot.norm_sqr() == 0.0 {
                return Err(singular(f));
            }
            let m = t[(k + 1) * n + k] / pivot;
            for j in k + 1..n {
                let v = t[k * n + j];
                t[(k + 1) * n + j] -= m * v;
            }
            for c in 0..4 {
                let v = x[k * 4 + c];
                x[(k + 1) * 4 + c] -= m * v;
            }
        }
        for i in (0..n).rev() {
            let pivot = t[i * n + i];
            if pivot.norm_sqr() == 0.0 {
                return Err(singular(f));
            }
            for c in 0..4 {
                let mut acc = x[i * 4 + c];
                for j in i + 1..n {
                    acc -= t[i * n + j] * x[j * 4 + c];
                }
                x[i * 4 + c] = acc / pivot;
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
