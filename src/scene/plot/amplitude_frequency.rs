//! The `[plot]` table of `kind = "amplitude_frequency"` and its validation.

use super::vary::Vary;
use crate::analysis::harmonic_balance::{frequency_parameter, HbOptions};
use crate::error::{Error, Result};
use crate::model::{check_range, Model, Params, Variant};
use crate::render::colormap::CATEGORICAL;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Smallest normalised frequency of the plot: each point's Floquet check takes
/// 2 pi / (Omega 0.01) RK4 steps (12 600 at 0.05, with the default `floquet_max_step`;
/// the balance refuses more than `harmonic_balance::MAX_FLOQUET_STEPS`).
pub const OMEGA_MIN: f64 = 0.05;
/// Largest normalised frequency of the plot.
pub const OMEGA_MAX: f64 = 100.0;

/// Largest RK4 step (normalised time) of the brute-force sweep: the Jacobian's fastest
/// eigenvalues have |lambda| ~ 5 for the paper's parameter sets, so |lambda h| <= 2.5 keeps
/// RK4 stable (its region reaches 2.8 on the imaginary axis). This is a stability bound, not
/// an accuracy one: accurate sweeps need smaller steps (the scenes use h <= 0.16).
pub const SWEEP_MAX_STEP: f64 = 0.5;

/// Unit of the frequency axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrequencyUnit {
    /// Omega = omega / w0 (w0 = sqrt(k1/m1) depends on k1 and m1).
    #[default]
    Normalised,
    /// omega in rad/s (compare families over k1 or m1 in this unit).
    RadPerS,
    /// omega / (2 pi) in Hz.
    Hz,
}

impl FrequencyUnit {
    /// Factor from Omega to this unit for a model with time scale `w0` (1/s).
    pub fn factor(self, w0: f64) -> f64 {
        match self {
            FrequencyUnit::Normalised => 1.0,
            FrequencyUnit::RadPerS => w0,
            FrequencyUnit::Hz => w0 / (2.0 * PI),
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            FrequencyUnit::Normalised => "forcing frequency $Ω = ω/ω_0$ [-]",
            FrequencyUnit::RadPerS => "forcing frequency $ω$ [rad/s]",
            FrequencyUnit::Hz => "forcing frequency $f$ [Hz]",
        }
    }

    pub fn column(self) -> (&'static str, &'static str) {
        match self {
            FrequencyUnit::Normalised => ("Omega", "-"),
            FrequencyUnit::RadPerS => ("omega", "rad/s"),
            FrequencyUnit::Hz => ("frequency", "Hz"),
        }
    }
}

/// Brute-force time-integration sweep drawn over the curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepSpec {
    /// Frequencies, evenly spaced over `range` (2..=2000).
    pub points: u32,
    /// Normalised frequency range of the sweep; `None` = the plot's `omega_range`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// RK4 steps per forcing period (16..=10000, and enough for steps of at most
    /// [`SWEEP_MAX_STEP`] at the lowest frequency).
    pub steps_per_period: u32,
    /// Periods discarded at each frequency (0..=100000).
    pub transient_periods: u32,
    /// Periods measured at each frequency (1..=1000).
    pub measure_periods: u32,
}

impl Default for SweepSpec {
    fn default() -> Self {
        SweepSpec {
            points: 80,
            range: None,
            steps_per_period: 200,
            transient_periods: 60,
            measure_periods: 2,
        }
    }
}

/// The `[plot]` table of an amplitude-frequency diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// Normalised frequency range [start, end] of the continuation
    /// ([`OMEGA_MIN`] <= start < end <= [`OMEGA_MAX`]).
    pub omega_range: [f64; 2],
    /// Harmonics H of the balance (1..=64; DC is always included).
    pub harmonics: usize,
    /// AFT time samples per period (more than 4 H, at most 8192).
    pub time_samples: usize,
    /// Largest arc-length step of the continuation (1e-4..=10).
    pub ds_max: f64,
    /// Most points per branch (10..=1000000).
    pub max_points: usize,
    /// Unit of the frequency axis.
    pub frequency_unit: FrequencyUnit,
    /// Optional family: one curve per value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vary: Option<Vary>,
    /// Optional brute-force sweep overlay (per curve).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSpec>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            omega_range: [0.2, 8.0],
            harmonics: 5,
            time_samples: 64,
            ds_max: 0.5,
            max_points: 20000,
            frequency_unit: FrequencyUnit::Normalised,
            vary: None,
            sweep: None,
        }
    }
}

