//! \[M\] formation over a population of spiking classifiers, one thread.
//!
//! `cargo bench -p stcs --bench match_set`
//!
//! Networks are as the GA leaves them on a 2-input task: built with 1 to 3
//! hidden neurons and mutated a few times. The environment is a stand-in
//! with the grid world's decoding (four actions from the two action bits).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::Rng;
use stcs::env::{Environment, Outcome, StateError};
use stcs::lcs::{Classifier, Params, Population};
use stcs::net::{Activation, InitSpec, NetParams, Network, Spiking};
use stcs::rng::rng_from_seed;
use stcs::tcs::{Tcs, TcsState};

#[derive(Clone, Debug)]
struct Square;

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
    fn max_reward(&self) -> f64 {
        1000.0
    }
}

fn engine(n: usize) -> Tcs<Spiking, Square> {
    let mut rng = rng_from_seed(2024);
    let np = NetParams::default();
    let mut pop = Population::new();
    for i in 0..n {
        let init = InitSpec {
            hidden: 1 + i % 3,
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

fn match_set(c: &mut Criterion) {
    let mut group = c.benchmark_group("match_set");
    let mut rng = rng_from_seed(7);
    let states: Vec<[f64; 2]> = (0..64).map(|_| [rng.gen(), rng.gen()]).collect();
    for n in [1000usize, 20000] {
        let mut tcs = engine(n);
        let hidden = tcs.population().summary().hidden_neurons;
        group.throughput(Throughput::Elements(tcs.population().len() as u64));
        let name = format!("spiking_2in_N{n}_mean_hidden_{hidden:.2}");
        let mut k = 0;
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                k = (k + 1) % states.len();
                black_box(tcs.match_count(black_box(&states[k])))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, match_set);
criterion_main!(benches);
