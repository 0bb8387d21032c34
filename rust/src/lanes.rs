//! Lane arithmetic: `W` independent runs side by side, one `f64` each, so that one batch of
//! the hot loop steps W runs with vector instructions (structure of arrays). A single run is
//! `W = 1` through the same code, which is what makes a run in a batch bit-identical to the
//! run alone: every lane sees the same IEEE operations in the same order (Rust never fuses a
//! multiply and an add on its own, and no operation here depends on the lane count).
//!
//! `Lanes<4, true>` is the same four lanes with explicit AVX instructions for the arithmetic
//! (one 256-bit register each): left to itself, the compiler's vectorizer may pack the kernel's
//! 4 × 4 blocks (four stations × four lanes) across stations instead, with a transpose per
//! operation — which it did in the extension module but not in the benchmark binary, for the
//! same source (the batch ran at half speed from Python). The explicit form fixes the packing
//! wherever the loop is compiled. Its contract: a `Lanes<_, true>` is only ever computed with in
//! code reached after `is_x86_feature_detected!("avx2")` (`integrate::lockstep::rk4_avx2`, the
//! hot loop's AVX2 build, alone or batched); debug builds assert it, and the module is private
//! to the crate so that nothing outside can break it. Other widths, and other architectures,
//! use the portable arithmetic whatever the flag says.
//!
//! The transcendentals the hot loop needs are here too, in plain arithmetic and bit operations
//! (no libm call), so that they vectorize and give every lane the same bits: [`Power`], the gas
//! law's r^(1/n) by table (relative error below 2e-15, tested), and for its rare out-of-table
//! arguments [`exp`] and [`ln`], the fdlibm/musl algorithms (within 1 ulp). All are well
//! inside the 1e-14 relative accuracy the hot path's contract allows.

// fdlibm's constants are quoted with the digits they were published with (each rounds to the
// double the algorithm's error analysis assumes).
#![allow(clippy::excessive_precision)]

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// `W` values, one per run of a batch; `AVX`: explicit AVX arithmetic for `W = 4` (see the
/// module's contract).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const W: usize, const AVX: bool = false>(pub [f64; W]);

impl<const W: usize, const AVX: bool> Default for Lanes<W, AVX> {
    fn default() -> Self {
        Lanes([0.0; W])
    }
}

impl<const W: usize, const AVX: bool> Lanes<W, AVX> {
    /// Whether this width and flag take the explicit AVX arithmetic.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    const EXPLICIT_AVX: bool = AVX && W == 4 && cfg!(target_arch = "x86_64");

    pub const ZERO: Self = Lanes([0.0; W]);

    #[inline(always)]
    pub fn splat(value: f64) -> Self {
        Lanes([value; W])
    }

    /// The lanes of `f` applied to each value (straight-line code the vectorizer packs).
    /// Plain loops, here and in the operators: `std::array::from_fn`'s closures are not
    /// always inlined, which costs the hot loop an order of magnitude.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self;
        for l in 0..W {
            out.0[l] = f(self.0[l]);
        }
        out
    }

    /// Lane-wise `f(self, other)`.
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self;
        for l in 0..W {
            out.0[l] = f(self.0[l], other.0[l]);
        }
        out
    }

    #[inline(always)]
    pub fn abs(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        if Self::EXPLICIT_AVX {
            return avx::abs(self);
        }
        self.map(f64::abs)
    }
}

