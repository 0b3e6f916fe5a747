//! `maglev-bif devices` and `maglev-bif bench`: the GPU adapters, and the same sweep and the
//! same Lyapunov map timed on the GPU and the CPU backends.

use crate::bench::{
    bench_json, rk4_step_flops, run_bench, run_map_bench, tune, BenchSize, Machine, MapBenchSize,
};
use crate::engine::Precision;
use crate::error::{Error, Result};
use crate::gpu::{list_adapters, Context};

/// Arguments of `bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Instances of the benchmark sweep (kp 7700-13000 from rest, one per column), 1..=1000000.
    #[arg(long, default_value_t = 16384, value_parser = super::count)]
    pub size: u32,
    /// Forcing periods per instance, 200 RK4 steps each (the last 16 are samples), 17..=1e5.
    #[arg(long, default_value_t = 50, value_parser = super::count)]
    pub periods: u32,
    /// Precision of the GPU kernel (f64 needs an adapter with SHADER_F64).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub precision: Precision,
    /// Pick the GPU adapter whose name contains this text (also: env MAGLEV_ADAPTER).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Skip the one-thread CPU run (the scalar reference; the slowest of the three).
    #[arg(long)]
    pub no_single_thread: bool,
    /// Cells per axis of the Lyapunov-map case (kp x kd from rest, 100 RK4 steps per
    /// period with the tangent), 1..=2000.
    #[arg(long, default_value_t = 64, value_parser = super::count)]
    pub map_side: u32,
    /// Transient periods, and averaged periods, of the Lyapunov-map case, 2..=1e5.
    #[arg(long, default_value_t = 200, value_parser = super::count)]
    pub map_periods: u32,
    /// Skip the Lyapunov-map case.
    #[arg(long)]
    pub no_map: bool,
    /// Instead of the benchmark cases, try the GPU kernel tuning candidates (lanes per
    /// invocation 1, 2, 4; steps per dispatch default, 1000, the kernel's maximum;
    /// workgroups of 32, 128, 256 invocations besides the default 64) on the benchmark sweep on the chosen adapter: a table of instance-steps/s per candidate and
    /// the fastest (with --json, one JSON object). Every candidate must give the default's
    /// result to the bit, or the command fails. Apply the fastest to every GPU run with the
    /// environment variable it prints, e.g. MAGLEV_TUNING=lanes=4,workgroup=128.
    #[arg(long)]
    pub tune: bool,
    /// Print every figure as one JSON object on stdout instead of the text report: the
    /// adapter, the machine (CPU model, threads, lanes, clock, f64/f32 peak), flops per RK4
    /// step counted from the model's tape, and per case one rate per backend and precision
    /// (seconds, instance-steps/s, GFLOP/s, % of peak) with the ratios.
    #[arg(long)]
    pub json: bool,
    /// Work budget (every case counted: the sweep on the GPU, the CPU with all threads and
    /// one thread, and the scalar CPU path;
    /// the map, state and tangent, on the GPU and the CPU).
    #[command(flatten)]
    pub budget: super::BudgetArgs,
}

/// Prints every adapter; fails with the remedy when there is none.
pub fn devices() -> Result<()> {
    let adapters = list_adapters();
    if adapters.is_empty() {
        return Err(Error::NoAdapter {
            detail: String::new(),
        });
    }
    for (i, a) in adapters.iter().enumerate() {
        println!("[{i}] {a}");
    }
    Ok(())
}

/// Runs the benchmark and prints the report.
pub fn run(args: &BenchArgs) -> Result<()> {
    if args.tune {
        return tune(args);
    }
    // GPU, CPU SIMD and CPU scalar, and the CPU on one thread unless skipped.
    let runs = if args.no_single_thread { 3.0 } else { 4.0 };
    let sweep = runs * args.size as f64 * args.periods as f64 * 200.0;
    let side = args.map_side as f64;
    let map = match args.no_map {
        true => 0.0,
        false => 2.0 * 2.0 * side * side * 2.0 * args.map_periods as f64 * 100.0,
    };
    let cost = crate::budget::Cost {
        instance_steps: sweep + map,
        ..Default::default()
    };
    args.budget.budget()?.check("the benchmark", &cost)?;
    let ctx = Context::open(args.adapter.as_deref())?;
    let size = BenchSize {
        columns: args.size,
        periods: args.periods,
    };
    let map = MapBenchSize {
        side: args.map_side,
        periods: args.map_periods,
    };
    if !args.no_map {
        map.map()?;
    }
    let report = run_bench(&ctx, args.precision, size, !args.no_single_thread)?;
    let map = match args.no_map {
        true => None,
        false => Some(run_map_bench(&ctx, args.precision, map)?),
    };
    let machine = Machine::detect(report.threads);
    if args.json {
        let json = bench_json(&report, map.as_ref(), &ctx.summary.device_type, &machine);
        println!("{json:#}");
        return Ok(());
    }
    println!("{report}");
    let flops = rk4_step_flops(crate::model::Variant::Linearized.model());
    let executed = report.size.executed_flops()?;
    println!(
        "machine: {}, {} threads, {} f64 lanes at {:.2} GHz: f64 peak {:.1} GFLOP/s nominal \
         ({} FMA units per core assumed), {:.1} GFLOP/s measured (FMA chains on every thread); \
         {flops} flops per RK4 step over the model's tape ({executed} executed at these \
         parameters): cpu SIMD at {:.2} % of the nominal f64 peak ({:.2} % on executed flops), \
         {:.1} % of the measured one",
        machine.cpu_model,
        machine.threads,
        machine.f64_lanes,
        machine.clock_ghz,
        machine.peak_f64_gflops,
        machine.fma_units,
        machine.measured_peak_f64_gflops,
        machine.percent_of_peak(report.cpu.rate(), flops, true),
        machine.percent_of_peak(report.cpu.rate(), executed, true),
        machine.percent_of_measured_peak(report.cpu.rate(), flops)
    );
    if let Some(map) = map {
        println!("{map}");
    }
    Ok(())
}

/// `bench --tune`: the tuning candidates on the benchmark sweep, the budget checked first.
fn tune(args: &BenchArgs) -> Result<()> {
    let ctx = Context::open(args.adapter.as_deref())?;
    let size = BenchSize {
        columns: args.size,
        periods: args.periods,
    };
    size.sweep()?;
    let runs = tune::candidates(&ctx).len() as f64;
    let cost = crate::budget::Cost {
        instance_steps: runs * args.size as f64 * args.periods as f64 * 200.0,
        ..Default::default()
    };
    args.budget.budget()?.check("the tuning runs", &cost)?;
    let report = tune::run_tune(&ctx, args.precision, size)?;
    match args.json {
        true => println!("{:#}", report.json()),
        false => println!("{report}"),
    }
    Ok(())
}
