//! The linear model in discrete time: matrix exponential and exact discretization.
//!
//! For ẋ = A x + B u with u linear between samples (first-order hold) or constant (zero-order
//! hold), x_{k+1} = Φ x_k + Γ₀ u_k + Γ₁ (u_{k+1} − u_k) is exact for any dt: one matvec a step,
//! whatever the stiffness. The VKDS matrix mixes Pa, m and m³/s, so it is balanced by a diagonal
//! similarity (powers of two, no rounding) before the exponential and the eigen-decomposition
//! ([`Eigen`], with the condition number of its eigenvectors: the frequency-domain work is built
//! on it when it is well conditioned).

use crate::error::{KdsError, Result};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// How the input behaves between two samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// Piecewise constant.
    Zero,
    /// Piecewise linear between samples.
    FirstOrder,
}

/// Diagonal d such that D⁻¹ A D has rows and columns of comparable norm (EISPACK `balanc`
/// without permutations, radix 2 so the scaling is exact).
pub fn balance(a: &DMatrix<f64>) -> DVector<f64> {
    let n = a.nrows();
    // Column-major: column i is m[i n .. (i + 1) n], row i is every n-th entry from i.
    let mut m = a.as_slice().to_vec();
    let mut d = DVector::from_element(n, 1.0);
    const RADIX: f64 = 2.0;
    for _sweep in 0..200 {
        let mut converged = true;
        for i in 0..n {
            // Off-diagonal sums of column and row i, in four interleaved partial sums (not
            // one chain of n dependent additions).
            let (mut pc, mut pr) = ([0.0; 4], [0.0; 4]);
            for j in (0..n).filter(|&j| j != i) {
                pc[j % 4] += m[i * n + j].abs();
                pr[j % 4] += m[j * n + i].abs();
            }
            let c = (pc[0] + pc[1]) + (pc[2] + pc[3]);
            let r = (pr[0] + pr[1]) + (pr[2] + pr[3]);
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut c2, mut f) = (c, 1.0);
            let s = c + r;
            while c2 < r / RADIX {
                f *= RADIX;
                c2 *= RADIX * RADIX;
            }
            while c2 >= r * RADIX {
                f /= RADIX;
                c2 /= RADIX * RADIX;
            }
            if (c2 + r) / f < 0.95 * s {
                converged = false;
                d[i] *= f;
                // f is a power of two: its reciprocal, and every product, are exact.
                let inv = 1.0 / f;
                for j in 0..n {
                    m[j * n + i] *= inv;
                }
                for v in &mut m[i * n..(i + 1) * n] {
                    *v *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// Largest condition number κ₁(V) = ‖V‖₁ ‖V⁻¹‖₁ (V with unit columns, balanced coordinates) for
/// which a result is built on the eigen-decomposition (the modal frequency response, log|det|
/// from the eigenvalues): the rounding error of a modal sum is about ε κ(V) of its largest term,
/// 2.2e-16 × 1e5 ≈ 2e-11, inside the 1e-10 to which those results must equal the LU ones. The
/// paper vehicles have κ ≈ 1e1–1e3; a nearly defective A (the double root at 0 of zero
/// springs) has κ → ∞ and takes the LU path.
pub const MAX_EIGENVECTOR_CONDITION: f64 = 1e5;

/// The eigen-decomposition of a real square matrix after balancing: A = D V Λ V⁻¹ D⁻¹ (faer's
/// real Schur based solver), V with unit columns, and the LU factors of V, through which
/// vectors are taken to modal coordinates (V⁻¹ is never formed unless asked for).
#[derive(Clone, Debug)]
pub struct Eigen {
    pub values: Vec<Complex64>,
    /// V of the balanced D⁻¹ A D, unit 2-norm columns.
    pub vectors: DMatrix<Complex64>,
    /// The balancing D (powers of two).
    pub scale: DVector<f64>,
    /// κ₁(V) = ‖V‖₁ ‖V⁻¹‖₁ (∞ when V is singular).
    pub condition: f64,
    /// LU of V (None when V is numerically singular).
    factors: Option<ComplexLu>,
}

impl Eigen {
    pub fn new(a: &DMatrix<f64>) -> Result<Self> {
        Self::with_balance(a, balance(a))
    }

    /// The decomposition of D⁻¹ A D for a balancing `scale` D already computed (by
    /// [`balance`]; a caller that also needs it elsewhere computes it once).
    pub fn with_balance(a: &DMatrix<f64>, scale: DVector<f64>) -> Result<Self> {
        let n = a.nrows();
        let failed = |reason: String| KdsError::Convergence {
            region: "eigen-decomposition".into(),
            reason,
        };
        if a.iter().any(|v| !v.is_finite()) {
            return Err(failed("the matrix has a NaN or Inf entry".into()));
        }
        let ab = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] * scale[j] / scale[i]);
        let evd = faer::linalg::solvers::Eigen::new_from_real(ab.as_ref())
            .map_err(|e| failed(format!("{e:?}")))?;
        let (u, s) = (evd.U(), evd.S());
        let mut vectors = DMatrix::<Complex64>::from_fn(n, n, |i, j| u[(i, j)]);
        for mut col in vectors.column_iter_mut() {
            // The entries are O(1) (faer's vectors are normalized): no scaled sum needed.
            let norm = col.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            if norm > 0.0 && norm.is_finite() {
                col /= Complex64::new(norm, 0.0);
            }
        }
        let factors = ComplexLu::new(n, vectors.as_slice().to_vec());
        let condition = match &factors {
            Some(lu) => {
                let norm1_v = vectors
                    .column_iter()
                    // Unit columns: |z|² neither overflows nor matters when it underflows.
                    .map(|c| c.iter().map(|z| z.norm_sqr().sqrt()).sum::<f64>())
                    .fold(0.0, f64::max);
                let norm1_w = lu.inverse_norm1();
                if norm1_w.is_finite() {
                    norm1_v * norm1_w
                } else {
                    f64::INFINITY
                }
            }
            None => f64::INFINITY,
        };
        Ok(Eigen {
            values: (0..n).map(|k| s.column_vector()[k]).collect(),
            vectors,
            scale,
            condition,
            factors,
        })
    }

    /// V⁻¹ D⁻¹ x: the modal coordinates of a vector `x` of the original (unbalanced) state,
    /// by one solve with the LU of V (None when V is singular).
    pub fn modal_coordinates(&self, x: &[f64]) -> Option<Vec<Complex64>> {
        let lu = self.factors.as_ref()?;
        let mut y: Vec<Complex64> = x
            .iter()
            .zip(self.scale.iter())
            .map(|(xi, di)| Complex64::new(xi / di, 0.0))
            .collect();
        lu.solve(&mut y);
        Some(y)
    }

    /// c D V: a row `c` of the original state's output, per mode.
    pub fn modal_output(&self, c: &[f64]) -> Vec<Complex64> {
        self.vectors
            .column_iter()
            .map(|v| {
                v.iter()
                    .zip(c.iter().zip(self.scale.iter()))
                    .map(|(vi, (ci, di))| vi * (ci * di))
                    .sum()
            })
            .collect()
    }

    /// V⁻¹ (None when V is singular), for a caller that needs every row of it.
    pub fn inverse(&self) -> Option<DMatrix<Complex64>> {
        self.factors.as_ref().map(ComplexLu::inverse)
    }

    /// One eigenvalue per complex pair (its Im > 0 member) and each real one, as (index,
    /// whether it stands for a pair); None when some Im < 0 eigenvalue has no conjugate (not a
    /// real matrix's spectrum, to rounding).
    pub fn representatives(&self) -> Option<Vec<(usize, bool)>> {
        let lam = &self.values;
        let real = |l: &Complex64| l.im.abs() <= 1e-12 * l.norm();
        let reps: Vec<(usize, bool)> = (0..lam.len())
            .filter(|&k| real(&lam[k]) || lam[k].im > 0.0)
            .map(|k| (k, !real(&lam[k])))
            .collect();
        let paired = (0..lam.len())
            .filter(|&k| !real(&lam[k]) && lam[k].im < 0.0)
            .all(|k| {
                reps.iter()
                    .any(|&(j, _)| (lam[j] - lam[k].conj()).norm() <= 1e-10 * lam[k].norm())
            });
        let pairs = reps.iter().filter(|r| r.1).count();
        (paired && reps.len() + pairs == lam.len()).then_some(reps)
    }

    /// Whether the eigenvector basis is good enough to compute with
    /// (κ₁(V) ≤ [`MAX_EIGENVECTOR_CONDITION`]).
    pub fn is_well_conditioned(&self) -> bool {
        self.condition <= MAX_EIGENVECTOR_CONDITION
    }
}

/// LU factors with partial pivoting of a complex square matrix (column-major), for the few
/// solves the modal forms need (nalgebra's inverse of a 32 × 32 V cost 5× the solves).
#[derive(Clone, Debug)]
struct ComplexLu {
    n: usize,
    /// L (unit diagonal, below) and U (on and above), column-major.
    lu: Vec<Complex64>,
    /// Row k was swapped with row `swaps[k]` at step k (LAPACK's ipiv).
    swaps: Vec<usize>,
}

impl ComplexLu {
    /// Factor the n × n column-major `a`; None when a pivot is zero or not finite.
    fn new(n: usize, mut a: Vec<Complex64>) -> Option<Self> {
        let mut swaps = vec![0; n];
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| a[k * n + i].norm_sqr().total_cmp(&a[k * n + j].norm_sqr()))?;
            swaps[k] = p;
            if p != k {
                for j in 0..n {
                    a.swap(j * n + k, j * n + p);
                }
            }
            let pivot = a[k * n + k];
            if !(pivot.norm_sqr() > 0.0 && pivot.re.is_finite() && pivot.im.is_finite()) {
                return None;
            }
            let inv = pivot.inv();
            for l in &mut a[k * n + k + 1..(k + 1) * n] {
                *l *= inv;
            }
            for j in k + 1..n {
                let (left, right) = a.split_at_mut(j * n);
                let u_kj = right[k];
                let l_col = &left[k * n + k + 1..(k + 1) * n];
                for (x, l) in right[k + 1..n].iter_mut().zip(l_col) {
                    *x -= l * u_kj;
                }
            }
        }
        Some(ComplexLu { n, lu: a, swaps })
    }

    /// x ← V⁻¹ x.
    fn solve(&self, x: &mut [Complex64]) {
        let n = self.n;
        for (k, &p) in self.swaps.iter().enumerate() {
            x.swap(k, p);
        }
        for k in 0..n {
            let xk = x[k];
            for (xi, l) in x[k + 1..n]
                .iter_mut()
                .zip(&self.lu[k * n + k + 1..(k + 1) * n])
            {
                *xi -= l * xk;
            }
        }
        for k in (0..n).rev() {
            x[k] /= self.lu[k * n + k];
            let xk = x[k];
            for (xi, u) in x[..k].iter_mut().zip(&self.lu[k * n..k * n + k]) {
                *xi -= u * xk;
            }
        }
    }

    /// V⁻¹ as (Re, Im), row-major: the n right-hand sides of P I at once, by row operations
    /// along contiguous rows of split real and imaginary parts (they vectorize; n solves of
    /// one complex vector each do not).
    fn inverse_split(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let (mut re, mut im) = (vec![0.0; n * n], vec![0.0; n * n]);
        for i in 0..n {
            re[i * n + i] = 1.0;
        }
        for (k, &p) in self.swaps.iter().enumerate() {
            if p != k {
                for j in 0..n {
                    re.swap(k * n + j, p * n + j);
                }
            }
        }
        // A row of (re, im) −= m · row k.
        fn update(re: &mut [f64], im: &mut [f64], k_re: &[f64], k_im: &[f64], m: Complex64) {
            for (((xr, xi), &ar), &ai) in re.iter_mut().zip(im.iter_mut()).zip(k_re).zip(k_im) {
                *xr -= m.re * ar - m.im * ai;
                *xi -= m.re * ai + m.im * ar;
            }
        }
        // Forward: X ← L⁻¹ X, row k done before the rows below it.
        for k in 0..n {
            let (top_re, low_re) = re.split_at_mut((k + 1) * n);
            let (top_im, low_im) = im.split_at_mut((k + 1) * n);
            let (k_re, k_im) = (&top_re[k * n..], &top_im[k * n..]);
            let multipliers = &self.lu[k * n + k + 1..(k + 1) * n];
            for ((row_re, row_im), &l) in low_re
                .chunks_exact_mut(n)
                .zip(low_im.chunks_exact_mut(n))
                .zip(multipliers)
            {
                update(row_re, row_im, k_re, k_im, l);
            }
        }
        // Back: X ← U⁻¹ X, from the last row up.
        for k in (0..n).rev() {
            let inv = self.lu[k * n + k].inv();
            let (top_re, low_re) = re.split_at_mut(k * n);
            let (top_im, low_im) = im.split_at_mut(k * n);
            let (k_re, k_im) = (&mut low_re[..n], &mut low_im[..n]);
            for (xr, xi) in k_re.iter_mut().zip(k_im.iter_mut()) {
                let (a, b) = (*xr, *xi);
                *xr = inv.re * a - inv.im * b;
                *xi = inv.re * b + inv.im * a;
            }
            let above = &self.lu[k * n..k * n + k];
            for ((row_re, row_im), &u) in top_re
                .chunks_exact_mut(n)
                .zip(top_im.chunks_exact_mut(n))
                .zip(above)
            {
                update(row_re, row_im, k_re, k_im, u);
            }
        }
        (re, im)
    }

    /// ‖V⁻¹‖₁ (exact: the largest column sum of |V⁻¹|).
    fn inverse_norm1(&self) -> f64 {
        let n = self.n;
        let (re, im) = self.inverse_split();
        let mut sums = vec![0.0; n];
        for (row_re, row_im) in re.chunks_exact(n).zip(im.chunks_exact(n)) {
            for ((s, &a), &b) in sums.iter_mut().zip(row_re).zip(row_im) {
                *s += (a * a + b * b).sqrt();
            }
        }
        sums.into_iter().fold(0.0, f64::max)
    }

    /// V⁻¹.
    fn inverse(&self) -> DMatrix<Complex64> {
        let n = self.n;
        let (re, im) = self.inverse_split();
        DMatrix::from_fn(n, n, |i, j| Complex64::new(re[i * n + j], im[i * n + j]))
    }
}

