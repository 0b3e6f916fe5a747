//! Scale-out through the real binary: progress lines in logs, shards and merge, resume
//! after SIGKILL.

use crate::common::scenes::temp_dir;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};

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
    let out = temp_dir("scale-progress");
    let mut args = vec!["render", "--backend", "cpu", "--progress-interval", "0.001"];
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend(SMALL_FIG13);
    let run = command().args(&args).output().expect("the binary starts");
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

/// The variables from which `render` takes its shard without a flag.
const SCHEDULER_ENV: [&str; 4] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_COUNT",
    "JOB_COMPLETION_INDEX",
];

/// The binary as a command, with the scheduler's variables cleared (a test run inside a
/// batch job must not turn every render into a shard).
fn command() -> Command {
    let mut cmd = Command::new(bin());
    for v in SCHEDULER_ENV {
        cmd.env_remove(v);
    }
    cmd
}

/// Runs the binary; panics unless it exits 0. Returns stderr.
fn ok(args: &[&str]) -> String {
    let run = command().args(args).output().expect("the binary starts");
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
        for v in SCHEDULER_ENV {
            cmd.env_remove(v);
        }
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
                command()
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
    let single = temp_dir(&format!("scale-{name}-single"));
    let sharded = temp_dir(&format!("scale-{name}-sharded"));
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
    let out = temp_dir("scale-merge-errors");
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
    let run = command()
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
    let whole = temp_dir("scale-resume-whole");
    let killed = temp_dir("scale-resume-killed");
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
    let mut child = command()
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

/// The CSV of a run in `dir`: its header cells and rows of numbers (NaN for empty cells).
fn csv(dir: &Path, stem: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join(format!("{stem}.csv"))).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let cell = |c: &str| c.parse().unwrap_or(f64::NAN);
    let rows = lines.map(|l| l.split(',').map(cell).collect()).collect();
    (head, rows)
}

/// `render` of `scene` into `out` with `env` set (the scheduler's variables cleared
/// first); stderr.
fn render_with(scene: &[String], out: &Path, extra: &[&str], env: &[(&str, &str)]) -> String {
    let mut cmd = command();
    cmd.arg("render").args(scene).args(extra);
    cmd.args(["--out", out.to_str().unwrap()]);
    cmd.envs(env.iter().copied());
    let run = cmd.output().expect("the binary starts");
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert_eq!(run.status.code(), Some(0), "{extra:?}: {stderr}");
    stderr
}

