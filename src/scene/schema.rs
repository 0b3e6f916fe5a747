//! `maglev-bif schema [KIND]`: every scene field with its type, default, allowed range and a
//! one-line explanation. The tests hold this table to the parser: its paths equal the fields
//! serde accepts (read from the specs' own field lists) and its defaults equal what a scene
//! without the field resolves to.

/// One field of a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// Dotted path, e.g. `plot.x.steps`.
    pub path: &'static str,
    /// TOML type and allowed words.
    pub ty: &'static str,
    /// Default as TOML text; "required" or "none" (absent) where there is no value.
    pub default: &'static str,
    /// Allowed range or values.
    pub range: &'static str,
    /// What it does.
    pub doc: &'static str,
}

const fn f(
    path: &'static str,
    ty: &'static str,
    default: &'static str,
    range: &'static str,
    doc: &'static str,
) -> Field {
    Field {
        path,
        ty,
        default,
        range,
        doc,
    }
}

/// `plot.transient_periods` of a kind that samples forced and autonomous models alike,
/// defaulting to `default`.
const fn transient_periods(default: &'static str) -> Field {
    f(
        "plot.transient_periods",
        "integer",
        default,
        "0..=1e6",
        "sample periods discarded first: forcing periods, or sample_interval of an autonomous model (see stroboscopic samples below)",
    )
}

/// What `transient_periods` and the stroboscopic samples mean, the same in every kind (orbit
/// sweeps on CPU and GPU, chaos maps, `lyapunov`, phase portraits, frequency sweeps).
pub const STROBOSCOPIC: &str = "with transient_periods = N, forcing \
    periods 1..=N are integrated and discarded; sample n (n = 0, 1, ...) is the state at the \
    end of period N + n + 1, at forcing phase 0, time (N + n + 1) T with T = 2 pi / Omega \
    (normalised); the state at N T, where the transient ends, is not a sample";

/// Every scene kind, as `plot.kind` spells it.
pub const KINDS: [&str; 6] = [
    "time_response",
    "phase_portrait",
    "stability_map",
    "amplitude_frequency",
    "chaos_map",
    "bifurcation",
];

/// Fields of every scene, whatever its kind.
pub const COMMON: &[Field] = &[
    f("title", "string", "required", "not empty", "figure title"),
    f("output", "string", "required", "letters, digits, _ - . (not leading .)", "file stem of <output>.png, .csv, .zarr, .scene.toml in --out"),
    f("model", "\"linearized\" | \"full\" | NAME | \"path/model.toml\"", "\"linearized\"", "a bundled model (`maglev-bif models`) or a model file (docs/models.md), relative to the scene file", "the model: maglev linearised (seed eq. 7) or full (inverse-square magnet with current clamp and rail contact), another bundled model, or your own; every kind runs any model (amplitude_frequency needs a periodic forcing whose frequency is a parameter)"),
    f("backend", "\"auto\" | \"gpu\" | \"cpu\"", "\"auto\"", "-", "where parameter sweeps run (bifurcation, chaos_map): auto takes a hardware GPU, else the faster of the software adapter and the CPU (BENCHMARKS.md), and says which; cpu is the f64 reference"),
    f("precision", "\"f32\" | \"f64\"", "\"f32\"", "-", "GPU arithmetic; f64 needs an adapter with SHADER_F64"),
    f("params.NAME", "float", "see `maglev-bif model show MODEL`", "see `maglev-bif model show MODEL`", "any parameter of the scene's model by name; maglev also omega [rad/s] instead of Omega, i0 [A] for the equilibrium current"),
    f("image.formats", "[\"png\" | \"svg\" | \"pdf\", ...]", "[\"png\"]", "-", "files written for the figure"),
    f("image.style", "\"screen\" | \"one-column\" | \"two-column\"", "\"screen\"", "-", "preset of size, dpi and text size (journal: 85 x 60 or 174 x 100 mm at 600 dpi, 8 pt)"),
    f("image.width", "integer", "1600 (or from the style)", "160..=8000", "width in pixels; give one of width, width_mm, width_in"),
    f("image.height", "integer", "1000 (or from the style)", "120..=8000", "height in pixels; give one of height, height_mm, height_in"),
    f("image.width_mm", "float [mm]", "none", "10..=2000, 160..=8000 pixels at dpi", "width on paper"),
    f("image.height_mm", "float [mm]", "none", "10..=2000, 120..=8000 pixels at dpi", "height on paper"),
    f("image.width_in", "float [in]", "none", "0.4..=80", "width on paper in inches"),
    f("image.height_in", "float [in]", "none", "0.4..=80", "height on paper in inches"),
    f("image.dpi", "float", "100.0 (or from the style)", "30..=2400", "pixels per inch (PNG pHYs)"),
    f("image.font_size", "float [pt]", "none (scaled with the image, or from the style)", "4..=72", "text size"),
    f("image.colormap", "\"greys\" | \"viridis\" | \"inferno\" | \"diverging\"", "none (each kind's own)", "-", "colour map of continuous rasters"),
    f("plot.kind", "string", "required", "one of the kinds below", "what the scene draws"),
    f("derived", "table", "none", "-", "written by render into resolved scenes (derived quantities); ignored on load"),
    f("provenance", "table", "none", "-", "written by render into resolved scenes (tool, backend, adapter); ignored on load"),
];

