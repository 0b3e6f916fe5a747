//! Scale-out through the real binary: progress lines in logs, shards and merge, resume
//! after SIGKILL.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A fresh, empty folder under the system temp dir, unique to this test and process.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("maglev-bif-scale-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The default scene (Figure 13) reduced to 40 columns over kp = 5000..13000 (no instance
/// stops there) x its 4 initial states, 120 + 40 periods of 64 steps: 40 x 4 x 160 x 64 =
/// 1 638 400 instance-steps.
const SMALL_FIG13: [&str; 10] = [
    "--set",
    "plot.x.range=[5000.0, 13000.0]",
    "--set",
    "plot.x.steps=40",
    "--set",
    "plot.transient_periods=120",
    "--set",
    "plot.samples=40",
    "--set",
    "plot.steps_per_period=64",
];

/// Whether `s` is a number in e-notation or plain (as the progress lines write them).
fn number(s: &str) -> bool {
    s.parse::<f64>().is_ok_and(f64::is_finite)
}

/// `12.3 s`, `4 min 05 s`, `2 h 07 min` or `unknown`.
fn duration(s: &str) -> bool {
    let w: Vec<&str> = s.split(' ').collect();
    match w.as_slice() {
        ["unknown"] => true,
        [v, "s"] => number(v),
        [m, "min", s, "s"] | [m, "h", s, "min"] => number(m) && number(s),
        _ => false,
    }
}

/// Oracle: the line format of the issue (percent, instance-steps/s, ETA; then a summary with
/// the run's instance-steps, 1 638 400 from the scene's size by hand). With stderr a pipe (not
/// a terminal) and a 1 ms interval every progress line and the summary are checked word by
/// word; no timing is asserted beyond the run lasting longer than one interval.
#[test]
fn a_log_gets_progress_lines_with_percent_rate_and_eta_and_a_summary() {
    let out = temp_dir("progress");
    let mut args = vec!["render", "--backend", "cpu", "--progress-interval", "0.001"];
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend(SMALL_FIG13);
    let run = Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
        .args(&args)
        .output()
        .expect("the binary starts");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    let mut progress = 0;
    let mut summary = None;
    for line in stderr.lines().filter(|l| l.starts_with("cpu: ")) {
        let rest = &line["cpu: ".len()..];
        if let Some(done) = rest.strip_prefix("done, ") {
            // 1.64e6 instance-steps in 0.3 s, 2.7e6 instance-steps/s
            let (steps, rest) = done.split_once(" instance-steps in ").expect(line);
            let (time, rate) = rest.split_once(", ").expect(line);
            assert!(duration(time), "{line}");
            assert!(
                number(rate.strip_suffix(" instance-steps/s").expect(line)),
                "{line}"
            );
            summary = Some(steps.parse::<f64>().expect(line));
            continue;
        }
        // 42.0% of 1.64e6 instance-steps, 2.7e6 instance-steps/s, ETA 0.1 s
        let (pct, rest) = rest.split_once("% of ").expect(line);
        let pct: f64 = pct.parse().expect(line);
        assert!((0.0..=100.0).contains(&pct), "{line}");
        let (total, rest) = rest.split_once(" instance-steps, ").expect(line);
        assert_eq!(total, "1.64e6", "{line}");
        let (rate, eta) = rest.split_once(" instance-steps/s, ETA ").expect(line);
        assert!(number(rate) && duration(eta), "{line}");
        progress += 1;
    }
    assert!(progress >= 1, "no progress line in:\n{stderr}");
    assert_eq!(summary, Some(1.64e6), "{stderr}");
}

/// The binary's path.
fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_maglev-bif")
}

/// Runs the binary; panics unless it exits 0. Returns stderr.
fn ok(args: &[&str]) -> String {
    let run = Command::new(bin())
        .args(args)
        .output()
        .expect("the binary starts");
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert_eq!(run.status.code(), Some(0), "{args:?}: {stderr}");
    stderr
}

