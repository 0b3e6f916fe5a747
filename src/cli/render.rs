//! `maglev-bif render`: scene -> figure -> PNG + CSV + resolved scene, written atomically.

use super::RenderArgs;
use crate::error::{Error, Result};
use crate::plots::{build, RunContext};
use crate::scene::{resolved_toml, Scene};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Renders every scene of `args` (or the embedded default).
pub fn run(args: &RenderArgs) -> Result<()> {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    // The first Ctrl-C asks sweeps to stop between chunks (nothing is written); a second one
    // exits at once, for the kinds that do not poll the flag. Nothing is on disk before the
    // final atomic write either way. A second handler cannot be installed (tests call run
    // twice in one process): ignore that error.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("interrupting (Ctrl-C again to quit at once); no output will be written");
    });
    let ctx = RunContext {
        backend: args.backend,
        precision: args.precision,
        adapter: args.adapter.clone(),
        progress: !args.quiet && std::io::stderr().is_terminal(),
        points: args.points,
        cancel,
    };
    let paths: Vec<Option<&std::path::Path>> = if args.scenes.is_empty() {
        vec![None]
    } else {
        args.scenes.iter().map(|p| Some(p.as_path())).collect()
    };
    // Validate every scene before running any, so a typo in the last one costs nothing.
    let scenes: Vec<Scene> = paths
        .iter()
        .map(|p| Scene::load(*p, &args.set))
        .collect::<Result<_>>()?;
    for mut scene in scenes {
        if let Some(b) = ctx.backend {
            scene.backend = b;
        }
        if let Some(p) = ctx.precision {
            scene.precision = p;
        }
        let written = render_scene(&scene, &ctx, args)?;
        if !args.quiet {
            println!("{}", written.join(", "));
        }
    }
    Ok(())
}

/// Builds, draws and writes one scene; returns the written paths.
fn render_scene(scene: &Scene, ctx: &RunContext, args: &RenderArgs) -> Result<Vec<String>> {
    let rendered = build(scene, ctx)?;
    if ctx.cancel.load(Ordering::SeqCst) {
        return Err(Error::Interrupted);
    }
    let mut provenance = vec![("backend_used".to_string(), describe_backend(scene))];
    provenance.extend(rendered.provenance.iter().cloned());
    let resolved = resolved_toml(scene, &provenance)?;
    let canvas = crate::render::draw(&rendered.figure, scene.image.width, scene.image.height);
    let software = concat!("maglev-bif ", env!("CARGO_PKG_VERSION"));
    let png = crate::output::png_bytes(
        &canvas,
        &[
            ("Title", scene.title.as_str()),
            ("Software", software),
            ("maglev-bif.scene", &resolved),
        ],
    );
    let stem = &scene.output;
    let data = data_file(&rendered, scene, &resolved)?;
    let mut files = vec![
        (format!("{stem}.png"), png),
        (format!("{stem}.csv"), rendered.table.to_csv().into_bytes()),
        (format!("{stem}.scene.toml"), resolved.into_bytes()),
    ];
    files.extend(
        rendered
            .tables
            .iter()
            .map(|(suffix, t)| (format!("{stem}{suffix}"), t.to_csv().into_bytes())),
    );
    files.extend(
        data.into_iter()
            .map(|(path, b)| (format!("{stem}.zarr/{path}"), b)),
    );
    files.extend(
        rendered
            .extra
            .iter()
            .map(|(suffix, b)| (format!("{stem}{suffix}"), b.clone())),
    );
    let paths = crate::output::write_atomic(&args.out, &files)?;
    if !args.quiet {
        for line in &rendered.summary {
            eprintln!("{stem}: {line}");
        }
    }
    Ok(paths.iter().map(|p| p.display().to_string()).collect())
}

/// The files of `<stem>.zarr`: the figure's dataset with the title, the tool, every scene
/// setting and parameter, and the notes of every table as attributes.
fn data_file(
    rendered: &crate::plots::Rendered,
    scene: &Scene,
    resolved: &str,
) -> Result<Vec<(String, Vec<u8>)>> {
    use crate::output::{scene_attrs, zarr_store, Dataset};
    let mut ds = rendered
        .data
        .clone()
        .unwrap_or_else(|| Dataset::from_table(&rendered.table));
    let mut attrs = scene_attrs(resolved);
    attrs.insert("title".into(), scene.title.clone().into());
    attrs.insert(
        "source".into(),
        concat!("maglev-bif ", env!("CARGO_PKG_VERSION")).into(),
    );
    attrs.insert(
        "csv".into(),
        format!("{}.csv: the same data as a table", scene.output).into(),
    );
    attrs.append(&mut ds.attrs);
    ds.attrs = attrs;
    for (suffix, t) in &rendered.tables {
        let key = format!("notes{}", suffix.trim_end_matches(".csv"));
        ds.add_notes(&key, &t.notes);
    }
    zarr_store(&ds)
}

fn describe_backend(scene: &Scene) -> String {
    match scene.plot.uses_sweep() {
        true => format!("{:?}", scene.backend).to_lowercase(),
        false => "cpu (single trajectory / analysis)".into(),
    }
}
