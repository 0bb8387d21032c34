//! Random road profiles (ISO 8608) by a sum of cosines, with seeded, reproducible streams.
//!
//! A track is z(x) = Re Σ_k c_k e^{j 2π n_k x} (m, x in m, n_k in cycles/m). The band
//! [n_lo, n_hi] is cut into N equal bins of width Δn; component k has its frequency drawn
//! uniformly inside bin k (stratified jitter), amplitude |c_k| = √(2 G_d(n_k) Δn) and a uniform
//! random phase. Why the jitter: with n_k uniform in its bin, E[F(n_k) G_d(n_k) Δn] = ∫_bin F G_d
//! dn for any F, so every second-order statistic of a response (mean square of a filtered
//! track) is an unbiased estimate of the exact spectral integral, and the profile never repeats.
//!
//! A sum of cosines can be evaluated at any x, so the rear wheel's input is the front track at
//! x − (a + b) exactly (a phase factor per component), not a shifted sample sequence.
//!
//! For long Monte-Carlo runs, `grid_tracks` puts the cosines on the grid n_m = m / period
//! instead (cell-integrated amplitudes, no jitter, period ≥ the run so nothing repeats), and
//! `sample_fft_pair` samples two such tracks at any offsets with one inverse FFT — exact at the
//! samples, ~10× cheaper than the recurrence of `Sampler`.
//!
//! Random numbers: xoshiro256++ (Blackman & Vigna 2019) seeded by SplitMix64 from the user's
//! seed, hand-written (30 lines) so that a seed gives the same road on every platform and every
//! future version of the dependencies. Independent streams (left track, right track) are the
//! generator's `jump()` sub-sequences, 2^128 draws apart.

use crate::error::{KdsError, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

/// ISO 8608 reference spatial frequency n_0 (cycles/m).
pub const N0: f64 = 0.1;
/// Default spatial band of MODEL.md §6 (cycles/m).
pub const BAND: (f64, f64) = (0.011, 2.83);

/// G_d(n_0) of ISO 8608 class A..H: 16e-6 · 4^k m³.
pub fn class_gd0(class: char) -> Result<f64> {
    let k = match class.to_ascii_uppercase() {
        c @ 'A'..='H' => c as u32 - 'A' as u32,
        _ => {
            return Err(KdsError::invalid_input(
                "road_class",
                format!("unknown ISO 8608 class {class:?}; classes are A..H"),
            ))
        }
    };
    Ok(16e-6 * 4f64.powi(k as i32))
}

/// One-sided spatial displacement PSD G_d(n) = G_d(n_0) (n / n_0)^−w (m³ = m²/(cycles/m)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialPsd {
    pub gd0: f64,
    pub n0: f64,
    pub waviness: f64,
}

impl SpatialPsd {
    pub fn iso(class: char) -> Result<Self> {
        Ok(SpatialPsd {
            gd0: class_gd0(class)?,
            n0: N0,
            waviness: 2.0,
        })
    }

    pub fn new(gd0: f64, n0: f64, waviness: f64) -> Result<Self> {
        for (name, v) in [("G_d(n_0)", gd0), ("n_0", n0)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KdsError::invalid_input(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if !waviness.is_finite() {
            return Err(KdsError::invalid_input("w", "must be finite"));
        }
        Ok(SpatialPsd { gd0, n0, waviness })
    }

    pub fn at(&self, n: f64) -> f64 {
        self.gd0 * (n / self.n0).powf(-self.waviness)
    }
}

/// SplitMix64: expands one 64-bit seed into well-mixed words (used to seed xoshiro256++).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256++ 1.0, the reference algorithm of Blackman & Vigna.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Rng { s }
    }

    /// Stream `stream` of `seed`: `stream` jumps of 2^128 draws, so streams never overlap.
    pub fn stream(seed: u64, stream: u32) -> Self {
        let mut r = Rng::new(seed);
        for _ in 0..stream {
            r.jump();
        }
        r
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn jump(&mut self) {
        const JUMP: [u64; 4] = [
            0x180e_c6d3_3cfd_0aba,
            0xd5a6_1266_f0c9_392c,
            0xa958_2618_e03f_c9aa,
            0x39ab_dc45_29b1_661c,
        ];
        let mut t = [0u64; 4];
        for j in JUMP {
            for b in 0..64 {
                if j & (1u64 << b) != 0 {
                    for (ti, si) in t.iter_mut().zip(self.s.iter()) {
                        *ti ^= *si;
                    }
                }
                self.next_u64();
            }
        }
        self.s = t;
    }
}

/// Options of the synthesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Synthesis {
    /// Spatial band [n_lo, n_hi] (cycles/m).
    pub band: (f64, f64),
    /// Number of cosines per track.
    pub components: usize,
}

