//! The Spiking TCS paper's tasks as [`stcs::env::Environment`]s: mountain car,
//! the continuous grid world and the light-seeking robot.
//!
//! Shared helpers live here: the typed [`ConfigError`] the task configs
//! return from `validate()`, [`macro_steps_for`] (the optimal macro steps for
//! a given optimal agent-step count), and [`trace`], which replays a fixed
//! action sequence from a given true state (the `stcs trace` command).
//!
//! # Example: Spiking TCS on the grid world
//!
//! ```
//! use stcs::lcs::Params;
//! use stcs::net::Spiking;
//! use stcs::tcs::{Tcs, TrialMode};
//! use stcs_envs::{GridWorld, GridWorldConfig};
//!
//! let env = GridWorld::new(GridWorldConfig::default()).unwrap(); // step 0.05, noise 5%
//! let params = Params { population: 500, t_drop: 20, ..Params::default() }
//!     .check()
//!     .unwrap();
//! let mut tcs: Tcs<Spiking, GridWorld> = Tcs::new(params, env, 42);
//! for trial in 0..20 {
//!     let mode = if trial % 2 == 0 { TrialMode::Explore } else { TrialMode::Exploit };
//!     let report = tcs.trial(mode, false).unwrap();
//!     assert!(report.macro_steps >= 1 && report.macro_steps <= 200);
//! }
//! let summary = tcs.population().summary();
//! assert!(summary.numerosity <= 500);
//! ```

#![deny(missing_docs)]

pub mod grid_world;
pub mod mountain_car;
pub mod robot;

pub use grid_world::{GoalOn, GridWorld, GridWorldConfig, NoiseKind, NoiseOn};
pub use mountain_car::{MountainCar, MountainCarConfig};

use rand::Rng;
use stcs::env::{Environment, StateError};

/// A task configuration value outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid {task} config: `{field}` = {value} is not in {allowed}")]
pub struct ConfigError {
    /// The task the config belongs to (`mountain_car`, `grid_world`, ...).
    pub task: &'static str,
    /// The offending field.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// The allowed range, in words or interval notation.
    pub allowed: String,
}

/// Optimal macro steps from a start that needs `agent_steps` agent steps,
/// when a macro step lasts at most `t_drop` agent steps and may switch action
/// inside \[A\] (the paper's in-\[A\] action switching): `ceil(agent_steps / t_drop)`.
///
/// # Panics
/// If `t_drop == 0` (a macro step of no agent steps does not exist).
pub fn macro_steps_for(agent_steps: usize, t_drop: usize) -> usize {
    assert!(t_drop > 0, "t_drop must be at least 1");
    agent_steps.div_ceil(t_drop)
}

/// Check a true state for [`Environment::set_true_state`]: one value per
/// name, each inside its `(low, high)` bounds (inclusive; NaN is outside).
/// `task` names the environment in the error.
fn check_state(
    task: &str,
    names: &[&str],
    bounds: &[(f64, f64)],
    state: &[f64],
) -> Result<(), StateError> {
    if state.len() != names.len() {
        return Err(StateError(format!(
            "{task} state has {} values ({}), got {}",
            names.len(),
            names.join(", "),
            state.len()
        )));
    }
    for ((name, &v), &(lo, hi)) in names.iter().zip(state).zip(bounds) {
        if !(lo..=hi).contains(&v) {
            return Err(StateError(format!("{name} = {v} is not in [{lo}, {hi}]")));
        }
    }
    Ok(())
}

/// One row of a [`trace`]: the true state *after* the step's action.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceRow {
    /// Agent step: 0 for the start state, then 1, 2, ...
    pub step: usize,
    /// The action taken to reach this row; `None` for step 0 (the start),
    /// printed as an empty CSV field.
    pub action: Option<usize>,
    /// The true (noise-free) state, in the order of
    /// [`Environment::true_state_names`].
    pub state: Vec<f64>,
    /// The reward of this step (0 for step 0).
    pub reward: f64,
    /// The goal was reached at this step (`false` for step 0).
    pub done: bool,
}

