//! Experiment configs: raw TOML (a preset or a file) plus command-line
//! overrides become one validated [`Config`] here, and nowhere else.
//!
//! Every override (`--set key=value`, `--trials`, ...) edits the parsed
//! `toml::Value` tree before deserializing, so it goes through exactly the
//! same checks as the file. Errors are one line and name the dotted key.

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use stcs::net::{InitSpec, NetParams};

/// The built-in presets: name, one-line description, TOML text.
pub const PRESETS: &[(&str, &str, &str)] = &[
    ("mountain-car", "mountain car, Spiking TCS (N=1000, t_drop=20, 5000 trials, 10 repeats)", include_str!("../../../configs/mountain-car.toml")),
    ("mountain-car-mlp", "mountain car, MLP TCS baseline", include_str!("../../../configs/mountain-car-mlp.toml")),
    ("grid-0.05", "grid world step 0.05, Spiking TCS (N=20000, t_drop=20, 20000 trials, 10 repeats)", include_str!("../../../configs/grid-0.05.toml")),
    ("grid-0.05-mlp", "grid world step 0.05, MLP TCS baseline", include_str!("../../../configs/grid-0.05-mlp.toml")),
    ("grid-0.005", "grid world step 0.005, Spiking TCS (N=20000, t_drop=200, 20000 trials, 10 repeats)", include_str!("../../../configs/grid-0.005.toml")),
    ("grid-0.005-mlp", "grid world step 0.005, MLP TCS baseline", include_str!("../../../configs/grid-0.005-mlp.toml")),
    ("robot", "light-seeking robot, Spiking TCS (N=3000, t_drop=300, 500 trials, 6 hidden at p=0.5)", include_str!("../../../configs/robot.toml")),
    ("robot-mlp", "light-seeking robot, MLP TCS baseline", include_str!("../../../configs/robot-mlp.toml")),
    ("smoke", "a tiny grid-world run that finishes in seconds", include_str!("../../../configs/smoke.toml")),
];

/// Classifier network kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Representation {
    /// Spiking (LIF) networks: Spiking TCS.
    Spiking,
    /// Feed-forward sigmoid networks: MLP TCS.
    Mlp,
}

/// Mountain car settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountainCarSettings {
    /// Reward at the goal.
    pub reward: f64,
}

impl Default for MountainCarSettings {
    fn default() -> Self {
        Self { reward: 1000.0 }
    }
}

/// Continuous grid world settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridSettings {
    /// Length of one move (paper: 0.05 or 0.005).
    pub step: f64,
    /// Multiplicative observation noise, uniform in `+-noise` (paper: 0.05).
    pub noise: f64,
    /// Reward at the goal.
    pub reward: f64,
}

impl Default for GridSettings {
    fn default() -> Self {
        Self {
            step: 0.05,
            noise: 0.05,
            reward: 1000.0,
        }
    }
}

/// Robot settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSettings {
    /// Relative noise of the light sensors (paper: 0.1).
    pub light_noise: f64,
    /// Relative noise of the IR sensors (paper: 0.02).
    pub ir_noise: f64,
    /// Reward at the goal.
    pub reward: f64,
}

impl Default for RobotSettings {
    fn default() -> Self {
        Self {
            light_noise: 0.1,
            ir_noise: 0.02,
            reward: 1000.0,
        }
    }
}

/// The environment and its settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EnvConfig {
    /// Mountain car (Sutton 1996).
    MountainCar(MountainCarSettings),
    /// Continuous grid world (Boyan & Moore).
    Grid(GridSettings),
    /// Light-seeking differential-drive robot.
    Robot(RobotSettings),
}

impl EnvConfig {
    /// The `kind` name as written in configs.
    pub fn kind(&self) -> &'static str {
        match self {
            EnvConfig::MountainCar(_) => "mountain-car",
            EnvConfig::Grid(_) => "grid",
            EnvConfig::Robot(_) => "robot",
        }
    }
}

/// Which clock a TCS time quantity counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Clock {
    /// Match-set formations.
    MacroSteps,
    /// Environment steps.
    AgentSteps,
}

