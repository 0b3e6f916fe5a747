//! The figure formats: SVG that usvg parses, PDF that poppler reads with its text kept as
//! text, a PNG that carries its dpi, and the default density map (denser = darker).
//!
//! The poppler tools (`pdfinfo`, `pdftotext`) are installed by `.ci/run`; where they are
//! missing outside CI the checks that need them are skipped with a loud message, in CI
//! (`CI` set) they fail.

use maglev_bif::plots::{build, RunContext};
use maglev_bif::render::{self, Figure, Layer, Raster, Rasters};
use maglev_bif::scene::Scene;
use std::path::PathBuf;
use std::process::Command;

/// Panics with `name` unless `svg` parses as SVG (usvg with its default options, i.e. an
/// independent reader of the document, not our own font setup).
pub fn assert_valid_svg(name: &str, svg: &str) {
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default())
        .unwrap_or_else(|e| panic!("{name}: the SVG does not parse: {e}"));
    assert!(tree.size().width() > 0.0, "{name}: empty SVG");
}

/// Runs a poppler tool on `pdf` (written to a temp file) and returns its stdout; `None`
/// (after a loud message) where the tool is not installed and this is not CI.
fn poppler(tool: &str, args: &[&str], pdf: &[u8], tag: &str) -> Option<String> {
    let path: PathBuf =
        std::env::temp_dir().join(format!("maglev-bif-{tag}-{}.pdf", std::process::id()));
    std::fs::write(&path, pdf).expect("temp PDF");
    let out = Command::new(tool).args(args).arg(&path).arg("-").output();
    let out = match out {
        Ok(o) => o,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && std::env::var_os("CI").is_none() => {
            eprintln!(
                "\n*** SKIPPED: `{tool}` (poppler-utils) is not installed; the PDF checks did \
                 not run. Install poppler-utils (CI does). ***\n"
            );
            let _ = std::fs::remove_file(&path);
            return None;
        }
        Err(e) => panic!("{tool} could not run ({e}); .ci/run installs poppler-utils"),
    };
    let _ = std::fs::remove_file(&path);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{tool} rejects the PDF ({tag}): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(text)
}

/// Panics with `name` unless `pdfinfo` reads `pdf` as a one-page PDF.
pub fn assert_valid_pdf(name: &str, pdf: &[u8]) {
    assert!(pdf.starts_with(b"%PDF-"), "{name}: not a PDF");
    let tag = name.rsplit('/').next().unwrap_or(name).replace('.', "_");
    // pdfinfo takes the file as its last argument; "-" after it is ignored with a warning,
    // so call it without.
    let path =
        std::env::temp_dir().join(format!("maglev-bif-info-{tag}-{}.pdf", std::process::id()));
    std::fs::write(&path, pdf).expect("temp PDF");
    let out = Command::new("pdfinfo").arg(&path).output();
    let _ = std::fs::remove_file(&path);
    match out {
        Ok(o) => {
            let info = String::from_utf8_lossy(&o.stdout);
            assert!(
                o.status.success(),
                "{name}: pdfinfo rejects the PDF: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert!(
                info.lines()
                    .any(|l| l.starts_with("Pages:") && l.trim_end().ends_with(" 1")),
                "{name}: {info}"
            );
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: pdfinfo (poppler-utils) is not installed; {name}'s PDF was not checked. ***\n");
        }
        Err(e) => panic!("pdfinfo could not run ({e}); .ci/run installs poppler-utils"),
    }
}

/// The Figure 13 scene, cheap: the scene's own columns and bins (so the raster has its real
/// size) but few periods, on the CPU.
fn fig13(extra: &[&str]) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/fig13_bifurcation_kp.toml");
    let mut set: Vec<String> = [
        "backend=cpu",
        "plot.transient_periods=60",
        "plot.samples=60",
        "plot.steps_per_period=64",
        "plot.tail=8",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    set.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(Some(&path), &set).expect("fig13 scene")
}