/// The arithmetic of `Lanes<4, true>`: the same IEEE operations as the portable form, one AVX
/// instruction for all four lanes (sign operations as bit masks, as `-x` and `abs` are).
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Lanes;
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_andnot_pd, _mm256_div_pd, _mm256_loadu_pd, _mm256_mul_pd,
        _mm256_set1_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
    };

    #[inline(always)]
    fn load<const W: usize, const AVX: bool>(a: &Lanes<W, AVX>) -> __m256d {
        // Folded away for the one width that gets here (`EXPLICIT_AVX`).
        assert!(W == 4, "AVX lanes are four wide");
        debug_assert!(std::arch::is_x86_feature_detected!("avx"));
        // SAFETY: four f64 are read (W == 4, asserted); AVX is present (the module's
        // contract).
        unsafe { _mm256_loadu_pd(a.0.as_ptr()) }
    }

    #[inline(always)]
    fn store<const W: usize, const AVX: bool>(v: __m256d) -> Lanes<W, AVX> {
        assert!(W == 4, "AVX lanes are four wide");
        let mut out = Lanes::ZERO;
        // SAFETY: four f64 are written (W == 4, asserted); AVX as in `load`.
        unsafe { _mm256_storeu_pd(out.0.as_mut_ptr(), v) };
        out
    }

    macro_rules! binary {
        ($name:ident, $intrinsic:ident) => {
            #[inline(always)]
            pub fn $name<const W: usize, const AVX: bool>(
                a: Lanes<W, AVX>,
                b: Lanes<W, AVX>,
            ) -> Lanes<W, AVX> {
                // SAFETY: AVX is present (the module's contract).
                store(unsafe { $intrinsic(load(&a), load(&b)) })
            }
        };
    }
    binary!(add, _mm256_add_pd);
    binary!(sub, _mm256_sub_pd);
    binary!(mul, _mm256_mul_pd);
    binary!(div, _mm256_div_pd);

    #[inline(always)]
    pub fn neg<const W: usize, const AVX: bool>(a: Lanes<W, AVX>) -> Lanes<W, AVX> {
        // SAFETY: AVX is present (the module's contract).
        store(unsafe { _mm256_xor_pd(load(&a), _mm256_set1_pd(-0.0)) })
    }

    #[inline(always)]
    pub fn abs<const W: usize, const AVX: bool>(a: Lanes<W, AVX>) -> Lanes<W, AVX> {
        // SAFETY: AVX is present (the module's contract).
        store(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), load(&a)) })
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt, $assign_trait:ident, $assign:ident) => {
        impl<const W: usize, const AVX: bool> $trait for Lanes<W, AVX> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                #[cfg(target_arch = "x86_64")]
                if Self::EXPLICIT_AVX {
                    return avx::$method(self, rhs);
                }
                self.zip(rhs, |a, b| a $op b)
            }
        }
        impl<const W: usize, const AVX: bool> $assign_trait for Lanes<W, AVX> {
            /// As a whole-value update: lane-by-lane stores read back as one vector would
            /// defeat store forwarding (it cost the batch loop half its speed).
            #[inline(always)]
            fn $assign(&mut self, rhs: Self) {
                *self = *self $op rhs;
            }
        }
    };
}
lane_op!(Add, add, +, AddAssign, add_assign);
lane_op!(Sub, sub, -, SubAssign, sub_assign);
lane_op!(Mul, mul, *, MulAssign, mul_assign);
lane_op!(Div, div, /, DivAssign, div_assign);

/// A scalar times every lane (the step sizes and RK4 weights are the same for all lanes).
impl<const W: usize, const AVX: bool> Mul<Lanes<W, AVX>> for f64 {
    type Output = Lanes<W, AVX>;
    #[inline(always)]
    fn mul(self, rhs: Lanes<W, AVX>) -> Lanes<W, AVX> {
        Lanes::splat(self) * rhs
    }
}

impl<const W: usize, const AVX: bool> Neg for Lanes<W, AVX> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        if Self::EXPLICIT_AVX {
            return avx::neg(self);
        }
        self.map(|a| -a)
    }
}

