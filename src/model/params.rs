//! The SI parameter table of the model (MODEL.md §6) and the `Params` value set.
//!
//! Every parameter carries its unit, allowed range and provenance tag:
//! `[P]` stated in the seed paper, `[D]` derived from the physics, `[A]` an assumption
//! made here because the paper's parameter list was lost (MODEL.md, "Read the provenance first").

use crate::error::Error;

/// Where a default value comes from (MODEL.md tags).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Provenance {
    /// Stated in the surviving text of the seed paper.
    Paper,
    /// Derived from the physics the text describes.
    Derived,
    /// An assumption made here (change it if better information appears).
    Assumed,
}

impl Provenance {
    /// The tag as written in MODEL.md: `[P]`, `[D]` or `[A]`.
    pub fn tag(self) -> &'static str {
        match self {
            Provenance::Paper => "[P]",
            Provenance::Derived => "[D]",
            Provenance::Assumed => "[A]",
        }
    }
}

/// Metadata of one SI parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Name used in scene files, `--set params.NAME=...` and sweep axes.
    pub name: &'static str,
    /// SI unit ("-" for dimensionless).
    pub unit: &'static str,
    /// Default value (MODEL.md §6).
    pub default: f64,
    /// Smallest allowed value (inclusive).
    pub min: f64,
    /// Largest allowed value (inclusive).
    pub max: f64,
    /// Where the default comes from.
    pub source: Provenance,
    /// One line saying what it is and why the default was chosen.
    pub doc: &'static str,
}

use Provenance::{Assumed, Paper};

/// Number of SI parameters; the order of [`PARAMS`] is the order of [`Params::values`]
/// (a model file's order is mapped by name: [`Params::values_for`]).
pub const NP: usize = 21;

/// The parameter table, in the fixed order shared with the GPU header.
pub const PARAMS: [ParamSpec; NP] = [
    ParamSpec {
        name: "m1",
        unit: "kg",
        default: 6000.0,
        min: 1.0,
        max: 1e7,
        source: Assumed,
        doc: "suspension-frame mass incl. electromagnets (five bogies of ~1.2 t, lumped)",
    },
    ParamSpec {
        name: "m2",
        unit: "kg",
        default: 24000.0,
        min: 1.0,
        max: 1e8,
        source: Assumed,
        doc: "car-body mass carried by the secondary suspension",
    },
    ParamSpec {
        name: "k1",
        unit: "N/m",
        default: 2.0e6,
        min: 1.0,
        max: 1e11,
        source: Assumed,
        doc: "linear stiffness of the secondary (air) spring; body mode 1.4 Hz",
    },
    ParamSpec {
        name: "k3",
        unit: "N/m^3",
        default: 2.5e8,
        min: -1e13,
        max: 1e13,
        source: Assumed,
        doc: "cubic stiffness of the secondary spring; tuned for the kp 7560-7660 window",
    },
    ParamSpec {
        name: "c",
        unit: "N s/m",
        default: 6.0e4,
        min: 0.0,
        max: 1e9,
        source: Assumed,
        doc: "linear damping of the secondary suspension (between the masses)",
    },
    ParamSpec {
        name: "N",
        unit: "-",
        default: 360.0,
        min: 1.0,
        max: 1e6,
        source: Assumed,
        doc: "turns of the electromagnet winding",
    },
    ParamSpec {
        name: "S",
        unit: "m^2",
        default: 0.80,
        min: 1e-6,
        max: 1e3,
        source: Assumed,
        doc: "equivalent total magnetic pole area",
    },
    ParamSpec {
        name: "c0",
        unit: "m",
        default: 0.01,
        min: 1e-5,
        max: 1.0,
        source: Paper,
        doc: "desired (equilibrium) air gap h0",
    },
    ParamSpec {
        name: "g",
        unit: "m/s^2",
        default: 9.81,
        min: 0.01,
        max: 1e3,
        source: Assumed,
        doc: "gravitational acceleration",
    },
    ParamSpec {
        name: "kp",
        unit: "A/m",
        default: 7600.0,
        min: 0.0,
        max: 1e8,
        source: Paper,
        doc: "displacement feedback gain on the gap error (value [P], unit [A])",
    },
    ParamSpec {
        name: "kd",
        unit: "A s/m",
        default: -0.9,
        min: -1e6,
        max: 1e6,
        source: Paper,
        doc: "velocity feedback gain on the gap error (value [P], unit [A])",
    },
    ParamSpec {
        name: "ka",
        unit: "A s^2/m",
        default: 0.5,
        min: -1e4,
        max: 1e4,
        source: Paper,
        doc: "acceleration feedback gain; adds apparent mass ki*ka (value [P], unit [A])",
    },
    ParamSpec {
        name: "F0",
        unit: "N",
        default: 1.1e7,
        min: 0.0,
        max: 1e10,
        source: Paper,
        doc: "amplitude of the sinusoidal force F0 cos(omega t) on the frame (11000 kN)",
    },
    ParamSpec {
        name: "Omega",
        unit: "-",
        default: 3.4,
        min: 1e-4,
        max: 1e3,
        source: Paper,
        doc: "normalised forcing frequency omega/w0, w0 = sqrt(k1/m1) (value [P], scaling [A])",
    },
    ParamSpec {
        name: "shock_force",
        unit: "N",
        default: 0.0,
        min: -1e10,
        max: 1e10,
        source: Paper,
        doc: "rectangular shock force on the frame (paper: 1000 kN; 0 = off)",
    },
    ParamSpec {
        name: "shock_start",
        unit: "s",
        default: 1.0,
        min: 0.0,
        max: 1e6,
        source: Assumed,
        doc: "start time of the shock pulse",
    },
    ParamSpec {
        name: "shock_duration",
        unit: "s",
        default: 0.01,
        min: 0.0,
        max: 1e6,
        source: Assumed,
        doc: "length of the shock pulse (10 ms)",
    },
    ParamSpec {
        name: "bump_amplitude",
        unit: "m",
        default: 0.0,
        min: -1.0,
        max: 1.0,
        source: Assumed,
        doc: "height A_r of the one-bump track irregularity (2 mm in Fig. 2; 0 = off)",
    },
    ParamSpec {
        name: "bump_start",
        unit: "s",
        default: 1.0,
        min: 0.0,
        max: 1e6,
        source: Assumed,
        doc: "start time t0 of the track bump",
    },
    ParamSpec {
        name: "bump_duration",
        unit: "s",
        default: 0.2,
        min: 1e-6,
        max: 1e6,
        source: Assumed,
        doc: "length T_r of the track bump",
    },
    ParamSpec {
        name: "contact_margin",
        unit: "m",
        default: 0.0,
        min: 0.0,
        max: 1.0,
        source: Assumed,
        doc: "full model: gap at or below which rail contact is reported",
    },
];

