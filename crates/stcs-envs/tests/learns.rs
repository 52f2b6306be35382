//! "It learns": STCS and MLP TCS, with a fixed seed and the default
//! parameters (docs/LEARNING.md), at reduced N and trial counts. Each test
//! compares the mean exploit macro steps of the first and the last 10% of
//! the trials, and the last 10% with the environment's optimum.
//!
//! Run in release (`cargo test --workspace --release`): in debug mode they
//! are very slow.

use stcs::env::Environment;
use stcs::lcs::Params;
use stcs::net::{Mlp, Network, Spiking};
use stcs::tcs::{Tcs, TrialMode};
use stcs_envs::grid_world::{GridWorld, GridWorldConfig};
use stcs_envs::mountain_car::{MountainCar, MountainCarConfig};

/// Mean exploit macro steps over the first and last 10% of `trials`
/// (explore and exploit alternate, explore first), and the optimum.
fn first_last<N: Network, E: Environment>(
    env: E,
    population: usize,
    trials: usize,
    seed: u64,
) -> (f64, f64, f64) {
    let p = Params {
        population,
        t_drop: 20,
        ..Params::default()
    }
    .check()
    .unwrap();
    let optimum = env.optimum(p.t_drop).expect("optimum").macro_steps;
    let mut tcs: Tcs<N, E> = Tcs::new(p, env, seed);
    let window = trials / 10;
    let (mut first, mut last, mut n_first, mut n_last) = (0.0, 0.0, 0.0, 0.0);
    for t in 0..trials {
        let mode = if t % 2 == 0 {
            TrialMode::Explore
        } else {
            TrialMode::Exploit
        };
        let r = tcs.trial(mode, false).unwrap();
        if mode == TrialMode::Exploit {
            if t < window {
                first += r.macro_steps as f64;
                n_first += 1.0;
            } else if t >= trials - window {
                last += r.macro_steps as f64;
                n_last += 1.0;
            }
        }
    }
    (first / n_first, last / n_last, optimum)
}

fn grid() -> GridWorld {
    GridWorld::new(GridWorldConfig {
        step: 0.05,
        ..Default::default()
    })
    .unwrap()
}

/// Spiking TCS on the 0.05 grid, N = 2000, 2000 trials (the paper: N =
/// 20000, 20000 trials). Seeds tried (first 10% -> last 10%, optimum 1.41):
/// 1: 33.7 -> 8.2 (a few exploit timeouts of 200 macro steps in the last
/// window), 2: 39.6 -> 2.6, 3: 22.7 -> 1.7. About 15 s in release.
#[test]
fn spiking_tcs_learns_the_grid() {
    let (first, last, opt) = first_last::<Spiking, _>(grid(), 2000, 2000, 1);
    eprintln!("spiking grid: first {first:.2} last {last:.2} optimum {opt:.2}");
    assert!(last < 0.5 * first, "first {first} last {last}");
    assert!(last < 10.0 * opt, "last {last} optimum {opt}");
}

/// MLP TCS on the 0.05 grid, N = 2000, 2000 trials. Seeds tried (optimum
/// 1.41): 1: 53.4 -> 2.9, 2: 45.6 -> 3.2, 3: 29.6 -> 6.5. About 6 s in
/// release.
#[test]
fn mlp_tcs_learns_the_grid() {
    let (first, last, opt) = first_last::<Mlp, _>(grid(), 2000, 2000, 1);
    eprintln!("mlp grid: first {first:.2} last {last:.2} optimum {opt:.2}");
    assert!(last < 0.5 * first, "first {first} last {last}");
    assert!(last < 10.0 * opt, "last {last} optimum {opt}");
}

/// Spiking TCS on mountain car, N = 1000 (the paper's), 1000 trials (the
/// paper: 5000). Mountain car learns much less well than the grid here
/// (docs/LEARNING.md), hence the loose bounds: seeds tried (first 100
/// trials -> last 100, optimum 2.98): 1: 54.5 -> 16.6, 2: 73.8 -> 36.6,
/// 3: 55.9 -> 22.9. About 15 s in release.
#[test]
fn spiking_tcs_learns_mountain_car() {
    let env = MountainCar::new(MountainCarConfig::default()).unwrap();
    let (first, last, opt) = first_last::<Spiking, _>(env, 1000, 1000, 1);
    eprintln!("spiking mountain car: first {first:.2} last {last:.2} optimum {opt:.2}");
    assert!(last < 0.75 * first, "first {first} last {last}");
    assert!(last < 15.0 * opt, "last {last} optimum {opt}");
}
