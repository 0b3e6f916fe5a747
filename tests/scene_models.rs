//! Scenes of any model: `model = NAME | FILE` (relative to the scene file), and the model's
//! own names for `[params]`, the swept parameter, the observable and the initial states, with
//! errors that name the field and the allowed names before any work.

use maglev_bif::scene::{resolved_toml, Scene};
use maglev_bif::Error;
use std::path::PathBuf;
use std::process::Command;

/// A small Lorenz diagram over rho.
const LORENZ: &str = r#"title = "Lorenz"
output = "lorenz_small"
model = "lorenz"

[plot]
kind = "bifurcation"
x = { param = "rho", range = [10.0, 30.0], steps = 4 }
x0 = [[1.0, 1.0, 1.0]]
sample_interval = 0.05
transient_periods = 100
samples = 8
steps_per_period = 8
observable = "z"
bins = 16
"#;

fn load(text: &str, sets: &[&str]) -> maglev_bif::Result<Scene> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_text("scene.toml", text, &sets)
}

/// The field an error names and its whole message.
fn field_and_message(e: Error) -> (String, String) {
    let message = e.to_string();
    let field = match e {
        Error::OutOfRange { field, .. } | Error::Invalid { field, .. } => field,
        Error::UnknownParam { name, .. } => name,
        e => panic!("not a field error: {e}"),
    };
    (field, message)
}

/// A fresh, empty folder under the system temp dir, unique to this test and process.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "maglev-bif-scene-models-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Oracle: models/lorenz.toml (its parameter names, defaults and ranges, its three states
/// and observables x, y, z) and models/duffing.toml (forced). Every bad name or size is
/// refused naming the field and listing what the model allows.
#[test]
fn scene_fields_use_the_models_names_and_errors_list_them() {
    let s = load(LORENZ, &[]).unwrap();
    assert_eq!(s.model.name(), "lorenz");
    assert_eq!(s.values, [10.0, 28.0, 8.0 / 3.0]);
    assert_eq!(s.variant, None);
    let s = load(LORENZ, &["params.rho=20", "params.sigma=12"]).unwrap();
    assert_eq!(s.values, [12.0, 20.0, 8.0 / 3.0]);
    let cases: &[(&[&str], &str, &str)] = &[
        (&["model=\"lorentz\""], "model", "lorenz, rossler"),
        (&["params.rhoo=3"], "params.rhoo", "sigma, rho, beta"),
        (&["params.rho=1e5"], "params.rho", "rho"),
        (
            &["plot.x.param=\"kp\""],
            "plot.x.param = kp",
            "sigma, rho, beta",
        ),
        (&["plot.x.range=[10.0, 2e4]"], "plot.x.range[1]", "20000"),
        (&["plot.observable=\"u\""], "plot.observable", "x, y, z"),
        (
            &["plot.x0=[[1.0, 1.0]]"],
            "plot.x0[0]",
            "3 values, one per state of model lorenz (x, y, z)",
        ),
        (
            &["plot.x0={ lo = [0.0, 0.0], hi = [1.0, 1.0, 1.0], counts = [2, 2, 2] }"],
            "plot.x0.lo",
            "3 values",
        ),
        (&["plot.sample_interval=0.0"], "plot.sample_interval", "0"),
        (
            &[
                "model=\"duffing\"",
                "plot.x.param=\"gamma\"",
                "plot.x.range=[0.1, 0.5]",
                "plot.x0=[[1.0, 0.0]]",
                "plot.observable=\"x\"",
            ],
            "plot.sample_interval",
            "forced",
        ),
    ];
    for (sets, field, allowed) in cases {
        let (f, message) = field_and_message(load(LORENZ, sets).unwrap_err());
        assert_eq!(&f, field, "{sets:?}: {message}");
        assert!(message.contains(allowed), "{sets:?}: {message}");
    }
    // An autonomous model needs the time between samples.
    let without = LORENZ.replace("sample_interval = 0.05\n", "");
    let (f, message) = field_and_message(load(&without, &[]).unwrap_err());
    assert_eq!(f, "plot.sample_interval", "{message}");
    assert!(message.contains("autonomous"), "{message}");
    // The default observable is the model's first one.
    let s = load(&LORENZ.replace("observable = \"z\"\n", ""), &[]).unwrap();
    let resolved = resolved_toml(&s, &[]).unwrap();
    assert!(resolved.contains("observable = \"x\""), "{resolved}");
    // Kinds that run the maglev models only say so.
    let map =
        "title = \"t\"\noutput = \"o\"\nmodel = \"lorenz\"\n[plot]\nkind = \"stability_map\"\n";
    let (f, message) = field_and_message(load(map, &[]).unwrap_err());
    assert_eq!(f, "model", "{message}");
    assert!(
        message.contains("stability_map") && message.contains("bifurcation"),
        "{message}"
    );
}

/// Oracle: the file system. A model file is found relative to the scene file's folder; its
/// parameters are set by `--set params.NAME`; the resolved scene names the model file by its
/// absolute path and loads again from anywhere.
#[test]
fn a_scene_loads_a_model_file_relative_to_itself() {
    let dir = temp_dir("relative");
    std::fs::create_dir_all(dir.join("models")).unwrap();
    let model = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/lorenz.toml"),
    )
    .unwrap()
    .replace("name = \"lorenz\"", "name = \"my_lorenz\"");
    std::fs::write(dir.join("models/my_lorenz.toml"), model).unwrap();
    let scene = dir.join("scene.toml");
    let text = LORENZ.replace("model = \"lorenz\"", "model = \"models/my_lorenz.toml\"");
    std::fs::write(&scene, &text).unwrap();
    let s = Scene::load(Some(&scene), &["params.beta=2".into()]).unwrap();
    assert_eq!(s.model.name(), "my_lorenz");
    assert_eq!(s.values, [10.0, 28.0, 2.0]);
    let resolved = resolved_toml(&s, &[]).unwrap();
    let again = Scene::from_text("elsewhere/resolved.toml", &resolved, &[]).unwrap();
    assert_eq!(
        (again.model.name(), again.values.clone()),
        ("my_lorenz", s.values)
    );
    // A missing file is an error naming the path.
    std::fs::write(&scene, text.replace("my_lorenz.toml", "missing.toml")).unwrap();
    let e = Scene::load(Some(&scene), &[]).unwrap_err();
    assert!(e.to_string().contains("missing.toml"), "{e}");
    assert_eq!(e.exit_code(), 2, "{e}");
}

/// Oracle: the process exit status and the output folder. A scene with a bad observable
/// exits 2 with the field on stderr and writes nothing.
#[test]
fn a_bad_model_scene_exits_2_before_any_work() {
    let dir = temp_dir("exit2");
    let scene = dir.join("bad.toml");
    std::fs::write(
        &scene,
        LORENZ.replace("observable = \"z\"", "observable = \"gap\""),
    )
    .unwrap();
    let out = dir.join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .expect("the binary starts");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("plot.observable") && stderr.contains("x, y, z"),
        "{stderr}"
    );
    let written = std::fs::read_dir(&out).map_or(0, |d| d.count());
    assert_eq!(written, 0, "files written for a refused scene");
}
