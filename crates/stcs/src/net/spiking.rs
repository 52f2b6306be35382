//! The discrete-time leaky integrate-and-fire (LIF) classifier network.

use super::genome::{GenomeError, GenomeKind, OUTPUTS};
use super::*;

/// A spiking classifier network (paper section "Spiking Classifiers";
/// DESIGN.md "Networks").
///
/// Every neuron has a membrane potential `m` and, per network step, obeys
/// `m <- m + (I + a - b*m)`, then `m <- max(m, 0)`, then if `m > m_theta`
/// it spikes and `m <- c`. Input neurons get `I` = their input value; hidden
/// and output neurons get the sum of `sign(pre) * w` over incoming
/// connections whose presynaptic neuron spiked. In one network step the
/// inputs update first, then the hidden neurons (this step's input spikes,
/// the *previous* step's hidden spikes), then the outputs (this step's
/// hidden spikes). One [`activate`](Network::activate) runs
/// `params.network_steps` steps on the same input; an output is high when it
/// spiked at least `params.high_spikes` times.
///
/// The membrane potentials and the last hidden spikes persist across
/// activations until [`reset`](Network::reset). Serialisation stores the
/// [`Genome`] only: a deserialised network starts from the reset state.
#[derive(Clone, Debug, Deserialize)]
#[serde(try_from = "Genome")]
pub struct Spiking {
    genome: Genome,
    /// Input neurons.
    n_in: usize,
    /// Hidden neurons.
    h: usize,
    /// Effective incoming weights of each hidden neuron, one row of
    /// `n_in + h` per neuron: inputs then hidden, the presynaptic sign
    /// applied, `0` for an empty site.
    w_hidden: Vec<f64>,
    /// Effective incoming weights of each output, one row of `h` per output.
    w_out: Vec<f64>,
    /// Presynaptic spikes (`0.0`/`1.0`) of the hidden rows: this step's
    /// input spikes, then the previous step's hidden spikes.
    pre: Vec<f64>,
    /// This step's hidden spikes.
    spikes: Vec<f64>,
    /// Membrane potentials of the input neurons.
    m_in: Vec<f64>,
    /// Membrane potentials of the hidden neurons.
    m_hidden: Vec<f64>,
    /// Membrane potentials of the output neurons.
    m_out: [f64; OUTPUTS],
}

/// LIF constants of one activation.
#[derive(Clone, Copy)]
struct Lif {
    a: f64,
    b: f64,
    c: f64,
    threshold: f64,
}

impl Lif {
    /// One neuron update under input `i`; returns `1.0` on a spike, else `0.0`.
    #[inline(always)]
    fn step(self, m: &mut f64, i: f64) -> f64 {
        let v = (*m + (i + self.a - self.b * *m)).max(0.0);
        let spike = v > self.threshold;
        *m = if spike { self.c } else { v };
        f64::from(u8::from(spike))
    }
}

#[inline(always)]
fn dot(w: &[f64], x: &[f64]) -> f64 {
    w.iter().zip(x).fold(0.0, |acc, (w, x)| acc + w * x)
}

impl Serialize for Spiking {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.genome.serialize(serializer)
    }
}

impl TryFrom<Genome> for Spiking {
    type Error = GenomeError;

    /// Fails with [`GenomeError::Kind`] for an MLP genome.
    fn try_from(genome: Genome) -> Result<Self, GenomeError> {
        if genome.kind() != GenomeKind::Spiking {
            return Err(GenomeError::Kind("not a spiking genome"));
        }
        Ok(Self::build(genome))
    }
}

impl Spiking {
    /// A spiking network from explicit parts, validated; see [`Genome::spiking`]
    /// for the layout. Its state is reset.
    pub fn from_parts(
        n_in: usize,
        neurons: Vec<NeuronKind>,
        input_hidden: Vec<Option<f64>>,
        hidden_hidden: Vec<Option<f64>>,
        hidden_output: Vec<Option<f64>>,
        rates: Rates,
    ) -> Result<Self, GenomeError> {
        Genome::spiking(
            n_in,
            neurons,
            input_hidden,
            hidden_hidden,
            hidden_output,
            rates,
        )
        .map(Self::build)
    }

    /// The genome.
    pub fn genome(&self) -> &Genome {
        &self.genome
    }

    /// Membrane potentials of the input, hidden and output neurons.
    pub fn potentials(&self) -> (&[f64], &[f64], &[f64; OUTPUTS]) {
        (&self.m_in, &self.m_hidden, &self.m_out)
    }

