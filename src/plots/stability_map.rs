//! `kind = "stability_map"`: a 2-D plane of two parameters (gains kp, kd, ka, c ...)
//! coloured by the largest real part of the equilibrium eigenvalues (MODEL.md §5), with the
//! Hurwitz boundary D3 = 0 drawn and kd_crit of the scene's parameters marked.

use super::Rendered;
use crate::analysis::stability::{coefficients, hurwitz, kd_crit, max_real_eigenvalue};
use crate::error::Result;
use crate::model::Params;
use crate::output::Table;
use crate::render::{Axis, Colormap, Figure, Layer, Panel, Raster, Rgb, Scale, Series};
use crate::scene::plot::axis::AxisSpec;
use crate::scene::plot::stability_map::Spec;
use crate::scene::Scene;
use rayon::prelude::*;

/// Largest real eigenvalue and the sign of D3 at one point.
fn cell(p: &Params) -> (f64, f64) {
    (max_real_eigenvalue(p), hurwitz(&coefficients(p))[2])
}

/// Computes the map and builds the figure and table.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let (ix, iy) = (spec.x.index(), spec.y.index());
    let (nx, ny) = (spec.x.steps as usize, spec.y.steps as usize);
    let base = &scene.params;
    let at = |i: usize, j: usize| {
        base.with(ix, spec.x.value(i as u32))
            .with(iy, spec.y.value(j as u32))
    };
    let cells: Vec<(f64, f64)> = (0..nx * ny)
        .into_par_iter()
        .map(|k| cell(&at(k % nx, k / nx)))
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
    let raster = Raster {
        x: xr,
        y: yr,
        nx,
        ny,
        values: values.clone(),
        colormap: Colormap::Diverging,
        scale: Scale::Linear { lo: -m, hi: m },
        label: "largest Re $λ$ [1/s]".into(),
    };
    let mut layers = vec![Layer::Raster(raster)];
    layers.extend(boundary(spec, base));
    let mut here = Series::new(
        Some("scene parameters".into()),
        vec![base.values[ix]],
        vec![base.values[iy]],
    );
    here.color = Some(Rgb(0, 0, 0));
    here.size = 7.0;
    layers.push(Layer::Points(here));
    let mut summary = vec![];
    if let Some(k) = kd_crit(base) {
        summary.push(format!("kd_crit = {k:.6} A s/m at the scene's parameters"));
        // kd_crit belongs to the scene's other gains: a marker on the boundary curve there,
        // not a line across the whole plane.
        let at = match (spec.x.param.as_str(), spec.y.param.as_str()) {
            ("kd", _) => Some((k, base.values[iy])),
            (_, "kd") => Some((base.values[ix], k)),
            _ => None,
        };
        if let Some((x, y)) = at {
            let mut s = Series::new(
                Some(format!(
                    "$k_{{d,crit}}$ = {k:.4} A s/m at the scene's gains"
                )),
                vec![x],
                vec![y],
            );
            s.color = Some(Rgb(213, 94, 0));
            s.size = 9.0;
            layers.push(Layer::Points(s));
        }
    }
    summary.push(format!(
        "colour range +-{} 1/s (90th percentile of |max Re|; larger values saturate)",
        crate::number::shortest(m, 1e-3..1e6)
    ));
    let panel = Panel {
        title: None,
        x: Axis::fixed(spec.x.label(), xr.0, xr.1),
        y: Axis::fixed(spec.y.label(), yr.0, yr.1),
        layers,
        legend: true,
    };
    let (xs, ys): (Vec<f64>, Vec<f64>) = (0..nx * ny)
        .map(|k| (spec.x.value((k % nx) as u32), spec.y.value((k / nx) as u32)))
        .unzip();
    let table = Table::default()
        .with(&spec.x.param, crate::model::PARAMS[ix].unit, xs)
        .with(&spec.y.param, crate::model::PARAMS[iy].unit, ys)
        .with("max_re", "1/s", values)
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
        .with("D3", "kg^6/s^6", cells.iter().map(|c| c.1).collect())
        .long_name("Hurwitz determinant D3 (zero at the Hopf boundary)");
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

/// The stability boundary: where one axis is kd, the Hurwitz curve D3 = 0 (kd_crit of the
/// other axis) as a line; otherwise the points between neighbouring cells of a fine grid whose
/// verdicts (sign of max Re) differ — D3 alone is not the boundary where a0 or a4 change sign.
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

fn boundary(spec: &Spec, base: &Params) -> Vec<Layer> {
    let (ix, iy) = (spec.x.index(), spec.y.index());
    let style = |s: &mut Series| {
        s.color = Some(Rgb(20, 20, 20));
        s.size = 2.0;
    };
    let label = Some("$k_{d,crit}$: Hurwitz boundary $D_3 = 0$".to_string());
    let fine = 400u32;
    let sweep = |a: &AxisSpec, i: usize| -> Vec<(f64, Option<f64>)> {
        let fa = AxisSpec {
            steps: fine,
            ..a.clone()
        };
        (0..fine)
            .map(|k| (fa.value(k), kd_crit(&base.with(i, fa.value(k)))))
            .collect()
    };
    if spec.x.param == "kd" || spec.y.param == "kd" {
        let kd_on_x = spec.x.param == "kd";
        let (other, io) = if kd_on_x {
            (&spec.y, iy)
        } else {
            (&spec.x, ix)
        };
        let pts = sweep(other, io);
        let (mut xs, mut ys) = (vec![], vec![]);
        for (v, k) in pts {
            let k = k.unwrap_or(f64::NAN);
            if kd_on_x {
                xs.push(k);
                ys.push(v);
            } else {
                xs.push(v);
                ys.push(k);
            }
        }
        let mut s = Series::new(label, xs, ys);
        style(&mut s);
        return vec![Layer::Line(s)];
    }
    let (nx, ny) = (fine as usize, fine as usize);
    let fx = AxisSpec {
        steps: fine,
        ..spec.x.clone()
    };
    let fy = AxisSpec {
        steps: fine,
        ..spec.y.clone()
    };
    let sign: Vec<bool> = (0..nx * ny)
        .into_par_iter()
        .map(|k| {
            let p = base
                .with(ix, fx.value((k % nx) as u32))
                .with(iy, fy.value((k / nx) as u32));
            max_real_eigenvalue(&p) < 0.0
        })
        .collect();
    let (mut xs, mut ys) = (vec![], vec![]);
    for j in 0..ny {
        for i in 0..nx {
            let s = sign[j * nx + i];
            if i + 1 < nx && sign[j * nx + i + 1] != s {
                xs.push(0.5 * (fx.value(i as u32) + fx.value(i as u32 + 1)));
                ys.push(fy.value(j as u32));
            }
            if j + 1 < ny && sign[(j + 1) * nx + i] != s {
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