const AXIS_X: [Field; 3] = [
    f(
        "plot.x.param",
        "string",
        "required",
        "a parameter of the model (`maglev-bif model show NAME`)",
        "swept parameter on the horizontal axis",
    ),
    f(
        "plot.x.range",
        "[float, float]",
        "required",
        "increasing, inside the parameter's range",
        "first and last value, in the parameter's unit",
    ),
    f(
        "plot.x.steps",
        "integer",
        "required",
        "see the kind",
        "number of values (columns)",
    ),
];

const AXIS_Y: [Field; 3] = [
    f(
        "plot.y.param",
        "string",
        "required",
        "a parameter, not plot.x.param",
        "swept parameter on the vertical axis",
    ),
    f(
        "plot.y.range",
        "[float, float]",
        "required",
        "increasing, inside the parameter's range",
        "first and last value, in the parameter's unit",
    ),
    f(
        "plot.y.steps",
        "integer",
        "required",
        "see the kind",
        "number of values (rows)",
    ),
];

const VARY: [Field; 3] = [
    f(
        "plot.vary",
        "table",
        "none",
        "-",
        "one series per value of a parameter: { param, values, relative_to }",
    ),
    f(
        "plot.vary.param",
        "string",
        "required in vary",
        "a parameter of the model (`maglev-bif model show NAME`)",
        "the varied parameter",
    ),
    f(
        "plot.vary.values",
        "[float, ...]",
        "required in vary",
        "1 to 12 values in the parameter's range",
        "its values (offsets when relative_to is set)",
    ),
];
const VARY_RELATIVE: Field = f(
    "plot.vary.relative_to",
    "\"kd_crit\"",
    "none",
    "needs param = \"kd\"",
    "values are offsets from the critical velocity gain of the scene's parameters",
);

const TIME_RESPONSE: &[Field] = &[
    f("plot.t_end", "float [s]", "5.0", "1e-6..=1e4", "end time"),
    f(
        "plot.t_start",
        "float [s]",
        "0.0",
        "0..t_end",
        "first time drawn (earlier times are integrated, not drawn)",
    ),
    f(
        "plot.dt",
        "float [s]",
        "0.0001",
        "1e-7..=1e-2 (1e-7..=1 for a model without a time scale), t_end/dt <= 2e8",
        "RK4 step (model time for a model without a time scale, as t_end and t_start)",
    ),
    f(
        "plot.quantities",
        "[string, ...]",
        "[] (every state)",
        "observables or states of the model, each at most once",
        "quantities drawn, in the observable's unit (maglev: frame, body, relative, air_gap, track in mm, coil_current in A; `maglev-bif model show NAME` lists them)",
    ),
    f(
        "plot.x0",
        "[float; n_states]",
        "[] (the model's equilibrium guess)",
        "each -1e6..=1e6",
        "initial state in the model's state units (maglev: u = x/c0, du/dtau, v = y/c0, dv/dtau)",
    ),
    f(
        "plot.layout",
        "\"per_quantity\" | \"per_value\" | \"overlay\"",
        "\"per_quantity\"",
        "per_value and overlay need quantities of one unit",
        "panel arrangement",
    ),
    VARY[0],
    VARY[1],
    VARY[2],
    VARY_RELATIVE,
];

