//! The per-column table of a bifurcation diagram and the `--points` dump.

use crate::analysis::orbit::{model_periods, sample_period, trig_table};
use crate::engine::{Engine, Ran};
use crate::error::{Error, Result};
use crate::model::definition::ExprDef;
use crate::output::{Dataset, Table, Values, Variable};
use crate::plots::RunContext;
use crate::scene::plot::bifurcation::{Spec, MAX_POINTS};
use crate::sweep::{OrbitMeasure, OrbitResult, Sweep, X0};
use rayon::prelude::*;

pub(super) fn table(spec: &Spec, sweep: &Sweep, y: &ExprDef, r: &OrbitResult, ran: &Ran) -> Table {
    let s: Vec<_> = (0..spec.x.steps)
        .map(|c| r.column_summary(&sweep.x, c))
        .collect();
    let unit = y.unit.as_str();
    let num = |f: &dyn Fn(&crate::sweep::ColumnSummary) -> f64| s.iter().map(f).collect();
    let mut t = Table::default()
        .with(
            &spec.x.param,
            &sweep.model.params()[sweep.x.param].unit,
            num(&|c| c.value),
        )
        .with(
            "distinct",
            "-",
            num(&|c| {
                if c.ok > 0 {
                    c.distinct as f64
                } else {
                    f64::NAN
                }
            }),
        )
        .long_name("distinct stroboscopic points in the tail (apparent period)")
        .with("min", unit, num(&|c| c.min.unwrap_or(f64::NAN)))
        .long_name("smallest sample of the column")
        .with("max", unit, num(&|c| c.max.unwrap_or(f64::NAN)))
        .long_name("largest sample of the column")
        .with("ok", "-", num(&|c| c.ok as f64))
        .long_name("instances bounded to the end")
        .with("diverged", "-", num(&|c| c.diverged as f64))
        .long_name("instances that diverged");
    // One column per event of the model, named by its status name (maglev full: contact).
    for (k, e) in sweep.model.events().iter().enumerate() {
        let n = num(&|c| c.events.get(k).copied().unwrap_or(0) as f64);
        t = t
            .with(&e.status.name, "-", n)
            .long_name(&format!("instances that {}", e.says));
    }
    t = t
        .with("outside", "-", num(&|c| c.out_of_range as f64))
        .long_name("samples outside the y range (not binned)");
    if r.by_direction.is_some() {
        for (k, name) in [(0, "period_up"), (1, "period_down")] {
            let p = (0..spec.x.steps)
                .map(|c| {
                    r.apparent_period(r.instance(c, k))
                        .map_or(f64::NAN, |p| p as f64)
                })
                .collect();
            t = t
                .with(name, "periods", p)
                .long_name(&format!("apparent period of the {} sweep", &name[7..]));
        }
    }
    t.notes = vec![
        format!(
            "one row per column of {} = {}; {} initial states per column",
            spec.x.param, y.name.name, r.ics
        ),
        format!(
            "distinct: stroboscopic points in the last {} samples of the column's bounded \
             instances, merged closer than 1e-4 of the y range (the apparent period for a \
             single attractor); empty when every instance stopped",
            spec.tail()
        ),
        "min, max: over all samples of the column; outside: samples beyond the y range (not \
         drawn)"
            .into(),
        format!("engine: {}", ran.engine),
    ];
    if r.by_direction.is_some() {
        t.notes.push(
            "period_up, period_down: apparent period of the upward / downward sweep (empty: \
             stopped, or more than half the tail distinct)"
                .into(),
        );
    }
    t
}

/// The diagram's dataset: the per-column table over the swept parameter plus the histogram
/// `count` (`count_up`, `count_down` for continuation) over (observable bin centre, swept
/// parameter), row 0 = lowest y.
pub(super) fn dataset(spec: &Spec, y_def: &ExprDef, table: &Table, r: &OrbitResult) -> Dataset {
    let mut ds = Dataset::from_table(table);
    let (bins, cols) = (spec.bins as usize, spec.x.steps as usize);
    let (lo, hi) = r.y_range;
    let width = (hi - lo) / bins as f64;
    let centres = (0..bins).map(|k| lo + (k as f64 + 0.5) * width).collect();
    let y = y_def.name.name.as_str();
    let x = ds.variables[0].dims[0].clone();
    let mut coord = Variable::new(
        y,
        &[y],
        &[bins],
        Values::F64(centres),
        &y_def.unit,
        &format!("{} (histogram bin centre)", y_def.doc),
    );
    coord.attrs.insert("bin_width".into(), width.into());
    coord
        .attrs
        .insert("range".into(), serde_json::json!([lo, hi]));
    ds.variables.push(coord);
    let mut counts = vec![("count", "all", &r.histogram)];
    if let Some([up, down]) = &r.by_direction {
        counts.push(("count_up", "the upward sweep's", up));
        counts.push(("count_down", "the downward sweep's", down));
    }
    for (name, whose, h) in counts {
        ds.variables.push(Variable::new(
            name,
            &[y, &x],
            &[bins, cols],
            Values::U32(h.clone()),
            "-",
            &format!("stroboscopic samples per bin of {whose} instances"),
        ));
    }
    ds
}

