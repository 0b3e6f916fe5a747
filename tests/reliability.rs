//! Issue 9's reproduced cases through the real binary: output sets are transactions, an
//! interrupted run (SIGINT, SIGTERM, a second signal, SIGKILL) writes nothing new, stale sets
//! and temp files do not survive, duplicate stems are refused before any work.
//!
//! Signals are sent at a known phase without timing assumptions: the binary's test-only
//! pause (`MAGLEV_BIF_TEST_PAUSE=<phase>`, see `maglev_bif::cancel`) prints a marker on
//! stderr and waits for its cancel flag; the test signals once it has read the marker.

use crate::common::lyapunov_json;
use crate::common::scenes::{s, temp_dir};
use maglev_bif::cancel::TEST_PAUSE_ENV;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_maglev-bif");

/// A small bifurcation scene on the CPU backend (writes .png, .csv, .scene.toml, .npy).
fn small_bifurcation(output: &str) -> String {
    format!(
        "title = \"reliability\"\noutput = \"{output}\"\nbackend = \"cpu\"\n\
         [params]\nF0 = 1e6\n[image]\nwidth = 320\nheight = 200\n[plot]\nkind = \"bifurcation\"\n\
         x = {{ param = \"kp\", range = [8000.0, 9000.0], steps = 6 }}\n\
         transient_periods = 5\nsamples = 5\nsteps_per_period = 40\nbins = 40\ntail = 5\n"
    )
}

/// Every file in `dir` with its bytes (hidden ones included).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| {
                let e = e.unwrap();
                let name = e.file_name().to_string_lossy().into_owned();
                (name, std::fs::read(e.path()).unwrap_or_default())
            })
            .collect()
        })
        .unwrap_or_default()
}

/// Runs `maglev-bif render ARGS` (never paused); its exit code and stderr.
fn render(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(BIN)
        .arg("render")
        .args(args)
        .env_remove(TEST_PAUSE_ENV)
        .output()
        .expect("the binary starts");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code(), stderr)
}

/// `render ARGS`, which must succeed.
fn render_ok(args: &[&str]) {
    let (code, stderr) = render(args);
    assert_eq!(code, Some(0), "{stderr}");
}

/// Starts `render --quiet --out out scenes...` paused at `phase` and returns the child once
/// it has printed the pause marker.
fn start_paused(phase: &str, out: &Path, scenes: &[&Path]) -> Child {
    let mut child = Command::new(BIN)
        .args(["render", "--quiet", "--out", s(out)])
        .args(scenes.iter().map(|p| s(p)))
        .env(TEST_PAUSE_ENV, phase)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let stderr = child.stderr.take().expect("piped stderr");
    let mut lines = BufReader::new(stderr).lines();
    let marker = format!("maglev-bif: paused at {phase}");
    loop {
        match lines.next() {
            Some(Ok(l)) if l == marker => break,
            Some(Ok(_)) => continue,
            _ => {
                let status = child.wait().expect("wait");
                panic!("{phase}: the binary ended ({status}) without pausing");
            }
        }
    }
    // Keep draining stderr so the child never blocks on a full pipe.
    std::thread::spawn(move || lines.for_each(drop));
    child
}

fn signal(child: &Child, sig: i32) {
    let pid = child.id() as libc::pid_t;
    // SAFETY: kill(2) on our own child's pid, which is not reaped until `wait` below.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0, "kill({pid}, {sig})");
}

