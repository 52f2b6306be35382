//! \[M\] formation over a population of spiking classifiers, one thread.
//!
//! `cargo bench -p stcs --bench match_set -- --warm-up-time 1 --measurement-time 4`
//!
//! Networks are as the GA leaves them on a 2-input task (see
//! `support::match_engine`).

mod support;

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn match_set(c: &mut Criterion) {
    let mut group = c.benchmark_group("match_set");
    let states = support::match_states();
    for n in [1000usize, 20000] {
        let mut tcs = support::match_engine(n);
        let hidden = tcs.population().summary().hidden_neurons;
        group.throughput(Throughput::Elements(tcs.population().len() as u64));
        let name = format!("spiking_2in_N{n}_mean_hidden_{hidden:.2}");
        let mut k = 0;
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                k = (k + 1) % support::INPUTS;
                black_box(tcs.match_count(black_box(&states[k])))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, match_set);
criterion_main!(benches);
