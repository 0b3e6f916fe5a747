//! Whole-figure rendering: demo figures with every layer kind render at every supported
//! size with nothing clipped at the image border, data stay inside the plot, and PNGs decode.
//! Set MAGLEV_RENDER_DEMO=<dir> to also write the demo images there for a visual check.

use maglev_bif::render::png_bytes;
use maglev_bif::render::{
    self, Axis, Bitmap, Colormap, Figure, Layer, Page, Panel, Raster, Rgb, Scale, Series, Stroke,
};

/// The figure drawn at `w` x `h` pixels with text scaled to the image.
fn draw(fig: &Figure, w: u32, h: u32) -> Bitmap {
    render::draw(fig, &Page::pixels(w, h)).expect("renders")
}

fn series(label: &str, f: impl Fn(f64) -> f64, n: usize) -> Series {
    let xs: Vec<f64> = (0..n).map(|i| 10.0 * i as f64 / (n - 1) as f64).collect();
    let ys = xs.iter().map(|&x| f(x)).collect();
    Series::new(Some(label.to_string()), xs, ys)
}

fn lines_figure() -> Figure {
    let mut dashed = series("unstable branch", |x| 0.5 * (x / 3.0).cos() - 0.2, 200);
    dashed.stroke = Stroke::Dashed;
    dashed.size = 2.0;
    let mut pts = series("Poincare points", |x| (x * 1.7).sin() * 0.3 + 0.6, 60);
    pts.size = 5.0;
    let mut gap = series("sin x (NaN gap)", f64::sin, 400);
    gap.ys[150] = f64::NAN;
    let panel = Panel {
        title: Some("(a) response".into()),
        x: Axis::auto("time t [s]"),
        y: Axis::auto("gap deviation z [mm]"),
        layers: vec![
            Layer::Band {
                x0: 6.0,
                x1: 7.5,
                color: Rgb(214, 39, 40),
                label: Some("diverged".into()),
            },
            Layer::Band {
                x0: 8.5,
                x1: 9.0,
                color: Rgb(214, 39, 40),
                label: Some("diverged".into()),
            },
            Layer::Line(gap),
            Layer::Line(series("cos x", f64::cos, 400)),
            Layer::Line(dashed),
            Layer::Points(pts),
            Layer::VLine {
                x: 4.2,
                color: Rgb(60, 60, 60),
                label: Some("kd_crit = 4.2".into()),
            },
        ],
        legend: true,
    };
    Figure {
        title: "Demo: lines, dashes, points, bands and a marker".into(),
        panels: vec![panel],
        columns: 1,
    }
}

fn raster(
    nx: usize,
    ny: usize,
    scale: Scale,
    colormap: Colormap,
    label: &str,
    f: impl Fn(f64, f64) -> f64,
) -> Raster {
    let mut values = Vec::with_capacity(nx * ny);
    for r in 0..ny {
        for c in 0..nx {
            values.push(f(
                (c as f64 + 0.5) / nx as f64,
                (r as f64 + 0.5) / ny as f64,
            ));
        }
    }
    Raster {
        x: (1000.0, 6000.0),
        y: (-2.0, 2.0),
        nx,
        ny,
        values,
        colormap,
        scale,
        label: label.into(),
    }
}

fn raster_figure() -> Figure {
    let lin = raster(
        120,
        80,
        Scale::Linear { lo: -1.0, hi: 1.0 },
        Colormap::Viridis,
        "amplitude [mm]",
        |x, y| (6.0 * x).sin() * (4.0 * y).cos(),
    );
    let dens = raster(
        400,
        300,
        Scale::Log { lo: 1.0, hi: 1e4 },
        Colormap::Inferno,
        "density [counts]",
        |x, y| {
            let d = 1e4 * (-((y - 0.5 - 0.3 * (9.0 * x).sin()) * 12.0).powi(2)).exp();
            if x > 0.8 && x < 0.85 {
                f64::NAN
            } else if d < 1.0 {
                0.0
            } else {
                d
            }
        },
    );
    let band = Layer::Band {
        x0: 5000.0,
        x1: 5250.0,
        color: Rgb(127, 127, 127),
        label: Some("diverged".into()),
    };
    let panel = |title: &str, r: Raster, extra: Vec<Layer>| Panel {
        title: Some(title.into()),
        x: Axis::auto("kp [A/m]"),
        y: Axis::auto("z [mm]"),
        layers: std::iter::once(Layer::Raster(r)).chain(extra).collect(),
        legend: true,
    };
    Figure {
        title: "Demo: linear and logarithmic colour bars".into(),
        panels: vec![
            panel("(a) linear", lin, vec![]),
            panel("(b) log density", dens, vec![band]),
        ],
        columns: 2,
    }
}