const PHASE_PORTRAIT: &[Field] = &[
    f(
        "plot.transient_periods",
        "integer",
        "1000",
        "0..=1e6",
        "forcing periods discarded first (see stroboscopic samples below)",
    ),
    f(
        "plot.periods",
        "integer",
        "60",
        "1..=1e4",
        "periods of trajectory drawn",
    ),
    f(
        "plot.steps_per_period",
        "integer",
        "400",
        "16..=1e4",
        "RK4 steps per sample period",
    ),
    f(
        "plot.x",
        "string",
        "\"\" (the first state)",
        "an observable or a state of the model",
        "horizontal variable (maglev: u, du, v, dv normalised, or any observable)",
    ),
    f(
        "plot.y",
        "string",
        "\"\" (the second state)",
        "an observable or a state of the model, not plot.x",
        "vertical variable",
    ),
    f(
        "plot.poincare_periods",
        "integer",
        "3000",
        "0..=1e6 (0: no Poincare panel)",
        "periods of the extra Poincare-section panel",
    ),
    f(
        "plot.x0",
        "[float; n_states]",
        "[] (the model's equilibrium guess)",
        "each -1e3..=1e3",
        "initial state in the model's state units (maglev: u, u', v, v', normalised)",
    ),
    f(
        "plot.sample_interval",
        "float",
        "required for an autonomous model, refused for a forced one",
        "1e-9..=1e6",
        "model time between two Poincare points of a model without forcing (the 'periods' of the other fields)",
    ),
];

const STABILITY_MAP: &[Field] = &[
    f(
        "plot.x.param",
        "string",
        "\"kd\"",
        "a parameter of the model (`maglev-bif model show NAME`)",
        "parameter on the horizontal axis",
    ),
    f(
        "plot.x.range",
        "[float, float]",
        "[-8.0, 4.0]",
        "increasing, inside the parameter's range",
        "first and last value",
    ),
    f(
        "plot.x.steps",
        "integer",
        "240",
        "1..=2000",
        "number of columns",
    ),
    f(
        "plot.y.param",
        "string",
        "\"kp\"",
        "a parameter, not plot.x.param",
        "parameter on the vertical axis",
    ),
    f(
        "plot.y.range",
        "[float, float]",
        "[2500.0, 13000.0]",
        "increasing, inside the parameter's range",
        "first and last value",
    ),
    f(
        "plot.y.steps",
        "integer",
        "200",
        "1..=2000",
        "number of rows",
    ),
];

