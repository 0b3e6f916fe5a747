//! The figure of a bifurcation diagram: the log-density raster (or the two directions of a
//! continuation as points) and the bands of diverged columns.

use crate::engine::Ran;
use crate::model::definition::ExprDef;
use crate::render::{Axis, Colormap, Figure, Layer, Panel, Raster, Rgb, Scale, Series};
use crate::scene::plot::bifurcation::{InitialStates, NamedStart, Spec};
use crate::scene::Scene;
use crate::sweep::{OrbitResult, Status};

/// Maximal runs of consecutive columns for which `hit(column)` holds, as (first, last).
fn runs(columns: u32, hit: impl Fn(u32) -> bool) -> Vec<(u32, u32)> {
    let mut out: Vec<(u32, u32)> = Vec::new();
    for c in (0..columns).filter(|&c| hit(c)) {
        match out.last_mut() {
            Some((_, last)) if *last + 1 == c => *last = c,
            _ => out.push((c, c)),
        }
    }
    out
}

pub(super) fn stopped(r: &OrbitResult, c: u32) -> usize {
    (0..r.ics)
        .filter(|&k| r.status[r.instance(c, k)] != Status::Ok)
        .count()
}

/// The figure of `spec` of `scene` with the y observable `y`.
pub(super) fn figure(
    scene: &Scene,
    spec: &Spec,
    y: &ExprDef,
    r: &OrbitResult,
    ran: &Ran,
) -> Figure {
    let (x0, x1) = spec.edges();
    let dx = (x1 - x0) / spec.x.steps as f64;
    let (y0, y1) = r.y_range;
    let mut layers = Vec::new();
    match &r.by_direction {
        None => {
            let top = r.histogram.iter().copied().max().unwrap_or(0).max(2) as f64;
            layers.push(Layer::Raster(Raster {
                x: (x0, x1),
                y: (y0, y1),
                nx: spec.x.steps as usize,
                ny: spec.bins as usize,
                values: r.histogram.iter().map(|&c| c as f64).collect(),
                colormap: Colormap::Greys,
                scale: Scale::Log { lo: 1.0, hi: top },
                label: "stroboscopic samples per bin [count]".into(),
            }));
        }
        Some(dirs) => {
            let dy = (y1 - y0) / spec.bins as f64;
            for (k, (h, label, color)) in [
                (&dirs[0], "upward sweep", Rgb(0, 114, 178)),
                (&dirs[1], "downward sweep", Rgb(213, 94, 0)),
            ]
            .into_iter()
            .enumerate()
            {
                let cells: Vec<(f64, f64)> = (0..h.len())
                    .filter(|&i| h[i] > 0)
                    .map(|i| {
                        let (row, col) = (i / spec.x.steps as usize, i % spec.x.steps as usize);
                        // The downward points sit a third of a column to the right.
                        let shift = if k == 0 { 0.35 } else { 0.65 };
                        (x0 + (col as f64 + shift) * dx, y0 + (row as f64 + 0.5) * dy)
                    })
                    .collect();
                let mut s = Series::new(
                    Some(label.into()),
                    cells.iter().map(|p| p.0).collect(),
                    cells.iter().map(|p| p.1).collect(),
                );
                s.color = Some(color);
                s.size = 2.0;
                layers.push(Layer::Points(s));
            }
        }
    }
    let all = runs(spec.x.steps, |c| stopped(r, c) == r.ics);
    let some = runs(spec.x.steps, |c| (1..r.ics).contains(&stopped(r, c)));
    for (set, label, color) in [
        (
            all,
            "diverged or rail contact (all initial states)",
            Rgb(213, 94, 0),
        ),
        (some, "some initial states diverged", Rgb(86, 180, 233)),
    ] {
        for (a, b) in set {
            layers.push(Layer::Band {
                x0: x0 + a as f64 * dx,
                x1: x0 + (b + 1) as f64 * dx,
                color,
                label: Some(label.into()),
            });
        }
    }
    let legend = layers.iter().any(|l| !matches!(l, Layer::Raster(_)));
    let start = match &spec.x0 {
        InitialStates::Named(NamedStart::Rest) => "from rest".to_string(),
        InitialStates::Named(NamedStart::Continue) => "continuation up and down".to_string(),
        _ => format!("{} initial states per column", r.ics),
    };
    Figure {
        title: scene.title.clone(),
        panels: vec![Panel {
            title: Some(format!(
                "{} model, {start}, {} + {} periods, T/{}, {}",
                scene.model.name(),
                spec.transient_periods,
                spec.samples,
                spec.steps_per_period,
                ran.short()
            )),
            x: Axis::fixed(spec.x.label(), x0, x1),
            y: Axis::fixed(format!("{} [{}]", y.doc, y.unit), y0, y1),
            layers,
            legend,
        }],
        columns: 1,
    }
}
