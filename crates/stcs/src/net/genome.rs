//! The constructive genome shared by both network kinds.
//!
//! A [`Genome`] holds `n_in` input neurons, a variable-length hidden layer
//! and `action_bits + 1` output neurons (the paper's three by default: two
//! action bits and "don't match"), with the connection sites between
//! them: input->hidden, hidden->output and, for spiking genomes only,
//! hidden->hidden (self-connections included). There are no input->output
//! sites. A site holds a connection (`Some(weight)`) or is empty (`None`).
//! The genome also carries its four self-adaptive mutation rates.
//!
//! Site layout is *target-major*, the order the networks evaluate in:
//! - input->hidden: index `j * n_in + i` (from input `i` to hidden `j`);
//! - hidden->hidden: index `j * h + k` (from hidden `k` to hidden `j`);
//! - hidden->output: index `o * h + j` (from hidden `j` to output `o`).
//!
//! Every [`Genome`] that exists is valid: the constructors and
//! deserialisation check the shape, the weight and bias ranges and the rates.

use super::{ConnectionToggles, InitSpec, NetParams, NetworkStats, Rates};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Output neurons of the paper's networks: two action bits and "don't
/// match" (`engine.net.action_bits = 2`, the default).
pub const OUTPUTS: usize = 3;

/// The paper's number of action output bits.
pub const ACTION_BITS: usize = OUTPUTS - 1;

/// The most action output bits a network has (`engine.net.action_bits`).
pub const MAX_ACTION_BITS: usize = 8;

/// The most output neurons a network has: [`MAX_ACTION_BITS`] action bits
/// and "don't match".
pub const MAX_OUTPUTS: usize = MAX_ACTION_BITS + 1;

fn default_action_bits() -> usize {
    ACTION_BITS
}

fn is_default_action_bits(bits: &usize) -> bool {
    *bits == ACTION_BITS
}

/// Which network a genome encodes; it fixes the weight range, whether
/// hidden->hidden sites exist and whether neurons carry biases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GenomeKind {
    /// Leaky integrate-and-fire network: weights in `[0, 1]` (the sign comes
    /// from the presynaptic neuron's type), recurrent hidden layer, no biases.
    Spiking,
    /// Sigmoid feed-forward network: weights in `[-1, 1]`, no hidden->hidden
    /// sites, a bias in `[0, 1]` on every hidden and output neuron.
    Mlp,
}

impl GenomeKind {
    /// The inclusive range of connection weights, `(low, high)`.
    pub fn weight_range(self) -> (f64, f64) {
        match self {
            GenomeKind::Spiking => (0.0, 1.0),
            GenomeKind::Mlp => (-1.0, 1.0),
        }
    }

    /// Whether the hidden layer has hidden->hidden sites.
    pub fn recurrent(self) -> bool {
        matches!(self, GenomeKind::Spiking)
    }

    /// Whether hidden and output neurons carry a bias.
    pub fn biased(self) -> bool {
        matches!(self, GenomeKind::Mlp)
    }
}

/// The type of a hidden neuron. Input and output neurons are excitatory.
///
/// Only spiking networks use it: an inhibitory neuron's spikes transmit
/// negative voltage. MLP hidden neurons are all recorded as excitatory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeuronKind {
    /// Transmits positive voltage.
    Excitatory,
    /// Transmits negative voltage.
    Inhibitory,
}

impl NeuronKind {
    /// `+1.0` for excitatory, `-1.0` for inhibitory.
    pub fn sign(self) -> f64 {
        match self {
            NeuronKind::Excitatory => 1.0,
            NeuronKind::Inhibitory => -1.0,
        }
    }
}