/// e^A by scaling and squaring with the [13/13] Padé approximant (Higham 2005), after balancing.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if a.iter().any(|v| !v.is_finite()) {
        return Err(KdsError::invalid_input(
            "matrix exponential",
            "matrix has a NaN or Inf entry",
        ));
    }
    let d = balance(a);
    let mut m = a.clone();
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] *= d[j] / d[i];
        }
    }
    let mut e = pade13_expm(&m)?;
    for i in 0..n {
        for j in 0..n {
            e[(i, j)] *= d[i] / d[j];
        }
    }
    Ok(e)
}

fn pade13_expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    const B: [f64; 14] = [
        64764752532480000.0,
        32382376266240000.0,
        7771770303897600.0,
        1187353796428800.0,
        129060195264000.0,
        10559470521600.0,
        670442572800.0,
        33522128640.0,
        1323241920.0,
        40840800.0,
        960960.0,
        16380.0,
        182.0,
        1.0,
    ];
    const THETA_13: f64 = 5.371920351148152;
    let n = a.nrows();
    let norm1 = (0..n)
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm1 > THETA_13 {
        (norm1 / THETA_13).log2().ceil() as i32
    } else {
        0
    };
    let a = a / 2f64.powi(squarings);
    let id = DMatrix::<f64>::identity(n, n);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_inner = &a6 * (B[13] * &a6 + B[11] * &a4 + B[9] * &a2)
        + B[7] * &a6
        + B[5] * &a4
        + B[3] * &a2
        + B[1] * &id;
    let u = &a * u_inner;
    let v = &a6 * (B[12] * &a6 + B[10] * &a4 + B[8] * &a2)
        + B[6] * &a6
        + B[4] * &a4
        + B[2] * &a2
        + B[0] * &id;
    let mut r = (&v - &u).lu().solve(&(&v + &u)).ok_or_else(|| {
        KdsError::invalid_input("matrix exponential", "Padé denominator is singular")
    })?;
    for _ in 0..squarings {
        r = &r * &r;
    }
    if r.iter().any(|v| !v.is_finite()) {
        return Err(KdsError::invalid_input(
            "matrix exponential",
            "overflowed (is dt far beyond the slowest growth time of an unstable system?)",
        ));
    }
    Ok(r)
}

