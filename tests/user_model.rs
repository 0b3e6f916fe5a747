//! A user model written from docs/models.md alone (a forced damped pendulum, in a file of its
//! own next to its scenes) renders a bifurcation diagram on the GPU and the CPU, which agree,
//! and whose small-forcing branch is the linearised response.

use crate::common::scenes::{column, render_on, scene_with_model};
use crate::common::PENDULUM;
use maglev_bif::engine::{Backend, Precision};

/// A diagram over the forcing amplitude F, from rest.
const DIAGRAM: &str = r#"title = "Driven pendulum"
output = "pendulum_f"
model = "pendulum.toml"
precision = "f32"

[plot]
kind = "bifurcation"
x = { param = "F", range = [0.002, 0.02], steps = 10 }
transient_periods = 60
samples = 16
steps_per_period = 128
observable = "theta"
bins = 32
"#;

/// Oracle: the linearised pendulum. For small F the orbit settles on theta = A cos(Omega t -
/// delta), A = F / sqrt((1 - Omega^2)^2 + (c Omega)^2), tan delta = c Omega / (1 - Omega^2),
/// so the stroboscopic sample (forcing phase 0) is F (1 - Omega^2) / ((1 - Omega^2)^2 +
/// (c Omega)^2): one point per column, to 2e-4 relative (with A < 0.04 the cubic term of
/// sin(theta) moves the samples by less than 6e-5 relative; 60 transient periods damp the
/// start by e^-118). The GPU in f32 agrees with the CPU in f64 to 1e-4 relative, in f64
/// (software sin) to 1e-10.
#[test]
fn user_pendulum_diagram_on_gpu_and_cpu_is_the_linear_response_at_small_forcing() {
    let scene = scene_with_model("user-model-diagram", "pendulum.toml", PENDULUM, DIAGRAM);
    assert_eq!(scene.model.name(), "driven_pendulum");
    let cpu = render_on(&scene, Backend::Cpu, Precision::F64);
    let (c, omega) = (0.5, 0.8);
    let d = (1.0 - omega * omega) * (1.0 - omega * omega) + (c * omega) * (c * omega);
    let f = column(&cpu, "F");
    let (lo, hi) = (column(&cpu, "min"), column(&cpu, "max"));
    assert_eq!(column(&cpu, "distinct"), [1.0; 10]);
    for k in 0..10 {
        let want = f[k] * (1.0 - omega * omega) / d;
        for got in [lo[k], hi[k]] {
            assert!(
                ((got - want) / want).abs() < 2e-4,
                "F = {}: {got} vs linear {want}",
                f[k]
            );
        }
    }
    for (precision, tol) in [(Precision::F32, 1e-4), (Precision::F64, 1e-10)] {
        let gpu = render_on(&scene, Backend::Gpu, precision);
        for name in ["min", "max"] {
            for (g, c) in column(&gpu, name).iter().zip(column(&cpu, name)) {
                assert!(
                    ((g - c) / c).abs() < tol,
                    "{precision:?} {name}: {g} vs {c}"
                );
            }
        }
        assert_eq!(column(&gpu, "distinct"), [1.0; 10], "{precision:?}");
        assert!(gpu.summary[0].starts_with("gpu"), "{:?}", gpu.summary);
    }
}

/// A map over (F, c) at small forcing, from rest.
const MAP: &str = r#"title = "Driven pendulum map"
output = "pendulum_map"
model = "pendulum.toml"

[plot]
kind = "chaos_map"
measure = "period"
x = { param = "F", range = [0.005, 0.02], steps = 3 }
y = { param = "c", range = [0.4, 0.6], steps = 2 }
transient_periods = 60
periods = 40
steps_per_period = 64
max_period = 8
shown_periods = 4
"#;

/// Oracle: the linearised pendulum theta'' + c theta' + theta = 0, whose tangent vectors
/// decay as e^(-c t / 2) (eigenvalues -c/2 +- i sqrt(1 - c^2/4)): at small forcing every cell
/// is period 1 with largest exponent -c/2, to 5e-3 (the non-normal period map lets the mean
/// log growth over 40 periods wander by log(cond) / 314 < 1e-3; the nonlinearity adds less).
/// The GPU agrees with the CPU: in f32 to 1e-3, in f64 to 1e-9.
#[test]
fn user_pendulum_chaos_map_on_gpu_and_cpu_has_the_linear_exponent_at_small_forcing() {
    let scene = scene_with_model("user-model-map", "pendulum.toml", PENDULUM, MAP);
    let cpu = render_on(&scene, Backend::Cpu, Precision::F64);
    let (c, lle, period) = (
        column(&cpu, "c"),
        column(&cpu, "lle_tau"),
        column(&cpu, "period"),
    );
    assert_eq!(lle.len(), 6);
    for k in 0..6 {
        assert_eq!(period[k], 1.0, "cell {k}");
        assert!(
            (lle[k] + c[k] / 2.0).abs() < 5e-3,
            "cell {k}: {} vs {}",
            lle[k],
            -c[k] / 2.0
        );
    }
    for (precision, tol) in [(Precision::F32, 1e-3), (Precision::F64, 1e-9)] {
        let gpu = render_on(&scene, Backend::Gpu, precision);
        assert_eq!(column(&gpu, "period"), period, "{precision:?}");
        for (g, c) in column(&gpu, "lle_tau").iter().zip(lle) {
            assert!((g - c).abs() < tol, "{precision:?}: {g} vs {c}");
        }
    }
}
