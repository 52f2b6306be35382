//! The population \[P\]: storage of macroclassifiers, insertion with
//! identity merging, and the Butz & Wilson deletion vote.
//!
//! Sets (\[M\], \[A\], \[A\]-1) are lists of indices into the population. Deleting
//! a macroclassifier moves the last one into its slot, so every live set is
//! passed to [`Population::delete_one`] to be fixed up.

use super::classifier::Classifier;
use crate::net::Network;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The population of macroclassifiers.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "N: Network")]
pub struct Population<N> {
    cls: Vec<Classifier<N>>,
    numerosity: u64,
}

impl<N> Default for Population<N> {
    fn default() -> Self {
        Self {
            cls: Vec::new(),
            numerosity: 0,
        }
    }
}

/// Numerosity-weighted means over the population, as the paper's figures
/// report them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PopulationSummary {
    /// Macroclassifiers.
    pub macroclassifiers: usize,
    /// Summed numerosity.
    pub numerosity: u64,
    /// Mean hidden neurons.
    pub hidden_neurons: f64,
    /// Mean connected hidden neurons.
    pub connected_hidden_neurons: f64,
    /// Mean connectivity (enabled connections / sites), a fraction.
    pub connectivity: f64,
    /// Mean `mu`.
    pub mu: f64,
    /// Mean `tau`.
    pub tau: f64,
    /// Mean `psi`.
    pub psi: f64,
    /// Mean `omega`.
    pub omega: f64,
    /// Mean prediction error.
    pub mean_error: f64,
}

impl<N: Network> Population<N> {
    /// An empty population.
    pub fn new() -> Self {
        Self::default()
    }

    /// The macroclassifiers.
    pub fn classifiers(&self) -> &[Classifier<N>] {
        &self.cls
    }

    /// Mutable access for the engine.
    pub(crate) fn classifiers_mut(&mut self) -> &mut [Classifier<N>] {
        &mut self.cls
    }

    /// Number of macroclassifiers.
    pub fn len(&self) -> usize {
        self.cls.len()
    }

    /// Whether the population is empty.
    pub fn is_empty(&self) -> bool {
        self.cls.is_empty()
    }

    /// Summed numerosity.
    pub fn numerosity(&self) -> u64 {
        self.numerosity
    }

    /// Add a new classifier without looking for an identical one (covering).
    /// Returns its index.
    pub(crate) fn push(&mut self, cl: Classifier<N>) -> usize {
        self.numerosity += u64::from(cl.numerosity);
        self.cls.push(cl);
        self.cls.len() - 1
    }

    /// Insert a classifier; if one with the same genome exists, raise its
    /// numerosity instead. Returns the index of the classifier that holds it.
    pub fn insert(&mut self, cl: Classifier<N>) -> usize {
        if let Some(i) = self.cls.iter().position(|c| c.net.same_genome(&cl.net)) {
            self.cls[i].numerosity += cl.numerosity;
            self.numerosity += u64::from(cl.numerosity);
            i
        } else {
            self.push(cl)
        }
    }

    /// Raise the numerosity of classifier `i` by one (subsumption).
    pub(crate) fn add_copy(&mut self, i: usize) {
        self.cls[i].numerosity += 1;
        self.numerosity += 1;
    }

    /// Delete one micro-classifier, chosen by roulette on the deletion vote.
    /// If its macroclassifier's numerosity drops to 0 it is removed, and the
    /// index sets in `live` are fixed up. Does nothing on an empty population.
    pub fn delete_one<R: Rng + ?Sized>(
        &mut self,
        theta_del: u64,
        delta: f64,
        rng: &mut R,
        live: &mut [&mut Vec<usize>],
    ) {
        if self.cls.is_empty() {
            return;
        }
        let mean_fitness =
            self.cls.iter().map(|c| c.fitness).sum::<f64>() / self.numerosity.max(1) as f64;
        let total: f64 = self
            .cls
            .iter()
            .map(|c| deletion_vote(c, mean_fitness, theta_del, delta))
            .sum();
        let i = if total > 0.0 && total.is_finite() {
            let mut pick = rng.gen::<f64>() * total;
            let mut chosen = self.cls.len() - 1;
            for (j, c) in self.cls.iter().enumerate() {
                pick -= deletion_vote(c, mean_fitness, theta_del, delta);
                if pick <= 0.0 {
                    chosen = j;
                    break;
                }
            }
            chosen
        } else {
            rng.gen_range(0..self.cls.len())
        };
        self.numerosity -= 1;
        self.cls[i].numerosity -= 1;
        if self.cls[i].numerosity == 0 {
            self.remove(i, live);
        }
    }