/// Why a set of genome parts is not a valid genome.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GenomeError {
    /// The hidden layer is empty; every network has at least one hidden neuron.
    #[error("a network needs at least one hidden neuron")]
    NoHidden,
    /// A part has the wrong length for the number of inputs and hidden neurons.
    #[error("{part} has {found} entries, expected {expected}")]
    Length {
        /// Which part.
        part: &'static str,
        /// The length the shape requires.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A connection weight is outside the kind's range or not finite.
    #[error("{part}[{index}] = {value} is outside [{low}, {high}]")]
    Weight {
        /// Which part.
        part: &'static str,
        /// Index into the part.
        index: usize,
        /// The offending value.
        value: f64,
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// A spiking genome has an MLP neuron bias, or an MLP hidden neuron is inhibitory.
    #[error("{0}")]
    Kind(&'static str),
    /// The number of action output bits is outside `1..=MAX_ACTION_BITS`.
    #[error("action_bits = {0} is out of range: allowed [1, {MAX_ACTION_BITS}]")]
    ActionBits(usize),
    /// A rate is negative or not finite.
    #[error("rate {name} = {value} must be finite and >= 0")]
    Rate {
        /// Which rate.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
}

/// A network genome: structure, neuron types, weights, biases and rates.
///
/// `n_in` input neurons, a hidden layer of at least one neuron and
/// `action_bits + 1` outputs: outputs `0..action_bits` are the action bits,
/// the last one is "don't match" (the paper: two action bits, three
/// outputs). Connection sites: input->hidden, hidden->output and, for
/// spiking genomes only, hidden->hidden (self-connections included); no
/// input->output sites. A site holds `Some(weight)` or is empty (`None`).
///
/// Site layout is *target-major*:
/// - input->hidden: index `j * n_in + i` (from input `i` to hidden `j`);
/// - hidden->hidden: index `j * h + k` (from hidden `k` to hidden `j`);
/// - hidden->output: index `o * h + j` (from hidden `j` to output `o`).
///
/// Every `Genome` that exists is valid: the constructors and
/// deserialisation check the shape, the weight and bias ranges and the rates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GenomeParts")]
pub struct Genome {
    kind: GenomeKind,
    n_in: usize,
    /// Absent from the serialised form when it is the paper's 2, so that
    /// genomes of the paper's networks read and write as before.
    #[serde(
        default = "default_action_bits",
        skip_serializing_if = "is_default_action_bits"
    )]
    action_bits: usize,
    neurons: Vec<NeuronKind>,
    input_hidden: Vec<Option<f64>>,
    hidden_hidden: Vec<Option<f64>>,
    hidden_output: Vec<Option<f64>>,
    hidden_bias: Vec<f64>,
    output_bias: Vec<f64>,
    rates: Rates,
}

/// The parts of a [`Genome`], unchecked: its serialised form, and the
/// way to build a genome with any number of action bits
/// ([`Genome::from_parts`]). Layout as in [`Genome`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenomeParts {
    /// The network kind.
    pub kind: GenomeKind,
    /// Input neurons.
    pub n_in: usize,
    /// Action output bits, 1 to [`MAX_ACTION_BITS`] (absent in a serialised
    /// genome: 2).
    #[serde(default = "default_action_bits")]
    pub action_bits: usize,
    /// The type of each hidden neuron (all excitatory for an MLP).
    pub neurons: Vec<NeuronKind>,
    /// Input->hidden sites.
    pub input_hidden: Vec<Option<f64>>,
    /// Hidden->hidden sites (empty for an MLP).
    pub hidden_hidden: Vec<Option<f64>>,
    /// Hidden->output sites, `(action_bits + 1) * hidden` of them.
    pub hidden_output: Vec<Option<f64>>,
    /// Hidden biases (MLP; empty for spiking).
    pub hidden_bias: Vec<f64>,
    /// Output biases (MLP, one per output; empty for spiking).
    pub output_bias: Vec<f64>,
    /// The self-adaptive rates.
    pub rates: Rates,
}

impl TryFrom<GenomeParts> for Genome {
    type Error = GenomeError;
    fn try_from(r: GenomeParts) -> Result<Self, GenomeError> {
        Genome {
            kind: r.kind,
            n_in: r.n_in,
            action_bits: r.action_bits,
            neurons: r.neurons,
            input_hidden: r.input_hidden,
            hidden_hidden: r.hidden_hidden,
            hidden_output: r.hidden_output,
            hidden_bias: r.hidden_bias,
            output_bias: r.output_bias,
            rates: r.rates,
        }
        .checked()
    }
}

/// A uniform draw in `[low, high)`.
fn uniform<R: Rng + ?Sized>(low: f64, high: f64, rng: &mut R) -> f64 {
    low + (high - low) * rng.gen::<f64>()
}

/// A site connected with probability `p`, with a uniform weight in `range`.
fn draw_site<R: Rng + ?Sized>(p: f64, range: (f64, f64), rng: &mut R) -> Option<f64> {
    if rng.gen::<f64>() < p {
        Some(uniform(range.0, range.1, rng))
    } else {
        None
    }
}

