//! `kind = "stability_map"`: a plane of two parameters of the model coloured by the largest
//! real part of the eigenvalues at its equilibrium (the generic Newton equilibrium and the
//! exact Jacobian, `analysis::stability`), with the stability boundary drawn and the
//! critical value of the model's Hopf parameter (`[stability] hopf`, maglev: kd) at the
//! scene's parameters marked.

use super::Rendered;
use crate::analysis::hopf::hopf;
use crate::analysis::stability::{linearise, max_real};
use crate::error::Result;
use crate::model::Model;
use crate::output::Table;
use crate::render::{Axis, Colormap, Figure, Layer, Panel, Raster, Rgb, Scale, Series};
use crate::scene::plot::axis::AxisSpec;
use crate::scene::plot::stability_map::Spec;
use crate::scene::Scene;
use rayon::prelude::*;

/// Steps per axis of the fine grids that trace the boundary.
const FINE: u32 = 400;

/// The plane: the model, the scene's parameter values and the two axes' parameter indices.
struct Plane<'a> {
    model: &'a Model,
    base: Vec<f64>,
    x: (&'a AxisSpec, usize),
    y: (&'a AxisSpec, usize),
}

impl Plane<'_> {
    /// The parameter values with axis x at `vx` and axis y at `vy`.
    fn at(&self, vx: f64, vy: f64) -> Vec<f64> {
        let mut v = self.base.clone();
        v[self.x.1] = vx;
        v[self.y.1] = vy;
        v
    }
}