impl Spec {
    /// Checks ranges and that `model` can be balanced (a periodic forcing whose frequency is
    /// a parameter) at values `values` (`maglev`: the maglev parameters, whose shock and bump
    /// inputs must be off); errors name `plot.<field>` or `model`.
    pub fn validate(
        self,
        model: &Model,
        values: &[f64],
        maglev: Option<(&Params, Variant)>,
    ) -> Result<Spec> {
        if let Some((params, _)) = maglev {
            super::reject_pulse_inputs(params, "amplitude_frequency")?;
        }
        let freq = frequency_parameter(model).map_err(|e| match e {
            Error::Invalid { field, message } => Error::invalid(
                field,
                format!("kind = \"amplitude_frequency\" cannot balance this model: {message}"),
            ),
            e => e,
        })?;
        if model.definition().time.is_none() && self.frequency_unit != FrequencyUnit::Normalised {
            return Err(Error::invalid(
                "plot.frequency_unit",
                format!(
                    "model {} has no time scale (its time is dimensionless), so its frequency \
                     has no unit in rad/s or Hz; allowed: \"normalised\" (model time)",
                    model.name()
                ),
            ));
        }
        let [lo, hi] = self.omega_range;
        check_range("plot.omega_range[0]", lo, OMEGA_MIN, OMEGA_MAX)?;
        check_range("plot.omega_range[1]", hi, OMEGA_MIN, OMEGA_MAX)?;
        if lo >= hi {
            return Err(Error::invalid(
                "plot.omega_range",
                format!("[{lo}, {hi}] must be increasing (start < end)"),
            ));
        }
        self.hb_options().validate().map_err(|e| match e {
            Error::OutOfRange {
                field,
                value,
                allowed,
            } => Error::OutOfRange {
                field: field.replace("hb.", "plot."),
                value,
                allowed,
            },
            e => e,
        })?;
        check_range("plot.ds_max", self.ds_max, 1e-4, 10.0)?;
        check_range("plot.max_points", self.max_points as f64, 10.0, 1e6)?;
        if let Some(v) = &self.vary {
            let name = &model.params()[freq].name.name;
            if &v.param == name {
                return Err(Error::invalid(
                    "plot.vary.param",
                    format!(
                        "\"{name}\" is the horizontal axis; allowed: any other parameter (see \
                         `maglev-bif model show {}`)",
                        model.name()
                    ),
                ));
            }
            v.validate("plot.vary", model, values, maglev, CATEGORICAL.len())?;
        }
        if let Some(s) = &self.sweep {
            check_range("plot.sweep.points", s.points as f64, 2.0, 2000.0)?;
            let [a, b] = s.range.unwrap_or(self.omega_range);
            check_range("plot.sweep.range[0]", a, OMEGA_MIN, OMEGA_MAX)?;
            check_range("plot.sweep.range[1]", b, OMEGA_MIN, OMEGA_MAX)?;
            if a >= b {
                return Err(Error::invalid(
                    "plot.sweep.range",
                    format!("[{a}, {b}] must be increasing (start < end)"),
                ));
            }
            let spp = s.steps_per_period as f64;
            check_range("plot.sweep.steps_per_period", spp, 16.0, 1e4)?;
            let need = (2.0 * PI / (a * SWEEP_MAX_STEP)).ceil();
            if spp < need {
                return Err(Error::OutOfRange {
                    field: "plot.sweep.steps_per_period".into(),
                    value: s.steps_per_period.to_string(),
                    allowed: format!(
                        "{need}..=10000 at Omega = {a}: RK4 steps of at most {SWEEP_MAX_STEP}"
                    ),
                });
            }
            let tp = s.transient_periods as f64;
            check_range("plot.sweep.transient_periods", tp, 0.0, 1e5)?;
            let mp = s.measure_periods as f64;
            check_range("plot.sweep.measure_periods", mp, 1.0, 1e3)?;
        }
        Ok(self)
    }

    /// The balance settings of this plot (other fields at their defaults).
    pub fn hb_options(&self) -> HbOptions {
        HbOptions {
            harmonics: self.harmonics,
            time_samples: self.time_samples,
            ..HbOptions::default()
        }
    }
}
