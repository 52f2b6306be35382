//! A new environment in a few lines, learned by Spiking TCS through the
//! experiment loop (`stcs::experiment::Repeat`), which prints its metrics.
//!
//! ```text
//! cargo run --release -p stcs --example custom_env
//! ```
//!
//! docs/CUSTOM_ENV.md explains each choice; `cargo test` runs this file's
//! test, so the example cannot rot.

use rand::Rng;
use stcs::env::{Environment, Outcome};
use stcs::experiment::{MetricsRow, Repeat, RepeatSpec};
use stcs::lcs::Params;
use stcs::net::{Activation, Spiking};
use stcs::tcs::Tcs;

/// A corridor on [0, 1]: move right or left by 0.1; reward 1 on reaching x >= 0.9.
#[derive(Clone, Debug, Default)]
struct Corridor {
    x: f64,
}

#[rustfmt::skip] // one line per method, to show the whole environment at once
impl Environment for Corridor {
    fn state_dim(&self) -> usize { 1 }
    fn n_actions(&self) -> usize { 2 } // 0 = right, 1 = left (two action bits name up to 4)
    fn bounds(&self) -> &[(f64, f64)] { &[(0.0, 1.0)] }
    fn state_names(&self) -> &[&'static str] { &["x"] }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        self.x = rng.gen_range(0.0..0.8);
        obs[0] = self.x;
    }
    fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R, obs: &mut [f64]) -> Outcome {
        self.x = (self.x + if action == 0 { 0.1 } else { -0.1 }).clamp(0.0, 1.0);
        obs[0] = self.x;
        let done = self.x >= 0.9; // the goal: a terminal state
        Outcome { reward: if done { 1.0 } else { 0.0 }, done, ..Outcome::default() }
    }
    fn decode(&self, a: Activation) -> Option<usize> {
        match (a.out1, a.out2) {
            (true, true) => Some(0),
            (false, false) => None, // advocates nothing: the classifier stays out of [M]
            _ => Some(1),
        }
    }
}

/// 600 trials of Spiking TCS on the corridor; the metrics rows, printed.
fn run() -> Vec<MetricsRow> {
    // eps0 is absolute: about 1 % of the largest reward (here 1).
    let params = Params {
        population: 300,
        t_drop: 20,
        eps0: 0.01,
        ..Params::default()
    };
    let engine: Tcs<Spiking, Corridor> = Tcs::new(params.check().unwrap(), Corridor::default(), 1);
    let mut repeat = Repeat::new(engine, RepeatSpec::new(600, 100, None));
    println!("trial  exploit_macro_steps  exploit_agent_steps  macroclassifiers");
    while !repeat.is_done() {
        if let Some(r) = repeat.run_trial(0.0).expect("a trial of the corridor") {
            let (t, m, a, n) = (
                r.trial,
                r.exploit_macro_steps,
                r.exploit_agent_steps,
                r.macroclassifiers,
            );
            println!("{t:>5}  {m:>19.2}  {a:>19.2}  {n:>16}");
        }
    }
    repeat.progress().rows.clone()
}

fn main() {
    run();
}

/// A random walk from U[0, 0.8) needs about 56 agent steps to the goal; the
/// shortest path about 5. Seeded, so the same numbers every run.
#[test]
fn the_corridor_is_learned() {
    let rows = run();
    assert_eq!(
        rows.iter().map(|r| r.trial).collect::<Vec<_>>(),
        [100, 200, 300, 400, 500, 600]
    );
    let last = rows[5];
    assert!(
        last.exploit_agent_steps < 10.0,
        "{} agent steps",
        last.exploit_agent_steps
    );
    assert!(last.exploit_macro_steps >= 1.0 && last.numerosity <= 300);
}
