//! Can the robot's six sensors alone steer it round the box without bumping?
//!
//! Runs a family of hand-written *reactive* controllers, which see only what
//! a classifier sees (the noisy, scaled IR and light inputs of the current
//! step; no position, no memory), from fixed-seed random starts, and prints
//! per controller the goal rate, the agent steps of the trials that reached
//! the goal, the bumps per trial, and the macro steps the whole trial would
//! cost a single \[A\] whose network switched actions as the controller does
//! (one \[M\] per bump and per `t_drop` agent steps). Environment overrides
//! as TOML in `$E`, as in `robot_diagnosis`.
//!
//! `E='box_half_size = 0.35' cargo run --release -p stcs-envs --example robot_reactive -- 300`
//!
//! The controller: if any IR input exceeds `ir`, turn away from the side
//! that reads more (right on a tie); otherwise steer so that the left-minus-
//! right light difference plus `bias` stays within `±tol` (positive: turn
//! left). `bias != 0` keeps the light off to one side, so the robot passes
//! the box on that side instead of heading straight at it.

use anyhow::{anyhow, Context, Result};
use stcs::env::Environment;
use stcs_envs::robot::{Robot, RobotConfig};

/// The parameters of one reactive controller.
#[derive(Clone, Copy, Debug)]
struct Reactive {
    ir: f64,
    tol: f64,
    bias: f64,
}

impl Reactive {
    /// The action for observation `o` (0 forward, 1 left, 2 right).
    fn action(&self, o: &[f64; 6]) -> usize {
        let (ir_l, ir_f, ir_r) = (o[0], o[1], o[2]);
        if ir_l > self.ir || ir_f > self.ir || ir_r > self.ir {
            return if ir_l > ir_r { 2 } else { 1 };
        }
        let d = o[3] - o[5] + self.bias;
        if d > self.tol {
            1
        } else if d < -self.tol {
            2
        } else {
            0
        }
    }
}

#[derive(Default)]
struct Tally {
    trials: f64,
    goals: f64,
    goal_steps: f64,
    bumps: f64,
    macro_steps: f64,
}

fn main() -> Result<()> {
    let usage = "usage: robot_reactive STARTS (an integer >= 1)";
    let starts: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .filter(|&n| n >= 1)
        .ok_or_else(|| anyhow!(usage))?;
    let envx = std::env::var("E").unwrap_or_default();
    let config: RobotConfig = toml::from_str(&envx).context("$E is not a robot config")?;
    let robot = Robot::new(config).map_err(|e| anyhow!("$E: {e}"))?;
    let (t_drop, max_steps) = (300u64, 20_000u64);
    println!(
        "box half-size {}, {starts} starts, at most {max_steps} agent steps, t_drop {t_drop}",
        robot.config().box_half_size
    );
    println!("ir    tol   bias   goal rate  agent steps (goal)  bumps/trial  macro steps/trial");
    for ir in [0.05, 0.3, 0.6] {
        for tol in [0.02, 0.1] {
            for bias in [-0.4, -0.15, 0.0, 0.15, 0.4] {
                let ctrl = Reactive { ir, tol, bias };
                let t = evaluate(&robot, ctrl, starts, t_drop, max_steps);
                println!(
                    "{ir:<5} {tol:<5} {bias:<6} {:>9.3} {:>19.0} {:>12.1} {:>18.1}",
                    t.goals / t.trials,
                    t.goal_steps / t.goals.max(1.0),
                    t.bumps / t.trials,
                    t.macro_steps / t.trials,
                );
            }
        }
    }
    Ok(())
}

/// `starts` trials from the starts of seeds 0, 1, ...
fn evaluate(robot: &Robot, ctrl: Reactive, starts: u64, t_drop: u64, max_steps: u64) -> Tally {
    let mut t = Tally::default();
    for seed in 0..starts {
        let mut rng = stcs::rng::rng_from_seed(seed);
        let mut env = robot.clone();
        let mut o = [0.0; 6];
        env.reset(&mut rng, &mut o);
        let (mut steps, mut segment, mut formations, mut bumps) = (0, 0, 1, 0);
        let mut goal = false;
        while steps < max_steps {
            let out = env.step(ctrl.action(&o), &mut rng, &mut o);
            steps += 1;
            segment += 1;
            if out.forced_drop {
                bumps += 1;
            }
            if out.done {
                goal = true;
                break;
            }
            if out.forced_drop || segment == t_drop {
                formations += 1;
                segment = 0;
            }
        }
        t.trials += 1.0;
        t.bumps += f64::from(bumps);
        t.macro_steps += f64::from(formations);
        if goal {
            t.goals += 1.0;
            t.goal_steps += steps as f64;
        }
    }
    t
}