/// Every file under `dir` (relative path -> bytes), except the shard folders.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if rel.ends_with(".shards") || rel.starts_with(".") {
                continue;
            }
            match p.is_dir() {
                true => stack.push(p),
                false => {
                    out.insert(rel, std::fs::read(&p).unwrap());
                }
            }
        }
    }
    out
}

/// Asserts that `a` and `b` hold the same files with the same bytes (naming the others).
fn same_files(name: &str, a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>) {
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{name}: the same files"
    );
    let differ: Vec<&String> = a.keys().filter(|k| a[*k] != b[*k]).collect();
    assert!(differ.is_empty(), "{name}: {differ:?} differ");
}

/// A reduced Figure 13: 48 columns x its 4 initial states, 100 + 40 periods of 64 steps,
/// automatic y range (1.7e6 instance-steps).
fn fig13(extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "scenes/fig13_bifurcation_kp.toml",
        "--set",
        "plot.x.steps=48",
        "--set",
        "plot.transient_periods=100",
        "--set",
        "plot.samples=40",
        "--set",
        "plot.steps_per_period=64",
        "--set",
        "plot.bins=120",
    ]
    .map(String::from)
    .to_vec();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// A reduced kp x kd chaos map: 8 x 6 cells, 20 + 40 periods of 64 steps.
fn chaos(extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "scenes/chaos_kp_kd_lyapunov.toml",
        "--set",
        "plot.x.steps=8",
        "--set",
        "plot.y.steps=6",
        "--set",
        "plot.transient_periods=20",
        "--set",
        "plot.periods=40",
        "--set",
        "plot.steps_per_period=64",
        "--set",
        "plot.max_period=8",
    ]
    .map(String::from)
    .to_vec();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// Runs the 8 shards of `scene` into `out`, two at a time: with GNU parallel when it is
/// installed (as in CI), else two child processes at a time.
fn run_shards(scene: &[String], out: &Path) {
    let mut base: Vec<String> = vec!["render".into(), "-q".into()];
    base.extend(scene.iter().cloned());
    base.extend(["--out".into(), out.display().to_string()]);
    let has_parallel = Command::new("parallel").arg("--version").output().is_ok();
    if has_parallel {
        let mut cmd = Command::new("parallel");
        cmd.args(["-j2", "--halt", "now,fail=1", bin()]).args(&base);
        cmd.args([
            "--shard", "{}/8", ":::", "0", "1", "2", "3", "4", "5", "6", "7",
        ]);
        let run = cmd.output().expect("parallel runs");
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        return;
    }
    for pair in [[0, 1], [2, 3], [4, 5], [6, 7]] {
        let children: Vec<_> = pair
            .iter()
            .map(|i| {
                Command::new(bin())
                    .args(&base)
                    .args(["--shard", &format!("{i}/8")])
                    .stderr(Stdio::piped())
                    .spawn()
                    .expect("the binary starts")
            })
            .collect();
        for c in children {
            let run = c.wait_with_output().unwrap();
            assert!(
                run.status.success(),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
        }
    }
}

/// `scene` in one process and as 8 merged shards on `backend`: the same files byte for byte.
fn shards_merge_to_the_single_run(name: &str, scene: &[String], backend: &str) {
    let single = temp_dir(&format!("{name}-single"));
    let sharded = temp_dir(&format!("{name}-sharded"));
    let mut args: Vec<&str> = vec!["render", "-q", "--backend", backend];
    args.extend(scene.iter().map(String::as_str));
    args.extend(["--out", single.to_str().unwrap()]);
    ok(&args);
    let mut scene = scene.to_vec();
    scene.extend(["--backend".into(), backend.into()]);
    run_shards(&scene, &sharded);
    ok(&["merge", "-q", sharded.to_str().unwrap()]);
    let (a, b) = (files(&single), files(&sharded));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{name}: the same files"
    );
    for (k, v) in &a {
        assert!(
            v == &b[k],
            "{name}: {k} differs between the single run and the merge"
        );
    }
    assert!(a.keys().any(|k| k.ends_with(".png")) && a.keys().any(|k| k.contains(".zarr/")));
}

