//! "Nice" axis ticks (1, 2 or 5 times a power of ten) and their labels; decade ticks for
//! logarithmic colour bars.

/// A tick step `mantissa * 10^exponent` with mantissa 1, 2 or 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Step {
    mantissa: i64,
    exponent: i32,
}

impl Step {
    /// The step nearest (Heckbert's rounding) to `raw` > 0.
    fn near(raw: f64) -> Step {
        let exponent = raw.log10().floor() as i32;
        let m = raw / pow10(exponent);
        let (mantissa, bump) = match m {
            m if m < 1.5 => (1, 0),
            m if m < 3.0 => (2, 0),
            m if m < 7.0 => (5, 0),
            _ => (1, 1),
        };
        Step {
            mantissa,
            exponent: exponent + bump,
        }
    }

    /// The next smaller step (5 -> 2 -> 1 -> 0.5 ...).
    fn smaller(self) -> Step {
        match self.mantissa {
            5 => Step {
                mantissa: 2,
                ..self
            },
            2 => Step {
                mantissa: 1,
                ..self
            },
            _ => Step {
                mantissa: 5,
                exponent: self.exponent - 1,
            },
        }
    }

    fn value(self) -> f64 {
        self.mantissa as f64 * pow10(self.exponent)
    }

    /// i * step, computed so that e.g. 3 * 0.2 is exactly the double nearest 0.6.
    fn times(self, i: i64) -> f64 {
        let n = (i * self.mantissa) as f64;
        // Dividing by an exact power of ten rounds once; 1e-300 and below are not exact
        // reciprocals of a finite power, so multiply there.
        if self.exponent >= 0 || self.exponent < -300 {
            n * pow10(self.exponent)
        } else {
            n / pow10(-self.exponent)
        }
    }
}

/// 10^e as the double nearest the exact value.
fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
}

/// Ticks at multiples of a 1-2-5 step inside [lo, hi] (either order), about `target` of
/// them and never fewer than two unless the range is a single value (then that value).
/// Non-finite input gives no ticks.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    if !(hi - lo).is_finite() {
        return Vec::new();
    }
    if hi - lo <= hi.abs().max(lo.abs()) * 1e-14 {
        return vec![lo];
    }
    let mut step = Step::near((hi - lo) / target.max(1) as f64);
    loop {
        let ticks = ticks_with(lo, hi, step);
        if ticks.len() >= 2 || step.value() < (hi - lo) * 1e-6 {
            return ticks;
        }
        step = step.smaller();
    }
}

fn ticks_with(lo: f64, hi: f64, step: Step) -> Vec<f64> {
    let s = step.value();
    let eps = 1e-9;
    let first = (lo / s - eps).ceil() as i64;
    let last = (hi / s + eps).floor() as i64;
    (first..=last).map(|i| step.times(i) + 0.0).collect()
}

/// Labels for evenly spaced `ticks` (as from [`nice_ticks`]), with as many decimals as the
/// spacing needs; scientific notation (e.g. `2.5e-7`) when the largest magnitude is at
/// least 1e5 or below 1e-3. Zero is never written as "-0".
pub fn format_ticks(ticks: &[f64]) -> Vec<String> {
    let spacing = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    let amax = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // The decimal exponent of the spacing: the last digit every label must show.
    let k = if spacing.is_finite() && spacing > 0.0 {
        (spacing.log10() + 1e-9).floor() as i32
    } else if amax > 0.0 {
        amax.log10().floor() as i32 - 3
    } else {
        0
    };
    let scientific = amax >= 1e5 || (amax > 0.0 && amax < 1e-3);
    ticks
        .iter()
        .map(|&v| {
            let s = if !v.is_finite() {
                format!("{v}")
            } else if scientific && v != 0.0 {
                let e = v.abs().log10().floor() as i32;
                trim_mantissa(format!("{:.*e}", (e - k).clamp(0, 16) as usize, v))
            } else if scientific {
                "0".to_string()
            } else {
                format!("{:.*}", (-k).clamp(0, 17) as usize, v)
            };
            strip_negative_zero(s)
        })
        .collect()
}

/// "1.20e6" -> "1.2e6", "1.0e6" -> "1e6": each scientific label has its own exponent, so
/// trailing zeros of the mantissa carry no information.
fn trim_mantissa(s: String) -> String {
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => s,
    }
}

