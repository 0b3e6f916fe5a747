//! The real `maglev-bif` binary: outputs of `render`, exit code 2 with one line for bad input.

use crate::common::scenes::{run_binary, s, temp_dir};
use maglev_bif::model::PARAMS;
use maglev_bif::scene::Scene;
use std::path::Path;

/// Width and height of a PNG, decoded with the png crate.
fn png_size(path: &Path) -> (u32, u32) {
    let file = std::fs::File::open(path).expect("png exists");
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut buf).expect("png data decodes");
    (info.width, info.height)
}

/// The CSV's header: its first line.
fn csv_header(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("csv exists");
    text.lines().next().expect("a header line").to_string()
}

/// Oracle: the embedded default scene's own image size (loaded through the library) and the
/// parameter table `PARAMS`; the re-render of the resolved scene must reproduce the CSV.
#[test]
fn render_default_writes_png_csv_and_a_resolved_scene_that_renders_again() {
    let dir = temp_dir("cli-default");
    let out = dir.join("out");
    let r = run_binary(&["render", "--quiet", "--out", s(&out)]);
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    let scene = Scene::load(None, &[]).expect("default scene");
    let stem = &scene.output;
    assert_eq!(
        png_size(&out.join(format!("{stem}.png"))),
        (scene.image.width, scene.image.height)
    );
    let header = csv_header(&out.join(format!("{stem}.csv")));
    let columns: Vec<&str> = header.split(',').collect();
    assert!(columns.len() >= 2, "header {header:?}");
    // The swept parameter's column carries its unit (MODEL.md: kp in A/m).
    assert_eq!(columns[0], "kp_A_per_m", "header {header:?}");
    assert!(out.join(format!("{stem}.zarr/zarr.json")).is_file());
    let resolved_path = out.join(format!("{stem}.scene.toml"));
    let resolved: toml::Table = std::fs::read_to_string(&resolved_path)
        .expect("resolved scene exists")
        .parse()
        .expect("resolved scene is TOML");
    let params = resolved["params"].as_table().expect("[params] table");
    for p in PARAMS {
        assert!(
            params.get(p.name).is_some_and(|v| v.as_float().is_some()),
            "resolved scene lacks params.{}",
            p.name
        );
    }
    let again = dir.join("again");
    let r = run_binary(&["render", "--quiet", s(&resolved_path), "--out", s(&again)]);
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    assert_eq!(
        std::fs::read_to_string(again.join(format!("{stem}.csv"))).unwrap(),
        std::fs::read_to_string(out.join(format!("{stem}.csv"))).unwrap(),
        "the resolved scene reproduces the data"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the size asked for on the command line.
#[test]
fn set_overrides_the_image_size() {
    let dir = temp_dir("cli-size");
    let r = run_binary(&[
        "render",
        "--quiet",
        "--out",
        s(&dir),
        "--set",
        "image.width=320",
        "--set",
        "image.height=200",
        "--set",
        "plot.x.steps=40",
        "--set",
        "plot.transient_periods=50",
        "--set",
        "plot.samples=64",
    ]);
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    let stem = Scene::load(None, &[]).expect("default scene").output;
    assert_eq!(png_size(&dir.join(format!("{stem}.png"))), (320, 200));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small valid scene; `extra` is appended to its `[plot]` table, `top` before it.
fn scene_text(top: &str, params: &str, plot_extra: &str) -> String {
    format!(
        "title = \"cli test\"\noutput = \"clitest\"\n{top}\n[params]\nF0 = 0.0\n{params}\n\
         [image]\nwidth = 320\nheight = 200\n[plot]\nkind = \"time_response\"\nt_end = 0.05\n{plot_extra}\n"
    )
}

/// Runs `render` with `scenes` (written to files) and `extra` arguments; asserts exit code 2,
/// exactly one stderr line containing every string of `names`, and no file in the out dir.
fn assert_rejected(case: &str, scenes: &[String], extra: &[&str], names: &[&str]) {
    let dir = temp_dir(case);
    let out = dir.join("out");
    let mut args = vec!["render".to_string(), "--out".into(), s(&out).into()];
    for (i, text) in scenes.iter().enumerate() {
        let path = dir.join(format!("scene{i}.toml"));
        std::fs::write(&path, text).unwrap();
        args.push(s(&path).into());
    }
    args.extend(extra.iter().map(|a| a.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = run_binary(&args);
    assert_eq!(r.code, Some(2), "{case}: stderr {:?}", r.stderr);
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{case}: stderr {:?}", r.stderr);
    for n in names {
        assert!(
            lines[0].contains(n),
            "{case}: {:?} does not name {n}",
            lines[0]
        );
    }
    let written: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    assert!(written.is_empty(), "{case}: wrote {written:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: each input breaks exactly one rule of the scene format, named in the expectation.
#[test]
fn bad_input_exits_2_with_one_line_naming_the_problem_and_writes_nothing() {
    let ok = scene_text("", "", "");
    assert!(
        Scene::from_text("ok", &ok, &[]).is_ok(),
        "the base scene is valid"
    );
    assert_rejected(
        "unknown-top",
        &[scene_text("colour = \"red\"", "", "")],
        &[],
        &["colour"],
    );
    assert_rejected(
        "unknown-plot",
        &[scene_text("", "", "t_stop = 2.0")],
        &[],
        &["t_stop"],
    );
    assert_rejected(
        "kp-negative",
        &[scene_text("", "kp = -5.0", "")],
        &[],
        &["params.kp", "-5"],
    );
    assert_rejected(
        "t_end-zero",
        &[ok.replace("t_end = 0.05", "t_end = 0.0")],
        &[],
        &["plot.t_end"],
    );
    assert_rejected(
        "width-negative",
        &[ok.replace("width = 320", "width = -3")],
        &[],
        &["image.width", "-3"],
    );
    assert_rejected(
        "unknown-param",
        &[scene_text("", "kq = 1.0", "")],
        &[],
        &["params.kq"],
    );
    assert_rejected(
        "set-range",
        std::slice::from_ref(&ok),
        &["--set", "params.kd=1e9"],
        &["params.kd"],
    );
    assert_rejected(
        "set-malformed",
        std::slice::from_ref(&ok),
        &["--set", "params.kp"],
        &["params.kp"],
    );
    let missing = std::env::temp_dir().join("maglev-bif-cli-no-such-scene.toml");
    assert_rejected(
        "missing",
        &[],
        &[s(&missing)],
        &["maglev-bif-cli-no-such-scene.toml"],
    );
    // The CLI validates every scene before running any: the valid first scene is not written.
    assert_rejected(
        "second-bad",
        &[ok.clone(), scene_text("", "kp = -5.0", "")],
        &[],
        &["params.kp"],
    );
}

/// Oracle: the parameter table `PARAMS` of the library.
#[test]
fn params_lists_every_parameter_with_unit_and_range() {
    let r = run_binary(&["params"]);
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    for p in PARAMS {
        let line = r
            .stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(p.name))
            .unwrap_or_else(|| panic!("no line for {}", p.name));
        // Units may contain spaces ("N s/m"); bounds are whole words.
        assert!(
            line.contains(&format!(" {} ", p.unit)),
            "{line:?} lacks {}",
            p.unit
        );
        let words: Vec<&str> = line.split_whitespace().collect();
        for bound in [p.min, p.max] {
            let shown = words.iter().any(|w| w.parse::<f64>().ok() == Some(bound));
            assert!(shown, "{line:?} lacks {bound}");
        }
    }
}

/// Oracle: the defaults declared in the CLI (`--out` defaults to `out`; no scene renders the
/// embedded default).
#[test]
fn render_help_states_the_defaults() {
    let r = run_binary(&["render", "--help"]);
    assert_eq!(r.code, Some(0), "stderr: {}", r.stderr);
    assert!(r.stdout.contains("[default: out]"), "{}", r.stdout);
    assert!(r.stdout.contains("embedded default scene"), "{}", r.stdout);
}
