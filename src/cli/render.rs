//! `maglev-bif render`: scene -> figure -> PNG/SVG/PDF + CSV + resolved scene, written as
//! one output set.

use super::{MergeArgs, RenderArgs};
use crate::cancel::checkpoint;
use crate::error::{Error, Result};
use crate::output::{Content, Dataset};
use crate::plots::{build, RunContext};
use crate::render::{self, Figure, Rasters};
use crate::scene::{resolved_toml, Format, Scene};
use crate::shard::Part;
use std::collections::HashMap;
use std::path::Path;

/// Renders every scene of `args` (or the embedded default).
///
/// Every scene is loaded and validated, output stems checked for duplicates, every scene's
/// cost checked against the budget and the output folder checked for writing before any
/// scene runs. Scenes then run in order, each
/// written as one output set; an interruption stops at the next checkpoint, so the scene in
/// progress writes nothing and later scenes do not run (sets committed before stay).
pub fn run(args: &RenderArgs) -> Result<()> {
    crate::sweep::progress::set_log_interval(args.progress_interval);
    let ctx = RunContext {
        backend: args.backend,
        precision: args.precision,
        adapter: args.adapter.clone(),
        progress: !args.quiet,
        points: args.points,
        cancel: super::signals::cancel_flag(),
        resume: Some(args.out.clone()),
        chunk_steps: Some(args.chunk_steps),
    };
    crate::model::check_range("--chunk-steps", args.chunk_steps, 1e3, 1e18)?;
    let part = match &args.shard {
        Some(text) => Some(Part::parse(text)?),
        None if args.no_shard => None,
        None => {
            let found = Part::from_env(|k| std::env::var(k).ok(), args.shard_count)?;
            if let Some((p, from)) = found {
                eprintln!(
                    "shard {}/{} from {from} (--no-shard renders the whole scene)",
                    p.index, p.count
                );
            }
            found.map(|(p, _)| p)
        }
    };
    let paths: Vec<Option<&Path>> = if args.scenes.is_empty() {
        vec![None]
    } else {
        args.scenes.iter().map(|p| Some(p.as_path())).collect()
    };
    // Validate every scene before running any, so a typo in the last one costs nothing.
    let scenes: Vec<Scene> = paths
        .iter()
        .map(|p| Scene::load(*p, &args.set))
        .collect::<Result<_>>()?;
    check_unique_stems(&scenes, &paths)?;
    if args.dry_run {
        return super::dry_run::print(&scenes, &ctx, args, part);
    }
    let budget = args.budget.budget()?;
    for scene in &scenes {
        let mut cost = crate::budget::scene_cost(scene, args.points);
        if let Some(p) = part {
            cost.instance_steps /= p.count as f64;
        }
        budget.check(&format!("scene \"{}\"", scene.output), &cost)?;
    }
    check_out_folder(&args.out)?;
    crate::output::sweep_stale(&args.out);
    for mut scene in scenes {
        checkpoint(&ctx.cancel, "scene")?;
        if let Some(b) = ctx.backend {
            scene.backend = b;
        }
        if let Some(p) = ctx.precision {
            scene.precision = p;
        }
        if !args.formats.is_empty() {
            scene.image.formats.clear();
            for &f in &args.formats {
                if !scene.image.formats.contains(&f) {
                    scene.image.formats.push(f);
                }
            }
        }
        let written = match part {
            Some(p) => {
                let path = crate::shard::run_part(&scene, &ctx, p, &args.out);
                crate::sweep::progress::finish_logs();
                vec![path?.display().to_string()]
            }
            None => {
                let written = render_scene(&scene, &ctx, args)?;
                let _ = std::fs::remove_dir_all(crate::shard::resume_dir(&args.out, &scene.output));
                written
            }
        };
        if !args.quiet {
            println!("{}", written.join(", "));
        }
    }
    Ok(())
}

/// Two scenes of one invocation may not share an output stem (their sets would replace
/// each other).
fn check_unique_stems(scenes: &[Scene], paths: &[Option<&Path>]) -> Result<()> {
    let name = |p: &Option<&Path>| p.map_or("<default scene>".into(), |p| p.display().to_string());
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (i, scene) in scenes.iter().enumerate() {
        if let Some(&j) = seen.get(scene.output.as_str()) {
            return Err(Error::invalid(
                "output",
                format!(
                    "\"{}\" is the output stem of both {} and {}; give each scene its own `output`",
                    scene.output,
                    name(&paths[j]),
                    name(&paths[i])
                ),
            ));
        }
        seen.insert(&scene.output, i);
    }
    Ok(())
}

