//! Why does a learned robot population bump? Loads a saved robot run (its
//! `config.toml` and `repeat-<REPEAT>/population.json`), runs `TRIALS`
//! exploit trials of Spiking TCS from that population with engine seed 7 on
//! the run's robot, wrapped so that every bump is logged, and prints: the
//! trials' goal rate and steps; the largest IR input on the step before each
//! bump; the steps with some IR input above 0 before a bump, and how many of
//! them drove forward or turned away from the brighter IR side; the agent
//! steps between bumps; the share of reversals after which all three IR
//! inputs read 0; the share of approaches that no constant turn from the
//! first IR reading could have saved; and the contact bearings from the
//! heading in 15° bins. Engine and environment overrides as TOML in `$P` and
//! `$E`, laid over the run's `[engine]` and `[environment]`.
//!
//! `cargo run --release -p stcs-envs --example robot_bumps -- runs/robot-b035f-ga10 0 10`
//!
//! Arguments: the run directory, the repeat (default 0) and the number of
//! exploit trials (default 10). The trials start from the saved population
//! with a fresh generator (seed 7) and GA clock 0, so the figures depend only
//! on the run and the arguments.

use std::f64::consts::PI;
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use rand::Rng;
use stcs::env::{Environment, Outcome, StateError};
use stcs::lcs::{Params, Population};
use stcs::net::{Activation, Spiking};
use stcs::tcs::{Tcs, TcsState, TrialMode};
use stcs_envs::robot::kinematics::BODY_RADIUS;
use stcs_envs::robot::world::World;
use stcs_envs::robot::{Pose, Robot, RobotConfig};

const USAGE: &str = "usage: robot_bumps RUN_DIR [REPEAT (an integer >= 0, default 0)] \
                     [TRIALS (an integer >= 1, default 10)]";

/// Seed of the engine's generator for the exploit trials.
const ENGINE_SEED: u64 = 7;
/// How far beyond the body radius the contact of a bump is looked for from
/// the pose before the bumping step, m: a little more than an agent step
/// can drive the centre (10 rad/s × 1.1 slip × 7.5 mm wheel × 64 ms ≈ 5.3 mm).
const CONTACT_MARGIN: f64 = 0.0062;
/// Agent steps a constant turn must last without a bump to save an approach.
const ESCAPE_STEPS: usize = 40;
/// Seed of the generator (wheel slip, sensor noise) of the escape tests.
const ESCAPE_SEED: u64 = 99;
/// An IR input above this is taken as the obstacle having been seen.
const IR_SEEN: f64 = 0.05;

/// The largest of the three IR inputs of an observation (0 if all are 0).
fn max_ir(obs: &[f64]) -> f64 {
    obs[..3].iter().copied().fold(0.0, f64::max)
}

/// One agent step of an approach: where it started and what was chosen on
/// which IR inputs.
#[derive(Clone, Copy, Debug)]
struct ApproachStep {
    /// The true pose before the step.
    pose: Pose,
    /// The action taken (0 forward, 1 left, 2 right).
    action: usize,
    /// The left IR input of the observation the action was chosen on.
    ir_left: f64,
    /// The right IR input of that observation.
    ir_right: f64,
}

impl ApproachStep {
    /// Whether the step turned away from the side whose IR reads more.
    fn turns_away(&self) -> bool {
        (self.action == 2 && self.ir_left > self.ir_right)
            || (self.action == 1 && self.ir_right > self.ir_left)
    }
}

/// What was logged at one bump.
#[derive(Clone, Copy, Debug)]
struct Bump {
    /// Bearing of the contact from the heading before the bumping step,
    /// degrees in `[-180, 180)`; positive is to the left. The contact is the
    /// obstacle point closest to the centre at that pose.
    bearing: f64,
    /// Agent steps since the previous bump or the start of the trial,
    /// counting the bumping step.
    gap: usize,
    /// The largest IR input of the observation the bumping step was chosen on.
    ir_before: f64,
    /// The largest IR input after the reversal.
    ir_after: f64,
    /// Steps chosen on an observation with some IR input above 0 before the
    /// bump, counting the bumping step: the steps since the last reading of
    /// 0 on all three IR inputs, without the step chosen on that reading (or
    /// since the previous bump or the start, without their first step).
    seen: usize,
    /// Of those, steps that drove forward.
    forward: usize,
    /// Of those, steps that turned away from the brighter IR side.
    away: usize,
    /// Whether a constant left turn from the first IR reading (the pose
    /// before the first of the `seen` steps, or before the bumping step if
    /// there are none) would have lasted [`ESCAPE_STEPS`] without a bump.
    saved_by_left: bool,
    /// The same for a constant right turn.
    saved_by_right: bool,
}

