//! The exact discrete step of the vehicle with its weighting filter: the dense form
//! ([`Stepper`], x' = Φ x + G₀ u_k + G₁ u_{k+1}), the modal form ([`ModalStepper`], O(n) per
//! step) and [`RideStepper`], which holds both and records the mean square of a run.

use super::system::RideSystem;
use super::weighting::Weighting;
use crate::linear::{balance, Discretized, Hold};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// One form of the exact step: its state, output and advance.
pub trait Propagator {
    /// The state carried from step to step (with any scratch the step needs).
    type State;
    /// The equilibrium start (all zeros).
    fn initial(&self) -> Self::State;
    /// y = output at the current state with the current input u.
    fn output(&self, state: &Self::State, u: &[f64; 4]) -> f64;
    /// One step, `uu` = [u_k, u_{k+1}].
    fn advance(&self, state: &mut Self::State, uu: &[f64; 8]);
}

/// Mean square of the output over samples `n_warm .. n_warm + n_rec` of a run from equilibrium
/// driven by the wheel inputs `z` (each at least n_warm + n_rec + 1 long).
pub fn mean_square<P: Propagator>(
    p: &P,
    z: &[Vec<f64>; 4],
    n_warm: usize,
    n_rec: usize,
) -> crate::Result<f64> {
    let [za, zb, zc, zd] = z;
    let mut state = p.initial();
    let mut uu = [0.0; 8];
    let mut sum = 0.0;
    for k in 0..n_warm + n_rec {
        if k % crate::interrupt::CHECK_EVERY == 0 {
            crate::interrupt::check()?;
        }
        let u = [za[k], zb[k], zc[k], zd[k]];
        if k >= n_warm {
            let y = p.output(&state, &u);
            sum += y * y;
        }
        uu[..4].copy_from_slice(&u);
        uu[4..].copy_from_slice(&[za[k + 1], zb[k + 1], zc[k + 1], zd[k + 1]]);
        p.advance(&mut state, &uu);
    }
    Ok(sum / n_rec as f64)
}

/// The discretized vehicle (+ weighting filter) with its output, in flat column-major form for
/// an allocation-free step x' = Φ x + G₀ u_k + G₁ u_{k+1} (G₀ = Γ₀ − Γ₁, G₁ = Γ₁).
pub struct Stepper {
    n: usize,
    phi: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    d: [f64; 4],
}

impl Stepper {
    /// Discretize the vehicle of `sys` with `weighting` appended, exactly (FOH), at step dt (s).
    pub fn new(sys: &RideSystem, weighting: Weighting, dt: f64) -> crate::Result<Self> {
        let (af, bf, cf, df) = weighting.state_space();
        let (nv, nf) = (sys.a.nrows(), af.nrows());
        let n = nv + nf;
        // Vehicle states then filter states; the filter is driven by y = c x + d u.
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 4);
        a.view_mut((0, 0), (nv, nv)).copy_from(&sys.a);
        b.view_mut((0, 0), (nv, 4)).copy_from(&sys.b);
        a.view_mut((nv, nv), (nf, nf)).copy_from(&af);
        for i in 0..nf {
            for j in 0..nv {
                a[(nv + i, j)] = bf[i] * sys.c[j];
            }
            for k in 0..4 {
                b[(nv + i, k)] = bf[i] * sys.d[k];
            }
        }
        // Output of the cascade: C_f x_f + D_f (c x + d u).
        let mut c: Vec<f64> = sys.c.iter().map(|v| df * v).collect();
        c.extend_from_slice(&cf);
        let d = sys.d.map(|v| df * v);
        let disc = Discretized::new(&a, &b, dt, Hold::FirstOrder)?;
        // Column-major: nalgebra's own storage order.
        let phi = disc.phi.as_slice().to_vec();
        let g0 = &disc.gamma0 - &disc.gamma1;
        let mut g = g0.as_slice().to_vec();
        g.extend_from_slice(disc.gamma1.as_slice());
        Ok(Stepper { n, phi, g, c, d })
    }

    /// Number of states (vehicle + filter).
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// y = c·x + d·u.
    #[inline]
    pub fn output(&self, x: &[f64], u: &[f64; 4]) -> f64 {
        let y: f64 = self.c.iter().zip(x).map(|(c, x)| c * x).sum();
        y + self.d.iter().zip(u).map(|(d, u)| d * u).sum::<f64>()
    }

    /// `out` = Φ x + G₀ u0 + G₁ u1; `uu` = [u0, u1].
    ///
    /// Column (axpy) order: out += Φ[:, j] x_j. The inner loop runs down a contiguous column,
    /// so it vectorizes without reassociating any sum (results are bit-reproducible).
    #[inline]
    pub fn step(&self, x: &[f64], uu: &[f64; 8], out: &mut [f64]) {
        let n = self.n;
        let out = &mut out[..n];
        out.fill(0.0);
        for (col, &ul) in self.g.chunks_exact(n).zip(uu.iter()) {
            for (o, gl) in out.iter_mut().zip(col) {
                *o += gl * ul;
            }
        }
        for (col, &xj) in self.phi.chunks_exact(n).zip(x.iter()) {
            for (o, p) in out.iter_mut().zip(col) {
                *o += p * xj;
            }
        }
    }
}

