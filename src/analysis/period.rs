//! Period of a stroboscopic sequence (MODEL.md §7: smallest P with
//! max |X_{n+P} - X_n| < tol * max |X| over the kept samples).

/// The longest period every command searches for (phase portraits, `lyapunov`), in forcing
/// periods; a window needs `2 * MAX_PERIOD` samples to rule out every period up to it.
pub const MAX_PERIOD: usize = 150;

/// The smallest period `P <= max_period` of `samples`, or `None` (aperiodic, or too few
/// samples to tell: at least `2 P` samples are needed to accept `P`).
///
/// `samples` holds `dim` values per sample; `tol` is relative to the attractor size max |X|
/// (all components).
///
/// # Panics
/// If `dim` is 0.
pub fn detect_period(samples: &[f64], dim: usize, tol: f64, max_period: usize) -> Option<usize> {
    let size = samples.iter().fold(0.0, |a: f64, x| a.max(x.abs()));
    let eps = tol * size.max(f64::MIN_POSITIVE);
    let count = samples.len() / dim;
    (1..=max_period.min(count / 2)).find(|&p| {
        samples
            .iter()
            .zip(&samples[p * dim..])
            .all(|(a, b)| (b - a).abs() < eps)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: hand-made sequences of known period.
    #[test]
    fn finds_the_smallest_period_of_synthetic_sequences() {
        let seq = |p: usize, n: usize| -> Vec<f64> {
            (0..n)
                .flat_map(|i| [0.0, (i % p) as f64 + 1.0, 0.0])
                .collect()
        };
        assert_eq!(detect_period(&seq(1, 20), 3, 1e-6, 10), Some(1));
        assert_eq!(detect_period(&seq(2, 20), 3, 1e-6, 10), Some(2));
        assert_eq!(detect_period(&seq(7, 40), 3, 1e-6, 10), Some(7));
        assert_eq!(detect_period(&seq(7, 40), 3, 1e-6, 5), None);
        // Too short to accept period 7.
        assert_eq!(detect_period(&seq(7, 10), 3, 1e-6, 10), None);
    }
}