const AMPLITUDE_FREQUENCY: &[Field] = &[
    f(
        "plot.omega_range",
        "[float, float]",
        "[0.2, 8.0]",
        "0.05 <= start < end <= 100",
        "frequency range of the continuation, normalised (maglev: Omega = omega/w0) or in model time (the forcing-frequency parameter of another model)",
    ),
    f(
        "plot.harmonics",
        "integer",
        "5",
        "1..=64",
        "harmonics H of the balance (DC always included)",
    ),
    f(
        "plot.time_samples",
        "integer",
        "64",
        "more than 4 H, at most 8192",
        "AFT time samples per period",
    ),
    f(
        "plot.ds_max",
        "float",
        "0.5",
        "1e-4..=10",
        "largest arc-length step of the continuation",
    ),
    f(
        "plot.max_points",
        "integer",
        "20000",
        "10..=1e6",
        "most points per branch",
    ),
    f(
        "plot.frequency_unit",
        "\"normalised\" | \"rad_per_s\" | \"hz\"",
        "\"normalised\"",
        "rad_per_s and hz need a model with a time scale",
        "unit of the frequency axis",
    ),
    VARY[0],
    VARY[1],
    f(
        "plot.vary.values",
        "[float, ...]",
        "required in vary",
        "1 to 8 values in the parameter's range",
        "its values (offsets when relative_to is set)",
    ),
    VARY_RELATIVE,
    f(
        "plot.sweep",
        "table",
        "none",
        "-",
        "brute-force time-integration sweep drawn over the curves",
    ),
    f(
        "plot.sweep.points",
        "integer",
        "80",
        "2..=2000",
        "frequencies of the sweep",
    ),
    f(
        "plot.sweep.range",
        "[float, float]",
        "plot.omega_range",
        "0.05..=100, increasing",
        "normalised frequency range of the sweep",
    ),
    f(
        "plot.sweep.steps_per_period",
        "integer",
        "200",
        "16..=1e4",
        "RK4 steps per forcing period",
    ),
    f(
        "plot.sweep.transient_periods",
        "integer",
        "60",
        "0..=1e5",
        "periods discarded at each frequency (see stroboscopic samples below)",
    ),
    f(
        "plot.sweep.measure_periods",
        "integer",
        "2",
        "1..=1e3",
        "periods measured at each frequency",
    ),
];

const CHAOS_MAP: &[Field] = &[
    f(
        "plot.measure",
        "\"lyapunov\" | \"period\"",
        "\"lyapunov\"",
        "-",
        "largest Lyapunov exponent (1/s), or period and class",
    ),
    AXIS_X[0],
    AXIS_X[1],
    f(
        "plot.x.steps",
        "integer",
        "required",
        "2..=4096",
        "number of columns",
    ),
    AXIS_Y[0],
    AXIS_Y[1],
    f(
        "plot.y.steps",
        "integer",
        "required",
        "2..=4096",
        "number of rows",
    ),
    f(
        "plot.x0",
        "\"rest\" | [[u, du, v, dv], ...]",
        "\"rest\"",
        "1 to 16 states of one value per model state, each -1e3..=1e3",
        "initial states of every cell (rest: every state 0)",
    ),
    transient_periods("300"),
    f(
        "plot.sample_interval",
        "float",
        "required for an autonomous model, refused for a forced one",
        "1e-9..=1e6",
        "model time between two samples (renormalisations) of a model without forcing",
    ),
    f(
        "plot.periods",
        "integer",
        "300",
        "2..=1e6",
        "periods over which the exponent is averaged",
    ),
    f(
        "plot.steps_per_period",
        "integer",
        "200",
        "16..=1e4",
        "RK4 steps per sample period",
    ),
    f(
        "plot.max_period",
        "integer",
        "32",
        "1..=min(plot.periods / 2, 1000)",
        "longest period detected",
    ),
    f(
        "plot.shown_periods",
        "integer",
        "8",
        "1..=min(plot.max_period, 12)",
        "periods with their own colour in period maps",
    ),
    f(
        "plot.dead_band",
        "float",
        "0.001",
        "0..=1",
        "|exponent| below which a cell counts as neutral (quasi-periodic)",
    ),
    f(
        "plot.period_tol",
        "float",
        "1e-5",
        "1e-12..=0.1",
        "relative tolerance of the period detection",
    ),
    f(
        "plot.attractor_tol",
        "float",
        "0.001",
        "1e-9..=1",
        "relative tolerance for two periodic attractors to count as one",
    ),
    f(
        "plot.lle_limit",
        "float [1/s]",
        "none (the largest |exponent|)",
        "1e-12..=1e6",
        "half range of the Lyapunov colour scale",
    ),
];

