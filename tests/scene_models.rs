//! Scenes of any model: `model = NAME | FILE` (relative to the scene file), and the model's
//! own names for `[params]`, the swept parameter, the observable and the initial states, with
//! errors that name the field and the allowed names before any work; every scene kind renders
//! a non-maglev model against an independent oracle.

use crate::common;
use crate::common::scenes::{column, run_binary, s, temp_dir};
use maglev_bif::plots::{build, RunContext};
use maglev_bif::render::Layer;
use maglev_bif::scene::{resolved_toml, Scene};
use maglev_bif::Error;
use std::path::{Path, PathBuf};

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

/// Renders `scene` into `out` with the binary, which must refuse it before any work: exit
/// 2, nothing in `out`. Returns its stderr.
fn render_refused(scene: &Path, out: &Path) -> String {
    let run = run_binary(&["render", s(scene), "--out", s(out)]);
    assert_eq!(run.code, Some(2), "{}", run.stderr);
    let written = std::fs::read_dir(out).map_or(0, |d| d.count());
    assert_eq!(written, 0, "files written for a refused scene");
    run.stderr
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
    // Every kind runs any model: a stability map of Lorenz names the maglev default axes'
    // parameter as unknown, listing the model's own.
    let map =
        "title = \"t\"\noutput = \"o\"\nmodel = \"lorenz\"\n[plot]\nkind = \"stability_map\"\n";
    let (f, message) = field_and_message(load(map, &[]).unwrap_err());
    assert_eq!(f, "plot.x.param = kd", "{message}");
    assert!(message.contains("sigma, rho, beta"), "{message}");
    // An autonomous phase portrait needs the time between its Poincare points.
    let portrait =
        "title = \"t\"\noutput = \"o\"\nmodel = \"lorenz\"\n[plot]\nkind = \"phase_portrait\"\n";
    let (f, message) = field_and_message(load(portrait, &[]).unwrap_err());
    assert_eq!(f, "plot.sample_interval", "{message}");
    assert!(message.contains("autonomous"), "{message}");
}

/// Oracle: the file system. A model file is found relative to the scene file's folder; its
/// parameters are set by `--set params.NAME`; the resolved scene names the model file by its
/// absolute path and loads again from anywhere.
#[test]
fn a_scene_loads_a_model_file_relative_to_itself() {
    let dir = temp_dir("scene-models-relative");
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
    let dir = temp_dir("scene-models-exit2");
    let scene = dir.join("bad.toml");
    std::fs::write(
        &scene,
        LORENZ.replace("observable = \"z\"", "observable = \"gap\""),
    )
    .unwrap();
    let stderr = render_refused(&scene, &dir.join("out"));
    assert!(
        stderr.contains("plot.observable") && stderr.contains("x, y, z"),
        "{stderr}"
    );
}

