//! `maglev-bif lyapunov`: the Lyapunov spectrum of one parameter point, with (maglev) its
//! period, class and Kaplan-Yorke dimension (text or one JSON object); any other model
//! through the generic tangent method ([`model_spectrum`]).

use crate::analysis::lyapunov::LyapunovSpec;
use crate::analysis::model_spectrum::{model_spectrum, Averaging, ModelSpectrum};
use crate::analysis::orbit::Strobe;
use crate::analysis::period::MAX_PERIOD;
use crate::analysis::spectrum::{lyapunov_spectrum, Spectrum};
use crate::error::Result;
use crate::model::check_model;
use crate::model::{self, check_range, Model, Variant};
use crate::scene::params_from_assignments;

/// The maglev magnet model that `--model` names, if it names one (`linearized`, `full`,
/// or the bundled file names).
fn maglev_variant(name: &str) -> Option<Variant> {
    match name {
        "linearized" | "maglev_linearized" => Some(Variant::Linearized),
        "full" | "maglev_full" => Some(Variant::Full),
        _ => None,
    }
}

/// Arguments of `lyapunov`.
#[derive(Debug, clap::Args)]
pub struct LyapunovArgs {
    /// Set a parameter, e.g. `--set kp=4500` or `--set params.F0=2e6` (repeatable; unset
    /// parameters keep their defaults, see `maglev-bif params`).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The model: `linearized` (the seed paper's eq. 7) or `full` (inverse-square magnet with
    /// rail contact), or any bundled model (`maglev-bif models`) or model file.
    #[arg(long, default_value = "linearized", value_name = "NAME|FILE")]
    pub model: String,
    /// Forcing periods averaged after the transient, 1..=10000000. Chaotic exponents converge
    /// slowly: they scatter by about 2.5/sqrt(N) relative (one standard deviation, measured at
    /// kp = 4500; about 3.7/sqrt(N) at the weakly chaotic kp = 7590), so 2000 periods give
    /// about 6 %, 8000 about 3 % and 30000 about 1.5 %. Periodic orbits converge much faster.
    #[arg(long, value_name = "N", default_value_t = 2000, value_parser = super::count)]
    pub periods: u32,
    /// Forcing periods integrated and discarded first, 0..=10000000.
    #[arg(long, value_name = "N", default_value_t = 500, value_parser = super::count)]
    pub transient: u32,
    /// RK4 steps per forcing period, 16..=100000 (MODEL.md §7 uses 400).
    #[arg(long, value_name = "N", default_value_t = 400, value_parser = super::count)]
    pub steps_per_period: u32,
    /// Autonomous models: model time averaged after the transient.
    #[arg(long, value_name = "T", default_value_t = 1000.0)]
    pub t_final: f64,
    /// Autonomous models: model time integrated and discarded first.
    #[arg(long, value_name = "T", default_value_t = 100.0)]
    pub t_transient: f64,
    /// Autonomous models: the RK4 step in model time (default: 0.05 over the largest
    /// eigenvalue modulus at the equilibrium, 0.01 without one). Lorenz's published spectrum
    /// needs 0.002 for its sum to 1e-6.
    #[arg(long, value_name = "H")]
    pub dt: Option<f64>,
    /// Non-maglev models: the initial state, comma-separated in the model's state order
    /// (default: the equilibrium guess, moved by 1e-3 times max(1, |x|) in every state for
    /// autonomous models so that the orbit leaves an unstable equilibrium).
    #[arg(
        long,
        value_name = "X,..",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    pub x0: Vec<f64>,
    /// Print one JSON object (exponents, exponents_per_s, period, class, kaplan_yorke and the
    /// settings; other models: exponents as a list, exponents_per_s, sum, kaplan_yorke and
    /// the settings) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Work budget (the spectrum integrates the state and four tangent vectors: five
    /// instances).
    #[command(flatten)]
    pub budget: super::BudgetArgs,
}