impl Propagator for Stepper {
    /// The state and the next one (swapped after each step).
    type State = (Vec<f64>, Vec<f64>);
    fn initial(&self) -> Self::State {
        (vec![0.0; self.n], vec![0.0; self.n])
    }
    #[inline]
    fn output(&self, state: &Self::State, u: &[f64; 4]) -> f64 {
        Stepper::output(self, &state.0, u)
    }
    #[inline]
    fn advance(&self, state: &mut Self::State, uu: &[f64; 8]) {
        let (x, next) = state;
        self.step(x, uu, next);
        std::mem::swap(x, next);
    }
}

/// The same step in modal coordinates: Φ = (D V) Λ (D V)⁻¹ (D the balancing of Φ), so a step
/// costs O(n) complex operations instead of an n × n matvec (≈ 4× fewer flops at n = 40).
/// Built only when the decomposition reproduces the dense step (checked on a test run);
/// otherwise `None` and the dense `Stepper` is used. Output y = Re(c̃ · z) + d u.
pub struct ModalStepper {
    n: usize,
    lam_re: Vec<f64>,
    lam_im: Vec<f64>,
    /// Modal input columns, 8 × n each (u_k then u_{k+1}).
    g_re: Vec<f64>,
    g_im: Vec<f64>,
    c_re: Vec<f64>,
    c_im: Vec<f64>,
    d: [f64; 4],
}

impl ModalStepper {
    /// The modal form of `dense`, or None when the eigen-decomposition does not reproduce it.
    pub fn new(dense: &Stepper) -> Option<Self> {
        let n = dense.n;
        let phi = DMatrix::from_column_slice(n, n, &dense.phi);
        let scale = balance(&phi);
        let pb = faer::Mat::<f64>::from_fn(n, n, |i, j| phi[(i, j)] * scale[j] / scale[i]);
        let evd = faer::linalg::solvers::Eigen::new_from_real(pb.as_ref()).ok()?;
        let (u, s) = (evd.U(), evd.S());
        let v = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
            let e = u[(i, j)];
            Complex64::new(e.re * scale[i], e.im * scale[i])
        });
        let w = v.clone().lu().try_inverse()?;
        let lam: Vec<Complex64> = (0..n)
            .map(|k| {
                let e = s.column_vector()[k];
                Complex64::new(e.re, e.im)
            })
            .collect();
        let mut g_re = vec![0.0; 8 * n];
        let mut g_im = vec![0.0; 8 * n];
        for l in 0..8 {
            let col = &dense.g[l * n..(l + 1) * n];
            for k in 0..n {
                let gk: Complex64 = (0..n).map(|i| w[(k, i)] * col[i]).sum();
                g_re[l * n + k] = gk.re;
                g_im[l * n + k] = gk.im;
            }
        }
        let cv: Vec<Complex64> = (0..n)
            .map(|k| (0..n).map(|i| v[(i, k)] * dense.c[i]).sum())
            .collect();
        let modal = ModalStepper {
            n,
            lam_re: lam.iter().map(|l| l.re).collect(),
            lam_im: lam.iter().map(|l| l.im).collect(),
            g_re,
            g_im,
            c_re: cv.iter().map(|c| c.re).collect(),
            c_im: cv.iter().map(|c| c.im).collect(),
            d: dense.d,
        };
        modal.agrees_with(dense).then_some(modal)
    }

    /// Run both forms on a deterministic multi-frequency input; accept the modal one if the
    /// outputs agree to 1e-7 of their RMS (Monte-Carlo statistics are good to ~1e-3).
    fn agrees_with(&self, dense: &Stepper) -> bool {
        let road = |k: usize| -> [f64; 4] {
            let t = k as f64;
            [
                (0.05 * t).sin(),
                (0.31 * t).cos(),
                (0.011 * t).sin(),
                (1.3 * t).cos(),
            ]
            .map(|v| 1e-2 * v)
        };
        let (mut x, mut z) = (Propagator::initial(dense), Propagator::initial(self));
        let (mut err, mut norm) = (0.0, 0.0);
        let mut uu = [0.0; 8];
        for k in 0..2000 {
            let u0 = road(k);
            let y_dense = Propagator::output(dense, &x, &u0);
            let y_modal = Propagator::output(self, &z, &u0);
            err += (y_dense - y_modal).powi(2);
            norm += y_dense * y_dense;
            uu[..4].copy_from_slice(&u0);
            uu[4..].copy_from_slice(&road(k + 1));
            dense.advance(&mut x, &uu);
            self.advance(&mut z, &uu);
        }
        norm > 0.0 && err.is_finite() && err <= 1e-14 * norm
    }

    /// y = Re(c̃ · z) + d u.
    #[inline]
    pub fn output(&self, zr: &[f64], zi: &[f64], u: &[f64; 4]) -> f64 {
        let mut lanes = [0.0; 4];
        let n4 = self.n / 4 * 4;
        for (((a, b), c), e) in zr[..n4]
            .chunks_exact(4)
            .zip(zi[..n4].chunks_exact(4))
            .zip(self.c_re[..n4].chunks_exact(4))
            .zip(self.c_im[..n4].chunks_exact(4))
        {
            for l in 0..4 {
                lanes[l] += c[l] * a[l] - e[l] * b[l];
            }
        }
        let mut y = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        for k in n4..self.n {
            y += self.c_re[k] * zr[k] - self.c_im[k] * zi[k];
        }
        y + self.d.iter().zip(u).map(|(d, u)| d * u).sum::<f64>()
    }

    /// z ← Λ z + G̃ [u_k, u_{k+1}], in place.
    #[inline]
    pub fn step(&self, zr: &mut [f64], zi: &mut [f64], uu: &[f64; 8]) {
        let n = self.n;
        for (((r, i), lr), li) in zr
            .iter_mut()
            .zip(zi.iter_mut())
            .zip(&self.lam_re)
            .zip(&self.lam_im)
        {
            let (a, b) = (*r, *i);
            *r = lr * a - li * b;
            *i = lr * b + li * a;
        }
        for (l, &ul) in uu.iter().enumerate() {
            let (gr, gi) = (
                &self.g_re[l * n..(l + 1) * n],
                &self.g_im[l * n..(l + 1) * n],
            );
            for (((r, i), a), b) in zr.iter_mut().zip(zi.iter_mut()).zip(gr).zip(gi) {
                *r += a * ul;
                *i += b * ul;
            }
        }
    }
}