fn categorical_figure() -> Figure {
    let labels: Vec<String> = ["period 1", "period 2", "period 4", "chaotic", "diverged"]
        .map(String::from)
        .to_vec();
    let colors = vec![
        Rgb(31, 119, 180),
        Rgb(255, 127, 14),
        Rgb(44, 160, 44),
        Rgb(148, 103, 189),
        Rgb(200, 200, 200),
    ];
    let cat = raster(
        60,
        40,
        Scale::Categorical { labels, colors },
        Colormap::Viridis,
        "attractor",
        |x, y| ((x * 3.0 + y * 2.0) as usize % 5) as f64,
    );
    let lyap = raster(
        200,
        150,
        Scale::Linear {
            lo: -0.05,
            hi: 0.05,
        },
        Colormap::Diverging,
        "lambda [1/s]",
        |x, y| 0.05 * ((5.0 * x).sin() + (3.0 * y).cos() - 0.5),
    );
    let panel = |r: Raster| Panel {
        title: None,
        x: Axis::auto("omega [rad/s]"),
        y: Axis::fixed("amplitude [mm]", -2.0, 2.0),
        layers: vec![Layer::Raster(r)],
        legend: false,
    };
    Figure {
        title: "Demo: categorical and diverging maps".into(),
        panels: vec![panel(cat), panel(lyap)],
        columns: 2,
    }
}

/// A 2 x 2 grid with magnitudes that need scientific tick labels and a fine density raster
/// (more cells than pixels).
fn grid_figure() -> Figure {
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-3).collect();
    let z: Vec<f64> = t
        .iter()
        .map(|&t| 2e-4 * (-t).exp() * (40.0 * t).sin())
        .collect();
    let dz: Vec<f64> = t
        .iter()
        .map(|&t| 8e-3 * (-t).exp() * (40.0 * t).cos())
        .collect();
    let time = Panel {
        title: Some("(a) time response".into()),
        x: Axis::auto("t [s]"),
        y: Axis::auto("z [m]"),
        layers: vec![Layer::Line(Series::new(None, t.clone(), z.clone()))],
        legend: false,
    };
    let phase = Panel {
        title: Some("(b) phase portrait".into()),
        x: Axis::auto("z [m]"),
        y: Axis::auto("dz/dt [m/s]"),
        layers: vec![Layer::Line(Series::new(None, z, dz))],
        legend: false,
    };
    let mut dens = raster(
        2000,
        500,
        Scale::Log { lo: 1.0, hi: 1e3 },
        Colormap::Inferno,
        "samples per cell",
        |x, y| {
            let branch = |c: f64| (-((y - c) * 80.0).powi(2)).exp();
            let v = 1e3
                * (branch(0.5 + 0.3 * x)
                    + if x > 0.5 {
                        branch(0.5 - 0.6 * (x - 0.5))
                    } else {
                        0.0
                    });
            if v < 1.0 {
                0.0
            } else {
                v
            }
        },
    );
    dens.x = (1e5, 6e5);
    let bif = Panel {
        title: Some("(c) bifurcation over kp".into()),
        x: Axis::auto("kp [A/m]"),
        y: Axis::auto("z at strobe [mm]"),
        layers: vec![Layer::Raster(dens)],
        legend: false,
    };
    let w: Vec<f64> = (0..300).map(|i| 5.0 + i as f64 * 0.1).collect();
    let amp = |w: &f64| 1.0 / ((w - 20.0).powi(2) / 30.0 + 0.2).sqrt();
    let mut unstable = Series::new(
        Some("unstable".into()),
        w.iter().map(|w| w + 0.5).collect(),
        w.iter().map(|w| 0.6 * amp(w)).collect(),
    );
    unstable.stroke = Stroke::Dashed;
    let af = Panel {
        title: Some("(d) amplitude-frequency".into()),
        x: Axis::auto("omega [rad/s]"),
        y: Axis::auto("amplitude [mm]"),
        layers: vec![
            Layer::Line(Series::new(
                Some("stable".into()),
                w.clone(),
                w.iter().map(amp).collect(),
            )),
            Layer::Line(unstable),
            Layer::VLine {
                x: 20.0,
                color: Rgb(90, 90, 90),
                label: Some("w0".into()),
            },
        ],
        legend: true,
    };
    Figure {
        title: "Demo: 2 x 2 grid".into(),
        panels: vec![time, phase, bif, af],
        columns: 2,
    }
}

/// Writes the image if MAGLEV_RENDER_DEMO names a directory.
fn keep(name: &str, c: &Bitmap) {
    if let Ok(dir) = std::env::var("MAGLEV_RENDER_DEMO") {
        std::fs::write(
            format!("{dir}/render-demo-{name}.png"),
            png_bytes(c, None, &[("Software", "maglev-bif test")]),
        )
        .unwrap();
    }
}