/// Initial networks (`stcs::net::InitSpec` with defaults and strict keys).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitTable {
    /// Hidden neurons of a new network (paper: 1; robot: 6).
    pub hidden: usize,
    /// Probability that each site of a new network is connected (paper: 1; robot: 0.5).
    pub connection_prob: f64,
}

impl Default for InitTable {
    fn default() -> Self {
        let d = InitSpec::default();
        Self {
            hidden: d.hidden,
            connection_prob: d.connection_prob,
        }
    }
}

impl From<InitTable> for InitSpec {
    fn from(t: InitTable) -> Self {
        InitSpec {
            hidden: t.hidden,
            connection_prob: t.connection_prob,
        }
    }
}

/// The engine parameters, literature names (mirrors `stcs::lcs::Params`;
/// see DESIGN.md "XCSF + TCS" for their meaning and sources).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngineParams {
    /// `N`: maximum summed numerosity.
    pub population: usize,
    /// `t_drop`: maximum agent steps of one action set.
    pub t_drop: usize,
    /// Maximum macro steps of a trial (200).
    pub max_macro_steps: usize,
    /// `beta`: learning rate (0.2).
    pub beta: f64,
    /// `alpha`: accuracy fall-off (0.1).
    pub alpha: f64,
    /// `nu`: accuracy exponent (5).
    pub nu: f64,
    /// `eps0`: error threshold (10 = 1% of the maximum reward).
    pub eps0: f64,
    /// `theta_ga`: GA threshold (50).
    pub theta_ga: f64,
    /// `theta_del`: deletion experience threshold (50).
    pub theta_del: u64,
    /// `theta_sub`: subsumption experience threshold (20).
    pub theta_sub: u64,
    /// `delta`: deletion fitness fraction (0.1).
    pub delta: f64,
    /// `x0`: constant input of the computed prediction (1).
    pub x0: f64,
    /// `eta`: computed-prediction learning rate (0.2).
    pub eta: f64,
    /// `phi`: reward discount per trial time unit (0.45).
    pub phi: f64,
    /// `rho`: discount of the next prediction per agent step (0.005).
    pub rho: f64,
    /// Initial prediction error (0).
    pub initial_error: f64,
    /// Initial fitness (0.01).
    pub initial_fitness: f64,
    /// The clock of `t_t` in the temporal reward.
    pub reward_time: Clock,
    /// The clock of the GA threshold.
    pub ga_clock: Clock,
    /// Exploit trials update predictions (never the GA).
    pub learn_in_exploit: bool,
    /// GA subsumption on.
    pub ga_subsumption: bool,
    /// Covering gives up after this many random networks.
    pub covering_attempts: usize,
    /// New networks.
    pub init: InitTable,
    /// Network constants.
    pub net: NetParams,
}

impl Default for EngineParams {
    fn default() -> Self {
        Self {
            population: 1000,
            t_drop: 20,
            max_macro_steps: 200,
            beta: 0.2,
            alpha: 0.1,
            nu: 5.0,
            eps0: 10.0,
            theta_ga: 50.0,
            theta_del: 50,
            theta_sub: 20,
            delta: 0.1,
            x0: 1.0,
            eta: 0.2,
            phi: 0.45,
            rho: 0.005,
            initial_error: 0.0,
            initial_fitness: 0.01,
            reward_time: Clock::MacroSteps,
            ga_clock: Clock::MacroSteps,
            learn_in_exploit: false,
            ga_subsumption: true,
            covering_attempts: 10_000,
            init: InitTable::default(),
            net: NetParams::default(),
        }
    }
}

fn default_interval() -> u64 {
    50
}

/// A validated experiment config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Network kind.
    pub representation: Representation,
    /// Explore plus exploit trials per repeat.
    pub trials: u64,
    /// Repeats.
    pub repeats: u64,
    /// Master seed; repeat k uses `stcs::rng::repeat_seed(seed, k)`.
    pub seed: u64,
    /// Trials per metrics row and checkpoint.
    #[serde(default = "default_interval")]
    pub metrics_interval: u64,
    /// The task.
    pub environment: EnvConfig,
    /// The classifier system.
    #[serde(default)]
    pub engine: EngineParams,
}

