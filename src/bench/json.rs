//! `bench --json`: every figure of a benchmark run as one JSON object, so that scripts can
//! compare runs (keys listed in [`bench_json`]).

use super::{rk4_step_flops, tangent_step_flops, BenchReport, Machine, MapBenchReport, Timing};
use crate::engine::Precision;
use crate::model::Variant;
use serde_json::{json, Value};

fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    }
}

/// One measured rate: backend, precision, threads (`null` for the GPU), seconds,
/// instance-steps and per second, GFLOP/s at `flops` per step, and percent of the CPU's
/// nominal peak in that precision and of its measured f64 peak (`null` for a GPU that is
/// not a CPU adapter such as lavapipe, and the measured one for f32).
fn rate(
    backend: &str,
    precision: Precision,
    threads: Option<usize>,
    t: Timing,
    flops: u64,
    machine: &Machine,
    on_cpu: bool,
) -> Value {
    let f64 = precision == Precision::F64;
    json!({
        "backend": backend,
        "precision": precision_name(precision),
        "threads": threads,
        "seconds": t.seconds,
        "instance_steps": t.steps,
        "instance_steps_per_s": t.rate(),
        "gflops": t.rate() * flops as f64 / 1e9,
        "percent_of_peak": on_cpu.then(|| machine.percent_of_peak(t.rate(), flops, f64)),
        "percent_of_measured_peak": (on_cpu && f64)
            .then(|| machine.percent_of_measured_peak(t.rate(), flops)),
    })
}

/// The benchmark as JSON: `adapter` (name, device type), `machine` ([`Machine`]: CPU model,
/// threads, lanes, clock, assumed FMA units, f64 and f32 peaks), `model` (name, flops per
/// RK4 step and per tangent step counted from the tape, and per RK4 step as the sweep's
/// instances execute them), `sweep` (size, `rates`: one entry
/// per backend and precision, `ratios`) and `map` (`null` when skipped; size, cells per
/// second, `rates`, `ratios`). `gpu_device_type` is the adapter's type ("Cpu" for lavapipe,
/// whose rates are then also put against the CPU's peak).
pub fn bench_json(
    sweep: &BenchReport,
    map: Option<&MapBenchReport>,
    gpu_device_type: &str,
    machine: &Machine,
) -> Value {
    let model = Variant::Linearized.model();
    let (step, tangent) = (rk4_step_flops(model), tangent_step_flops(model));
    let gpu_on_cpu = gpu_device_type == "Cpu";
    let mut rates = vec![
        rate(
            "gpu",
            sweep.precision,
            None,
            sweep.gpu,
            step,
            machine,
            gpu_on_cpu,
        ),
        rate(
            "cpu",
            Precision::F64,
            Some(sweep.threads),
            sweep.cpu,
            step,
            machine,
            true,
        ),
    ];
    let mut ratios = json!({
        "gpu_over_cpu": sweep.gpu.rate() / sweep.cpu.rate(),
        "cpu_over_cpu_scalar": sweep.cpu.rate() / sweep.cpu_scalar.rate(),
    });
    if let Some(c1) = sweep.cpu_single {
        rates.push(rate(
            "cpu",
            Precision::F64,
            Some(1),
            c1,
            step,
            machine,
            true,
        ));
        ratios["gpu_over_cpu_single"] = json!(sweep.gpu.rate() / c1.rate());
        ratios["cpu_over_cpu_single"] = json!(sweep.cpu.rate() / c1.rate());
    }
    rates.push(rate(
        "cpu-scalar",
        Precision::F64,
        Some(sweep.threads),
        sweep.cpu_scalar,
        step,
        machine,
        true,
    ));
    let map = map.map(|m| {
        let cells = m.cells() as f64;
        json!({
            "side": m.size.side,
            "periods": m.size.periods,
            "cells": m.cells(),
            "cells_per_s": { "gpu": cells / m.gpu.seconds, "cpu": cells / m.cpu.seconds },
            "rates": [
                rate("gpu", m.precision, None, m.gpu, tangent, machine, gpu_on_cpu),
                rate("cpu", Precision::F64, Some(m.threads), m.cpu, tangent, machine, true),
            ],
            "ratios": { "gpu_over_cpu": m.cpu.seconds / m.gpu.seconds },
        })
    });
    json!({
        "adapter": { "name": sweep.adapter, "device_type": gpu_device_type },
        "machine": machine,
        "model": {
            "name": model.name(),
            "flops_per_rk4_step": step,
            "executed_flops_per_rk4_step": sweep.size.executed_flops().ok(),
            "flops_per_tangent_rk4_step": tangent,
        },
        "sweep": {
            "instances": sweep.size.columns,
            "periods": sweep.size.periods,
            "steps_per_period": sweep.size.sweep().ok().map(|(_, m)| m.strobe.steps_per_period),
            "rates": rates,
            "ratios": ratios,
        },
        "map": map,
    })
}
