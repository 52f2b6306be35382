//! Run directories, checkpoints, reports and snapshots for a user's own
//! environment.
//!
//! The `stcs` binary knows the paper's three tasks. A program that defines
//! its own [`Environment`](stcs::env::Environment) gets the same run
//! directory as `stcs run` writes (config, per-repeat metrics, checkpoints,
//! snapshots, populations, `summary.json`) in four steps:
//!
//! 1. implement [`EnvFromConfig`](crate::engine::EnvFromConfig) for the
//!    environment, reading [`EnvConfig::Custom`](crate::config::EnvConfig::Custom)'s `settings` table;
//! 2. build a [`Config`] whose `environment` is `kind = "custom"` (for
//!    example with [`config::from_table`](crate::config::from_table));
//! 3. call [`run`] (and [`resume`] to continue) with the engine type
//!    `Tcs<Spiking, MyEnv>` or `Tcs<Mlp, MyEnv>`;
//! 4. draw the report with [`report::report`](crate::report::report) or
//!    `stcs report DIR`, which read only the directory's files.
//!
//! [`replay`] runs one exploit trial from a saved stage and returns its
//! path; drawing it is the program's business (`stcs replay` draws the grid
//! world and the robot only). The `stcs` binary refuses to run, resume or
//! replay a `custom` run directory with a one-line error, since it cannot
//! build the environment. Ctrl-C handling is the program's too: set
//! [`runner::INTERRUPTED`](crate::runner::INTERRUPTED) and every repeat
//! checkpoints at the next trial boundary.
//!
//! `crates/stcs-cli/examples/custom_run.rs` is a complete program.

use crate::config::{load_run_config, Config, CustomEnvConfig};
use crate::engine::RunEngine;
use crate::output::{create_dir, write_atomic};
use crate::runner::{execute, load_state, repeat_dir, snapshot_path, Plan};
use anyhow::{anyhow, bail, Result};
use stcs::tcs::TrialReport;
use std::path::Path;

/// Why the `stcs` binary cannot run a `custom` environment.
pub fn not_builtin(c: &CustomEnvConfig) -> anyhow::Error {
    anyhow!(
        "environment `custom` (`{}`) is a user environment: run, resume and replay it with the program that defines it (stcs_cli::custom)",
        c.name
    )
}

/// Start a run of every repeat of `config` in `dir`, which must not exist
/// or be empty: write `config.toml`, then run as `stcs run` does.
/// `threads: None` uses every core; `quiet` prints log lines instead of
/// progress bars.
pub fn run<E: RunEngine>(
    dir: &Path,
    config: &Config,
    threads: Option<usize>,
    quiet: bool,
) -> Result<()> {
    if dir.exists()
        && std::fs::read_dir(dir)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true)
    {
        bail!(
            "output directory {} already exists (use stcs_cli::custom::resume to continue a run)",
            dir.display()
        );
    }
    config.check().map_err(|e| anyhow!("{e}"))?;
    create_dir(dir)?;
    write_atomic(&dir.join("config.toml"), config.to_toml()?.as_bytes())?;
    resume::<E>(dir, threads, quiet)
}

/// Continue every unfinished repeat of the run in `dir` from its
/// checkpoint (nothing to do for a finished run), as `stcs resume` does.
pub fn resume<E: RunEngine>(dir: &Path, threads: Option<usize>, quiet: bool) -> Result<()> {
    if threads == Some(0) {
        bail!("threads 0 is out of range: must be at least 1");
    }
    let (config, _) = load_run_config(dir)?;
    let plan = Plan {
        optimum: E::optimum(&config)?,
        threads,
        quiet,
        ..Plan::every_repeat(dir, config)
    };
    execute::<E>(&plan)
}

/// One exploit trial of repeat `repeat` from the population saved after
/// `trial` (`snapshot-<trial>.json`; `None`: the repeat's checkpoint), run
/// by a fresh engine seeded with `seed`; nothing is written. The report's
/// `path` holds the environment's true states if it provides them.
pub fn replay<E: RunEngine>(
    dir: &Path,
    repeat: u64,
    trial: Option<u64>,
    seed: u64,
) -> Result<TrialReport> {
    let (config, _) = load_run_config(dir)?;
    let path = match trial {
        Some(t) => snapshot_path(dir, repeat, t),
        None => repeat_dir(dir, repeat).join("checkpoint.json"),
    };
    if !path.exists() {
        bail!("{} does not exist", path.display());
    }
    let (_, state) = load_state::<E::State>(&path)?;
    E::replay(&config, state, seed)
}