/// Where a config came from.
#[derive(Clone, Debug)]
pub struct Source {
    /// Short name for run directories: the preset name or the file stem.
    pub name: String,
    /// For messages: `preset NAME` or the file path.
    pub label: String,
    text: String,
}

impl Source {
    /// A preset by name, or else a file path.
    pub fn resolve(spec: &str) -> Result<Self> {
        if let Some((name, _, text)) = PRESETS.iter().find(|(n, _, _)| *n == spec) {
            return Ok(Self {
                name: name.to_string(),
                label: format!("preset `{name}`"),
                text: text.to_string(),
            });
        }
        let path = Path::new(spec);
        if !path.is_file() {
            let names: Vec<_> = PRESETS.iter().map(|p| p.0).collect();
            bail!(
                "`{spec}` is neither a preset ({}) nor a config file",
                names.join(", ")
            );
        }
        Self::file(path)
    }

    /// A config file.
    pub fn file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        Ok(Self {
            name,
            label: path.display().to_string(),
            text,
        })
    }
}

/// Overrides from the command line, applied to the TOML tree in order.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `--set key=value` pairs, as typed.
    pub set: Vec<String>,
    /// `--repeats`.
    pub repeats: Option<u64>,
    /// `--trials`.
    pub trials: Option<u64>,
    /// `--seed`.
    pub seed: Option<u64>,
}

/// Parse, override, deserialize and check: the one place raw input becomes a [`Config`].
pub fn load(source: &Source, overrides: &Overrides) -> Result<Config> {
    let mut tree: toml::Table = toml::from_str(&source.text)
        .map_err(|e| anyhow!("malformed TOML in {}{}: {}", source.label, line_of(&source.text, &e), e.message().trim()))?;
    for kv in &overrides.set {
        let (key, value) = kv
            .split_once('=')
            .ok_or_else(|| anyhow!("--set `{kv}`: expected key=value"))?;
        set_key(&mut tree, key.trim(), parse_value(value.trim()))
            .with_context(|| format!("--set `{kv}`"))?;
    }
    let ints = [("repeats", overrides.repeats), ("trials", overrides.trials), ("seed", overrides.seed)];
    for (key, v) in ints {
        if let Some(v) = v {
            let v = i64::try_from(v).map_err(|_| anyhow!("--{key} {v}: must be at most {}", i64::MAX))?;
            tree.insert(key.into(), toml::Value::Integer(v));
        }
    }
    from_table(tree).with_context(|| format!("in {}", source.label))
}

/// Deserialize and check a TOML table.
pub fn from_table(tree: toml::Table) -> Result<Config> {
    let config: Config = serde_path_to_error::deserialize(toml::Value::Table(tree)).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        let inner = inner.lines().next().unwrap_or("").trim().to_string();
        if path == "." {
            anyhow!("{inner}")
        } else {
            anyhow!("key `{path}`: {inner}")
        }
    })?;
    config.check().map_err(|e| anyhow!("{e}"))?;
    Ok(config)
}

fn line_of(text: &str, e: &toml::de::Error) -> String {
    e.span()
        .map(|s| format!(" at line {}", text[..s.start.min(text.len())].matches('\n').count() + 1))
        .unwrap_or_default()
}

/// A `--set` value: a TOML value if it parses as one, else a string.
fn parse_value(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}

fn set_key(tree: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        bail!("`{key}` is not a dotted key");
    }
    let mut table = tree;
    for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry
            .as_table_mut()
            .ok_or_else(|| anyhow!("`{}` is not a table", parts[..=i].join(".")))?;
    }
    table.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// A value outside its allowed range.
#[derive(Debug)]
pub struct RangeError {
    key: String,
    value: String,
    allowed: &'static str,
}