/// Oracle: the same map in one piece on the same backend (byte for byte: every cell is
/// integrated on its own), and the f64 CPU backend, itself cut into 4 chunks, to the
/// GPU = CPU tolerance of tests/gpu_lyapunov.rs for f64 (every non-chaotic cell has the
/// CPU's class and period, periodic ones its exponent to 1e-9 relative). The device's
/// storage-binding limit is lowered to 2 KiB, below the 48 cells' period-ring buffer
/// (48 x 8 periods x 4 states x 8 bytes = 12 KiB), so the map must run in several tiles.
#[test]
fn a_map_over_the_storage_binding_runs_in_tiles_on_the_gpu_and_matches_the_cpu() {
    // Mostly periodic cells (P1, P2, P3 and longer), a few chaotic ones.
    let scene = chaos(&[
        "--precision",
        "f64",
        "--set",
        "plot.transient_periods=200",
        "--set",
        "plot.x.range=[7600.0, 12500.0]",
        "--set",
        "plot.y.range=[-1.5, -0.5]",
    ]);
    let stem = "chaos_kp_kd_lyapunov";
    let (tiled, whole, cpu) = (
        temp_dir("scale-tiles-gpu"),
        temp_dir("scale-whole-gpu"),
        temp_dir("scale-tiles-cpu"),
    );
    let lowered = [("MAGLEV_BIF_TEST_MAX_STORAGE_BINDING", "2048")];
    let log = render_with(&scene, &tiled, &["--backend", "gpu"], &lowered);
    let tiles: u32 = log
        .split("ran in ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no tiles line in:\n{log}"));
    assert!(tiles >= 3, "{log}");
    let log = render_with(&scene, &whole, &["--backend", "gpu"], &[]);
    assert!(!log.contains("tiles"), "{log}");
    same_files("gpu tiled", &files(&whole), &files(&tiled));
    let log = render_with(
        &scene,
        &cpu,
        &["--backend", "cpu", "--chunk-steps", "4e5"],
        &[],
    );
    assert!(
        log.contains("checkpoint: 4 chunks of at most 12 cells"),
        "{log}"
    );
    let ((head, g), (_, c)) = (csv(&tiled, stem), csv(&cpu, stem));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let (status, period, lle) = (col("status"), col("period_periods"), col("lle_tau_per_tau"));
    assert_eq!(g.len(), 48);
    let mut periodic = 0;
    for (g, c) in g.iter().zip(&c) {
        if c[status] == 1.0 {
            continue; // chaotic: orbits separate point by point
        }
        assert_eq!(g[status], c[status], "{g:?} vs {c:?}");
        assert_eq!(g[period].to_bits(), c[period].to_bits(), "{g:?} vs {c:?}");
        if c[status] == 0.0 {
            periodic += 1;
            let rel = (g[lle] - c[lle]).abs() / c[lle].abs();
            assert!(rel < 1e-9, "{g:?} vs {c:?}");
        }
    }
    assert!(periodic >= 10, "only {periodic} periodic cells");
    for d in [tiled, whole, cpu] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Oracle: the same map in one chunk; on the CPU every cell is integrated on its own, so
/// the map cut into 4 chunks (checkpointed tiles) writes the same files byte for byte.
#[test]
fn a_map_in_tiles_equals_the_map_in_one_piece_on_the_cpu() {
    let scene = chaos(&["--backend", "cpu"]);
    let (tiled, whole) = (
        temp_dir("scale-tiles-cpu-bits"),
        temp_dir("scale-whole-cpu-bits"),
    );
    let log = render_with(&scene, &tiled, &["--chunk-steps", "1e5"], &[]);
    assert!(
        log.contains("checkpoint: 4 chunks of at most 12 cells"),
        "{log}"
    );
    let log = render_with(&scene, &whole, &[], &[]);
    assert!(!log.contains("checkpoint:"), "{log}");
    same_files("cpu tiled", &files(&whole), &files(&tiled));
    for d in [tiled, whole] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Oracle: the part worked out by hand: task 13 of an array of 8 tasks numbered from 10 is
/// part 3 of 8; `--no-shard` renders the whole scene in the same environment.
#[test]
fn a_slurm_array_task_renders_its_shard_without_a_flag_unless_no_shard() {
    let out = temp_dir("scale-slurm-env");
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "13"),
        ("SLURM_ARRAY_TASK_MIN", "10"),
        ("SLURM_ARRAY_TASK_COUNT", "8"),
    ];
    let scene = chaos(&["--backend", "cpu"]);
    let log = render_with(&scene, &out, &["-q"], &slurm);
    assert!(log.contains("shard 3/8 from SLURM_ARRAY_TASK_ID"), "{log}");
    let written: Vec<String> = files(&out.join("chaos_kp_kd_lyapunov.shards"))
        .into_keys()
        .collect();
    assert_eq!(written, ["part-0003-of-0008.chunk"]);
    assert!(!out.join("chaos_kp_kd_lyapunov.png").exists());
    let log = render_with(&scene, &out, &["-q", "--no-shard"], &slurm);
    assert!(!log.contains("shard"), "{log}");
    assert!(out.join("chaos_kp_kd_lyapunov.png").exists());
    std::fs::remove_dir_all(out).unwrap();
}