/// The exact discrete-time model x_{k+1} = Φ x_k + Γ₀ u_k + Γ₁ (u_{k+1} − u_k).
#[derive(Clone, Debug)]
pub struct Discretized {
    pub dt: f64,
    pub hold: Hold,
    pub phi: DMatrix<f64>,
    pub gamma0: DMatrix<f64>,
    /// Zero for a zero-order hold.
    pub gamma1: DMatrix<f64>,
}

impl Discretized {
    /// Discretize ẋ = A x + B u with step `dt` from the exponential of the augmented matrix
    /// [[A, B, 0], [0, 0, I], [0, 0, 0]] dt (input, then input rate, as extra states).
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64, hold: Hold) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(KdsError::invalid_input(
                "dt",
                format!("must be finite and > 0 s, got {dt}"),
            ));
        }
        let (n, m) = (a.nrows(), b.ncols());
        if a.ncols() != n || b.nrows() != n {
            return Err(KdsError::invalid_input(
                "A, B",
                format!("shapes {:?} and {:?} do not match", a.shape(), b.shape()),
            ));
        }
        let size = n + 2 * m;
        let mut aug = DMatrix::zeros(size, size);
        aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
        aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
        for k in 0..m {
            aug[(n + k, n + m + k)] = dt;
        }
        let e = expm(&aug)?;
        let phi = e.view((0, 0), (n, n)).into_owned();
        let gamma0 = e.view((0, n), (n, m)).into_owned();
        // The third block multiplies the input rate (u_{k+1} − u_k)/dt, so Γ₁ = block / dt.
        let gamma1 = match hold {
            Hold::FirstOrder => e.view((0, n + m), (n, m)).into_owned() / dt,
            Hold::Zero => DMatrix::zeros(n, m),
        };
        Ok(Discretized {
            dt,
            hold,
            phi,
            gamma0,
            gamma1,
        })
    }

    /// One exact step: `out` = Φ x + Γ₀ u0 + Γ₁ (u1 − u0).
    pub fn step(&self, x: &[f64], u0: &[f64], u1: &[f64], out: &mut [f64]) {
        let (n, m) = (self.phi.nrows(), self.gamma0.ncols());
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let mut acc = 0.0;
            for (j, xj) in x.iter().enumerate().take(n) {
                acc += self.phi[(i, j)] * xj;
            }
            for k in 0..m {
                acc += self.gamma0[(i, k)] * u0[k] + self.gamma1[(i, k)] * (u1[k] - u0[k]);
            }
            *o = acc;
        }
    }
}