/// Largest real part of the eigenvalues (1/s) and the Hopf determinant Delta_(n-1) of the
/// monic characteristic polynomial (zero where a pair crosses the imaginary axis) at one
/// point; NaN where there is no equilibrium.
fn cell(model: &Model, values: &[f64]) -> (f64, f64) {
    match linearise(model, values) {
        Ok(l) => {
            let d = &l.hurwitz_determinants;
            let hopf = if d.len() >= 2 {
                d[d.len() - 2]
            } else {
                f64::NAN
            };
            (l.max_real, hopf)
        }
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// Computes the map and builds the figure and table.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let model: &Model = &scene.model;
    let plane = Plane {
        model,
        base: scene.values.clone(),
        x: (&spec.x, model.param_index(&spec.x.param)?),
        y: (&spec.y, model.param_index(&spec.y.param)?),
    };
    let (nx, ny) = (spec.x.steps as usize, spec.y.steps as usize);
    let cells: Vec<(f64, f64)> = (0..nx * ny)
        .into_par_iter()
        .map(|k| {
            let v = plane.at(spec.x.value((k % nx) as u32), spec.y.value((k / nx) as u32));
            cell(model, &v)
        })
        .collect();
    let values: Vec<f64> = cells.iter().map(|c| c.0).collect();
    let m = robust_range(&values);
    let half = |a: &AxisSpec, n: usize| {
        let d = if n > 1 {
            (a.range[1] - a.range[0]) / (n - 1) as f64
        } else {
            1.0
        };
        (a.range[0] - 0.5 * d, a.range[1] + 0.5 * d)
    };
    let (xr, yr) = (half(&spec.x, nx), half(&spec.y, ny));
    let timed = model.definition().time.is_some();
    let rate = if timed { "1/s" } else { "1/t" };
    let raster = Raster {
        x: xr,
        y: yr,
        nx,
        ny,
        values: values.clone(),
        colormap: Colormap::Diverging,
        scale: Scale::Linear { lo: -m, hi: m },
        label: format!("largest Re $λ$ [{rate}]"),
    };
    let mut layers = vec![Layer::Raster(raster)];
    layers.extend(boundary(&plane));
    let (bx, by) = (plane.base[plane.x.1], plane.base[plane.y.1]);
    let mut here = Series::new(Some("scene parameters".into()), vec![bx], vec![by]);
    here.color = Some(Rgb(0, 0, 0));
    here.size = 7.0;
    layers.push(Layer::Points(here));
    let mut summary = vec![];
    let crit = model
        .hopf_param()
        .and_then(|name| Some((name, model.param_index(name).ok()?)))
        .and_then(|(name, i)| Some((name, i, hopf(model, &plane.base, i).ok()??.value)));
    if let Some((name, i, k)) = crit {
        let unit = &model.params()[i].unit;
        summary.push(format!(
            "{name}_crit = {k:.6} {unit} at the scene's parameters"
        ));
        // The critical value belongs to the scene's other parameters: a marker on the
        // boundary curve there, not a line across the whole plane.
        let at = match (i == plane.x.1, i == plane.y.1) {
            (true, _) => Some((k, by)),
            (_, true) => Some((bx, k)),
            _ => None,
        };
        if let Some((x, y)) = at {
            let sym = symbol_crit(name);
            let label = format!("{sym} = {k:.4} {unit} at the scene's parameters");
            let mut s = Series::new(Some(label), vec![x], vec![y]);
            s.color = Some(Rgb(213, 94, 0));
            s.size = 9.0;
            layers.push(Layer::Points(s));
        }
    }
    summary.push(format!(
        "colour range +-{} {rate} (90th percentile of |max Re|; larger values saturate)",
        crate::number::shortest(m, 1e-3..1e6)
    ));
    let panel = Panel {
        title: None,
        x: Axis::fixed(spec.x.label(model), xr.0, xr.1),
        y: Axis::fixed(spec.y.label(model), yr.0, yr.1),
        layers,
        legend: true,
    };
    let (xs, ys): (Vec<f64>, Vec<f64>) = (0..nx * ny)
        .map(|k| (spec.x.value((k % nx) as u32), spec.y.value((k / nx) as u32)))
        .unzip();
    let n = model.n_states();
    let unit = |i: usize| model.params()[i].unit.as_str();
    let table = Table::default()
        .with(&spec.x.param, unit(plane.x.1), xs)
        .with(&spec.y.param, unit(plane.y.1), ys)
        .with("max_re", rate, values)
        .long_name("largest real part of the eigenvalues of the equilibrium")
        .with(
            "stable",
            "-",
            cells
                .iter()
                .map(|c| match c.0 {
                    v if v < 0.0 => 1.0,
                    v if v >= 0.0 => 0.0,
                    _ => f64::NAN,
                })
                .collect(),
        )
        .long_name("1 where the equilibrium is asymptotically stable, else 0")
        .with(
            &format!("D{}", n.max(2) - 1),
            &format!("{rate}^{}", n * (n - 1) / 2),
            cells.iter().map(|c| c.1).collect(),
        )
        .long_name(
            "Hurwitz determinant Delta_(n-1) of the monic characteristic polynomial (zero at \
             a Hopf boundary)",
        );
    let figure = Figure {
        title: scene.title.clone(),
        panels: vec![panel],
        columns: 1,
    };
    let data = crate::output::Dataset::from_grid(&table, nx, ny);
    let mut out = Rendered::new(figure, table);
    out.data = Some(data);
    out.summary = summary;
    Ok(out)
}

/// "$k_{d,crit}$" for kd, "$NAME_{crit}$" otherwise (figure text).
fn symbol_crit(name: &str) -> String {
    let mut c = name.chars();
    match (c.next(), c.as_str()) {
        (Some(first), rest) if rest.len() == 1 => format!("${first}_{{{rest},crit}}$"),
        _ => format!("${name}_{{crit}}$"),
    }
}

/// The stability boundary: where one axis is the model's Hopf parameter, its critical value
/// along the other axis (the generic Hopf finder) as a line; otherwise the points between
/// neighbouring cells of a fine grid whose verdicts (sign of max Re) differ (a Hopf
/// determinant alone is not the boundary where a coefficient of the polynomial changes
/// sign).
fn boundary(plane: &Plane) -> Vec<Layer> {
    let model = plane.model;
    let fine = |a: &AxisSpec| AxisSpec {
        steps: FINE,
        ..a.clone()
    };
    let style = |s: &mut Series| {
        s.color = Some(Rgb(20, 20, 20));
        s.size = 2.0;
    };
    let hopf_at = model.hopf_param().and_then(|n| model.param_index(n).ok());
    if let Some(i) = hopf_at.filter(|&i| i == plane.x.1 || i == plane.y.1) {
        let on_x = i == plane.x.1;
        let other = fine(if on_x { plane.y.0 } else { plane.x.0 });
        let pts: Vec<(f64, f64)> = (0..FINE)
            .into_par_iter()
            .map(|k| {
                let o = other.value(k);
                let v = match on_x {
                    true => plane.at(plane.base[i], o),
                    false => plane.at(o, plane.base[i]),
                };
                let crit = hopf(model, &v, i)
                    .ok()
                    .flatten()
                    .map_or(f64::NAN, |h| h.value);
                if on_x {
                    (crit, o)
                } else {
                    (o, crit)
                }
            })
            .collect();
        let (xs, ys) = pts.into_iter().unzip();
        let name = &model.params()[i].name.name;
        let label = format!("{}: Hopf boundary", symbol_crit(name));
        let mut s = Series::new(Some(label), xs, ys);
        style(&mut s);
        return vec![Layer::Line(s)];
    }
    let (fx, fy) = (fine(plane.x.0), fine(plane.y.0));
    let n = FINE as usize;
    let sign: Vec<bool> = (0..n * n)
        .into_par_iter()
        .map(|k| {
            let v = plane.at(fx.value((k % n) as u32), fy.value((k / n) as u32));
            max_real(model, &v) < 0.0
        })
        .collect();
    let (mut xs, mut ys) = (vec![], vec![]);
    for j in 0..n {
        for i in 0..n {
            let s = sign[j * n + i];
            if i + 1 < n && sign[j * n + i + 1] != s {
                xs.push(0.5 * (fx.value(i as u32) + fx.value(i as u32 + 1)));
                ys.push(fy.value(j as u32));
            }
            if j + 1 < n && sign[(j + 1) * n + i] != s {
                xs.push(fx.value(i as u32));
                ys.push(0.5 * (fy.value(j as u32) + fy.value(j as u32 + 1)));
            }
        }
    }
    let mut s = Series::new(
        Some("stability boundary (largest Re $λ$ = 0)".into()),
        xs,
        ys,
    );
    style(&mut s);
    s.size = 1.5;
    vec![Layer::Points(s)]
}

/// Half-width of the symmetric colour range: the 90th percentile of |value| over the finite
/// cells, so that a far-away strip of large values does not wash out the rest (values
/// beyond saturate); 1 if there are none.
fn robust_range(values: &[f64]) -> f64 {
    let mut mags: Vec<f64> = values
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| v.abs())
        .collect();
    mags.sort_by(f64::total_cmp);
    let q = match mags.len() {
        0 => 1.0,
        n => mags[(n * 9 / 10).min(n - 1)],
    };
    if q > 0.0 {
        q
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the 90th percentile worked out by hand: of |v| = 0.1 .. 1.0 (ten cells) and a
    /// strip of one huge value, the sorted tenth of eleven magnitudes is 1.0, not the strip's
    /// 1e3; NaN cells are ignored, and all-zero or empty input gives 1.
    #[test]
    fn colour_range_ignores_a_far_away_strip() {
        let mut v: Vec<f64> = (1..=10)
            .map(|i| i as f64 * if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        v.push(1e3);
        v.push(f64::NAN);
        assert_eq!(robust_range(&v), 1.0);
        assert_eq!(robust_range(&[0.0, 0.0]), 1.0);
        assert_eq!(robust_range(&[]), 1.0);
    }
}
