//! Period of a stroboscopic sequence (MODEL.md §7: smallest P with
//! max |X_{n+P} - X_n| < tol * max |X| over the kept samples).

use crate::model::State;

/// The longest period every command searches for (phase portraits, `lyapunov`), in forcing
/// periods; a window needs `2 * MAX_PERIOD` samples to rule out every period up to it.
pub const MAX_PERIOD: usize = 150;

/// The smallest period `P <= max_period` of `samples`, or `None` (aperiodic, or too few
/// samples to tell: at least `2 P` samples are needed to accept `P`).
///
/// `tol` is relative to the attractor size max |X| (all four components).
pub fn detect_period(samples: &[State], tol: f64, max_period: usize) -> Option<usize> {
    let size = samples.iter().map(|s| s.amax()).fold(0.0, f64::max);
    let eps = tol * size.max(f64::MIN_POSITIVE);
    (1..=max_period.min(samples.len() / 2)).find(|&p| {
        samples
            .iter()
            .zip(&samples[p..])
            .all(|(a, b)| (b - a).amax() < eps)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: hand-made sequences of known period.
    #[test]
    fn finds_the_smallest_period_of_synthetic_sequences() {
        let seq = |p: usize, n: usize| -> Vec<State> {
            (0..n)
                .map(|i| State::new((i % p) as f64 + 1.0, 0.0, 0.0, 0.0))
                .collect()
        };
        assert_eq!(detect_period(&seq(1, 20), 1e-6, 10), Some(1));
        assert_eq!(detect_period(&seq(2, 20), 1e-6, 10), Some(2));
        assert_eq!(detect_period(&seq(7, 40), 1e-6, 10), Some(7));
        assert_eq!(detect_period(&seq(7, 40), 1e-6, 5), None);
        // Too short to accept period 7.
        assert_eq!(detect_period(&seq(7, 10), 1e-6, 10), None);
    }
}