/// Oracle: poppler's text extraction. The axis label and the tick numbers of a bifurcation
/// PDF are text, not paths: kp from 3000 to 13000 gets evenly spaced ticks at multiples of
/// a nice step (1, 2 or 5 times a power of ten: 1000, 2000 or 5000 for this range).
#[test]
fn bifurcation_pdf_keeps_axis_label_and_ticks_as_text() {
    let scene = fig13(&[
        "plot.x.steps=100",
        "plot.bins=64",
        "image.style='one-column'",
    ]);
    let r = build(&scene, &RunContext::default()).expect("builds");
    let svg = render::svg(&r.figure, &scene.image.page(), Rasters::Native);
    let pdf = render::pdf(&svg).expect("pdf");
    let Some(text) = poppler("pdftotext", &["-raw"], &pdf, "ticks") else {
        return;
    };
    assert!(text.contains("[A/m]"), "no x-axis unit in {text:?}");
    assert!(text.contains('k'), "no x-axis label in {text:?}");
    // The tick labels: integer words within the axis range, evenly spaced by a nice step.
    let ticks: Vec<i64> = text
        .split_whitespace()
        .filter_map(|w| w.parse::<i64>().ok())
        .filter(|v| (3000..=13000).contains(v))
        .collect();
    assert!(ticks.len() >= 2, "x ticks not found as text in {text:?}");
    let step = ticks[1] - ticks[0];
    assert!([1000, 2000, 5000].contains(&step), "{ticks:?}");
    assert!(ticks.windows(2).all(|w| w[1] - w[0] == step), "{ticks:?}");
    assert!(ticks.iter().all(|t| t % step == 0), "{ticks:?}");
}

/// The density histogram of a diagram's first panel.
fn histogram(figure: &Figure) -> &Raster {
    figure.panels[0]
        .layers
        .iter()
        .find_map(|l| match l {
            Layer::Raster(r) => Some(r),
            _ => None,
        })
        .expect("a histogram")
}

/// Oracle: the acceptance bound of issue 10: the PDF of Figure 13 at 85 mm wide (its full
/// 1500 x 800 histogram embedded at one pixel per bin) stays under 1 MB.
#[test]
fn fig13_pdf_at_85_mm_is_under_one_megabyte() {
    let scene = fig13(&["image.style='one-column'"]);
    let r = build(&scene, &RunContext::default()).expect("builds");
    let raster = histogram(&r.figure);
    assert_eq!((raster.nx, raster.ny), (1500, 800));
    let svg = render::svg(&r.figure, &scene.image.page(), Rasters::Native);
    let pdf = render::pdf(&svg).expect("pdf");
    assert!(pdf.len() < 1_000_000, "{} bytes", pdf.len());
    assert_valid_pdf("fig13 at 85 mm", &pdf);
}

/// Oracle: 85 mm x 60 mm at 600 dpi is 3.3465 x 2.3622 in, i.e. 2007.9 x 1417.3 pixels,
/// rounded 2008 x 1417; 600 dpi is 23622 pixels per metre in the PNG's pHYs chunk.
#[test]
fn paper_size_png_has_the_pixels_and_the_dpi() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/stability_map_kd_kp.toml");
    let set: Vec<String> = [
        "image.width_mm=85",
        "image.height_mm=60",
        "image.dpi=600",
        "plot.x.steps=12",
        "plot.y.steps=10",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let scene = Scene::load(Some(&path), &set).expect("scene");
    assert_eq!((scene.image.width, scene.image.height), (2008, 1417));
    let r = build(&scene, &RunContext::default()).expect("builds");
    let page = scene.image.page();
    let pixels = render::draw(&r.figure, &page).expect("draws");
    let png = maglev_bif::render::png_bytes(&pixels, Some(page.dpi), &[]);
    let reader = png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .expect("PNG");
    let info = reader.info();
    assert_eq!((info.width, info.height), (2008, 1417));
    let dims = info.pixel_dims.expect("pHYs chunk");
    assert_eq!((dims.xppu, dims.yppu), (23622, 23622));
    assert_eq!(dims.unit, png::Unit::Meter);
    // The SVG states the same paper size.
    let svg = render::svg(&r.figure, &page, Rasters::Native);
    assert!(
        svg.contains("width=\"85.0053mm\" height=\"59.9863mm\""),
        "{}",
        &svg[..300]
    );
}