impl std::fmt::Display for RangeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "key `{}` = {} is out of range: must be {}", self.key, self.value, self.allowed)
    }
}

struct Checker(Vec<RangeError>);

impl Checker {
    fn check<T: std::fmt::Display>(&mut self, key: &str, value: T, ok: bool, allowed: &'static str) {
        if !ok {
            self.0.push(RangeError {
                key: key.to_string(),
                value: value.to_string(),
                allowed,
            });
        }
    }
    fn prob(&mut self, key: &str, v: f64) {
        self.check(key, v, (0.0..=1.0).contains(&v), "in [0, 1]");
    }
    fn unit_open(&mut self, key: &str, v: f64) {
        self.check(key, v, v > 0.0 && v <= 1.0, "in (0, 1]");
    }
    fn non_neg(&mut self, key: &str, v: f64) {
        self.check(key, v, v >= 0.0 && v.is_finite(), "a finite number >= 0");
    }
    fn pos(&mut self, key: &str, v: f64) {
        self.check(key, v, v > 0.0 && v.is_finite(), "a finite number > 0");
    }
    fn at_least<T: PartialOrd + std::fmt::Display + Copy>(&mut self, key: &str, v: T, min: T, allowed: &'static str) {
        self.check(key, v, v >= min, allowed);
    }
}

impl Config {
    /// Range-check every value; the first problem is returned.
    pub fn check(&self) -> std::result::Result<(), RangeError> {
        let mut c = Checker(Vec::new());
        c.at_least("trials", self.trials, 1, "an integer >= 1");
        c.at_least("repeats", self.repeats, 1, "an integer >= 1");
        c.check("seed", self.seed, self.seed <= i64::MAX as u64, "at most 2^63 - 1");
        c.at_least("metrics_interval", self.metrics_interval, 1, "an integer >= 1");
        match &self.environment {
            EnvConfig::MountainCar(m) => c.pos("environment.reward", m.reward),
            EnvConfig::Grid(g) => {
                c.check("environment.step", g.step, g.step > 0.0 && g.step <= 0.5, "in (0, 0.5]");
                c.check("environment.noise", g.noise, (0.0..0.5).contains(&g.noise), "in [0, 0.5)");
                c.pos("environment.reward", g.reward);
            }
            EnvConfig::Robot(r) => {
                c.check("environment.light_noise", r.light_noise, (0.0..1.0).contains(&r.light_noise), "in [0, 1)");
                c.check("environment.ir_noise", r.ir_noise, (0.0..1.0).contains(&r.ir_noise), "in [0, 1)");
                c.pos("environment.reward", r.reward);
            }
        }
        let e = &self.engine;
        c.at_least("engine.population", e.population, 1, "an integer >= 1");
        c.at_least("engine.t_drop", e.t_drop, 1, "an integer >= 1");
        c.at_least("engine.max_macro_steps", e.max_macro_steps, 1, "an integer >= 1");
        c.unit_open("engine.beta", e.beta);
        c.unit_open("engine.alpha", e.alpha);
        c.pos("engine.nu", e.nu);
        c.non_neg("engine.eps0", e.eps0);
        c.non_neg("engine.theta_ga", e.theta_ga);
        c.prob("engine.delta", e.delta);
        c.pos("engine.x0", e.x0);
        c.unit_open("engine.eta", e.eta);
        c.non_neg("engine.phi", e.phi);
        c.non_neg("engine.rho", e.rho);
        c.non_neg("engine.initial_error", e.initial_error);
        c.pos("engine.initial_fitness", e.initial_fitness);
        c.at_least("engine.covering_attempts", e.covering_attempts, 1, "an integer >= 1");
        c.at_least("engine.init.hidden", e.init.hidden, 1, "an integer >= 1");
        c.prob("engine.init.connection_prob", e.init.connection_prob);
        let n = &e.net;
        c.non_neg("engine.net.lif_a", n.lif_a);
        c.prob("engine.net.lif_b", n.lif_b);
        c.non_neg("engine.net.lif_c", n.lif_c);
        c.check("engine.net.lif_threshold", n.lif_threshold, n.lif_threshold > n.lif_c && n.lif_threshold.is_finite(), "finite and > engine.net.lif_c");
        c.at_least("engine.net.network_steps", n.network_steps, 1, "an integer >= 1");
        c.check("engine.net.high_spikes", n.high_spikes, n.high_spikes >= 1 && n.high_spikes <= n.network_steps, "in [1, engine.net.network_steps]");
        c.prob("engine.net.mlp_high", n.mlp_high);
        c.prob("engine.net.weight_perturbation", n.weight_perturbation);
        c.check("engine.net.rate_min", n.rate_min, n.rate_min > 0.0 && n.rate_min <= n.rate_max, "in (0, engine.net.rate_max]");
        c.check("engine.net.rate_max", n.rate_max, n.rate_max > 0.0 && n.rate_max <= 1.0, "in (0, 1]");
        c.prob("engine.net.new_neuron_connection_prob", n.new_neuron_connection_prob);
        match c.0.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// The full resolved TOML, every field.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).context("cannot print the config as TOML")
    }
}

