//! The automatic backend and the portable GPU backends (issue 12 items 2 and 3), through the
//! real binary: `auto` without any Vulkan driver renders on the CPU and says so, `gpu` then
//! fails clearly; with lavapipe `auto` takes it; tests and `devices` see it on Vulkan.

use crate::common::scenes::temp_dir;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_maglev-bif");

/// Runs the binary with `args` and `env`; exit code and stderr.
fn run(args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let mut c = Command::new(BIN);
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().expect("the binary starts");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The README's first command (`render`, the embedded default scene) made small enough for
/// a test with `--set`; the scene file and the code path are the default ones.
fn render_default(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let mut a = vec![
        "render",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "plot.x.steps=24",
        "--set",
        "plot.transient_periods=10",
        "--set",
        "plot.samples=20",
        "--set",
        "plot.steps_per_period=100",
    ];
    a.extend(extra);
    run(&a, env)
}

/// Oracle: the files on disk and the exit code. With the Vulkan loader pointed at no driver
/// (the GL llvmpipe adapter that EGL may still show is never a default choice), `render`
/// writes the default figure on the CPU and prints that it did and why; `--backend gpu` then
/// fails with the no-adapter error and writes nothing.
#[test]
fn without_a_vulkan_driver_auto_renders_on_the_cpu_and_gpu_fails_clearly() {
    let dir = temp_dir("backend-novk");
    let no_vulkan = [("VK_ICD_FILENAMES", "/nonexistent")];
    let out = dir.join("auto");
    let (code, stderr) = render_default(&out, &[], &no_vulkan);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(out.join("fig13_bifurcation_kp.png").is_file(), "{stderr}");
    assert!(
        stderr.contains("backend auto: cpu (f64, rayon): no GPU adapter found"),
        "{stderr}"
    );
    let out = dir.join("gpu");
    let (code, stderr) = render_default(&out, &["--backend", "gpu"], &no_vulkan);
    // Exit 1: the machine, not the input, is at fault (as before `auto` existed).
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("no GPU adapter found") && stderr.contains("--backend cpu"),
        "{stderr}"
    );
    assert!(!out.join("fig13_bifurcation_kp.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the adapter lavapipe reports (Vulkan, device type Cpu) and BENCHMARKS.md's rule
/// (the software adapter where it was measured faster than the CPU backend): `auto` takes
/// lavapipe in f32 (3.1e8 vs 2.2e8 instance-steps/s) and the CPU in f64 (1.6e8 vs 2.2e8),
/// naming the measurement either way; a continuation, which the GPU cannot run, goes to the
/// CPU without an error.
#[test]
fn with_lavapipe_auto_takes_the_software_adapter_and_continuation_the_cpu() {
    crate::common::gpu();
    let dir = temp_dir("backend-auto");
    let out = dir.join("out");
    for (precision, chosen) in [("f32", "gpu llvmpipe"), ("f64", "cpu (f64, rayon)")] {
        let (code, stderr) = render_default(&out, &["--precision", precision], &[]);
        assert_eq!(code, Some(0), "{stderr}");
        let line = stderr
            .lines()
            .find(|l| l.contains(&format!("backend auto: {chosen}")));
        let line = line.unwrap_or_else(|| panic!("{precision}: {stderr}"));
        assert!(
            line.contains("instance-steps/s measured (BENCHMARKS.md)"),
            "{line}"
        );
        if precision == "f32" {
            assert!(line.contains("(Vulkan, Cpu) (f32)"), "{line}");
        }
    }
    let (code, stderr) = render_default(
        &out,
        &["--set", "plot.x0=\"continue\"", "--set", "plot.x.steps=4"],
        &[],
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("x0 = continue runs on the CPU"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: what lavapipe is (GPU_NOTES.md: Vulkan, type Cpu). The GL build adds a GL llvmpipe
/// adapter on machines with EGL, but the default choice, the tests' adapter and `devices`'
/// first entry stay lavapipe on Vulkan; `devices` names each adapter's backend.
#[test]
fn tests_and_devices_see_lavapipe_on_vulkan() {
    let ctx = crate::common::gpu();
    assert_eq!(ctx.summary.backend, "Vulkan", "{:?}", ctx.summary);
    let out = Command::new(BIN).arg("devices").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("llvmpipe") && text.contains("backend Vulkan, type Cpu"),
        "{text}"
    );
    let adapters = text.lines().filter(|l| l.starts_with('[')).count();
    let backends = text
        .lines()
        .filter(|l| l.trim_start().starts_with("backend "))
        .count();
    assert_eq!(adapters, backends, "{text}");
}