impl TraceRow {
    /// The row as a CSV line (no newline): `step,action,<state...>,reward,done`,
    /// with an empty action field for step 0 and floats in Rust's shortest
    /// round-trip form.
    pub fn to_csv(&self) -> String {
        let mut line = format!(
            "{},{}",
            self.step,
            self.action.map(|a| a.to_string()).unwrap_or_default()
        );
        for v in &self.state {
            line.push_str(&format!(",{v}"));
        }
        line.push_str(&format!(",{},{}", self.reward, self.done));
        line
    }
}

/// The CSV header matching [`TraceRow::to_csv`]: `step,action,<state names>,reward,done`.
pub fn trace_csv_header(state_names: &[&str]) -> String {
    let mut header = String::from("step,action");
    for n in state_names {
        header.push(',');
        header.push_str(n);
    }
    header.push_str(",reward,done");
    header
}

/// Why a [`trace`] could not run.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    /// The start state is not one the environment can take.
    #[error(transparent)]
    State(#[from] StateError),
    /// An action is not in `0..n_actions`.
    #[error("action {action} at position {index} is not in 0..{n_actions}")]
    Action {
        /// Position in the action list (0-based).
        index: usize,
        /// The action given.
        action: usize,
        /// The environment's number of actions.
        n_actions: usize,
    },
}

/// Replay `actions` from the true state `start` and return one row per agent
/// step: row 0 is the start (action `None`, reward 0, not done), then one row
/// per action with the true state after it. Stops after the row where the goal
/// is reached, even if actions remain. `rng` feeds whatever noise the
/// environment draws (observation noise does not show in the true state).
///
/// All actions are checked before any is taken.
pub fn trace<E: Environment, R: Rng + ?Sized>(
    env: &mut E,
    start: &[f64],
    actions: &[usize],
    rng: &mut R,
) -> Result<Vec<TraceRow>, TraceError> {
    let n_actions = env.n_actions();
    if let Some((index, &action)) = actions.iter().enumerate().find(|(_, &a)| a >= n_actions) {
        return Err(TraceError::Action {
            index,
            action,
            n_actions,
        });
    }
    let mut obs = vec![0.0; env.state_dim()];
    env.set_true_state(start, &mut obs)?;
    let mut rows = Vec::with_capacity(actions.len() + 1);
    rows.push(TraceRow {
        step: 0,
        action: None,
        state: env.true_state(),
        reward: 0.0,
        done: false,
    });
    for (i, &action) in actions.iter().enumerate() {
        let outcome = env.step(action, rng, &mut obs);
        rows.push(TraceRow {
            step: i + 1,
            action: Some(action),
            state: env.true_state(),
            reward: outcome.reward,
            done: outcome.done,
        });
        if outcome.done {
            break;
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn macro_steps_round_up() {
        assert_eq!(macro_steps_for(0, 20), 0);
        assert_eq!(macro_steps_for(1, 20), 1);
        assert_eq!(macro_steps_for(20, 20), 1);
        assert_eq!(macro_steps_for(21, 20), 2);
        assert_eq!(macro_steps_for(39, 20), 2);
        assert_eq!(macro_steps_for(41, 20), 3);
    }

    #[test]
    #[should_panic(expected = "t_drop")]
    fn macro_steps_reject_zero_t_drop() {
        macro_steps_for(3, 0);
    }

    #[test]
    fn csv_header_and_rows() {
        assert_eq!(trace_csv_header(&["x", "y"]), "step,action,x,y,reward,done");
        let row = TraceRow {
            step: 0,
            action: None,
            state: vec![0.25, 0.5],
            reward: 0.0,
            done: false,
        };
        assert_eq!(row.to_csv(), "0,,0.25,0.5,0,false");
        let row = TraceRow {
            step: 3,
            action: Some(2),
            state: vec![1.0, -0.125],
            reward: 1000.0,
            done: true,
        };
        assert_eq!(row.to_csv(), "3,2,1,-0.125,1000,true");
    }
}