/// Oracle: the analytic solution of the damped linear oscillator x'' + delta x' + alpha x =
/// 0 (Duffing with beta = gamma = 0) from x(0) = 1, x'(0) = 0: with w0 = sqrt(alpha),
/// zeta = delta / (2 w0), wd = w0 sqrt(1 - zeta^2), x(t) = exp(-zeta w0 t) (cos wd t +
/// zeta w0 / wd sin wd t). RK4 at dt = 1e-3 is accurate to ~1e-12 here; both members of a
/// `vary` family over delta are checked, on a model without a time scale (t in model time).
#[test]
fn time_response_of_a_linear_oscillator_matches_the_analytic_solution() {
    let text = r#"title = "damped oscillator"
output = "oscillator"
model = "duffing"
[params]
alpha = 4.0
beta = 0.0
gamma = 0.0
[plot]
kind = "time_response"
t_end = 10.0
dt = 1e-3
quantities = ["x"]
x0 = [1.0, 0.0]
vary = { param = "delta", values = [0.2, 0.5] }
"#;
    let scene = load(text, &[]).unwrap();
    let out = build(&scene, &RunContext::default()).unwrap();
    let t = column(&out, "t");
    assert!(t.len() > 1000 && (t[t.len() - 1] - 10.0).abs() < 1e-9);
    for delta in [0.2f64, 0.5] {
        let x = column(&out, &format!("x (delta = {delta})"));
        let (w0, zeta) = (2.0f64, delta / 4.0);
        let wd = w0 * (1.0 - zeta * zeta).sqrt();
        let exact =
            |t: f64| (-zeta * w0 * t).exp() * ((wd * t).cos() + zeta * w0 / wd * (wd * t).sin());
        let worst = t
            .iter()
            .zip(x)
            .map(|(&t, &x)| (x - exact(t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "delta {delta}: max error {worst}");
    }
}

/// Oracle: the unforced van der Pol oscillator x'' - mu (1 - x^2) x' + x = 0 at mu = 1 has
/// a unique limit cycle of amplitude max x = 2.00862 (e.g. Strogatz, Nonlinear Dynamics and
/// Chaos, §7.5; -> 2 as mu -> 0). The bundled forced model with A = 0, from near the
/// unstable origin, must reach it.
#[test]
fn phase_portrait_of_van_der_pol_reaches_the_limit_cycle_amplitude() {
    let text = r#"title = "van der Pol limit cycle"
output = "vdp"
model = "van_der_pol"
[params]
mu = 1.0
A = 0.0
[plot]
kind = "phase_portrait"
transient_periods = 20
periods = 3
steps_per_period = 2000
poincare_periods = 0
x0 = [0.1, 0.0]
"#;
    let scene = load(text, &[]).unwrap();
    let out = build(&scene, &RunContext::default()).unwrap();
    let x = column(&out, "x");
    let v = column(&out, "v");
    let max = x.iter().copied().fold(f64::MIN, f64::max);
    let min = x.iter().copied().fold(f64::MAX, f64::min);
    assert!((max - 2.00862).abs() < 1e-3, "max x {max}");
    assert!((min + 2.00862).abs() < 1e-3, "min x {min}");
    // The cycle's largest speed, 2.67844 at mu = 1 by an independent DOPRI5 (scipy
    // solve_ivp, rtol 1e-11, t = 200..300).
    let vmax = v.iter().copied().fold(f64::MIN, f64::max);
    assert!((vmax - 2.67844).abs() < 1e-3, "max v {vmax}");
}

/// (max - min)/2 of state `state` at forcing frequency `omega`, one period after 150
/// periods from rest, by DOPRI5 at tight tolerances (the independent oracle of
/// tests/hb_models.rs).
fn dopri5_amplitude(scene: &Scene, omega: f64, state: usize) -> f64 {
    let m = &scene.model;
    let mut values = scene.values.clone();
    values[m.param_index("omega").unwrap()] = omega;
    common::dopri5_amplitude(m, &values, &vec![0.0; m.n_states()], 150, state)
}

/// Oracle: DOPRI5 steady states (rtol 1e-11) of the hardening Duffing oscillator (delta 0.1,
/// alpha 1, beta 0.2, gamma 0.5; tests/hb_models.rs) at the single-valued ends of the range,
/// where the continuation solves exactly; its resonance bends right and folds twice around
/// omega = 1.3, the middle branch Floquet-unstable.
#[test]
fn amplitude_frequency_of_duffing_matches_dopri5_steady_states() {
    let text = r#"title = "Duffing resonance"
output = "duffing_af"
model = "duffing"
[params]
delta = 0.1
alpha = 1.0
beta = 0.2
gamma = 0.5
[plot]
kind = "amplitude_frequency"
omega_range = [0.5, 2.5]
harmonics = 7
time_samples = 64
"#;
    let scene = load(text, &[]).unwrap();
    let out = build(&scene, &RunContext::default()).unwrap();
    let names: Vec<&str> = out.table.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "curve",
            "omega",
            "x_amplitude",
            "v_amplitude",
            "stable",
            "max_multiplier"
        ]
    );
    let titles: Vec<_> = out.figure.panels.iter().map(|p| p.title.clone()).collect();
    assert_eq!(titles, [Some("(a) x".into()), Some("(b) v".into())]);
    let (om, amp) = (column(&out, "omega"), column(&out, "x_amplitude"));
    let n = om.len();
    for (k, want_om) in [(0, 0.5), (n - 1, 2.5)] {
        assert!((om[k] - want_om).abs() < 1e-12, "{}", om[k]);
        let rk = dopri5_amplitude(&scene, want_om, 0);
        assert!(
            (amp[k] - rk).abs() < 1e-6 * rk,
            "omega {want_om}: HB {} vs {rk}",
            amp[k]
        );
    }
    assert!(
        column(&out, "stable").contains(&0.0),
        "no unstable middle branch"
    );
    assert!(
        out.summary[0].contains("folds at omega = [") && out.summary[0].matches('.').count() == 2,
        "{:?}",
        out.summary
    );
}

/// Oracle: the process exit status and message. The Lorenz system has no forcing, so there
/// is no periodic response to balance: refused with the reason, exit 2, before any work.
#[test]
fn amplitude_frequency_of_an_unforced_model_exits_2_with_the_reason() {
    let dir = temp_dir("scene-models-unbalanced");
    let scene = dir.join("lorenz_af.toml");
    let text = "title = \"t\"\noutput = \"o\"\nmodel = \"lorenz\"\n[plot]\nkind = \"amplitude_frequency\"\n";
    std::fs::write(&scene, text).unwrap();
    let stderr = render_refused(&scene, &dir.join("out"));
    assert!(
        stderr.contains("model")
            && stderr.contains("amplitude_frequency")
            && stderr.contains("no periodic forcing"),
        "{stderr}"
    );
}

