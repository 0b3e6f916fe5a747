//! The amplitude-frequency scenes (paper figures 5-10) build, at reduced settings, into two
//! panels with the harmonic-balance curves, folds, stability styles and sweep overlay.

use maglev_bif::plots::{build, RunContext};
use maglev_bif::render::{Layer, Stroke};
use maglev_bif::scene::Plot;
use maglev_bif::scene::Scene;
use maglev_bif::Error;
use std::path::Path;

fn load(name: &str, overrides: &[&str]) -> maglev_bif::Result<Scene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let set: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(Some(&path), &set)
}

const SCENES: [&str; 6] = [
    "fig05_amplitude_frequency_ihb_vs_rk.toml",
    "fig06_amplitude_frequency_k1.toml",
    "fig07_amplitude_frequency_k3.toml",
    "fig08_amplitude_frequency_kp.toml",
    "fig09_amplitude_frequency_kd.toml",
    "fig10_amplitude_frequency_ka.toml",
];

/// Oracles: the figure structure the kind promises (two panels, one solid curve per family
/// value, dashed unstable parts and fold markers where the continuation found folds), and
/// for figure 6 the rad/s column against Omega * sqrt(k1/m1) computed here.
#[test]
fn amplitude_frequency_scenes_build() {
    for name in SCENES {
        let scene = load(name, &["plot.harmonics=3", "plot.time_samples=16"]).unwrap();
        let Plot::AmplitudeFrequency(spec) = &scene.plot else {
            panic!("{name}: not an amplitude_frequency scene");
        };
        let curves = spec.vary.as_ref().map_or(1, |v| v.values.len());
        let out = build(&scene, &RunContext::default()).unwrap();
        let titles: Vec<_> = out.figure.panels.iter().map(|p| p.title.clone()).collect();
        assert_eq!(titles, [Some("(a) body".into()), Some("(b) frame".into())]);
        for panel in &out.figure.panels {
            let solid = panel.layers.iter().filter(
                |l| matches!(l, Layer::Line(s) if s.stroke == Stroke::Solid && s.label.is_some()),
            );
            assert_eq!(solid.count(), curves, "{name}");
            let dashed = panel
                .layers
                .iter()
                .any(|l| matches!(l, Layer::Line(s) if s.stroke == Stroke::Dashed));
            // Fold markers are dots in a curve's colour; the legend names them once.
            let colours: Vec<_> = panel
                .layers
                .iter()
                .filter_map(|l| match l {
                    Layer::Line(s) if s.stroke == Stroke::Solid && !s.xs.is_empty() => s.color,
                    _ => None,
                })
                .collect();
            let folds = panel.layers.iter().any(|l| {
                matches!(l, Layer::Points(s) if s.label.is_none() && !s.xs.is_empty()
                    && s.color.is_some_and(|c| colours.contains(&c)))
            }) && panel.layers.iter().any(
                |l| matches!(l, Layer::Points(s) if s.label.as_deref().is_some_and(|t| t.starts_with("fold"))),
            );
            let explained = panel.layers.iter().any(|l| {
                matches!(l, Layer::Line(s) if s.stroke == Stroke::Dashed
                    && s.label.as_deref().is_some_and(|t| t.contains("unstable")))
            });
            assert!(
                explained,
                "{name}: the legend does not say dashed = unstable"
            );
            // Every family includes the base set, whose body resonance folds (MODEL.md §7.5
            // base case, checked in tests/harmonic_balance.rs).
            assert!(dashed && folds, "{name}: dashed {dashed} folds {folds}");
        }
        assert!(out.table.columns[0].values.len() > 50 * curves, "{name}");
        assert_eq!(
            out.tables.len(),
            usize::from(spec.sweep.is_some()),
            "{name}"
        );
    }
    let scene = load(SCENES[1], &["plot.harmonics=3", "plot.time_samples=16"]).unwrap();
    let out = build(&scene, &RunContext::default()).unwrap();
    let col = |n: &str| {
        &out.table
            .columns
            .iter()
            .find(|c| c.name == n)
            .unwrap()
            .values
    };
    let (curve, om, rad) = (col("curve"), col("Omega_normalised"), col("omega"));
    for i in 0..curve.len() {
        let p = &scene.params;
        let k1 = [1.5e6, 2.0e6, 2.5e6][curve[i] as usize];
        let w0 = (k1 / p.get("m1").unwrap()).sqrt();
        assert!((rad[i] - om[i] * w0).abs() < 1e-9 * rad[i]);
    }
}

/// Bad input is an error naming the field, never a panic.
#[test]
fn amplitude_frequency_rejects_bad_input() {
    let err = |o: &[&str]| load(SCENES[0], o).unwrap_err();
    let e = err(&["plot.harmonics=20"]);
    assert!(matches!(e, Error::OutOfRange { field, .. } if field == "plot.time_samples"));
    let e = load(SCENES[1], &["plot.vary.param=\"Omega\""]).unwrap_err();
    assert!(matches!(e, Error::Invalid { field, .. } if field == "plot.vary.param"));
    // The Floquet cost grows as 1/Omega: the range starts at 0.05 at the lowest.
    let e = err(&["plot.omega_range=[0.01, 1.0]"]);
    assert!(matches!(e, Error::OutOfRange { field, .. } if field == "plot.omega_range[0]"));
    // 200 steps per period at Omega = 0.05 would be steps of 0.63 (at most 0.5 allowed).
    let e = err(&["plot.sweep.range=[0.05, 1.0]"]);
    assert!(matches!(e, Error::OutOfRange { field, .. } if field == "plot.sweep.steps_per_period"));
    let e = err(&["plot.omega_range=[2.0, 1.0]"]);
    assert!(matches!(e, Error::Invalid { field, .. } if field == "plot.omega_range"));
}

/// The full magnet model is balanced too (harmonic balance works for any forced model): at
/// a small forcing it builds a curve; at the paper's forcing the response reaches the gap
/// (u = 1, where the inverse-square magnet force is singular) and Newton fails at the first
/// frequency: an error naming the model and the frequency, not a curve.
#[test]
fn amplitude_frequency_of_the_full_model() {
    let fast = ["model=\"full\"", "plot.harmonics=3", "plot.time_samples=16"];
    let scene = load(SCENES[0], &[&fast[..], &["params.F0=2e4"]].concat()).unwrap();
    let out = build(&scene, &RunContext::default()).unwrap();
    assert!(out.table.columns[0].values.len() > 20);
    let scene = load(SCENES[0], &fast).unwrap();
    match build(&scene, &RunContext::default()) {
        Err(e @ Error::NoConvergence { .. }) => {
            assert!(e.to_string().contains("model maglev_full"), "{e}");
        }
        Err(e) => panic!("expected NoConvergence, got {e}"),
        Ok(_) => panic!("expected NoConvergence, got a curve"),
    }
}
