//! Event stops are reported by the model's own status names: a user model with two events
//! (a particle drifting into one of two walls) on the CPU and the GPU in both precisions.

use crate::common::scenes::{column, render_on, scene_with_model};
use maglev_bif::engine::{Backend, Precision};

/// x' = a between walls at x = -1 and x = 1, each an event with its own status name.
const WALLS: &str = r#"
[model]
name = "walls"
title = "A particle drifting at constant speed a between two walls"
source = "written for tests/status_names.rs from docs/models.md"

[states]
x = { unit = "-", doc = "position" }

[parameters]
a = { default = 0.0, min = -10.0, max = 10.0, unit = "-", doc = "drift speed" }

[rhs]
x = "a"

[observables]
x = { value = "x", unit = "-", label = "position" }

[divergence]
bound = 1e6

[events.left]
when = "x <= -1"
says = "hit the left wall"

[events.right]
when = "x >= 1"
says = "hit the right wall"
"#;

/// A diagram over a = -1, -0.5, 0, 0.5, 1 from x = 0, 8 samples 0.5 apart (time 4).
const DIAGRAM: &str = r#"title = "Walls"
output = "walls"
model = "walls.toml"

[plot]
kind = "bifurcation"
x = { param = "a", range = [-1.0, 1.0], steps = 5 }
sample_interval = 0.5
transient_periods = 0
samples = 8
steps_per_period = 8
y_range = [-1.5, 1.5]
bins = 8
"#;

/// Oracle: x(t) = a t. Columns a = -1 and -0.5 reach the left wall (at t = 1 and 2, before
/// the end at t = 4), a = 0.5 and 1 the right one, a = 0 stays at 0 to the end: the per-
/// column counts carry the events' own status names as column names, and the summary
/// names each event with its words, on every backend.
#[test]
fn two_events_are_reported_by_their_status_names_on_cpu_and_gpu() {
    let scene = scene_with_model("status-names", "walls.toml", WALLS, DIAGRAM);
    for (backend, precision) in [
        (Backend::Cpu, Precision::F64),
        (Backend::Gpu, Precision::F32),
        (Backend::Gpu, Precision::F64),
    ] {
        let out = render_on(&scene, backend, precision);
        let what = format!("{backend:?} {precision:?}");
        assert_eq!(column(&out, "left"), [1.0, 1.0, 0.0, 0.0, 0.0], "{what}");
        assert_eq!(column(&out, "right"), [0.0, 0.0, 0.0, 1.0, 1.0], "{what}");
        assert_eq!(column(&out, "ok"), [0.0, 0.0, 1.0, 0.0, 0.0], "{what}");
        assert_eq!(column(&out, "diverged"), [0.0; 5], "{what}");
        if backend == Backend::Gpu {
            assert!(out.summary[0].starts_with("gpu"), "{:?}", out.summary);
        }
        let counts = &out.summary[1];
        assert!(
            counts.starts_with(
                "0 instances diverged, 2 stopped at left (hit the left wall), 2 stopped at \
                 right (hit the right wall) (in 4 columns)"
            ),
            "{what}: {counts}"
        );
    }
}
