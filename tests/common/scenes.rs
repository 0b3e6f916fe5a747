//! Scene and binary set-up shared by the tests: fresh folders, a scene next to its model
//! file, building a scene on a chosen backend, the rendered table's columns and runs of the
//! real binary.

use maglev_bif::engine::{Backend, Precision};
use maglev_bif::plots::{build, Rendered, RunContext};
use maglev_bif::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A small diagram across the divergence boundary near kp = 3750 (MODEL.md §7.3): 12 columns
/// over kp = 3000..5000 from two initial states, 1000 transient periods, 20 samples, 40 bins,
/// written as `small.*`.
pub const BOUNDARY_DIAGRAM: &str = r#"
title = "small"
output = "small"
[image]
width = 320
height = 200
[plot]
kind = "bifurcation"
x = { param = "kp", range = [3000.0, 5000.0], steps = 12 }
x0 = [[0.0, 0.0, 0.0, 0.0], [5.0, 0.0, -5.0, 0.0]]
transient_periods = 1000
samples = 20
steps_per_period = 200
bins = 40
tail = 10
"#;

/// A fresh, empty folder `maglev-bif-<pid>-<name>` under the system temp dir (`name` must be
/// unique in the test binary).
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("maglev-bif-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The path as the `&str` a command line takes.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// The scene `scene` loaded from `scene.toml` in the fresh folder `temp_dir(name)`, with the
/// user model `model` written next to it as `model_file` (the name the scene's `model =`
/// gives).
pub fn scene_with_model(name: &str, model_file: &str, model: &str, scene: &str) -> Scene {
    let dir = temp_dir(name);
    std::fs::write(dir.join(model_file), model).expect("model file");
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).expect("scene file");
    Scene::load(Some(&path), &[]).unwrap()
}

/// `scene` built on `backend` in `precision` (the GPU context opened first); panics naming
/// both on an error.
pub fn render_on(scene: &Scene, backend: Backend, precision: Precision) -> Rendered {
    let _ = super::gpu();
    let ctx = RunContext {
        backend: Some(backend),
        precision: Some(precision),
        ..RunContext::default()
    };
    build(scene, &ctx).unwrap_or_else(|e| panic!("{backend:?} {precision:?}: {e}"))
}

/// The values of the column `name` of the rendered table.
pub fn column<'a>(r: &'a Rendered, name: &str) -> &'a [f64] {
    let c = r.table.columns.iter().find(|c| c.name == name);
    &c.unwrap_or_else(|| panic!("no column {name}")).values
}

/// Exit status, stdout and stderr of one run of the binary.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `maglev-bif ARGS` to the end.
pub fn run_binary(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
        .args(args)
        .output()
        .expect("the binary starts");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}
