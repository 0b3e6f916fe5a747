//! Command line: `render`, `stability`, `lyapunov`, `params`, `models`, `model show`, `schema`, `devices`, `bench` (clap derive). `run` dispatches; `main`
//! prints the error chain and maps user errors to exit code 2.

mod bench;
mod dry_run;
mod lyapunov;
mod models;
mod params;
mod render;
mod signals;
mod stability;

pub use bench::BenchArgs;
pub use lyapunov::LyapunovArgs;
pub use stability::StabilityArgs;

use crate::engine::{Backend, Precision};
use crate::error::{Error, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Nonlinear dynamics of a 2-DOF EMS maglev suspension: bifurcation diagrams, chaos maps,
/// time responses and stability analysis, on the GPU (wgpu) and the CPU.
#[derive(Debug, Parser)]
#[command(name = "maglev-bif", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render scene files to PNG (and/or SVG, PDF) + CSV + resolved scene (no SCENE: the
    /// embedded default).
    Render(RenderArgs),
    /// Join the shards that `render --shard I/N` wrote into the figure and data of a single
    /// run (exit 2 naming every missing, corrupt or foreign shard).
    Merge(MergeArgs),
    /// Linear stability of a model's equilibrium (Newton, unforced): eigenvalues,
    /// characteristic polynomial, Routh-Hurwitz verdict and the Hopf point of one parameter
    /// with its frequency; for maglev (the default) also a0..a4, D1..D4 and kd_crit
    /// (docs/maglev.md).
    Stability(StabilityArgs),
    /// Lyapunov spectrum of one parameter point from rest (tangent method, QR every forcing
    /// period): the four exponents in 1/tau and 1/s, the period, the class and the
    /// Kaplan-Yorke dimension.
    Lyapunov(LyapunovArgs),
    /// Print every model parameter with its default, unit, allowed range and provenance.
    Params,
    /// List the bundled models: name, number of states, forcing, title.
    Models,
    /// Inspect a model: `model show NAME|FILE` prints its equations and parameters.
    #[command(subcommand)]
    Model(ModelCommand),
    /// List every scene field with its type, default, allowed range and meaning: the fields
    /// of every scene and those of KIND (time_response, phase_portrait, stability_map,
    /// amplitude_frequency, chaos_map, bifurcation; all kinds without KIND).
    Schema {
        /// Scene kind (`plot.kind`); all kinds when omitted.
        kind: Option<String>,
    },
    /// List every GPU adapter with its backend, device type, f64 and timestamp support and
    /// key limits (pick one with --adapter NAME or MAGLEV_ADAPTER).
    Devices,
    /// Time the same orbit sweep on the GPU backend and on the CPU backend (all threads and
    /// one thread) in one process; print instance-steps per second, the ratios, the adapter
    /// and the precision.
    Bench(BenchArgs),
}

/// What `model` does.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print a model's equations, parameters (default, unit, range, description), derived
    /// quantities, observables and stops; `--wgsl f32|f64` adds the generated WGSL.
    Show {
        /// A bundled model name (see `maglev-bif models`) or a path to a model file
        /// (format: docs/models.md).
        model: String,
        /// Also print the generated WGSL in this precision.
        #[arg(long, value_enum, value_name = "PRECISION")]
        wgsl: Option<Precision>,
    },
}