/// Oracle: a single-process run of the same scene, backend and precision; every file (PNG,
/// CSV, npy, Zarr chunks, resolved scene) is compared byte for byte, hence sha256-equal.
#[test]
fn eight_shards_of_a_reduced_fig13_merge_to_the_single_run_on_cpu_and_gpu_f32() {
    shards_merge_to_the_single_run("fig13-cpu", &fig13(&[]), "cpu");
    shards_merge_to_the_single_run("fig13-gpu", &fig13(&["--precision", "f32"]), "gpu");
}

/// Oracle: as above, for a chaos map cut into ranges of cells.
#[test]
fn eight_shards_of_a_reduced_chaos_map_merge_to_the_single_run_on_cpu_and_gpu_f32() {
    shards_merge_to_the_single_run("chaos-cpu", &chaos(&[]), "cpu");
    shards_merge_to_the_single_run("chaos-gpu", &chaos(&["--precision", "f32"]), "gpu");
}

/// Oracle: the names of the shards removed, damaged or run with another scene by hand.
#[test]
fn merge_names_missing_corrupt_and_foreign_shards_and_exits_2() {
    let out = temp_dir("merge-errors");
    let mut scene = fig13(&["--backend", "cpu"]);
    run_shards(&scene, &out);
    let dir = out.join("fig13_bifurcation_kp.shards");
    let part = |i: u32| dir.join(format!("part-{i:04}-of-0008.chunk"));
    std::fs::remove_file(part(3)).unwrap();
    let mut bytes = std::fs::read(part(5)).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(part(5), bytes).unwrap();
    // Part 6 of a scene with another parameter, into the same folder.
    scene.extend([
        "--set".into(),
        "params.kd=-0.8".into(),
        "--shard".into(),
        "6/8".into(),
    ]);
    let mut args = vec!["render", "-q", "--out", out.to_str().unwrap()];
    args.extend(scene.iter().map(String::as_str));
    ok(&args);
    let run = Command::new(bin())
        .args(["merge", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("part-0005-of-0008.chunk is corrupt"),
        "{stderr}"
    );
    assert!(
        stderr.contains("part-0006-of-0008.chunk belongs to another scene"),
        "{stderr}"
    );
    assert!(
        stderr.contains("missing: part-0003-of-0008.chunk"),
        "{stderr}"
    );
    assert!(!out.join("fig13_bifurcation_kp.png").exists());
}

/// Oracle: an uninterrupted run of the same command. The run is killed with SIGKILL once
/// half of its 8 chunks are on disk (watched, not timed); the same command then reuses them
/// and writes the same files byte for byte.
#[test]
fn a_run_killed_at_half_resumes_from_its_chunks_with_identical_data() {
    let whole = temp_dir("resume-whole");
    let killed = temp_dir("resume-killed");
    // 48 columns x 4 states x 140 periods x 64 steps = 1.7e6 instance-steps: 8 chunks.
    let scene = fig13(&["--backend", "cpu", "--chunk-steps", "2.2e5"]);
    let args = |out: &Path| {
        let mut a: Vec<String> = vec!["render".into(), "--out".into(), out.display().to_string()];
        a.extend(scene.iter().cloned());
        a
    };
    let a = args(&whole);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let b = args(&killed);
    let mut child = Command::new(bin())
        .args(&b)
        .stderr(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let chunks = killed.join(".fig13_bifurcation_kp.resume");
    let count = || {
        std::fs::read_dir(&chunks).map_or(0, |d| {
            d.flatten()
                .filter(|e| e.path().extension().is_some_and(|x| x == "chunk"))
                .count()
        })
    };
    while count() < 4 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before half its chunks"
        );
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = count();
    assert!(!killed.join("fig13_bifurcation_kp.png").exists());
    let stderr = ok(&b.iter().map(String::as_str).collect::<Vec<_>>());
    let reused = format!("reused {done} of 8 chunks");
    assert!(stderr.contains(&reused), "{reused} not in:\n{stderr}");
    same_files("resume", &files(&whole), &files(&killed));
    assert!(
        !chunks.exists(),
        "the checkpoint is removed once the set is written"
    );
}
