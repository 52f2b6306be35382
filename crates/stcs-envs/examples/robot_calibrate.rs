//! Calibrate the robot task's box size: run the scripted controller from
//! fixed-seed random starts for several box sizes and print the average agent
//! and macro steps (t_drop = 300). The paper's figure is ≈640 agent steps.
//!
//! `cargo run --release -p stcs-envs --example robot_calibrate [starts [half ...]]`
//!
//! Without half sizes it scans 0 to 0.65 in steps of 0.05 plus the default.

use stcs_envs::robot::{Robot, RobotConfig, DEFAULT_BOX_HALF_SIZE};

fn main() {
    let starts: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5000);
    let t_drop = 300;
    println!("scripted controller, {starts} starts per size, t_drop = {t_drop}");
    println!("half  side  agent_steps  (se)   macro_steps  bumps  failed");
    let mut halves: Vec<f64> = std::env::args()
        .skip(2)
        .filter_map(|s| s.parse().ok())
        .collect();
    if halves.is_empty() {
        halves = (0..=13).map(|i| 0.05 * i as f64).collect();
    }
    if !halves
        .iter()
        .any(|h| (h - DEFAULT_BOX_HALF_SIZE).abs() < 1e-9)
    {
        halves.push(DEFAULT_BOX_HALF_SIZE);
    }
    for half in halves {
        let config = RobotConfig {
            box_half_size: half,
            ..RobotConfig::default()
        };
        let robot = match Robot::new(config) {
            Ok(r) => r,
            Err(e) => {
                println!("{half:.3}  skipped: {e}");
                continue;
            }
        };
        let e = robot.scripted_estimate(starts, 0x0b07_0640, t_drop);
        println!(
            "{half:.3} {:.3}  {:9.1}  ({:4.1})  {:9.3}  {:5}  {:6}",
            2.0 * half,
            e.agent_steps,
            e.agent_steps_se,
            e.macro_steps,
            e.bumps,
            e.failed
        );
    }
    let robot = Robot::default();
    let t = std::time::Instant::now();
    let opt = stcs::env::Environment::optimum(&robot, t_drop).expect("the robot has an optimum");
    println!(
        "default (half {DEFAULT_BOX_HALF_SIZE}): optimum() in {:.2?}: {}",
        t.elapsed(),
        opt.method
    );
}
