//! Numbers as people read them: shortest round-trip text, exponent form at extreme
//! magnitudes (for CSV cells, legends, ranges in messages and tables).

/// Shortest round-trip text of `v`: plain where |v| lies in `plain` (or v = 0), exponent
/// form otherwise (1.5e6 rather than 1500000).
pub fn shortest(v: f64, plain: std::ops::Range<f64>) -> String {
    let a = v.abs();
    if a != 0.0 && !plain.contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
