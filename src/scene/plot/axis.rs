//! `AxisSpec`: a swept model parameter as written in a scene
//! (`x = { param = "kp", range = [3000.0, 13000.0], steps = 800 }`), shared by every kind that
//! sweeps (bifurcation, chaos maps, stability maps).

use crate::error::{Error, Result};
use crate::model::{check_range, param_index, PARAMS};
use serde::{Deserialize, Serialize};

/// A swept parameter: name, inclusive range and number of values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Parameter name (see `maglev-bif params`).
    pub param: String,
    /// First and last value, in the parameter's unit.
    pub range: [f64; 2],
    /// Number of values (columns or rows).
    pub steps: u32,
}

/// Index of parameter `name` given in `{field}.param`; an unknown name is reported as
/// `{field}.param = NAME` with the list of known parameters.
pub fn param_at(field: &str, name: &str) -> Result<usize> {
    param_index(name).map_err(|e| match e {
        Error::UnknownParam { known, .. } => Error::UnknownParam {
            name: format!("{field}.param = {name}"),
            known,
        },
        e => e,
    })
}

impl AxisSpec {
    /// Checks the parameter name, the range against the parameter's allowed range, and
    /// `1 <= steps <= max_steps`; `field` is the path used in errors (e.g. "plot.x").
    pub fn validate(&self, field: &str, min_steps: u32, max_steps: u32) -> Result<()> {
        let i = param_at(field, &self.param)?;
        let spec = &PARAMS[i];
        for (k, v) in self.range.iter().enumerate() {
            check_range(&format!("{field}.range[{k}]"), *v, spec.min, spec.max)?;
        }
        if self.range[0] >= self.range[1] {
            return Err(Error::invalid(
                format!("{field}.range"),
                format!("{:?} must be increasing (lo < hi)", self.range),
            ));
        }
        check_range(
            &format!("{field}.steps"),
            self.steps as f64,
            min_steps as f64,
            max_steps as f64,
        )
    }

    /// Index of the parameter in `PARAMS` (valid after `validate`).
    pub fn index(&self) -> usize {
        param_index(&self.param).expect("validated axis")
    }

    /// Value number `i`: lo + (hi - lo) i / (steps - 1); a single step gives lo.
    pub fn value(&self, i: u32) -> f64 {
        let [lo, hi] = self.range;
        if self.steps <= 1 {
            lo
        } else {
            lo + (hi - lo) * i as f64 / (self.steps - 1) as f64
        }
    }

    /// Axis label with unit in math markup, e.g. "$k_p$ [A/m]".
    pub fn label(&self) -> String {
        let unit = PARAMS[self.index()].unit;
        format!("{} [{unit}]", symbol(&self.param))
    }
}

/// The math symbol of a model parameter for figure text: a letter with its index as a
/// subscript ("kp" -> "$k_p$", "F0" -> "$F_0$", "c" -> "$c$"), Greek for "Omega"/"omega";
/// longer names (e.g. "shock_force") stay as they are.
pub fn symbol(name: &str) -> String {
    let mut chars = name.chars();
    match (name, chars.next(), chars.as_str()) {
        ("Omega", ..) => "$Ω$".into(),
        ("omega", ..) => "$ω$".into(),
        (_, Some(c), "") if c.is_ascii_alphabetic() => format!("${c}$"),
        (_, Some(c), rest) if c.is_ascii_alphabetic() && rest.len() == 1 => {
            format!("${c}_{rest}$")
        }
        _ => name.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: values and errors worked out by hand.
    #[test]
    fn axis_values_and_errors() {
        let a = AxisSpec {
            param: "kp".into(),
            range: [1000.0, 2000.0],
            steps: 5,
        };
        a.validate("plot.x", 1, 100).unwrap();
        assert_eq!(a.value(0), 1000.0);
        assert_eq!(a.value(4), 2000.0);
        assert_eq!(a.value(1), 1250.0);
        assert_eq!(a.label(), "$k_p$ [A/m]");
        assert_eq!(symbol("F0"), "$F_0$");
        assert_eq!(symbol("Omega"), "$Ω$");
        assert_eq!(symbol("c"), "$c$");
        assert_eq!(symbol("shock_force"), "shock_force");
        let bad = AxisSpec {
            steps: 0,
            ..a.clone()
        };
        assert!(bad
            .validate("plot.x", 1, 100)
            .unwrap_err()
            .to_string()
            .contains("plot.x.steps"));
        let bad = AxisSpec {
            param: "kq".into(),
            ..a.clone()
        };
        assert!(bad
            .validate("plot.x", 1, 100)
            .unwrap_err()
            .to_string()
            .contains("plot.x.param"));
        let bad = AxisSpec {
            range: [2.0, 1.0],
            ..a.clone()
        };
        assert!(bad.validate("plot.x", 1, 100).is_err());
        let bad = AxisSpec {
            range: [-1.0, 1.0],
            ..a
        };
        assert!(bad
            .validate("plot.x", 1, 100)
            .unwrap_err()
            .to_string()
            .contains("plot.x.range[0]"));
    }
}