const BIFURCATION: &[Field] = &[
    AXIS_X[0],
    AXIS_X[1],
    f(
        "plot.x.steps",
        "integer",
        "required",
        "2..=1000000",
        "number of columns",
    ),
    f(
        "plot.x0",
        "\"rest\" | \"continue\" | [[u, du, v, dv], ...] | { lo, hi, counts }",
        "\"rest\"",
        "lists up to 64 states, grids up to 1024; one value per model state",
        "initial states of every column (rest: every state 0); continue: sweep up then down on the CPU",
    ),
    f(
        "plot.x0.lo",
        "[float; n_states]",
        "required in a grid",
        "each -1e3..=1e3",
        "lower corner of the grid of initial states",
    ),
    f(
        "plot.x0.hi",
        "[float; n_states]",
        "required in a grid",
        "each -1e3..=1e3",
        "upper corner of the grid",
    ),
    f(
        "plot.x0.counts",
        "[integer; n_states]",
        "required in a grid",
        "each 1..=64, product <= 1024",
        "values per component",
    ),
    transient_periods("1000"),
    f(
        "plot.sample_interval",
        "float",
        "required for an autonomous model, refused for a forced one",
        "1e-9..=1e6",
        "model time between two samples of a model without forcing (Lorenz, Rossler)",
    ),
    f(
        "plot.samples",
        "integer",
        "300",
        "1..=1e5",
        "stroboscopic samples per instance",
    ),
    f(
        "plot.steps_per_period",
        "integer",
        "400",
        "8..=2048",
        "RK4 steps per forcing period",
    ),
    f(
        "plot.observable",
        "observable name",
        "the model's first observable (maglev: \"u\")",
        "the model's observables (maglev: u, du, v, dv, x, gap, z2, current)",
        "quantity on the y axis (maglev: normalised, or m for x, gap, z2)",
    ),
    f("plot.bins", "integer", "600", "2..=4096", "histogram rows"),
    f(
        "plot.y_range",
        "[float, float]",
        "none (from the first 64 samples)",
        "increasing, each -1e9..=1e9",
        "y range in the observable's unit; samples outside are counted, not drawn",
    ),
    f(
        "plot.tail",
        "integer",
        "64 (plot.samples when fewer, at least 2)",
        "2..=min(plot.samples, 1024)",
        "last samples per instance searched for distinct points (the apparent period)",
    ),
];

/// What `render --points` adds to a bifurcation diagram (a flag, not a scene field).
const BIFURCATION_POINTS: &str = "  render --points (flag)
      writes <output>.points.csv: every stroboscopic state (parameter, ic, n, u, du, v, dv)
      from the backend that drew the diagram (GPU: its own samples, in its precision);
      at most 200000 points = plot.x.steps x initial states x plot.samples, and on the GPU
      the adapter's storage-binding size
";

/// The `[plot]` fields of `kind` (without `plot.kind`); `None` for an unknown kind.
pub fn plot_fields(kind: &str) -> Option<&'static [Field]> {
    Some(match kind {
        "time_response" => TIME_RESPONSE,
        "phase_portrait" => PHASE_PORTRAIT,
        "stability_map" => STABILITY_MAP,
        "amplitude_frequency" => AMPLITUDE_FREQUENCY,
        "chaos_map" => CHAOS_MAP,
        "bifurcation" => BIFURCATION,
        _ => return None,
    })
}

/// The schema as text: the common fields and those of `kind` (every kind for `None`).
///
/// # Errors
/// [`crate::Error::Invalid`] naming the known kinds for an unknown one.
pub fn text(kind: Option<&str>) -> crate::Result<String> {
    let kinds: Vec<&str> = match kind {
        Some(k) if plot_fields(k).is_some() => vec![k],
        Some(k) => {
            return Err(crate::Error::invalid(
                "schema KIND",
                format!("'{k}' is not a scene kind; allowed: {}", KINDS.join(", ")),
            ))
        }
        None => KINDS.to_vec(),
    };
    let mut out = String::from("Scene file fields (TOML). Every kind:\n");
    table(&mut out, COMMON);
    for k in kinds {
        out.push_str(&format!("\nkind = \"{k}\":\n"));
        table(&mut out, plot_fields(k).expect("known kind"));
        if k == "bifurcation" {
            out.push_str(BIFURCATION_POINTS);
        }
    }
    out.push_str(&format!(
        "\nStroboscopic samples (every kind): {STROBOSCOPIC}.\n"
    ));
    out.push_str("Unknown fields are rejected; `--set PATH=VALUE` overrides any field.\n");
    Ok(out)
}

