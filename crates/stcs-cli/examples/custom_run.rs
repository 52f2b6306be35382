//! A user's own environment run into a run directory, as `stcs run` writes
//! one, then reported, replayed from a snapshot and resumed.
//!
//! ```text
//! cargo run --release -p stcs-cli --example custom_run -- runs/corridor
//! stcs report runs/corridor        # the same report, from the stcs binary
//! ```
//!
//! docs/CUSTOM_ENV.md walks through it; `cargo test` runs its test.

use anyhow::{anyhow, Result};
use rand::Rng;
use stcs::env::{Environment, Outcome};
use stcs::net::{Activation, Spiking};
use stcs::tcs::Tcs;
use stcs_cli::config::{from_table, EnvConfig};
use stcs_cli::engine::EnvFromConfig;
use stcs_cli::{custom, report};
use std::path::Path;

/// A corridor on [0, 1]: move right or left by `step`; reward 1 at x >= 0.9.
#[derive(Clone, Debug)]
struct Corridor {
    x: f64,
    step: f64,
}

#[rustfmt::skip] // one line per method, to show the whole environment at once
impl Environment for Corridor {
    fn state_dim(&self) -> usize { 1 }
    fn n_actions(&self) -> usize { 2 } // 0 = right, 1 = left
    fn bounds(&self) -> &[(f64, f64)] { &[(0.0, 1.0)] }
    fn state_names(&self) -> &[&'static str] { &["x"] }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        self.x = rng.gen_range(0.0..0.8);
        obs[0] = self.x;
    }
    fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R, obs: &mut [f64]) -> Outcome {
        self.x = (self.x + if action == 0 { self.step } else { -self.step }).clamp(0.0, 1.0);
        obs[0] = self.x;
        let done = self.x >= 0.9;
        Outcome { reward: if done { 1.0 } else { 0.0 }, done, ..Outcome::default() }
    }
    fn decode(&self, a: Activation) -> Option<usize> {
        match (a.out1, a.out2) { (true, true) => Some(0), (false, false) => None, _ => Some(1) }
    }
    fn true_state(&self) -> Vec<f64> { vec![self.x] } // recorded in replayed paths
    fn true_state_names(&self) -> &[&'static str] { &["x"] }
}

/// Built from the config's `[environment.settings]` table.
impl EnvFromConfig for Corridor {
    fn from_config(c: &EnvConfig) -> Result<Self> {
        let EnvConfig::Custom(c) = c else {
            return Err(anyhow!("the corridor needs `kind = \"custom\"`"));
        };
        let step = c
            .settings
            .get("step")
            .and_then(|v| v.as_float())
            .unwrap_or(0.1);
        if !(step > 0.0 && step <= 0.5) {
            return Err(anyhow!(
                "key `environment.settings.step` = {step} is out of range: allowed (0, 0.5]"
            ));
        }
        Ok(Corridor { x: 0.0, step })
    }
}

/// The engine type: Spiking TCS on the corridor.
type Engine = Tcs<Spiking, Corridor>;

const CONFIG: &str = r#"
representation = "spiking"
trials = 600
repeats = 2
seed = 1
metrics_interval = 100
snapshots = [2, 600]

[environment]
kind = "custom"
name = "corridor"
settings = { step = 0.1 }

[engine]
population = 300
t_drop = 20
eps0 = 0.01   # absolute: about 1 % of the largest reward (1)
"#;

/// Run, report and replay the corridor into `dir`.
fn run(dir: &Path, quiet: bool) -> Result<()> {
    let config = from_table(toml::from_str(CONFIG)?)?;
    custom::run::<Engine>(dir, &config, Some(2), quiet)?;
    let out = report::report(dir, None)?;
    eprintln!("report written to {}", out.display());
    for trial in [2, 600] {
        let r = custom::replay::<Engine>(dir, 0, Some(trial), 1)?;
        println!(
            "repeat 0 after trial {trial}: {} macro steps, {} agent steps, goal {}",
            r.macro_steps, r.agent_steps, r.reached_goal
        );
    }
    custom::resume::<Engine>(dir, None, quiet) // a finished run: nothing to do
}

fn main() -> Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "runs/corridor".into());
    run(Path::new(&dir), false)
}

#[test]
fn the_corridor_runs_into_a_run_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("corridor");
    run(&dir, true).unwrap();
    for f in [
        "config.toml",
        "summary.json",
        "report/summary.md",
        "report/macro-steps.png",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    for k in 0..2 {
        for f in [
            "metrics.csv",
            "checkpoint.json",
            "snapshot-2.json",
            "population.json",
            "result.json",
        ] {
            assert!(
                dir.join(format!("repeat-{k}/{f}")).exists(),
                "repeat-{k}/{f}"
            );
        }
    }
    let metrics = std::fs::read_to_string(dir.join("repeat-0/metrics.csv")).unwrap();
    assert_eq!(metrics.lines().count(), 7, "a header and 6 rows");
    let path = custom::replay::<Engine>(&dir, 0, None, 1)
        .unwrap()
        .path
        .unwrap();
    assert!(
        path.iter().all(|p| p.state.len() == 1),
        "true states recorded"
    );
    assert!(custom::run::<Engine>(
        &dir,
        &from_table(toml::from_str(CONFIG).unwrap()).unwrap(),
        None,
        true
    )
    .is_err());
}
