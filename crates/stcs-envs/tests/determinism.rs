//! Same config + seed gives bit-identical engines, whether [M] is evaluated
//! serially or in parallel (rayon), for both network kinds.

use stcs::env::Environment;
use stcs::lcs::Params;
use stcs::net::{Mlp, Network, Spiking};
use stcs::tcs::{Tcs, TrialMode, TrialReport};
use stcs_envs::grid_world::{GridWorld, GridWorldConfig};
use stcs_envs::mountain_car::{MountainCar, MountainCarConfig};

/// Run `trials` alternating explore/exploit trials; return the reports and
/// the engine's serialized state (population, generator, clock).
fn run<N: Network, E: Environment>(
    env: E,
    parallel: bool,
    seed: u64,
    trials: usize,
) -> (Vec<TrialReport>, String) {
    let params = Params {
        population: 300,
        parallel_matching: parallel,
        ..Params::default()
    }
    .check()
    .expect("valid parameters");
    let mut tcs: Tcs<N, E> = Tcs::new(params, env, seed);
    let reports = (0..trials)
        .map(|k| {
            let mode = if k % 2 == 0 {
                TrialMode::Explore
            } else {
                TrialMode::Exploit
            };
            tcs.trial(mode, true).expect("trial runs")
        })
        .collect();
    let state = serde_json::to_string(&tcs.state()).expect("state serializes");
    (reports, state)
}

fn grid() -> GridWorld {
    GridWorld::new(GridWorldConfig::default()).expect("default grid")
}

fn car() -> MountainCar {
    MountainCar::new(MountainCarConfig::default()).expect("default mountain car")
}

#[test]
fn same_seed_same_engine_spiking() {
    let a = run::<Spiking, _>(grid(), false, 11, 60);
    let b = run::<Spiking, _>(grid(), false, 11, 60);
    assert_eq!(a, b);
    let c = run::<Spiking, _>(grid(), false, 12, 60);
    assert_ne!(a.1, c.1, "another seed gives another population");
}

#[test]
fn parallel_matching_equals_serial() {
    let serial = run::<Spiking, _>(car(), false, 3, 40);
    let parallel = run::<Spiking, _>(car(), true, 3, 40);
    assert_eq!(serial, parallel);
    let serial = run::<Mlp, _>(grid(), false, 4, 60);
    let parallel = run::<Mlp, _>(grid(), true, 4, 60);
    assert_eq!(serial, parallel);
}
