//! Chaos maps (`kind = "chaos_map"`) through `plots::build`: classes at known points
//! (MODEL.md §7.3, §7.4), agreement with the single-point CPU function, table and `.npy`
//! shapes, the backend in the provenance, cancellation and field-naming validation errors.
//! The GPU kernel against the CPU: tests/gpu_lyapunov.rs.

use crate::common::gpu;
use crate::common::scenes::column;
use maglev_bif::analysis::lyapunov::{largest_lyapunov, Lyapunov, LyapunovSpec};
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::engine::Backend;
use maglev_bif::model::Variant;
use maglev_bif::plots::{build, Rendered, RunContext};
use maglev_bif::render::{Layer, Scale};
use maglev_bif::scene::Plot;
use maglev_bif::scene::Scene;
use maglev_bif::Error;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A 7 x 4 map over kp x kd; row 0 is MODEL.md §7.3's line kd = -0.9 (F0 = 11000 kN,
/// Omega = 3.4, ka = 0.5, from rest).
const KP_KD: &str = r#"
title = "map"
output = "map"
[plot]
kind = "chaos_map"
measure = "lyapunov"
x = { param = "kp", range = [3000.0, 12000.0], steps = 7 }
y = { param = "kd", range = [-0.9, 0.6], steps = 4 }
transient_periods = 300
periods = 300
steps_per_period = 200
max_period = 32
"#;

fn scene(text: &str, sets: &[&str]) -> Result<Scene, Error> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_text("test", text, &sets)
}

fn extra<'a>(r: &'a Rendered, suffix: &str) -> &'a [u8] {
    &r.extra.iter().find(|(s, _)| s == suffix).expect(suffix).1
}

/// Shape and data of a `.npy` file (oracle: the NumPy format 1.0 description: magic,
/// version, little-endian u16 header length, a dict header padded to 64 bytes, raw data).
fn read_npy(b: &[u8]) -> ((usize, usize), Vec<f64>) {
    assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "header not padded to 64 bytes");
    let header = std::str::from_utf8(&b[10..10 + len]).unwrap();
    assert!(header.contains("'descr': '<f8'") && header.contains("'fortran_order': False"));
    let shape = header.split("'shape': (").nth(1).unwrap();
    let dims: Vec<usize> = shape
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let data: Vec<f64> = b[10 + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    ((dims[0], dims[1]), data)
}

fn raster(r: &Rendered) -> &maglev_bif::render::Raster {
    match &r.figure.panels[0].layers[0] {
        Layer::Raster(raster) => raster,
        other => panic!("expected a raster, got {other:?}"),
    }
}

