//! The model file format (TOML with expression strings, see docs/models.md) read into a
//! [`Definition`]: every name, number and expression with its byte offset in the file, so
//! that the compiler's errors can name `file:line:col`. Structure only; the expressions are
//! parsed and checked by [`super::compile`].

use crate::error::Error;
use crate::model::Provenance;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// A model file's name and text, for error locations.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    /// The file as the user named it (or `<bundled>/NAME.toml`).
    pub file: &'a str,
    /// Its text.
    pub text: &'a str,
}

impl Source<'_> {
    /// `file:line:col` of byte offset `at` (1-based line and column, columns in characters).
    pub fn location(&self, at: usize) -> String {
        let at = at.min(self.text.len());
        let before = &self.text[..at];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        format!("{}:{line}:{col}", self.file)
    }

    /// The error `message` at byte offset `at`.
    pub fn error(&self, at: usize, message: impl Into<String>) -> Error {
        Error::Model {
            location: self.location(at),
            message: message.into(),
        }
    }
}

/// An expression string and the byte offset of its first character in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    /// The expression.
    pub text: String,
    /// Offset of `text[0]` in the file.
    pub at: usize,
}

/// A declared name and where it is written.
#[derive(Debug, Clone, PartialEq)]
pub struct Name {
    /// The name.
    pub name: String,
    /// Offset of the key in the file.
    pub at: usize,
}

/// A state variable.
#[derive(Debug, Clone, PartialEq)]
pub struct StateDef {
    /// Its name.
    pub name: Name,
    /// Unit ("-" for dimensionless).
    pub unit: String,
    /// One line saying what it is.
    pub doc: String,
}

/// A parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDef {
    /// Its name.
    pub name: Name,
    /// Unit.
    pub unit: String,
    /// Default value (inside `min..=max`).
    pub default: f64,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// One line saying what it is.
    pub doc: String,
    /// Where the default comes from, if tagged.
    pub provenance: Option<Provenance>,
}

/// A named expression (derived quantity, intermediate, observable, equilibrium guess).
#[derive(Debug, Clone, PartialEq)]
pub struct ExprDef {
    /// Its name.
    pub name: Name,
    /// The expression.
    pub expr: Text,
    /// Unit ("" when not given).
    pub unit: String,
    /// One line saying what it is ("" when not given).
    pub doc: String,
}

/// The periodic forcing.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcingDef {
    /// The phase symbol, usable only as `cos(phase)` and `sin(phase)`.
    pub phase: Name,
    /// Angular frequency in model time (parameters and derived quantities only).
    pub frequency: Text,
    /// Phase offset at t = 0 (parameters and derived quantities only).
    pub offset: Option<Text>,
}

/// An event that stops an integration.
#[derive(Debug, Clone, PartialEq)]
pub struct EventDef {
    /// The status name (`contact`).
    pub status: Name,
    /// The condition.
    pub when: Text,
    /// Words for sentences such as "the trajectory touched the rail".
    pub says: String,
}

/// The divergence stop.
#[derive(Debug, Clone, PartialEq)]
pub struct DivergenceDef {
    /// Bound on |state| (of the listed states).
    pub bound: f64,
    /// The states whose size is bounded (every state when the file lists none).
    pub states: Vec<Name>,
}

/// How model time relates to seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDef {
    /// Model time units per second (an expression of parameters and derived quantities).
    pub scale: Text,
    /// How the model time is written on axes, e.g. "tau = w0 t".
    pub label: String,
}