/// Label of a single value, e.g. a logarithmic tick: the shortest text that reads back as
/// `v`, in scientific notation outside 1e-3 <= |v| < 1e5.
pub fn format_value(v: f64) -> String {
    let a = v.abs();
    let s = if v == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    };
    strip_negative_zero(s)
}

/// "-0", "-0.00" or "-0e0" (a negative value rounded to zero) written without the sign.
fn strip_negative_zero(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| matches!(c, '0' | '.' | 'e')) => rest.to_string(),
        _ => s,
    }
}

/// Ticks for a log10 axis over [lo, hi] (both > 0): the powers of ten inside; when fewer
/// than two fit, also 2 and 5 times them; when still fewer than two, linear nice ticks.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > 0.0 && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let (e0, e1) = (lo.log10().floor() as i32 - 1, hi.log10().ceil() as i32 + 1);
    let inside = |v: &f64| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12);
    let decades: Vec<f64> = (e0..=e1).map(pow10).filter(inside).collect();
    if decades.len() >= 2 {
        return decades;
    }
    let with_125: Vec<f64> = (e0..=e1)
        .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * pow10(e)))
        .filter(inside)
        .collect();
    if with_125.len() >= 2 {
        return with_125;
    }
    nice_ticks(lo, hi, 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Oracle for all tests below: the 1-2-5 steps and labels worked out by hand.

    #[test]
    fn unit_range_gives_tenths_by_two() {
        let t = nice_ticks(0.0, 1.0, 5);
        assert_eq!(t, vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(format_ticks(&t), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    }

    #[test]
    fn offset_range_gives_steps_of_twenty() {
        // range 120 / 5 = 24 -> step 20.
        let t = nice_ticks(7550.0, 7670.0, 5);
        assert_eq!(t, vec![7560.0, 7580.0, 7600.0, 7620.0, 7640.0, 7660.0]);
        assert_eq!(format_ticks(&t)[0], "7560");
    }

    #[test]
    fn range_through_zero_has_no_negative_zero() {
        // range 3.201 / 5 = 0.64 -> step 0.5.
        let t = nice_ticks(-3.2, 1e-3, 5);
        assert_eq!(t, vec![-3.0, -2.5, -2.0, -1.5, -1.0, -0.5, 0.0]);
        let l = format_ticks(&t);
        assert_eq!(l.first().unwrap(), "-3.0");
        assert_eq!(l.last().unwrap(), "0.0");
        assert_eq!(strip_negative_zero("-0.00".into()), "0.00");
        assert_eq!(format_value(-0.0), "0");
    }

    #[test]
    fn tiny_ranges_use_scientific_notation_or_enough_decimals() {
        let t = nice_ticks(-1e-7, 1e-7, 4);
        assert_eq!(format_ticks(&t), ["-1e-7", "-5e-8", "0", "5e-8", "1e-7"]);
        let t = nice_ticks(1.0, 1.0 + 1e-9, 4);
        assert!(t.len() >= 2);
        let l = format_ticks(&t);
        assert_eq!(l[0], "1.0000000000");
        assert_ne!(l[0], l[1]);
        assert_eq!(nice_ticks(3.0, 3.0, 5), vec![3.0]);
        assert!(nice_ticks(f64::NAN, 1.0, 5).is_empty());
        assert!(nice_ticks(-f64::MAX, f64::MAX, 5).is_empty());
    }

    #[test]
    fn large_values_use_scientific_notation() {
        let t = nice_ticks(0.0, 1.2e6, 6);
        assert_eq!(
            format_ticks(&t),
            ["0", "2e5", "4e5", "6e5", "8e5", "1e6", "1.2e6"]
        );
    }

    #[test]
    fn log_ticks_are_decades_or_125() {
        assert_eq!(log_ticks(0.5, 2e3), vec![1.0, 10.0, 100.0, 1000.0]);
        assert_eq!(log_ticks(1.5, 12.0), vec![2.0, 5.0, 10.0]);
        assert_eq!(format_value(1e-5), "1e-5");
        assert_eq!(format_value(0.01), "0.01");
        assert_eq!(format_value(1e5), "1e5");
    }
}
