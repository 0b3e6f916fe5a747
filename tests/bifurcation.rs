//! `kind = "bifurcation"` through the library and the real binary, and the `devices` and
//! `bench` subcommands.

use crate::common::scenes::{column, run_binary, temp_dir, BOUNDARY_DIAGRAM};
use maglev_bif::plots::{build, RunContext};
use maglev_bif::render::Layer;
use maglev_bif::scene::Scene;

/// Exit code, stdout and stderr of the binary (Mesa quietened with a private runtime dir).
fn run(args: &[&str]) -> (Option<i32>, String, String) {
    crate::common::gpu();
    let r = run_binary(args);
    (r.code, r.stdout, r.stderr)
}

/// Oracle: MODEL.md §7.3 (kp <= 3750 diverges, slowly near the boundary; 4000-5500 stays
/// bounded) and the table's own counts: the columns where every instance diverged are
/// exactly the bands, never data; the raster holds every sample of the completed instances.
#[test]
fn diagram_marks_diverged_columns_and_draws_only_completed_instances() {
    for backend in ["cpu", "gpu"] {
        let scene =
            Scene::from_text("small", BOUNDARY_DIAGRAM, &[format!("backend={backend}")]).unwrap();
        let r = build(&scene, &RunContext::default()).unwrap();
        let layers = &r.figure.panels[0].layers;
        let bands: Vec<(f64, f64)> = layers
            .iter()
            .filter_map(|l| match l {
                Layer::Band { x0, x1, label, .. }
                    if label.as_deref().is_some_and(|l| l.contains("(all")) =>
                {
                    Some((*x0, *x1))
                }
                _ => None,
            })
            .collect();

        let raster = layers
            .iter()
            .find_map(|l| match l {
                Layer::Raster(r) => Some(r),
                _ => None,
            })
            .unwrap();
        let x = column(&r, "kp");
        let half = 0.5 * (x[1] - x[0]);
        let empty: Vec<bool> = column(&r, "ok").iter().map(|&k| k == 0.0).collect();
        for (i, &xi) in x.iter().enumerate() {
            let banded = bands.iter().any(|&(a, b)| a < xi && xi < b);
            assert_eq!(banded, empty[i], "{backend}: column {xi}, bands {bands:?}");
        }
        assert!(
            bands.iter().any(|&(a, b)| a < 3000.0 && b > 3545.0 + half),
            "{bands:?}"
        );
        let ok: f64 = column(&r, "ok").iter().sum();
        let outside: f64 = column(&r, "outside").iter().sum();
        let drawn: f64 = raster.values.iter().sum();
        assert_eq!(drawn + outside, ok * 20.0, "{backend}");
        assert!(
            column(&r, "diverged")[0] == 2.0 && column(&r, "ok")[11] == 2.0,
            "{backend}"
        );
        assert!(raster.values.iter().all(|v| v.is_finite()));
    }
}

