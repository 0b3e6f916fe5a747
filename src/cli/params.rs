//! `maglev-bif params`: the parameter table with defaults, units, ranges and provenance.

use crate::error::{Error, Result};
use crate::model::{Model, Params, Variant, PARAMS};
use crate::number::shortest;

/// The table as text, followed by the dimensional derived quantities of the default set
/// (those of the model files' `[derived]` group that carry a unit) and the forcing
/// frequency in rad/s.
pub fn table() -> String {
    let mut out = format!(
        "{:<15} {:>12} {:<8} {:>18}  {:<4} {}\n",
        "name", "default", "unit", "allowed range", "src", "meaning"
    );
    for p in PARAMS {
        out.push_str(&format!(
            "{:<15} {:>12} {:<8} {:>18}  {:<4} {}\n",
            p.name,
            shortest(p.default, 1e-4..1e6),
            p.unit,
            format!(
                "{} ..= {}",
                shortest(p.min, 1e-4..1e6),
                shortest(p.max, 1e-4..1e6)
            ),
            p.source.tag(),
            p.doc
        ));
    }
    out.push_str(
        "also: omega [rad/s] instead of Omega; i0 [A] overrides the derived equilibrium current\n\
         provenance: [P] seed paper, [D] derived, [A] assumption (docs/maglev.md)\n\n",
    );
    let model = Variant::Full.model();
    let ev = model.evaluator(&Params::default().values_for(model));
    let mut items: Vec<String> = model
        .derived()
        .iter()
        .zip(ev.derived())
        .filter(|(d, _)| !d.unit.is_empty())
        .map(|(d, v)| format!("{} = {} {}", d.name.name, six_digits(v), d.unit))
        .collect();
    let omega = ev.frequency() * ev.time_scale();
    items.push(format!("omega = {} rad/s", six_digits(omega)));
    out.push_str("derived (defaults) [D]:");
    for (k, item) in items.iter().enumerate() {
        out.push_str(if k % 5 == 0 { "\n  " } else { ", " });
        out.push_str(item);
    }
    out.push('\n');
    out
}

/// The parameter values of `m` with the `--set NAME=VALUE` assignments applied, each
/// checked against its range (errors name `params.NAME`).
pub(super) fn model_values(m: &Model, sets: &[String]) -> Result<Vec<f64>> {
    let mut v = m.defaults();
    for a in sets {
        let (k, x) = a.split_once('=').ok_or_else(|| {
            Error::invalid("--set", format!("'{a}' is not NAME=VALUE (e.g. rho=20)"))
        })?;
        let name = k.trim().strip_prefix("params.").unwrap_or(k.trim());
        let i = m.param_index(name)?;
        v[i] = x.trim().parse().map_err(|_| {
            Error::invalid(
                format!("params.{name}"),
                format!("'{}' is not a number", x.trim()),
            )
        })?;
    }
    m.check(&v)?;
    Ok(v)
}

/// `v` to six significant digits, in plain notation between 1e-3 and 1e6.
fn six_digits(v: f64) -> String {
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.5e}")
    }
}