/// Arguments of `render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Scene files (TOML). Without any, the embedded default scene is rendered.
    pub scenes: Vec<PathBuf>,
    /// Output folder for `<output>.png`, `.csv` and `.scene.toml` (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override a scene field by dotted path, e.g. `--set params.kp=9000 --set plot.t_end=5`.
    /// May be repeated; applies to every scene given.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Backend for parameter sweeps, overriding the scene's `backend` (default: the scene's,
    /// which defaults to auto: a hardware GPU, else the faster of the software adapter and the
    /// CPU; the choice and its reason are printed).
    #[arg(long, value_enum)]
    pub backend: Option<Backend>,
    /// GPU precision, overriding the scene's `precision` (f64 needs an adapter with SHADER_F64).
    #[arg(long, value_enum)]
    pub precision: Option<Precision>,
    /// Pick the GPU adapter whose name contains this text (also: env MAGLEV_ADAPTER).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Image formats to write, comma-separated (e.g. `--format png,svg,pdf`), overriding
    /// the scene's `[image] formats` (default: the scene's, which defaults to png).
    #[arg(
        long = "format",
        value_enum,
        value_delimiter = ',',
        value_name = "FORMATS"
    )]
    pub formats: Vec<crate::scene::Format>,
    /// Also write per-point data where the plot kind supports it. Bifurcation diagrams:
    /// `<stem>.points.csv` with every stroboscopic state (kp, ic, n, u, du, v, dv) as the
    /// backend that drew the diagram computed it (the GPU's own samples in its precision,
    /// or the CPU's in f64; named in the data file's `notes.points` and
    /// `provenance.points_backend`); at most 200 000 points (columns x initial states x
    /// samples) and, on the GPU, the adapter's storage-binding size.
    #[arg(long)]
    pub points: bool,
    /// Hide progress bars and the summary lines.
    #[arg(long, short)]
    pub quiet: bool,
    /// Seconds between two progress lines when stderr is not a terminal (a log file, a
    /// batch job): percent, instance-steps/s and ETA, then a summary line. A terminal
    /// shows a bar instead.
    #[arg(long, value_name = "SECONDS", default_value_t = crate::sweep::progress::DEFAULT_LOG_INTERVAL, value_parser = positive_seconds)]
    pub progress_interval: f64,
    /// Compute only part I of N of each scene's sweep (columns of a diagram, cells of a
    /// map) into `<out>/<output>.shards/`, for `maglev-bif merge` to join. Without it, a Slurm
    /// array task takes its part from SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of
    /// SLURM_ARRAY_TASK_COUNT, a Kubernetes indexed job from JOB_COMPLETION_INDEX of
    /// --shard-count (a line on stderr says so; --no-shard renders the whole scene).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Render the whole of each scene even inside a Slurm array task or a Kubernetes indexed
    /// job (ignore SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX).
    #[arg(long, conflicts_with_all = ["shard", "shard_count"])]
    pub no_shard: bool,
    /// The number of parts where the scheduler does not say it (Kubernetes), or overriding
    /// SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u32>,
    /// Instance-steps per checkpointed chunk of a long sweep: a run interrupted (Ctrl-C,
    /// SIGTERM, SIGKILL) and started again with the same command reuses the chunks it had
    /// completed, kept in `<out>/.<output>.resume/` until the set is written.
    #[arg(long, value_name = "STEPS", default_value_t = crate::shard::DEFAULT_CHUNK_STEPS)]
    pub chunk_steps: f64,
    /// Print each scene's cost (instance-steps, peak memory, output size) and its estimated
    /// time on the chosen backend from a short calibration run, with the shards needed for
    /// --target-time; compute and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Wall time per shard that --dry-run sizes the shard count for, in seconds (or with a
    /// unit: 90s, 30min, 2h).
    #[arg(long, value_name = "TIME", default_value = "1h", value_parser = duration_seconds)]
    pub target_time: f64,
    /// Work budget.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Arguments of `merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The `--out` folder of the shards (holding `<output>.shards/` folders) or one
    /// `<output>.shards` folder.
    pub dir: PathBuf,
    /// Where the merged output set goes (default: the folder holding the shards).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Hide the summary lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The work budget flags of `render`, `lyapunov` and `bench`.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct BudgetArgs {
    /// Largest run accepted, in instance-steps (RK4 steps summed over every integrated
    /// instance); a larger one stops before any work with its cost. The software adapter
    /// runs about 5e8 per second on two cores.
    #[arg(long, value_name = "STEPS", default_value_t = crate::budget::DEFAULT_STEPS)]
    pub budget: f64,
    /// Run whatever the work (memory is still checked against the machine's).
    #[arg(long)]
    pub yes: bool,
}

/// Reads a duration: seconds, or a number with the unit s, min or h.
pub(crate) fn duration_seconds(text: &str) -> std::result::Result<f64, String> {
    let t = text.trim();
    let (num, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => t.split_at(i),
        None => (t, "s"),
    };
    let scale = match unit.trim() {
        "s" => 1.0,
        "min" | "m" => 60.0,
        "h" => 3600.0,
        _ => return Err(format!("'{text}': the unit must be s, min or h")),
    };
    positive_seconds(num).map(|v| v * scale)
}

/// Reads a positive, finite number of seconds.
pub(crate) fn positive_seconds(text: &str) -> std::result::Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("'{text}' is not a positive number of seconds")),
    }
}

/// Reads a count written as an integer or in exponent form (`1e5`), for the help texts'
/// ranges are written that way too.
pub(crate) fn count(text: &str) -> std::result::Result<u32, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{text}' is not a number"))?;
    if v.fract() != 0.0 || !(0.0..=u32::MAX as f64).contains(&v) {
        return Err(format!(
            "'{text}' is not a whole number of 0..={}",
            u32::MAX
        ));
    }
    Ok(v as u32)
}

impl BudgetArgs {
    /// The budget these flags ask for.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a `--budget` that is not a positive number.
    pub fn budget(&self) -> Result<crate::budget::Budget> {
        if !(self.budget > 0.0 && self.budget.is_finite()) {
            return Err(Error::OutOfRange {
                field: "--budget".into(),
                value: crate::number::shortest(self.budget, 1e-3..1e6),
                allowed: "a positive number of instance-steps".into(),
            });
        }
        Ok(crate::budget::Budget {
            steps: self.budget,
            any_work: self.yes,
        })
    }
}

/// The process exit code for `e`: [`Error::exit_code`], except that an interruption reports
/// the signal (130 for SIGINT, 143 for SIGTERM).
pub fn exit_code(e: &Error) -> i32 {
    match e {
        Error::Interrupted => signals::exit_code(),
        e => e.exit_code(),
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(args) => render::run(&args),
        Command::Merge(args) => render::merge(&args),
        Command::Stability(args) => stability::run(&args),
        Command::Lyapunov(args) => lyapunov::run(&args),
        Command::Params => {
            print!("{}", params::table());
            Ok(())
        }
        Command::Models => {
            print!("{}", models::list()?);
            Ok(())
        }
        Command::Model(ModelCommand::Show { model, wgsl }) => {
            print!("{}", models::show(&model, wgsl)?);
            Ok(())
        }
        Command::Schema { kind } => {
            print!("{}", crate::scene::schema::text(kind.as_deref())?);
            Ok(())
        }
        Command::Devices => bench::devices(),
        Command::Bench(args) => bench::run(&args),
    }
}