impl Synthesis {
    pub fn new(band: (f64, f64), components: usize) -> Result<Self> {
        let (lo, hi) = band;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(KdsError::invalid_input(
                "band",
                format!("must satisfy 0 < n_lo < n_hi (cycles/m), got ({lo}, {hi})"),
            ));
        }
        if !(1..=1 << 22).contains(&components) {
            return Err(KdsError::invalid_input(
                "n_components",
                format!("must be in 1..=4194304, got {components}"),
            ));
        }
        Ok(Synthesis { band, components })
    }

    /// Default count: one cosine per 1/L of band for a profile of length L (so it does not
    /// repeat within L), at least 1024 and at most 16384.
    pub fn default_components(band: (f64, f64), length: f64) -> usize {
        let n = ((band.1 - band.0) * length).ceil();
        if n.is_finite() {
            (n as usize).clamp(1024, 16384)
        } else {
            1024
        }
    }
}

/// One track z(x) = Re Σ c_k e^{j 2π n_k x}.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    /// Spatial frequencies n_k (cycles/m).
    pub freq: Vec<f64>,
    /// Complex amplitudes c_k (m).
    pub amp: Vec<Complex64>,
}

impl Track {
    /// A track of spectrum `psd` on stream `rng`.
    pub fn synthesize(psd: &SpatialPsd, syn: &Synthesis, rng: &mut Rng) -> Track {
        let (lo, hi) = syn.band;
        let dn = (hi - lo) / syn.components as f64;
        let mut freq = Vec::with_capacity(syn.components);
        let mut amp = Vec::with_capacity(syn.components);
        for k in 0..syn.components {
            let n = lo + (k as f64 + rng.uniform()) * dn;
            let phase = 2.0 * PI * rng.uniform();
            freq.push(n);
            amp.push(Complex64::from_polar((2.0 * psd.at(n) * dn).sqrt(), phase));
        }
        Track { freq, amp }
    }

    /// A track on the same frequencies as `left`, with coherence γ(n_k) to it: per component
    /// c_R = γ c_L + √(1 − γ²) c_indep, c_indep of the same magnitude and an independent phase.
    pub fn coherent_with(left: &Track, gamma: &[f64], rng: &mut Rng) -> Track {
        let amp = left
            .amp
            .iter()
            .zip(gamma)
            .map(|(c, &g)| {
                let indep = Complex64::from_polar(c.norm(), 2.0 * PI * rng.uniform());
                c * g + indep * (1.0 - g * g).max(0.0).sqrt()
            })
            .collect();
        Track {
            freq: left.freq.clone(),
            amp,
        }
    }

    /// z(x), directly (O(N)).
    pub fn eval(&self, x: f64) -> f64 {
        self.freq
            .iter()
            .zip(&self.amp)
            .map(|(n, c)| (c * Complex64::from_polar(1.0, 2.0 * PI * n * x)).re)
            .sum()
    }

    /// z at x0, x0 + dx, ... into `out`, by the recurrence of `Sampler`.
    pub fn sample(&self, x0: f64, dx: f64, out: &mut [f64]) {
        let mut sampler = Sampler::new(std::slice::from_ref(self), &[0.0], x0, dx);
        let mut z = [0.0];
        for o in out.iter_mut() {
            sampler.next(&mut z);
            *o = z[0];
        }
    }
}

impl Track {
    /// A track on the frequency grid n_m = m / period (cycles/m) of the band, so that the
    /// profile has period `period` (m) and can be sampled by one inverse FFT (see
    /// `sample_fft`). Amplitude |c_m|² = 2 ∫ G_d dn over the grid cell [n_m ± Δn/2] ∩ band
    /// (so the displacement variance is exact); uniform random phase.
    pub fn synthesize_on_grid(
        psd: &SpatialPsd,
        band: (f64, f64),
        period: f64,
        rng: &mut Rng,
    ) -> Track {
        let dn = 1.0 / period;
        let (lo, hi) = band;
        let m_lo = (lo * period).round().max(1.0) as usize;
        let m_hi = (hi * period).round().max(m_lo as f64) as usize;
        let mut freq = Vec::with_capacity(m_hi - m_lo + 1);
        let mut amp = Vec::with_capacity(m_hi - m_lo + 1);
        for m in m_lo..=m_hi {
            let n = m as f64 * dn;
            let (a, b) = ((n - 0.5 * dn).max(lo), (n + 0.5 * dn).min(hi));
            let phase = 2.0 * PI * rng.uniform();
            if b > a {
                freq.push(n);
                amp.push(Complex64::from_polar(
                    (2.0 * psd.integral(a, b)).sqrt(),
                    phase,
                ));
            }
        }
        Track { freq, amp }
    }
}