    /// Remove macroclassifier `i` entirely (moving the last one into its slot)
    /// and fix up the index sets in `live`.
    fn remove(&mut self, i: usize, live: &mut [&mut Vec<usize>]) {
        let last = self.cls.len() - 1;
        self.numerosity -= u64::from(self.cls[i].numerosity);
        self.cls.swap_remove(i);
        for set in live.iter_mut() {
            set.retain(|&j| j != i);
            if i != last {
                for j in set.iter_mut() {
                    if *j == last {
                        *j = i;
                    }
                }
            }
        }
    }

    /// Numerosity-weighted means of the network statistics, rates and error.
    pub fn summary(&self) -> PopulationSummary {
        let n = self.numerosity.max(1) as f64;
        let mut s = PopulationSummary {
            macroclassifiers: self.cls.len(),
            numerosity: self.numerosity,
            ..PopulationSummary::default()
        };
        for c in &self.cls {
            let w = f64::from(c.numerosity) / n;
            let st = c.net.stats();
            let r = c.net.rates();
            s.hidden_neurons += w * st.hidden as f64;
            s.connected_hidden_neurons += w * st.connected_hidden as f64;
            s.connectivity += w * st.connectivity();
            s.mu += w * r.mu;
            s.tau += w * r.tau;
            s.psi += w * r.psi;
            s.omega += w * r.omega;
            s.mean_error += w * c.error;
        }
        s
    }
}

/// The Butz & Wilson deletion vote: action-set size times numerosity, raised
/// by `mean_fitness / (F/n)` for experienced classifiers whose fitness per
/// micro-classifier is below `delta` times the mean.
pub fn deletion_vote<N>(cl: &Classifier<N>, mean_fitness: f64, theta_del: u64, delta: f64) -> f64 {
    let n = f64::from(cl.numerosity);
    let vote = cl.set_size * n;
    let f = cl.fitness / n;
    if cl.experience > theta_del && f < delta * mean_fitness && f > 0.0 {
        vote * mean_fitness / f
    } else {
        vote
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcs::testnet::Scripted;

    fn cl(id: u32, fitness: f64, n: u32, exp: u64, set_size: f64) -> Classifier<Scripted> {
        let mut c = Classifier::new(Scripted::constant(id, None), 2, 0.0, fitness, 0.0, set_size);
        c.numerosity = n;
        c.experience = exp;
        c
    }

    #[test]
    fn deletion_vote_by_hand() {
        // vote = as * n = 10 * 2 = 20 when young or fit
        let c = cl(0, 0.5, 2, 10, 10.0);
        assert_eq!(deletion_vote(&c, 1.0, 50, 0.1), 20.0);
        // experienced and F/n = 0.01 < 0.1 * 1.0: vote * 1.0 / 0.01 = 2000
        let c = cl(0, 0.02, 2, 51, 10.0);
        assert!((deletion_vote(&c, 1.0, 50, 0.1) - 2000.0).abs() < 1e-9);
        // experience not above theta_del: no raise
        let c = cl(0, 0.02, 2, 50, 10.0);
        assert_eq!(deletion_vote(&c, 1.0, 50, 0.1), 20.0);
    }

    #[test]
    fn removal_fixes_up_sets() {
        let mut p = Population::new();
        for i in 0..4 {
            p.push(cl(i, 1.0, 1, 0, 1.0));
        }
        let mut a = vec![0, 3, 2];
        let mut b = vec![3];
        p.remove(0, &mut [&mut a, &mut b]);
        // classifier 3 moved into slot 0
        assert_eq!(a, vec![0, 2]);
        assert_eq!(b, vec![0]);
        assert_eq!(p.numerosity(), 3);
        assert_eq!(p.classifiers()[0].net.id, 3);
    }

    #[test]
    fn insert_merges_identical_genomes() {
        let mut p = Population::new();
        p.insert(cl(7, 1.0, 1, 0, 1.0));
        p.insert(cl(7, 1.0, 1, 0, 1.0));
        p.insert(cl(8, 1.0, 1, 0, 1.0));
        assert_eq!(p.len(), 2);
        assert_eq!(p.numerosity(), 3);
        assert_eq!(p.classifiers()[0].numerosity, 2);
    }

    #[test]
    fn deletion_keeps_numerosity_consistent() {
        let mut rng = crate::rng::rng_from_seed(3);
        let mut p = Population::new();
        for i in 0..10 {
            p.push(cl(i, 0.1 * f64::from(i + 1), 2, 60, 5.0));
        }
        let mut set: Vec<usize> = (0..10).collect();
        for _ in 0..15 {
            p.delete_one(50, 0.1, &mut rng, &mut [&mut set]);
            let sum: u64 = p
                .classifiers()
                .iter()
                .map(|c| u64::from(c.numerosity))
                .sum();
            assert_eq!(sum, p.numerosity());
            assert!(p.classifiers().iter().all(|c| c.numerosity > 0));
            assert!(set.iter().all(|&i| i < p.len()));
        }
        assert_eq!(p.numerosity(), 5);
    }
}