/// Read a run directory's resolved config.
pub fn load_run_config(dir: &Path) -> Result<(Config, PathBuf)> {
    let path = dir.join("config.toml");
    let source = Source::file(&path).with_context(|| format!("{} is not a run directory", dir.display()))?;
    let tree: toml::Table = toml::from_str(&source.text)
        .map_err(|e| anyhow!("malformed TOML in {}{}: {}", path.display(), line_of(&source.text, &e), e.message().trim()))?;
    let config = from_table(tree).with_context(|| format!("in {}", path.display()))?;
    Ok((config, path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_loads_and_round_trips() {
        for (name, _, _) in PRESETS {
            let c = load(&Source::resolve(name).unwrap(), &Overrides::default()).unwrap();
            let text = c.to_toml().unwrap();
            let again = from_table(toml::from_str(&text).unwrap()).unwrap();
            assert_eq!(c, again, "{name}");
        }
    }

    #[test]
    fn set_edits_nested_keys() {
        let o = Overrides {
            set: vec!["engine.init.hidden=3".into(), "representation=mlp".into()],
            ..Default::default()
        };
        let c = load(&Source::resolve("robot").unwrap(), &o).unwrap();
        assert_eq!(c.engine.init.hidden, 3);
        assert_eq!(c.representation, Representation::Mlp);
    }

    #[test]
    fn errors_name_the_key() {
        let bad = |set: &str| {
            let o = Overrides { set: vec![set.into()], ..Default::default() };
            format!("{:#}", load(&Source::resolve("smoke").unwrap(), &o).unwrap_err())
        };
        assert!(bad("engine.population=-5").contains("engine.population"));
        assert!(bad("engine.init.connection_prob=1.5").contains("engine.init.connection_prob"));
        assert!(bad("engine.bogus=1").contains("bogus"));
        assert!(bad("environment.kind=moon").contains("moon"));
    }
}

/// An environment config from its kind and `key=value` settings (for `stcs trace`).
pub fn env_config(kind: &str, set: &[String]) -> Result<EnvConfig> {
    let mut tree = toml::Table::new();
    tree.insert("kind".into(), toml::Value::String(kind.into()));
    for kv in set {
        let (key, value) = kv
            .split_once('=')
            .ok_or_else(|| anyhow!("--set `{kv}`: expected key=value"))?;
        set_key(&mut tree, key.trim(), parse_value(value.trim())).with_context(|| format!("--set `{kv}`"))?;
    }
    let env: EnvConfig = serde_path_to_error::deserialize(toml::Value::Table(tree)).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        anyhow!("environment key `{path}`: {}", inner.lines().next().unwrap_or("").trim())
    })?;
    let probe = Config {
        representation: Representation::Spiking,
        trials: 1,
        repeats: 1,
        seed: 0,
        metrics_interval: 1,
        environment: env,
        engine: EngineParams::default(),
    };
    probe.check().map_err(|e| anyhow!("{e}"))?;
    Ok(probe.environment)
}
