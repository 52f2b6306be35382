//! Invariants over random rollouts, the grid world's exact optimum against a
//! brute-force search, the trace helper, and thread-safety of the types.

use proptest::prelude::*;
use rand::Rng;
use stcs::env::{scale_into, Environment};
use stcs::rng::rng_from_seed;
use stcs_envs::grid_world::EXACT_TOL;
use stcs_envs::{
    macro_steps_for, trace, GridWorld, GridWorldConfig, MountainCar, MountainCarConfig, TraceError,
};
use std::collections::HashSet;

/// Roll random actions and check every raw observation is inside the bounds
/// (so scaling never clips), the scaled inputs are in [0, 1], and the true
/// state stays inside the bounds too.
fn check_rollouts<E: Environment>(mut env: E, seed: u64) {
    let mut rng = rng_from_seed(seed);
    let dim = env.state_dim();
    let mut obs = vec![0.0; dim];
    let mut scaled = vec![0.0; dim];
    for _ in 0..5 {
        env.reset(&mut rng, &mut obs);
        for _ in 0..200 {
            scale_into(&obs, env.bounds(), &mut scaled);
            for ((o, s), (&(lo, hi), t)) in obs
                .iter()
                .zip(&scaled)
                .zip(env.bounds().iter().zip(env.true_state()))
            {
                assert!(*o >= lo && *o <= hi, "observation {o} outside [{lo}, {hi}]");
                assert!(t >= lo && t <= hi, "true state {t} outside [{lo}, {hi}]");
                assert!((0.0..=1.0).contains(s));
            }
            let a = rng.gen_range(0..env.n_actions());
            let out = env.step(a, &mut rng, &mut obs);
            assert!(out.reward == 0.0 || out.done);
            assert!(!out.forced_drop);
            if out.done {
                break;
            }
        }
    }
}

proptest! {
    #[test]
    fn mountain_car_inputs_stay_in_range(seed: u64) {
        check_rollouts(MountainCar::new(MountainCarConfig::default()).unwrap(), seed);
    }

    #[test]
    fn grid_world_inputs_stay_in_range(seed: u64, fine: bool, noise in 0.0f64..=0.5) {
        let base = if fine { GridWorldConfig::fine() } else { GridWorldConfig::default() };
        check_rollouts(GridWorld::new(GridWorldConfig { noise, ..base }).unwrap(), seed);
    }

    /// Same seed, same trajectory, bit for bit.
    #[test]
    fn rollouts_are_reproducible(seed: u64) {
        let run = || {
            let mut w = GridWorld::new(GridWorldConfig::default()).unwrap();
            let mut rng = rng_from_seed(seed);
            let mut obs = [0.0; 2];
            w.reset(&mut rng, &mut obs);
            let mut seen = vec![obs];
            for i in 0..50 {
                w.step(i % 4, &mut rng, &mut obs);
                seen.push(obs);
            }
            seen
        };
        prop_assert_eq!(run(), run());
    }
}

/// Breadth-first search over the grid world's own step function (noise off),
/// carrying the world itself so the arithmetic is exactly the environment's.
fn bfs_min_steps(config: &GridWorldConfig, x: f64, y: f64) -> u64 {
    let mut w = GridWorld::new(GridWorldConfig {
        noise: 0.0,
        ..config.clone()
    })
    .unwrap();
    let mut obs = [0.0; 2];
    w.set_true_state(&[x, y], &mut obs).unwrap();
    if x + y > config.goal + EXACT_TOL {
        return 0;
    }
    let key = |w: &GridWorld| {
        let [x, y] = w.position();
        (x.to_bits(), y.to_bits())
    };
    let mut seen = HashSet::from([key(&w)]);
    let mut frontier = vec![w];
    let mut rng = rng_from_seed(0);
    for depth in 1.. {
        let mut next = Vec::new();
        for w in &frontier {
            for a in 0..4 {
                let mut w2 = w.clone();
                if w2.step(a, &mut rng, &mut obs).done {
                    return depth;
                }
                if seen.insert(key(&w2)) {
                    next.push(w2);
                }
            }
        }
        assert!(!next.is_empty(), "the goal is always reachable");
        frontier = next;
    }
    unreachable!()
}

#[test]
fn grid_min_steps_matches_brute_force() {
    let configs = [
        GridWorldConfig::default(),
        GridWorldConfig {
            step: 0.3,
            ..Default::default()
        },
        GridWorldConfig {
            step: 0.45,
            ..Default::default()
        },
        GridWorldConfig {
            step: 0.5,
            ..Default::default()
        },
        GridWorldConfig {
            step: 0.17,
            goal: 1.5,
            ..Default::default()
        },
    ];
    let special = [
        (0.5, 0.0),
        (0.25, 0.25),
        (0.0, 0.0),
        (1.0, 0.0),
        (0.99, 0.5),
        (0.5, 0.999),
        (0.97, 0.92),
        (0.93, 0.93),
        (0.9, 0.9),
        (0.95, 0.95),
        (0.3, 0.3),
    ];
    let mut rng = rng_from_seed(77);
    let mut walls_cost = 0;
    for config in &configs {
        let mut starts: Vec<(f64, f64)> = special.to_vec();
        starts.extend((0..60).map(|_| (rng.gen::<f64>(), rng.gen::<f64>())));
        for (x, y) in starts {
            let bfs = bfs_min_steps(config, x, y);
            let formula = config.min_steps(x, y);
            assert_eq!(formula, bfs, "({x}, {y}) with step {}", config.step);
            if x + y <= config.goal {
                let closed = ((config.goal - x - y) / config.step).floor() as u64 + 1;
                walls_cost += (closed < bfs) as usize;
            }
        }
    }
    // The coarse-step configs include starts where the walls cost a step, so
    // the general minimiser (not the closed form) was exercised.
    assert!(walls_cost > 0);
}