/// A model file, read but not yet compiled.
#[derive(Debug, Clone, PartialEq)]
pub struct Definition {
    /// Short name (`lorenz`).
    pub name: String,
    /// One line title.
    pub title: String,
    /// Longer description ("" when not given).
    pub description: String,
    /// Where the equations come from.
    pub source: String,
    /// State variables in file order.
    pub states: Vec<StateDef>,
    /// Parameters in file order.
    pub params: Vec<ParamDef>,
    /// Derived quantities in file order.
    pub derived: Vec<ExprDef>,
    /// The periodic forcing, if any.
    pub forcing: Option<ForcingDef>,
    /// Intermediate quantities of the right-hand side, in file order.
    pub intermediates: Vec<ExprDef>,
    /// d(state)/dt, in file order.
    pub rhs: Vec<ExprDef>,
    /// Observables in file order.
    pub observables: Vec<ExprDef>,
    /// The divergence stop.
    pub divergence: DivergenceDef,
    /// Events in file order.
    pub events: Vec<EventDef>,
    /// Equilibrium guesses per state (may be empty).
    pub equilibrium: Vec<ExprDef>,
    /// Time normalisation, if the model has one.
    pub time: Option<TimeDef>,
    /// The parameter whose Hopf point the stability analysis reports by default
    /// (`[stability] hopf = "NAME"`), if the file names one.
    pub hopf: Option<Name>,
}

type Table<'i> = DeTable<'i>;

/// Entries of a table in file order.
fn entries<'a, 'i>(
    t: &'a Table<'i>,
) -> Vec<(
    &'a Spanned<std::borrow::Cow<'i, str>>,
    &'a Spanned<DeValue<'i>>,
)> {
    let mut v: Vec<_> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

struct Reader<'s> {
    src: Source<'s>,
}