pub(super) fn check_points(sweep: &Sweep, m: &OrbitMeasure) -> Result<()> {
    if sweep.x0 == X0::Continue {
        return Err(Error::invalid(
            "--points",
            "not available for x0 = \"continue\"; use rest, a list or a grid",
        ));
    }
    let rows = sweep.instances() as u64 * m.strobe.samples as u64;
    if rows > MAX_POINTS {
        return Err(Error::invalid(
            "--points",
            format!(
                "the sweep has {rows} stroboscopic points, more than {MAX_POINTS}; reduce \
                 plot.x.steps, the initial states or plot.samples"
            ),
        ));
    }
    Ok(())
}

/// Every stroboscopic state of every instance on the CPU in f64: the samples
/// `sweep::cpu::run_orbits` takes (the same `model_periods` on the model), recomputed; per
/// instance, oldest first, `n_states` values per sample.
pub(super) fn cpu_points(
    sweep: &Sweep,
    m: &OrbitMeasure,
    ctx: &RunContext,
) -> Result<Vec<Vec<f64>>> {
    let ics = sweep.states();
    let model = &*sweep.model;
    let s = &m.strobe;
    let table = trig_table(s.steps_per_period, model.is_forced());
    let columns: Vec<(Vec<f64>, f64)> = (0..sweep.x.steps)
        .map(|c| {
            let values = sweep.values(c);
            let period = sample_period(&model.evaluator(&values), sweep.sample_interval)?;
            Ok((values, period / s.steps_per_period as f64))
        })
        .collect::<Result<_>>()?;
    let states: Vec<Vec<f64>> = (0..sweep.instances())
        .into_par_iter()
        .map(|i| {
            if ctx.cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return Vec::new();
            }
            let (values, h) = &columns[i / ics.len()];
            let mut ev = model.evaluator(values);
            let mut out = Vec::with_capacity(s.samples as usize * model.n_states());
            let periods = (0, s.transient_periods, s.samples);
            let x0 = &ics[i % ics.len()];
            model_periods(&mut ev, x0, *h, &table, periods, |_, _, x| {
                out.extend_from_slice(x)
            });
            out
        })
        .collect();
    if ctx.cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Error::Interrupted);
    }
    Ok(states)
}

/// The `--points` table: every recorded stroboscopic state (`states` per instance, oldest
/// first, `n_states` values each) with its column value, initial state and sample number;
/// the notes name the backend that computed them.
pub(super) fn points(sweep: &Sweep, states: &[Vec<f64>], engine: &Engine) -> Table {
    let ics = sweep.ics();
    let model = &*sweep.model;
    let n = model.n_states();
    let rows: Vec<(f64, f64, f64, &[f64])> = states
        .iter()
        .enumerate()
        .flat_map(|(i, samples)| {
            let (x, ic) = (sweep.x.value((i / ics) as u32), (i % ics) as f64);
            samples
                .chunks_exact(n)
                .enumerate()
                .map(move |(k, s)| (x, ic, k as f64, s))
        })
        .collect();
    let param = &model.params()[sweep.x.param];
    let mut t = Table::default()
        .with(
            &param.name.name,
            &param.unit,
            rows.iter().map(|r| r.0).collect(),
        )
        .with("ic", "-", rows.iter().map(|r| r.1).collect())
        .with("n", "-", rows.iter().map(|r| r.2).collect());
    for (j, st) in model.states().iter().enumerate() {
        t = t.with(
            &st.name.name,
            &st.unit,
            rows.iter().map(|r| r.3[j]).collect(),
        );
    }
    t.notes = vec![
        "stroboscopic states, sample n after the transient, of every instance (a stopped one \
         up to its stop); those of completed instances within the y range are exactly the \
         samples the histogram counts"
            .into(),
        format!("computed by: {}", engine.describe()),
    ];
    t
}
