//! Time one `activate` (one agent step: 5 network steps for spiking) of
//! each network kind at the paper's sizes.
//!
//! `cargo bench -p stcs --bench networks -- --warm-up-time 1 --measurement-time 3`

mod support;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use stcs::net::{InitSpec, Mlp, NetParams, Network, Spiking};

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

fn networks(c: &mut Criterion) {
    for (shape, n_in, init) in support::net_cases() {
        bench_kind::<Spiking>(c, &format!("spiking {shape}"), n_in, &init);
    }
    for (shape, n_in, init) in support::net_cases() {
        bench_kind::<Mlp>(c, &format!("mlp {shape}"), n_in, &init);
    }
}

criterion_group!(benches, networks);
criterion_main!(benches);