// ---- φ-functions (exponential integrators) ---------------------------------------------------

/// [φ_0(X), φ_1(X), …, φ_p(X)].
pub type PhiSet = Vec<DMatrix<f64>>;

/// e^X and the φ-functions φ_k(X) = Σ_j X^j / (j + k)! (φ_0 = e^X) that exponential integrators
/// weight their stages with: [φ_0(hA), …, φ_p(hA)] and the same at h/2, as (full, half).
///
/// Scaling and modified squaring (Skaflestad & Wright, "The scaling and modified squaring method
/// for matrix functions related to the exponential", Appl. Numer. Math. 59, 2009): after
/// balancing (exact powers of two), Y = hA / 2^s with ‖Y‖₁ ≤ 1/2, φ_p(Y) by its Taylor series
/// (degree 13: truncation below 1e-17), the lower φ_k by φ_{k−1} = Y φ_k + I/(k−1)! (no
/// cancellation, unlike X⁻¹(φ_{k−1} − I/(k−1)!), which loses everything on a slow mode), then
/// s doublings φ_k(2Y) = 2^{−k} [e^Y φ_k(Y) + Σ_{j=1..k} φ_j(Y)/(k−j)!]. At least one doubling is
/// done, so the h/2 set is the one before the last.
pub fn phi_functions(a: &DMatrix<f64>, h: f64, p: usize) -> Result<(PhiSet, PhiSet)> {
    let n = a.nrows();
    if !(h.is_finite() && h > 0.0) {
        return Err(KdsError::invalid_input(
            "step",
            format!("must be finite and > 0 s, got {h}"),
        ));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(KdsError::invalid_input(
            "phi functions",
            "matrix has a NaN or Inf entry",
        ));
    }
    let d = balance(a);
    let x = DMatrix::from_fn(n, n, |i, j| h * a[(i, j)] * d[j] / d[i]);
    let norm1 = (0..n)
        .map(|j| x.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    const THETA: f64 = 0.5;
    const DEGREE: usize = 13;
    let squarings = if norm1 > THETA {
        ((norm1 / THETA).log2().ceil() as i32).max(1)
    } else {
        1
    };
    let y = &x / 2f64.powi(squarings);
    let id = DMatrix::<f64>::identity(n, n);
    let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
    // φ_p(Y) by Horner, then down to φ_0.
    let mut top = &id / fact(DEGREE + p);
    for j in (0..DEGREE).rev() {
        top = &y * top + &id / fact(j + p);
    }
    let mut phi = vec![top];
    for k in (1..=p).rev() {
        let lower = &y * &phi[0] + &id / fact(k - 1);
        phi.insert(0, lower);
    }
    let mut half = phi.clone();
    for _ in 0..squarings {
        half = phi.clone();
        let e = &half[0];
        phi[0] = e * e;
        for k in 1..=p {
            let mut acc = e * &half[k];
            for (j, phi_j) in half.iter().enumerate().take(k + 1).skip(1) {
                acc += phi_j / fact(k - j);
            }
            phi[k] = acc / 2f64.powi(k as i32);
        }
    }
    let unbalance = |m: &mut DMatrix<f64>| {
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] *= d[i] / d[j];
            }
        }
    };
    for m in phi.iter_mut().chain(half.iter_mut()) {
        unbalance(m);
    }
    if phi.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
        return Err(KdsError::invalid_input(
            "phi functions",
            "overflowed (is the step far beyond the slowest growth time of an unstable system?)",
        ));
    }
    Ok((phi, half))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_generator_is_cos_sin() {
        let w = 7.3;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
        let e = expm(&a).unwrap();
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-13);
        assert!((e[(0, 1)] - w.sin()).abs() < 1e-13);
        assert!((e[(1, 0)] + w.sin()).abs() < 1e-13);
    }

    #[test]
    fn expm_survives_bad_scaling() {
        // A similarity with scales 1e-6 .. 1e6 must not change the answer.
        let a0 = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.5, -3.0, -0.2, 1.0, 0.3, -1.0, -2.0]);
        let s = DVector::from_vec(vec![1e-6, 1.0, 1e6]);
        let mut a = a0.clone();
        for i in 0..3 {
            for j in 0..3 {
                a[(i, j)] *= s[i] / s[j];
            }
        }
        let (e0, e) = (expm(&a0).unwrap(), expm(&a).unwrap());
        for i in 0..3 {
            for j in 0..3 {
                let back = e[(i, j)] * s[j] / s[i];
                assert!((back - e0[(i, j)]).abs() < 1e-12 * (1.0 + e0[(i, j)].abs()));
            }
        }
    }

    #[test]
    fn eigen_reconstructs_a_and_flags_a_defective_matrix() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2e3, 0.0, -3e-3, -0.2, 1.0, 0.0, -1.0, -2.0]);
        let eig = Eigen::new(&a).unwrap();
        assert!(eig.is_well_conditioned());
        let w = eig.inverse().unwrap();
        let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(eig.values.clone()));
        let back = &eig.vectors * lam * &w;
        for i in 0..3 {
            for j in 0..3 {
                let want = a[(i, j)] * eig.scale[j] / eig.scale[i];
                assert!((back[(i, j)] - want).norm() < 1e-12 * (1.0 + want.abs()));
            }
        }
        // The LU solve equals V⁻¹ D⁻¹ x, and κ₁ is ‖V‖₁ ‖V⁻¹‖₁ of the explicit V V⁻¹ = I pair.
        let x = [0.3, -2.0, 7.5];
        let y = eig.modal_coordinates(&x).unwrap();
        let norm1 = |m: &DMatrix<Complex64>| {
            (0..3)
                .map(|j| (0..3).map(|i| m[(i, j)].norm()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let identity = &eig.vectors * &w;
        for i in 0..3 {
            let want: Complex64 = (0..3).map(|j| w[(i, j)] * (x[j] / eig.scale[j])).sum();
            assert!((y[i] - want).norm() < 1e-13 * (1.0 + want.norm()), "{i}");
            for j in 0..3 {
                let delta = if i == j { 1.0 } else { 0.0 };
                assert!((identity[(i, j)] - delta).norm() < 1e-14);
            }
        }
        let kappa = norm1(&eig.vectors) * norm1(&w);
        assert!(
            (eig.condition / kappa - 1.0).abs() < 1e-12,
            "{} {kappa}",
            eig.condition
        );
        // A Jordan block has one eigenvector: κ(V) is enormous or infinite.
        let jordan = DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -1.0]);
        assert!(!Eigen::new(&jordan).unwrap().is_well_conditioned());
    }

    #[test]
    fn balancing_evens_out_row_and_column_norms() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1e8, 1e-8, 1.0]);
        let d = balance(&a);
        let off = a[(0, 1)] * d[1] / d[0];
        assert!(off > 0.1 && off < 10.0, "balanced off-diagonal {off}");
    }

    #[test]
    fn first_order_hold_is_exact_for_a_ramp() {
        // ẋ = −x + u, u = t: x(t) = t − 1 + e^{−t} from x(0) = 0.
        let a = DMatrix::from_element(1, 1, -1.0);
        let b = DMatrix::from_element(1, 1, 1.0);
        let dt = 0.37;
        let disc = Discretized::new(&a, &b, dt, Hold::FirstOrder).unwrap();
        let mut x = [0.0];
        let mut out = [0.0];
        for k in 0..10 {
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            disc.step(&x, &[t0], &[t1], &mut out);
            x = out;
        }
        let t = 10.0 * dt;
        assert!((x[0] - (t - 1.0 + (-t).exp())).abs() < 1e-13);
    }

    #[test]
    fn phi_functions_match_the_augmented_exponential() {
        // exp [[hA, I, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]] holds e^{hA}, φ1, φ2, φ3
        // in its first block row: an independent derivation through `expm`.
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[-1.0, 200.0, 0.5, -300.0, -0.2, 1e3, 0.3, -1e3, -2.0],
        );
        let h = 0.05;
        let (full, half) = phi_functions(&a, h, 3).unwrap();
        for (set, step) in [(&full, h), (&half, h / 2.0)] {
            let mut aug = DMatrix::zeros(12, 12);
            aug.view_mut((0, 0), (3, 3)).copy_from(&(&a * step));
            for k in 0..3 {
                aug.view_mut((3 * k, 3 * k + 3), (3, 3))
                    .fill_with_identity();
            }
            let e = expm(&aug).unwrap();
            for (k, m) in set.iter().enumerate() {
                let want = e.view((0, 3 * k), (3, 3));
                let scale = want.iter().map(|v| v.abs()).fold(0.0, f64::max);
                let diff = (m - want).iter().map(|v| v.abs()).fold(0.0, f64::max);
                assert!(
                    diff < 1e-11 * scale,
                    "phi_{k} at {step}: {diff:e} of {scale:e}"
                );
            }
        }
    }

    #[test]
    fn phi_functions_of_a_scalar_are_the_closed_forms() {
        // φ1(z) = (e^z − 1)/z, φ2 = (e^z − 1 − z)/z², φ3 = (e^z − 1 − z − z²/2)/z³.
        let z: f64 = -3.7;
        let a = DMatrix::from_element(1, 1, z);
        let (full, _) = phi_functions(&a, 1.0, 3).unwrap();
        let want = [
            z.exp(),
            z.exp_m1() / z,
            (z.exp_m1() - z) / (z * z),
            (z.exp_m1() - z - z * z / 2.0) / (z * z * z),
        ];
        for (k, w) in want.iter().enumerate() {
            assert!((full[k][(0, 0)] - w).abs() < 1e-14 * w.abs(), "phi_{k}");
        }
        // A slow mode (z → 0) keeps full accuracy: φ_k(0) = 1/k!.
        let z = 1e-9;
        let (full, _) = phi_functions(&DMatrix::from_element(1, 1, z), 1.0, 3).unwrap();
        // φ_k(z) = 1/k! + z/(k+1)! + O(z²).
        for (k, w) in [1.0 + z, 1.0 + z / 2.0, 0.5 + z / 6.0, 1.0 / 6.0 + z / 24.0]
            .iter()
            .enumerate()
        {
            assert!((full[k][(0, 0)] - w).abs() < 1e-15 * w, "phi_{k} near 0");
        }
    }
}
