//! Brute-force frequency sweep on the CPU for any forced model: steady amplitudes of every
//! state by RK4 time integration, the forcing frequency stepped up and then down with the
//! final state carried to the next frequency, so that the jumps at folds of the
//! amplitude-frequency curve appear (overlay for harmonic balance).

use crate::analysis::floquet::forcing_period;
use crate::error::{Error, Result};
use crate::integrate::{integrate_rk4_flow, Outcome};
use crate::model::{check_range, Evaluator, Model, STATUS_DIVERGED};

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
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// Forcing frequency (model time).
    pub omega: f64,
    /// (max - min)/2 of every state over the measured periods.
    pub amplitudes: Vec<f64>,
}

/// Both directions of a sweep, each in the order integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct UpDown {
    /// Increasing frequency, from the model's equilibrium guess at the first frequency.
    pub up: Vec<SweepPoint>,
    /// Decreasing frequency, from the last state of the up sweep.
    pub down: Vec<SweepPoint>,
}

/// Sweeps `model` at parameter point `values` (its forcing-frequency parameter replaced)
/// over `omegas` (strictly increasing) up and then down. Amplitudes are read on the step
/// grid: they under-read by about (pi / steps_per_period)^2 / 2 relative.
///
/// # Errors
/// [`Error::OutOfRange`] / [`Error::Invalid`] for bad options, frequencies or a model
/// without a forcing-frequency parameter; [`Error::Trajectory`] when an integration meets
/// a stop condition (naming the direction and frequency).
pub fn sweep_up_down(
    model: &Model,
    values: &[f64],
    omegas: &[f64],
    opts: &SweepOptions,
) -> Result<UpDown> {
    opts.validate()?;
    let freq = crate::analysis::harmonic_balance::frequency_parameter(model)?;
    model.check(values)?;
    let fname = model.params()[freq].name.name.clone();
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
                field: format!("plot.sweep frequency [{i}] ({fname})"),
                value: om.to_string(),
                allowed: format!("finite and > {prev} (positive, strictly increasing)"),
            });
        }
    }
    let at = |omega: f64| {
        let mut v = values.to_vec();
        v[freq] = omega;
        model.check(&v).map(|_| model.evaluator(&v))
    };
    let mut x = at(omegas[0])?.equilibrium_guess();
    let mut run = |omega: f64, dir: &str| -> Result<SweepPoint> {
        let mut ev = at(omega)?;
        let h = forcing_period(&ev)? / opts.steps_per_period as f64;
        steady_amplitudes(&mut ev, &mut x, h, opts).map_err(|(code, t)| {
            let says = match code {
                STATUS_DIVERGED => "diverged".to_string(),
                k => model.events()[k as usize - 2].says.clone(),
            };
            Error::Trajectory {
                what: format!("of the sweep {dir} at {fname} = {omega} {says}"),
                t: t / ev.time_scale(),
                hint: "t counts from the start of that frequency (its state carried from the \
                       previous one); sweep a smaller forcing or a stable parameter set"
                    .into(),
            }
        })
    };
    let up = omegas
        .iter()
        .map(|&om| run(om, "up"))
        .collect::<Result<Vec<_>>>()?;
    let down = omegas
        .iter()
        .rev()
        .map(|&om| run(om, "down"))
        .collect::<Result<Vec<_>>>()?;
    Ok(UpDown { up, down })
}

/// Integrates transient and measured periods of RK4 steps `h` from `x` (updated to the
/// final state) and returns the amplitudes, or the stop code and its model time (from
/// this frequency's start).
fn steady_amplitudes(
    ev: &mut Evaluator,
    x: &mut [f64],
    h: f64,
    opts: &SweepOptions,
) -> Result<SweepPoint, (u32, f64)> {
    let n = x.len();
    let spp = opts.steps_per_period as usize;
    let (mut lo, mut hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
    let skip = opts.transient_periods as usize * spp;
    let steps = skip + opts.measure_periods as usize * spp;
    let mut k = 0;
    let outcome = integrate_rk4_flow(ev, 0.0, x, h, steps, |_, x| {
        if k >= skip {
            for i in 0..n {
                lo[i] = lo[i].min(x[i]);
                hi[i] = hi[i].max(x[i]);
            }
        }
        k += 1;
    });
    if let Outcome::Stopped { stop, t } = outcome {
        return Err((stop, t));
    }
    Ok(SweepPoint {
        omega: ev.frequency(),
        amplitudes: lo.iter().zip(&hi).map(|(l, h)| 0.5 * (h - l)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, Variant};

    /// Bad input names the scene field and the value; a diverging run (kd = -50, far below
    /// kd_crit: the equilibrium is unstable, MODEL.md §5) names the direction and frequency.
    #[test]
    fn errors_name_the_field_and_the_frequency() {
        let model = Variant::Linearized.model();
        let mut p = Params::default();
        let opts = SweepOptions::default();
        let bad = SweepOptions {
            steps_per_period: 4,
            ..opts
        };
        let values = p.values_for(model);
        match sweep_up_down(model, &values, &[1.0], &bad) {
            Err(Error::OutOfRange { field, value, .. }) => {
                assert_eq!(
                    (field.as_str(), value.as_str()),
                    ("plot.sweep.steps_per_period", "4")
                )
            }
            other => panic!("expected OutOfRange, got {other:?}"),
        }
        match sweep_up_down(model, &values, &[1.0, 0.5], &opts) {
            Err(Error::OutOfRange { field, value, .. }) => {
                assert_eq!(
                    (field.as_str(), value.as_str()),
                    ("plot.sweep frequency [1] (Omega)", "0.5")
                )
            }
            other => panic!("expected OutOfRange, got {other:?}"),
        }
        p.set("kd", -50.0, "kd").unwrap();
        match sweep_up_down(model, &p.values_for(model), &[1.0], &opts) {
            Err(e @ Error::Trajectory { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("sweep up at Omega = 1 diverged"), "{msg}");
                assert!(msg.contains("from the start of that frequency"), "{msg}");
            }
            other => panic!("expected Trajectory, got {other:?}"),
        }
    }
}
