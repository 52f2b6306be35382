//! Time one `activate` (one agent step: 5 network steps for spiking) of
//! each network kind at the paper's sizes: the same network again and
//! again (its weights and state hot in cache), and, closer to a run, the
//! next of 1000 networks each time (`... 1000 in turn`).
//!
//! `cargo bench -p stcs --bench networks -- --warm-up-time 1 --measurement-time 3`

mod support;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use stcs::net::{InitSpec, Mlp, NetParams, Network, Spiking};
use stcs::rng::rng_from_seed;

/// Networks the `in turn` benches cycle through.
const IN_TURN: usize = 1000;

fn bench_kind<N: Network>(c: &mut Criterion, name: &str, n_in: usize, init: &InitSpec) {
    let params = NetParams::default();
    let (mut net, inputs) = support::net_and_inputs::<N>(n_in, init);
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % support::INPUTS;
            black_box(net.activate(black_box(&inputs[k]), &params))
        })
    });
}

/// One `activate` of the next of [`IN_TURN`] networks each time.
fn bench_in_turn<N: Network>(c: &mut Criterion, name: &str, n_in: usize, init: &InitSpec) {
    let params = NetParams::default();
    let (_, inputs) = support::net_and_inputs::<N>(n_in, init);
    let mut rng = rng_from_seed(0x1_5eed);
    let mut nets: Vec<N> = (0..IN_TURN)
        .map(|_| N::random(n_in, init, &params, &mut rng))
        .collect();
    let (mut k, mut n) = (0, 0);
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % support::INPUTS;
            n = (n + 1) % IN_TURN;
            black_box(nets[n].activate(black_box(&inputs[k]), &params))
        })
    });
}

fn networks(c: &mut Criterion) {
    for (shape, n_in, init) in support::net_cases() {
        bench_kind::<Spiking>(c, &format!("spiking {shape}"), n_in, &init);
    }
    let (shape, n_in, init) = &support::net_cases()[1];
    bench_in_turn::<Spiking>(
        c,
        &format!("spiking {shape}, {IN_TURN} in turn"),
        *n_in,
        init,
    );
    for (shape, n_in, init) in support::net_cases() {
        bench_kind::<Mlp>(c, &format!("mlp {shape}"), n_in, &init);
    }
}

criterion_group!(benches, networks);
criterion_main!(benches);
