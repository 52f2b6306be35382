//! What the benches and the `cpu_time` example share: the networks and
//! the population they time, built the same way from fixed seeds.
//!
//! Included by `benches/*.rs` as `mod support;` and by
//! `examples/cpu_time.rs` through `#[path]`.

#![allow(dead_code)]

use rand::Rng;
use stcs::env::{Environment, Outcome, StateError};
use stcs::lcs::{Classifier, Params, Population};
use stcs::net::{Activation, InitSpec, InputCoding, NetParams, Network, Spiking};
use stcs::rng::rng_from_seed;
use stcs::tcs::{Tcs, TcsState};

/// Pre-generated inputs or states a timed loop cycles through.
pub const INPUTS: usize = 64;

/// The timed network shapes: name, inputs, initial network.
pub fn net_cases() -> [(&'static str, usize, InitSpec); 3] {
    let full = |hidden| InitSpec {
        hidden,
        connection_prob: 1.0,
    };
    let robot = InitSpec {
        hidden: 6,
        connection_prob: 0.5,
    };
    [
        ("2in 1h full", 2, full(1)),
        ("2in 3h full", 2, full(3)),
        ("6in 6h 50%", 6, robot),
    ]
}

/// A random network of the given shape and [`INPUTS`] random inputs for it.
pub fn net_and_inputs<N: Network>(n_in: usize, init: &InitSpec) -> (N, Vec<Vec<f64>>) {
    let params = NetParams::default();
    let mut rng = rng_from_seed(0x5eed);
    let net = N::random(n_in, init, &params, &mut rng);
    let inputs = (0..INPUTS)
        .map(|_| (0..n_in).map(|_| rng.gen::<f64>()).collect())
        .collect();
    (net, inputs)
}

/// [`INPUTS`] random states of the unit square.
pub fn match_states() -> Vec<[f64; 2]> {
    let mut rng = rng_from_seed(7);
    (0..INPUTS).map(|_| [rng.gen(), rng.gen()]).collect()
}

/// A stand-in task with the grid world's decoding: four actions from the
/// two action bits, states uniform in the unit square.
#[derive(Clone, Debug)]
pub struct Square;

const BOUNDS: [(f64, f64); 2] = [(0.0, 1.0), (0.0, 1.0)];

impl Environment for Square {
    fn state_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        4
    }
    fn bounds(&self) -> &[(f64, f64)] {
        &BOUNDS
    }
    fn state_names(&self) -> &[&'static str] {
        &["x", "y"]
    }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        obs[0] = rng.gen();
        obs[1] = rng.gen();
    }
    fn step<R: Rng + ?Sized>(&mut self, _: usize, rng: &mut R, obs: &mut [f64]) -> Outcome {
        self.reset(rng, obs);
        Outcome::default()
    }
    fn decode(&self, a: Activation) -> Option<usize> {
        Some(usize::from(a.out1) * 2 + usize::from(a.out2))
    }
    fn true_state(&self) -> Vec<f64> {
        Vec::new()
    }
    fn true_state_names(&self) -> &[&'static str] {
        &[]
    }
    fn set_true_state(&mut self, _: &[f64], _: &mut [f64]) -> Result<(), StateError> {
        Ok(())
    }
}

/// An engine whose population is `n` spiking classifiers for 2 inputs as
/// the GA leaves them: built with 1 to 3 hidden neurons (cycling), then
/// mutated three times each.
pub fn match_engine(n: usize) -> Tcs<Spiking, Square> {
    match_engine_with(n, InputCoding::Neurons, |i| 1 + i % 3)
}

/// As [`match_engine`], with inputs entering as `coding` says (the
/// literal reading's input neurons, or the presets' currents) and
/// classifier `i` built with `hidden(i)` hidden neurons (evolved
/// populations of the paper's tasks reach means of about 12 on mountain
/// car).
pub fn match_engine_with(
    n: usize,
    coding: InputCoding,
    hidden: impl Fn(usize) -> usize,
) -> Tcs<Spiking, Square> {
    let mut rng = rng_from_seed(2024);
    let np = NetParams {
        input_coding: coding,
        ..NetParams::default()
    };
    let mut pop = Population::new();
    for i in 0..n {
        let init = InitSpec {
            hidden: hidden(i),
            connection_prob: 1.0,
        };
        let mut net = Spiking::random(2, &init, &np, &mut rng);
        for _ in 0..3 {
            net.mutate(&np, &mut rng);
        }
        pop.insert(Classifier::new(net, 2, 0.0, 0.01, 0.0, 1.0));
    }
    let params = Params {
        population: n,
        net: np,
        ..Params::default()
    }
    .check()
    .expect("valid params");
    let state = TcsState {
        population: pop,
        rng: rng_from_seed(1),
        time: 0.0,
    };
    Tcs::from_state(params, Square, state)
}
