//! Time one `activate` (one agent step: 5 network steps for spiking) of
//! each network kind at the paper's sizes.
//!
//! `cargo bench -p stcs --bench networks -- --warm-up-time 1 --measurement-time 3`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::Rng;
use stcs::net::{InitSpec, Mlp, NetParams, Network, Spiking};
use stcs::rng::rng_from_seed;

/// Pre-generated inputs the timed loop cycles through.
const INPUTS: usize = 64;

fn bench_kind<N: Network>(c: &mut Criterion, name: &str, n_in: usize, init: InitSpec) {
    let params = NetParams::default();
    let mut rng = rng_from_seed(0x5eed);
    let mut net = N::random(n_in, &init, &params, &mut rng);
    let inputs: Vec<Vec<f64>> = (0..INPUTS)
        .map(|_| (0..n_in).map(|_| rng.gen::<f64>()).collect())
        .collect();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % INPUTS;
            black_box(net.activate(black_box(&inputs[k]), &params))
        })
    });
}

fn networks(c: &mut Criterion) {
    let full = |hidden| InitSpec {
        hidden,
        connection_prob: 1.0,
    };
    let robot = InitSpec {
        hidden: 6,
        connection_prob: 0.5,
    };
    bench_kind::<Spiking>(c, "spiking 2in 1h full", 2, full(1));
    bench_kind::<Spiking>(c, "spiking 2in 3h full", 2, full(3));
    bench_kind::<Spiking>(c, "spiking 6in 6h 50%", 6, robot);
    bench_kind::<Mlp>(c, "mlp 2in 1h full", 2, full(1));
    bench_kind::<Mlp>(c, "mlp 2in 3h full", 2, full(3));
    bench_kind::<Mlp>(c, "mlp 6in 6h 50%", 6, robot);
}

criterion_group!(benches, networks);
criterion_main!(benches);
