//! `maglev-bif params`: the parameter table with defaults, units, ranges and provenance.

use crate::error::{Error, Result};
use crate::model::{Derived, Model, Params, PARAMS};
use crate::number::shortest;

/// The table as text, followed by the derived quantities of the default set.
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
    let d = Derived::new(&Params::default());
    out.push_str(&format!(
        "derived (defaults) [D]: W = {:.1} N, Km = {:.7} N m^2/A^2, i0 = {:.4} A, ki = {:.1} N/A, \
         kc = {:.5e} N/m,\n  Me = {:.1} kg, De = {:.1} N s/m, Ke = {:.5e} N/m, w0 = {:.5} 1/s, \
         omega = {:.4} rad/s\n",
        d.w, d.km, d.i0, d.ki, d.kc, d.me, d.de, d.ke, d.w0, d.omega
    ));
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
