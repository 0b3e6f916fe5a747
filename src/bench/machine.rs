//! What a benchmark's rates are measured against: the floating-point operations of one RK4
//! step, counted from a compiled model's tape, and the CPU's peak: nominal (model name,
//! threads, vector width, clock as read from the running machine) and measured (chains of
//! fused multiply-adds on every thread).

use crate::expr::{Instr, Op, Tape};
use crate::model::compile::{G_RHS, G_RHS_JACOBIAN};
use crate::model::Model;

/// Floating-point operations of `instrs`: every arithmetic instruction (`+ - * /`,
/// negation, min, max, and each power or elementary function as one); comparisons, logic
/// and selections are not counted.
fn flops(instrs: &[Instr]) -> u64 {
    instrs
        .iter()
        .filter(|i| {
            matches!(
                i.op,
                Op::Neg
                    | Op::Add
                    | Op::Sub
                    | Op::Mul
                    | Op::Div
                    | Op::Pow
                    | Op::Unary(_)
                    | Op::Min
                    | Op::Max
            )
        })
        .count() as u64
}

/// Flops of the classical RK4 combination of `n` components around 4 evaluations: the three
/// stage states x + c h k (2 n each) and x + h/6 (k1 + 2 k2 + 2 k3 + k4) (7 n).
fn rk4_combination(n: u64) -> u64 {
    3 * 2 * n + 7 * n
}

/// Flops of one RK4 step of `model`'s state: 4 right-hand sides (the tape's body; the
/// per-instance prelude and the forcing cosines, which come from a table, excluded) plus
/// the combination.
pub fn rk4_step_flops(model: &Model) -> u64 {
    let tape: &Tape = model.tape();
    4 * flops(&tape.groups[G_RHS].body) + rk4_combination(model.n_states() as u64)
}

/// Flops of one RK4 step of `model`'s state as executed at parameter values `values` (one
/// per parameter): the right-hand side specialised to them (selections decided by the
/// parameters keep only their taken arm, as the CPU lanes run it) plus the combination.
pub fn executed_rk4_step_flops(model: &Model, values: &[f64]) -> u64 {
    let body = model.evaluator(values).specialise(G_RHS).body;
    4 * flops(&body) + rk4_combination(model.n_states() as u64)
}

/// Flops of one RK4 step of the state with one tangent vector (the Lyapunov map): 4
/// evaluations of the right-hand side with its Jacobian, 4 Jacobian-vector products
/// (n (2 n - 1) each) and the combination of both vectors.
pub fn tangent_step_flops(model: &Model) -> u64 {
    let n = model.n_states() as u64;
    let tape = model.tape();
    4 * (flops(&tape.groups[G_RHS_JACOBIAN].body) + n * (2 * n - 1)) + rk4_combination(2 * n)
}

/// The CPU the benchmark ran on and its nominal peak.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo ("unknown" elsewhere).
    pub cpu_model: String,
    /// Rayon threads (the CPU backend's parallelism).
    pub threads: usize,
    /// f64 lanes of the widest vector unit detected (AVX-512: 8, AVX2: 4, else 2).
    pub f64_lanes: u32,
    /// Clock in GHz: the largest `cpu MHz` of /proc/cpuinfo (2.0 when unknown).
    pub clock_ghz: f64,
    /// FMA units per core assumed (2, as on current server cores).
    pub fma_units: u32,
    /// Peak f64 GFLOP/s: threads x lanes x 2 (an FMA is 2 flops) x FMA units x clock.
    pub peak_f64_gflops: f64,
    /// Peak f32 GFLOP/s (twice the lanes).
    pub peak_f32_gflops: f64,
    /// f64 GFLOP/s that FMA chains attain on all threads at the time of the run
    /// ([`measured_fma_peak`]; above the nominal peak on both 2-core development machines,
    /// whose cores run faster than the clock /proc/cpuinfo gives, BENCHMARKS.md).
    pub measured_peak_f64_gflops: f64,
}

impl Machine {
    /// The running machine with `threads` threads.
    pub fn detect(threads: usize) -> Machine {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let field = |name: &'static str| {
            cpuinfo.lines().filter_map(move |l| {
                let (k, v) = l.split_once(':')?;
                (k.trim() == name).then(|| v.trim().to_string())
            })
        };
        let cpu_model = field("model name")
            .next()
            .unwrap_or_else(|| "unknown".into());
        let clock_ghz = field("cpu MHz")
            .filter_map(|v| v.parse::<f64>().ok())
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
            .map_or(2.0, |mhz| mhz / 1000.0);
        let f64_lanes = vector_lanes();
        let fma_units = 2;
        let peak = peak_gflops(threads, f64_lanes, fma_units, clock_ghz);
        Machine {
            cpu_model,
            threads,
            f64_lanes,
            clock_ghz,
            fma_units,
            peak_f64_gflops: peak,
            peak_f32_gflops: 2.0 * peak,
            measured_peak_f64_gflops: measured_fma_peak(),
        }
    }

    /// Percent of the measured f64 peak that `rate` steps/s of `flops` each reach.
    pub fn percent_of_measured_peak(&self, rate: f64, flops: u64) -> f64 {
        100.0 * rate * flops as f64 / (self.measured_peak_f64_gflops * 1e9)
    }

    /// Percent of the peak in f64 (`f64`) or f32 that `rate` steps/s of `flops` each reach.
    pub fn percent_of_peak(&self, rate: f64, flops: u64, f64: bool) -> f64 {
        let peak = match f64 {
            true => self.peak_f64_gflops,
            false => self.peak_f32_gflops,
        };
        100.0 * rate * flops as f64 / (peak * 1e9)
    }
}

