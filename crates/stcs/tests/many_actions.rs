//! More than four actions: networks with `engine.net.action_bits = 3`
//! (eight codes) learn a task with six actions, decoded by
//! `env::decode_binary`, better than a uniform random policy, on fixed
//! seeds.

use rand::Rng;
use stcs::env::{decode_binary, Environment, Outcome};
use stcs::lcs::Params;
use stcs::net::{Activation, InputCoding, Mlp, Network, Spiking};
use stcs::tcs::{Tcs, TrialMode};

/// Six actions; the state is one of six dial positions (`x` in the middle
/// of bin `target` of `[0, 6]`), and only action `target` opens the lock:
/// reward 100, terminal. Any other action turns the dial to a new random
/// position. A uniform random policy needs 6 agent steps on average.
#[derive(Clone, Debug, Default)]
struct Dial {
    target: usize,
}

const ACTIONS: usize = 6;

impl Environment for Dial {
    fn state_dim(&self) -> usize {
        1
    }
    fn n_actions(&self) -> usize {
        ACTIONS
    }
    fn bounds(&self) -> &[(f64, f64)] {
        &[(0.0, ACTIONS as f64)]
    }
    fn state_names(&self) -> &[&'static str] {
        &["dial"]
    }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        self.target = rng.gen_range(0..ACTIONS);
        obs[0] = self.target as f64 + 0.5;
    }
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R, obs: &mut [f64]) -> Outcome {
        if action == self.target {
            obs[0] = self.target as f64 + 0.5;
            return Outcome {
                reward: 100.0,
                done: true,
                ..Outcome::default()
            };
        }
        self.target = rng.gen_range(0..ACTIONS);
        obs[0] = self.target as f64 + 0.5;
        Outcome::default()
    }
    fn decode(&self, a: Activation) -> Option<usize> {
        decode_binary(a, 3, ACTIONS)
    }
}

fn params() -> Params {
    let mut p = Params {
        population: 400,
        eps0: 1.0,
        t_drop: 1,
        max_macro_steps: 30,
        ..Params::default()
    };
    p.net.action_bits = 3;
    p
}

/// Mean agent steps of the exploit trials among the last `last` of
/// `trials` explore / exploit pairs.
fn learned_steps<N: Network>(p: Params, seed: u64, trials: usize, last: usize) -> f64 {
    let mut tcs: Tcs<N, Dial> = Tcs::new(p.check().unwrap(), Dial::default(), seed);
    tcs.check_outputs().unwrap();
    let mut steps = Vec::new();
    for _ in 0..trials {
        tcs.trial(TrialMode::Explore, false).unwrap();
        let r = tcs.trial(TrialMode::Exploit, false).unwrap();
        steps.push(r.agent_steps as f64);
    }
    for c in tcs.population().classifiers() {
        assert_eq!(c.net.action_bits(), 3);
    }
    let tail = &steps[steps.len() - last..];
    tail.iter().sum::<f64>() / tail.len() as f64
}

/// Mean agent steps of a uniform random policy over `trials` trials, with
/// the same limit of 30 steps (`max_macro_steps` with `t_drop = 1`).
fn random_steps(trials: usize) -> f64 {
    let mut rng = stcs::rng::rng_from_seed(99);
    let mut env = Dial::default();
    let mut obs = [0.0];
    let mut total = 0;
    for _ in 0..trials {
        env.reset(&mut rng, &mut obs);
        for n in 1..=30 {
            let a = rng.gen_range(0..ACTIONS);
            if env.step(a, &mut rng, &mut obs).done || n == 30 {
                total += n;
                break;
            }
        }
    }
    total as f64 / trials as f64
}

#[test]
fn mlp_learns_six_actions() {
    let random = random_steps(10_000);
    assert!((5.5..6.5).contains(&random), "{random}");
    for seed in [1, 2] {
        let steps = learned_steps::<Mlp>(params(), seed, 1500, 300);
        assert!(
            steps < random / 2.0,
            "seed {seed}: {steps} agent steps (random: {random})"
        );
    }
}

/// Spiking networks with input currents: from rest, input neurons tell only
/// four input levels apart (`InputCoding::Neurons`), too few for six
/// positions.
#[test]
fn spiking_learns_six_actions() {
    let random = random_steps(10_000);
    let mut p = params();
    p.net.input_coding = InputCoding::Currents;
    for seed in [1, 2] {
        let steps = learned_steps::<Spiking>(p.clone(), seed, 1500, 300);
        assert!(
            steps < random / 2.0,
            "seed {seed}: {steps} agent steps (random: {random})"
        );
    }
}

/// Two action bits name four actions: a config with too few bits for the
/// six is refused, naming the key and the bits needed.
#[test]
fn too_few_bits_are_refused() {
    let mut p = params();
    p.net.action_bits = 2;
    let tcs: Tcs<Mlp, Dial> = Tcs::new(p.check().unwrap(), Dial::default(), 1);
    let e = tcs.check_outputs().unwrap_err();
    assert!(
        e.starts_with("engine.net.action_bits = 2 names at most 4 actions, but the environment has 6: set engine.net.action_bits to at least 3"),
        "{e}"
    );
}
