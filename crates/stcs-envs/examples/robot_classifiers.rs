//! Does a learned robot population hold a classifier that could drive the
//! robot to the light on its own?
//!
//! Loads a spiking `population.json` of a robot run and lets every
//! macroclassifier's network drive the robot alone, as the single member of
//! an \[A\] that switches actions would: every agent step the network
//! processes the scaled inputs (membrane state carried, reset at the start
//! of each trial) and its output picks forward, left or right. Where it
//! advocates no action (its "don't match" output is high, or (low, low)) the
//! engine would drop it; here that is counted and the previous action kept.
//! Prints how many classifiers reach the goal from how many starts, and the
//! best ones with their bumps, drops, fitness and numerosity. Environment
//! overrides as TOML in `$E` (use the run's settings).
//!
//! `cargo run --release -p stcs-envs --example robot_classifiers -- runs/robot/repeat-0/population.json 20`

use anyhow::{anyhow, Context, Result};
use stcs::env::{scale_into, Environment};
use stcs::lcs::Population;
use stcs::net::{NetParams, Network, Spiking};
use stcs_envs::robot::{Robot, RobotConfig};

/// One classifier driving on its own, over all starts.
#[derive(Clone, Copy, Default)]
struct Drive {
    goals: f64,
    goal_steps: f64,
    bumps: f64,
    drops: f64,
}

fn main() -> Result<()> {
    let usage = "usage: robot_classifiers POPULATION.json [STARTS (an integer >= 1, default 20)]";
    let path = std::env::args().nth(1).ok_or_else(|| anyhow!(usage))?;
    let starts: u64 = match std::env::args().nth(2) {
        None => 20,
        Some(a) => a
            .parse()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| anyhow!(usage))?,
    };
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {path}"))?;
    let pop: Population<Spiking> = serde_json::from_str(&text)
        .with_context(|| format!("{path} is not a spiking population"))?;
    let envx = std::env::var("E").unwrap_or_default();
    let config: RobotConfig = toml::from_str(&envx).context("$E is not a robot config")?;
    let robot = Robot::new(config).map_err(|e| anyhow!("$E: {e}"))?;
    let params = NetParams::default();
    let max_steps = 3000;
    let results: Vec<Drive> = pop
        .classifiers()
        .iter()
        .map(|c| drive(&robot, &c.net, &params, starts, max_steps))
        .collect();
    let n = results.len();
    println!("{path}: {n} macroclassifiers, {starts} starts, at most {max_steps} agent steps each");
    for share in [0.25, 0.5, 0.9, 1.0] {
        let k = results
            .iter()
            .filter(|d| d.goals >= share * starts as f64)
            .count();
        println!(
            "reach the goal from >= {:>3.0} % of starts: {k}",
            share * 100.0
        );
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (&results[a], &results[b]);
        y.goals
            .total_cmp(&x.goals)
            .then(x.bumps.total_cmp(&y.bumps))
    });
    println!("best: goal rate, agent steps (goal), bumps/trial, no-action steps/trial, fitness, numerosity, experience, hidden");
    for &i in order.iter().take(10) {
        let d = results[i];
        let c = &pop.classifiers()[i];
        println!(
            "  {:.2} {:>6.0} {:>7.1} {:>8.1} {:>9.4} {:>3} {:>6} {:>2}",
            d.goals / starts as f64,
            d.goal_steps / d.goals.max(1.0),
            d.bumps / starts as f64,
            d.drops / starts as f64,
            c.fitness,
            c.numerosity,
            c.experience,
            c.net.stats().hidden,
        );
    }
    Ok(())
}

/// `net` driving alone from the starts of seeds 0, 1, ...
fn drive(robot: &Robot, net: &Spiking, params: &NetParams, starts: u64, max_steps: u64) -> Drive {
    let mut d = Drive::default();
    let mut net = net.clone();
    let (mut obs, mut s) = ([0.0; 6], [0.0; 6]);
    for seed in 0..starts {
        let mut rng = stcs::rng::rng_from_seed(seed);
        let mut env = robot.clone();
        env.reset(&mut rng, &mut obs);
        net.reset();
        let mut action = 0;
        for step in 1..=max_steps {
            scale_into(&obs, env.bounds(), &mut s);
            let a = net.activate(&s, params);
            match if a.matches() { env.decode(a) } else { None } {
                Some(x) => action = x,
                None => d.drops += 1.0,
            }
            let out = env.step(action, &mut rng, &mut obs);
            if out.forced_drop {
                d.bumps += 1.0;
            }
            if out.done {
                d.goals += 1.0;
                d.goal_steps += step as f64;
                break;
            }
        }
    }
    d
}