/// Oracle: the closed form in models/ems_1dof.toml, derived there from the characteristic
/// polynomial tau s^3 + s^2 + (b kd - a tau) s + (b kp - a) (a = 2 g / z0, b = 2 g / i0) by
/// Routh-Hurwitz: stable iff kp > i0/z0 and kd > tau kp, the Hopf line kd = tau kp. Every
/// cell more than a cell away from the boundary gets that verdict, and the drawn Hopf
/// boundary lies on kd = tau kp.
#[test]
fn stability_map_of_ems_1dof_matches_routh_hurwitz() {
    let text = r#"title = "EMS stability"
output = "ems_map"
model = "ems_1dof"
[plot]
kind = "stability_map"
x = { param = "kp", range = [2000.0, 9000.0], steps = 36 }
y = { param = "kd", range = [0.0, 60.0], steps = 31 }
"#;
    let scene = load(text, &[]).unwrap();
    let out = build(&scene, &RunContext::default()).unwrap();
    let (kp, kd) = (column(&out, "kp"), column(&out, "kd"));
    let stable = column(&out, "stable");
    let v = |n: &str| scene.values[scene.model.param_index(n).unwrap()];
    let (m, g, turns, area, tau) = (v("m"), v("g"), v("N"), v("A"), v("tau"));
    let km = 4.0 * std::f64::consts::PI * 1e-7 * turns * turns * area / 4.0;
    let kp_min = (m * g / km).sqrt();
    let (dkp, dkd) = (200.0, 2.0);
    let mut checked = 0;
    for k in 0..kp.len() {
        let (p, d) = (kp[k], kd[k]);
        if (p - kp_min).abs() < dkp || (d - tau * p).abs() < dkd + tau * dkp {
            continue;
        }
        let want = p > kp_min && d > tau * p;
        assert_eq!(stable[k] == 1.0, want, "kp {p}, kd {d}");
        checked += 1;
    }
    assert!(checked > 800, "{checked}");
    let line = out.figure.panels[0]
        .layers
        .iter()
        .find_map(|l| match l {
            Layer::Line(s) if s.label.as_deref().is_some_and(|l| l.contains("Hopf")) => Some(s),
            _ => None,
        })
        .expect("a Hopf boundary");
    let mut on = 0;
    for (&p, &d) in line.xs.iter().zip(&line.ys) {
        if d.is_finite() {
            assert!(
                (d - tau * p).abs() < 1e-6 * tau * p,
                "kp {p}: kd {d} vs {}",
                tau * p
            );
            on += 1;
        }
    }
    assert!(on > 100, "{on}");
}

/// Oracle: models/lorenz.toml (3 states x, y, z). Every kind that takes initial states
/// refuses a wrong count and a component out of range with the same error shape (one check,
/// `Model::check_state`): the field, "N values" against "3 values, one per state of model
/// lorenz (x, y, z)", or the component's field against its allowed range.
#[test]
fn every_kind_checks_initial_states_with_one_message_shape() {
    let head = "title = \"t\"\noutput = \"o\"\nmodel = \"lorenz\"\n[plot]\n";
    let kinds = [
        ("kind = \"time_response\"\n", "plot.x0", "plot.x0[1]", "-1e6..=1e6"),
        (
            "kind = \"phase_portrait\"\nsample_interval = 0.5\n",
            "plot.x0",
            "plot.x0[1]",
            "-1000..=1000",
        ),
        (
            "kind = \"bifurcation\"\nx = { param = \"rho\", range = [10.0, 30.0], steps = 4 }\nsample_interval = 0.05\n",
            "plot.x0[0]",
            "plot.x0[0][1]",
            "-1000..=1000",
        ),
        (
            "kind = \"chaos_map\"\nx = { param = \"rho\", range = [10.0, 30.0], steps = 4 }\ny = { param = \"sigma\", range = [5.0, 15.0], steps = 4 }\nsample_interval = 0.05\n",
            "plot.x0[0]",
            "plot.x0[0][1]",
            "-1000..=1000",
        ),
    ];
    for (kind, count_field, component_field, range) in kinds {
        let text = format!("{head}{kind}");
        let nested = count_field.ends_with(']');
        let (short, big) = match nested {
            true => ("plot.x0=[[1.0, 1.0]]", "plot.x0=[[1.0, 2e7, 1.0]]"),
            false => ("plot.x0=[1.0, 1.0]", "plot.x0=[1.0, 2e7, 1.0]"),
        };
        let e = load(&text, &[short]).unwrap_err();
        let message = e.to_string();
        match e {
            Error::OutOfRange {
                field,
                value,
                allowed,
            } => {
                assert_eq!(field, count_field, "{kind}: {message}");
                assert_eq!(value, "2 values", "{kind}: {message}");
                assert_eq!(
                    allowed, "3 values, one per state of model lorenz (x, y, z)",
                    "{kind}: {message}"
                );
            }
            e => panic!("{kind}: {e}"),
        }
        let (f, message) = field_and_message(load(&text, &[big]).unwrap_err());
        assert_eq!(f, component_field, "{kind}: {message}");
        assert!(message.contains(range), "{kind}: {message}");
    }
}