/// 1.5 · 2^52: adding it rounds a double of magnitude < 2^51 to the nearest integer (ties to
/// even) and leaves that integer in the low bits of the sum's mantissa.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// e^x, fdlibm's algorithm (musl `exp.c`): x = k ln 2 + r with |r| ≤ ln 2 / 2, a degree-5
/// minimax polynomial in r², then 2^k by building the exponent bits. Error < 1 ulp; inf above
/// ln(f64::MAX), 0 below the smallest subnormal, NaN for NaN.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const INV_LN2: f64 = std::f64::consts::LOG2_E;
    const P1: f64 = 1.666_666_666_666_660_190_37e-1;
    const P2: f64 = -2.777_777_777_701_559_338_42e-3;
    const P3: f64 = 6.613_756_321_437_934_361_17e-5;
    const P4: f64 = -1.653_390_220_546_525_153_90e-6;
    const P5: f64 = 4.138_136_797_057_238_460_39e-8;
    // Beyond these every result is inf or 0; the clamp keeps k's exponent bits in range (a NaN
    // gives meaningless bits, and NaN is returned at the end).
    let xc = x.clamp(-746.0, 710.0);
    let t = xc * INV_LN2 + ROUND_MAGIC;
    let kf = t - ROUND_MAGIC;
    let k = (t.to_bits().wrapping_sub(ROUND_MAGIC.to_bits())) as i64;
    let hi = xc - kf * LN2_HI;
    let lo = kf * LN2_LO;
    let r = hi - lo;
    let rr = r * r;
    let c = r - rr * (P1 + rr * (P2 + rr * (P3 + rr * (P4 + rr * P5))));
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    // 2^k as two factors, so that k in [-1076, 1024] never leaves the exponent's range:
    // 2^(k-64) · 2^64 for k > 0, 2^(k+64) · 2^-64 otherwise.
    let (bias, unscale) = if k > 0 {
        (-64, f64::from_bits((1023 + 64) << 52))
    } else {
        (64, f64::from_bits((1023 - 64) << 52))
    };
    let scale = f64::from_bits((k.wrapping_add(bias + 1023) as u64) << 52);
    let e = y * scale * unscale;
    if x.is_nan() {
        x
    } else {
        e
    }
}

/// ln x, fdlibm's algorithm (musl `log.c`): x = 2^k (1 + f) with 1 + f in [√2/2, √2),
/// s = f / (2 + f) and a degree-14 minimax polynomial in s. Error < 1 ulp for positive normal
/// x; NaN for x ≤ 0 and NaN, inf for inf. (Subnormal x, below 2.2e-308, is not supported:
/// the pressure ratios it is used for never come near.)
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    const LG1: f64 = 6.666_666_666_666_735_130e-1;
    const LG2: f64 = 3.999_999_999_940_941_908e-1;
    const LG3: f64 = 2.857_142_874_366_239_149e-1;
    const LG4: f64 = 2.222_219_843_214_978_396e-1;
    const LG5: f64 = 1.818_357_216_161_805_012e-1;
    const LG6: f64 = 1.531_383_769_920_937_332e-1;
    const LG7: f64 = 1.479_819_860_511_658_591e-1;
    // 2^52 as a double: OR-ing a small integer into its mantissa and subtracting it converts
    // the integer to f64 without an int-to-float instruction (none for 64 bits before AVX-512).
    const TWO52: f64 = 4_503_599_627_370_496.0;
    let bits = x.to_bits();
    // Shift the mantissa's range so that the exponent field counts from √2/2 (musl's trick on
    // the high word).
    let high = (bits >> 32).wrapping_add(0x3ff0_0000 - 0x3fe6_a09e);
    let k = f64::from_bits(TWO52.to_bits() | ((high >> 20) & 0x7ff)) - TWO52 - 1023.0;
    let high = (high & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits((high << 32) | (bits & 0xffff_ffff));
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    let value = s * (hfsq + r) + k * LN2_LO - hfsq + f + k * LN2_HI;
    // Outside the positive finite doubles the bit manipulation means nothing: the IEEE values.
    if x > 0.0 && x < f64::INFINITY {
        value
    } else if x == f64::INFINITY {
        x
    } else {
        f64::NAN
    }
}

