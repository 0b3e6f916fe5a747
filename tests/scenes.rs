//! Every scene of `scenes/`: it validates, renders at reduced size through the library to
//! PNG, SVG and PDF (the SVG parses, the PDF passes `pdfinfo`), and
//! each of its numeric fields pushed out of range is rejected by name.

use crate::formats;
use maglev_bif::plots::{build, RunContext};
use maglev_bif::render::{self, Layer, Rasters};
use maglev_bif::scene::{resolved_toml, Scene};
use std::path::PathBuf;

/// Every `scenes/*.toml`, sorted.
pub(crate) fn scene_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("scenes/ exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no scenes in {}", dir.display());
    files
}

/// The scene file as a TOML table.
pub(crate) fn table_of(path: &PathBuf) -> toml::Table {
    std::fs::read_to_string(path)
        .expect("readable")
        .parse()
        .expect("TOML")
}

/// `--set` overrides that make `scene` cheap enough for CI: a small image and, where its
/// kind has them, fewer periods, steps, harmonics or grid points. A new kind must add its
/// reduction here.
pub(crate) fn reduction(scene: &toml::Table) -> Vec<String> {
    let plot = scene["plot"].as_table().expect("[plot]");
    let kind = plot["kind"].as_str().expect("plot.kind");
    let mut set = vec!["image.width=320", "image.height=200"];
    match kind {
        // A few 1e5 RK4 steps of a 4-state system: already cheap at full length.
        "time_response" => {}
        "phase_portrait" => set.extend([
            "plot.transient_periods=20",
            "plot.periods=4",
            "plot.steps_per_period=64",
            "plot.poincare_periods=40",
        ]),
        "stability_map" => set.extend(["plot.x.steps=24", "plot.y.steps=20"]),
        "chaos_map" => set.extend([
            "plot.x.steps=8",
            "plot.y.steps=6",
            "plot.transient_periods=20",
            "plot.periods=40",
            "plot.steps_per_period=64",
            "plot.max_period=16",
        ]),
        "bifurcation" => set.extend([
            "plot.x.steps=16",
            "plot.transient_periods=20",
            "plot.samples=16",
            "plot.steps_per_period=64",
            "plot.bins=32",
            "plot.tail=8",
        ]),
        "amplitude_frequency" => {
            set.extend(["plot.harmonics=3", "plot.time_samples=16"]);
            // Only where the scene has a sweep: setting one would add it.
            if plot.contains_key("sweep") {
                set.extend([
                    "plot.sweep.points=6",
                    "plot.sweep.steps_per_period=64",
                    "plot.sweep.transient_periods=10",
                    "plot.sweep.measure_periods=1",
                ]);
            }
        }
        other => panic!("tests/scenes.rs: no reduction known for plot kind '{other}'; add one"),
    }
    set.into_iter().map(String::from).collect()
}

fn layer_has_data(l: &Layer) -> bool {
    match l {
        Layer::Line(s) | Layer::Points(s) => {
            s.xs.iter()
                .zip(&s.ys)
                .any(|(x, y)| x.is_finite() && y.is_finite())
        }
        Layer::Raster(r) => r.values.iter().any(|v| v.is_finite()),
        Layer::Band { .. } | Layer::VLine { .. } => false,
    }
}

/// Oracle: the scene format's own rules (validation) and structural checks of the result.
#[test]
fn every_scene_validates_and_renders_at_reduced_size() {
    for path in scene_files() {
        let name = path.display().to_string();
        Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let scene = Scene::load(Some(&path), &reduction(&table_of(&path)))
            .unwrap_or_else(|e| panic!("{name} (reduced): {e}"));
        let r = build(&scene, &RunContext::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!r.figure.panels.is_empty(), "{name}: no panels");
        for (i, p) in r.figure.panels.iter().enumerate() {
            assert!(
                p.layers.iter().any(layer_has_data),
                "{name}: panel {i} has no data"
            );
        }
        assert!(!r.table.columns.is_empty(), "{name}: empty table");
        let csv = r.table.to_csv();
        let header = csv.lines().next().expect("header");
        assert_eq!(header.split(',').count(), r.table.columns.len(), "{name}");
        assert!(
            header
                .split(',')
                .all(|c| !c.is_empty() && c.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')),
            "{name}: header {header:?} is not one line of identifiers"
        );
        assert!(!csv.contains('#'), "{name}: the CSV has comment lines");
        assert!(csv.lines().count() > 1, "{name}: no data rows");
        let page = scene.image.page();
        let draw = |f: &maglev_bif::render::Figure| {
            render::draw(f, &page).unwrap_or_else(|e| panic!("{name}: {e}"))
        };
        let pixels = draw(&r.figure);
        assert_eq!((pixels.width(), pixels.height()), (320, 200), "{name}");
        // The data are drawn: without the data layers (frame, ticks, labels and legend
        // stay) at least 1 % of the image changes.
        let mut bare = r.figure.clone();
        for p in &mut bare.panels {
            p.layers.retain(|l| !layer_has_data(l));
        }
        let bare = draw(&bare);
        let changed = pixels
            .pixels()
            .chunks(4)
            .zip(bare.pixels().chunks(4))
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            changed > 320 * 200 / 100,
            "{name}: data change {changed} pixels"
        );
        let svg = render::svg(&r.figure, &page, Rasters::Native);
        formats::assert_valid_svg(&name, &svg);
        let pdf = render::pdf(&svg).unwrap_or_else(|e| panic!("{name}: {e}"));
        formats::assert_valid_pdf(&name, &pdf);
        let resolved = resolved_toml(&scene, &r.provenance).expect("resolved scene");
        Scene::from_text("resolved", &resolved, &[])
            .unwrap_or_else(|e| panic!("{name}: its resolved scene is invalid: {e}"));
    }
}