/// Oracle: the files' own formats (npy header, CSV row counts) and the scene's sizes.
#[test]
fn render_writes_npy_histogram_and_points_and_refuses_large_point_dumps() {
    let dir = temp_dir("bif-render");
    let scene = dir.join("small.toml");
    std::fs::write(&scene, BOUNDARY_DIAGRAM).unwrap();
    let out = dir.join("out");
    let (code, _, err) = run(&[
        "render",
        "--quiet",
        "--points",
        // The points come from the backend that drew the diagram (tests/points.rs holds the
        // GPU's to the CPU's); here the CPU's, checked against the table of the same run.
        "--backend",
        "cpu",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let npy = std::fs::read(out.join("small.npy")).unwrap();
    let header = String::from_utf8_lossy(&npy[10..npy.len().min(128)]).into_owned();
    assert!(
        header.contains("'descr': '<u4'") && header.contains("(40, 12)"),
        "{header}"
    );
    assert_eq!(npy.len() % 64, (40 * 12 * 4) % 64);
    let points = std::fs::read_to_string(out.join("small.points.csv")).unwrap();
    let mut lines = points.lines();
    assert_eq!(lines.next(), Some("kp_A_per_m,ic,n,u,du,v,dv"));
    // Every sample of every instance, in order: per (kp, ic) the sample numbers run 0, 1, ...
    // and stop at 20 for the completed instances (fewer for stopped ones); as many complete
    // instances as the per-column table counts "ok".
    let mut runs: Vec<((String, String), u32)> = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let key = (f[0].to_string(), f[1].to_string());
        let n: u32 = f[2].parse().unwrap();
        match runs.last_mut() {
            Some((k, count)) if *k == key => {
                assert_eq!(n, *count, "{line}");
                *count += 1;
            }
            _ => {
                assert_eq!(n, 0, "{line}");
                runs.push((key, 1));
            }
        }
    }
    assert!(runs.iter().all(|(_, c)| *c <= 20), "{runs:?}");
    let complete = runs.iter().filter(|(_, c)| *c == 20).count();
    let table = std::fs::read_to_string(out.join("small.csv")).unwrap();
    let mut rows = table.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let ok = header.iter().position(|h| *h == "ok").unwrap();
    let ok: f64 = rows
        .map(|l| l.split(',').nth(ok).unwrap().parse::<f64>().unwrap())
        .sum();
    assert_eq!(complete as f64, ok, "{runs:?}");
    assert!(complete > 0 && complete < 24);
    let big = dir.join("big");
    let (code, _, err) = run(&[
        "render",
        "--quiet",
        "--points",
        scene.to_str().unwrap(),
        "--set",
        "plot.x.steps=20000",
        "--out",
        big.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--points") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!big.join("small.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `devices` lists the adapter with its capabilities; `bench` prints both rates and ratios,
/// for the sweep and for the Lyapunov map.
#[test]
fn devices_and_bench_report_the_adapter_and_the_rates() {
    let (code, out, err) = run(&["devices"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("f64 (SHADER_F64)") && out.contains("limits:"),
        "{out}"
    );
    let (code, out, err) = run(&[
        "bench",
        "--size",
        "256",
        "--periods",
        "17",
        "--no-single-thread",
        "--map-side",
        "4",
        "--map-periods",
        "10",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("instance-steps/s") && out.contains("ratio gpu/cpu"),
        "{out}"
    );
    assert!(
        out.contains("lyapunov map: 4 x 4 cells") && out.contains("cells/s"),
        "{out}"
    );
    assert!(out.contains("map ratio gpu/cpu"), "{out}");
    assert!(out.contains(&crate::common::gpu().summary.name), "{out}");
    let (code, _, err) = run(&["bench", "--size", "0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--size"), "{err}");
    let (code, _, err) = run(&["bench", "--map-side", "0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--map-side"), "{err}");
}

/// Oracle: the keys `bench --json` documents, the run's own sizes, and the definitions of
/// its derived figures (GFLOP/s = rate x flops per step; ratios of the listed rates). No
/// timing is asserted.
#[test]
fn bench_json_parses_and_has_every_figure() {
    let (code, out, err) = run(&[
        "bench",
        "--json",
        "--size",
        "256",
        "--periods",
        "17",
        "--map-side",
        "4",
        "--map-periods",
        "10",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).expect("stdout is one JSON object");
    assert!(j["adapter"]["name"]
        .as_str()
        .unwrap()
        .contains(&crate::common::gpu().summary.name));
    assert_eq!(j["adapter"]["device_type"], "Cpu");
    for key in [
        "cpu_model",
        "threads",
        "f64_lanes",
        "clock_ghz",
        "peak_f64_gflops",
        "peak_f32_gflops",
    ] {
        assert!(!j["machine"][key].is_null(), "machine.{key}: {j}");
    }
    let flops = j["model"]["flops_per_rk4_step"].as_f64().unwrap();
    assert!(flops > 0.0 && j["model"]["flops_per_tangent_rk4_step"].as_f64().unwrap() > flops);
    // Counted by hand from the linearised equations with the shock and the bump off (the
    // bench defaults): fs = ze dv + v + al v v v (6), force = f cos(theta) + shock (2),
    // drive adds the three bump terms (3), ud = (drive - dl du - kap u + fs) / gam (6),
    // dv' = -ud - fs / mu (3): 20 per right-hand side, 4 x 20 + the RK4 combination of 4
    // states (13 x 4) per step.
    assert_eq!(
        j["model"]["executed_flops_per_rk4_step"],
        4 * 20 + 13 * 4,
        "{j}"
    );
    assert_eq!(j["sweep"]["instances"], 256);
    let rates = j["sweep"]["rates"].as_array().unwrap();
    let kinds: Vec<(&str, &str, Option<u64>)> = rates
        .iter()
        .map(|r| {
            (
                r["backend"].as_str().unwrap(),
                r["precision"].as_str().unwrap(),
                r["threads"].as_u64(),
            )
        })
        .collect();
    let threads = j["machine"]["threads"].as_u64();
    assert_eq!(
        kinds,
        [
            ("gpu", "f32", None),
            ("cpu", "f64", threads),
            ("cpu", "f64", Some(1)),
            ("cpu-scalar", "f64", threads)
        ]
    );
    for r in rates {
        let rate = r["instance_steps_per_s"].as_f64().unwrap();
        assert_eq!(r["instance_steps"], 256 * 17 * 200);
        assert!((r["gflops"].as_f64().unwrap() - rate * flops / 1e9).abs() <= 1e-9 * rate);
        assert!(r["percent_of_peak"].as_f64().unwrap() > 0.0, "{r}");
    }
    let rate = |i: usize| rates[i]["instance_steps_per_s"].as_f64().unwrap();
    let ratio = j["sweep"]["ratios"]["gpu_over_cpu"].as_f64().unwrap();
    assert!((ratio - rate(0) / rate(1)).abs() <= 1e-9 * ratio);
    assert!(!j["sweep"]["ratios"]["gpu_over_cpu_single"].is_null());
    let simd = j["sweep"]["ratios"]["cpu_over_cpu_scalar"]
        .as_f64()
        .unwrap();
    assert!((simd - rate(1) / rate(3)).abs() <= 1e-9 * simd);
    assert_eq!(j["map"]["cells"], 16);
    assert_eq!(j["map"]["rates"].as_array().unwrap().len(), 2);
    assert!(!j["map"]["ratios"]["gpu_over_cpu"].is_null());
    assert!(!j["map"]["cells_per_s"]["gpu"].is_null());
}