/// Oracles: MODEL.md §7.3 for the line kd = -0.9 (kp 3000 divergent, 4500 chaotic with
/// LLE +0.04..+0.09, 9000 and 12000 P1, 10500 in the P3 window), and for every cell the
/// single-point CPU function `largest_lyapunov` on independently built parameters (checks
/// that each cell gets its own parameters, row by row from the smallest kd).
#[test]
fn kp_kd_map_has_the_known_classes_and_matches_single_points() {
    let s = scene(KP_KD, &[]).unwrap();
    let cpu = RunContext {
        backend: Some(Backend::Cpu),
        ..RunContext::default()
    };
    let r = build(&s, &cpu).unwrap();
    let (nx, ny) = (7, 4);
    let status = column(&r, "status");
    let period = column(&r, "period");
    let lle_tau = column(&r, "lle_tau");
    assert_eq!(status.len(), nx * ny);
    let at = |i: usize| (status[i], period[i], lle_tau[i]);
    assert_eq!(at(0).0, 4.0, "kp 3000 diverged");
    assert!(lle_tau[0].is_nan());
    let (st, p, lle) = at(1);
    assert!(
        st == 1.0 && p.is_nan() && (0.04..=0.09).contains(&lle),
        "kp 4500: {st} {lle}"
    );
    assert_eq!(&period[4..7], &[1.0, 3.0, 1.0], "kp 9000, 10500, 12000");
    assert!(lle_tau[4] < 0.0 && lle_tau[6] < 0.0);

    let spec = LyapunovSpec {
        strobe: Strobe {
            steps_per_period: 200,
            transient_periods: 300,
            samples: 300,
        },
        max_period: 32,
        period_tol: 1e-5,
        dead_band: 1e-3,
    };
    let kps = column(&r, "kp");
    let kds = column(&r, "kd");
    for j in 0..ny {
        for i in 0..nx {
            let c = j * nx + i;
            let (kp, kd) = (3000.0 + 1500.0 * i as f64, -0.9 + 0.5 * j as f64);
            assert!((kps[c] - kp).abs() < 1e-9 && (kds[c] - kd).abs() < 1e-12);
            let mut p = maglev_bif::model::Params::default();
            p.set("kp", kp, "kp").unwrap();
            p.set("kd", kd, "kd").unwrap();
            let m = Variant::Linearized.model();
            let one = largest_lyapunov(m, &p.values_for(m), &[0.0; 4], 0.0, &spec).unwrap();
            match one {
                Lyapunov::Bounded(b) => {
                    assert_eq!(lle_tau[c], b.lle, "cell {i},{j}");
                    let got = (!period[c].is_nan()).then_some(period[c] as usize);
                    assert_eq!(got, b.period, "cell {i},{j}");
                }
                Lyapunov::Stopped { .. } => assert!(lle_tau[c].is_nan(), "cell {i},{j}"),
            }
        }
    }

    // The npy grids: ny x nx, row 0 = smallest kd, equal to the table's columns.
    let ((rows, cols), lle) = read_npy(extra(&r, ".lle.npy"));
    assert_eq!((rows, cols, lle.len()), (ny, nx, nx * ny));
    let table_lle = column(&r, "lle");
    assert!(lle
        .iter()
        .zip(table_lle)
        .all(|(a, b)| a == b || (a.is_nan() && b.is_nan())));
    let ((rows, cols), per) = read_npy(extra(&r, ".period.npy"));
    assert_eq!((rows, cols), (ny, nx));
    assert_eq!(per[6], 1.0);

    // The figure: diverged cells are no data, the scale is symmetric about zero.
    let ras = raster(&r);
    assert_eq!((ras.nx, ras.ny), (nx, ny));
    assert!(ras.values[0].is_nan());
    match ras.scale {
        Scale::Linear { lo, hi } => assert!(hi > 0.0 && lo == -hi),
        ref s => panic!("{s:?}"),
    }
    assert_eq!(ras.label, "largest Lyapunov exponent $λ_{max}$ [1/s]");

    // The backend asked for ran and says so.
    let prov = |r: &Rendered, key: &str| {
        let kv = r.provenance.iter().find(|(k, _)| k == key).unwrap();
        kv.1.clone()
    };
    assert_eq!(prov(&r, "backend_used"), "cpu (f64, rayon)");
    assert_eq!(prov(&r, "precision_used"), "f64");
    assert!(r.summary.iter().any(|l| l == "backend: cpu (f64, rayon)"));
    assert!(s.plot.uses_sweep());

    // The scene's default backend is the GPU (f32): it names the adapter and the precision.
    let g = build(
        &scene(KP_KD, &["plot.y.steps=2"]).unwrap(),
        &RunContext::default(),
    )
    .unwrap();
    let used = prov(&g, "backend_used");
    assert!(
        used.starts_with("gpu ") && used.ends_with("(f32)"),
        "{used}"
    );
    assert!(used.contains(&gpu().summary.name), "{used}");
    assert_eq!(prov(&g, "precision_used"), "f32");
}

/// Oracle: the period map's categories (P1..Pn, longer, chaotic, quasi-periodic, diverged,
/// contact) applied to MODEL.md §7.3's classes on the line kd = -0.9.
#[test]
fn period_map_uses_categories_with_a_legend() {
    let s = scene(
        KP_KD,
        &[
            "plot.measure=period",
            "plot.shown_periods=4",
            "plot.y.steps=2",
        ],
    )
    .unwrap();
    let r = build(&s, &RunContext::default()).unwrap();
    let ras = raster(&r);
    match &ras.scale {
        Scale::Categorical { labels, colors } => {
            // P1..P4, longer, chaotic, quasi-periodic, diverged (no contact: linearised).
            assert_eq!(labels.len(), 4 + 4);
            assert_eq!(colors.len(), labels.len());
            assert_eq!(labels[0], "P1");
        }
        s => panic!("{s:?}"),
    }
    assert!(r.figure.panels[0].legend);
    // kp 3000 diverged (4 + 3), 4500 chaotic (4 + 1), 9000 P1 (0), 10500 P3 (2).
    assert_eq!(ras.values[0], 7.0);
    assert_eq!(ras.values[1], 5.0);
    assert_eq!(ras.values[4], 0.0);
    assert_eq!(ras.values[5], 2.0);
    assert_eq!(column(&r, "status").len(), 14);
}

