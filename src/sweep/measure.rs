//! What an orbit sweep records: the stroboscopic protocol, the observable and the histogram.

use crate::analysis::orbit::Strobe;
use crate::error::{Error, Result};
use crate::model::{check_range, Model};

/// Most leading samples used to find an automatic y range.
pub const PILOT_MAX: u32 = 64;

/// A stroboscopic orbit diagram: per instance, `strobe.transient_periods` discarded periods,
/// then `strobe.samples` samples of observable `observable` of the model binned into `bins` rows over `y_range`.
///
/// With `y_range = None` the range is found from the first `pilot()` samples of every
/// instance still running after them (see [`auto_range`]); those samples are kept and binned
/// once the range is known, so no extra integration is needed. Later samples outside the
/// range are counted per instance (`OrbitResult::out_of_range`), never clamped into the edge
/// bins. Samples of instances that diverge or touch the rail are never binned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitMeasure {
    /// Steps per period, transient and samples.
    pub strobe: Strobe,
    /// Index of the sampled quantity in the model's `observables()`.
    pub observable: usize,
    /// Histogram rows.
    pub bins: u32,
    /// Histogram range (lo < hi), or `None` for the automatic range.
    pub y_range: Option<(f64, f64)>,
    /// Trailing samples kept per instance (for the apparent period).
    pub tail: u32,
}

impl OrbitMeasure {
    /// Leading samples used for the automatic range: min(samples, PILOT_MAX), or 0 when the
    /// range is given.
    pub fn pilot(&self) -> u32 {
        match self.y_range {
            Some(_) => 0,
            None => self.strobe.samples.min(PILOT_MAX),
        }
    }

    /// Checks every field for a sweep of `columns` columns of `model`; errors name
    /// `<path>.steps_per_period`, `<path>.bins`, `<path>.observable` ...
    pub fn validate(&self, path: &str, model: &Model, columns: u32) -> Result<()> {
        let s = &self.strobe;
        let f = |name: &str| format!("{path}.{name}");
        if self.observable >= model.observables().len() {
            return Err(Error::OutOfRange {
                field: f("observable"),
                value: self.observable.to_string(),
                allowed: format!(
                    "0..{} (the observables of model {})",
                    model.observables().len(),
                    model.name()
                ),
            });
        }
        check_range(
            &f("steps_per_period"),
            s.steps_per_period as f64,
            4.0,
            65536.0,
        )?;
        check_range(
            &f("transient_periods"),
            s.transient_periods as f64,
            0.0,
            1e6,
        )?;
        check_range(&f("samples"), s.samples as f64, 1.0, 1e6)?;
        let total = s.steps_per_period as u64 * (s.transient_periods as u64 + s.samples as u64);
        if total > u32::MAX as u64 {
            return Err(Error::OutOfRange {
                field: f("transient_periods"),
                value: format!("{} steps per instance", total),
                allowed: format!(
                    "(transient_periods + samples) * steps_per_period <= {}",
                    u32::MAX
                ),
            });
        }
        check_range(&f("bins"), self.bins as f64, 1.0, 16384.0)?;
        if self.bins as u64 * columns as u64 > 1 << 26 {
            return Err(Error::OutOfRange {
                field: f("bins"),
                value: format!("{} bins x {columns} columns", self.bins),
                allowed: format!("at most {} histogram cells", 1u64 << 26),
            });
        }
        check_range(
            &f("tail"),
            self.tail as f64,
            0.0,
            (s.samples.min(1024)) as f64,
        )?;
        if let Some((lo, hi)) = self.y_range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(Error::invalid(
                    f("y_range"),
                    format!("[{lo}, {hi}] must be finite with lo < hi"),
                ));
            }
        }
        Ok(())
    }
}

/// Histogram row of `y` for rows of height 1/`scale` from `lo` to `hi`
/// (`scale = bins / (hi - lo)`): floor((y - lo) scale), with y = hi in the top row; `None`
/// outside [lo, hi] or for NaN (`bin_sample` in `shaders/orbit.wgsl`).
#[inline]
pub fn bin_index(y: f64, lo: f64, hi: f64, scale: f64, bins: u32) -> Option<u32> {
    if !(y >= lo && y <= hi) {
        return None;
    }
    Some((((y - lo) * scale) as u32).min(bins - 1))
}

/// Instances whose pilot extremes are ignored on each side by [`auto_range`], per instance.
pub const AUTO_RANGE_TRIM: f64 = 0.005;

/// The automatic y range from the pilot extremes `(min, max)` of the instances that took a
/// sample: from the smallest minimum to the largest maximum, except that with 200 or more
/// instances the most extreme 0.5 % on each side are ignored (rare wild orbits near a
/// divergence boundary would otherwise squash the diagram; their samples beyond the range
/// are counted as outside). The range is then widened on each side by 5 % of its span or
/// 1 % of its largest magnitude, whichever is more (by 1 when both are 0). `(-1, 1)` when no
/// instance took a sample.
pub fn auto_range(extents: impl IntoIterator<Item = (f64, f64)>) -> (f64, f64) {
    let (mut mins, mut maxs): (Vec<f64>, Vec<f64>) = extents.into_iter().unzip();
    if mins.is_empty() {
        return (-1.0, 1.0);
    }
    mins.sort_by(f64::total_cmp);
    maxs.sort_by(f64::total_cmp);
    let skip = if mins.len() >= 200 {
        (AUTO_RANGE_TRIM * mins.len() as f64) as usize
    } else {
        0
    };
    let (lo, hi) = (mins[skip], maxs[maxs.len() - 1 - skip]);
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = (0.05 * (hi - lo)).max(0.01 * lo.abs().max(hi.abs()));
    // A floor keeps bins / span finite in f32 for near-constant, tiny observables.
    let pad = if pad > 0.0 { pad.max(1e-9) } else { 1.0 };
    (lo - pad, hi + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the padding rule by hand.
    #[test]
    fn auto_range_pads_the_span() {
        assert_eq!(auto_range([(0.0, 1.0), (-1.0, 0.5)]), (-1.1, 1.1));
        assert_eq!(auto_range([(200.0, 200.0)]), (198.0, 202.0));
        assert_eq!(auto_range([(100.0, 101.0)]), (98.99, 102.01));
        assert_eq!(auto_range([(0.0, 0.0)]), (-1.0, 1.0));
        assert_eq!(auto_range([(1e-36, 1e-36)]), (1e-36 - 1e-9, 1e-36 + 1e-9));
        assert_eq!(auto_range(std::iter::empty()), (-1.0, 1.0));
        // 400 instances in [0, 1] and 2 wild ones: the 0.5 % (2) most extreme are ignored.
        let mut many: Vec<(f64, f64)> = (0..400).map(|_| (0.0, 1.0)).collect();
        many.extend([(-500.0, 1.0), (0.0, 900.0)]);
        assert_eq!(auto_range(many), (-0.05, 1.05));
    }
}
