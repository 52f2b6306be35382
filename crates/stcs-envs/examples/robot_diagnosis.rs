//! Where do robot trials lose their macro steps? Runs Spiking TCS on the
//! robot preset's settings (N = 3000, t_drop = 300, 6 hidden at 50 %, seed 1)
//! and every 50 trials prints, for explore and exploit trials separately, the
//! goal rate, mean macro and agent steps, and per trial the drops by cause,
//! in-\[A\] action switches, empty match sets and GA events. Engine and
//! environment overrides as TOML in `$P` and `$E`; `R=mlp` runs MLP TCS
//! instead.
//!
//! `P='ga_niche = "formed"' E='box_half_size = 0.5' cargo run --release -p stcs-envs --example robot_diagnosis -- 500`

use anyhow::{anyhow, Context, Result};
use stcs::lcs::Params;
use stcs::net::{Mlp, Network, Spiking};
use stcs::tcs::{Tcs, TrialMode};
use stcs_envs::robot::{Robot, RobotConfig};

/// Sums over one window's trials of one mode.
#[derive(Default)]
struct Window {
    n: f64,
    goal: f64,
    ms: f64,
    ag: f64,
    fd: f64,
    td: f64,
    nm: f64,
    pm: f64,
    sw: f64,
    empty: f64,
    ga: f64,
}

fn main() -> Result<()> {
    let usage = "usage: robot_diagnosis TRIALS (an integer >= 1)";
    let trials: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .filter(|&t| t >= 1)
        .ok_or_else(|| anyhow!(usage))?;
    let extra = std::env::var("P").unwrap_or_default();
    let envx = std::env::var("E").unwrap_or_default();
    let mut p: Params = toml::from_str(&extra).context("engine overrides in $P")?;
    p.population = 3000;
    p.t_drop = 300;
    p.init.hidden = 6;
    p.init.connection_prob = 0.5;
    let cfg: RobotConfig = toml::from_str(&envx).context("robot overrides in $E")?;
    let env = Robot::new(cfg)?;
    match std::env::var("R").as_deref() {
        Ok("mlp") => diagnose(Tcs::<Mlp, _>::new(p.check()?, env, 1), trials),
        Ok("spiking") | Err(_) => diagnose(Tcs::<Spiking, _>::new(p.check()?, env, 1), trials),
        Ok(other) => Err(anyhow!("R = {other:?}: expected `spiking` or `mlp`")),
    }
}

/// Runs `trials` alternating trials (explore first) and prints each
/// 50-trial window.
fn diagnose<N: Network>(mut t: Tcs<N, Robot>, trials: usize) -> Result<()> {
    let (mut ex, mut xp) = (Window::default(), Window::default());
    for k in 1..=trials {
        let explore = k % 2 == 1;
        let mode = if explore {
            TrialMode::Explore
        } else {
            TrialMode::Exploit
        };
        let r = t.trial(mode, false)?;
        let w = if explore { &mut ex } else { &mut xp };
        w.n += 1.0;
        w.goal += f64::from(u8::from(r.reached_goal));
        w.ms += r.macro_steps as f64;
        w.ag += r.agent_steps as f64;
        w.fd += r.drops.forced as f64;
        w.td += r.drops.t_drop as f64;
        w.nm += r.drops.no_match as f64;
        w.pm += r.drops.partial_match as f64;
        w.sw += r.action_switches as f64;
        w.empty += r.empty_match_sets as f64;
        w.ga += r.ga_events as f64;
        if k % 50 == 0 {
            for (name, w) in [("explore", &ex), ("exploit", &xp)] {
                let n = w.n;
                println!("{k:>4} {name}: goal {:.2} macro {:.1} agent {:.0} | per trial: bumps {:.1} tdrop {:.1} nomatch {:.1} partial {:.1} switches {:.1} empty[M] {:.1} ga {:.1}",
                    w.goal / n, w.ms / n, w.ag / n, w.fd / n, w.td / n, w.nm / n, w.pm / n, w.sw / n, w.empty / n, w.ga / n);
            }
            let s = t.population().summary();
            println!(
                "     pop: macro {} numerosity {} hidden {:.2}",
                s.macroclassifiers, s.numerosity, s.hidden_neurons
            );
            ex = Window::default();
            xp = Window::default();
        }
    }
    Ok(())
}