/// r^a for one fixed exponent a, by table: the accumulators' gas law (P_a/P_0)^(1/n) on the
/// hot loop's critical path, without a division and at about a third of exp∘ln's latency.
///
/// r = 2^e · m with m in [1, 2) and e in [-8, 7]; m = m_j (1 + δ) with m_j the first 8 bits
/// of m (256 entries) and δ < 2^-8; r^a = 2^(a e) · m_j^a · (1 + δ)^a with the first two from
/// tables (std's `powf`, within 1 ulp) and the last by its binomial series to δ^5 (the
/// remainder is below 4e-17 for every a in [0, 2]). Relative error below 2e-15 (tested); r
/// outside [2^-8, 2^8) (pressure ratios a real circuit never reaches), NaN and r ≤ 0 go
/// through [`exp`]∘[`ln`].
#[derive(Clone, Copy, Debug)]
pub struct Power {
    a: f64,
    /// Binomial coefficients C(a, k), k = 1..5.
    series: [f64; 5],
    /// 2^(a e) for e = -8..7.
    octave: [f64; 16],
    /// m_j^a and 1/m_j for m_j = 1 + j/256.
    mantissa: [f64; 256],
    inverse: [f64; 256],
}

impl Power {
    pub const MIN: f64 = 1.0 / 256.0;
    pub const MAX: f64 = 256.0;

    pub fn new(a: f64) -> Self {
        let mut series = [0.0; 5];
        let mut c = 1.0;
        for (k, s) in series.iter_mut().enumerate() {
            c *= (a - k as f64) / (k + 1) as f64;
            *s = c;
        }
        Power {
            a,
            series,
            octave: std::array::from_fn(|e| 2f64.powf(a * (e as f64 - 8.0))),
            mantissa: std::array::from_fn(|j| (1.0 + j as f64 / 256.0).powf(a)),
            inverse: std::array::from_fn(|j| 1.0 / (1.0 + j as f64 / 256.0)),
        }
    }

    /// r^a ([`Power`]).
    #[inline(always)]
    pub fn pow(&self, r: f64) -> f64 {
        if (Self::MIN..Self::MAX).contains(&r) {
            self.by_table(r)
        } else {
            exp(ln(r) * self.a)
        }
    }

    const ONE: u64 = 0x3ff0_0000_0000_0000;
    const MANTISSA: u64 = 0x000f_ffff_ffff_ffff;
    const TOP8: u64 = 0x000f_f000_0000_0000;

    /// The octave and mantissa table indices of r's bits.
    #[inline(always)]
    fn indices(bits: u64) -> (usize, usize) {
        let octave = ((bits >> 52) as usize).wrapping_sub(1023 - 8) & 15;
        (octave, ((bits >> 44) & 0xff) as usize)
    }

    /// r^a for r in [MIN, MAX) (what `pow` checks).
    #[inline(always)]
    pub fn by_table(&self, r: f64) -> f64 {
        let bits = r.to_bits();
        let (octave, j) = Self::indices(bits);
        let m = f64::from_bits((bits & Self::MANTISSA) | Self::ONE);
        let m_j = f64::from_bits((bits & Self::TOP8) | Self::ONE);
        // m − m_j is exact (same exponent, m_j is m's leading bits).
        let d = (m - m_j) * self.inverse[j];
        let [c1, c2, c3, c4, c5] = self.series;
        // Estrin's scheme: a shorter dependency chain than Horner's.
        let d2 = d * d;
        let series = (1.0 + c1 * d) + d2 * ((c2 + c3 * d) + d2 * (c4 + c5 * d));
        self.octave[octave] * self.mantissa[j] * series
    }
}