/// Index of a parameter by name, or an error listing the valid names.
pub fn param_index(name: &str) -> Result<usize, Error> {
    PARAMS
        .iter()
        .position(|p| p.name == name)
        .ok_or_else(|| Error::UnknownParam {
            name: name.to_string(),
            known: PARAMS.iter().map(|p| p.name).collect::<Vec<_>>().join(", "),
        })
}

/// A complete set of SI parameter values in [`PARAMS`] order, plus the optional
/// explicit equilibrium current.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Values in [`PARAMS`] order.
    pub values: [f64; NP],
    /// Explicit equilibrium current i0 in A; `None` derives it from the weight (MODEL.md 2.2a).
    pub i0: Option<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            values: PARAMS.map(|p| p.default),
            i0: None,
        }
    }
}

impl Params {
    /// Value of the named parameter.
    pub fn get(&self, name: &str) -> Result<f64, Error> {
        Ok(self.values[param_index(name)?])
    }

    /// Sets the named parameter after checking its range; `field` names it in errors.
    pub fn set(&mut self, name: &str, value: f64, field: &str) -> Result<(), Error> {
        let i = param_index(name)?;
        check_range(field, value, PARAMS[i].min, PARAMS[i].max)?;
        self.values[i] = value;
        Ok(())
    }

    /// The same set with parameter `i` replaced (no range check: sweeps check their axes);
    /// `i = NP` is `i0`, the maglev model files' last parameter (0 = from the weight).
    pub fn with(&self, i: usize, value: f64) -> Params {
        let mut p = self.clone();
        match i {
            NP => p.i0 = (value > 0.0).then_some(value),
            _ => p.values[i] = value,
        }
        p
    }
}

/// A bound as people read it (1e7 rather than 10000000).
fn human(v: f64) -> String {
    crate::number::shortest(v, 1e-4..1e6)
}

/// Checks that `value` lies in `[min, max]` and is finite; the error names `field`.
pub fn check_range(field: &str, value: f64, min: f64, max: f64) -> Result<(), Error> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            field: field.to_string(),
            value: human(value),
            allowed: format!("{}..={}", human(min), human(max)),
        })
    }
}