impl Propagator for ModalStepper {
    /// Real and imaginary parts of the modal coordinates.
    type State = (Vec<f64>, Vec<f64>);
    fn initial(&self) -> Self::State {
        (vec![0.0; self.n], vec![0.0; self.n])
    }
    #[inline]
    fn output(&self, state: &Self::State, u: &[f64; 4]) -> f64 {
        ModalStepper::output(self, &state.0, &state.1, u)
    }
    #[inline]
    fn advance(&self, state: &mut Self::State, uu: &[f64; 8]) {
        let (zr, zi) = state;
        self.step(zr, zi, uu);
    }
}

/// The step the Monte Carlo runs: the modal form when it was accepted, else the dense one.
pub struct RideStepper {
    pub dense: Stepper,
    pub modal: Option<ModalStepper>,
}

impl RideStepper {
    /// Discretize (see [`Stepper::new`]) and try the modal form.
    pub fn new(sys: &RideSystem, weighting: Weighting, dt: f64) -> crate::Result<Self> {
        let dense = Stepper::new(sys, weighting, dt)?;
        let modal = ModalStepper::new(&dense);
        Ok(RideStepper { dense, modal })
    }

    /// Mean square of the output over a run (see [`mean_square`]), in the accepted form.
    pub fn mean_square(
        &self,
        z: &[Vec<f64>; 4],
        n_warm: usize,
        n_rec: usize,
    ) -> crate::Result<f64> {
        match &self.modal {
            Some(modal) => mean_square(modal, z, n_warm, n_rec),
            None => mean_square(&self.dense, z, n_warm, n_rec),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Model, Params, Suspension};

    #[test]
    fn modal_form_is_accepted_and_matches_the_dense_step() {
        for susp in [Suspension::Kds, Suspension::Conventional] {
            let model = Model::new(susp, Params::paper()).unwrap();
            let sys = RideSystem::new(&model, Some((1.0, -0.5))).unwrap();
            for w in [Weighting::None, Weighting::Wk, Weighting::Wd] {
                let dense = Stepper::new(&sys, w, 0.002).unwrap();
                // `new` itself checks agreement over 2000 steps to 1e-7 of the output RMS.
                assert!(ModalStepper::new(&dense).is_some(), "{susp:?} {w:?}");
            }
        }
    }
}