/// Computes and prints the spectrum.
pub fn run(args: &LyapunovArgs) -> Result<()> {
    let Some(variant) = maglev_variant(&args.model) else {
        return run_model(args, &model::load(&args.model)?);
    };
    check_range("--periods", args.periods as f64, 1.0, 1e7)?;
    check_range("--transient", args.transient as f64, 0.0, 1e7)?;
    check_range(
        "--steps-per-period",
        args.steps_per_period as f64,
        16.0,
        1e5,
    )?;
    let periods = args.periods as f64 + args.transient as f64;
    let cost = crate::budget::Cost {
        instance_steps: 5.0 * periods * args.steps_per_period as f64,
        ..Default::default()
    };
    args.budget.budget()?.check("the spectrum", &cost)?;
    let params = params_from_assignments(&args.set)?;
    check_model(&params, variant, "params.ka")?;
    let spec = LyapunovSpec {
        strobe: Strobe {
            steps_per_period: args.steps_per_period,
            transient_periods: args.transient,
            samples: args.periods,
        },
        max_period: MAX_PERIOD.min(args.periods as usize / 2).max(1),
        period_tol: 1e-5,
        dead_band: 1e-3,
    };
    let m = variant.model();
    let s = lyapunov_spectrum(m, &params.values_for(m), &[0.0; 4], 0.0, &spec)?;
    let undetermined = undetermined(&s, args.periods);
    if args.json {
        let (class, kaplan_yorke) = match &undetermined {
            Some(_) => ("undetermined".to_string(), None),
            None => (s.class.to_string(), Some(s.kaplan_yorke)),
        };
        let v = serde_json::json!({
            "model": variant.name(),
            "initial_state": "rest",
            "periods": args.periods,
            "transient_periods": args.transient,
            "steps_per_period": args.steps_per_period,
            "max_period": spec.max_period,
            "exponents": s.exponents,
            "exponents_per_s": s.per_s,
            "period": s.period,
            "class": class,
            "class_reason": undetermined,
            "kaplan_yorke": kaplan_yorke,
        });
        println!("{v}");
    } else {
        print!("{}", text(&s, variant, &spec, undetermined.as_deref()));
    }
    Ok(())
}

/// Why the class cannot be decided, when it cannot: no period was found in a window too short
/// to rule out every period up to [`MAX_PERIOD`] (and too short for the exponents to settle).
fn undetermined(s: &Spectrum, periods: u32) -> Option<String> {
    let needed = 2 * MAX_PERIOD as u32;
    (s.period.is_none() && periods < needed).then(|| {
        format!(
            "{periods} averaged periods cannot tell a period up to {MAX_PERIOD} from chaos; \
             use --periods {needed} or more"
        )
    })
}

/// The report as text.
fn text(s: &Spectrum, variant: Variant, spec: &LyapunovSpec, undetermined: Option<&str>) -> String {
    let st = &spec.strobe;
    let row = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:>+12.6}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let (class, dimension) = match undetermined {
        Some(why) => (format!("undetermined ({why})"), "undetermined".to_string()),
        None => (
            s.class.to_string(),
            format!(
                "{:.4} (of the stroboscopic map; the flow's is one more)",
                s.kaplan_yorke
            ),
        ),
    };
    let period = match s.period {
        Some(k) => format!("{k} forcing periods"),
        None => format!("none up to {}", spec.max_period),
    };
    format!(
        "Lyapunov spectrum, {} model, from rest: {} periods after {} transient, T/{} RK4 steps\n\
         \x20 exponents [1/tau]: {}\n\
         \x20 exponents [1/s]:   {}\n\
         \x20 period: {period}; class: {class}\n\
         \x20 Kaplan-Yorke dimension: {dimension}\n\
         \x20 chaotic exponents scatter by about 2.5/sqrt(N) = {:.1} % (N = {} periods)\n",
        variant.name(),
        st.samples,
        st.transient_periods,
        st.steps_per_period,
        row(&s.exponents),
        row(&s.per_s),
        250.0 / (st.samples as f64).sqrt(),
        st.samples,
    )
}