    fn build(genome: Genome) -> Self {
        let n_in = genome.n_in();
        let h = genome.hidden();
        let w = |s: &Option<f64>| s.unwrap_or(0.0);
        let mut w_hidden = Vec::with_capacity(h * (n_in + h));
        for j in 0..h {
            w_hidden.extend(
                genome.input_hidden()[j * n_in..(j + 1) * n_in]
                    .iter()
                    .map(w),
            );
            let row = &genome.hidden_hidden()[j * h..(j + 1) * h];
            w_hidden.extend(
                row.iter()
                    .zip(genome.neurons())
                    .map(|(s, k)| k.sign() * w(s)),
            );
        }
        let w_out = genome
            .hidden_output()
            .chunks_exact(h)
            .flat_map(|row| {
                row.iter()
                    .zip(genome.neurons())
                    .map(|(s, k)| k.sign() * w(s))
            })
            .collect();
        Spiking {
            genome,
            n_in,
            h,
            w_hidden,
            w_out,
            pre: vec![0.0; n_in + h],
            spikes: vec![0.0; h],
            m_in: vec![0.0; n_in],
            m_hidden: vec![0.0; h],
            m_out: [0.0; OUTPUTS],
        }
    }
}

impl Network for Spiking {
    const KIND: &'static str = "spiking";

    fn random<R: Rng + ?Sized>(
        n_in: usize,
        init: &InitSpec,
        _params: &NetParams,
        rng: &mut R,
    ) -> Self {
        Self::build(Genome::random(GenomeKind::Spiking, n_in, init, rng))
    }

    fn reset(&mut self) {
        self.pre.fill(0.0);
        self.spikes.fill(0.0);
        self.m_in.fill(0.0);
        self.m_hidden.fill(0.0);
        self.m_out = [0.0; OUTPUTS];
    }

    /// # Panics
    /// If `input.len() != self.n_inputs()`.
    fn activate(&mut self, input: &[f64], params: &NetParams) -> Activation {
        assert_eq!(input.len(), self.n_in, "input length");
        let lif = Lif {
            a: params.lif_a,
            b: params.lif_b,
            c: params.lif_c,
            threshold: params.lif_threshold,
        };
        let Spiking {
            n_in,
            h,
            w_hidden,
            w_out,
            pre,
            spikes,
            m_in,
            m_hidden,
            m_out,
            ..
        } = self;
        let (n_in, h) = (*n_in, *h);
        let mut counts = [0.0f64; OUTPUTS];
        for _ in 0..params.network_steps {
            for ((m, s), &x) in m_in.iter_mut().zip(&mut pre[..n_in]).zip(input) {
                *s = lif.step(m, x);
            }
            for ((row, m), s) in w_hidden
                .chunks_exact(n_in + h)
                .zip(m_hidden.iter_mut())
                .zip(spikes.iter_mut())
            {
                *s = lif.step(m, dot(row, pre));
            }
            pre[n_in..].copy_from_slice(spikes);
            for ((row, m), count) in w_out.chunks_exact(h).zip(m_out.iter_mut()).zip(&mut counts) {
                *count += lif.step(m, dot(row, spikes));
            }
        }
        let high = params.high_spikes as f64;
        Activation {
            out1: counts[0] >= high,
            out2: counts[1] >= high,
            dont_match: counts[2] >= high,
        }
    }