#[test]
fn grid_expected_optimum_agrees_with_monte_carlo() {
    for (config, t_drop) in [
        (GridWorldConfig::default(), 20),
        (GridWorldConfig::fine(), 200),
    ] {
        let (exact_t, exact_m, method) = config.expected_optimum(t_drop);
        assert!(method.starts_with("exact"));
        let mut rng = rng_from_seed(3);
        let n = 40_000;
        let (mut st, mut sm) = (0.0, 0.0);
        let mut k = 0;
        while k < n {
            let (x, y) = (rng.gen::<f64>(), rng.gen::<f64>());
            if x + y > 1.9 {
                continue;
            }
            let t = config.min_steps(x, y) as usize;
            st += t as f64;
            sm += macro_steps_for(t, t_drop) as f64;
            k += 1;
        }
        // sd of T is about 0.4 / step; 5 standard errors.
        let se = 0.42 / config.step / (n as f64).sqrt();
        assert!(
            (st / n as f64 - exact_t).abs() < 5.0 * se,
            "{} vs {exact_t}",
            st / n as f64
        );
        assert!((sm / n as f64 - exact_m).abs() < 0.015);
    }
    let (t, m, _) = GridWorldConfig::default().expected_optimum(20);
    assert!((t - 18.5942).abs() < 1e-4 && (m - 1.4070).abs() < 1e-4);
    let (t, m, _) = GridWorldConfig::fine().expected_optimum(200);
    assert!((t - 181.4381).abs() < 1e-4 && (m - 1.4070).abs() < 1e-4);
    // Outside the closed-form regime a Monte Carlo with a standard error is used.
    let (_, _, method) = GridWorldConfig {
        step: 0.3,
        ..Default::default()
    }
    .expected_optimum(2);
    assert!(method.contains("standard error"));
}

#[test]
fn grid_optimum_fills_the_static_start() {
    let o = GridWorld::new(GridWorldConfig::default())
        .unwrap()
        .optimum(20)
        .unwrap();
    assert_eq!(o.static_agent_steps, Some(29.0));
    assert_eq!(o.static_macro_steps, Some(2.0));
    let o = GridWorld::new(GridWorldConfig::fine())
        .unwrap()
        .optimum(200)
        .unwrap();
    assert_eq!(o.static_agent_steps, Some(281.0));
    assert_eq!(o.static_macro_steps, Some(2.0));
    assert!(GridWorld::new(GridWorldConfig::default())
        .unwrap()
        .optimum(0)
        .is_none());
}

#[test]
fn trace_rows_and_errors() {
    let mut w = GridWorld::new(GridWorldConfig::default()).unwrap();
    let mut rng = rng_from_seed(1);
    // From (0.95, 0.9): one North reaches x + y = 1.9 exactly (not the goal),
    // the second is the goal; the remaining actions are not taken.
    let rows = trace(&mut w, &[0.95, 0.9], &[0, 0, 0, 0], &mut rng).unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0].step, 0);
    assert_eq!(rows[0].action, None);
    assert_eq!(rows[0].state, vec![0.95, 0.9]);
    assert!(!rows[1].done);
    assert!(rows[2].done && rows[2].reward == 1000.0 && rows[2].action == Some(0));
    assert!(rows[2].to_csv().ends_with(",1000,true"));
    assert_eq!(
        trace(&mut w, &[0.5, 0.5], &[0, 4], &mut rng),
        Err(TraceError::Action {
            index: 1,
            action: 4,
            n_actions: 4
        })
    );
    assert!(matches!(
        trace(&mut w, &[0.5, 2.0], &[0], &mut rng),
        Err(TraceError::State(_))
    ));
    let mut car = MountainCar::new(MountainCarConfig::default()).unwrap();
    let rows = trace(&mut car, &[0.45, 0.07], &[2, 2, 2], &mut rng).unwrap();
    assert_eq!(rows.len(), 2, "one forward push reaches the goal");
    assert_eq!(car.true_state_names(), &["position", "velocity"]);
}

#[test]
fn types_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<MountainCar>();
    check::<GridWorld>();
    check::<MountainCarConfig>();
    check::<GridWorldConfig>();
}

#[test]
fn configs_deserialize_strictly_with_defaults() {
    let g: GridWorldConfig = toml::from_str("step = 0.005").unwrap();
    assert_eq!(g, GridWorldConfig::fine());
    let m: MountainCarConfig = toml::from_str("").unwrap();
    assert_eq!(m, MountainCarConfig::default());
    assert!(toml::from_str::<GridWorldConfig>("stepp = 0.005").is_err());
    assert!(toml::from_str::<MountainCarConfig>("gravity = 0.0025\nfriction = 1.0").is_err());
}
