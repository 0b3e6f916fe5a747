//! The work and memory a run will need, computed from its validated settings before any
//! allocation or integration, and the budget it is checked against.
//!
//! [`Cost`] is an estimate: `instance_steps` counts RK4 steps summed over every integrated
//! instance, a tangent vector counting as one (exact for the sweep kinds, an upper bound
//! elsewhere); `peak_bytes` is the
//! largest host memory the run's own buffers reach (per-instance records, histograms,
//! trajectories, the canvas and its encoding; a safe overestimate); `output_bytes` is the
//! size of the files written, roughly. [`Budget::check`] refuses a run whose work exceeds the
//! budget (unless `--yes`) or whose memory exceeds what the machine has available.

use crate::error::{Error, Result};
use crate::number::shortest;
use crate::scene::{Plot, Scene};
use crate::sweep::X0;

/// Default work budget in instance-steps: minutes on a GPU (the software adapter runs about
/// 5e8 per second on two cores), under an hour on the CPU backend. The largest paper scene
/// needs 3.8e9.
pub const DEFAULT_STEPS: f64 = 1e11;

/// What a run needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cost {
    /// RK4 steps summed over every integrated instance.
    pub instance_steps: f64,
    /// Peak host memory of the run's buffers, bytes.
    pub peak_bytes: f64,
    /// Size of the files written, bytes.
    pub output_bytes: f64,
}

/// The limits a run is checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Largest accepted `instance_steps` (`--budget`).
    pub steps: f64,
    /// Accept any amount of work (`--yes`); memory is still checked.
    pub any_work: bool,
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            steps: DEFAULT_STEPS,
            any_work: false,
        }
    }
}