/// GFLOP/s of `threads` cores with `fma_units` FMA units of `lanes` lanes at `ghz` (an
/// FMA counts 2 flops).
fn peak_gflops(threads: usize, lanes: u32, fma_units: u32, ghz: f64) -> f64 {
    threads as f64 * lanes as f64 * 2.0 * fma_units as f64 * ghz
}

/// Independent FMA chains per thread: enough to cover a 4-cycle latency on 2 FMA ports
/// (PERF_NOTES: 12 chains, as the machine's peak was measured there).
const CHAINS: usize = 12;

/// Multiplier and addend of the chains x = x a + b (the chains stay near 1, finite).
const CHAIN_A: f64 = 0.999_999_9;
const CHAIN_B: f64 = 1e-9;

/// `iters` rounds of [`CHAINS`] chains of 2-lane FMAs, where no vector FMA is known.
fn fma_chains_portable(iters: u64) {
    let (a, b) = (std::hint::black_box(CHAIN_A), std::hint::black_box(CHAIN_B));
    let mut acc = [[1.0f64; 2]; CHAINS];
    for _ in 0..iters {
        for c in &mut acc {
            for x in c.iter_mut() {
                *x = x.mul_add(a, b);
            }
        }
    }
    std::hint::black_box(acc);
}

/// `$name(iters)`: `iters` rounds of [`CHAINS`] chains of one vector FMA each, written with
/// the intrinsics of the instruction set (LLVM does not reliably vectorise the plain loop:
/// it kept the AVX2 build scalar).
#[cfg(target_arch = "x86_64")]
macro_rules! fma_chains {
    ($name:ident, $features:literal, $splat:ident, $fma:ident) => {
        #[target_feature(enable = $features)]
        fn $name(iters: u64) {
            use std::arch::x86_64::{$fma, $splat};
            let a = $splat(std::hint::black_box(CHAIN_A));
            let b = $splat(std::hint::black_box(CHAIN_B));
            let mut acc = [$splat(1.0); CHAINS];
            for _ in 0..iters {
                for c in &mut acc {
                    *c = $fma(*c, a, b);
                }
            }
            std::hint::black_box(acc);
        }
    };
}

#[cfg(target_arch = "x86_64")]
fma_chains!(
    fma_chains_avx512,
    "avx512f",
    _mm512_set1_pd,
    _mm512_fmadd_pd
);
#[cfg(target_arch = "x86_64")]
fma_chains!(fma_chains_avx2, "avx2,fma", _mm256_set1_pd, _mm256_fmadd_pd);

/// GFLOP/s of FMA chains on one thread in the widest build the CPU has (an FMA is 2
/// flops), the best of three runs of about 30 ms.
fn thread_fma_gflops() -> f64 {
    let iters: u64 = 10_000_000;
    let run = |lanes: usize, f: &dyn Fn()| {
        (0..3)
            .map(|_| {
                let t = std::time::Instant::now();
                f();
                let flops = 2.0 * (iters as usize * CHAINS * lanes) as f64;
                flops / t.elapsed().as_secs_f64().max(1e-9) / 1e9
            })
            .fold(0.0, f64::max)
    };
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked just above.
            return run(8, &|| unsafe { fma_chains_avx512(iters) });
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA, checked just above.
            return run(4, &|| unsafe { fma_chains_avx2(iters) });
        }
    }
    run(2, &|| fma_chains_portable(iters))
}

/// The f64 FMA throughput that every rayon thread attains at once, in GFLOP/s: the sum
/// over the threads of [`thread_fma_gflops`], all running together (so the figure feels
/// the same load as the benchmark beside it).
pub fn measured_fma_peak() -> f64 {
    rayon::broadcast(|_| thread_fma_gflops()).iter().sum()
}

#[cfg(target_arch = "x86_64")]
fn vector_lanes() -> u32 {
    if std::arch::is_x86_feature_detected!("avx512f") {
        8
    } else if std::arch::is_x86_feature_detected!("avx2") {
        4
    } else {
        2
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn vector_lanes() -> u32 {
    2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the example machine, 2 AVX-512 cores (2 FMA units) at 2 GHz, has a
    /// 128 GFLOP/s f64 peak, which 1.28e9 steps/s of 100 flops fill.
    #[test]
    fn peak_is_cores_lanes_fma_units_and_clock() {
        let m = Machine {
            peak_f64_gflops: peak_gflops(2, 8, 2, 2.0),
            ..Machine::detect(2)
        };
        assert_eq!(m.peak_f64_gflops, 128.0);
        assert!((m.percent_of_peak(1.28e9, 100, true) - 100.0).abs() < 1e-9);
    }

    /// Oracle: the Lorenz right-hand side counted by hand: sigma (y - x) is 2 operations,
    /// x (rho - z) - y 3, x y - beta z 3; 4 x 8 plus the combination of 3 components
    /// (3 x 2 x 3 + 7 x 3 = 39) is 71.
    #[test]
    fn rk4_flops_of_lorenz_counted_by_hand() {
        let lorenz = crate::model::bundled("lorenz").unwrap();
        assert_eq!(rk4_step_flops(&lorenz), 71);
    }
}