impl Reader<'_> {
    fn err(&self, at: usize, msg: impl Into<String>) -> Error {
        self.src.error(at, msg)
    }

    fn table<'a, 'i>(
        &self,
        v: &'a Spanned<DeValue<'i>>,
        what: &str,
    ) -> Result<&'a Table<'i>, Error> {
        v.get_ref()
            .as_table()
            .ok_or_else(|| self.err(v.span().start, format!("{what} must be a table")))
    }

    fn string(&self, v: &Spanned<DeValue>, what: &str) -> Result<String, Error> {
        v.get_ref()
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| self.err(v.span().start, format!("{what} must be a string")))
    }

    /// An expression string with the offset of its first character (past the quotes).
    fn text(&self, v: &Spanned<DeValue>, what: &str) -> Result<Text, Error> {
        let s = self.string(v, what)?;
        let start = v.span().start;
        let raw = &self.src.text[start..v.span().end.min(self.src.text.len())];
        let mut skip = if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
            3
        } else {
            1
        };
        if raw[skip.min(raw.len())..].starts_with("\r\n") && skip == 3 {
            skip += 2;
        } else if raw[skip.min(raw.len())..].starts_with('\n') && skip == 3 {
            skip += 1;
        }
        Ok(Text {
            text: s,
            at: start + skip,
        })
    }

    fn number(&self, v: &Spanned<DeValue>, what: &str) -> Result<f64, Error> {
        let bad = || self.err(v.span().start, format!("{what} must be a number"));
        match v.get_ref() {
            DeValue::Integer(i) => {
                let s = i.as_str().replace('_', "");
                let (neg, digits) = match s.strip_prefix('-') {
                    Some(d) => (true, d.to_string()),
                    None => (false, s.trim_start_matches('+').to_string()),
                };
                let digits = digits
                    .trim_start_matches("0x")
                    .trim_start_matches("0o")
                    .trim_start_matches("0b");
                let x = i64::from_str_radix(digits, i.radix()).map_err(|_| bad())? as f64;
                Ok(if neg { -x } else { x })
            }
            DeValue::Float(f) => {
                let s = f.as_str().replace('_', "");
                match s.as_str() {
                    "inf" | "+inf" => Ok(f64::INFINITY),
                    "-inf" => Ok(f64::NEG_INFINITY),
                    "nan" | "+nan" | "-nan" => Ok(f64::NAN),
                    _ => s.parse().map_err(|_| bad()),
                }
            }
            _ => Err(bad()),
        }
    }

    fn name(&self, k: &Spanned<std::borrow::Cow<str>>, what: &str) -> Result<Name, Error> {
        let name = k.get_ref().to_string();
        let at = k.span().start;
        let valid = name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid {
            return Err(self.err(at, format!("{what} '{name}' is not a name (letters, digits and _, not starting with a digit)")));
        }
        if RESERVED.contains(&name.as_str()) || crate::expr::Func::from_name(&name).is_some() {
            return Err(self.err(
                at,
                format!(
                    "{what} '{name}' is reserved (t is time, pi the constant, and function names)"
                ),
            ));
        }
        Ok(Name { name, at })
    }

    /// Checks that every key of `t` is one of `allowed`.
    fn only(&self, t: &Table, allowed: &[&str], what: &str) -> Result<(), Error> {
        for (k, _) in entries(t) {
            if !allowed.contains(&k.get_ref().as_ref()) {
                return Err(self.err(
                    k.span().start,
                    format!(
                        "unknown field '{}' in {what}; allowed: {}",
                        k.get_ref(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn opt_string(&self, t: &Table, key: &str, what: &str) -> Result<String, Error> {
        t.get(key).map_or(Ok(String::new()), |v| {
            self.string(v, &format!("{what}.{key}"))
        })
    }

    /// `[section]` of `name = "expr"` or `name = { value = "expr", unit, doc }` entries.
    fn exprs(&self, top: &Table, section: &str, what: &str) -> Result<Vec<ExprDef>, Error> {
        let Some(v) = top.get(section) else {
            return Ok(Vec::new());
        };
        let mut out = Vec::new();
        for (k, v) in entries(self.table(v, &format!("[{section}]"))?) {
            let name = self.name(k, what)?;
            let field = format!("{section}.{}", name.name);
            let def = match v.get_ref() {
                DeValue::String(_) => ExprDef {
                    name,
                    expr: self.text(v, &field)?,
                    unit: String::new(),
                    doc: String::new(),
                },
                DeValue::Table(t) => {
                    self.only(t, &["value", "unit", "doc", "label"], &field)?;
                    let value = t.get("value").ok_or_else(|| {
                        self.err(
                            k.span().start,
                            format!("{field} needs value = \"expression\""),
                        )
                    })?;
                    let doc = match t.get("label") {
                        Some(l) => self.string(l, &format!("{field}.label"))?,
                        None => self.opt_string(t, "doc", &field)?,
                    };
                    ExprDef {
                        name,
                        expr: self.text(value, &format!("{field}.value"))?,
                        unit: self.opt_string(t, "unit", &field)?,
                        doc,
                    }
                }
                _ => {
                    return Err(self.err(
                        v.span().start,
                        format!(
                            "{field} must be an expression string or a table with value = \"...\""
                        ),
                    ))
                }
            };
            out.push(def);
        }
        Ok(out)
    }
}

/// Names that no declaration may take.
pub const RESERVED: [&str; 2] = ["t", "pi"];

/// Sections a model file may have.
const SECTIONS: [&str; 13] = [
    "model",
    "states",
    "parameters",
    "derived",
    "forcing",
    "intermediates",
    "rhs",
    "observables",
    "divergence",
    "events",
    "equilibrium",
    "time",
    "stability",
];

/// Reads the structure of a model file.
///
/// # Errors
/// [`Error::Model`] at `file:line:col` for TOML syntax errors, unknown sections or fields,
/// wrongly typed values, invalid or reserved names and parameter defaults outside their
/// range.
pub fn read(src: Source) -> Result<Definition, Error> {
    let r = Reader { src };
    let doc = DeTable::parse(src.text).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        r.err(at, format!("not valid TOML: {}", e.message()))
    })?;
    let top = doc.get_ref();
    r.only(top, &SECTIONS, "the model file")?;
    let model = top
        .get("model")
        .ok_or_else(|| r.err(0, "missing [model] section (name, title, source)"))?;
    let mt = r.table(model, "[model]")?;
    r.only(mt, &["name", "title", "description", "source"], "[model]")?;
    let need = |key: &str| -> Result<String, Error> {
        let v = mt
            .get(key)
            .ok_or_else(|| r.err(model.span().start, format!("[model] needs {key} = \"...\"")))?;
        r.string(v, &format!("model.{key}"))
    };
    let (name, title, source) = (need("name")?, need("title")?, need("source")?);
    let description = r.opt_string(mt, "description", "model")?;

    let states_v = top
        .get("states")
        .ok_or_else(|| r.err(0, "missing [states] section (at least one state variable)"))?;
    let mut states = Vec::new();
    for (k, v) in entries(r.table(states_v, "[states]")?) {
        let name = r.name(k, "state")?;
        let field = format!("states.{}", name.name);
        let t = r.table(v, &field)?;
        r.only(t, &["unit", "doc"], &field)?;
        states.push(StateDef {
            unit: r.opt_string(t, "unit", &field)?,
            doc: r.opt_string(t, "doc", &field)?,
            name,
        });
    }
    if states.is_empty() {
        return Err(r.err(states_v.span().start, "[states] declares no state variable"));
    }

    let mut params = Vec::new();
    if let Some(pv) = top.get("parameters") {
        for (k, v) in entries(r.table(pv, "[parameters]")?) {
            let name = r.name(k, "parameter")?;
            let field = format!("parameters.{}", name.name);
            let t = r.table(v, &field)?;
            r.only(
                t,
                &["default", "min", "max", "unit", "doc", "source"],
                &field,
            )?;
            let num = |key: &str| -> Result<(f64, usize), Error> {
                let v = t.get(key).ok_or_else(|| {
                    r.err(k.span().start, format!("{field} needs {key} = <number>"))
                })?;
                Ok((r.number(v, &format!("{field}.{key}"))?, v.span().start))
            };
            let (default, at_default) = num("default")?;
            let (min, at_min) = num("min")?;
            let (max, _) = num("max")?;
            if min.is_nan() || max.is_nan() || min > max {
                return Err(r.err(
                    at_min,
                    format!("{field}: min = {min} is not below max = {max}"),
                ));
            }
            if !(default >= min && default <= max && default.is_finite()) {
                return Err(r.err(
                    at_default,
                    format!("{field}: default = {default} is outside its range {min}..={max}"),
                ));
            }
            let provenance = match t.get("source") {
                None => None,
                Some(s) => Some(match r.string(s, &format!("{field}.source"))?.as_str() {
                    "P" | "[P]" => Provenance::Paper,
                    "D" | "[D]" => Provenance::Derived,
                    "A" | "[A]" => Provenance::Assumed,
                    other => {
                        return Err(r.err(
                            s.span().start,
                            format!(
                            "{field}.source = '{other}': use P (paper), D (derived) or A (assumed)"
                        ),
                        ))
                    }
                }),
            };
            params.push(ParamDef {
                unit: r.opt_string(t, "unit", &field)?,
                doc: r.opt_string(t, "doc", &field)?,
                name,
                default,
                min,
                max,
                provenance,
            });
        }
    }

    let forcing = match top.get("forcing") {
        None => None,
        Some(fv) => {
            let t = r.table(fv, "[forcing]")?;
            r.only(t, &["phase", "frequency", "offset"], "[forcing]")?;
            let phase_v = t.get("phase").ok_or_else(|| {
                r.err(
                    fv.span().start,
                    "[forcing] needs phase = \"NAME\" (the symbol used as cos(NAME))",
                )
            })?;
            let phase_name = r.string(phase_v, "forcing.phase")?;
            let key = Spanned::new(
                phase_v.span().start + 1..phase_v.span().end,
                std::borrow::Cow::from(phase_name.as_str()),
            );
            let phase = r.name(&key, "forcing phase")?;
            let freq = t.get("frequency").ok_or_else(|| {
                r.err(
                    fv.span().start,
                    "[forcing] needs frequency = \"expression\"",
                )
            })?;
            Some(ForcingDef {
                phase,
                frequency: r.text(freq, "forcing.frequency")?,
                offset: t
                    .get("offset")
                    .map(|o| r.text(o, "forcing.offset"))
                    .transpose()?,
            })
        }
    };

    let divergence = match top.get("divergence") {
        None => DivergenceDef {
            bound: 1e4,
            states: Vec::new(),
        },
        Some(dv) => {
            let t = r.table(dv, "[divergence]")?;
            r.only(t, &["bound", "states"], "[divergence]")?;
            let bound = match t.get("bound") {
                Some(b) => {
                    let x = r.number(b, "divergence.bound")?;
                    if x.is_nan() || x <= 0.0 {
                        return Err(r.err(
                            b.span().start,
                            format!("divergence.bound = {x} must be positive"),
                        ));
                    }
                    x
                }
                None => 1e4,
            };
            let mut names = Vec::new();
            if let Some(sv) = t.get("states") {
                let arr = sv.get_ref().as_array().ok_or_else(|| {
                    r.err(
                        sv.span().start,
                        "divergence.states must be a list of state names",
                    )
                })?;
                for item in arr.iter() {
                    names.push(Name {
                        name: r.string(item, "divergence.states")?,
                        at: item.span().start + 1,
                    });
                }
            }
            DivergenceDef {
                bound,
                states: names,
            }
        }
    };

    let mut events = Vec::new();
    if let Some(ev) = top.get("events") {
        for (k, v) in entries(r.table(ev, "[events]")?) {
            let status = r.name(k, "event")?;
            let field = format!("events.{}", status.name);
            if status.name == "diverged" || status.name == "running" {
                return Err(r.err(
                    status.at,
                    format!(
                        "event '{}' is a built-in status; pick another name",
                        status.name
                    ),
                ));
            }
            let t = r.table(v, &field)?;
            r.only(t, &["when", "says"], &field)?;
            let when = t.get("when").ok_or_else(|| {
                r.err(
                    k.span().start,
                    format!("{field} needs when = \"condition\""),
                )
            })?;
            events.push(EventDef {
                when: r.text(when, &format!("{field}.when"))?,
                says: match t.get("says") {
                    Some(s) => r.string(s, &format!("{field}.says"))?,
                    None => format!("reached {}", status.name),
                },
                status,
            });
        }
    }

    let time = match top.get("time") {
        None => None,
        Some(tv) => {
            let t = r.table(tv, "[time]")?;
            r.only(t, &["scale", "label"], "[time]")?;
            let scale = t.get("scale").ok_or_else(|| {
                r.err(
                    tv.span().start,
                    "[time] needs scale = \"expression\" (model time units per second)",
                )
            })?;
            Some(TimeDef {
                scale: r.text(scale, "time.scale")?,
                label: r.opt_string(t, "label", "time")?,
            })
        }
    };

    let hopf = match top.get("stability") {
        None => None,
        Some(sv) => {
            let t = r.table(sv, "[stability]")?;
            r.only(t, &["hopf"], "[stability]")?;
            match t.get("hopf") {
                None => None,
                Some(h) => {
                    let text = r.text(h, "stability.hopf")?;
                    Some(Name {
                        name: text.text,
                        at: text.at,
                    })
                }
            }
        }
    };

    Ok(Definition {
        name,
        title,
        description,
        source,
        derived: r.exprs(top, "derived", "derived quantity")?,
        intermediates: r.exprs(top, "intermediates", "intermediate")?,
        rhs: r.exprs(top, "rhs", "right-hand side entry")?,
        observables: r.exprs(top, "observables", "observable")?,
        equilibrium: r.exprs(top, "equilibrium", "equilibrium guess")?,
        states,
        params,
        forcing,
        divergence,
        events,
        time,
        hopf,
    })
}
