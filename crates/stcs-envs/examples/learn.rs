//! Quick learning check: `cargo run --release -p stcs-envs --example learn -- grid 0.05 2000 3000 spiking 1`
use stcs::env::Environment;
use stcs::lcs::Params;
use stcs::net::{Mlp, Network, Spiking};
use stcs::tcs::{Tcs, TrialMode};
use stcs_envs::grid_world::{GridWorld, GridWorldConfig};
use stcs_envs::mountain_car::{MountainCar, MountainCarConfig};

fn run<N: Network, E: Environment>(env: E, p: Params, trials: usize, seed: u64) {
    let t_drop = p.t_drop;
    let opt = env.optimum(t_drop);
    println!("optimum: {:?}", opt.map(|o| (o.agent_steps, o.macro_steps)));
    let mut tcs: Tcs<N, E> = Tcs::new(p.check().unwrap(), env, seed);
    let (mut ms, mut ag, mut n, mut goal) = (0.0, 0.0, 0.0, 0.0);
    let mut cf = 0usize;
    let mut sw = 0usize;
    let (mut ga, mut cov) = (0usize, 0usize);
    let t0 = std::time::Instant::now();
    for t in 1..=trials {
        let mode = if t % 2 == 1 {
            TrialMode::Explore
        } else {
            TrialMode::Exploit
        };
        let r = tcs.trial(mode, false).unwrap();
        cf += r.covering_failures;
        sw += r.action_switches;
        ga += r.ga_events;
        cov += r.covered;
        if mode == TrialMode::Exploit {
            ms += r.macro_steps as f64;
            ag += r.agent_steps as f64;
            n += 1.0;
            goal += r.reached_goal as u8 as f64;
        }
        if t % 200 == 0 {
            let s = tcs.population().summary();
            println!(
                "trial {t:6} macro {:7.2} agent {:7.1} goal {:.2} | pop {} num {} hid {:.2} conn {:.2} err {:.1} mu {:.2} tau {:.2} psi {:.2} cf {} sw {} ga {} cov {} | {:.1}s",
                ms / n, ag / n, goal / n, s.macroclassifiers, s.numerosity, s.hidden_neurons, s.connectivity, s.mean_error, s.mu, s.tau, s.psi, cf, sw, ga, cov,
                t0.elapsed().as_secs_f64()
            );
            (ms, ag, n, goal) = (0.0, 0.0, 0.0, 0.0);
            cf = 0;
            sw = 0;
            ga = 0;
            cov = 0;
        }
    }
}

/// [`run`] with spiking networks if `spiking`, else with MLPs.
fn run_kind<E: Environment>(spiking: bool, env: E, p: Params, trials: usize, seed: u64) {
    if spiking {
        run::<Spiking, E>(env, p, trials, seed)
    } else {
        run::<Mlp, E>(env, p, trials, seed)
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let task = a[1].as_str();
    let step: f64 = a[2].parse().unwrap();
    let pop: usize = a[3].parse().unwrap();
    let trials: usize = a[4].parse().unwrap();
    let kind = a[5].as_str();
    let seed: u64 = a[6].parse().unwrap();
    let t_drop: usize = a.get(7).map(|s| s.parse().unwrap()).unwrap_or(20);
    // Extra parameters as TOML in the environment variable `P`, e.g.
    // `P='theta_ga = 100' ./learn ...`.
    let extra = std::env::var("P").unwrap_or_default();
    let mut p: Params = toml::from_str(&extra).expect("P: TOML parameters");
    p.population = pop;
    p.t_drop = t_drop;
    match task {
        "grid" => run_kind(
            kind == "spiking",
            GridWorld::new(GridWorldConfig {
                step,
                ..Default::default()
            })
            .unwrap(),
            p,
            trials,
            seed,
        ),
        // Any other task is the mountain car; a spiking one only for "mc".
        _ => run_kind(
            task == "mc" && kind == "spiking",
            MountainCar::new(MountainCarConfig::default()).unwrap(),
            p,
            trials,
            seed,
        ),
    }
}
