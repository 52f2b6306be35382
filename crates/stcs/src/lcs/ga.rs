//! The niche GA: its trigger, roulette selection of parents, offspring, and
//! GA subsumption by a sample-based generality test.

use super::classifier::Classifier;
use super::params::CheckedParams;
use crate::net::Network;
use rand::Rng;

/// Whether the GA fires in `set`: `now - mean(ts) > theta_ga`, the mean
/// weighted by numerosity.
pub fn should_run<N>(cls: &[Classifier<N>], set: &[usize], now: f64, theta_ga: f64) -> bool {
    let (mut ts, mut n) = (0.0, 0.0);
    for &i in set {
        let w = f64::from(cls[i].numerosity);
        ts += cls[i].ts * w;
        n += w;
    }
    n > 0.0 && now - ts / n > theta_ga
}

/// Roulette-wheel selection on fitness within `set`; uniform if every
/// fitness is 0. `set` must not be empty.
pub fn roulette<N, R: Rng + ?Sized>(cls: &[Classifier<N>], set: &[usize], rng: &mut R) -> usize {
    roulette_by(set, |i| cls[i].fitness, rng)
}

/// Roulette over `set` with weights `w(i)` (negative weights count as 0);
/// uniform if no weight is positive. `set` must not be empty.
pub fn roulette_by<R: Rng + ?Sized>(set: &[usize], w: impl Fn(usize) -> f64, rng: &mut R) -> usize {
    let total: f64 = set.iter().map(|&i| w(i).max(0.0)).sum();
    if !(total > 0.0 && total.is_finite()) {
        return set[rng.gen_range(0..set.len())];
    }
    let mut pick = rng.gen::<f64>() * total;
    for &i in set {
        pick -= w(i).max(0.0);
        if pick <= 0.0 {
            return i;
        }
    }
    *set.last().expect("roulette over an empty set")
}

/// A mutated offspring of `parent`: copies the network, prediction weights,
/// error and set size; fitness `fitness_reduction * F / n`; numerosity 1;
/// experience 0; time stamp `now`.
pub fn offspring<N: Network, R: Rng + ?Sized>(
    parent: &Classifier<N>,
    params: &CheckedParams,
    now: f64,
    rng: &mut R,
) -> Classifier<N> {
    let mut child = parent.clone();
    child.numerosity = 1;
    child.experience = 0;
    child.ts = now;
    child.generation = parent.generation.saturating_add(1);
    child.fitness = params.fitness_reduction * parent.fitness / f64::from(parent.numerosity);
    child.net.mutate(&params.net, rng);
    child.net.reset();
    child.act = None;
    child
}

/// Whether `general` is at least as general as `specific` on the probe
/// states: every probe `specific` matches (advocating an action), `general`
/// matches with the same action. Both networks are evaluated on clones from a
/// reset state, one probe at a time; `decode` maps output bits to an action.
pub fn more_general<N: Network>(
    general: &N,
    specific: &N,
    probes: &[Vec<f64>],
    params: &crate::net::NetParams,
    decode: impl Fn(crate::net::Activation) -> Option<usize>,
) -> bool {
    let mut g = general.clone();
    let mut s = specific.clone();
    probes.iter().all(|p| {
        s.reset();
        let sa = specific_action(&mut s, p, params, &decode);
        match sa {
            None => true,
            Some(a) => {
                g.reset();
                specific_action(&mut g, p, params, &decode) == Some(a)
            }
        }
    })
}

fn specific_action<N: Network>(
    n: &mut N,
    p: &[f64],
    params: &crate::net::NetParams,
    decode: &impl Fn(crate::net::Activation) -> Option<usize>,
) -> Option<usize> {
    n.activate(p, params).advocated(decode)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcs::testnet::Scripted;
    use crate::lcs::Params;

    fn cl(ts: f64, n: u32, fitness: f64) -> Classifier<Scripted> {
        let mut c = Classifier::new(
            Scripted::constant(0, Some((true, true))),
            2,
            5.0,
            fitness,
            ts,
            3.0,
        );
        c.numerosity = n;
        c
    }

    #[test]
    fn trigger_uses_numerosity_weighted_mean_ts() {
        // mean ts = (10*1 + 40*3) / 4 = 32.5
        let cls = vec![cl(10.0, 1, 1.0), cl(40.0, 3, 1.0)];
        assert!(!should_run(&cls, &[0, 1], 82.5, 50.0));
        assert!(should_run(&cls, &[0, 1], 82.6, 50.0));
    }

    #[test]
    fn offspring_inherits_as_specified() {
        let p = Params::default().check().unwrap();
        let mut parent = cl(3.0, 4, 0.8);
        parent.weights = vec![1.0, 2.0, 3.0];
        parent.experience = 99;
        parent.generation = 6;
        let mut rng = crate::rng::rng_from_seed(1);
        let c = offspring(&parent, &p, 77.0, &mut rng);
        assert_eq!(c.generation, 7);
        assert_eq!(c.weights, parent.weights);
        assert_eq!(c.error, parent.error);
        assert!((c.fitness - 0.1 * 0.8 / 4.0).abs() < 1e-15);
        assert_eq!((c.numerosity, c.experience, c.ts), (1, 0, 77.0));
    }

    #[test]
    fn generality_on_probes() {
        let np = crate::net::NetParams::default();
        let dec = |a: crate::net::Activation| Some(usize::from(a.out1));
        let probes = vec![vec![0.0, 0.0], vec![1.0, 1.0]];
        let all = Scripted::constant(1, Some((true, false)));
        let none = Scripted::constant(2, None);
        let other = Scripted::constant(3, Some((false, false)));
        assert!(more_general(&all, &none, &probes, &np, dec));
        assert!(!more_general(&none, &all, &probes, &np, dec));
        assert!(!more_general(&all, &other, &probes, &np, dec));
        assert!(more_general(&all, &all, &probes, &np, dec));
    }
}