impl SpatialPsd {
    /// ∫_a^b G_d(n) dn (m²), in closed form.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        let w = self.waviness;
        let k = self.gd0 * self.n0.powf(w);
        if (w - 1.0).abs() < 1e-12 {
            k * (b / a).ln()
        } else {
            k * (b.powf(1.0 - w) - a.powf(1.0 - w)) / (1.0 - w)
        }
    }
}

/// In-place inverse DFT (e^{+2πi jk/M}, unnormalized) of a power-of-two length, iterative
/// radix-2 Cooley–Tukey; twiddles are computed directly (no recurrence) for accuracy.
pub fn inverse_fft(data: &mut [Complex64]) {
    let n = data.len();
    if n < 2 {
        return;
    }
    debug_assert!(n.is_power_of_two());
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            data.swap(i, j);
        }
    }
    let twiddle: Vec<Complex64> = (0..n / 2)
        .map(|k| Complex64::from_polar(1.0, 2.0 * PI * k as f64 / n as f64))
        .collect();
    let mut len = 2;
    while len <= n {
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let w = twiddle[k * stride];
                let (a, b) = (data[start + k], data[start + k + len / 2] * w);
                data[start + k] = a + b;
                data[start + k + len / 2] = a - b;
            }
        }
        len *= 2;
    }
}

