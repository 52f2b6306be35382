//! Seeded repeats of an experiment: the explore / exploit / static trial
//! schedule, metric rows, the stability and "reached the optimum" trials, and
//! the statistics used to compare two systems (Welch's t-test).
//!
//! This module returns data and writes nothing. The caller (the `stcs`
//! binary) owns clocks, files and threads: it passes the wall time into
//! [`Repeat::run_trial`] and stores the serializable [`Progress`] next to the
//! engine's own state to checkpoint a repeat.
//!
//! The experiment loop talks to the classifier system through the small
//! [`Engine`] trait, so the schedule and the metrics are tested here without
//! a real population.
//!
//! # Schedule
//! Trials alternate explore / exploit, starting with explore: trial 1 is an
//! explore trial, trial 2 an exploit trial, and so on; `trials` counts both.
//! After every exploit trial, if the environment has a static start, one
//! [`TrialMode::Static`] trial follows (it is not counted in `trials`). Every
//! `metrics_interval` trials a [`MetricsRow`] is produced.
//!
//! # Stability and optimum
//! A static trial is *optimal* when its macro steps are at most
//! `ceil(Optimum::static_macro_steps)` (macro steps are the paper's
//! performance measure and take integer values). The *stability trial* is
//! the trial number of the exploit trial after which 50 consecutive static
//! trials have been optimal; `None` if that never happens or the
//! environment has no static start or no optimum estimate. The trial at
//! which the optimum was *reached* is the first metrics row whose window
//! mean of exploit macro steps is within 5% of (at most 1.05 times)
//! [`Optimum::macro_steps`](crate::env::Optimum::macro_steps).

mod repeat;
mod stats;

pub use crate::lcs::PopulationSummary;
pub use crate::tcs::TrialMode;
pub use repeat::{
    has_static_start, Engine, MetricsRow, Progress, Repeat, RepeatSpec, TrialStats, METRICS_COLUMNS,
};
pub use stats::{mean_sd, welch_t_test, MeanSd, WelchTest};