/// [`Power`] for `W` lanes, each with its own exponent: the table lookups per lane, the bit
/// manipulation and the arithmetic on whole lanes (the batch loop's gas law). Each lane gets
/// the bits [`Power::pow`] gives it.
#[derive(Clone, Debug)]
pub struct PowerLanes<const W: usize, const AVX: bool = false> {
    tables: [Power; W],
    series: [Lanes<W, AVX>; 5],
}

impl<const W: usize, const AVX: bool> PowerLanes<W, AVX> {
    pub fn new(exponents: [f64; W]) -> Self {
        let tables = exponents.map(Power::new);
        let mut series = [Lanes::ZERO; 5];
        for (k, s) in series.iter_mut().enumerate() {
            for (lane, table) in s.0.iter_mut().zip(&tables) {
                *lane = table.series[k];
            }
        }
        PowerLanes { tables, series }
    }

    /// r^a lane by lane.
    #[inline(always)]
    pub fn pow(&self, r: Lanes<W, AVX>) -> Lanes<W, AVX> {
        // Non-short-circuit, so that the test is one vector comparison; NaN fails it.
        let mut in_table = true;
        for l in 0..W {
            in_table &= (r.0[l] >= Power::MIN) & (r.0[l] < Power::MAX);
        }
        if in_table {
            self.by_table(r)
        } else {
            let mut out = r;
            for l in 0..W {
                out.0[l] = self.tables[l].pow(r.0[l]);
            }
            out
        }
    }

    /// [`Power::by_table`] on every lane, the same operations in the same order.
    #[inline(always)]
    fn by_table(&self, r: Lanes<W, AVX>) -> Lanes<W, AVX> {
        let (mut m, mut m_j) = (r, r);
        let (mut octave, mut mantissa, mut inverse) = (r, r, r);
        for l in 0..W {
            let bits = r.0[l].to_bits();
            let (e, j) = Power::indices(bits);
            m.0[l] = f64::from_bits((bits & Power::MANTISSA) | Power::ONE);
            m_j.0[l] = f64::from_bits((bits & Power::TOP8) | Power::ONE);
            let table = &self.tables[l];
            octave.0[l] = table.octave[e];
            mantissa.0[l] = table.mantissa[j];
            inverse.0[l] = table.inverse[j];
        }
        let d = (m - m_j) * inverse;
        let [c1, c2, c3, c4, c5] = self.series;
        let d2 = d * d;
        let one = Lanes::splat(1.0);
        let series = (one + c1 * d) + d2 * ((c2 + c3 * d) + d2 * (c4 + c5 * d));
        octave * mantissa * series
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative error against std (itself within 1 ulp), over a log-spaced sweep.
    fn worst(f: fn(f64) -> f64, g: fn(f64) -> f64, xs: impl Iterator<Item = f64>) -> f64 {
        xs.map(|x| {
            let (a, b) = (f(x), g(x));
            if a == b {
                0.0
            } else {
                ((a - b) / b).abs()
            }
        })
        .fold(0.0, f64::max)
    }

    #[test]
    fn exp_is_within_an_ulp_or_two_of_std() {
        // Normal results (below -708.4 they are subnormal, with fewer significant bits).
        let xs = (0..200_001).map(|i| -708.0 + 1417.0 * i as f64 / 200_000.0);
        assert!(worst(exp, f64::exp, xs) < 4.5e-16);
        let near_zero = (0..100_001).map(|i| -2.0 + 4.0 * i as f64 / 100_000.0);
        assert!(worst(exp, f64::exp, near_zero) < 4.5e-16);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(1000.0), f64::INFINITY);
        assert_eq!(exp(-1000.0), 0.0);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        // Subnormal results: close to std's (double rounding there costs at most an ulp).
        let (a, b) = (exp(-740.0), (-740.0f64).exp());
        assert!(((a - b) / b).abs() < 1e-10, "{a:e} {b:e}");
    }

