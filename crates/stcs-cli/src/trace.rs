//! `stcs trace`: step an environment from a given true state through given
//! actions and print `step,action,<true state>,reward,done` as CSV.

use crate::args::TraceArgs;
use crate::config::{self, EnvConfig};
use anyhow::{anyhow, Result};
use stcs::env::Environment;
use stcs::rng::rng_from_seed;
use stcs_envs::robot::Robot;
use stcs_envs::{GridWorld, MountainCar};

/// The CSV text of a trace.
pub fn trace(a: &TraceArgs) -> Result<String> {
    let env = config::env_config(&a.env, &a.set)?;
    match &env {
        EnvConfig::MountainCar(c) => {
            trace_env(MountainCar::new(c.clone()).map_err(|e| anyhow!("{e}"))?, a)
        }
        EnvConfig::Grid(c) => trace_env(GridWorld::new(c.clone()).map_err(|e| anyhow!("{e}"))?, a),
        EnvConfig::Robot(c) => trace_env(Robot::new(c.clone()).map_err(|e| anyhow!("{e}"))?, a),
        EnvConfig::Custom(c) => Err(crate::custom::not_builtin(c)),
    }
}

fn trace_env<E: Environment>(mut env: E, a: &TraceArgs) -> Result<String> {
    let mut rng = rng_from_seed(a.seed);
    let rows =
        stcs_envs::trace(&mut env, &a.start, &a.actions, &mut rng).map_err(|e| anyhow!("{e}"))?;
    let mut out = stcs_envs::trace_csv_header(env.true_state_names());
    out.push('\n');
    for r in rows {
        out.push_str(&r.to_csv());
        out.push('\n');
    }
    Ok(out)
}
