//! The log|det T(s)| landscape: the one definition of its grid over the s-plane, shared by the
//! root search (its minima seed Newton), the paper's Nelder–Mead method and the landscape figure.
//!
//! The grid spans Re s ∈ [−r, 0.05 r], Im s ∈ [0, r] with r = 2π f_hi: the upper half of the
//! band's disk (roots come in conjugate pairs) and a margin to the right, where an unstable root
//! would sit.

use super::characteristic::ModalSystem;
use crate::error::{KdsError, Result};
use num_complex::Complex64 as C64;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Points per side of the landscape that seeds the root search, by default.
pub const DEFAULT_GRID: usize = 48;
/// The most points per side a landscape may have (16.7 million evaluations).
pub const MAX_GRID: usize = 4096;

/// The grid's radius r = 2π f_hi (rad/s).
pub fn radius(f_hi: f64) -> f64 {
    2.0 * PI * f_hi
}

/// Grid point (i, j) of an n × n grid of radius r: Re from −r (i = 0) to 0.05 r (i = n − 1),
/// Im from 0 (j = 0, the real axis) to r.
pub fn grid_point(i: usize, j: usize, n: usize, r: f64) -> C64 {
    let t = |k: usize| k as f64 / (n - 1) as f64;
    C64::new(-r + 1.05 * r * t(i), r * t(j))
}

/// log|det T(s)| on the n × n grid of radius r, row i (Re) major.
#[derive(Clone, Debug)]
pub struct Landscape {
    pub n: usize,
    pub radius: f64,
    /// values[i * n + j] at `grid_point(i, j, n, radius)`.
    pub values: Vec<f64>,
}

impl Landscape {
    /// Check a landscape's band edge f_hi (Hz) and size n.
    pub fn check(f_hi: f64, n: usize) -> Result<()> {
        if !(f_hi.is_finite() && f_hi > 0.0) {
            return Err(KdsError::invalid_input(
                "f_hi",
                format!("must be finite and > 0 Hz, got {f_hi}"),
            ));
        }
        if !(2..=MAX_GRID).contains(&n) {
            return Err(KdsError::invalid_input(
                "n",
                format!("must be an integer in [2, {MAX_GRID}] points per side, got {n}"),
            ));
        }
        Ok(())
    }

    /// `f(s)` on the grid of radius r, serially (the search's seeding: small grids, and the
    /// caller may itself run in parallel).
    pub fn of<F: Fn(C64) -> f64>(f: F, r: f64, n: usize) -> Self {
        let values = (0..n * n)
            .map(|k| match crate::interrupt::check() {
                Ok(()) => f(grid_point(k / n, k % n, n, r)),
                Err(_) => f64::NAN,
            })
            .collect();
        Landscape {
            n,
            radius: r,
            values,
        }
    }

    /// log|det T| of `sys` up to f_hi (Hz), in parallel on the current rayon pool (the binding
    /// runs it in a pool of its own). Equal to the serial evaluation point by point.
    pub fn log_abs_det(sys: &ModalSystem, f_hi: f64, n: usize) -> Result<Self> {
        Self::check(f_hi, n)?;
        let r = radius(f_hi);
        let values = (0..n * n)
            .into_par_iter()
            .map(|k| {
                crate::interrupt::check()?;
                Ok(sys.log_abs_det(grid_point(k / n, k % n, n, r)))
            })
            .collect::<Result<_>>()?;
        Ok(Landscape {
            n,
            radius: r,
            values,
        })
    }

    /// The value at grid point (i, j).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.n + j]
    }

    /// Re s of the grid's rows and Im s of its columns.
    pub fn axes(&self) -> (Vec<f64>, Vec<f64>) {
        let (n, r) = (self.n, self.radius);
        (
            (0..n).map(|i| grid_point(i, 0, n, r).re).collect(),
            (0..n).map(|j| grid_point(0, j, n, r).im).collect(),
        )
    }

    /// Whether (i, j) is no larger than its eight neighbours (1 ≤ i ≤ n − 2, j ≤ n − 2).
    /// Column j = 0 is the real axis: its neighbour below is the mirror of the one above
    /// (log|det| is symmetric under s → s̄), so real roots get seeds too.
    pub fn is_minimum(&self, i: usize, j: usize) -> bool {
        let v = self.at(i, j);
        (-1i64..=1).all(|di| {
            (-1i64..=1).all(|dj| {
                let jj = (j as i64 + dj).unsigned_abs() as usize;
                (di == 0 && dj == 0) || v <= self.at((i as i64 + di) as usize, jj)
            })
        })
    }

    /// The grid points that are local minima, in row order.
    pub fn minima(&self) -> Vec<C64> {
        let n = self.n;
        (1..n - 1)
            .flat_map(|i| (0..n - 1).map(move |j| (i, j)))
            .filter(|&(i, j)| self.is_minimum(i, j))
            .map(|(i, j)| grid_point(i, j, n, self.radius))
            .collect()
    }
}