    fn mutate<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R) {
        let mut genome = self.genome.clone();
        genome.mutate(params, rng);
        *self = Self::build(genome);
    }

    fn stats(&self) -> NetworkStats {
        self.genome.stats()
    }

    fn rates(&self) -> Rates {
        self.genome.rates()
    }

    fn same_genome(&self, other: &Self) -> bool {
        self.genome == other.genome
    }

    fn n_inputs(&self) -> usize {
        self.n_in
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    const E: NeuronKind = NeuronKind::Excitatory;
    const I: NeuronKind = NeuronKind::Inhibitory;

    fn rates() -> Rates {
        Rates {
            mu: 0.5,
            tau: 0.5,
            psi: 0.5,
            omega: 0.5,
        }
    }

    /// One input, one hidden neuron, the given input->hidden weight and
    /// hidden->output weights, no recurrence.
    fn chain(w_in: Option<f64>, w_out: [Option<f64>; 3]) -> Spiking {
        Spiking::from_parts(1, vec![E], vec![w_in], vec![None], w_out.to_vec(), rates()).unwrap()
    }

    fn one_step() -> NetParams {
        NetParams {
            network_steps: 1,
            ..NetParams::default()
        }
    }

    #[test]
    fn input_neuron_under_one_spikes_every_step() {
        let mut net = chain(None, [None; 3]);
        let p = one_step();
        for _ in 0..5 {
            net.activate(&[1.0], &p);
            assert_eq!(net.pre[0], 1.0);
            assert_eq!(net.m_in[0], 0.0);
        }
    }

    #[test]
    fn input_neuron_under_zero_spikes_at_step_four() {
        let mut net = chain(None, [None; 3]);
        let p = one_step();
        let mut trace = Vec::new();
        let mut fired = Vec::new();
        for _ in 0..5 {
            net.activate(&[0.0], &p);
            trace.push(net.m_in[0]);
            fired.push(net.pre[0]);
        }
        let expected = [0.3, 0.585, 0.85575, 0.0, 0.3];
        for (m, e) in trace.iter().zip(expected) {
            assert!((m - e).abs() < 1e-12, "{trace:?}");
        }
        assert_eq!(fired, [0.0, 0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn strong_chain_is_high_and_weak_is_low() {
        // Input 1.0 spikes every step; weight 1.0 makes the hidden neuron
        // (1.3 > 1) and the outputs spike every step: 5 of 5.
        let mut net = chain(Some(1.0), [Some(1.0), None, Some(1.0)]);
        let act = net.activate(&[1.0], &NetParams::default());
        assert_eq!(
            act,
            Activation {
                out1: true,
                out2: false,
                dont_match: true
            }
        );
        // Output 2 with no connection still spikes on the bias `a`, once in
        // 5 steps (step 4): low.
        assert!(!act.out2);
    }

    #[test]
    fn output_threshold_three_of_five() {
        // Input 1.0 spikes every step. Hidden A (excitatory, weight 1.0)
        // spikes every step; hidden B (inhibitory, weight 0.5) gets 0.5 per
        // step: 0.8, 1.56 (spike), 0.8, 1.56 (spike), 0.8 -> steps 2 and 4.
        // Output 1 <- A (1.0), B (1.0): I = 1.0 at steps 1, 3, 5 and 0.0 at
        // steps 2, 4: 1.3 (s), 0.3, 1.585 (s), 0.3, 1.585 (s) -> 3 spikes.
        // Output 2 <- A (0.5): 0.8, 1.56 (s), 0.8, 1.56 (s), 0.8 -> 2 spikes.
        let net = Spiking::from_parts(
            1,
            vec![E, I],
            vec![Some(1.0), Some(0.5)],
            vec![None; 4],
            vec![Some(1.0), Some(1.0), Some(0.5), None, None, None],
            rates(),
        )
        .unwrap();
        let p = NetParams::default();
        let act = net.clone().activate(&[1.0], &p);
        // Output 3 has no connections: it spikes once (step 4) on `a` alone.
        assert_eq!(
            act,
            Activation {
                out1: true,
                out2: false,
                dont_match: false
            }
        );
        // The counts are exactly 3 and 2: move the threshold around them.
        let four = NetParams {
            high_spikes: 4,
            ..p
        };
        assert!(!net.clone().activate(&[1.0], &four).out1);
        let two = NetParams {
            high_spikes: 2,
            ..p
        };
        let act = net.clone().activate(&[1.0], &two);
        assert!(act.out1 && act.out2 && !act.dont_match);
    }

    #[test]
    fn constant_drive_counts() {
        // Hidden spikes every step (input 1, weight 1); an output driven by
        // w = 0.4 goes 0.7, 1.365 (s), 0.7, 1.365 (s), 0.7: 2 spikes, low;
        // by w = 0.75 it spikes every step: 5, high.
        let mut net = chain(Some(1.0), [Some(0.4), Some(0.75), None]);
        let act = net.activate(&[1.0], &NetParams::default());
        assert!(!act.out1 && act.out2 && !act.dont_match);
    }

    #[test]
    fn inhibitory_neuron_lowers_its_targets() {
        // Two hidden neurons driven by the input (weight 1, spiking every
        // step); neuron 0 -> output 0 and neuron 1 -> output 0. With
        // neuron 1 inhibitory the output gets 1.0 - 0.8 = 0.2 per step.
        let build = |k1| {
            Spiking::from_parts(
                1,
                vec![E, k1],
                vec![Some(1.0), Some(1.0)],
                vec![None; 4],
                vec![Some(1.0), Some(0.8), None, None, None, None],
                rates(),
            )
            .unwrap()
        };
        let p = one_step();
        let mut exc = build(E);
        let mut inh = build(I);
        exc.activate(&[1.0], &p);
        inh.activate(&[1.0], &p);
        // Excitatory: 0 + (1.8 + 0.3) > 1 -> spiked, reset to 0.
        assert_eq!(exc.m_out[0], 0.0);
        assert!((inh.m_out[0] - 0.5).abs() < 1e-12);
        // A target pushed below zero is clamped at zero.
        let mut neg = Spiking::from_parts(
            1,
            vec![I],
            vec![Some(1.0)],
            vec![None],
            vec![Some(1.0), None, None],
            rates(),
        )
        .unwrap();
        neg.activate(&[1.0], &p);
        assert_eq!(neg.m_out[0], 0.0);
        assert!((neg.m_out[1] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn recurrence_has_one_step_delay() {
        // Input -> hidden 0 (spikes every step); hidden 0 -> hidden 1 with
        // weight 1.0, hidden 1 has no input. Hidden 1 sees hidden 0's spike
        // one step later.
        let mut net = Spiking::from_parts(
            1,
            vec![E, E],
            vec![Some(1.0), None],
            vec![None, None, Some(1.0), None],
            vec![None; 6],
            rates(),
        )
        .unwrap();
        let p = one_step();
        net.activate(&[1.0], &p);
        // Step 1: hidden 1 had no previous spikes: 0.3.
        assert!((net.m_hidden[1] - 0.3).abs() < 1e-12);
        net.activate(&[1.0], &p);
        // Step 2: 0.3 + 1.0 + 0.3 - 0.015 > 1 -> spike.
        assert_eq!(net.m_hidden[1], 0.0);
        assert_eq!(net.pre[2], 1.0);
    }

    #[test]
    fn state_carries_over_and_reset_clears_it() {
        let mut net = chain(Some(0.2), [Some(0.5); 3]);
        let p = NetParams::default();
        net.activate(&[0.3], &p);
        let after_one = net.clone();
        assert!(net.m_in[0] > 0.0 || net.m_hidden[0] > 0.0);
        net.activate(&[0.3], &p);
        // The second activation starts from the first one's state, so it
        // differs from a fresh run.
        let mut fresh = chain(Some(0.2), [Some(0.5); 3]);
        fresh.activate(&[0.3], &p);
        assert_eq!(fresh.potentials(), after_one.potentials());
        assert_ne!(net.potentials(), after_one.potentials());
        net.reset();
        let zero = chain(Some(0.2), [Some(0.5); 3]);
        assert_eq!(net.potentials(), zero.potentials());
        assert_eq!(net.pre, zero.pre);
    }

    #[test]
    fn deserialised_network_works() {
        let mut rng = rng_from_seed(9);
        let init = InitSpec {
            hidden: 3,
            connection_prob: 0.7,
        };
        let p = NetParams::default();
        let mut net = Spiking::random(2, &init, &p, &mut rng);
        net.activate(&[0.4, 0.9], &p);
        let json = serde_json::to_string(&net).unwrap();
        let mut back: Spiking = serde_json::from_str(&json).unwrap();
        assert!(back.same_genome(&net));
        net.reset();
        for x in [[0.4, 0.9], [0.0, 1.0], [0.7, 0.7]] {
            assert_eq!(back.activate(&x, &p), net.activate(&x, &p));
            assert_eq!(back.potentials(), net.potentials());
        }
        // An MLP genome is not a spiking one.
        let mlp = Mlp::random(2, &init, &p, &mut rng);
        let json = serde_json::to_string(&mlp).unwrap();
        assert!(serde_json::from_str::<Spiking>(&json).is_err());
    }

    #[test]
    fn mutation_resets_state() {
        let mut rng = rng_from_seed(11);
        let p = NetParams::default();
        let mut net = Spiking::random(2, &InitSpec::default(), &p, &mut rng);
        net.activate(&[0.5, 0.5], &p);
        net.mutate(&p, &mut rng);
        assert!(net
            .m_in
            .iter()
            .chain(&net.m_hidden)
            .chain(&net.m_out)
            .all(|&m| m == 0.0));
    }
}