/// The run's robot, logging every bump. Only exploit (and explore) trials
/// are supported: it has no static start.
#[derive(Clone, Debug)]
struct BumpLogger {
    robot: Robot,
    world: World,
    bumps: Vec<Bump>,
    /// Agent steps since the previous bump or the start of the trial.
    since_bump: usize,
    /// The observation the next action is chosen on.
    last_obs: [f64; 6],
    /// The steps since the last reading of 0 on all IR inputs, the last
    /// bump or the start, whichever is latest; the first was chosen on that
    /// reading.
    approach: Vec<ApproachStep>,
}

impl BumpLogger {
    fn new(robot: Robot) -> Self {
        Self {
            world: World::new(robot.config().box_half_size),
            robot,
            bumps: Vec::new(),
            since_bump: 0,
            last_obs: [0.0; 6],
            approach: Vec::new(),
        }
    }

    /// The bump just made by the step from `pose`; `obs` is the observation
    /// after the reversal.
    fn bump(&self, pose: Pose, obs: &[f64]) -> Bump {
        let contact = self
            .world
            .overlap(pose.x, pose.y, BODY_RADIUS + CONTACT_MARGIN)
            .expect("a bump has its contact within one agent step of the pose before it");
        let direction = (contact.y - pose.y).atan2(contact.x - pose.x);
        let bearing = (direction - pose.heading + 3.0 * PI).rem_euclid(2.0 * PI) - PI;
        let seen = &self.approach[1.min(self.approach.len())..];
        let first_reading = seen.first().map_or(pose, |s| s.pose);
        Bump {
            bearing: bearing.to_degrees(),
            gap: self.since_bump,
            ir_before: max_ir(&self.last_obs),
            ir_after: max_ir(obs),
            seen: seen.len(),
            forward: seen.iter().filter(|s| s.action == 0).count(),
            away: seen.iter().filter(|s| s.turns_away()).count(),
            saved_by_left: self.escapes(first_reading, 1),
            saved_by_right: self.escapes(first_reading, 2),
        }
    }

    /// Whether `action`, held from `start`, lasts [`ESCAPE_STEPS`] agent
    /// steps without a bump (with its own fixed-seed noise).
    fn escapes(&self, start: Pose, action: usize) -> bool {
        let mut robot = self.robot.clone();
        let mut obs = [0.0; 6];
        if robot
            .set_true_state(&[start.x, start.y, start.heading], &mut obs)
            .is_err()
        {
            return false;
        }
        let mut rng = stcs::rng::rng_from_seed(ESCAPE_SEED);
        (0..ESCAPE_STEPS).all(|_| !robot.step(action, &mut rng, &mut obs).forced_drop)
    }
}

impl Environment for BumpLogger {
    fn state_dim(&self) -> usize {
        self.robot.state_dim()
    }

    fn n_actions(&self) -> usize {
        self.robot.n_actions()
    }

    fn bounds(&self) -> &[(f64, f64)] {
        self.robot.bounds()
    }

    fn state_names(&self) -> &[&'static str] {
        self.robot.state_names()
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        self.robot.reset(rng, obs);
        self.since_bump = 0;
        self.approach.clear();
        self.last_obs.copy_from_slice(obs);
    }

    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R, obs: &mut [f64]) -> Outcome {
        let pose = self.robot.pose();
        if max_ir(&self.last_obs) == 0.0 {
            self.approach.clear();
        }
        self.approach.push(ApproachStep {
            pose,
            action,
            ir_left: self.last_obs[0],
            ir_right: self.last_obs[2],
        });
        let out = self.robot.step(action, rng, obs);
        self.since_bump += 1;
        if out.forced_drop {
            let bump = self.bump(pose, obs);
            self.bumps.push(bump);
            self.approach.clear();
            self.since_bump = 0;
        }
        self.last_obs.copy_from_slice(obs);
        out
    }

    fn decode(&self, activation: Activation) -> Option<usize> {
        self.robot.decode(activation)
    }

    fn true_state(&self) -> Vec<f64> {
        self.robot.true_state()
    }

    fn true_state_names(&self) -> &[&'static str] {
        self.robot.true_state_names()
    }

    fn set_true_state(&mut self, state: &[f64], obs: &mut [f64]) -> Result<(), StateError> {
        self.robot.set_true_state(state, obs)?;
        self.last_obs.copy_from_slice(obs);
        Ok(())
    }

    fn generality_probes(&self) -> Vec<Vec<f64>> {
        self.robot.generality_probes()
    }
}

