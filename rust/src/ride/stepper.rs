//! The exact discrete step of the vehicle with its weighting filter: the dense form
//! ([`Stepper`], x' = Φ x + G₀ u_k + G₁ u_{k+1}), the modal form ([`ModalStepper`], O(n) per
//! step) and [`RideStepper`], which holds both and records the mean square of a run.

use super::system::RideSystem;
use super::weighting::Weighting;
use crate::linear::{Discretized, Eigen, Hold};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The mean square of y_k over samples n_warm .. n_warm + n_rec of one run (fed sample by
/// sample), and whether an interrupt came meanwhile (checked every 4096 samples, ~0.2 ms).
struct MeanSquare {
    n_warm: usize,
    sum: f64,
    interrupted: crate::Result<()>,
}

impl MeanSquare {
    fn new(n_warm: usize) -> Self {
        MeanSquare {
            n_warm,
            sum: 0.0,
            interrupted: Ok(()),
        }
    }

    #[inline]
    fn record(&mut self, k: usize, y: f64) {
        if k >= self.n_warm {
            self.sum += y * y;
        }
        if k % (16 * crate::interrupt::CHECK_EVERY) == 0 && self.interrupted.is_ok() {
            self.interrupted = crate::interrupt::check();
        }
    }

    fn finish(self, n_rec: usize) -> crate::Result<f64> {
        self.interrupted?;
        Ok(self.sum / n_rec as f64)
    }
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

    /// Run `steps` steps from equilibrium on the wheel inputs `z` (each at least `steps` + 1
    /// long), calling `record(k, y_k)` with the output at each sample before its step.
    pub fn run(&self, z: &[Vec<f64>; 4], steps: usize, mut record: impl FnMut(usize, f64)) {
        let (mut x, mut next) = (vec![0.0; self.n], vec![0.0; self.n]);
        let mut uu = [0.0; 8];
        let at = |k: usize| [z[0][k], z[1][k], z[2][k], z[3][k]];
        for k in 0..steps {
            let u = at(k);
            record(k, self.output(&x, &u));
            uu[..4].copy_from_slice(&u);
            uu[4..].copy_from_slice(&at(k + 1));
            self.step(&x, &uu, &mut next);
            std::mem::swap(&mut x, &mut next);
        }
    }
}

/// The same step in modal coordinates, for a real Φ = (D V) Λ (D V)⁻¹ (D the balancing of Φ):
///
/// - one coordinate per complex pair (its conjugate is the conjugate, for real input) and per
///   real root, so the 40 states of the VKDS with Wk are 22 modes; the output is
///   y = Σ Re(c̃_k z_k) + d u with c̃_k = 2 (c D v_k) for a pair, c D v_k for a real root;
/// - the input folded into the state, w_k = z_k − G̃₁ u_k, so that a step needs u_k alone:
///   w_{k+1} = Λ w_k + (Λ G̃₁ + G̃₀) u_k, y_k = Σ Re(c̃ w_k) + (d + Σ Re(c̃ G̃₁)) u_k;
/// - modes in lanes of 4 (padded with inert ones), structure of arrays, output and advance in
///   one pass: 4 complex multiply-adds a mode and step, auto-vectorized.
///
/// Built only when every non-real eigenvalue has its conjugate and the form reproduces the
/// dense step on a test run; otherwise `None` and the dense [`Stepper`] is used.
pub struct ModalStepper {
    /// The modes, [`LANES`] to a block (the last padded with inert ones).
    blocks: Vec<Block>,
    /// d + Σ Re(c̃ G̃₁).
    d: [f64; 4],
}

/// Modes advanced together (the inner loops' width).
const LANES: usize = 4;

/// [`LANES`] modes: eigenvalue, output weight c̃, E = Λ G̃₁ + G̃₀ per input and −G̃₁ per input
/// (the start w₀ = −G̃₁ u₀ from equilibrium), real and imaginary parts apart.
#[derive(Clone, Copy, Default)]
struct Block {
    lam_re: [f64; LANES],
    lam_im: [f64; LANES],
    c_re: [f64; LANES],
    c_im: [f64; LANES],
    e_re: [[f64; LANES]; 4],
    e_im: [[f64; LANES]; 4],
    start_re: [[f64; LANES]; 4],
    start_im: [[f64; LANES]; 4],
}

impl ModalStepper {
    /// The modal form of `dense`, or None when the eigen-decomposition does not reproduce it.
    pub fn new(dense: &Stepper) -> Option<Self> {
        let n = dense.n;
        let phi = DMatrix::from_column_slice(n, n, &dense.phi);
        let eig = Eigen::new(&phi).ok()?;
        let inverse = eig.inverse()?;
        let (v, w, scale) = (&eig.vectors, &inverse, &eig.scale);
        let lam = &eig.values;
        // One representative (Im λ > 0) per pair, each real root; every Im λ < 0 needs its pair.
        let reps = eig.representatives()?;
        let mut modal = ModalStepper {
            blocks: vec![Block::default(); reps.len().div_ceil(LANES)],
            d: dense.d,
        };
        for (slot, &(k, pair)) in reps.iter().enumerate() {
            let (b, l) = (&mut modal.blocks[slot / LANES], slot % LANES);
            let lam_k = if pair {
                lam[k]
            } else {
                Complex64::new(lam[k].re, 0.0)
            };
            b.lam_re[l] = lam_k.re;
            b.lam_im[l] = lam_k.im;
            // Row k of V⁻¹ D⁻¹ applied to a column of G (G₀ columns 0..4, G₁ columns 4..8).
            let project = |col: usize| -> Complex64 {
                let g = &dense.g[col * n..(col + 1) * n];
                (0..n).map(|i| w[(k, i)] * (g[i] / scale[i])).sum()
            };
            let weight = if pair { 2.0 } else { 1.0 };
            let c: Complex64 = (0..n)
                .map(|i| v[(i, k)] * (dense.c[i] * scale[i]))
                .sum::<Complex64>()
                * weight;
            b.c_re[l] = c.re;
            b.c_im[l] = c.im;
            for u in 0..4 {
                let (g0, g1) = (project(u), project(4 + u));
                let e = lam_k * g1 + g0;
                b.e_re[u][l] = e.re;
                b.e_im[u][l] = e.im;
                b.start_re[u][l] = -g1.re;
                b.start_im[u][l] = -g1.im;
                modal.d[u] += (c * g1).re;
            }
        }
        modal.agrees_with(dense).then_some(modal)
    }

    /// Run both forms on a deterministic multi-frequency input; accept the modal one if the
    /// outputs agree to 1e-7 of their RMS (Monte-Carlo statistics are good to ~1e-3).
    fn agrees_with(&self, dense: &Stepper) -> bool {
        let road = |k: usize| -> f64 {
            let t = k as f64;
            1e-2 * ((0.05 * t).sin() + (0.31 * t).cos() + (0.011 * t).sin() + (1.3 * t).cos())
        };
        let steps = 2000;
        let z: [Vec<f64>; 4] =
            std::array::from_fn(|c| (0..=steps).map(|k| road(k + 397 * c)).collect());
        let mut y_dense = Vec::with_capacity(steps);
        dense.run(&z, steps, |_, y| y_dense.push(y));
        let (mut err, mut norm) = (0.0, 0.0);
        self.run(&z, steps, |k, y| {
            err += (y_dense[k] - y).powi(2);
            norm += y_dense[k] * y_dense[k];
        });
        norm > 0.0 && err.is_finite() && err <= 1e-14 * norm
    }

    /// Run `steps` steps from equilibrium on the wheel inputs `z` (each at least `steps` long),
    /// calling `record(k, y_k)` with the output at each sample before its step.
    #[inline]
    pub fn run(&self, z: &[Vec<f64>; 4], steps: usize, mut record: impl FnMut(usize, f64)) {
        let [za, zb, zc, zd] = z;
        let (za, zb, zc, zd) = (&za[..steps], &zb[..steps], &zc[..steps], &zd[..steps]);
        let Some(u0) = za.first().map(|&a| [a, zb[0], zc[0], zd[0]]) else {
            return;
        };
        let mut w: Vec<([f64; LANES], [f64; LANES])> = self
            .blocks
            .iter()
            .map(|b| {
                let (mut wr, mut wi) = ([0.0; LANES], [0.0; LANES]);
                for (u, &uc) in u0.iter().enumerate() {
                    for l in 0..LANES {
                        wr[l] += b.start_re[u][l] * uc;
                        wi[l] += b.start_im[u][l] * uc;
                    }
                }
                (wr, wi)
            })
            .collect();
        for (k, (((&ua, &ub), &uc), &ud)) in za.iter().zip(zb).zip(zc).zip(zd).enumerate() {
            let u = [ua, ub, uc, ud];
            let mut lanes = [0.0; LANES];
            for ((wr, wi), b) in w.iter_mut().zip(&self.blocks) {
                for l in 0..LANES {
                    let (a, c) = (wr[l], wi[l]);
                    lanes[l] += b.c_re[l] * a - b.c_im[l] * c;
                    let mut re = b.lam_re[l] * a - b.lam_im[l] * c;
                    let mut im = b.lam_re[l] * c + b.lam_im[l] * a;
                    for (v, &uv) in u.iter().enumerate() {
                        re += b.e_re[v][l] * uv;
                        im += b.e_im[v][l] * uv;
                    }
                    wr[l] = re;
                    wi[l] = im;
                }
            }
            let feed = self.d[0] * ua + self.d[1] * ub + self.d[2] * uc + self.d[3] * ud;
            record(k, (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + feed);
        }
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

    /// Mean square of the output over samples `n_warm .. n_warm + n_rec` of a run from
    /// equilibrium driven by the wheel inputs `z` (each at least n_warm + n_rec + 1 long), in
    /// the accepted form.
    pub fn mean_square(
        &self,
        z: &[Vec<f64>; 4],
        n_warm: usize,
        n_rec: usize,
    ) -> crate::Result<f64> {
        let mut ms = MeanSquare::new(n_warm);
        match &self.modal {
            Some(modal) => modal.run(z, n_warm + n_rec, |k, y| ms.record(k, y)),
            None => self.dense.run(z, n_warm + n_rec, |k, y| ms.record(k, y)),
        }
        ms.finish(n_rec)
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
