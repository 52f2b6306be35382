//! The macroclassifier: a network (condition and action), a computed
//! prediction, and the XCS bookkeeping.

use crate::net::Network;
use serde::{Deserialize, Serialize};

/// One macroclassifier. Its network decides whether it matches and which
/// action it advocates; its prediction is linear in the (scaled) state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Classifier<N> {
    /// The network: condition and action.
    pub net: N,
    /// Prediction weights `w_0..w_d` (`w_0` multiplies `x0`); all 0 at creation.
    pub weights: Vec<f64>,
    /// Prediction error `epsilon`.
    pub error: f64,
    /// Fitness `F` (of the macroclassifier, i.e. of all its copies).
    pub fitness: f64,
    /// Numerosity `n`: how many identical micro-classifiers this one stands for.
    pub numerosity: u32,
    /// Experience: how many times it was updated.
    pub experience: u64,
    /// Time stamp of its last GA.
    pub ts: f64,
    /// Estimate of the size (summed numerosity) of the action sets it joins.
    pub set_size: f64,
    /// GA generations from the covered ancestor: 0 for a covered
    /// classifier, its parent's plus 1 for an offspring. Only recorded (in
    /// `population.json` and checkpoints); nothing reads it. Network size
    /// drifts with it, since every generation may add or remove a neuron.
    #[serde(default)]
    pub generation: u32,
    /// The action it advocated at its last evaluation (`None`: did not match).
    #[serde(skip)]
    pub(crate) act: Option<usize>,
}

impl<N: Network> Classifier<N> {
    /// A new classifier around `net` for a `dim`-dimensional state.
    pub fn new(net: N, dim: usize, error: f64, fitness: f64, ts: f64, set_size: f64) -> Self {
        Self {
            net,
            weights: vec![0.0; dim + 1],
            error,
            fitness,
            numerosity: 1,
            experience: 0,
            ts,
            set_size,
            generation: 0,
            act: None,
        }
    }

    /// The computed prediction `p(s) = w_0 x_0 + sum_i w_i s_i`.
    #[inline]
    pub fn prediction(&self, state: &[f64], x0: f64) -> f64 {
        prediction(&self.weights, state, x0)
    }
}

/// The computed prediction of weights `w` in state `s`.
#[inline]
pub fn prediction(w: &[f64], s: &[f64], x0: f64) -> f64 {
    w[0] * x0 + w[1..].iter().zip(s).map(|(w, s)| w * s).sum::<f64>()
}

/// The normalised delta rule: move `w` towards `target` in state `s` with
/// rate `eta`, given the prediction `p` before the update.
#[inline]
pub fn nlms_update(w: &mut [f64], s: &[f64], x0: f64, eta: f64, target: f64, p: f64) {
    let norm = x0 * x0 + s.iter().map(|v| v * v).sum::<f64>();
    if norm <= 0.0 {
        return;
    }
    let c = eta * (target - p) / norm;
    w[0] += c * x0;
    for (wi, si) in w[1..].iter_mut().zip(s) {
        *wi += c * si;
    }
}

/// XCS accuracy `kappa`: 1 below `eps0`, else `alpha (error / eps0)^-nu`.
#[inline]
pub fn accuracy(error: f64, eps0: f64, alpha: f64, nu: f64) -> f64 {
    if error < eps0 {
        1.0
    } else {
        alpha * (error / eps0).powf(-nu)
    }
}

/// One step of an average with the MAM rule: the running mean while
/// `experience < 1/beta`, then the Widrow-Hoff rule with rate `beta`.
#[inline]
pub fn mam(value: f64, target: f64, experience: u64, beta: f64) -> f64 {
    let rate = if (experience as f64) < 1.0 / beta {
        1.0 / experience.max(1) as f64
    } else {
        beta
    };
    value + rate * (target - value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prediction_and_delta_rule_by_hand() {
        let mut w = vec![1.0, 2.0, -1.0];
        let s = [0.5, 0.25];
        // p = 1*1 + 2*0.5 - 1*0.25 = 1.75
        let p = prediction(&w, &s, 1.0);
        assert!((p - 1.75).abs() < 1e-15);
        // norm = 1 + 0.25 + 0.0625 = 1.3125; c = 0.2 * (10 - 1.75) / 1.3125
        nlms_update(&mut w, &s, 1.0, 0.2, 10.0, p);
        let c = 0.2 * 8.25 / 1.3125;
        assert!((w[0] - (1.0 + c)).abs() < 1e-12);
        assert!((w[1] - (2.0 + c * 0.5)).abs() < 1e-12);
        assert!((w[2] - (-1.0 + c * 0.25)).abs() < 1e-12);
        // the normalised rule with eta = 1 would hit the target exactly
        let mut w1 = vec![0.0; 3];
        nlms_update(&mut w1, &s, 1.0, 1.0, 10.0, 0.0);
        assert!((prediction(&w1, &s, 1.0) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn mam_then_widrow_hoff() {
        // beta = 0.2: running mean for exp 1..4, rate beta from exp 5
        assert_eq!(mam(0.0, 10.0, 1, 0.2), 10.0);
        assert_eq!(mam(10.0, 20.0, 2, 0.2), 15.0);
        assert!((mam(15.0, 30.0, 3, 0.2) - 20.0).abs() < 1e-12);
        assert!((mam(20.0, 30.0, 5, 0.2) - 22.0).abs() < 1e-12);
    }

    #[test]
    fn accuracy_by_hand() {
        assert_eq!(accuracy(9.99, 10.0, 0.1, 5.0), 1.0);
        // error 20 = 2 eps0: 0.1 * 2^-5 = 0.003125
        assert!((accuracy(20.0, 10.0, 0.1, 5.0) - 0.003125).abs() < 1e-15);
    }
}
