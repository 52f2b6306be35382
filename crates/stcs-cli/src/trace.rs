//! `stcs trace`: step an environment from a given true state through given
//! actions and print `step,action,<true state>,reward,done` as CSV.

use crate::args::TraceArgs;
use crate::config::{self, EnvConfig};
use anyhow::{anyhow, bail, Result};
use stcs::env::Environment;
use stcs::rng::rng_from_seed;

/// The CSV text of a trace.
pub fn trace(a: &TraceArgs) -> Result<String> {
    let env = config::env_config(&a.env, &a.set)?;
    match env {
        EnvConfig::MountainCar(_) | EnvConfig::Grid(_) | EnvConfig::Robot(_) => bail!(
            "environment `{}` is not available yet: stcs-envs has not landed on this branch",
            env.kind()
        ),
    }
}

/// Trace any environment (used once the environments land).
#[allow(dead_code)] // Called from `trace` once stcs-envs provides the environments.
pub fn trace_env<E: Environment>(mut env: E, start: &[f64], actions: &[usize], seed: u64) -> Result<String> {
    let mut rng = rng_from_seed(seed);
    let mut obs = vec![0.0; env.state_dim()];
    env.set_true_state(start, &mut obs)
        .map_err(|e| anyhow!("--start {start:?}: {e}"))?;
    let names = env.true_state_names().join(",");
    let mut out = format!("step,action,{names},reward,done\n");
    let fmt = |s: Vec<f64>| s.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",");
    out.push_str(&format!("0,,{},0,false\n", fmt(env.true_state())));
    for (i, &a) in actions.iter().enumerate() {
        if a >= env.n_actions() {
            bail!("--actions: action {a} is out of range: must be < {}", env.n_actions());
        }
        let o = env.step(a, &mut rng, &mut obs);
        out.push_str(&format!("{},{a},{},{},{}\n", i + 1, fmt(env.true_state()), o.reward, o.done));
        if o.done {
            break;
        }
    }
    Ok(out)
}
