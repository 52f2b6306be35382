//! On-CPU time of the benches' workloads: one `activate` of each network
//! shape, and one \[M\] formation at N = 1000 and N = 20000.
//!
//! ```text
//! cargo run --release -p stcs --example cpu_time [-- ROUNDS [WHAT [CODING]]]
//! ```
//!
//! `WHAT` is `all` (the default), `activate` (the networks only), `match`
//! (\[M\] only, e.g. to profile it with `perf record`), `match-N` (\[M\]
//! at population size `N` only, e.g. `match-1000`) or `match-N-H` (the same
//! with networks built with `H - 2` to `H + 2` hidden neurons, as evolved
//! populations have: `match-1000-12`). `CODING` is how \[M\]'s inputs
//! enter the networks: `neurons` (the default, the literal reading's input
//! neurons) or `currents` (the presets' coding).
//!
//! Criterion measures wall-clock time, which on a shared machine includes
//! time spent descheduled. This program times the same workloads (built by
//! `benches/support`) by the thread's own on-CPU time, read from
//! `/proc/thread-self/schedstat` (Linux), and prints the best of `ROUNDS`
//! rounds (default 9). Rounds are long because that counter advances in
//! steps of a few milliseconds on some machines. Contention for the core
//! itself (a busy hyperthread sibling) still shows.

#[path = "../benches/support/mod.rs"]
mod support;

use anyhow::{bail, Context, Result};
use stcs::net::{InputCoding, Mlp, NetParams, Network, Spiking};
use std::hint::black_box;

/// The calling thread's on-CPU time in nanoseconds.
fn cpu_ns() -> Result<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat")
        .context("cannot read /proc/thread-self/schedstat (this example needs Linux)")?;
    let first = text.split_whitespace().next().unwrap_or("");
    first
        .parse()
        .with_context(|| format!("unexpected schedstat contents `{text}`"))
}

/// Best of `rounds` rounds of `reps` calls of `f`, in ns per call.
fn best(rounds: usize, reps: usize, mut f: impl FnMut(usize)) -> Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = cpu_ns()?;
        for k in 0..reps {
            f(k);
        }
        best = best.min((cpu_ns()? - t0) as f64 / reps as f64);
    }
    Ok(best)
}

fn time_kind<N: Network>(kind: &str, rounds: usize) -> Result<()> {
    let params = NetParams::default();
    for (shape, n_in, init) in support::net_cases() {
        let (mut net, inputs) = support::net_and_inputs::<N>(n_in, &init);
        let ns = best(rounds, 2_000_000, |k| {
            black_box(net.activate(black_box(&inputs[k % support::INPUTS]), &params));
        })?;
        println!("activate  {kind:<8} {shape:<12} {ns:>10.1} ns");
    }
    Ok(())
}

fn main() -> Result<()> {
    let rounds = match std::env::args().nth(1) {
        None => 9,
        Some(a) => match a.parse::<usize>() {
            Ok(r) if r >= 1 => r,
            _ => bail!("ROUNDS `{a}` is out of range: expected an integer >= 1"),
        },
    };
    let what = std::env::args().nth(2).unwrap_or_else(|| "all".into());
    let coding = match std::env::args().nth(3).as_deref() {
        None | Some("neurons") => InputCoding::Neurons,
        Some("currents") => InputCoding::Currents,
        Some(c) => bail!("CODING `{c}` is not one of neurons, currents"),
    };
    let mut sizes = vec![(1000, 4000), (20000, 150)];
    let mut hidden = None;
    let (nets, matching) = match what.as_str() {
        "all" => (true, true),
        "activate" => (true, false),
        "match" => (false, true),
        _ => {
            let mut spec = what.strip_prefix("match-").unwrap_or("").split('-');
            let mut number = || spec.next().map(str::parse::<usize>);
            match (number(), number()) {
                (Some(Ok(n)), h) if n >= 1 => {
                    // About 4 M evaluations per round.
                    sizes = vec![(n, (4_000_000 / n).max(1))];
                    match h {
                        None => {}
                        Some(Ok(h)) if h >= 1 => hidden = Some(h),
                        _ => bail!("WHAT `{what}`: H must be an integer >= 1"),
                    }
                    (false, true)
                }
                _ => bail!(
                    "WHAT `{what}` is not one of all, activate, match, match-N, match-N-H (N, H >= 1)"
                ),
            }
        }
    };
    if nets {
        time_kind::<Spiking>("spiking", rounds)?;
        time_kind::<Mlp>("mlp", rounds)?;
    }
    if !matching {
        return Ok(());
    }
    let states = support::match_states();
    for (n, reps) in sizes {
        let mut tcs = match hidden {
            None => support::match_engine_with(n, coding, |i| 1 + i % 3),
            // Hidden layers of H - 2 to H + 2 neurons.
            Some(h) => {
                support::match_engine_with(n, coding, |i| (h + i % 5).saturating_sub(2).max(1))
            }
        };
        let ns = best(rounds, reps, |k| {
            black_box(tcs.match_count(black_box(&states[k % support::INPUTS])));
        })?;
        let mean = tcs.population().summary().hidden_neurons;
        println!(
            "[M]       spiking  N = {n:<8} {:>10.1} us ({:.1} M evaluations/s, mean hidden {mean:.1}, {coding:?})",
            ns / 1000.0,
            n as f64 / ns * 1000.0
        );
    }
    Ok(())
}