/// The run's settings, with `$P` and `$E` laid over them.
struct RunConfig {
    params: Params,
    robot: RobotConfig,
    repeats: u64,
}

/// Lay `over` onto `base`, merging nested tables key by key.
fn deep_merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => deep_merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The TOML table in the environment variable `var` (empty if unset).
fn overrides(var: &str) -> Result<toml::Table> {
    let text = match std::env::var(var) {
        Ok(text) => text,
        Err(std::env::VarError::NotPresent) => String::new(),
        Err(e) => bail!("${var}: {e}"),
    };
    toml::from_str(&text).with_context(|| format!("${var} is not a TOML table"))
}

/// A config value as written in TOML, or "missing".
fn shown(value: Option<&toml::Value>) -> String {
    value.map_or_else(|| "missing".to_string(), ToString::to_string)
}

/// Read `config.toml` of the run in `dir`.
fn load_config(dir: &Path) -> Result<RunConfig> {
    let path = dir.join("config.toml");
    let name = path.display();
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {name}"))?;
    let mut config: toml::Table =
        toml::from_str(&text).with_context(|| format!("{name} is not valid TOML"))?;
    let mut section = |key: &str| match config.remove(key) {
        Some(toml::Value::Table(t)) => Ok(t),
        _ => Err(anyhow!("{name} has no [{key}] table")),
    };
    let mut environment = section("environment")?;
    let engine = section("engine")?;
    match config.get("representation") {
        Some(toml::Value::String(r)) if r == "spiking" => {}
        other => bail!(
            "{name}: representation is {}, not \"spiking\"",
            shown(other)
        ),
    }
    let repeats = config
        .get("repeats")
        .and_then(|v| v.as_integer())
        .and_then(|r| u64::try_from(r).ok())
        .ok_or_else(|| anyhow!("{name} has no valid `repeats`"))?;
    match environment.remove("kind") {
        Some(toml::Value::String(kind)) if kind == "robot" => {}
        other => bail!(
            "{name}: environment kind is {}, not \"robot\"",
            shown(other.as_ref())
        ),
    }
    deep_merge(&mut environment, overrides("E")?);
    let robot: RobotConfig = toml::Value::Table(environment)
        .try_into()
        .with_context(|| format!("[environment] of {name} with $E is not a robot config"))?;
    // `engine.init` has no serde defaults: lay the run's engine over them.
    let mut params =
        toml::Table::try_from(Params::default()).context("cannot print the default engine")?;
    deep_merge(&mut params, engine);
    deep_merge(&mut params, overrides("P")?);
    let params: Params = toml::Value::Table(params)
        .try_into()
        .with_context(|| format!("[engine] of {name} with $P is not an engine config"))?;
    Ok(RunConfig {
        params,
        robot,
        repeats,
    })
}

/// Argument `index` (1-based) named `name`, parsed, at least `min`, or
/// `default` if absent.
fn int_arg(index: usize, name: &str, default: u64, min: u64) -> Result<u64> {
    match std::env::args().nth(index) {
        None => Ok(default),
        Some(a) => a
            .parse()
            .ok()
            .filter(|&n| n >= min)
            .ok_or_else(|| anyhow!("{name} `{a}` is not an integer >= {min}\n{USAGE}")),
    }
}

/// Counts per bin and their shares of `n`, as two aligned rows.
fn print_bins(title: &str, labels: &[&str], counts: &[usize], n: f64) {
    print!("{title:<10}");
    for l in labels {
        print!(" {l:>6}");
    }
    print!("\n{:<10}", "bumps");
    for c in counts {
        print!(" {c:>6}");
    }
    print!("\n{:<10}", "share");
    for &c in counts {
        print!(" {:>6.3}", c as f64 / n);
    }
    println!();
}

