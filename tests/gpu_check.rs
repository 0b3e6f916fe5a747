//! `scripts/gpu-check.sh`: its small run is green on the software adapter, a failing step
//! fails it, and the budget lets its full-size runs through with its explicit `--budget`.

use maglev_bif::budget::{scene_cost, Budget, DEFAULT_STEPS};
use maglev_bif::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/gpu-check.sh")
}

/// Runs the script `--small --no-build` with `bin` as the binary; exit code and stdout.
fn run_small(bin: &str, out: &Path) -> (Option<i32>, String) {
    crate::common::gpu();
    let o = Command::new("bash")
        .arg(script())
        .args(["--small", "--no-build", "--out"])
        .arg(out)
        .env("MAGLEV_BIF", bin)
        .output()
        .expect("bash starts");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

/// Oracle: the script's own table (every step ok, the points parity within its bounds) and
/// the JSON it saved parsing as such.
#[test]
fn gpu_check_small_is_green_on_the_software_adapter() {
    let out = std::env::temp_dir().join(format!("maglev-bif-gpu-check-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (code, table) = run_small(env!("CARGO_BIN_EXE_maglev-bif"), &out);
    assert_eq!(code, Some(0), "{table}");
    for step in [
        "parity-points",
        "bench-f32",
        "bench-f64",
        "tune-f32",
        "kp-diagram",
        "lyapunov-map",
    ] {
        let line = table.lines().find(|l| l.starts_with(step)).unwrap_or("");
        assert!(line.contains("| ok "), "{step}: {table}");
    }
    assert!(table.contains("llvmpipe"), "{table}");
    for p in ["f32", "f64"] {
        let json = std::fs::read_to_string(out.join(format!("bench-{p}.json"))).unwrap();
        let j: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(j["sweep"]["rates"][0]["precision"], p);
    }
    let tune = std::fs::read_to_string(out.join("tune-f32.json")).unwrap();
    let j: serde_json::Value = serde_json::from_str(&tune).unwrap();
    assert_eq!(j["identical_results"], true);
    let line = table.lines().find(|l| l.starts_with("tune-f32")).unwrap();
    assert!(line.contains("best: lanes "), "{table}");
    std::fs::remove_dir_all(&out).unwrap();
}

/// Oracle: a binary that always fails (`false`): every step fails, so the script must.
#[test]
fn gpu_check_fails_when_a_step_fails() {
    let out = std::env::temp_dir().join(format!("maglev-bif-gpu-fail-{}", std::process::id()));
    let (code, table) = run_small("/bin/false", &out);
    assert_eq!(code, Some(1), "{table}");
    assert!(table.contains("FAIL"), "{table}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Oracle: the budget's own rule. The full-size scenes are above the default budget, so
/// the script's explicit `--budget 1e12` is needed and suffices; their memory estimate
/// fits a GPU node (under 32 GiB).
#[test]
fn budget_lets_the_full_size_gpu_check_runs_through_with_its_budget() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/gpu-check");
    let text = std::fs::read_to_string(script()).unwrap();
    assert!(text.contains("budget=(--budget 1e12)"));
    for name in ["kp_diagram.toml", "lyapunov_map.toml"] {
        let scene = Scene::load(Some(&dir.join(name)), &[]).unwrap();
        let cost = scene_cost(&scene, false);
        assert!(cost.instance_steps > DEFAULT_STEPS, "{name}: {cost:?}");
        let work_only = Budget {
            steps: 1e12,
            any_work: false,
        };
        assert!(cost.instance_steps <= work_only.steps, "{name}: {cost:?}");
        assert!(
            cost.peak_bytes < 32.0 * (1u64 << 30) as f64,
            "{name}: {cost:?}"
        );
    }
}
