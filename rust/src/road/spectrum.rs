//! The ISO 8608 displacement spectrum G_d(n) = G_d(n_0) (n / n_0)^−w, its classes, and the
//! left/right coherence table.

use crate::error::{KdsError, Result};

/// ISO 8608 reference spatial frequency n_0 (cycles/m).
pub const N0: f64 = 0.1;
/// Default spatial band of MODEL.md §6 (cycles/m): ISO 8608's 0.011–2.83 cycles/m.
pub const BAND: (f64, f64) = (0.011, 2.83);
/// ISO 8608 waviness w of every class.
pub const ISO_WAVINESS: f64 = 2.0;
/// The ISO 8608 classes, smoothest first.
pub const CLASSES: [char; 8] = ['A', 'B', 'C', 'D', 'E', 'F', 'G', 'H'];
/// G_d(n_0) of class A (m³).
pub const CLASS_A_GD0: f64 = 16e-6;
/// G_d(n_0) grows by this factor from one class to the next.
pub const CLASS_RATIO: f64 = 4.0;

/// G_d(n_0) of ISO 8608 class A..H: 16e-6 · 4^k m³ (k = 0 for A).
pub fn class_gd0(class: char) -> Result<f64> {
    let upper = class.to_ascii_uppercase();
    let k = CLASSES.iter().position(|&c| c == upper).ok_or_else(|| {
        KdsError::invalid_input(
            "road_class",
            format!("unknown ISO 8608 class {class:?}; classes are A..H"),
        )
    })?;
    // k < 8, so the conversion is exact.
    Ok(CLASS_A_GD0 * CLASS_RATIO.powi(k as i32))
}

/// One-sided spatial displacement PSD G_d(n) = G_d(n_0) (n / n_0)^−w (m³ = m²/(cycles/m)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialPsd {
    /// G_d(n_0) (m³).
    pub gd0: f64,
    /// Reference spatial frequency n_0 (cycles/m).
    pub n0: f64,
    /// Waviness w.
    pub waviness: f64,
}

impl SpatialPsd {
    /// The spectrum of ISO 8608 class `class` (A..H, either case).
    pub fn iso(class: char) -> Result<Self> {
        Ok(SpatialPsd {
            gd0: class_gd0(class)?,
            n0: N0,
            waviness: ISO_WAVINESS,
        })
    }

    /// A checked spectrum: G_d(n_0) and n_0 finite and > 0, w finite.
    pub fn new(gd0: f64, n0: f64, waviness: f64) -> Result<Self> {
        for (name, v, unit) in [("G_d(n_0)", gd0, "m^3"), ("n_0", n0, "cycles/m")] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KdsError::invalid_input(
                    name,
                    format!("must be finite and > 0 {unit}, got {v}"),
                ));
            }
        }
        if !waviness.is_finite() {
            return Err(KdsError::invalid_input(
                "waviness",
                format!("must be finite, got {waviness}"),
            ));
        }
        Ok(SpatialPsd { gd0, n0, waviness })
    }

    /// G_d(n) (m³) at spatial frequency n (cycles/m).
    #[inline]
    pub fn at(&self, n: f64) -> f64 {
        self.gd0 * (n / self.n0).powf(-self.waviness)
    }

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
    fn unknown_class_is_refused() {
        assert!(class_gd0('I').is_err());
        assert!((class_gd0('c').unwrap() - 256e-6).abs() < 1e-18);
        assert_eq!(class_gd0('H').unwrap(), 16e-6 * 4f64.powi(7));
    }

    #[test]
    fn coherence_table_interpolates() {
        let t = CoherenceTable::new(vec![0.0, 1.0], vec![1.0, 0.0]).unwrap();
        assert!((t.at(0.25) - 0.75).abs() < 1e-15);
        assert_eq!(t.at(5.0), 0.0);
        assert!(CoherenceTable::new(vec![1.0, 0.5], vec![0.0, 0.0]).is_err());
    }
}