fn main() -> Result<()> {
    let dir = std::env::args().nth(1).ok_or_else(|| anyhow!(USAGE))?;
    let repeat = int_arg(2, "REPEAT", 0, 0)?;
    let trials = int_arg(3, "TRIALS", 10, 1)?;
    let dir = Path::new(&dir);
    let config = load_config(dir)?;
    if repeat >= config.repeats {
        bail!(
            "REPEAT {repeat}: the run in {} has {} repeats",
            dir.display(),
            config.repeats
        );
    }
    let pop_path = dir.join(format!("repeat-{repeat}")).join("population.json");
    let pop_name = pop_path.display();
    let text =
        std::fs::read_to_string(&pop_path).with_context(|| format!("cannot read {pop_name}"))?;
    let population: Population<Spiking> = serde_json::from_str(&text)
        .with_context(|| format!("{pop_name} is not a spiking population"))?;
    let robot = Robot::new(config.robot).context("the run's robot config (with $E)")?;
    let state = TcsState {
        population,
        rng: stcs::rng::rng_from_seed(ENGINE_SEED),
        time: 0.0,
    };
    let params = config
        .params
        .check()
        .context("the run's engine (with $P)")?;
    let mut tcs: Tcs<Spiking, _> = Tcs::from_state(params, BumpLogger::new(robot), state);

    let (mut goals, mut macro_steps, mut agent_steps) = (0usize, 0usize, 0usize);
    for _ in 0..trials {
        let r = tcs.trial(TrialMode::Exploit, false)?;
        goals += usize::from(r.reached_goal);
        macro_steps += r.macro_steps;
        agent_steps += r.agent_steps;
    }
    let t = trials as f64;
    println!(
        "{pop_name}: {trials} exploit trials, engine seed {ENGINE_SEED}, box half-size {}",
        tcs.env().robot.config().box_half_size
    );
    println!(
        "goal rate {:.2}; per trial: macro steps {:.1}, agent steps {:.0}",
        goals as f64 / t,
        macro_steps as f64 / t,
        agent_steps as f64 / t
    );

    let bumps = &tcs.env().bumps;
    if bumps.is_empty() {
        println!("no bumps");
        return Ok(());
    }
    let n = bumps.len() as f64;
    let share = |f: fn(&Bump) -> bool| bumps.iter().filter(|b| f(b)).count() as f64 / n;
    let mean = |f: fn(&Bump) -> usize| bumps.iter().map(|b| f(b) as f64).sum::<f64>() / n;
    println!("bumps: {} ({:.1} per trial)", bumps.len(), n / t);
    println!(
        "largest IR input on the step before a bump: min {:.3}; above {IR_SEEN} in {:.3} of bumps",
        bumps
            .iter()
            .map(|b| b.ir_before)
            .fold(f64::INFINITY, f64::min),
        share(|b| b.ir_before > IR_SEEN)
    );
    println!(
        "steps with IR > 0 before a bump (mean): {:.1}, of them forward {:.1}, \
         turning away from the brighter IR side {:.1}",
        mean(|b| b.seen),
        mean(|b| b.forward),
        mean(|b| b.away)
    );
    println!(
        "all three IR inputs 0 after the reversal: {:.3} of bumps",
        share(|b| b.ir_after == 0.0)
    );
    println!(
        "saved by a constant turn from the first IR reading ({ESCAPE_STEPS} agent steps \
         without a bump): left {:.3}, right {:.3}, either {:.3}, neither {:.3}",
        share(|b| b.saved_by_left),
        share(|b| b.saved_by_right),
        share(|b| b.saved_by_left || b.saved_by_right),
        share(|b| !b.saved_by_left && !b.saved_by_right)
    );

    println!("\nagent steps since the previous bump or the start of the trial:");
    let mut gaps = [0usize; 6];
    for b in bumps {
        let k = match b.gap {
            ..=1 => 0,
            2..=5 => 1,
            6..=15 => 2,
            16..=25 => 3,
            26..=100 => 4,
            _ => 5,
        };
        gaps[k] += 1;
    }
    let gap_labels = ["1", "2-5", "6-15", "16-25", "26-100", ">100"];
    print_bins("steps", &gap_labels, &gaps, n);

    println!("\n|bearing| of the contact from the heading, degrees:");
    let mut bearings = [0usize; 7];
    for b in bumps {
        bearings[((b.bearing.abs() / 15.0).floor() as usize).min(6)] += 1;
    }
    let bearing_labels = ["0-15", "15-30", "30-45", "45-60", "60-75", "75-90", ">90"];
    print_bins("|bearing|", &bearing_labels, &bearings, n);
    Ok(())
}
