//! Brute-force frequency sweep on the CPU: steady amplitudes by time integration, Omega
//! stepped up and then down with the final state carried to the next frequency, so that
//! the jumps at folds of the amplitude-frequency curve appear (overlay for harmonic balance).

use crate::analysis::orbit::{cos_table, step_periods};
use crate::error::{Error, Result};
use crate::model::{check_range, param_index, Derived, Maglev, Params, State, Stop, Variant};

/// Integration settings of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepOptions {
    /// RK4 steps per forcing period (the amplitude is read on this grid).
    pub steps_per_period: u32,
    /// Periods discarded at each frequency before measuring.
    pub transient_periods: u32,
    /// Periods over which max and min are taken.
    pub measure_periods: u32,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            steps_per_period: 400,
            transient_periods: 100,
            measure_periods: 5,
        }
    }
}

impl SweepOptions {
    /// Checks the fields; errors name `plot.sweep.<field>` (the scene's names).
    pub fn validate(&self) -> Result<()> {
        let spp = self.steps_per_period as f64;
        check_range("plot.sweep.steps_per_period", spp, 8.0, f64::from(u32::MAX))?;
        let mp = self.measure_periods as f64;
        check_range("plot.sweep.measure_periods", mp, 1.0, f64::from(u32::MAX))
    }
}

/// Steady amplitudes at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Normalised forcing frequency.
    pub omega: f64,
    /// (max - min)/2 of u over the measured periods.
    pub amplitude_u: f64,
    /// (max - min)/2 of v over the measured periods.
    pub amplitude_v: f64,
}

/// Both directions of a sweep, each in the order integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct UpDown {
    /// Increasing Omega, from rest at the first frequency.
    pub up: Vec<SweepPoint>,
    /// Decreasing Omega, from the last state of the up sweep.
    pub down: Vec<SweepPoint>,
}

/// Sweeps the model of `params` (its `Omega` replaced) over `omegas` (normalised, strictly
/// increasing) up and then down. Only the sinusoidal force drives it (like the sweep
/// kernel). Amplitudes are read on the step grid: they under-read by about
/// (pi / steps_per_period)^2 / 2 relative.
pub fn sweep_up_down(
    variant: Variant,
    params: &Params,
    omegas: &[f64],
    opts: &SweepOptions,
) -> Result<UpDown> {
    opts.validate()?;
    if omegas.is_empty() {
        return Err(Error::OutOfRange {
            field: "plot.sweep.points (frequencies)".into(),
            value: "0".into(),
            allowed: ">= 1".into(),
        });
    }
    for (i, &om) in omegas.iter().enumerate() {
        let prev = if i == 0 { 0.0 } else { omegas[i - 1] };
        if !(om.is_finite() && om > prev) {
            return Err(Error::OutOfRange {
                field: format!("plot.sweep frequency [{i}] (Omega)"),
                value: om.to_string(),
                allowed: format!("finite and > {prev} (positive, strictly increasing)"),
            });
        }
    }
    let io = param_index("Omega")?;
    let w0 = Derived::new(params).w0;
    let table = cos_table(opts.steps_per_period);
    let mut s = State::zeros();
    let run = |omega: f64, dir: &str, s: &mut State| -> Result<SweepPoint> {
        let m = Maglev::new(variant, &params.with(io, omega));
        steady_amplitudes(&m, s, &table, opts).map_err(|(stop, tau)| Error::Trajectory {
            what: format!("of the sweep {dir} at Omega = {omega} {stop}"),
            t: tau / w0,
            hint: "t counts from the start of that frequency (its state carried from the \
                   previous one); sweep a smaller forcing or a stable gain set"
                .into(),
        })
    };
    let up = omegas
        .iter()
        .map(|&om| run(om, "up", &mut s))
        .collect::<Result<Vec<_>>>()?;
    let down = omegas
        .iter()
        .rev()
        .map(|&om| run(om, "down", &mut s))
        .collect::<Result<Vec<_>>>()?;
    Ok(UpDown { up, down })
}

/// Integrates transient and measured periods from `s` (updated to the final state) and
/// returns the amplitudes, or the stop and its normalised time (from this frequency's start).
fn steady_amplitudes(
    m: &Maglev,
    s: &mut State,
    table: &[f64],
    opts: &SweepOptions,
) -> Result<SweepPoint, (Stop, f64)> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let periods = opts.transient_periods + opts.measure_periods;
    let p = std::cell::Cell::new(0);
    step_periods(
        m,
        s,
        table,
        periods,
        |x| {
            if p.get() >= opts.transient_periods {
                for (d, i) in [0, 2].into_iter().enumerate() {
                    lo[d] = lo[d].min(x[i]);
                    hi[d] = hi[d].max(x[i]);
                }
            }
        },
        |_| p.set(p.get() + 1),
    )?;
    Ok(SweepPoint {
        omega: m.c.omega,
        amplitude_u: 0.5 * (hi[0] - lo[0]),
        amplitude_v: 0.5 * (hi[1] - lo[1]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bad input names the scene field and the value; a diverging run (kd = -50, far below
    /// kd_crit: the equilibrium is unstable, MODEL.md §5) names the direction and frequency.
    #[test]
    fn errors_name_the_field_and_the_frequency() {
        let mut p = Params::default();
        let opts = SweepOptions::default();
        let lin = Variant::Linearized;
        let bad = SweepOptions {
            steps_per_period: 4,
            ..opts
        };
        match sweep_up_down(lin, &p, &[1.0], &bad) {
            Err(Error::OutOfRange { field, value, .. }) => {
                assert_eq!(
                    (field.as_str(), value.as_str()),
                    ("plot.sweep.steps_per_period", "4")
                )
            }
            other => panic!("expected OutOfRange, got {other:?}"),
        }
        match sweep_up_down(lin, &p, &[1.0, 0.5], &opts) {
            Err(Error::OutOfRange { field, value, .. }) => {
                assert_eq!(
                    (field.as_str(), value.as_str()),
                    ("plot.sweep frequency [1] (Omega)", "0.5")
                )
            }
            other => panic!("expected OutOfRange, got {other:?}"),
        }
        p.set("kd", -50.0, "kd").unwrap();
        match sweep_up_down(lin, &p, &[1.0], &opts) {
            Err(e @ Error::Trajectory { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("sweep up at Omega = 1 diverged"), "{msg}");
                assert!(msg.contains("from the start of that frequency"), "{msg}");
            }
            other => panic!("expected Trajectory, got {other:?}"),
        }
    }
}