/// Oracle: MODEL.md §7.4: at kp = 7600 and 7620 the orbit from rest settles on a P37 orbit
/// (exponent -0.003 .. -0.032) and the one from X0 = (10, 0, -10, 0) on a P2 orbit, so the
/// cell has two attractors and reports the larger exponent, the P37's.
#[test]
fn several_initial_states_reveal_coexisting_attractors() {
    let text = r#"
title = "two attractors"
output = "two"
backend = "cpu"
[plot]
kind = "chaos_map"
measure = "period"
x = { param = "kp", range = [7600.0, 7620.0], steps = 2 }
y = { param = "kd", range = [-0.9, -0.899], steps = 2 }
x0 = [[0.0, 0.0, 0.0, 0.0], [10.0, 0.0, -10.0, 0.0]]
transient_periods = 1000
periods = 300
steps_per_period = 400
max_period = 64
"#;
    let r = build(&scene(text, &[]).unwrap(), &RunContext::default()).unwrap();
    let attractors = column(&r, "attractors");
    let period = column(&r, "period");
    let lle = column(&r, "lle_tau");
    for c in 0..2 {
        assert_eq!((attractors[c], period[c]), (2.0, 37.0), "kp cell {c}");
        assert!((-0.033..=-0.002).contains(&lle[c]), "{}", lle[c]);
    }
    assert_eq!(&column(&r, "escaped")[..2], &[0.0, 0.0]);
    assert!(r
        .provenance
        .iter()
        .any(|(k, v)| k == "backend_used" && v == "cpu (f64, rayon)"));
}

/// Oracle: a cancel flag set before the run stops it with `Error::Interrupted`.
#[test]
fn a_cancelled_map_is_interrupted() {
    let s = scene(KP_KD, &[]).unwrap();
    let ctx = RunContext {
        cancel: Arc::new(AtomicBool::new(true)),
        ..RunContext::default()
    };
    assert!(matches!(build(&s, &ctx), Err(Error::Interrupted)));
}

/// Oracle: the allowed ranges stated in the spec's docs; each error names its field.
#[test]
fn invalid_fields_name_the_field() {
    let cases: [(&[&str], &str); 13] = [
        (&["plot.x0=\"nowhere\""], "plot.x0"),
        (&["plot.x.steps=1"], "plot.x.steps"),
        (&["plot.y.param=kp"], "plot.y.param"),
        (&["plot.y.param=kq"], "plot.y.param"),
        (&["plot.x.range=[-1.0, 2.0]"], "plot.x.range[0]"),
        (&["plot.periods=1"], "plot.periods"),
        (&["plot.max_period=151"], "plot.max_period"),
        (&["plot.shown_periods=13"], "plot.shown_periods"),
        (&["plot.steps_per_period=8"], "plot.steps_per_period"),
        (&["plot.dead_band=-1.0"], "plot.dead_band"),
        (&["plot.x0=[[0.0, 2000.0, 0.0, 0.0]]"], "plot.x0[0][1]"),
        (&["plot.lle_limit=0.0"], "plot.lle_limit"),
        (
            &["model=full", "plot.y.param=ka", "plot.y.range=[-0.5, 0.5]"],
            "plot.y.range",
        ),
    ];
    for (sets, field) in cases {
        let e = scene(KP_KD, sets).unwrap_err().to_string();
        assert!(e.contains(field), "{sets:?}: {e}");
    }
    let e = scene(KP_KD, &["plot.colour=1"]).unwrap_err().to_string();
    assert!(e.contains("colour"), "{e}");
    assert!(matches!(scene(KP_KD, &[]).unwrap().plot, Plot::ChaosMap(_)));
}

/// Oracle: the scene files as committed; each validates as a chaos map with the measure its
/// name says.
#[test]
fn committed_chaos_scenes_validate() {
    use maglev_bif::scene::plot::chaos_map::Measure;
    for (file, measure) in [
        ("chaos_kp_kd_lyapunov", Measure::Lyapunov),
        ("chaos_kp_omega_period", Measure::Period),
        ("chaos_f0_omega_lyapunov", Measure::Lyapunov),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(format!("{file}.toml"));
        let s = Scene::load(Some(&path), &[]).unwrap();
        assert_eq!(s.output, file);
        match s.plot {
            Plot::ChaosMap(spec) => assert_eq!(spec.measure, measure, "{file}"),
            other => panic!("{file}: {other:?}"),
        }
    }
}

/// Oracle: MODEL.md §7.6: the full model at Omega = 3.4 oscillates at 30 kN (P1, |x| ~ 1 mm)
/// and reaches the rail at 200 kN and above.
#[test]
fn full_model_map_reports_rail_contact() {
    let text = r#"
title = "contact"
output = "contact"
model = "full"
[plot]
kind = "chaos_map"
measure = "period"
x = { param = "F0", range = [3.0e4, 3.0e5], steps = 2 }
y = { param = "Omega", range = [3.4, 3.41], steps = 2 }
transient_periods = 100
periods = 40
steps_per_period = 200
max_period = 8
"#;
    let r = build(&scene(text, &[]).unwrap(), &RunContext::default()).unwrap();
    let status = column(&r, "status");
    let lle = column(&r, "lle");
    assert_eq!((status[0], column(&r, "period")[0]), (0.0, 1.0), "30 kN");
    assert!(lle[0] < 0.0);
    assert_eq!(status[1], 5.0, "300 kN");
    assert!(lle[1].is_nan());
    match &raster(&r).scale {
        Scale::Categorical { labels, .. } => assert_eq!(labels.last().unwrap(), "rail contact"),
        s => panic!("{s:?}"),
    }
}