/// Every numeric leaf of `v` with its dotted path (`params.kp`, `plot.x0[2]`).
fn numeric_leaves(path: &str, v: &toml::Value, out: &mut Vec<(String, bool)>) {
    match v {
        toml::Value::Integer(_) => out.push((path.to_string(), true)),
        toml::Value::Float(_) => out.push((path.to_string(), false)),
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                numeric_leaves(&p, v, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                numeric_leaves(&format!("{path}[{i}]"), v, out);
            }
        }
        _ => {}
    }
}

/// Replaces the leaf at `path` (as written by `numeric_leaves`) with `value`.
fn set_leaf(t: &mut toml::Table, path: &str, value: toml::Value) {
    let (head, last) = path.rsplit_once('.').unwrap_or(("", path));
    let mut node = t;
    for k in head.split('.').filter(|k| !k.is_empty()) {
        node = node[k].as_table_mut().expect("table");
    }
    match last.split_once('[') {
        Some((key, idx)) => {
            // One or more indices: `x0[2]` or, for nested arrays, `x0[1][3]`.
            let idx: Vec<usize> = idx
                .trim_end_matches(']')
                .split("][")
                .map(|i| i.parse().expect("index"))
                .collect();
            let mut slot = &mut node[key];
            for &i in &idx {
                slot = &mut slot.as_array_mut().expect("array")[i];
            }
            *slot = value;
        }
        None => {
            node.insert(last.to_string(), value);
        }
    }
}

/// Oracle: the allowed ranges of the scene format; every range is finite, so 1e300 (for
/// floats) and 4e9 (for integers, still a valid u32) lie outside all of them. Walks the
/// resolved scene, so defaults not written in the file are covered too.
#[test]
fn every_numeric_field_out_of_range_is_rejected_by_name() {
    for path in scene_files() {
        let name = path.display().to_string();
        let scene = Scene::load(Some(&path), &[]).expect("valid");
        let mut base: toml::Table = resolved_toml(&scene, &[])
            .expect("resolved scene")
            .parse()
            .expect("TOML");
        // Informational tables, ignored on load.
        base.remove("derived");
        base.remove("provenance");
        let mut leaves = vec![];
        numeric_leaves("", &toml::Value::Table(base.clone()), &mut leaves);
        // Defaults included: the maglev scenes have 40 or more, those of the small bundled
        // models (3 to 8 parameters) 16 or more.
        assert!(
            leaves.len() >= 16,
            "{name}: only {} numeric fields",
            leaves.len()
        );
        for (field, integer) in leaves {
            let mut t = base.clone();
            let bad = match integer {
                true => toml::Value::Integer(4_000_000_000),
                false => toml::Value::Float(1e300),
            };
            set_leaf(&mut t, &field, bad);
            let text = toml::to_string(&t).expect("serialise");
            match Scene::from_text(&name, &text, &[]) {
                Ok(_) => panic!("{name}: {field} out of range was accepted"),
                Err(e) => assert!(
                    e.to_string().contains(&field),
                    "{name}: the error for {field} does not name it: {e}"
                ),
            }
        }
    }
}

/// Oracle: the list of bundled models (`model::BUNDLED`). Every bundled model has a scene in
/// `scenes/` (the maglev ones as "linearized" / "full", the default being "linearized").
#[test]
fn every_bundled_model_has_a_scene() {
    let used: Vec<String> = scene_files()
        .iter()
        .map(|p| {
            Scene::load(Some(p), &[])
                .expect("valid")
                .model
                .name()
                .to_string()
        })
        .collect();
    for (name, _) in maglev_bif::model::BUNDLED {
        assert!(
            used.iter().any(|u| u == name),
            "no scene in scenes/ uses model {name}"
        );
    }
}