/// `--out` must be a folder this process can write into (created if missing); checked
/// before any compute.
fn check_out_folder(out: &Path) -> Result<()> {
    let field = |message: String| Error::invalid("--out", message);
    if out.exists() && !out.is_dir() {
        return Err(field(format!(
            "'{}' is a file, not a folder",
            out.display()
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| field(format!("cannot create the folder '{}': {e}", out.display())))?;
    let probe = out.join(format!(".maglev-bif-probe-{}", std::process::id()));
    std::fs::File::create(&probe)
        .map_err(|e| field(format!("cannot write into '{}': {e}", out.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Builds, draws and writes one scene; returns the written paths. The cancel flag is
/// checked after each phase and before each file is written.
fn render_scene(scene: &Scene, ctx: &RunContext, args: &RenderArgs) -> Result<Vec<String>> {
    let rendered = build(scene, ctx);
    crate::sweep::progress::finish_logs();
    let rendered = rendered?;
    write_rendered(scene, &rendered, ctx, &args.out, args.quiet)
}

/// `maglev-bif merge DIR`: every shard folder under `dir`, checked and joined, written as
/// the output set a single run writes.
pub fn merge(args: &MergeArgs) -> Result<()> {
    let dirs = crate::shard::merge::shard_dirs(&args.dir);
    if dirs.is_empty() {
        return Err(Error::invalid(
            "merge",
            format!(
                "no shards in '{}' (expected <output>.shards folders written by render --shard)",
                args.dir.display()
            ),
        ));
    }
    let out = match &args.out {
        Some(o) => o.clone(),
        None if args.dir.extension().is_some_and(|e| e == "shards") => args
            .dir
            .parent()
            .map_or_else(|| ".".into(), Path::to_path_buf),
        None => args.dir.clone(),
    };
    check_out_folder(&out)?;
    let ctx = RunContext {
        cancel: super::signals::cancel_flag(),
        ..RunContext::default()
    };
    for dir in dirs {
        checkpoint(&ctx.cancel, "scene")?;
        let (scene, merged) = crate::shard::merge::merge(&dir)?;
        let rendered = crate::plots::present_merged(&scene, merged)?;
        let written = write_rendered(&scene, &rendered, &ctx, &out, args.quiet)?;
        if !args.quiet {
            println!("{}", written.join(", "));
        }
    }
    Ok(())
}

/// Writes the figure, data and resolved scene of `rendered` as one output set in `out`.
fn write_rendered(
    scene: &Scene,
    rendered: &crate::plots::Rendered,
    ctx: &RunContext,
    out: &Path,
    quiet: bool,
) -> Result<Vec<String>> {
    checkpoint(&ctx.cancel, "sweep")?;
    let mut provenance = vec![("backend_used".to_string(), describe_backend(scene))];
    provenance.extend(rendered.provenance.iter().cloned());
    let resolved = resolved_toml(scene, &provenance)?;
    let software = concat!("maglev-bif ", env!("CARGO_PKG_VERSION"));
    let images = figure_files(scene, &rendered.figure, &resolved, software, ctx)?;
    let stem = &scene.output;
    let dataset = data_set(rendered, scene, &resolved);
    let data = crate::output::zarr_store(&dataset, &rendered.table)?;
    let mut files: Vec<(String, Content)> = images
        .iter()
        .map(|(ext, b)| (format!("{stem}.{ext}"), bytes(b)))
        .collect();
    files.extend([
        (format!("{stem}.csv"), csv(&rendered.table)),
        (format!("{stem}.scene.toml"), bytes(resolved.as_bytes())),
    ]);
    files.extend(
        rendered
            .tables
            .iter()
            .map(|(suffix, t)| (format!("{stem}{suffix}"), csv(t))),
    );
    files.extend(
        data.into_iter()
            .map(|(path, c)| (format!("{stem}.zarr/{path}"), c)),
    );
    files.extend(
        rendered
            .extra
            .iter()
            .map(|(suffix, b)| (format!("{stem}{suffix}"), bytes(b))),
    );
    let paths = crate::output::write_set_streamed(out, stem, &files, &ctx.cancel)?;
    if !quiet {
        for line in &rendered.summary {
            eprintln!("{stem}: {line}");
        }
    }
    Ok(paths.iter().map(|p| p.display().to_string()).collect())
}

/// A member holding `b`.
fn bytes(b: &[u8]) -> Content<'_> {
    Content::Bytes(b.into())
}

/// A member holding the CSV text of `t`, streamed into the file.
fn csv(t: &crate::output::Table) -> Content<'_> {
    Content::Stream(Box::new(move |w| t.write_csv(w)))
}

/// The dataset of `<stem>.zarr`: the figure's dataset with the title, the tool, every
/// scene setting and parameter, and the notes of every table as attributes.
fn data_set(rendered: &crate::plots::Rendered, scene: &Scene, resolved: &str) -> Dataset {
    use crate::output::scene_attrs;
    let mut ds = rendered
        .data
        .clone()
        .unwrap_or_else(|| Dataset::from_table(&rendered.table));
    let mut attrs = scene_attrs(resolved, &scene.model);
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
    ds
}

/// The figure in every format of the scene: (extension, bytes). PNG rasters are averaged to
/// the output pixels; SVG and PDF embed them at one pixel per cell. Checkpoints after each
/// drawing and each encoding.
fn figure_files(
    scene: &Scene,
    figure: &Figure,
    resolved: &str,
    software: &str,
    ctx: &RunContext,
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
                checkpoint(&ctx.cancel, "drawing")?;
                let title = render::markup::plain(&scene.title);
                let text = [
                    ("Title", title.as_str()),
                    ("Software", software),
                    ("maglev-bif.scene", resolved),
                ];
                crate::render::png_bytes(&pixels, Some(page.dpi), &text)
            }
            Format::Svg | Format::Pdf => {
                let svg =
                    native.get_or_insert_with(|| render::svg(&figure, &page, Rasters::Native));
                checkpoint(&ctx.cancel, "drawing")?;
                match format {
                    Format::Svg => svg.clone().into_bytes(),
                    _ => render::pdf(svg)?,
                }
            }
        };
        checkpoint(&ctx.cancel, "encoding")?;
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