impl Genome {
    /// A spiking genome from explicit parts (layout as in [`Genome`]);
    /// weights must be in `[0, 1]`.
    pub fn spiking(
        n_in: usize,
        neurons: Vec<NeuronKind>,
        input_hidden: Vec<Option<f64>>,
        hidden_hidden: Vec<Option<f64>>,
        hidden_output: Vec<Option<f64>>,
        rates: Rates,
    ) -> Result<Self, GenomeError> {
        Genome {
            kind: GenomeKind::Spiking,
            n_in,
            action_bits: ACTION_BITS,
            neurons,
            input_hidden,
            hidden_hidden,
            hidden_output,
            hidden_bias: Vec::new(),
            output_bias: Vec::new(),
            rates,
        }
        .checked()
    }

    /// An MLP genome from explicit parts (layout as in [`Genome`]); weights
    /// must be in `[-1, 1]` and biases in `[0, 1]`. `hidden_bias` has one
    /// entry per hidden neuron.
    pub fn mlp(
        n_in: usize,
        input_hidden: Vec<Option<f64>>,
        hidden_output: Vec<Option<f64>>,
        hidden_bias: Vec<f64>,
        output_bias: [f64; OUTPUTS],
        rates: Rates,
    ) -> Result<Self, GenomeError> {
        Genome {
            kind: GenomeKind::Mlp,
            n_in,
            action_bits: ACTION_BITS,
            neurons: vec![NeuronKind::Excitatory; hidden_bias.len()],
            input_hidden,
            hidden_hidden: Vec::new(),
            hidden_output,
            hidden_bias,
            output_bias: output_bias.to_vec(),
            rates,
        }
        .checked()
    }

    /// A genome of either kind with any number of action bits, checked as
    /// the other constructors and deserialisation check it.
    pub fn from_parts(parts: GenomeParts) -> Result<Self, GenomeError> {
        Self::try_from(parts)
    }

