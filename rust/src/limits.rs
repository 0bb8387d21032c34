//! The memory limit of one request. Every call that allocates in proportion to what the caller
//! asks for (samples of a trajectory, points of a road or a grid, seeds ...) first estimates the
//! bytes with [`reserve`] and refuses a request above the limit with [`KdsError::TooLarge`],
//! which says how big it would have been: a typo such as `t_end=1e5` or `dx_m=1e-12` must be an
//! error, not an abort of the whole process when the allocation fails.
//!
//! The limit is [`DEFAULT_MEMORY_LIMIT`] unless the environment variable `KDS_MEMORY_LIMIT` (read
//! once, bytes, with an optional suffix K, M, G or T for powers of 1024, e.g. `16G`) or
//! [`set_memory_limit`] says otherwise.

use crate::error::{KdsError, Result};
use std::sync::atomic::{AtomicU64, Ordering};

/// The default memory limit of one request: 4 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 4 << 30;

/// 0: not read from the environment yet.
static LIMIT: AtomicU64 = AtomicU64::new(0);

/// Parse a byte count such as `"4294967296"`, `"512M"` or `"16G"`.
pub fn parse_bytes(text: &str) -> Option<u64> {
    let text = text.trim();
    let (digits, shift) = match text.chars().last()?.to_ascii_uppercase() {
        'K' => (&text[..text.len() - 1], 10),
        'M' => (&text[..text.len() - 1], 20),
        'G' => (&text[..text.len() - 1], 30),
        'T' => (&text[..text.len() - 1], 40),
        _ => (text, 0),
    };
    let value: f64 = digits.trim().parse().ok()?;
    let bytes = value * (1u64 << shift) as f64;
    (bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// The current limit in bytes.
pub fn memory_limit() -> u64 {
    match LIMIT.load(Ordering::Relaxed) {
        0 => {
            let from_env = std::env::var("KDS_MEMORY_LIMIT")
                .ok()
                .and_then(|v| parse_bytes(&v))
                .unwrap_or(DEFAULT_MEMORY_LIMIT);
            // A concurrent set_memory_limit wins over the environment.
            match LIMIT.compare_exchange(0, from_env, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => from_env,
                Err(set) => set,
            }
        }
        limit => limit,
    }
}

/// Set the limit (None: back to the environment's or the default). Refuses 0.
pub fn set_memory_limit(bytes: Option<u64>) -> Result<()> {
    match bytes {
        Some(0) => Err(KdsError::invalid_input(
            "memory limit",
            "must be ≥ 1 byte, got 0",
        )),
        Some(b) => {
            LIMIT.store(b, Ordering::Relaxed);
            Ok(())
        }
        None => {
            LIMIT.store(0, Ordering::Relaxed);
            Ok(())
        }
    }
}

/// Check that `count` items of `bytes_each` bytes fit the limit, and return `count` as a usize.
/// `count` is a float so that a request can be estimated before it overflows an integer
/// (`t_end / dt` with `t_end = 1e300`); it must be finite and ≥ 0 (rounded up). `what` names the
/// request ("trajectory samples", "road points" ...).
pub fn reserve(what: &str, count: f64, bytes_each: usize) -> Result<usize> {
    if !(count.is_finite() && count >= 0.0) {
        return Err(KdsError::invalid_input(
            what,
            format!("the request needs {count} items; it must be a finite count"),
        ));
    }
    let count = count.ceil();
    let bytes = count * bytes_each as f64;
    let limit = memory_limit();
    if bytes > limit as f64 {
        return Err(KdsError::TooLarge {
            what: what.to_string(),
            bytes,
            limit,
        });
    }
    Ok(count as usize)
}

/// A byte count for people: "25.6 GB (23.8 GiB)".
pub fn human_bytes(bytes: f64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit + 1 == UNITS.len() && value >= 1024.0 {
        return format!("{bytes:.3e} B");
    }
    format!("{value:.1} {}", UNITS[unit])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_counts_parse_with_binary_suffixes() {
        assert_eq!(parse_bytes("1024"), Some(1024));
        assert_eq!(parse_bytes("512M"), Some(512 << 20));
        assert_eq!(parse_bytes(" 16g "), Some(16 << 30));
        assert_eq!(parse_bytes("1.5K"), Some(1536));
        for bad in ["", "G", "-1", "0", "nan", "1e30T", "lots"] {
            assert_eq!(parse_bytes(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn requests_above_the_limit_are_refused_with_their_size() {
        // The default (or the environment's) limit is far above 1 MiB and far below 1e15 B.
        assert_eq!(reserve("points", 1000.0, 8), Ok(1000));
        match reserve("road points", 1e14, 8) {
            Err(KdsError::TooLarge { what, bytes, .. }) => {
                assert_eq!(what, "road points");
                assert_eq!(bytes, 8e14);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            reserve("samples", f64::INFINITY, 8),
            Err(KdsError::InvalidInput { .. })
        ));
        assert!(matches!(
            reserve("samples", f64::NAN, 8),
            Err(KdsError::InvalidInput { .. })
        ));
    }

    #[test]
    fn human_bytes_reads_well() {
        assert_eq!(human_bytes(512.0), "512.0 B");
        assert_eq!(human_bytes(25.6e9), "23.8 GiB");
    }
}
