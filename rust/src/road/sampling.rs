//! Evaluating tracks at equally spaced positions: the three-term recurrence of `Sampler` (any
//! track, any offsets) and one inverse FFT for two grid tracks (`sample_fft_pair`).

use super::synthesis::Track;
use crate::error::{KdsError, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

/// In-place inverse DFT (e^{+2πi jk/M}, unnormalized) of one power-of-two length, iterative
/// radix-2 Cooley–Tukey, with its twiddles computed once (a Monte Carlo runs thousands of the
/// same length) and directly (no recurrence) for accuracy: per stage of half-length h, the h
/// twiddles e^{2πi k/(2h)} side by side, so the butterflies read them in order.
#[derive(Clone, Debug)]
pub struct InverseFft {
    n: usize,
    /// Stage h's twiddles at h − 1 .. 2h − 1.
    twiddles: Vec<Complex64>,
}

impl InverseFft {
    /// The plan for length n (a power of two; other lengths are refused where it is used).
    pub fn new(n: usize) -> Self {
        let mut twiddles = Vec::with_capacity(n.saturating_sub(1));
        let mut half = 1;
        while half < n {
            let stride = n / (2 * half);
            // As e^{2πi (k stride)/n}: the same values as one table of n/2 twiddles.
            twiddles
                .extend((0..half).map(|k| {
                    Complex64::from_polar(1.0, 2.0 * PI * (k * stride) as f64 / n as f64)
                }));
            half *= 2;
        }
        InverseFft { n, twiddles }
    }

    /// The length this plan transforms.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the length is 0.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Transform `data` (of the plan's length) in place.
    pub fn run(&self, data: &mut [Complex64]) {
        let n = data.len();
        if n < 2 {
            return;
        }
        debug_assert!(n == self.n && n.is_power_of_two());
        let bits = n.trailing_zeros();
        for i in 0..n {
            let j = i.reverse_bits() >> (usize::BITS - bits);
            if j > i {
                data.swap(i, j);
            }
        }
        // The first stage's one twiddle is exactly 1: a sum and a difference.
        for pair in data.chunks_exact_mut(2) {
            let (x, y) = (pair[0], pair[1]);
            pair[0] = x + y;
            pair[1] = x - y;
        }
        let mut half = 2;
        while half < n {
            let twiddles = &self.twiddles[half - 1..2 * half - 1];
            for start in (0..n).step_by(2 * half) {
                let (lo, hi) = data[start..start + 2 * half].split_at_mut(half);
                for k in 0..half {
                    let (x, y) = (lo[k], hi[k] * twiddles[k]);
                    lo[k] = x + y;
                    hi[k] = x - y;
                }
            }
            half *= 2;
        }
    }
}

/// Two real outputs of grid tracks by one inverse FFT: `first` = track `a.0` at x_j − `a.1`,
/// `second` = track `b.0` at x_j − `b.1`, x_j = j dx, j < M = `buf.len()`, with `period` = M dx.
/// Exact at the samples (the offsets are phases), so a rear wheel's input is its front track
/// delayed exactly. `buf` is scratch of a power-of-two length, `fft` the plan of that length.
pub fn sample_fft_pair(
    a: (&Track, f64),
    b: (&Track, f64),
    period: f64,
    fft: &InverseFft,
    buf: &mut [Complex64],
    first: &mut [f64],
    second: &mut [f64],
) -> Result<()> {
    crate::interrupt::check()?;
    let m = buf.len();
    if !m.is_power_of_two() || m != fft.len() {
        return Err(KdsError::invalid_input(
            "FFT length",
            format!(
                "{m} is not a power of two, or not the length {} of the plan",
                fft.len()
            ),
        ));
    }
    buf.fill(Complex64::new(0.0, 0.0));
    // z = Re Σ c e^{2πi k j/M}: put c/2 at k and conj(c)/2 at M − k (Hermitian, real result);
    // the second signal rides on the imaginary part: buffer = U + iV.
    for ((track, offset), unit) in [(a, Complex64::new(1.0, 0.0)), (b, Complex64::new(0.0, 1.0))] {
        for (n, c) in track.freq.iter().zip(&track.amp) {
            let k = (n * period).round() as usize;
            if k == 0 || 2 * k >= m || ((k as f64) - n * period).abs() > 1e-6 {
                return Err(KdsError::invalid_input(
                    "road sampling",
                    format!(
                        "component {n} cycles/m is not on the grid of {m} samples over {period} m \
                         (or is above its Nyquist frequency)"
                    ),
                ));
            }
            let shifted = c * Complex64::from_polar(1.0, -2.0 * PI * (n * offset).rem_euclid(1.0));
            buf[k] += unit * shifted * 0.5;
            buf[m - k] += unit * shifted.conj() * 0.5;
        }
    }
    fft.run(buf);
    for ((b, f), s) in buf.iter().zip(first.iter_mut()).zip(second.iter_mut()) {
        *f = b.re;
        *s = b.im;
    }
    Ok(())
}

/// Samples between two re-anchorings (direct evaluation), so rounding cannot accumulate.
const REANCHOR: usize = 512;

/// Marches several evaluations of tracks along x in steps dx: output j is track
/// `tracks[j % tracks.len()]` at x − `offsets[j]` (e.g. with tracks [L, R] and offsets
/// [0, 0, a+b, a+b]: front left, front right, rear left, rear right). Each output is exact at
/// its own position: the offset is a phase, not a shift by whole samples.
///
/// Each cosine s_k = |c| cos(2π n x + φ) is advanced by the three-term recurrence
/// s_{k+1} = 2 cos(2π n dx) s_k − s_{k−1}: two flops a component and sample instead of a
/// cosine (or the six of a rotating phasor). Its rounding error grows like k ε / sin(2π n dx),
/// under 1e-10 of the amplitude for the band's lowest frequency between re-anchorings.
/// Allocation-free per sample.
pub struct Sampler<'a> {
    tracks: &'a [Track],
    offsets: Vec<f64>,
    x0: f64,
    dx: f64,
    k: usize,
    /// Per output, the current and previous values of every cosine.
    cur: Vec<Vec<f64>>,
    prev: Vec<Vec<f64>>,
    /// Per track, 2 cos(2π n dx).
    two_cos: Vec<Vec<f64>>,
    src: Vec<usize>,
}

