//! From a validated config to concrete, statically typed engines.
//!
//! [`with_engine!`] matches (representation x environment) once and calls a
//! generic function with the concrete engine type, so the per-trial loop is
//! monomorphised: no trait objects inside it.
//!
//! STAND-IN: the classifier-system engine (`stcs::tcs::Tcs`) and the
//! environments (`stcs-envs`) have not landed on main yet. Until they do,
//! every arm uses [`StandIn`], a tiny seeded simulator of learning curves
//! with the same interface (deterministic, checkpointable), so that the
//! whole pipeline (parallel repeats, checkpoints, resume, reports) is real
//! and tested. `stcs run` says so on stderr. Replacing it is one line per arm.

use crate::config::{Config, EnvConfig, Representation};
use anyhow::Result;
use rand::Rng;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use stcs::env::Optimum;
use stcs::experiment::{Engine, PopulationSummary, TrialMode, TrialStats};
use stcs::rng::{rng_from_seed, StcsRng};

/// Whether the engines are still the stand-in.
pub const STAND_IN: bool = true;

/// What `stcs run` needs from an engine beyond the experiment loop.
pub trait RunEngine: Engine + Send + Sized {
    /// The checkpointable state.
    type State: Serialize + DeserializeOwned;
    /// A new engine for one repeat, seeded with the repeat's seed.
    fn build(config: &Config, seed: u64) -> Result<Self>;
    /// The engine back from a checkpoint.
    fn restore(config: &Config, state: Self::State) -> Result<Self>;
    /// The state for a checkpoint.
    fn save(&self) -> &Self::State;
    /// The population, human-readable, for `population.json`.
    fn population(&self) -> serde_json::Value;
    /// The environment's optimum for the config's `t_drop`.
    fn optimum(config: &Config) -> Option<Optimum>;
}

/// Call `$f::<Engine>($args)` with the concrete engine type for `$config`.
#[macro_export]
macro_rules! with_engine {
    ($config:expr, $f:ident ( $($arg:expr),* $(,)? )) => {{
        use $crate::config::{EnvConfig as Ec, Representation as Rp};
        match (&$config.representation, &$config.environment) {
            (Rp::Spiking, Ec::MountainCar(_)) => $f::<$crate::engine::StandIn>($($arg),*),
            (Rp::Spiking, Ec::Grid(_)) => $f::<$crate::engine::StandIn>($($arg),*),
            (Rp::Spiking, Ec::Robot(_)) => $f::<$crate::engine::StandIn>($($arg),*),
            (Rp::Mlp, Ec::MountainCar(_)) => $f::<$crate::engine::StandIn>($($arg),*),
            (Rp::Mlp, Ec::Grid(_)) => $f::<$crate::engine::StandIn>($($arg),*),
            (Rp::Mlp, Ec::Robot(_)) => $f::<$crate::engine::StandIn>($($arg),*),
        }
    }};
}

/// The stand-in engine's state (see the module docs).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StandInState {
    rng: StcsRng,
    explored: u64,
    start_macro: f64,
    optimum_macro: f64,
    static_macro: Option<f64>,
    speed: f64,
    population: usize,
    hidden: f64,
    rates: [f64; 4],
}

/// A seeded simulator of learning curves, standing in for the real engine.
#[derive(Clone, Debug)]
pub struct StandIn {
    state: StandInState,
}

fn nominal_optimum(config: &Config) -> Optimum {
    let (agent, macro_steps, statics) = match &config.environment {
        EnvConfig::MountainCar(_) => (60.0, 1.6, None),
        EnvConfig::Grid(g) => (0.93 / g.step, 1.5, Some((2.0, (1.4 / g.step).floor() + 1.0))),
        EnvConfig::Robot(_) => (640.0, 2.5, None),
    };
    Optimum {
        agent_steps: agent,
        macro_steps,
        static_macro_steps: statics.map(|s| s.0),
        static_agent_steps: statics.map(|s| s.1),
        method: "stand-in: the paper's nominal figures".into(),
    }
}

impl RunEngine for StandIn {
    type State = StandInState;

    fn build(config: &Config, seed: u64) -> Result<Self> {
        let mut rng = rng_from_seed(seed);
        let o = nominal_optimum(config);
        let speed = match config.representation {
            Representation::Spiking => 1.0,
            Representation::Mlp => 0.6,
        } * rng.gen_range(0.8..1.2);
        let rates = [rng.gen(), rng.gen(), rng.gen(), rng.gen()];
        Ok(Self {
            state: StandInState {
                rng,
                explored: 0,
                start_macro: 40.0,
                optimum_macro: o.macro_steps,
                static_macro: o.static_macro_steps,
                speed,
                population: config.engine.population,
                hidden: config.engine.init.hidden as f64,
                rates,
            },
        })
    }

    fn restore(_config: &Config, state: StandInState) -> Result<Self> {
        Ok(Self { state })
    }

    fn save(&self) -> &StandInState {
        &self.state
    }

    fn population(&self) -> serde_json::Value {
        serde_json::json!({ "stand_in": true, "state": self.state })
    }

    fn optimum(config: &Config) -> Option<Optimum> {
        Some(nominal_optimum(config))
    }
}

impl Engine for StandIn {
    fn run_trial(&mut self, mode: TrialMode) -> TrialStats {
        let s = &mut self.state;
        let progress = (-(s.explored as f64) * s.speed / 30.0).exp();
        let base = match mode {
            TrialMode::Static => s.static_macro.unwrap_or(s.optimum_macro).ceil(),
            _ => s.optimum_macro,
        };
        let noise: f64 = s.rng.gen_range(-0.5..0.9);
        let macro_steps = (base + (s.start_macro - base) * progress + noise).round().max(1.0) as u64;
        if mode == TrialMode::Explore {
            s.explored += 1;
            for r in &mut s.rates {
                *r = (*r * (1.0 + s.rng.gen_range(-0.05..0.04))).clamp(1e-4, 1.0);
            }
            s.hidden += s.rng.gen_range(-0.01..0.012);
            s.hidden = s.hidden.max(1.0);
        }
        TrialStats {
            macro_steps,
            agent_steps: macro_steps * 10 + s.rng.gen_range(0..5),
            action_switches: u64::from(s.rng.gen_bool(0.2)),
        }
    }

    fn has_static_start(&self) -> bool {
        self.state.static_macro.is_some()
    }

    fn summary(&self) -> PopulationSummary {
        let s = &self.state;
        let fill = 1.0 - (-(s.explored as f64) / 50.0).exp();
        PopulationSummary {
            macroclassifiers: ((s.population as f64) * 0.8 * fill) as usize,
            numerosity: ((s.population as f64) * fill) as usize,
            hidden_neurons: s.hidden,
            connected_hidden_neurons: s.hidden * 0.9,
            connectivity: 0.85,
            mu: s.rates[0],
            tau: s.rates[1],
            psi: s.rates[2],
            omega: s.rates[3],
            mean_error: 100.0 * (1.0 - fill * 0.9),
        }
    }
}
