//! `bench --tune`: every tuning candidate computes the same sweep, and the report says so in
//! a form scripts read. No timing is asserted.

use crate::common::{cli_json, gpu};
use maglev_bif::bench::tune::candidates;
use maglev_bif::bench::BenchSize;
use maglev_bif::engine::{Engine, Precision};
use maglev_bif::sweep::Progress;

/// Oracle: the default tuning's result on the same adapter; lanes, steps per dispatch and
/// batch size only regroup the same per-instance arithmetic, so every field (histogram,
/// status, extents, tails, step count) must be equal to the bit, in f32 and f64.
#[test]
fn every_tuning_candidate_gives_the_default_result_to_the_bit() {
    let (sweep, measure) = BenchSize {
        columns: 100,
        periods: 17,
    }
    .sweep()
    .unwrap();
    for precision in [Precision::F32, Precision::F64] {
        let run = |tuning| {
            Engine::Gpu {
                ctx: gpu().clone(),
                precision,
                tuning,
            }
            .run_orbits(&sweep, &measure, &Progress::hidden())
            .unwrap()
        };
        let candidates = candidates(gpu());
        assert!(candidates.len() >= 3, "{candidates:?}");
        let reference = run(candidates[0]);
        assert_eq!(reference.steps, 100 * 17 * 200);
        for t in &candidates[1..] {
            assert!(
                run(*t) == reference,
                "{precision:?} {t:?} differs from the default"
            );
        }
    }
}

/// Oracle: the documented JSON layout; the fastest row is the one with the largest rate,
/// every row integrated the whole sweep, and the lane counts are the kernels' (1, 2, 4).
#[test]
fn bench_tune_json_lists_every_candidate_and_the_fastest() {
    let v = cli_json(&[
        "bench",
        "--tune",
        "--size",
        "64",
        "--periods",
        "17",
        "--json",
    ]);
    let rows = v["candidates"].as_array().expect("candidates");
    assert_eq!(rows.len(), candidates(gpu()).len());
    assert_eq!(v["identical_results"], true);
    assert_eq!(v["sweep"]["instances"], 64);
    let rates: Vec<f64> = rows
        .iter()
        .map(|r| r["instance_steps_per_s"].as_f64().unwrap())
        .collect();
    for r in rows {
        assert_eq!(r["instance_steps"], 64 * 17 * 200);
        assert!(
            [1, 2, 4].contains(&r["lanes_used"].as_u64().unwrap()),
            "{r}"
        );
        assert!(r["seconds"].as_f64().unwrap() > 0.0);
    }
    assert!(rows[0]["lanes"].is_null() && rows[0]["steps_per_dispatch"].is_null());
    let best = v["best"].as_u64().unwrap() as usize;
    let fastest = rates.iter().cloned().fold(f64::MIN, f64::max);
    assert_eq!(rates[best], fastest);
}

/// Oracle: the documented text layout: a header naming the adapter and the sweep, one row
/// per candidate (the fastest marked `*`, exactly once) and a closing `best:` line.
#[test]
fn bench_tune_prints_a_table_and_the_best() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
        .args(["bench", "--tune", "--size", "64", "--periods", "17"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("tuning on ") && lines[0].contains("64 instances x 17 periods"));
    assert!(lines[1].contains("candidate") && lines[1].contains("instance-steps/s"));
    let rows = &lines[2..lines.len() - 1];
    assert_eq!(rows.len(), candidates(gpu()).len(), "{text}");
    assert_eq!(
        rows.iter().filter(|r| r.starts_with('*')).count(),
        1,
        "{text}"
    );
    assert!(rows.iter().all(|r| r.contains("lanes ")), "{text}");
    assert!(lines[lines.len() - 1].starts_with("best: "), "{text}");
}

/// Oracle: the documented `MAGLEV_TUNING` form: what `spec` writes `parse` reads back, and
/// bad input names the variable and what is allowed.
#[test]
fn tuning_env_form_round_trips_and_rejects_bad_input() {
    use maglev_bif::gpu::Tuning;
    let t = Tuning::parse("lanes=2, workgroup=128,steps_per_dispatch=1000").unwrap();
    assert_eq!(
        t,
        Tuning {
            lanes: Some(2),
            workgroup: Some(128),
            steps_per_dispatch: Some(1000),
            ..Tuning::default()
        }
    );
    assert_eq!(Tuning::parse(&t.spec()).unwrap(), t);
    assert_eq!(Tuning::parse("").unwrap(), Tuning::default());
    for (bad, says) in [
        ("lanes=0", "positive integer for lanes"),
        ("lanes", "key=value"),
        ("threads=4", "keys lanes, workgroup"),
        ("workgroup=x", "positive integer for workgroup"),
    ] {
        let e = Tuning::parse(bad).unwrap_err().to_string();
        assert!(
            e.contains("MAGLEV_TUNING") && e.contains(says),
            "{bad}: {e}"
        );
    }
}

/// Oracle: the kernels' supported workgroup sizes; a run with `MAGLEV_TUNING` outside them
/// stops with exit 2 naming the knob and the allowed values, a valid one runs.
#[test]
fn tuning_env_is_applied_and_checked() {
    crate::common::gpu();
    let bench = |tuning: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
            .args(["bench", "--size", "64", "--periods", "17", "--no-map"])
            .arg("--no-single-thread")
            .env("MAGLEV_TUNING", tuning)
            .output()
            .unwrap()
    };
    let bad = bench("workgroup=512");
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(
        err.contains("tuning.workgroup") && err.contains("32, 64, 128 or 256"),
        "{err}"
    );
    let good = bench("workgroup=32,lanes=1");
    assert!(
        good.status.success(),
        "{}",
        String::from_utf8_lossy(&good.stderr)
    );
}