/// Oracle: the same command with `--points` run in one piece. The checkpointed run (8
/// chunks) is stopped with SIGKILL once every chunk is on disk (paused after the sweep,
/// before any file is written: `MAGLEV_BIF_TEST_PAUSE=sweep`); the same command reuses all
/// 8 and writes the same files, the points table included, byte for byte.
#[test]
fn points_are_checkpointed_and_a_resumed_run_writes_the_same_points() {
    let (whole, killed) = (
        temp_dir("scale-points-whole"),
        temp_dir("scale-points-killed"),
    );
    let scene = fig13(&["--backend", "cpu", "--points"]);
    let args = |out: &Path, extra: &[&str]| {
        let mut a: Vec<String> = vec!["render".into(), "--out".into(), out.display().to_string()];
        a.extend(scene.iter().cloned());
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    ok(&args(&whole, &[])
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    let chunked = args(&killed, &["--chunk-steps", "2.2e5"]);
    let mut child = command()
        .args(&chunked)
        .env("MAGLEV_BIF_TEST_PAUSE", "sweep")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let paused = std::io::BufRead::lines(stderr)
        .map_while(Result::ok)
        .any(|l| l.contains("paused at sweep"));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(paused, "the run ended without pausing after its sweep");
    let log = ok(&chunked.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(log.contains("reused 8 of 8 chunks"), "{log}");
    let (a, b) = (files(&whole), files(&killed));
    assert!(
        a.keys().any(|k| k.ends_with(".points.csv")),
        "{:?}",
        a.keys()
    );
    same_files("points resume", &a, &b);
    for d in [whole, killed] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Oracle: the rule of the module doc of `shard` (a continuation keeps no boundary state,
/// so it cannot resume): a continuation longer than one chunk says so and leaves no
/// checkpoint behind.
#[test]
fn a_long_continuation_diagram_says_that_it_cannot_resume() {
    let out = temp_dir("scale-continuation");
    let scene: Vec<String> = [
        "scenes/fig13_bifurcation_kp_continuation.toml",
        "--set",
        "plot.x.steps=24",
        "--set",
        "plot.transient_periods=30",
        "--set",
        "plot.samples=10",
        "--set",
        "plot.steps_per_period=64",
        "--chunk-steps",
        "1e4",
    ]
    .map(String::from)
    .to_vec();
    let log = render_with(&scene, &out, &[], &[]);
    let note = "resume is not available for continuation diagrams because";
    assert!(log.contains(note), "{log}");
    assert!(!out
        .join(".fig13_bifurcation_kp_continuation.resume")
        .exists());
    std::fs::remove_dir_all(out).unwrap();
}

/// Oracle: the same diagram in one piece on the same backend, byte for byte (a column's
/// value and its instances do not depend on the columns run beside it). With the device's
/// storage-binding limit lowered to 64 KiB, below the 48 columns' histogram (48 x 1000 bins
/// x 4 bytes = 188 KiB), the GPU must run the diagram in chunks of columns.
#[test]
fn a_diagram_over_the_storage_binding_runs_in_chunks_on_the_gpu_with_identical_data() {
    let scene = fig13(&[
        "--backend",
        "gpu",
        "--precision",
        "f32",
        "--set",
        "plot.bins=1000",
    ]);
    let (chunked, whole) = (
        temp_dir("scale-diagram-chunks"),
        temp_dir("scale-diagram-whole"),
    );
    let lowered = [("MAGLEV_BIF_TEST_MAX_STORAGE_BINDING", "65536")];
    let log = render_with(&scene, &chunked, &[], &lowered);
    let chunks: u32 = log
        .split("checkpoint: ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no checkpoint line in:\n{log}"));
    assert!(chunks >= 3, "{log}");
    let log = render_with(&scene, &whole, &[], &[]);
    assert!(!log.contains("checkpoint:"), "{log}");
    same_files("gpu diagram chunks", &files(&whole), &files(&chunked));
    for d in [chunked, whole] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