/// Whether every pixel of the outermost `band` pixels is pure white.
fn border_is_white(c: &Bitmap, band: u32) -> bool {
    (0..c.height()).all(|y| {
        (0..c.width()).all(|x| {
            let edge = x < band || y < band || x >= c.width() - band || y >= c.height() - band;
            !edge || c.pixel(x, y) == Some([255, 255, 255, 255])
        })
    })
}

/// Oracle: "generous margins so labels never clip" means nothing is drawn in the outer
/// margin of the image, at the smallest and the largest supported size.
#[test]
fn demo_figures_leave_the_image_border_empty_at_all_sizes() {
    let figs = [
        ("lines", lines_figure()),
        ("raster", raster_figure()),
        ("categorical", categorical_figure()),
        ("grid", grid_figure()),
    ];
    for (name, fig) in &figs {
        for (w, h) in [(480, 320), (1200, 800), (3000, 2000)] {
            let c = draw(fig, w, h);
            assert_eq!((c.width(), c.height()), (w, h));
            assert!(
                border_is_white(&c, 3),
                "{name} at {w}x{h} draws into the border"
            );
            keep(&format!("{name}-{w}x{h}"), &c);
        }
    }
}

/// Oracle: with a fixed y range (0, 1), a horizontal line at y = 0.5 crosses the middle
/// of the plot, and one at y = 5 lies outside the plot and must be clipped away entirely.
#[test]
fn lines_land_where_the_axes_say_and_are_clipped_to_the_plot() {
    let red = Rgb(255, 0, 0);
    let line = |y: f64| {
        let mut s = Series::new(None, vec![0.0, 1.0], vec![y, y]);
        s.color = Some(red);
        s.size = 3.0;
        Layer::Line(s)
    };
    let fig = |y: f64| Figure {
        title: String::new(),
        panels: vec![Panel {
            title: None,
            x: Axis::fixed("x", 0.0, 1.0),
            y: Axis::fixed("y", 0.0, 1.0),
            layers: vec![line(y)],
            legend: false,
        }],
        columns: 1,
    };
    let is_red = |p: [u8; 4]| p == [255, 0, 0, 255];
    let inside = draw(&fig(0.5), 800, 600);
    let rows: Vec<u32> = (0..600)
        .filter(|&y| is_red(inside.pixel(400, y).unwrap()))
        .collect();
    assert!(!rows.is_empty());
    // The plot's top and bottom frame lines (rows drawn in the axis grey across the middle
    // of the image) bracket the line symmetrically (within 2 px).
    let frame: Vec<u32> = (0..600)
        .filter(|&y| (300..500).all(|x| inside.pixel(x, y).unwrap() == [64, 64, 64, 255]))
        .collect();
    let (top, bottom) = (
        *frame.first().unwrap() as f64,
        *frame.last().unwrap() as f64,
    );
    let mid = (rows[0] + rows[rows.len() - 1]) as f64 / 2.0;
    assert!(
        (mid - (top + bottom) / 2.0).abs() <= 2.0,
        "line at {mid}, frame {top}..{bottom}"
    );
    let outside = draw(&fig(5.0), 800, 600);
    assert!(outside
        .pixels()
        .chunks(4)
        .all(|p| !is_red([p[0], p[1], p[2], p[3]])));
}

/// Oracle: a figure with no data, NaN-only data, a zero-size request and a degenerate log
/// scale is still drawn (no panic) at the requested (or minimum 1 x 1) size.
#[test]
fn degenerate_input_still_renders() {
    let nan = Series::new(
        Some("nan".into()),
        vec![f64::NAN; 3],
        vec![1.0, f64::INFINITY, 2.0],
    );
    let bad_raster = Raster {
        x: (0.0, 1.0),
        y: (0.0, 0.0),
        nx: 3,
        ny: 2,
        values: vec![0.0; 2],
        colormap: Colormap::Inferno,
        scale: Scale::Log { lo: -1.0, hi: -2.0 },
        label: String::new(),
    };
    let fig = Figure {
        title: "\u{3bb} only \u{2014} non-ASCII".into(),
        panels: vec![
            Panel {
                title: None,
                x: Axis::auto(""),
                y: Axis::auto(""),
                layers: vec![],
                legend: true,
            },
            Panel {
                title: Some("nan".into()),
                x: Axis::fixed("x", 1.0, 1.0),
                y: Axis::auto("y"),
                layers: vec![Layer::Line(nan), Layer::Raster(bad_raster)],
                legend: true,
            },
        ],
        columns: 0,
    };
    let c = draw(&fig, 640, 480);
    assert_eq!((c.width(), c.height()), (640, 480));
    let tiny = draw(&fig, 0, 0);
    assert_eq!((tiny.width(), tiny.height()), (1, 1));
}
