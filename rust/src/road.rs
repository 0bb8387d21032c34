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

    /// z at x0, x0 + dx, ... into `out`, by rotating phasors (one complex multiply per
    /// component and sample instead of a cosine), re-anchored every `REANCHOR` samples so
    /// rounding cannot accumulate.
    pub fn sample(&self, x0: f64, dx: f64, out: &mut [f64]) {
        let mut sampler = Sampler::new(std::slice::from_ref(self), &[0.0], x0, dx);
        let mut z = [0.0];
        for o in out.iter_mut() {
            sampler.next(&mut z);
            *o = z[0];
        }
    }
}

const REANCHOR: usize = 1024;

/// Marches several evaluations of tracks along x in steps dx: output j is track `src[j]` at
/// x − `offsets[j]` (e.g. front left, front right, rear left at x − (a + b), rear right).
/// Allocation-free per sample.
pub struct Sampler<'a> {
    tracks: &'a [Track],
    offsets: Vec<f64>,
    x0: f64,
    dx: f64,
    k: usize,
    /// Per output j, the current phasors c e^{j2πn(x − offset_j)} (re, im split for SIMD).
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
    /// Per track, the rotation e^{j 2π n dx}.
    rot_re: Vec<Vec<f64>>,
    rot_im: Vec<Vec<f64>>,
    src: Vec<usize>,
}

impl<'a> Sampler<'a> {
    /// Outputs: for each `offsets[j]` the track `tracks[j % tracks.len()]`; so with two tracks
    /// [L, R] and offsets [0, 0, wb, wb] the outputs are [L(x), R(x), L(x−wb), R(x−wb)].
    pub fn new(tracks: &'a [Track], offsets: &[f64], x0: f64, dx: f64) -> Self {
        let src: Vec<usize> = (0..offsets.len()).map(|j| j % tracks.len()).collect();
        let (rot_re, rot_im) = tracks
            .iter()
            .map(|t| {
                t.freq
                    .iter()
                    .map(|n| {
                        let (s, c) = (2.0 * PI * n * dx).sin_cos();
                        (c, s)
                    })
                    .unzip()
            })
            .unzip();
        let mut s = Sampler {
            tracks,
            offsets: offsets.to_vec(),
            x0,
            dx,
            k: 0,
            re: src
                .iter()
                .map(|&t| vec![0.0; tracks[t].freq.len()])
                .collect(),
            im: src
                .iter()
                .map(|&t| vec![0.0; tracks[t].freq.len()])
                .collect(),
            rot_re,
            rot_im,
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
                // The phase modulo one cycle first, so large x loses no precision.
                let cycles = (n * xj).rem_euclid(1.0);
                let p = c * Complex64::from_polar(1.0, 2.0 * PI * cycles);
                self.re[j][i] = p.re;
                self.im[j][i] = p.im;
            }
        }
    }

    /// Write the outputs at the current x into `out` and advance by dx.
    pub fn next(&mut self, out: &mut [f64]) {
        if self.k > 0 && self.k % REANCHOR == 0 {
            self.anchor();
        }
        for (j, o) in out.iter_mut().enumerate().take(self.src.len()) {
            let t = self.src[j];
            let (cr, ci) = (&self.rot_re[t], &self.rot_im[t]);
            let (re, im) = (&mut self.re[j], &mut self.im[j]);
            let mut acc = 0.0;
            for i in 0..re.len() {
                let (a, b) = (re[i], im[i]);
                acc += a;
                re[i] = a * cr[i] - b * ci[i];
                im[i] = a * ci[i] + b * cr[i];
            }
            *o = acc;
        }
        self.k += 1;
    }
}

/// The two tracks of one seed: left on stream 0, right on stream 1 (independent), or right
/// coherent with left through `gamma` (γ at each of left's frequencies; see `coherence_at`).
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
        if n.windows(2).any(|w| !(w[1] > w[0])) || n.iter().any(|v| !v.is_finite()) {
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
                assert!((z[j] - direct).abs() < 1e-12, "k={k} j={j}");
            }
        }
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
