//! Fuzzing `render` from a fixed seed: scene mutations (values replaced by hostile ones,
//! lines dropped, duplicated or truncated) and `--set` values, run in-process through the
//! binary's own entry point (`cli::run`) and a handful through the binary itself.
//!
//! Claim: no input panics, every run ends with exit code 0 or 2, and a run that exits 2
//! writes nothing. A small `--budget` keeps every accepted case cheap, so the whole test
//! takes seconds.

use crate::common::scenes::temp_dir;
use clap::Parser;
use maglev_bif::cli::{exit_code, run, Cli};
use std::path::{Path, PathBuf};

/// Base scenes of every kind, small enough to render in milliseconds on the CPU.
const BASES: [&str; 4] = [
    "title = \"fuzz\"\noutput = \"fz\"\nbackend = \"cpu\"\n[params]\nF0 = 1e6\n[image]\nwidth = 320\nheight = 200\n\
     [plot]\nkind = \"bifurcation\"\nx = { param = \"kp\", range = [8000.0, 9000.0], steps = 4 }\n\
     transient_periods = 3\nsamples = 4\nsteps_per_period = 40\nbins = 30\ntail = 4\n",
    "title = \"fuzz\"\noutput = \"fz\"\n[params]\nF0 = 0.0\nkp = 9000.0\n[image]\nwidth = 320\nheight = 200\n\
     [plot]\nkind = \"time_response\"\nt_end = 0.05\n",
    "title = \"fuzz\"\noutput = \"fz\"\n[image]\nwidth = 320\nheight = 200\n\
     [plot]\nkind = \"phase_portrait\"\ntransient_periods = 2\nperiods = 3\nsteps_per_period = 40\n\
     poincare_periods = 0\n",
    "title = \"fuzz\"\noutput = \"fz\"\n[image]\nwidth = 320\nheight = 200\n\
     [plot]\nkind = \"stability_map\"\nx = { param = \"kp\", range = [3000.0, 13000.0], steps = 5 }\n\
     y = { param = \"kd\", range = [-2.0, 0.0], steps = 4 }\n",
];

/// Hostile replacement values.
const VALUES: [&str; 22] = [
    "0",
    "-1",
    "1",
    "2",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "\"x\"",
    "\"\"",
    "[]",
    "[1.0, 2.0, 3.0]",
    "[1.0, \"a\"]",
    "{}",
    "true",
    "1.5",
    "65536",
    "4294967296",
    "\"../escape\"",
    "\"continue\"",
];

/// Paths a `--set` may name.
const KEYS: [&str; 14] = [
    "output",
    "title",
    "model",
    "backend",
    "image.width",
    "image.height",
    "params.kp",
    "params.F0",
    "params.Omega",
    "plot.x.steps",
    "plot.samples",
    "plot.steps_per_period",
    "plot.kind",
    "plot.x.range",
];

/// A small linear congruential generator (Knuth's MMIX constants): reproducible cases.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

/// One mutated scene text and its `--set` arguments.
fn case(rng: &mut Lcg) -> (String, Vec<String>) {
    let base = BASES[rng.below(BASES.len())];
    let mut lines: Vec<String> = base.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(3) {
        let i = rng.below(lines.len());
        match rng.below(5) {
            0 => lines.remove(i).len(),
            1 => {
                let copy = lines[i].clone();
                lines.insert(i, copy);
                0
            }
            2 => {
                let keep = rng.below(lines[i].len() + 1);
                lines[i].truncate(keep);
                0
            }
            _ => {
                if let Some((k, _)) = lines[i].clone().split_once('=') {
                    lines[i] = format!("{k}= {}", VALUES[rng.below(VALUES.len())]);
                }
                0
            }
        };
    }
    let sets = (0..rng.below(3))
        .flat_map(|_| {
            let (k, v) = (KEYS[rng.below(KEYS.len())], VALUES[rng.below(VALUES.len())]);
            ["--set".to_string(), format!("{k}={v}")]
        })
        .collect();
    (lines.join("\n") + "\n", sets)
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default()
}

/// The command line of one case (a cheap budget, the CPU backend).
fn args(scene: &Path, out: &Path, sets: &[String]) -> Vec<String> {
    let mut a: Vec<String> = ["maglev-bif", "render", "--quiet", "--backend", "cpu"]
        .map(String::from)
        .into();
    a.extend(["--budget".into(), "2e6".into(), "--out".into()]);
    a.push(out.to_str().unwrap().into());
    a.extend(sets.iter().cloned());
    a.push(scene.to_str().unwrap().into());
    a
}

/// Oracle: the claim in the module doc, checked on 300 in-process cases and 6 through the
/// binary (seed 9).
#[test]
fn fuzzed_scenes_and_sets_never_panic_exit_0_or_2_and_write_nothing_on_2() {
    let dir = temp_dir("fuzz");
    let scene = dir.join("scene.toml");
    let mut rng = Lcg(9);
    let (mut ok, mut refused) = (0, 0);
    for n in 0..306 {
        let (text, sets) = case(&mut rng);
        std::fs::write(&scene, &text).unwrap();
        let out = dir.join(format!("out{n}"));
        let argv = args(&scene, &out, &sets);
        let what = format!("case {n}: {sets:?}\n{text}");
        let code = if n < 300 {
            let parsed = Cli::try_parse_from(&argv);
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parsed.map(run)));
            match result {
                Err(_) => panic!("panicked: {what}"),
                // clap refuses the flags themselves with its own exit code 2.
                Ok(Err(_)) => 2,
                Ok(Ok(Ok(()))) => 0,
                Ok(Ok(Err(e))) => exit_code(&e),
            }
        } else {
            let status = std::process::Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
                .args(&argv[1..])
                .output()
                .unwrap();
            status.status.code().unwrap_or(-1)
        };
        match code {
            0 => ok += 1,
            2 => {
                refused += 1;
                let written = files_in(&out);
                assert!(written.is_empty(), "wrote {written:?} on exit 2: {what}");
            }
            c => panic!("exit code {c}: {what}"),
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    // The fuzzer reaches both outcomes (else it tests nothing).
    assert!(ok > 10 && refused > 10, "{ok} accepted, {refused} refused");
    std::fs::remove_dir_all(&dir).unwrap();
}
