//! Criterion benchmark: the same small orbit sweep and the same small Lyapunov map on the GPU
//! backend (f32 and f64, when an adapter is present) and on the CPU backend, in
//! instance-steps and cells per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use maglev_bif::bench::{BenchSize, MapBenchSize};
use maglev_bif::engine::compute_model_cells;
use maglev_bif::engine::{Engine, Precision};
use maglev_bif::gpu::{Context, Tuning};
use maglev_bif::plots::RunContext;
use maglev_bif::sweep::Progress;

/// The CPU backend and, when an adapter opens, the GPU backend in f32 and (if offered) f64.
fn engines() -> Vec<Engine> {
    let mut engines = vec![Engine::Cpu];
    match Context::open(None) {
        Ok(ctx) => {
            for precision in [Precision::F32, Precision::F64] {
                if precision == Precision::F32 || ctx.summary.f64 {
                    engines.push(Engine::Gpu {
                        ctx: ctx.clone(),
                        precision,
                        tuning: Tuning::default(),
                    });
                }
            }
        }
        Err(e) => eprintln!("GPU benchmarks skipped: {e}"),
    }
    engines
}

fn sweeps(c: &mut Criterion) {
    let size = BenchSize {
        columns: 1024,
        periods: 20,
    };
    let (sweep, measure) = size.sweep().expect("valid benchmark size");
    let steps = size.columns as u64 * size.periods as u64 * measure.strobe.steps_per_period as u64;
    let engines = engines();
    let mut group = c.benchmark_group("orbit_sweep_1024x20x200");
    group.sample_size(10);
    group.throughput(Throughput::Elements(steps));
    for engine in &engines {
        group.bench_function(engine.describe(), |b| {
            b.iter(|| {
                engine
                    .run_orbits(&sweep, &measure, &Progress::hidden())
                    .expect("benchmark sweep runs")
            })
        });
    }
    group.finish();
}

fn maps(c: &mut Criterion) {
    let size = MapBenchSize {
        side: 16,
        periods: 50,
    };
    let map = size.map().expect("valid benchmark size");
    let mut group = c.benchmark_group("lyapunov_map_16x16x(50+50)x100");
    group.sample_size(10);
    group.throughput(Throughput::Elements(map.n_cells() as u64));
    for engine in &engines() {
        group.bench_function(engine.describe(), |b| {
            b.iter(|| {
                compute_model_cells(&map.cells, &map.job(), engine, &RunContext::default())
                    .expect("benchmark map runs")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sweeps, maps);
criterion_main!(benches);