fn table(out: &mut String, fields: &[Field]) {
    for fl in fields {
        out.push_str(&format!(
            "  {}  ({})\n      default: {}; allowed: {}\n      {}\n",
            fl.path, fl.ty, fl.default, fl.range, fl.doc
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::plot as plots;
    use serde::de::{self, Deserialize, Visitor};
    use std::collections::BTreeSet;

    /// The field names serde's derive gives a struct (it passes them to `deserialize_struct`).
    fn fields_of<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
        struct Probe(&'static [&'static str]);
        impl<'de> de::Deserializer<'de> for &mut Probe {
            type Error = de::value::Error;
            fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
                Err(de::Error::custom("not a struct"))
            }
            fn deserialize_struct<V: Visitor<'de>>(
                self,
                _: &'static str,
                fields: &'static [&'static str],
                _: V,
            ) -> Result<V::Value, Self::Error> {
                self.0 = fields;
                Err(de::Error::custom("probed"))
            }
            serde::forward_to_deserialize_any! {
                bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
                byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
                identifier ignored_any
            }
        }
        let mut p = Probe(&[]);
        let _ = T::deserialize(&mut p);
        assert!(
            !p.0.is_empty(),
            "{} is not a struct",
            std::any::type_name::<T>()
        );
        p.0
    }

    fn paths(prefix: &str, fields: &[&str]) -> BTreeSet<String> {
        fields.iter().map(|f| format!("{prefix}{f}")).collect()
    }

    /// What the parser accepts for `kind`: the kind's spec fields and those of its nested
    /// tables (axes, vary, sweep, the grid of initial states), under `plot.`.
    fn accepted(kind: &str) -> BTreeSet<String> {
        let axis = fields_of::<plots::axis::AxisSpec>();
        let vary = fields_of::<plots::vary::Vary>();
        let mut set = match kind {
            "time_response" => {
                let mut s = paths("plot.", fields_of::<plots::time_response::Spec>());
                s.extend(paths("plot.vary.", vary));
                s
            }
            "phase_portrait" => paths("plot.", fields_of::<plots::phase_portrait::Spec>()),
            "stability_map" => {
                let mut s = paths("plot.x.", axis);
                s.extend(paths("plot.y.", axis));
                assert_eq!(fields_of::<plots::stability_map::Spec>(), ["x", "y"]);
                s
            }
            "amplitude_frequency" => {
                let mut s = paths("plot.", fields_of::<plots::amplitude_frequency::Spec>());
                s.extend(paths("plot.vary.", vary));
                s.extend(paths(
                    "plot.sweep.",
                    fields_of::<plots::amplitude_frequency::SweepSpec>(),
                ));
                s
            }
            "chaos_map" => {
                let mut s = paths("plot.", fields_of::<plots::chaos_map::Spec>());
                s.extend(paths("plot.x.", axis));
                s.extend(paths("plot.y.", axis));
                s
            }
            "bifurcation" => {
                let mut s = paths("plot.", fields_of::<plots::bifurcation::Spec>());
                s.extend(paths("plot.x.", axis));
                s.extend(paths(
                    "plot.x0.",
                    fields_of::<plots::bifurcation::GridStates>(),
                ));
                s
            }
            other => panic!("no parser fields for kind {other}"),
        };
        // Tables listed by their parts only.
        for t in ["plot.x", "plot.y"] {
            if kind != "phase_portrait" {
                set.remove(t);
            }
        }
        set
    }

    /// Oracle: the field lists serde derives for the scene file, the image and every kind's
    /// spec (the parser itself): the schema lists exactly the fields it accepts.
    #[test]
    fn schema_lists_exactly_the_fields_the_parser_accepts() {
        let common: BTreeSet<String> = COMMON.iter().map(|f| f.path.to_string()).collect();
        let mut parser = paths("", fields_of::<crate::scene::SceneFile>());
        parser.extend(paths("image.", fields_of::<crate::scene::ImageFile>()));
        for t in ["params", "image", "plot"] {
            parser.remove(t);
        }
        parser.extend(["params.NAME".to_string(), "plot.kind".to_string()]);
        assert_eq!(common, parser);
        for kind in KINDS {
            let listed: BTreeSet<String> = plot_fields(kind)
                .unwrap()
                .iter()
                .map(|f| f.path.to_string())
                .collect();
            assert_eq!(listed, accepted(kind), "kind {kind}");
        }
    }

    /// A scene of `kind` with only its required fields (and an empty optional sweep).
    fn minimal(kind: &str) -> String {
        let plot = match kind {
            "chaos_map" => {
                "x = { param = 'kp', range = [7000.0, 8000.0], steps = 2 }\n\
                            y = { param = 'kd', range = [-1.0, -0.5], steps = 2 }\n"
            }
            "bifurcation" => "x = { param = 'kp', range = [7000.0, 8000.0], steps = 2 }\n",
            // An empty sweep table, so that its defaults are filled in too.
            "amplitude_frequency" => "sweep = {}\n",
            _ => "",
        };
        let params = match kind {
            "time_response" => "",
            _ => "[params]\n",
        };
        format!("title = 't'\noutput = 'o'\n{params}[plot]\nkind = '{kind}'\n{plot}")
    }

    /// Oracle: what the parser fills in for a scene that omits the field (its resolved
    /// scene): every default the schema states as a value is that value.
    #[test]
    fn schema_defaults_are_what_the_parser_fills_in() {
        for kind in KINDS {
            let scene = crate::scene::Scene::from_text("s", &minimal(kind), &[])
                .unwrap_or_else(|e| panic!("{kind}: {e}"));
            let resolved: toml::Table = crate::scene::resolved_toml(&scene, &[])
                .unwrap()
                .parse()
                .unwrap();
            let fields = COMMON.iter().chain(plot_fields(kind).unwrap());
            let mut compared = 0;
            for fl in fields {
                let Ok(want) = format!("v = {}", fl.default).parse::<toml::Table>() else {
                    continue; // "required", "none ...", formulas
                };
                let mut node = toml::Value::Table(resolved.clone());
                for key in fl.path.split('.') {
                    node = node.get(key).cloned().unwrap_or_else(|| {
                        panic!("{kind}: {} missing from the resolved scene", fl.path)
                    });
                }
                assert_eq!(node, want["v"], "{kind}: default of {}", fl.path);
                compared += 1;
            }
            assert!(compared >= 3, "{kind}: only {compared} defaults compared");
        }
    }

    /// Oracle: the listed kinds are what `plot.kind` accepts, and an unlisted field is
    /// refused by the parser.
    #[test]
    fn kinds_and_unknown_fields() {
        for kind in KINDS {
            assert!(text(Some(kind))
                .unwrap()
                .contains(&format!("kind = \"{kind}\"")));
            let bad = format!("{}bogus = 1\n", minimal(kind));
            assert!(
                crate::scene::Scene::from_text("s", &bad, &[]).is_err(),
                "{kind}"
            );
        }
        assert!(text(Some("bifurcations"))
            .unwrap_err()
            .to_string()
            .contains("bifurcation"));
    }

    /// Oracle: the rule tail = min(64, samples) written by hand: a short run need not set
    /// plot.tail; an explicit tail beyond the samples is refused by name.
    #[test]
    fn tail_adapts_to_few_samples() {
        let text = format!("{}samples = 10\n", minimal("bifurcation"));
        let scene = crate::scene::Scene::from_text("s", &text, &[]).unwrap();
        let resolved: toml::Table = crate::scene::resolved_toml(&scene, &[])
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(resolved["plot"]["tail"].as_integer(), Some(10));
        let e =
            crate::scene::Scene::from_text("s", &format!("{text}tail = 64\n"), &[]).unwrap_err();
        assert!(e.to_string().contains("plot.tail"), "{e}");
    }
}
