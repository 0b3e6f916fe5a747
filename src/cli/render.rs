//! `maglev-bif render`: scene -> figure -> PNG/SVG/PDF + CSV + resolved scene, written
//! atomically.

use super::RenderArgs;
use crate::error::{Error, Result};
use crate::plots::{build, RunContext};
use crate::render::{self, Figure, Rasters};
use crate::scene::{resolved_toml, Format, Scene};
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
        if !args.formats.is_empty() {
            scene.image.formats.clone_from(&args.formats);
            scene.image.formats.dedup();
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
    let software = concat!("maglev-bif ", env!("CARGO_PKG_VERSION"));
    let images = figure_files(scene, &rendered.figure, &resolved, software)?;
    let stem = &scene.output;
    let mut files: Vec<(String, Vec<u8>)> = images
        .into_iter()
        .map(|(ext, bytes)| (format!("{stem}.{ext}"), bytes))
        .collect();
    files.extend([
        (format!("{stem}.csv"), rendered.table.to_csv().into_bytes()),
        (format!("{stem}.scene.toml"), resolved.into_bytes()),
    ]);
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

/// The figure in every format of the scene: (extension, bytes). PNG rasters are averaged to
/// the output pixels; SVG and PDF embed them at one pixel per cell.
fn figure_files(
    scene: &Scene,
    figure: &Figure,
    resolved: &str,
    software: &str,
) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let mut figure = figure.clone();
    if let Some(map) = scene.image.colormap {
        figure.set_colormap(map.map());
    }
    let page = scene.image.page();
    let mut native: Option<String> = None;
    let mut out = Vec::new();
    for &format in &scene.image.formats {
        let bytes = match format {
            Format::Png => {
                let pixels = render::draw(&figure, &page)?;
                let text = [
                    ("Title", scene.title.as_str()),
                    ("Software", software),
                    ("maglev-bif.scene", resolved),
                ];
                crate::output::png_bytes(&pixels, Some(page.dpi), &text)
            }
            Format::Svg | Format::Pdf => {
                let svg =
                    native.get_or_insert_with(|| render::svg(&figure, &page, Rasters::Native));
                match format {
                    Format::Svg => svg.clone().into_bytes(),
                    _ => render::pdf(svg)?,
                }
            }
        };
        out.push((format.extension(), bytes));
    }
    Ok(out)
}

fn describe_backend(scene: &Scene) -> String {
    match scene.plot.uses_sweep() {
        true => format!("{:?}", scene.backend).to_lowercase(),
        false => "cpu (single trajectory / analysis)".into(),
    }
}