/// Oracle: the perceived lightness order of sRGB greys. Under the bifurcation diagram's
/// default map the bins with more samples are never lighter than bins with fewer, the
/// densest bin is near black and the sparsest a light grey, and empty bins show the white
/// background.
#[test]
fn densest_bins_are_the_darkest_under_the_default_density_map() {
    let scene = fig13(&["plot.x.steps=60", "plot.bins=48"]);
    let r = build(&scene, &RunContext::default()).expect("builds");
    let raster = histogram(&r.figure);
    let luma = |v: f64| {
        let c = raster.scale.color(raster.colormap, v).expect("a colour");
        0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64
    };
    let mut counts: Vec<f64> = raster.values.iter().copied().filter(|&v| v > 0.0).collect();
    counts.sort_by(f64::total_cmp);
    counts.dedup();
    assert!(counts.len() > 5, "too few distinct counts: {counts:?}");
    for w in counts.windows(2) {
        assert!(
            luma(w[1]) <= luma(w[0]),
            "{} is lighter than {}",
            w[1],
            w[0]
        );
    }
    let (lo, hi) = (counts[0], counts[counts.len() - 1]);
    assert!(
        luma(hi) < 60.0 && luma(lo) > 180.0,
        "{} {}",
        luma(hi),
        luma(lo)
    );
    // Empty bins are not drawn: the background (white) shows.
    assert_eq!(raster.scale.color(raster.colormap, 0.0), None);
}

/// Oracle: the scene's own `plot.vary.param`. A family's title must not state one fixed
/// value of the parameter it varies ("several kd (... kd 20 ...)"): no "NAME VALUE" or
/// "NAME = VALUE" with a single number after the varied name (a list of numbers, "kd =
/// -0.5, 0, +0.5", names the family).
#[test]
fn family_titles_do_not_fix_the_varied_parameter() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for entry in std::fs::read_dir(dir).expect("scenes/") {
        let path = entry.expect("entry").path();
        let table: toml::Table = std::fs::read_to_string(&path)
            .expect("readable")
            .parse()
            .expect("TOML");
        let Some(param) = table["plot"]
            .get("vary")
            .and_then(|v| v.get("param"))
            .and_then(|p| p.as_str())
        else {
            continue;
        };
        let title = table.get("title").and_then(|t| t.as_str()).unwrap_or("");
        let words: Vec<&str> = title
            .split(|c: char| c.is_whitespace() || "(),:".contains(c))
            .filter(|w| !w.is_empty() && *w != "=")
            .collect();
        let number = |w: &str| w.parse::<f64>().is_ok();
        for (i, w) in words.iter().enumerate() {
            // A single number after the name fixes it; a list of numbers names the family.
            let next = words.get(i + 1).is_some_and(|w| number(w));
            let list = words.get(i + 2).is_some_and(|w| number(w));
            let fixed = *w == param && next && !list;
            assert!(!fixed, "{}: title {title:?} fixes {param}", path.display());
        }
    }
}

/// Oracle: the image files in the output folder. `--format svg,pdf,svg` writes the SVG and
/// the PDF once each and no PNG; the SVG parses and the PDF passes pdfinfo.
#[test]
fn format_flag_writes_exactly_the_asked_formats() {
    let dir = std::env::temp_dir().join(format!("maglev-bif-formats-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/stability_map_kd_kp.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
        .args(["render", "--quiet", "--format", "svg,pdf,svg", "--out"])
        .arg(&dir)
        .arg(&scene)
        .args(["--set", "plot.x.steps=12", "--set", "plot.y.steps=10"])
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("out dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect();
    names.sort();
    let stem = "stability_map_kd_kp";
    // The image files among them (the data files beside them are not this test's concern).
    let images: Vec<&String> = names
        .iter()
        .filter(|n| [".png", ".svg", ".pdf"].iter().any(|e| n.ends_with(e)))
        .collect();
    assert_eq!(
        images,
        [&format!("{stem}.pdf"), &format!("{stem}.svg")],
        "{names:?}"
    );
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg");
    assert_valid_svg(stem, &svg);
    assert_valid_pdf(
        stem,
        &std::fs::read(dir.join(format!("{stem}.pdf"))).expect("pdf"),
    );
    std::fs::remove_dir_all(&dir).expect("clean up");
}