/// Two real outputs of grid tracks by one inverse FFT: `first` = track `ta` at
/// x_j − `oa`, `second` = track `tb` at x_j − `ob`, x_j = j dx, j < M = `buf.len()`, with
/// `period` = M dx. Exact at the samples (the offsets are phases), so a rear wheel's input is
/// its front track delayed exactly. `buf` is scratch of a power-of-two length.
#[allow(clippy::too_many_arguments)]
pub fn sample_fft_pair(
    ta: &Track,
    oa: f64,
    tb: &Track,
    ob: f64,
    period: f64,
    buf: &mut [Complex64],
    first: &mut [f64],
    second: &mut [f64],
) -> Result<()> {
    let m = buf.len();
    if !m.is_power_of_two() {
        return Err(KdsError::invalid_input(
            "FFT length",
            format!("{m} is not a power of two"),
        ));
    }
    buf.fill(Complex64::new(0.0, 0.0));
    // z = Re Σ c e^{2πi k j/M}: put c/2 at k and conj(c)/2 at M − k (Hermitian, real result);
    // the second signal rides on the imaginary part: buffer = U + iV.
    for (track, offset, unit) in [
        (ta, oa, Complex64::new(1.0, 0.0)),
        (tb, ob, Complex64::new(0.0, 1.0)),
    ] {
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
    inverse_fft(buf);
    for ((b, f), s) in buf.iter().zip(first.iter_mut()).zip(second.iter_mut()) {
        *f = b.re;
        *s = b.im;
    }
    Ok(())
}

/// The two grid tracks of one seed (left stream 0, right stream 1 or coherent with left).
pub fn grid_tracks(
    psd: &SpatialPsd,
    band: (f64, f64),
    period: f64,
    seed: u64,
    coherence: Option<&dyn Fn(f64) -> f64>,
) -> [Track; 2] {
    let left = Track::synthesize_on_grid(psd, band, period, &mut Rng::stream(seed, 0));
    let mut rng_r = Rng::stream(seed, 1);
    let right = match coherence {
        None => Track::synthesize_on_grid(psd, band, period, &mut rng_r),
        Some(g) => {
            let gamma: Vec<f64> = left.freq.iter().map(|&n| g(n).clamp(0.0, 1.0)).collect();
            Track::coherent_with(&left, &gamma, &mut rng_r)
        }
    };
    [left, right]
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

/// The two tracks of one seed: left on stream 0, right on stream 1 (independent), or right
/// coherent with left through γ(n) (then on the left's frequencies).
pub fn tracks(
    psd: &SpatialPsd,
    syn: &Synthesis,
    seed: u64,
    coherence: Option<&dyn Fn(f64) -> f64>,
) -> [Track; 2] {
    let left = Track::synthesize(psd, syn, &mut Rng::stream(seed, 0));
    let mut rng_r = Rng::stream(seed, 1);
    let right = match coherence {
        None => Track::synthesize(psd, syn, &mut rng_r),
        Some(g) => {
            let gamma: Vec<f64> = left.freq.iter().map(|&n| g(n).clamp(0.0, 1.0)).collect();
            Track::coherent_with(&left, &gamma, &mut rng_r)
        }
    };
    [left, right]
}

/// A coherence γ(n) given as a table (n ascending, cycles/m), linearly interpolated, held
/// constant outside.
#[derive(Clone, Debug, PartialEq)]
pub struct CoherenceTable {
    pub n: Vec<f64>,
    pub gamma: Vec<f64>,
}

impl CoherenceTable {
    pub fn new(n: Vec<f64>, gamma: Vec<f64>) -> Result<Self> {
        if n.is_empty() || n.len() != gamma.len() {
            return Err(KdsError::invalid_input(
                "coherence",
                format!(
                    "needs equal, non-zero numbers of n and gamma values, got {} and {}",
                    n.len(),
                    gamma.len()
                ),
            ));
        }
        if n.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan()) || n.iter().any(|v| !v.is_finite()) {
            return Err(KdsError::invalid_input(
                "coherence",
                "n must be finite and strictly increasing",
            ));
        }
        if gamma.iter().any(|g| !(0.0..=1.0).contains(g)) {
            return Err(KdsError::invalid_input(
                "coherence",
                "gamma must lie in [0, 1]",
            ));
        }
        Ok(CoherenceTable { n, gamma })
    }

    pub fn at(&self, x: f64) -> f64 {
        let (n, g) = (&self.n, &self.gamma);
        let last = n.len() - 1;
        if x <= n[0] {
            return g[0];
        }
        if x >= n[last] {
            return g[last];
        }
        let i = n
            .partition_point(|&v| v <= x)
            .saturating_sub(1)
            .min(last - 1);
        let t = (x - n[i]) / (n[i + 1] - n[i]);
        g[i] + t * (g[i + 1] - g[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_matches_reference_output() {
        // Reference: xoshiro256++ with state [1, 2, 3, 4] (from the authors' C code).
        let mut r = Rng { s: [1, 2, 3, 4] };
        let expect = [41943041u64, 58720359, 3588806011781223, 3591011842654386];
        for e in expect {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<u64> = (0..4).map(|_| Rng::stream(7, 0).next_u64()).collect();
        assert!(a.iter().all(|&v| v == a[0]));
        assert_ne!(Rng::stream(7, 0).next_u64(), Rng::stream(7, 1).next_u64());
        assert_ne!(Rng::stream(7, 0).next_u64(), Rng::stream(8, 0).next_u64());
    }

    #[test]
    fn variance_equals_the_band_integral_of_the_psd() {
        // Σ|c|²/2 over the band vs ∫ G_d dn = G0 n0² (1/lo − 1/hi) for w = 2.
        let psd = SpatialPsd::iso('C').unwrap();
        let syn = Synthesis::new(BAND, 4096).unwrap();
        let mut mean = 0.0;
        for seed in 0..20 {
            let t = Track::synthesize(&psd, &syn, &mut Rng::new(seed));
            mean += t.amp.iter().map(|c| c.norm_sqr() / 2.0).sum::<f64>() / 20.0;
        }
        let exact = psd.gd0 * N0 * N0 * (1.0 / BAND.0 - 1.0 / BAND.1);
        assert!((mean / exact - 1.0).abs() < 0.02, "{mean} vs {exact}");
    }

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
        sample_fft_pair(&l, 0.0, &r, wb, period, &mut buf, &mut a, &mut b).unwrap();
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

    #[test]
    fn full_coherence_gives_identical_tracks() {
        let psd = SpatialPsd::iso('B').unwrap();
        let syn = Synthesis::new(BAND, 200).unwrap();
        let one = |_n: f64| 1.0;
        let [l, r] = tracks(&psd, &syn, 11, Some(&one));
        for x in [0.0, 1.7, 33.3] {
            assert!((l.eval(x) - r.eval(x)).abs() < 1e-15);
        }
    }

    #[test]
    fn unknown_class_is_refused() {
        assert!(class_gd0('I').is_err());
        assert!((class_gd0('c').unwrap() - 256e-6).abs() < 1e-18);
    }

    #[test]
    fn coherence_table_interpolates() {
        let t = CoherenceTable::new(vec![0.0, 1.0], vec![1.0, 0.0]).unwrap();
        assert!((t.at(0.25) - 0.75).abs() < 1e-15);
        assert_eq!(t.at(5.0), 0.0);
        assert!(CoherenceTable::new(vec![1.0, 0.5], vec![0.0, 0.0]).is_err());
    }
}