impl<'a> Sampler<'a> {
    pub fn new(tracks: &'a [Track], offsets: &[f64], x0: f64, dx: f64) -> Self {
        let src: Vec<usize> = (0..offsets.len())
            .map(|j| j % tracks.len().max(1))
            .collect();
        let two_cos = tracks
            .iter()
            .map(|t| {
                t.freq
                    .iter()
                    .map(|n| 2.0 * (2.0 * PI * n * dx).cos())
                    .collect()
            })
            .collect();
        let zeros = |t: usize| vec![0.0; tracks[t].freq.len()];
        let mut s = Sampler {
            tracks,
            offsets: offsets.to_vec(),
            x0,
            dx,
            k: 0,
            cur: src.iter().map(|&t| zeros(t)).collect(),
            prev: src.iter().map(|&t| zeros(t)).collect(),
            two_cos,
            src,
        };
        s.anchor();
        s
    }

    fn anchor(&mut self) {
        let x = self.x0 + self.k as f64 * self.dx;
        for (j, &t) in self.src.iter().enumerate() {
            let track = &self.tracks[t];
            let xj = x - self.offsets[j];
            for (i, (n, c)) in track.freq.iter().zip(&track.amp).enumerate() {
                // Phase modulo one cycle first, so a large x loses no precision.
                let at = |x: f64| {
                    (c * Complex64::from_polar(1.0, 2.0 * PI * (n * x).rem_euclid(1.0))).re
                };
                self.cur[j][i] = at(xj);
                self.prev[j][i] = at(xj - self.dx);
            }
        }
    }

    /// Write the outputs at the current x into `out` and advance by dx.
    pub fn next(&mut self, out: &mut [f64]) {
        if self.k > 0 && self.k % REANCHOR == 0 {
            self.anchor();
        }
        for (j, o) in out.iter_mut().enumerate().take(self.src.len()) {
            let tc = &self.two_cos[self.src[j]];
            let (cur, prev) = (&mut self.cur[j], &mut self.prev[j]);
            // Four lanes: a strict left-to-right sum would not vectorize.
            let mut lanes = [0.0; 4];
            let mut rest = 0.0;
            let n4 = cur.len() / 4 * 4;
            for ((c, p), t) in cur[..n4]
                .chunks_exact_mut(4)
                .zip(prev[..n4].chunks_exact_mut(4))
                .zip(tc[..n4].chunks_exact(4))
            {
                for l in 0..4 {
                    lanes[l] += c[l];
                    let next = t[l] * c[l] - p[l];
                    p[l] = c[l];
                    c[l] = next;
                }
            }
            for i in n4..cur.len() {
                rest += cur[i];
                let next = tc[i] * cur[i] - prev[i];
                prev[i] = cur[i];
                cur[i] = next;
            }
            *o = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + rest;
        }
        self.k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::super::spectrum::{SpatialPsd, BAND};
    use super::super::synthesis::{grid_tracks, tracks, Synthesis};
    use super::*;

    #[test]
    fn phasor_recurrence_matches_direct_evaluation_with_offsets() {
        let psd = SpatialPsd::iso('D').unwrap();
        let syn = Synthesis::new(BAND, 300).unwrap();
        let tr = tracks(&psd, &syn, 3, None);
        let (x0, dx, wb) = (-12.3, 0.0417, 2.78);
        let mut s = Sampler::new(&tr, &[0.0, 0.0, wb, wb], x0, dx);
        let mut z = [0.0; 4];
        for k in 0..3000 {
            s.next(&mut z);
            let x = x0 + k as f64 * dx;
            for j in 0..4 {
                let direct = tr[j % 2].eval(x - [0.0, 0.0, wb, wb][j]);
                assert!((z[j] - direct).abs() < 1e-10, "k={k} j={j}");
            }
        }
    }

    #[test]
    fn fft_sampling_equals_direct_evaluation() {
        let psd = SpatialPsd::iso('C').unwrap();
        let (m, dx, wb) = (4096usize, 0.05, 2.78);
        let period = m as f64 * dx;
        let [l, r] = grid_tracks(&psd, BAND, period, 5, None);
        let mut buf = vec![Complex64::new(0.0, 0.0); m];
        let (mut a, mut b) = (vec![0.0; m], vec![0.0; m]);
        let fft = InverseFft::new(m);
        sample_fft_pair((&l, 0.0), (&r, wb), period, &fft, &mut buf, &mut a, &mut b).unwrap();
        let scale = l.amp.iter().map(|c| c.norm()).sum::<f64>();
        for j in [0, 1, 77, 2048, 4095] {
            let x = j as f64 * dx;
            assert!((a[j] - l.eval(x)).abs() < 1e-12 * scale, "{j}");
            assert!((b[j] - r.eval(x - wb)).abs() < 1e-12 * scale, "{j}");
        }
        // Bin integrals: the displacement variance is the band integral exactly.
        let var: f64 = l.amp.iter().map(|c| c.norm_sqr() / 2.0).sum();
        let exact = psd.integral(BAND.0, BAND.1);
        assert!((var / exact - 1.0).abs() < 1e-12);
    }
}