/// Oracle: the bytes of the first run's set, read back after a second run with another
/// parameter failed because `<stem>.npy` had been replaced by a folder (issue 9 case 1).
#[test]
fn a_failed_write_keeps_the_previous_set_byte_for_byte() {
    let dir = temp_dir("rel-failed-write");
    let (scene, out) = (dir.join("s.toml"), dir.join("dl"));
    std::fs::write(&scene, small_bifurcation("set")).unwrap();
    render_ok(&["--quiet", "--out", s(&out), s(&scene)]);
    std::fs::remove_file(out.join("set.npy")).unwrap();
    std::fs::create_dir(out.join("set.npy")).unwrap();
    let before = snapshot(&out);
    let (code, stderr) = render(&[
        "--quiet",
        "--out",
        s(&out),
        "--set",
        "params.kd=-0.8",
        s(&scene),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("set.npy"), "{stderr}");
    assert_eq!(snapshot(&out), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the out folder's files and bytes before and after. At every phase after the
/// sweep, SIGINT (exit 130) or SIGTERM (exit 143) leaves the previous set exactly as it was
/// and writes no new file, no temp file (issue 9 cases 2 and 3).
#[test]
fn a_signal_at_any_phase_writes_nothing_new_and_exits_128_plus_the_signal() {
    let dir = temp_dir("rel-phases");
    let (scene, out) = (dir.join("s.toml"), dir.join("out"));
    std::fs::write(&scene, small_bifurcation("phase")).unwrap();
    render_ok(&[
        "--quiet",
        "--out",
        s(&out),
        "--set",
        "params.kd=-0.8",
        s(&scene),
    ]);
    let before = snapshot(&out);
    let phases = ["scene", "sweep", "drawing", "encoding", "write", "commit"];
    for (i, phase) in phases.iter().enumerate() {
        let (sig, code) = match i % 2 {
            0 => (libc::SIGINT, 130),
            _ => (libc::SIGTERM, 143),
        };
        let mut child = start_paused(phase, &out, &[&scene]);
        signal(&child, sig);
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "{phase}: signal {sig}");
        assert_eq!(snapshot(&out), before, "{phase}: the folder changed");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the out folder after the run. With two scenes, SIGINT during the first one's
/// drawing stops the run: neither scene writes anything (issue 9 case 2).
#[test]
fn an_interrupt_in_the_first_scene_stops_the_second_from_running() {
    let dir = temp_dir("rel-two-scenes");
    let out = dir.join("out");
    let (a, b) = (dir.join("a.toml"), dir.join("b.toml"));
    std::fs::write(&a, small_bifurcation("first")).unwrap();
    std::fs::write(&b, small_bifurcation("second")).unwrap();
    let mut child = start_paused("drawing", &out, &[&a, &b]);
    signal(&child, libc::SIGINT);
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert_eq!(snapshot(&out), BTreeMap::new());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the out folder's listing. Two signals back to back during the write phase quit
/// (at once or at the next checkpoint) without temp files; after SIGKILL at the commit the
/// temp files remain, and the next run sweeps them (issue 9 case 3).
#[test]
fn temp_files_do_not_survive_a_double_signal_and_are_swept_after_sigkill() {
    let dir = temp_dir("rel-temps");
    let (scene, out) = (dir.join("s.toml"), dir.join("out"));
    std::fs::write(&scene, small_bifurcation("temps")).unwrap();
    let mut child = start_paused("commit", &out, &[&scene]);
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGINT);
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert_eq!(snapshot(&out), BTreeMap::new());

    let mut child = start_paused("commit", &out, &[&scene]);
    signal(&child, libc::SIGKILL);
    child.wait().unwrap();
    let left = snapshot(&out);
    assert!(
        !left.is_empty() && left.keys().all(|n| n.contains(".tmp-")),
        "SIGKILL at the commit leaves exactly the temp files: {:?}",
        left.keys()
    );
    render_ok(&["--quiet", "--out", s(&out), s(&scene)]);
    let names: Vec<String> = snapshot(&out).into_keys().collect();
    assert_eq!(
        names,
        [
            ".temps.set",
            "temps.csv",
            "temps.npy",
            "temps.png",
            "temps.scene.toml",
            "temps.zarr"
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the out folder's listing. Two scenes with one stem are refused before any work;
/// a continuation set re-rendered from rest loses its `.up.npy` / `.down.npy` (issue 9 case 4).
#[test]
fn duplicate_stems_are_refused_and_a_new_set_replaces_the_old_one_whole() {
    let dir = temp_dir("rel-stems");
    let out = dir.join("out");
    let (a, b) = (dir.join("a.toml"), dir.join("b.toml"));
    std::fs::write(&a, small_bifurcation("same")).unwrap();
    std::fs::write(
        &b,
        small_bifurcation("same").replace("F0 = 1e6", "F0 = 2e6"),
    )
    .unwrap();
    let (code, stderr) = render(&["--quiet", "--out", s(&out), s(&a), s(&b)]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("output") && stderr.contains("\"same\""),
        "{stderr}"
    );
    assert_eq!(snapshot(&out), BTreeMap::new());

    let continuation = small_bifurcation("cont").replace("[plot]\n", "[plot]\nx0 = \"continue\"\n");
    std::fs::write(&a, continuation).unwrap();
    render_ok(&["--quiet", "--out", s(&out), s(&a)]);
    assert!(out.join("cont.up.npy").exists() && out.join("cont.down.npy").exists());
    render_ok(&[
        "--quiet",
        "--out",
        s(&out),
        "--set",
        "plot.x0=\"rest\"",
        s(&a),
    ]);
    let names: Vec<String> = snapshot(&out).into_keys().collect();
    assert_eq!(
        names,
        [
            ".cont.set",
            "cont.csv",
            "cont.npy",
            "cont.png",
            "cont.scene.toml",
            "cont.zarr"
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs the binary with `args`, returns its exit code, stderr and peak resident memory in
/// bytes, as the child reports it (`MAGLEV_BIF_TEST_PEAK_MEMORY`: its own VmHWM; wait4's
/// ru_maxrss would include this test process, whose memory a spawned child starts from).
fn run_measured(args: &[&str]) -> (Option<i32>, String, u64) {
    let out = Command::new(BIN)
        .args(args)
        .env_remove(TEST_PAUSE_ENV)
        .env("MAGLEV_BIF_TEST_PEAK_MEMORY", "1")
        .output()
        .expect("the binary starts");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let kb: u64 = stderr
        .lines()
        .find_map(|l| l.strip_prefix("maglev-bif: VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or_else(|| panic!("{args:?}: no VmHWM in {stderr:?}"));
    (out.status.code(), stderr, kb * 1024)
}

/// Oracle: the kernel's peak resident size of the child (its VmHWM). `/dev/zero` and a 45 MB
/// scene of 2.5 M initial states are refused before parsing, under 100 MB; runs whose
/// every field is in range but whose total work is huge are refused before any work with
/// their cost and the flag that raises the budget (issue 9 case 5).
#[test]
fn oversized_inputs_and_runs_are_refused_before_allocation_or_work() {
    let dir = temp_dir("rel-budget");
    let out = dir.join("out");
    let (code, stderr, peak) = run_measured(&["render", "--out", s(&out), "/dev/zero"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("/dev/zero") && stderr.contains("larger than"),
        "{stderr}"
    );
    assert!(peak < 100 << 20, "/dev/zero peaked at {peak} bytes");

    let huge = dir.join("huge.toml");
    let mut text = small_bifurcation("huge").replace("[plot]\n", "[plot]\nx0 = [\n");
    text.truncate(text.find("x0 = [\n").unwrap() + 7);
    let state = "[0.0, 0.0, 0.0, 0.0],\n";
    text.push_str(&state.repeat(2_500_000));
    text.push_str("]\n");
    assert!(text.len() > 45_000_000);
    std::fs::write(&huge, &text).unwrap();
    let (code, stderr, peak) = run_measured(&["render", "--out", s(&out), s(&huge)]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("larger than"), "{stderr}");
    assert!(peak < 100 << 20, "the 45 MB scene peaked at {peak} bytes");
    std::fs::remove_file(&huge).unwrap();

    // 20000 columns x 64 states x 110000 periods x 400 steps = 5.632e13, every field in range.
    let big = dir.join("big.toml");
    let text = small_bifurcation("big")
        .replace("steps = 6", "steps = 20000")
        .replace(
            "[plot]\n",
            "[plot]\nx0 = { lo = [-1.0, 0.0, -1.0, 0.0], hi = [1.0, 0.0, 1.0, 0.0], counts = [8, 1, 8, 1] }\n",
        )
        .replace("transient_periods = 5", "transient_periods = 100000")
        .replace("samples = 5", "samples = 10000")
        .replace("steps_per_period = 40", "steps_per_period = 400");
    std::fs::write(&big, text).unwrap();
    let cases: [&[&str]; 4] = [
        &["render", "--out", s(&out), s(&big)],
        &[
            "lyapunov",
            "--periods",
            "1e7",
            "--transient",
            "1e7",
            "--steps-per-period",
            "1e5",
        ],
        &["bench", "--size", "1e5", "--periods", "1e5"],
        &["render", "--out", s(&out), "--budget", "1e13", s(&big)],
    ];
    let costs = ["5.63e13", "1e13", "8e12", "5.63e13"];
    for (args, cost) in cases.iter().zip(costs) {
        let (code, stderr, peak) = run_measured(args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(&format!("needs {cost} instance-steps")) && stderr.contains("--budget"),
            "{args:?}: {stderr}"
        );
        assert!(peak < 100 << 20, "{args:?} peaked at {peak} bytes");
    }
    assert_eq!(snapshot(&out), BTreeMap::new());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the field each scene's list was written into, and the kernel's peak resident size
/// of the child (VmHWM). Scenes under the 1 MiB file limit whose lists, fields or nesting
/// would parse into hundreds of MB (a 500 000-number range peaked at 148 MB) are refused by a
/// count on the text before parsing, naming the field and the limit (issue 9: list lengths
/// checked while parsing).
#[test]
fn scenes_of_huge_lists_under_the_file_limit_are_refused_before_parsing() {
    let dir = temp_dir("rel-lists");
    let out = dir.join("out");
    let head = "title = \"t\"\noutput = \"o\"\n";
    let bif = "[plot]\nkind = \"bifurcation\"\n";
    let axis = "x = { param = \"kp\", range = [8000.0, 9000.0], steps = 6 }\n";
    let cases = [
        (
            format!(
                "{head}{bif}{axis}x0 = [{}]\n",
                vec!["[0,0,0,0]"; 100_000].join(",")
            ),
            "line 6: plot.x0: more than 4096 fields and list elements",
        ),
        (
            format!(
                "{head}{bif}x = {{ param = \"kp\", steps = 6, range = [{}] }}\n",
                vec!["0"; 500_000].join(",")
            ),
            "line 5: plot.x: more than 4096",
        ),
        (
            format!(
                "{head}[image]\nformats = [{}]\n{bif}{axis}",
                vec!["\"png\""; 150_000].join(",")
            ),
            "line 4: image.formats: more than 4096",
        ),
        (
            format!(
                "{head}[plot]\nkind = \"time_response\"\n{}",
                (0..90_000).map(|k| format!("k{k}=1\n")).collect::<String>()
            ),
            "plot.k4092: more than 4096",
        ),
        (
            format!(
                "{head}{bif}{axis}x0 = {}{}\n",
                "[".repeat(400_000),
                "]".repeat(400_000)
            ),
            "line 6: plot.x0: lists nested more than 8 deep",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        assert!(text.len() < 1 << 20, "case {i} is {} bytes", text.len());
        let scene = dir.join(format!("list{i}.toml"));
        std::fs::write(&scene, text).unwrap();
        let (code, stderr, peak) = run_measured(&["render", "--out", s(&out), s(&scene)]);
        assert_eq!(code, Some(2), "case {i}: {stderr}");
        assert!(stderr.contains(want), "case {i}: {stderr:?} lacks {want:?}");
        assert!(peak < 100 << 20, "case {i} peaked at {peak} bytes");
    }
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: F0 = 0 leaves the stable equilibrium (the `stability` verdict of the default
/// gains) at rest, a P1 orbit. One averaged period cannot tell that from chaos: the class is
/// "undetermined" with the reason, not "chaotic" with a dimension; 2000 periods give P1
/// (issue 9 case 6). Both commands search periods up to the same limit.
#[test]
fn a_too_short_lyapunov_window_is_undetermined_not_chaotic() {
    let short = lyapunov_json(&["--set", "F0=0", "--periods", "1", "--transient", "0"]);
    assert_eq!(short["class"], "undetermined", "{short}");
    assert!(
        short["class_reason"]
            .as_str()
            .unwrap()
            .contains("--periods 300"),
        "{short}"
    );
    assert!(short["kaplan_yorke"].is_null(), "{short}");
    let long = lyapunov_json(&["--set", "F0=0", "--periods", "2000"]);
    assert_eq!(long["class"], "P1", "{long}");
    assert_eq!(long["max_period"], maglev_bif::analysis::period::MAX_PERIOD);
}

/// Oracle: the field each input gets wrong, written by hand. Every message names the
/// source (`--set`, `--out`) or the scene's own field path, ranges agree, numbers are short,
/// and path problems are found before the compute (issue 9 case 7).
#[test]
fn errors_name_the_set_the_field_and_the_path_before_any_work() {
    let dir = temp_dir("rel-messages");
    let (scene, out) = (dir.join("s.toml"), dir.join("out"));
    std::fs::write(&scene, small_bifurcation("msg")).unwrap();
    let long = format!("output={}", "a".repeat(240));
    let cases: [(&[&str], &str); 10] = [
        (
            &["--set", "plot.samples=abc"],
            "--set plot.samples=abc: invalid type",
        ),
        (
            &["--set", "plot.x.range=[1.0, 2.0, 3.0]"],
            "--set plot.x.range=[1.0, 2.0, 3.0]: 3 numbers given, takes 2",
        ),
        (
            &["--set", "plot.x.steps=0"],
            "plot.x.steps = 0 is out of range (2..=1e6)",
        ),
        (
            &["--set", "plot.x.steps=1"],
            "plot.x.steps = 1 is out of range (2..=1e6)",
        ),
        (
            &["--set", "plot.x.steps=20000", "--set", "plot.bins=4096"],
            "plot.bins = 4096 bins x 20000 columns",
        ),
        (
            &["--set", "params.kp=1e308"],
            "params.kp = 1e308 is out of range",
        ),
        (
            &["--set", "params.m1=1e-300"],
            "params.m1 = 1e-300 is out of range",
        ),
        (&["--set", &long], "output = \"aaaa"),
        // Keys the file does not have, which no field of the error names.
        (
            &["--set", "colour=red"],
            "--set colour=red: unknown field `colour`",
        ),
        (
            &["--set", "plot.samples=9", "--set", "image.colour=1"],
            "--set image.colour=1: unknown field `colour`",
        ),
    ];
    for (extra, want) in cases {
        let mut a = vec!["--quiet", "--out", s(&out)];
        a.extend(extra);
        a.push(s(&scene));
        let (code, stderr) = render(&a);
        assert_eq!(code, Some(2), "{extra:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{extra:?}: {stderr}");
        assert!(
            stderr.contains(want),
            "{extra:?}: {stderr:?} lacks {want:?}"
        );
        assert!(stderr.len() < 400, "{extra:?}: {stderr}");
    }
    // A 3-element range in the file names the field and what it takes.
    let three = dir.join("three.toml");
    let text = small_bifurcation("msg")
        .replace("range = [8000.0, 9000.0]", "range = [8000.0, 9000.0, 1.0]");
    std::fs::write(&three, text).unwrap();
    let (code, stderr) = render(&["--quiet", "--out", s(&out), s(&three)]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("plot.x.range: 3 numbers given, takes 2"),
        "{stderr}"
    );
    assert!(!out.exists(), "validation errors create nothing");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let (code, stderr) = render(&["--quiet", "--out", s(&file), s(&scene)]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("--out") && stderr.contains("is a file, not a folder"),
        "{stderr}"
    );
    // A read-only folder (root writes anyway, so only checked for other users).
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let (_, stderr) = render(&["--quiet", "--out", s(&ro), s(&scene)]);
        assert!(stderr.contains("--out: cannot write into"), "{stderr}");
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The header cells and the rows of numbers of a CSV the tool wrote.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Oracle: T = 2 pi / Omega, and the two kinds read against each other. The P2 orbit of
/// MODEL.md §7.9 (kp = 7640) after a transient of 7 periods, so that consecutive samples
/// differ and a sample one period off cannot pass: the diagram's `--points` sample n and the
/// phase portrait's Poincare point n are the same state, and that state is the portrait's
/// trajectory at tau = (7 + n + 1) T (issue 9 case 8).
#[test]
fn a_diagram_column_and_a_phase_portrait_sample_the_same_states_at_the_same_times() {
    let dir = temp_dir("rel-strobe");
    let out = dir.join("out");
    let (transient, samples, steps) = (7usize, 6usize, 40usize);
    let head = "[params]\nkp = 7640.0\nF0 = 1.1e7\nkd = -0.9\nOmega = 3.4\n\
                [image]\nwidth = 320\nheight = 200\n[plot]\n";
    let diagram = dir.join("diagram.toml");
    std::fs::write(
        &diagram,
        format!(
            "title = \"d\"\noutput = \"diagram\"\nbackend = \"cpu\"\n{head}kind = \"bifurcation\"\n\
             x = {{ param = \"kp\", range = [7640.0, 7650.0], steps = 2 }}\n\
             transient_periods = {transient}\nsamples = {samples}\nsteps_per_period = {steps}\n"
        ),
    )
    .unwrap();
    let portrait = dir.join("portrait.toml");
    std::fs::write(
        &portrait,
        format!(
            "title = \"p\"\noutput = \"portrait\"\n{head}kind = \"phase_portrait\"\n\
             transient_periods = {transient}\nperiods = {samples}\nsteps_per_period = {steps}\n\
             poincare_periods = 0\n"
        ),
    )
    .unwrap();
    render_ok(&[
        "--quiet",
        "--points",
        "--out",
        s(&out),
        s(&diagram),
        s(&portrait),
    ]);

    let (head_d, points) = read_csv(&out.join("diagram.points.csv"));
    assert_eq!(head_d, ["kp_A_per_m", "ic", "n", "u", "du", "v", "dv"]);
    let column: Vec<&Vec<f64>> = points.iter().filter(|r| r[0] == 7640.0).collect();
    let (head_p, section) = read_csv(&out.join("portrait.poincare.csv"));
    assert_eq!(head_p, ["n", "tau", "u", "du", "v", "dv"]);
    let (_, traj) = read_csv(&out.join("portrait.csv"));
    assert_eq!(column.len(), samples);
    assert_eq!(section.len(), samples);
    assert_eq!(traj.len(), samples * steps + 1);
    let period = 2.0 * std::f64::consts::PI / 3.4;
    let close = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(1.0))
    };
    for n in 0..samples {
        let (d, p, t) = (column[n], &section[n], &traj[(n + 1) * steps]);
        assert_eq!((d[2], p[0]), (n as f64, n as f64), "sample index");
        assert!(
            close(&d[3..7], &p[2..6]),
            "sample {n}: diagram {d:?}, portrait {p:?}"
        );
        assert!(
            close(&t[1..5], &p[2..6]),
            "sample {n}: trajectory {t:?}, portrait {p:?}"
        );
        let tau = (transient + n + 1) as f64 * period;
        assert!(
            (p[1] - tau).abs() < 1e-9 * tau && (t[0] - tau).abs() < 1e-9 * tau,
            "{p:?} {t:?}"
        );
    }
    // The samples move: a one-period shift would not match.
    assert!(!close(&section[0][2..6], &section[1][2..6]));
    std::fs::remove_dir_all(&dir).unwrap();
}
