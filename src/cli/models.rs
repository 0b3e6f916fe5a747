//! `maglev-bif models` (the bundled models) and `maglev-bif model show NAME|FILE` (a model's
//! equations, parameters and, on request, its generated WGSL).

use crate::engine::Precision;
use crate::error::Result;
use crate::gpu::shader::float_of;
use crate::model::compile::{G_JACOBIAN, G_RHS};
use crate::model::{self, Model, BUNDLED};
use crate::number::shortest;
use std::fmt::Write;

/// One line per bundled model: name, number of states, forced or autonomous, title.
pub fn list() -> Result<String> {
    let mut out = format!(
        "{:<18} {:>6}  {:<10} {}\n",
        "name", "states", "forcing", "title"
    );
    for (name, _) in BUNDLED {
        let m = model::bundled(name)?;
        let forcing = if m.is_forced() {
            "periodic"
        } else {
            "autonomous"
        };
        let _ = writeln!(
            out,
            "{name:<18} {:>6}  {forcing:<10} {}",
            m.n_states(),
            m.definition().title
        );
    }
    out.push_str(
        "show one with: maglev-bif model show NAME (or a path to your own .toml, docs/models.md)\n",
    );
    Ok(out)
}

fn num(x: f64) -> String {
    shortest(x, 1e-4..1e6)
}

/// The model `name_or_path` as text: title, source, states, parameters, derived quantities,
/// forcing, intermediates, equations, observables, stops, equilibrium guess; with `wgsl`,
/// the generated WGSL in that precision.
pub fn show(name_or_path: &str, wgsl: Option<Precision>) -> Result<String> {
    let m = model::load(name_or_path)?;
    let mut o = String::new();
    describe(&m, &mut o);
    if let Some(p) = wgsl {
        let _ = writeln!(o, "\ngenerated WGSL ({p:?}):\n{}", m.wgsl(float_of(p))?);
    }
    Ok(o)
}

fn describe(m: &Model, o: &mut String) {
    let d = m.definition();
    let _ = writeln!(
        o,
        "model {}: {}\nfile: {}\nsource: {}",
        d.name,
        d.title,
        m.file(),
        d.source
    );
    if !d.description.is_empty() {
        let _ = writeln!(o, "{}", d.description);
    }
    let _ = writeln!(o, "\nstates ({}):", d.states.len());
    for s in &d.states {
        let _ = writeln!(o, "  {:<10} [{}] {}", s.name.name, s.unit, s.doc);
    }
    if !d.params.is_empty() {
        let _ = writeln!(
            o,
            "\nparameters ({}):\n  {:<15} {:>12} {:<8} {:>20}  {:<4} meaning",
            d.params.len(),
            "name",
            "default",
            "unit",
            "allowed range",
            "src"
        );
        for p in &d.params {
            let range = format!("{} ..= {}", num(p.min), num(p.max));
            let tag = p.provenance.map_or("", |t| t.tag());
            let _ = writeln!(
                o,
                "  {:<15} {:>12} {:<8} {:>20}  {:<4} {}",
                p.name.name,
                num(p.default),
                p.unit,
                range,
                tag,
                p.doc
            );
        }
    }
    let exprs = |o: &mut String, title: &str, v: &[model::definition::ExprDef]| {
        if v.is_empty() {
            return;
        }
        let _ = writeln!(o, "\n{title}:");
        for e in v {
            let unit = if e.unit.is_empty() {
                String::new()
            } else {
                format!("  [{}]", e.unit)
            };
            let doc = if e.doc.is_empty() {
                String::new()
            } else {
                format!("  {}", e.doc)
            };
            let _ = writeln!(o, "  {} = {}{unit}{doc}", e.name.name, e.expr.text);
        }
    };
    exprs(
        o,
        "derived quantities (per parameter point, in order)",
        &d.derived,
    );
    if let Some(f) = &d.forcing {
        let offset = f
            .offset
            .as_ref()
            .map_or(String::new(), |x| format!(" + ({})", x.text));
        let _ = writeln!(
            o,
            "\nforcing: {} = ({}) t{offset}, used only as cos({0}) and sin({0})",
            f.phase.name, f.frequency.text
        );
    }
    exprs(
        o,
        "intermediates (per evaluation, in order)",
        &d.intermediates,
    );
    let _ = writeln!(o, "\nequations:");
    for r in &d.rhs {
        let _ = writeln!(o, "  {}' = {}", r.name.name, r.expr.text);
    }
    exprs(o, "observables", &d.observables);
    let bounded: Vec<&str> = d
        .states
        .iter()
        .zip(m.bounded())
        .filter(|(_, &b)| b)
        .map(|(s, _)| s.name.name.as_str())
        .collect();
    let _ = writeln!(
        o,
        "\nstops:\n  diverged: a non-finite state, or |{}| > {}",
        bounded.join("|, |"),
        num(d.divergence.bound)
    );
    for e in &d.events {
        let _ = writeln!(
            o,
            "  {}: {} (the trajectory {})",
            e.status.name, e.when.text, e.says
        );
    }
    exprs(o, "equilibrium guess", &d.equilibrium);
    if let Some(t) = &d.time {
        let _ = writeln!(
            o,
            "\ntime: {} (model time units per second: {})",
            t.label, t.scale.text
        );
    }
    let tape = m.tape();
    let _ = writeln!(
        o,
        "\ncompiled: {} instructions ({} per parameter point, {} right-hand side, {} Jacobian)",
        tape.len(),
        tape.prelude.len(),
        tape.groups[G_RHS].body.len(),
        tape.groups[G_JACOBIAN].body.len()
    );
}
