//! Print the optimal step counts of the paper's mountain car and grid-world
//! tasks, next to the paper's figures.
//!
//! `cargo run --release -p stcs-envs --example optimal`
//!
//! With `-- --check`, also re-solve mountain car on 401x401 and 801x801 grids
//! (about four times slower) to show how far the default figures are from
//! convergence.

use stcs::env::{Environment, Optimum};
use stcs_envs::mountain_car::{estimate_optimum, SolverParams};
use stcs_envs::{GridWorld, GridWorldConfig, MountainCar, MountainCarConfig};

fn show(name: &str, t_drop: usize, o: &Optimum, paper: &str) {
    println!("## {name} (t_drop {t_drop})");
    println!("average optimal agent steps: {:.4}", o.agent_steps);
    println!("average optimal macro steps: {:.4}", o.macro_steps);
    if let (Some(a), Some(m)) = (o.static_agent_steps, o.static_macro_steps) {
        println!("static start: {a} agent steps, {m} macro steps");
    }
    println!("paper: {paper}");
    println!("method: {}", o.method);
    println!();
}

fn main() {
    let car = MountainCar::new(MountainCarConfig::default()).expect("default config is valid");
    let est = estimate_optimum(car.config(), &SolverParams::default());
    show(
        "mountain car",
        20,
        &est.optimum(20),
        "average optimal 1.6 macro steps",
    );
    // The distribution behind the mean, to explain the gap to the paper.
    let steps: Vec<usize> = est.best_steps().flatten().collect();
    let n = steps.len() as f64;
    let frac = |t: usize| steps.iter().filter(|&&s| s <= t).count() as f64 / n;
    let max = steps.iter().max().copied().unwrap_or(0);
    println!(
        "mountain car agent steps: P(T<=20) = {:.3}, P(T<=40) = {:.3}, P(T<=60) = {:.3}, \
         P(T<=100) = {:.3}, max {max}",
        frac(20),
        frac(40),
        frac(60),
        frac(100)
    );
    for t_drop in [20, 40, 45, 50, 60, 100, 200] {
        println!(
            "mountain car macro steps with t_drop {t_drop}: {:.4}",
            est.macro_steps(t_drop).0
        );
    }
    println!();

    if std::env::args().any(|a| a == "--check") {
        let params = SolverParams {
            coarse: 401,
            fine: 801,
            ..SolverParams::default()
        };
        let o = estimate_optimum(car.config(), &params).optimum(20);
        show(
            "mountain car, accuracy check",
            20,
            &o,
            "average optimal 1.6 macro steps",
        );
    }

    let coarse = GridWorld::new(GridWorldConfig::default()).expect("default config is valid");
    let o = coarse.optimum(20).expect("grid world has an optimum");
    show(
        "grid world, step 0.05",
        20,
        &o,
        "18.4 state transitions per trial, average optimal 1.5 macro steps",
    );

    let fine = GridWorld::new(GridWorldConfig::fine()).expect("fine config is valid");
    let o = fine.optimum(200).expect("grid world has an optimum");
    show(
        "grid world, step 0.005",
        200,
        &o,
        "181.4 state transitions per trial, average optimal 1.5 macro steps",
    );
}