    fn checked(self) -> Result<Self, GenomeError> {
        if !(1..=MAX_ACTION_BITS).contains(&self.action_bits) {
            return Err(GenomeError::ActionBits(self.action_bits));
        }
        let outputs = self.outputs();
        let h = self.neurons.len();
        if h == 0 {
            return Err(GenomeError::NoHidden);
        }
        let recurrent = self.kind.recurrent();
        let biased = self.kind.biased();
        let len = |part, expected, found| {
            if expected == found {
                Ok(())
            } else {
                Err(GenomeError::Length {
                    part,
                    expected,
                    found,
                })
            }
        };
        len("input_hidden", self.n_in * h, self.input_hidden.len())?;
        len(
            "hidden_hidden",
            if recurrent { h * h } else { 0 },
            self.hidden_hidden.len(),
        )?;
        len("hidden_output", outputs * h, self.hidden_output.len())?;
        len(
            "hidden_bias",
            if biased { h } else { 0 },
            self.hidden_bias.len(),
        )?;
        len(
            "output_bias",
            if biased { outputs } else { 0 },
            self.output_bias.len(),
        )?;
        if !recurrent && self.neurons.contains(&NeuronKind::Inhibitory) {
            return Err(GenomeError::Kind("MLP hidden neurons have no type"));
        }
        let in_range = |part, values: &mut dyn Iterator<Item = f64>, (low, high)| {
            for (index, value) in values.enumerate() {
                // `contains` is false for NaN.
                if !(low..=high).contains(&value) {
                    return Err(GenomeError::Weight {
                        part,
                        index,
                        value,
                        low,
                        high,
                    });
                }
            }
            Ok(())
        };
        let range = self.kind.weight_range();
        for (part, sites) in [
            ("input_hidden", &self.input_hidden),
            ("hidden_hidden", &self.hidden_hidden),
            ("hidden_output", &self.hidden_output),
        ] {
            in_range(part, &mut sites.iter().map(|s| s.unwrap_or(range.0)), range)?;
        }
        in_range(
            "hidden_bias",
            &mut self.hidden_bias.iter().copied(),
            (0.0, 1.0),
        )?;
        in_range(
            "output_bias",
            &mut self.output_bias.iter().copied(),
            (0.0, 1.0),
        )?;
        let r = self.rates;
        for (name, value) in [
            ("mu", r.mu),
            ("tau", r.tau),
            ("psi", r.psi),
            ("omega", r.omega),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(GenomeError::Rate { name, value });
            }
        }
        Ok(self)
    }

    /// A new random genome with `action_bits` action outputs (1 to
    /// [`MAX_ACTION_BITS`]): `init.hidden` hidden neurons (at least one; a
    /// `hidden` of 0 builds one), each site connected with probability
    /// `init.connection_prob`, weights uniform in the kind's range, biases
    /// uniform in `[0, 1]`, rates uniform in `[0, 1]`, spiking neuron types
    /// 50/50.
    ///
    /// Draw order: neuron types, input->hidden, hidden->hidden and
    /// hidden->output sites (in layout order), hidden biases, output biases,
    /// then `mu, tau, psi, omega`.
    ///
    /// # Panics
    /// If `action_bits` is out of range (`Params::check` bounds
    /// `engine.net.action_bits`).
    pub(crate) fn random<R: Rng + ?Sized>(
        kind: GenomeKind,
        n_in: usize,
        action_bits: usize,
        init: &InitSpec,
        rng: &mut R,
    ) -> Self {
        assert!(
            (1..=MAX_ACTION_BITS).contains(&action_bits),
            "action_bits = {action_bits} is out of range: allowed [1, {MAX_ACTION_BITS}]"
        );
        let outputs = action_bits + 1;
        let h = init.hidden.max(1);
        let p = init.connection_prob;
        let range = kind.weight_range();
        let neurons = (0..h).map(|_| Self::draw_neuron(kind, rng)).collect();
        let mut sites = |n: usize| (0..n).map(|_| draw_site(p, range, rng)).collect::<Vec<_>>();
        let input_hidden = sites(n_in * h);
        let hidden_hidden = sites(if kind.recurrent() { h * h } else { 0 });
        let hidden_output = sites(outputs * h);
        let n_bias = if kind.biased() { h } else { 0 };
        let hidden_bias = (0..n_bias).map(|_| rng.gen::<f64>()).collect();
        let n_bias = if kind.biased() { outputs } else { 0 };
        let output_bias = (0..n_bias).map(|_| rng.gen::<f64>()).collect();
        let rates = Rates {
            mu: rng.gen(),
            tau: rng.gen(),
            psi: rng.gen(),
            omega: rng.gen(),
        };
        Genome {
            kind,
            n_in,
            action_bits,
            neurons,
            input_hidden,
            hidden_hidden,
            hidden_output,
            hidden_bias,
            output_bias,
            rates,
        }
    }

    fn draw_neuron<R: Rng + ?Sized>(kind: GenomeKind, rng: &mut R) -> NeuronKind {
        if kind.recurrent() && rng.gen::<bool>() {
            NeuronKind::Inhibitory
        } else {
            NeuronKind::Excitatory
        }
    }

    /// Self-adapt the rates, then mutate in the paper's order.
    ///
    /// 1. each rate `r <- r * exp(N(0,1))`, clamped to
    ///    `[params.rate_min, params.rate_max]` (in the order `mu, tau, psi, omega`);
    /// 2. each enabled connection (layout order) with probability `mu`:
    ///    `w += U(-d, d)`, `d = params.weight_perturbation`, clamped to the
    ///    kind's range; MLP biases likewise, clamped to `[0, 1]`;
    /// 3. with probability `psi`, once: with probability `omega` append a
    ///    hidden neuron (unless the network has `params.max_hidden`, when
    ///    that is not 0), else remove a uniformly random one (never the last);
    /// 4. every site with probability `tau` toggled (with
    ///    `params.connection_toggles = OneSite`: with probability `tau`, once,
    ///    one uniformly random site); a new connection gets a uniform weight
    ///    in range.
    pub(crate) fn mutate<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R) {
        self.adapt_rates(params, rng);
        self.perturb_weights(params, rng);
        if rng.gen::<f64>() < self.rates.psi {
            if rng.gen::<f64>() < self.rates.omega {
                if params.max_hidden == 0 || self.neurons.len() < params.max_hidden {
                    self.add_neuron(params, rng);
                }
            } else {
                self.remove_neuron(rng);
            }
        }
        match params.connection_toggles {
            ConnectionToggles::EverySite => self.toggle_sites(rng),
            ConnectionToggles::OneSite => self.toggle_one_site(rng),
        }
    }

    fn adapt_rates<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R) {
        let r = &mut self.rates;
        for rate in [&mut r.mu, &mut r.tau, &mut r.psi, &mut r.omega] {
            let z: f64 = rng.sample(StandardNormal);
            // max/min rather than clamp: never panics on an inverted range.
            *rate = (*rate * z.exp()).max(params.rate_min).min(params.rate_max);
        }
    }

    fn perturb_weights<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R) {
        let mu = self.rates.mu;
        let d = params.weight_perturbation;
        let (low, high) = self.kind.weight_range();
        let mut perturb = |w: &mut f64, low: f64, high: f64| {
            if rng.gen::<f64>() < mu {
                *w = (*w + uniform(-d, d, rng)).max(low).min(high);
            }
        };
        for w in self
            .input_hidden
            .iter_mut()
            .chain(&mut self.hidden_hidden)
            .chain(&mut self.hidden_output)
            .flatten()
        {
            perturb(w, low, high);
        }
        for b in self.hidden_bias.iter_mut().chain(&mut self.output_bias) {
            perturb(b, 0.0, 1.0);
        }
    }

    /// Append one hidden neuron: a random type, each of its sites connected
    /// with probability `params.new_neuron_connection_prob`, uniform weights,
    /// and (MLP) a uniform bias. Draw order: type, input sites, the new
    /// hidden->hidden matrix's new sites in layout order, output sites, bias.
    fn add_neuron<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R) {
        let p = params.new_neuron_connection_prob;
        let range = self.kind.weight_range();
        let h = self.neurons.len();
        self.neurons.push(Self::draw_neuron(self.kind, rng));
        for _ in 0..self.n_in {
            self.input_hidden.push(draw_site(p, range, rng));
        }
        if self.kind.recurrent() {
            let n = h + 1;
            let mut hh = Vec::with_capacity(n * n);
            for j in 0..n {
                for k in 0..n {
                    hh.push(if j < h && k < h {
                        self.hidden_hidden[j * h + k]
                    } else {
                        draw_site(p, range, rng)
                    });
                }
            }
            self.hidden_hidden = hh;
        }
        let mut ho = Vec::with_capacity(self.outputs() * (h + 1));
        for row in self.hidden_output.chunks_exact(h) {
            ho.extend_from_slice(row);
            ho.push(draw_site(p, range, rng));
        }
        self.hidden_output = ho;
        if self.kind.biased() {
            self.hidden_bias.push(rng.gen());
        }
    }

    /// Remove a uniformly random hidden neuron and its sites, unless it is
    /// the only one (then nothing happens and nothing is drawn).
    fn remove_neuron<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let h = self.neurons.len();
        if h <= 1 {
            return;
        }
        let r = rng.gen_range(0..h);
        self.neurons.remove(r);
        self.input_hidden.drain(r * self.n_in..(r + 1) * self.n_in);
        if self.kind.recurrent() {
            let mut index = 0;
            self.hidden_hidden.retain(|_| {
                let (j, k) = (index / h, index % h);
                index += 1;
                j != r && k != r
            });
        }
        for o in (0..self.outputs()).rev() {
            self.hidden_output.remove(o * h + r);
        }
        if self.kind.biased() {
            self.hidden_bias.remove(r);
        }
    }

    fn toggle_sites<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let tau = self.rates.tau;
        let (low, high) = self.kind.weight_range();
        for site in self
            .input_hidden
            .iter_mut()
            .chain(&mut self.hidden_hidden)
            .chain(&mut self.hidden_output)
        {
            if rng.gen::<f64>() < tau {
                *site = match site {
                    Some(_) => None,
                    None => Some(uniform(low, high, rng)),
                };
            }
        }
    }

    /// With probability `tau`, toggle one uniformly random site (draws: the
    /// check, then the site, then a new connection's weight).
    fn toggle_one_site<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let sites = self.input_hidden.len() + self.hidden_hidden.len() + self.hidden_output.len();
        if sites == 0 || rng.gen::<f64>() >= self.rates.tau {
            return;
        }
        let (low, high) = self.kind.weight_range();
        let k = rng.gen_range(0..sites);
        let site = self
            .input_hidden
            .iter_mut()
            .chain(&mut self.hidden_hidden)
            .chain(&mut self.hidden_output)
            .nth(k)
            .expect("k < sites");
        *site = match site {
            Some(_) => None,
            None => Some(uniform(low, high, rng)),
        };
    }

    /// The network kind this genome encodes.
    pub fn kind(&self) -> GenomeKind {
        self.kind
    }

    /// Number of input neurons.
    pub fn n_in(&self) -> usize {
        self.n_in
    }

    /// Number of action output bits (the paper: 2).
    pub fn action_bits(&self) -> usize {
        self.action_bits
    }

    /// Number of output neurons: the action bits and "don't match".
    pub fn outputs(&self) -> usize {
        self.action_bits + 1
    }

    /// Number of hidden neurons (at least 1).
    pub fn hidden(&self) -> usize {
        self.neurons.len()
    }

    /// The type of each hidden neuron.
    pub fn neurons(&self) -> &[NeuronKind] {
        &self.neurons
    }

    /// Input->hidden sites, index `j * n_in + i` (from input `i` to hidden `j`).
    pub fn input_hidden(&self) -> &[Option<f64>] {
        &self.input_hidden
    }

    /// Hidden->hidden sites, index `j * h + k` (from hidden `k` to hidden
    /// `j`); empty for an MLP.
    pub fn hidden_hidden(&self) -> &[Option<f64>] {
        &self.hidden_hidden
    }

    /// Hidden->output sites, index `o * h + j` (from hidden `j` to output `o`).
    pub fn hidden_output(&self) -> &[Option<f64>] {
        &self.hidden_output
    }

    /// Hidden neuron biases (MLP; empty for spiking).
    pub fn hidden_bias(&self) -> &[f64] {
        &self.hidden_bias
    }

    /// Output neuron biases (MLP: one per output; empty for spiking).
    pub fn output_bias(&self) -> &[f64] {
        &self.output_bias
    }

    /// The self-adaptive rates.
    pub fn rates(&self) -> Rates {
        self.rates
    }

    /// Structural statistics. A hidden neuron is *connected* when it has at
    /// least one enabled incoming connection (from an input or another
    /// hidden neuron) and one enabled outgoing connection (to an output or
    /// another hidden neuron); self-loops count for neither.
    pub fn stats(&self) -> NetworkStats {
        let h = self.neurons.len();
        let n_in = self.n_in;
        let recurrent = self.kind.recurrent();
        let on = |s: &Option<f64>| s.is_some();
        let connected_hidden = (0..h)
            .filter(|&j| {
                let incoming = self.input_hidden[j * n_in..(j + 1) * n_in].iter().any(on)
                    || (recurrent && (0..h).any(|k| k != j && on(&self.hidden_hidden[j * h + k])));
                let outgoing = (0..self.outputs()).any(|o| on(&self.hidden_output[o * h + j]))
                    || (recurrent && (0..h).any(|k| k != j && on(&self.hidden_hidden[k * h + j])));
                incoming && outgoing
            })
            .count();
        let all = || {
            self.input_hidden
                .iter()
                .chain(&self.hidden_hidden)
                .chain(&self.hidden_output)
        };
        NetworkStats {
            hidden: h,
            connected_hidden,
            connections: all().filter(|s| s.is_some()).count(),
            sites: all().count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::rates;
    use crate::rng::rng_from_seed;

    #[test]
    fn random_fully_connected_shape() {
        let mut rng = rng_from_seed(1);
        let init = InitSpec::default();
        let g = Genome::random(GenomeKind::Spiking, 2, 2, &init, &mut rng);
        let s = g.stats();
        assert_eq!((s.hidden, s.connections, s.sites), (1, 6, 6));
        assert_eq!(s.connected_hidden, 1);
        assert!(g
            .input_hidden()
            .iter()
            .all(|w| (0.0..1.0).contains(&w.unwrap())));
        let m = Genome::random(GenomeKind::Mlp, 2, 2, &init, &mut rng);
        let s = m.stats();
        assert_eq!((s.hidden, s.connections, s.sites), (1, 5, 5));
        assert_eq!((m.hidden_bias().len(), m.output_bias().len()), (1, 3));
    }

    #[test]
    fn connection_toggles_every_site_or_one() {
        // Rates clamped to 1 and the network held at one hidden neuron: every
        // mutation toggles each site (every_site) or exactly one (one_site);
        // clamped to 1e-9, one_site toggles none (seeded: no draw falls below).
        let toggled = |connection_toggles, rate: f64| {
            let params = NetParams {
                rate_min: rate,
                rate_max: rate,
                max_hidden: 1,
                connection_toggles,
                ..NetParams::default()
            };
            let mut rng = rng_from_seed(3);
            let mut g = Genome::random(GenomeKind::Spiking, 2, 2, &InitSpec::default(), &mut rng);
            let mut counts = Vec::new();
            for _ in 0..20 {
                let before = g.clone();
                g.mutate(&params, &mut rng);
                let sites = |g: &Genome| {
                    let mut v: Vec<bool> = g.input_hidden().iter().map(Option::is_some).collect();
                    v.extend(g.hidden_hidden().iter().map(Option::is_some));
                    v.extend(g.hidden_output().iter().map(Option::is_some));
                    v
                };
                let (a, b) = (sites(&before), sites(&g));
                assert_eq!(a.len(), 6);
                counts.push(a.iter().zip(&b).filter(|(x, y)| x != y).count());
            }
            counts
        };
        assert!(toggled(ConnectionToggles::EverySite, 1.0)
            .iter()
            .all(|&n| n == 6));
        assert!(toggled(ConnectionToggles::OneSite, 1.0)
            .iter()
            .all(|&n| n == 1));
        assert!(toggled(ConnectionToggles::OneSite, 1e-9)
            .iter()
            .all(|&n| n == 0));
    }

    #[test]
    fn max_hidden_stops_additions_only() {
        // Rates clamped to 1: every mutation has a neuron event, and every
        // event adds. Without a limit the network grows by one a mutation.
        let mut params = NetParams {
            rate_min: 1.0,
            ..NetParams::default()
        };
        let mut rng = rng_from_seed(3);
        let init = InitSpec::default();
        let mut g = Genome::random(GenomeKind::Spiking, 2, 2, &init, &mut rng);
        for _ in 0..4 {
            g.mutate(&params, &mut rng);
        }
        assert_eq!(g.neurons().len(), 5);
        params.max_hidden = 3;
        let mut g = Genome::random(GenomeKind::Spiking, 2, 2, &init, &mut rng);
        for _ in 0..6 {
            g.mutate(&params, &mut rng);
            assert!(g.neurons().len() <= 3);
        }
        assert_eq!(g.neurons().len(), 3);
    }

    #[test]
    fn removing_keeps_the_other_sites() {
        // Three hidden neurons with distinct weights; remove the middle one.
        let w = |x: f64| Some(x / 100.0);
        let mut g = Genome::spiking(
            1,
            vec![NeuronKind::Excitatory; 3],
            vec![w(0.0), w(1.0), w(2.0)],
            (10..19).map(|x| w(x as f64)).collect(),
            (20..29).map(|x| w(x as f64)).collect(),
            rates(),
        )
        .unwrap();
        // Find a seed whose index draw removes neuron 1.
        let seed = (0..)
            .find(|&s| rng_from_seed(s).gen_range(0..3) == 1)
            .unwrap();
        g.remove_neuron(&mut rng_from_seed(seed));
        assert_eq!(g.input_hidden(), &[w(0.0), w(2.0)]);
        assert_eq!(g.hidden_hidden(), &[w(10.0), w(12.0), w(16.0), w(18.0)]);
        assert_eq!(
            g.hidden_output(),
            &[w(20.0), w(22.0), w(23.0), w(25.0), w(26.0), w(28.0)]
        );
    }

    #[test]
    fn removing_and_adding_with_four_action_bits() {
        // Five outputs, three hidden neurons, distinct weights; remove the
        // middle neuron: every output row loses its middle site.
        let w = |x: f64| Some(x / 100.0);
        let parts = GenomeParts {
            kind: GenomeKind::Mlp,
            n_in: 1,
            action_bits: 4,
            neurons: vec![NeuronKind::Excitatory; 3],
            input_hidden: vec![w(0.0), w(1.0), w(2.0)],
            hidden_hidden: vec![],
            hidden_output: (20..35).map(|x| w(x as f64)).collect(),
            hidden_bias: vec![0.1, 0.2, 0.3],
            output_bias: vec![0.5; 5],
            rates: rates(),
        };
        let mut g = Genome::from_parts(parts).unwrap();
        assert_eq!((g.action_bits(), g.outputs()), (4, 5));
        let seed = (0..)
            .find(|&s| rng_from_seed(s).gen_range(0..3) == 1)
            .unwrap();
        g.remove_neuron(&mut rng_from_seed(seed));
        let want: Vec<_> = (0..5)
            .flat_map(|o| [w((20 + 3 * o) as f64), w((22 + 3 * o) as f64)])
            .collect();
        assert_eq!(g.hidden_output(), &want[..]);
        assert_eq!(g.hidden_bias(), &[0.1, 0.3]);
        let old = g.clone();
        g.add_neuron(&NetParams::default(), &mut rng_from_seed(4));
        for o in 0..5 {
            assert_eq!(
                g.hidden_output()[o * 3..o * 3 + 2],
                old.hidden_output()[o * 2..o * 2 + 2]
            );
        }
        assert_eq!(g.stats().sites, 3 + 5 * 3);
        assert_eq!(g.output_bias().len(), 5);
    }

    #[test]
    fn adding_keeps_the_old_sites() {
        let mut g = Genome::random(
            GenomeKind::Spiking,
            2,
            2,
            &InitSpec {
                hidden: 2,
                connection_prob: 1.0,
            },
            &mut rng_from_seed(3),
        );
        let old = g.clone();
        g.add_neuron(&NetParams::default(), &mut rng_from_seed(4));
        assert_eq!(g.hidden(), 3);
        assert_eq!(&g.input_hidden()[..4], old.input_hidden());
        for j in 0..2 {
            for k in 0..2 {
                assert_eq!(g.hidden_hidden()[j * 3 + k], old.hidden_hidden()[j * 2 + k]);
            }
            for o in 0..3 {
                assert_eq!(g.hidden_output()[o * 3 + j], old.hidden_output()[o * 2 + j]);
            }
        }
        assert_eq!(g.stats().sites, 2 * 3 + 9 + 9);
    }

    #[test]
    fn never_below_one_hidden() {
        let mut g = Genome::random(
            GenomeKind::Mlp,
            3,
            2,
            &InitSpec::default(),
            &mut rng_from_seed(5),
        );
        let mut rng = rng_from_seed(6);
        for _ in 0..10 {
            g.remove_neuron(&mut rng);
        }
        assert_eq!(g.hidden(), 1);
    }

    #[test]
    fn self_loops_do_not_connect() {
        let g = Genome::spiking(
            1,
            vec![NeuronKind::Excitatory; 2],
            vec![Some(0.5), None],
            // 1 -> 1 self-loop only, and 0 -> 1.
            vec![None, None, Some(0.5), Some(0.5)],
            vec![Some(0.5), None, None, None, None, None],
            rates(),
        )
        .unwrap();
        let s = g.stats();
        // Neuron 0: in from input, out to output and to neuron 1. Neuron 1:
        // in from neuron 0, but out only to itself.
        assert_eq!(s.connected_hidden, 1);
        assert_eq!((s.connections, s.sites), (4, 2 + 4 + 6));
    }

    #[test]
    fn invalid_parts_are_rejected() {
        let bad = Genome::spiking(1, vec![], vec![], vec![], vec![], rates());
        assert_eq!(bad, Err(GenomeError::NoHidden));
        let bad = Genome::spiking(
            1,
            vec![NeuronKind::Excitatory],
            vec![Some(-0.5)],
            vec![None],
            vec![None; 3],
            rates(),
        );
        assert!(matches!(bad, Err(GenomeError::Weight { .. })));
        let bad = Genome::mlp(1, vec![None], vec![None; 2], vec![0.5], [0.5; 3], rates());
        assert!(matches!(
            bad,
            Err(GenomeError::Length {
                part: "hidden_output",
                ..
            })
        ));
        let bad = Genome::mlp(1, vec![None], vec![None; 3], vec![1.5], [0.5; 3], rates());
        assert!(matches!(
            bad,
            Err(GenomeError::Weight {
                part: "hidden_bias",
                ..
            })
        ));
        let r = Rates {
            mu: f64::NAN,
            ..rates()
        };
        let bad = Genome::mlp(1, vec![None], vec![None; 3], vec![0.5], [0.5; 3], r);
        assert!(matches!(bad, Err(GenomeError::Rate { name: "mu", .. })));
    }
}