/// The spectrum of a non-maglev model: over forcing periods when it is forced, else over
/// model time.
fn run_model(args: &LyapunovArgs, m: &Model) -> Result<()> {
    let v = super::params::model_values(m, &args.set)?;
    let ev = m.evaluator(&v);
    let x0 = if !args.x0.is_empty() {
        args.x0.clone()
    } else if m.is_forced() {
        ev.equilibrium_guess()
    } else {
        ev.equilibrium_guess()
            .iter()
            .map(|x| x + 1e-3 * x.abs().max(1.0))
            .collect()
    };
    let avg = if m.is_forced() {
        Averaging::Periods {
            steps_per_period: args.steps_per_period,
            transient: args.transient,
            periods: args.periods,
        }
    } else {
        let dt = match args.dt {
            Some(dt) => dt,
            None => default_dt(m, &v),
        };
        Averaging::Time {
            dt,
            transient: args.t_transient,
            t_final: args.t_final,
        }
    };
    let n = m.n_states() as f64;
    let cost = crate::budget::Cost {
        instance_steps: (1.0 + n) * avg.total_steps(m, &v)?,
        ..Default::default()
    };
    args.budget.budget()?.check("the spectrum", &cost)?;
    let s = model_spectrum(m, &v, &x0, &avg)?;
    if args.json {
        println!("{}", model_json(m, &v, &x0, &avg, &s));
    } else {
        print!("{}", model_text(m, &avg, &s));
    }
    Ok(())
}

/// 0.05 over the largest eigenvalue modulus (model time) at the equilibrium, 0.01 without
/// an equilibrium.
fn default_dt(m: &Model, v: &[f64]) -> f64 {
    match crate::analysis::stability::linearise(m, v) {
        Ok(l) => {
            let top = l
                .eigenvalues
                .iter()
                .map(|z| z[0].hypot(z[1]) / l.time_scale)
                .fold(0.0, f64::max);
            if top > 0.0 {
                0.05 / top
            } else {
                0.01
            }
        }
        Err(_) => 0.01,
    }
}

fn model_json(
    m: &Model,
    v: &[f64],
    x0: &[f64],
    avg: &Averaging,
    s: &ModelSpectrum,
) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> = m
        .params()
        .iter()
        .zip(v)
        .map(|(p, x)| (p.name.name.clone(), (*x).into()))
        .collect();
    let mut o = serde_json::json!({
        "model": m.name(),
        "params": params,
        "initial_state": x0,
        "exponents": s.exponents,
        "exponents_per_s": s.per_s,
        "sum": s.exponents.iter().sum::<f64>(),
        "kaplan_yorke": s.kaplan_yorke,
        "averaged_time": s.averaged_time,
    });
    let settings = match *avg {
        Averaging::Periods {
            steps_per_period,
            transient,
            periods,
        } => serde_json::json!({
            "averaging": "periods", "periods": periods, "transient_periods": transient,
            "steps_per_period": steps_per_period,
        }),
        Averaging::Time {
            dt,
            transient,
            t_final,
        } => serde_json::json!({
            "averaging": "time", "t_final": t_final, "t_transient": transient, "dt": dt,
        }),
    };
    if let (serde_json::Value::Object(o), serde_json::Value::Object(extra)) = (&mut o, settings) {
        o.extend(extra);
    }
    o
}

fn model_text(m: &Model, avg: &Averaging, s: &ModelSpectrum) -> String {
    let row = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:>+12.6}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let how = match *avg {
        Averaging::Periods {
            steps_per_period,
            transient,
            periods,
        } => format!(
            "{periods} forcing periods after {transient} transient, T/{steps_per_period} RK4 steps"
        ),
        Averaging::Time {
            dt,
            transient,
            t_final,
        } => {
            format!("model time {t_final} after {transient} transient, RK4 step {dt}")
        }
    };
    format!(
        "Lyapunov spectrum, model {}: {how}\n\
         \x20 exponents [1/t]: {}\n\
         \x20 exponents [1/s]: {}\n\
         \x20 sum: {:+.6} 1/t; Kaplan-Yorke dimension: {:.4}\n",
        m.name(),
        row(&s.exponents),
        row(&s.per_s),
        s.exponents.iter().sum::<f64>(),
        s.kaplan_yorke,
    )
}