    #[test]
    fn ln_is_within_an_ulp_or_two_of_std() {
        let xs = (0..200_001).map(|i| 10f64.powf(-300.0 + 600.0 * i as f64 / 200_000.0));
        assert!(worst(ln, f64::ln, xs) < 4.5e-16);
        // Pressure ratios near 1, where ln is small and relative error is hardest.
        let near_one = (0..100_001).map(|i| 0.5 + i as f64 / 100_000.0);
        assert!(worst(ln, f64::ln, near_one) < 4.5e-16);
        assert_eq!(ln(1.0), 0.0);
        assert!(ln(0.0).is_nan() && ln(-1.0).is_nan() && ln(f64::NAN).is_nan());
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn power_by_table_is_within_2e_15_of_powf() {
        for n in [1.0, 1.2, 1.4, 1.67] {
            let power = Power::new(1.0 / n);
            let sweep = (0..200_001).map(|i| 10f64.powf(-4.0 + 8.0 * i as f64 / 200_000.0));
            let worst = sweep
                .map(|r| ((power.pow(r) - r.powf(1.0 / n)) / r.powf(1.0 / n)).abs())
                .fold(0.0, f64::max);
            assert!(worst < 2e-15, "n = {n}: {worst:e}");
            assert_eq!(power.pow(1.0), 1.0);
            assert!(power.pow(-1.0).is_nan() && power.pow(f64::NAN).is_nan());
            assert!(power.pow(0.0).is_nan());
        }
    }

    #[test]
    fn avx_lanes_agree_with_portable_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if !std::arch::is_x86_feature_detected!("avx") {
            return; // the contract: no AVX lanes without AVX
        }
        let values = [
            0.3,
            -1.7,
            2.5e5,
            1e-300,
            -0.0,
            0.0,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MAX,
        ];
        // A NaN result's sign and payload are not specified by Rust (LLVM may swap the
        // operands of a product): any NaN matches any NaN; every other result bit for bit.
        let bits = |x: [f64; 4]| x.map(|v| if v.is_nan() { u64::MAX } else { v.to_bits() });
        for (i, &a) in values.iter().enumerate() {
            let x = [
                a,
                values[(i + 1) % 12],
                values[(i + 5) % 12],
                values[(i + 7) % 12],
            ];
            for &b in &values {
                let y = [b, values[(i + 3) % 12], a, values[(i + 11) % 12]];
                let (px, py) = (Lanes::<4, false>(x), Lanes::<4, false>(y));
                let (vx, vy) = (Lanes::<4, true>(x), Lanes::<4, true>(y));
                assert_eq!(bits((px + py).0), bits((vx + vy).0), "{x:?} + {y:?}");
                assert_eq!(bits((px - py).0), bits((vx - vy).0), "{x:?} - {y:?}");
                assert_eq!(bits((px * py).0), bits((vx * vy).0), "{x:?} * {y:?}");
                assert_eq!(bits((px / py).0), bits((vx / vy).0), "{x:?} / {y:?}");
                assert_eq!(bits((b * px).0), bits((b * vx).0), "{b} * {x:?}");
                assert_eq!(bits((-px).0), bits((-vx).0), "-{x:?}");
                assert_eq!(bits(px.abs().0), bits(vx.abs().0), "|{x:?}|");
                let (mut pa, mut va) = (px, vx);
                pa -= py;
                va -= vy;
                pa += px;
                va += vx;
                assert_eq!(bits(pa.0), bits(va.0));
            }
        }
    }

    #[test]
    fn lanes_agree_with_scalars_bit_for_bit() {
        let x = Lanes::<4>([0.3, 1.7, 2.5e5, 1e-3]);
        let y = Lanes([-1.0, 0.25, 3.0, 7.5]);
        let z = (x.map(ln) * y).map(exp) + x / y - 2.0 * x;
        for l in 0..4 {
            let s = exp(ln(x.0[l]) * y.0[l]) + x.0[l] / y.0[l] - 2.0 * x.0[l];
            assert_eq!(z.0[l].to_bits(), s.to_bits());
        }
    }
}
