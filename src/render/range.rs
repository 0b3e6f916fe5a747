//! Axis ranges (fixed, or fitted to the finite data with a margin) and the linear map from
//! data to pixels.

use super::figure::{Axis, Layer, Panel};

/// Fraction of the data span added on each side of a fitted range.
const MARGIN: f64 = 0.04;

/// A linear map taking data value `d0` to pixel `p0` and `d1` to `p1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Data value at `p0`.
    pub d0: f64,
    /// Data value at `p1`.
    pub d1: f64,
    /// Pixel coordinate of `d0`.
    pub p0: f64,
    /// Pixel coordinate of `d1`.
    pub p1: f64,
}

impl Transform {
    /// The pixel coordinate of data value `v`.
    pub fn apply(&self, v: f64) -> f64 {
        self.p0 + (v - self.d0) * (self.p1 - self.p0) / (self.d1 - self.d0)
    }
}

/// Which coordinate of the data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// Horizontal.
    X,
    /// Vertical.
    Y,
}

/// The range shown on `axis` of `panel`: the fixed range if it is finite (a reversed range
/// flips the axis; a zero-width one is widened), else the finite data extent plus a 4 %
/// margin on each side; a raster that holds all the data is fitted exactly. (0, 1) if there
/// is no finite data.
pub fn axis_range(panel: &Panel, dim: Dim) -> (f64, f64) {
    let axis: &Axis = match dim {
        Dim::X => &panel.x,
        Dim::Y => &panel.y,
    };
    if let Some((lo, hi)) = axis.range {
        if lo.is_finite() && hi.is_finite() {
            return if lo == hi { widen(lo) } else { (lo, hi) };
        }
    }
    let mut data = Extent::default();
    let mut raster = Extent::default();
    for layer in &panel.layers {
        match layer {
            Layer::Raster(r) => {
                let (a, b) = if dim == Dim::X { r.x } else { r.y };
                raster.add(a);
                raster.add(b);
            }
            Layer::Line(s) | Layer::Points(s) => {
                for (&x, &y) in s.xs.iter().zip(&s.ys) {
                    if x.is_finite() && y.is_finite() {
                        data.add(if dim == Dim::X { x } else { y });
                    }
                }
            }
            Layer::Band { x0, x1, .. } if dim == Dim::X => {
                data.add(*x0);
                data.add(*x1);
            }
            Layer::VLine { x, .. } if dim == Dim::X => data.add(*x),
            _ => {}
        }
    }
    if let Some((rlo, rhi)) = raster.get() {
        let inside = data.get().is_none_or(|(lo, hi)| lo >= rlo && hi <= rhi);
        if inside {
            return if rlo == rhi { widen(rlo) } else { (rlo, rhi) };
        }
        data.add(rlo);
        data.add(rhi);
    }
    match data.get() {
        None => (0.0, 1.0),
        Some((lo, hi)) if lo == hi => widen(lo),
        Some((lo, hi)) => {
            let m = (hi - lo) * MARGIN;
            (lo - m, hi + m)
        }
    }
}

/// A zero-width range around `v` made visible: +-5 % of |v|, or +-1 around zero.
fn widen(v: f64) -> (f64, f64) {
    let d = if v == 0.0 { 1.0 } else { v.abs() * 0.05 };
    (v - d, v + d)
}

/// Running min and max of the finite values seen.
#[derive(Debug, Clone, Copy, Default)]
struct Extent(Option<(f64, f64)>);

impl Extent {
    fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.0 = Some(match self.0 {
                None => (v, v),
                Some((lo, hi)) => (lo.min(v), hi.max(v)),
            });
        }
    }

    fn get(&self) -> Option<(f64, f64)> {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::super::figure::{Colormap, Raster, Scale, Series};
    use super::*;

    fn panel(layers: Vec<Layer>) -> Panel {
        Panel {
            title: None,
            x: Axis::auto("x"),
            y: Axis::auto("y"),
            layers,
            legend: false,
        }
    }

    /// Oracle: 4 % of the span (10) is 0.4 on each side; NaN and infinite points ignored.
    #[test]
    fn fitted_range_has_margin_and_ignores_non_finite_points() {
        let s = Series::new(
            None,
            vec![0.0, 10.0, f64::NAN, f64::INFINITY],
            vec![1.0, 2.0, 3.0, 4.0],
        );
        let p = panel(vec![Layer::Line(s)]);
        assert_eq!(axis_range(&p, Dim::X), (-0.4, 10.4));
        assert_eq!(axis_range(&p, Dim::Y), (1.0 - 0.04, 2.0 + 0.04));
    }

    /// Oracle: a raster covering the data is shown edge to edge; fixed ranges are kept.
    #[test]
    fn raster_is_fitted_exactly_and_fixed_ranges_win() {
        let r = Raster {
            x: (0.0, 2.0),
            y: (-1.0, 1.0),
            nx: 1,
            ny: 1,
            values: vec![0.0],
            colormap: Colormap::Viridis,
            scale: Scale::Linear { lo: 0.0, hi: 1.0 },
            label: String::new(),
        };
        let mut p = panel(vec![
            Layer::Raster(r),
            Layer::VLine {
                x: 1.0,
                color: super::super::figure::Rgb(0, 0, 0),
                label: None,
            },
        ]);
        assert_eq!(axis_range(&p, Dim::X), (0.0, 2.0));
        p.y = Axis::fixed("y", 5.0, 3.0);
        assert_eq!(axis_range(&p, Dim::Y), (5.0, 3.0));
        p.y = Axis::fixed("y", 2.0, 2.0);
        assert_eq!(axis_range(&p, Dim::Y), (1.9, 2.1));
        assert_eq!(axis_range(&panel(vec![]), Dim::X), (0.0, 1.0));
    }

    /// Oracle: the linear map's definition.
    #[test]
    fn transform_maps_ends_and_inverts() {
        let t = Transform {
            d0: 1.0,
            d1: 3.0,
            p0: 100.0,
            p1: 50.0,
        };
        assert_eq!(t.apply(2.0), 75.0);
    }
}
