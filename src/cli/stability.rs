//! `maglev-bif stability`: the equilibrium of any model, its eigenvalues, characteristic
//! polynomial, Routh-Hurwitz verdict and the Hopf point of one parameter (text or one JSON
//! object). The maglev models add their published report (a0..a4 in SI, kd_crit, ...).

use crate::analysis::hopf::{hopf, Hopf};
use crate::analysis::stability::maglev::{self, StabilityReport};
use crate::analysis::stability::{linearise, sig, Linearisation};
use crate::error::Result;
use crate::model::{self, Model};
use std::fmt::Write;

/// Arguments of `stability`.
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// The model: a bundled name (see `maglev-bif models`) or a model file (docs/models.md).
    #[arg(long, default_value = "maglev_linearized", value_name = "NAME|FILE")]
    pub model: String,
    /// Set a parameter, e.g. `--set kd=-0.9` or `--set params.rho=20` (repeatable; unset
    /// parameters keep their defaults, see `maglev-bif model show NAME`).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The parameter whose Hopf point (a complex pair crossing the imaginary axis, nearest
    /// its current value) is reported. Default: the model file's `[stability] hopf` (bundled
    /// models: kd for maglev and ems_1dof, rho lorenz, a rossler, delta duffing, mu
    /// van_der_pol).
    #[arg(long, value_name = "PARAM")]
    pub hopf: Option<String>,
    /// Print one JSON object: model, params, equilibrium, eigenvalues [1/s],
    /// characteristic_polynomial, hurwitz_determinants, stable, failing, hopf (or
    /// hopf_note); the maglev models add a, hurwitz, inverted, kp_min, ka_min, kd_crit,
    /// hopf_omega, transversality.
    #[arg(long)]
    pub json: bool,
}

/// Whether `m` is one of the bundled maglev models (which have the published report).
fn is_maglev(m: &Model) -> bool {
    m.file().starts_with("<bundled>/") && matches!(m.name(), "maglev_linearized" | "maglev_full")
}

/// The model's parameter values with the `--set` assignments applied (maglev models read
/// them through the maglev parameter table, which knows `i0` and the old names).
fn values(m: &Model, sets: &[String]) -> Result<Vec<f64>> {
    if is_maglev(m) {
        return Ok(crate::scene::params_from_assignments(sets)?.values_for(m));
    }
    super::params::model_values(m, sets)
}

/// Runs `stability`.
pub fn run(args: &StabilityArgs) -> Result<()> {
    let m = model::load(&args.model)?;
    let v = values(&m, &args.set)?;
    let lin = linearise(&m, &v)?;
    let param = args.hopf.as_deref().or(m.hopf_param());
    let (found, note) = match param {
        Some(p) => {
            let i = m.param_index(p)?;
            match hopf(&m, &v, i)? {
                Some(h) => (Some(h), None),
                None => {
                    let d = &m.params()[i];
                    let range = format!("{}..={}", num(d.min), num(d.max));
                    (
                        None,
                        Some(format!(
                            "no complex pair crosses the imaginary axis for {p} in its range \
                         {range} (scanned outward from {})",
                            num(v[i])
                        )),
                    )
                }
            }
        }
        None => (
            None,
            Some(format!(
                "model {} has no default Hopf parameter ([stability] hopf): name one with \
                 --hopf PARAM",
                m.name()
            )),
        ),
    };
    let legacy = if is_maglev(&m) {
        Some(maglev::report(&m, &v)?)
    } else {
        None
    };
    if args.json {
        println!(
            "{}",
            json(
                &m,
                &v,
                &lin,
                found.as_ref(),
                note.as_deref(),
                legacy.as_ref()
            )
        );
    } else if let Some(r) = &legacy {
        print!("{r}");
    } else {
        print!("{}", text(&m, &lin, found.as_ref(), note.as_deref()));
    }
    Ok(())
}

fn num(x: f64) -> String {
    sig(x, 7)
}

/// The JSON object (see [`StabilityArgs::json`]).
fn json(
    m: &Model,
    v: &[f64],
    lin: &Linearisation,
    h: Option<&Hopf>,
    note: Option<&str>,
    legacy: Option<&StabilityReport>,
) -> serde_json::Value {
    let named = |names: Vec<&str>, x: &[f64]| -> serde_json::Map<String, serde_json::Value> {
        names
            .into_iter()
            .map(String::from)
            .zip(x.iter().map(|x| (*x).into()))
            .collect()
    };
    let mut o = serde_json::json!({
        "model": m.name(),
        "params": named(m.params().iter().map(|p| p.name.name.as_str()).collect(), v),
        "time_scale": lin.time_scale,
        "equilibrium": named(m.states().iter().map(|s| s.name.name.as_str()).collect(), &lin.equilibrium),
        "eigenvalues": lin.eigenvalues,
        "max_real": lin.max_real,
        "characteristic_polynomial": lin.characteristic_polynomial,
        "hurwitz_determinants": lin.hurwitz_determinants,
        "stable": lin.stable,
        "failing": lin.failing,
        "hopf": h,
        "hopf_note": note,
    });
    if let (Some(r), serde_json::Value::Object(map)) = (legacy, &mut o) {
        if let serde_json::Value::Object(extra) = serde_json::to_value(r).expect("serialises") {
            map.extend(extra);
        }
    }
    o
}

/// The report as text, rates in 1/s (or per model time unit).
fn text(m: &Model, lin: &Linearisation, h: Option<&Hopf>, note: Option<&str>) -> String {
    let timed = m.definition().time.is_some();
    let rate = if timed { "1/s" } else { "1/t" };
    let mut o = String::new();
    let verdict = if lin.stable { "stable" } else { "unstable" };
    let _ = writeln!(
        o,
        "model {}: equilibrium {verdict} (Routh-Hurwitz)",
        m.name()
    );
    if let Some(f) = &lin.failing {
        let _ = writeln!(o, "failing           {f}");
    }
    for (s, x) in m.states().iter().zip(&lin.equilibrium) {
        let _ = writeln!(o, "  {:<15} {:>14} {}", s.name.name, num(*x), s.unit);
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6e}"))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let _ = writeln!(
        o,
        "det(sI - J)       {}  (s in {rate})",
        list(&lin.characteristic_polynomial)
    );
    let _ = writeln!(o, "Hurwitz Delta_k   {}", list(&lin.hurwitz_determinants));
    for (k, z) in lin.eigenvalues.iter().enumerate() {
        let label = if k == 0 { "eigenvalues" } else { "" };
        let sign = if z[1] < 0.0 { '-' } else { '+' };
        let _ = writeln!(
            o,
            "{label:<17} {:>13} {sign} {:<13} {rate}",
            num(z[0]),
            format!("{}i", num(z[1].abs()))
        );
    }
    let _ = writeln!(o, "max Re(lambda)    {} {rate}", num(lin.max_real));
    match (h, note) {
        (Some(h), _) => {
            let side = if h.stable_above { "above" } else { "below" };
            let _ = write!(
                o,
                "Hopf              {} = {} (stable {side})",
                h.param,
                num(h.value)
            );
            if let Some(w) = h.omega {
                let unit = if timed { "rad/s" } else { "rad/t" };
                let _ = write!(o, ", omega = {} {unit}", num(w));
            } else {
                let _ = write!(o, ", degenerate: several pairs on the axis");
            }
            if let Some(t) = h.transversality {
                let _ = write!(o, ", d Re(lambda)/d {} = {}", h.param, num(t));
            }
            let _ = writeln!(o);
        }
        (None, Some(n)) => {
            let _ = writeln!(o, "Hopf              {n}");
        }
        (None, None) => {}
    }
    o
}
