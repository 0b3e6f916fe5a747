//! Human-readable text of a [`StabilityReport`] for the CLI, units named on every line.

use std::fmt;

use super::StabilityReport;

/// `x` with `n` significant digits; exponent notation outside 1e-4 <= |x| < 1e7; "0" for
/// either zero.
pub(crate) fn sig(x: f64, n: usize) -> String {
    let mag = x.abs();
    if mag == 0.0 {
        return "0".into();
    }
    if !(1e-4..1e7).contains(&mag) {
        return format!("{:.*e}", n - 1, x);
    }
    let e = mag.log10().floor() as i64;
    let decimals = (n as i64 - 1 - e).clamp(0, 16) as usize;
    format!("{x:.decimals$}")
}

impl fmt::Display for StabilityReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let two_pi = 2.0 * std::f64::consts::PI;
        let verdict = if self.stable { "stable" } else { "unstable" };
        let rule = if self.inverted {
            "Hurwitz on -p, a0 < 0: all a_i < 0, D2 > 0, D3 < 0"
        } else {
            "Hurwitz: a0..a4 > 0, D2 > 0, D3 > 0"
        };
        writeln!(f, "equilibrium       {verdict} ({rule})")?;
        if let Some(why) = &self.failing {
            writeln!(f, "failing           {why}")?;
        }
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.6e}"))
                .collect::<Vec<_>>()
                .join("  ")
        };
        writeln!(f, "a0..a4            {}  (kg^2 s^-i)", list(&self.a))?;
        writeln!(
            f,
            "D1..D4            {}  (kg^2/s, kg^4/s^3, kg^6/s^6, kg^8/s^10)",
            list(&self.hurwitz)
        )?;
        for (k, z) in self.eigenvalues.iter().enumerate() {
            let label = if k == 0 { "eigenvalues" } else { "" };
            let sign = if z[1] < 0.0 { '-' } else { '+' };
            let im = format!("{}i", sig(z[1].abs(), 7));
            let hz = if z[1] == 0.0 {
                "real".to_string()
            } else {
                format!("{} Hz", sig(z[1].abs() / two_pi, 5))
            };
            writeln!(
                f,
                "{label:<17} {:>13} {sign} {im:<13} 1/s  ({hz})",
                sig(z[0], 7)
            )?;
        }
        writeln!(f, "max Re(lambda)    {} 1/s", sig(self.max_real, 7))?;
        writeln!(f, "kp_min = i0/c0    {} A/m", sig(self.kp_min, 7))?;
        writeln!(f, "ka_min = -m1/ki   {} A s^2/m", sig(self.ka_min, 7))?;
        match self.kd_crit {
            Some(k) => {
                let side = if self.inverted { "below" } else { "above" };
                writeln!(f, "kd_crit           {} A s/m (stable {side})", sig(k, 7))?
            }
            None => writeln!(
                f,
                "kd_crit           none (a0, a4 of opposite sign: no kd stabilises)"
            )?,
        }
        match self.hopf_omega {
            Some(w) => {
                write!(
                    f,
                    "Hopf at kd_crit   {} rad/s ({} Hz)",
                    sig(w, 7),
                    sig(w / two_pi, 5)
                )?;
                if let Some(t) = self.transversality {
                    write!(f, ", d Re(lambda)/d kd = {} m/(A s^2)", sig(t, 4))?;
                }
                writeln!(f)
            }
            None if self.kd_crit == Some(0.0) => writeln!(
                f,
                "Hopf at kd_crit   degenerate for c = 0: both pairs imaginary at kd = 0"
            ),
            None => Ok(()),
        }
    }
}