impl Budget {
    /// Refuses `cost` of the run named `what` when its work exceeds the budget (unless
    /// `any_work`) or its memory exceeds the machine's available memory (when known).
    ///
    /// # Errors
    /// [`Error::Invalid`] on field `budget` naming the cost and how to raise the budget, or
    /// on field `memory` naming the bytes needed and available.
    pub fn check(&self, what: &str, cost: &Cost) -> Result<()> {
        if !self.any_work && cost.instance_steps > self.steps {
            return Err(Error::invalid(
                "budget",
                format!(
                    "{what} needs {} instance-steps, above the budget of {}; make it smaller, \
                     or raise the budget with --budget {} (or --yes to skip this check)",
                    steps(cost.instance_steps, false),
                    steps(self.steps, false),
                    steps(cost.instance_steps, true),
                ),
            ));
        }
        if let Some(available) = available_memory() {
            if cost.peak_bytes > available {
                return Err(Error::invalid(
                    "memory",
                    format!(
                        "{what} needs about {} of memory, more than the {} available; make it \
                         smaller (fewer columns, cells, states or pixels)",
                        bytes(cost.peak_bytes),
                        bytes(available)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// `v` to three significant digits (`up`: rounded up to two, for a budget that suffices).
fn steps(v: f64, up: bool) -> String {
    let unit = 10f64.powi(v.log10().floor() as i32 - if up { 1 } else { 2 });
    let r = if up {
        (v / unit).ceil()
    } else {
        (v / unit).round()
    } * unit;
    // Rounding in decimal: print the shortest text of the nearest f64.
    let r: f64 = format!("{r:.3e}").parse().unwrap_or(r);
    shortest(r, 1.0..1e6)
}

/// Bytes as people read them (MB, GB).
pub fn bytes(v: f64) -> String {
    match v {
        v if v >= 1e9 => format!("{:.1} GB", v / 1e9),
        v => format!("{:.1} MB", v / 1e6),
    }
}

/// The machine's available memory (Linux `MemAvailable`), bytes; `None` where unknown.
pub fn available_memory() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Host bytes per integrated sweep instance beyond its samples: status, counters, extremes,
/// the GPU record and its read-back copy.
const INSTANCE_BYTES: f64 = 256.0;

/// Host bytes per chaos-map cell while its tile runs: its parameter set, its GPU parameter
/// row and its result.
const CELL_BYTES: f64 = 768.0;

/// Host bytes per chaos-map cell kept for the whole map: its result while it becomes the
/// table's columns (48 + 48), the figure's raster (8) and allocator slack; a 4096 x 4096 map
/// peaked at 1.81 GiB = 116 bytes a cell (BENCHMARKS.md, "Memory of a large chaos map").
const MAP_CELL_BYTES: f64 = 120.0;

/// Bytes per stored trajectory point (time and four state components, f64).
const POINT_BYTES: f64 = 40.0;

/// The cost of rendering `scene` (with `points`: the per-point table of `--points` too).
pub fn scene_cost(scene: &Scene, points: bool) -> Cost {
    let (w, h) = (scene.image.width as f64, scene.image.height as f64);
    // RGBA canvas, the drawing's layers and the PNG encoder's filtered rows.
    let canvas = 3.0 * 4.0 * w * h;
    let png = 4.0 * w * h;
    let (instance_steps, data, table) = match &scene.plot {
        Plot::Bifurcation(s) => {
            let x0 = s.sweep(&scene.params, scene.model).0.x0;
            let continuation = x0 == X0::Continue;
            let cols = s.x.steps as f64;
            let ics = x0.per_column() as f64;
            let periods = s.transient_periods as f64 + s.samples as f64;
            let inst = cols * ics;
            let hist = s.bins as f64 * cols * 4.0 * if continuation { 3.0 } else { 1.0 };
            let tails = inst * s.tail() as f64 * 8.0;
            let pts = if points {
                inst * s.samples as f64 * 48.0
            } else {
                0.0
            };
            (
                inst * periods * s.steps_per_period as f64,
                inst * INSTANCE_BYTES + hist + tails + pts,
                hist + pts + cols * 200.0,
            )
        }
        Plot::ChaosMap(s) => {
            let cells = s.x.steps as f64 * s.y.steps as f64;
            let ics = s.x0.states().len() as f64;
            let periods = s.transient_periods as f64 + s.periods as f64;
            let ring = s.max_period as f64 * 2.0 * 5.0 * 8.0;
            // One tile's work at a time (`chaos_map::tile_cells`), the results for all cells.
            let work = cells * (CELL_BYTES + ics * (INSTANCE_BYTES + ring));
            let tile = crate::shard::TILE_BYTES as f64;
            // The state and one tangent vector: two instances per cell and initial state.
            (
                2.0 * cells * ics * periods * s.steps_per_period as f64,
                cells * MAP_CELL_BYTES + work.min(tile),
                cells * 100.0,
            )
        }
        Plot::PhasePortrait(s) => {
            let periods = s.transient_periods as f64 + s.periods.max(s.poincare_periods) as f64;
            let drawn = s.periods as f64 * s.steps_per_period as f64;
            (
                periods * s.steps_per_period as f64,
                drawn * POINT_BYTES + s.poincare_periods as f64 * POINT_BYTES,
                drawn * 60.0,
            )
        }
        Plot::TimeResponse(s) => {
            let curves = s.vary.as_ref().map_or(1, |v| v.values.len()) as f64;
            let n = curves * (s.t_end / s.dt).ceil();
            let q = (s.quantities.len() as f64).max(1.0);
            (n, n * (POINT_BYTES + q * 8.0), n * 20.0 * q)
        }
        Plot::AmplitudeFrequency(s) => {
            let curves = s.vary.as_ref().map_or(1, |v| v.values.len()) as f64;
            let hb = curves * s.max_points as f64 * s.time_samples as f64;
            let rk = s.sweep.as_ref().map_or(0.0, |w| {
                let periods = w.transient_periods as f64 + w.measure_periods as f64;
                curves * w.points as f64 * periods * w.steps_per_period as f64
            });
            let rows = curves * s.max_points as f64;
            (
                hb + rk,
                rows * (s.harmonics as f64 * 64.0 + 256.0),
                rows * 200.0,
            )
        }
        Plot::StabilityMap(s) => {
            let cells = s.x.steps as f64 * s.y.steps as f64;
            (cells, cells * 64.0, cells * 40.0)
        }
    };
    // The CSV is streamed into its file, so its text never adds to the peak.
    Cost {
        instance_steps,
        peak_bytes: canvas + png + data,
        output_bytes: png + table,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the embedded default scene's size written in its comment (1500 columns x 4
    /// states x 1600 periods x 400 steps = 3.84e9) and a 1e11 budget above it.
    #[test]
    fn the_default_scene_costs_what_its_comment_says_and_fits_the_default_budget() {
        let scene = Scene::load(None, &[]).unwrap();
        let cost = scene_cost(&scene, false);
        assert_eq!(cost.instance_steps, 1500.0 * 4.0 * 1600.0 * 400.0);
        assert!(cost.peak_bytes < 1e9, "{cost:?}");
        assert!(Budget::default().check("s", &cost).is_ok());
        let tight = Budget {
            steps: 1e9,
            any_work: false,
        };
        let e = tight.check("scene s", &cost).unwrap_err().to_string();
        assert!(e.contains("3.84e9") && e.contains("--budget 3.9e9"), "{e}");
        let yes = Budget {
            any_work: true,
            ..tight
        };
        assert!(yes.check("s", &cost).is_ok());
    }

    /// Oracle: the measured peak of a 4096 x 4096 map (1.81 GiB max RSS, BENCHMARKS.md): the
    /// estimate covers it and stays within twice of it, also with the default ring of 32
    /// periods (the tiles bound the per-cell work whatever its size).
    #[test]
    fn a_4096_square_map_is_estimated_near_its_measured_peak() {
        let measured = 1_899_468.0 * 1024.0;
        for max_period in ["1", "32"] {
            let sets = [
                "plot.x.steps=4096".to_string(),
                "plot.y.steps=4096".to_string(),
                "plot.periods=64".to_string(),
                format!("plot.max_period={max_period}"),
                "plot.shown_periods=1".to_string(),
            ];
            let path = concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scenes/chaos_kp_kd_lyapunov.toml"
            );
            let scene = Scene::load(Some(std::path::Path::new(path)), &sets).unwrap();
            let peak = scene_cost(&scene, false).peak_bytes;
            assert!(
                peak >= measured && peak < 2.0 * measured,
                "{max_period}: {peak}"
            );
        }
    }

    /// Oracle: the paper scenes in `scenes/` are what the default budget is sized for.
    #[test]
    fn every_paper_scene_fits_the_default_budget() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let scene = Scene::load(Some(&path), &[]).unwrap();
            let cost = scene_cost(&scene, false);
            let named = format!("{}", path.display());
            assert!(
                Budget::default().check(&named, &cost).is_ok(),
                "{named}: {cost:?}"
            );
        }
    }
}
