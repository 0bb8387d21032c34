//! The ride system: the vertical acceleration of a body point as an output of the linear
//! model, its frequency response to the four wheel inputs, and its slowest decay.

use crate::error::{KdsError, Result};
use crate::linear::balance;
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

/// H(jω) of the output to each wheel input, from a balanced Hessenberg form of A.
pub struct FrequencyResponse {
    n: usize,
    /// Upper Hessenberg H = Qᵀ D⁻¹ A D Q, row-major.
    h: Vec<f64>,
    /// Qᵀ D⁻¹ B, row-major n × 4.
    qb: Vec<f64>,
    /// c D Q.
    cq: Vec<f64>,
    d: [f64; 4],
}

impl FrequencyResponse {
    pub fn new(sys: &RideSystem) -> Self {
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
        FrequencyResponse {
            n,
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            qb: (0..n * 4).map(|k| qb[(k / 4, k % 4)]).collect(),
            cq: cq.iter().copied().collect(),
            d: sys.d,
        }
    }

    /// [H_A, H_B, H_C, H_D](j 2π f). `work` is scratch of length ≥ n (n + 4) (reused).
    pub fn at(&self, f: f64, work: &mut Vec<Complex64>) -> Result<[Complex64; 4]> {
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
    fn hessenberg_response_equals_a_dense_solve() {
        let sys = RideSystem::new(&vkds(), Some((0.8, 0.4))).unwrap();
        let fr = FrequencyResponse::new(&sys);
        let n = sys.a.nrows();
        let mut work = Vec::new();
        for f in [0.2, 1.3, 11.0, 70.0] {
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
}
