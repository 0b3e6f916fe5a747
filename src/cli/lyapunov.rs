//! `maglev-bif lyapunov`: the Lyapunov spectrum of one parameter point from rest, with its
//! period, class and Kaplan-Yorke dimension (text or one JSON object).

use crate::analysis::lyapunov::LyapunovSpec;
use crate::analysis::orbit::Strobe;
use crate::analysis::period::MAX_PERIOD;
use crate::analysis::spectrum::{lyapunov_spectrum, Spectrum};
use crate::error::Result;
use crate::model::{check_range, Derived, Maglev, State, Variant};
use crate::scene::{check_model, params_from_assignments};

/// Magnet model of the `--model` flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// The seed paper's eq. 7 (linearised magnet force).
    Linearized,
    /// Inverse-square magnet with rail contact (docs/maglev.md).
    Full,
}

/// Arguments of `lyapunov`.
#[derive(Debug, clap::Args)]
pub struct LyapunovArgs {
    /// Set a parameter, e.g. `--set kp=4500` or `--set params.F0=2e6` (repeatable; unset
    /// parameters keep their defaults, see `maglev-bif params`).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Magnet model.
    #[arg(long, value_enum, default_value = "linearized")]
    pub model: ModelArg,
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
    /// Print one JSON object (exponents, exponents_per_s, period, class, kaplan_yorke and the
    /// settings) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Work budget (the spectrum integrates the state and four tangent vectors: five
    /// instances).
    #[command(flatten)]
    pub budget: super::BudgetArgs,
}

/// Computes and prints the spectrum.
pub fn run(args: &LyapunovArgs) -> Result<()> {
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
    let variant = match args.model {
        ModelArg::Linearized => Variant::Linearized,
        ModelArg::Full => Variant::Full,
    };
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
    let m = Maglev::new(variant, &params);
    let s = lyapunov_spectrum(&m, Derived::new(&params).w0, State::zeros(), &spec)?;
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
    let row = |v: &[f64; 4]| {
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
