//! Command-line arguments.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Spiking TCS experiments: run, resume, report, inspect.
#[derive(Debug, Parser)]
#[command(name = "stcs", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment: every repeat of a preset or config file.
    Run(RunArgs),
    /// Continue every unfinished repeat of a run directory from its checkpoint.
    Resume(ResumeArgs),
    /// Draw the figures and the summary table of a run (or compare two runs).
    Report(ReportArgs),
    /// List the built-in presets.
    Presets,
    /// Print the full resolved config of a preset or file (every field).
    ShowConfig(ConfigArgs),
    /// Print the environment's estimated optimal agent and macro steps.
    Optimal(ConfigArgs),
    /// Step an environment from a given state through given actions; print CSV.
    Trace(TraceArgs),
    /// Draw the path of one exploit trial at each saved stage of a repeat
    /// (robot or grid world), as SVG and PNG.
    Replay(ReplayArgs),
    /// Write Slurm job-array scripts for a preset, a config file or the
    /// whole paper: one array task per repeat, requeued on preemption or
    /// time limit, then a report job (see docs/SLURM.md).
    Slurm(SlurmArgs),
}

/// Settings of a run that the command line may override.
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// A preset name (see `stcs presets`) or a config file.
    pub config: String,
    /// Override a config key by its dotted path, e.g. `engine.population=500`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `stcs run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The preset or config file and `--set` overrides.
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Number of repeats.
    #[arg(long)]
    pub repeats: Option<u64>,
    /// Trials per repeat (explore plus exploit).
    #[arg(long)]
    pub trials: Option<u64>,
    /// Master seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run directory (default `runs/<preset>-<UTC timestamp>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only repeat K (for cluster job arrays; `report` merges them).
    #[arg(long, value_name = "K")]
    pub repeat_index: Option<u64>,
    /// Plain log lines instead of progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Testing aid: stop every repeat after this many trials as if
    /// interrupted (checkpoint written, `resume` continues).
    #[arg(long, hide = true)]
    pub stop_after_trials: Option<u64>,
    /// With --repeat-index on a directory where the repeat has a
    /// checkpoint: continue it even if config.toml was edited since the
    /// checkpoint was written.
    #[arg(long)]
    pub accept_config_change: bool,
}

/// `stcs resume`.
#[derive(Debug, Args)]
pub struct ResumeArgs {
    /// The run directory.
    pub dir: PathBuf,
    /// Extend the run to this many trials per repeat (at least the run's
    /// own); the outputs are those of a run started with this many.
    #[arg(long)]
    pub trials: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Plain log lines instead of progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Continue even if config.toml was edited after the checkpoints were
    /// written (the edited config applies from the checkpoint on).
    #[arg(long)]
    pub accept_config_change: bool,
}

/// `stcs report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The run directory; the report goes to `DIR/report/`.
    pub dir: PathBuf,
    /// A second run directory to compare against.
    pub other: Option<PathBuf>,
    /// Merge more repeats of DIR's run from elsewhere: run directories
    /// (all their repeats) or single `repeat-<k>` directories. Their
    /// configs must equal DIR's; every repeat must then be present once.
    #[arg(long, value_name = "PATH", num_args = 1..)]
    pub also: Vec<PathBuf>,
}

/// `stcs slurm`.
#[derive(Debug, Args)]
pub struct SlurmArgs {
    /// A preset name, a config file, or `paper` (every paper preset).
    pub config: String,
    /// The run directory (for `paper`: the directory of one run directory
    /// per preset). Created, with the config written into it.
    #[arg(long)]
    pub out: PathBuf,
    /// Slurm partition (`#SBATCH --partition`).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each array task (`#SBATCH --time`, e.g. `4:00:00` or
    /// `1-00:00:00`); a task that reaches it checkpoints and is requeued.
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs per array task (one repeat each), also its `--threads`.
    #[arg(long, default_value_t = 1)]
    pub cpus: u32,
    /// Seconds before the time limit at which a task is told to checkpoint
    /// and requeue itself (`#SBATCH --signal=B:USR1@<grace>`).
    #[arg(long, default_value_t = 300)]
    pub grace: u32,
    /// Override a config key (as `stcs run --set`; for `paper`, in every preset).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Number of repeats (the array size).
    #[arg(long)]
    pub repeats: Option<u64>,
    /// Trials per repeat.
    #[arg(long)]
    pub trials: Option<u64>,
    /// Master seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Another `#SBATCH` option for every job, e.g. `--account=lab`
    /// (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// The `stcs` binary the jobs run (default: this one).
    #[arg(long, value_name = "PATH")]
    pub stcs: Option<PathBuf>,
    /// Submit the jobs now (runs the written `submit.sh`).
    #[arg(long)]
    pub submit: bool,
}

/// `stcs trace`.
#[derive(Debug, Args)]
pub struct TraceArgs {
    /// Environment kind: mountain-car, grid or robot.
    pub env: String,
    /// Override an environment setting, e.g. `step=0.005`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The true start state, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub start: Vec<f64>,
    /// Actions to take, comma-separated integers.
    #[arg(long, value_delimiter = ',', required = true)]
    pub actions: Vec<usize>,
    /// Seed for the environment's noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// `stcs replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The run directory (finished or still running).
    pub dir: PathBuf,
    /// The repeat to replay.
    #[arg(long, default_value_t = 0)]
    pub repeat: u64,
    /// Stages to draw, comma-separated trial numbers with a snapshot (or
    /// the checkpoint's trial); default: every stage saved.
    #[arg(long, value_delimiter = ',')]
    pub trials: Vec<u64>,
    /// Output: a `.svg` or `.png` file (both are written) or a directory
    /// (default `DIR/replay/`, files `repeat-<k>.svg` and `.png`).
    #[arg(long, value_name = "FILE-OR-DIR")]
    pub out: Option<PathBuf>,
    /// Seed of the replayed trial (its start and its noise); the same seed
    /// gives every stage the same start.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}
