//! Classifier networks: the condition *and* the action of a classifier.
//!
//! A network has one input neuron per state variable (inputs already scaled
//! to `[0, 1]`), a variable-length hidden layer and `k + 1` output neurons,
//! `k = NetParams::action_bits` (`engine.net.action_bits`; the paper's 2 by
//! default): outputs 1 to `k` are the action bits an environment decodes,
//! the last output is "don't match". More than two action bits is this
//! project's extension, for tasks with more than four actions
//! (docs/DEVIATIONS.md). Two kinds implement [`Network`]:
//! [`Spiking`] (discrete-time leaky integrate-and-fire, with membrane state
//! that persists between activations) and [`Mlp`] (a stateless sigmoid
//! feed-forward network, the paper's baseline).
//!
//! This module knows nothing of classifier systems.

/// The parts of a network type that only store, check or expose its
/// [`Genome`]: serialisation as the genome, `TryFrom<Genome>` that fails with
/// [`GenomeError::Kind`] (message `$wrong`) for a genome of another kind, and
/// the `genome()` accessor. The type has a `genome: Genome` field and a
/// `fn build(Genome) -> Self`.
macro_rules! genome_backed {
    ($net:ty, $kind:expr, $wrong:literal) => {
        impl Serialize for $net {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                self.genome.serialize(serializer)
            }
        }

        impl TryFrom<Genome> for $net {
            type Error = GenomeError;

            /// Fails with [`GenomeError::Kind`] for a genome of another kind.
            fn try_from(genome: Genome) -> Result<Self, GenomeError> {
                if genome.kind() != $kind {
                    return Err(GenomeError::Kind($wrong));
                }
                Ok(Self::build(genome))
            }
        }

        impl $net {
            /// The genome.
            pub fn genome(&self) -> &Genome {
                &self.genome
            }
        }
    };
}

/// The [`Network`] methods that only build, read or rebuild the genome (of
/// kind `$kind`), for use inside `impl Network for ...` of a type as in
/// `genome_backed!` that also has an `n_in: usize` field.
macro_rules! genome_network_methods {
    ($kind:expr) => {
        fn random<R: Rng + ?Sized>(
            n_in: usize,
            init: &InitSpec,
            params: &NetParams,
            rng: &mut R,
        ) -> Self {
            Self::build(Genome::random($kind, n_in, params.action_bits, init, rng))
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

        fn action_bits(&self) -> usize {
            self.genome.action_bits()
        }
    };
}

/// `match` on a hidden layer size: `$body` with the constant `$H` set to
/// `$h` for the sizes 1 to 16, else `$other`: the networks' kernels for
/// hidden layers of a size known at compile time (for spiking networks
/// the sizes up to `spiking::MAX_FIXED`, which is checked to be 16).
macro_rules! by_hidden_size {
    ($h:expr, $H:ident => $body:expr, _ => $other:expr) => {
        by_hidden_size!(@arms $h, $H, $body, $other; 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    };
    (@arms $h:expr, $H:ident, $body:expr, $other:expr; $($n:literal)*) => {
        match $h {
            $($n => {
                const $H: usize = $n;
                $body
            })*
            _ => $other,
        }
    };
}

mod genome;
mod mlp;
mod spiking;

pub use genome::{
    Genome, GenomeError, GenomeKind, GenomeParts, NeuronKind, ACTION_BITS, MAX_ACTION_BITS,
    MAX_OUTPUTS, OUTPUTS,
};
pub use mlp::Mlp;
pub use spiking::{SpikeTrace, Spiking};

use rand::Rng;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::fmt::Debug;

/// The output bits of one activation (one agent step): the action bits
/// and "don't match".
///
/// The paper's networks have two action bits, `out1` and `out2`. A network
/// with `k > 2` action bits (`engine.net.action_bits`) has its outputs 3 to
/// `k` in `extra`; a network with one action bit has `out2` low.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Activation {
    /// First action output is high.
    pub out1: bool,
    /// Second action output is high.
    pub out2: bool,
    /// The "don't match" output is high: the classifier does not match.
    pub dont_match: bool,
    /// Action outputs 3 to 8 of a network with more than two action bits:
    /// bit `i` is output `i + 3`. Zero (and absent from the serialised
    /// form) for the paper's two bits.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub extra: u8,
}

fn is_zero(x: &u8) -> bool {
    *x == 0
}

impl Activation {
    /// The activation with action bits `bits` (bit `i` is action output
    /// `i + 1`; at most [`MAX_ACTION_BITS`] of them) and the don't-match bit.
    pub fn from_bits(bits: u8, dont_match: bool) -> Self {
        Activation {
            out1: bits & 1 != 0,
            out2: bits & 2 != 0,
            dont_match,
            extra: bits >> 2,
        }
    }

    /// The action bits: bit `i` is action output `i + 1`.
    pub fn bits(&self) -> u8 {
        u8::from(self.out1) | (u8::from(self.out2) << 1) | (self.extra << 2)
    }

    /// Whether action output `i + 1` is high (`i` from 0).
    pub fn bit(&self, i: usize) -> bool {
        i < MAX_ACTION_BITS && self.bits() >> i & 1 != 0
    }

    /// The first `k` action bits read as a binary number, output 1 the most
    /// significant bit: `2 * out1 + out2` for the paper's `k = 2`, and in
    /// general `sum_i bit(i) * 2^(k - 1 - i)`, in `0..2^k`.
    pub fn code(&self, k: usize) -> usize {
        (0..k.min(MAX_ACTION_BITS)).fold(0, |c, i| 2 * c + usize::from(self.bit(i)))
    }

    /// Whether the classifier matches (its don't-match output is low).
    pub fn matches(&self) -> bool {
        !self.dont_match
    }

    /// The action these outputs advocate: `decode` of them if the
    /// classifier matches, else `None` (`decode` gives `None` for bits that
    /// name no action).
    pub fn advocated(self, decode: impl FnOnce(Activation) -> Option<usize>) -> Option<usize> {
        if self.matches() {
            decode(self)
        } else {
            None
        }
    }
}

/// Structural statistics of a network, as the paper's figures report them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NetworkStats {
    /// Hidden neurons.
    pub hidden: usize,
    /// Hidden neurons with at least one incoming and one outgoing connection.
    pub connected_hidden: usize,
    /// Enabled connections.
    pub connections: usize,
    /// Connection sites (enabled or not).
    pub sites: usize,
}

impl NetworkStats {
    /// Enabled connections as a fraction of sites (`0` for no sites).
    pub fn connectivity(&self) -> f64 {
        if self.sites == 0 {
            0.0
        } else {
            self.connections as f64 / self.sites as f64
        }
    }
}

/// The four self-adaptive mutation rates a genome carries.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    /// `mu`: probability per connection of a weight perturbation.
    pub mu: f64,
    /// `tau`: probability per site of toggling a connection.
    pub tau: f64,
    /// `psi`: probability of one neuron addition/removal event.
    pub psi: f64,
    /// `omega`: given an event, probability that it adds (else removes).
    pub omega: f64,
}

/// How a new random network is built.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitSpec {
    /// Hidden neurons of a new network (paper: 1; robot task: 6).
    pub hidden: usize,
    /// Probability that each connection site is connected (paper: 1.0; robot: 0.5).
    pub connection_prob: f64,
}

impl Default for InitSpec {
    fn default() -> Self {
        Self {
            hidden: 1,
            connection_prob: 1.0,
        }
    }
}

/// How a spiking network receives its input (`engine.net.input_coding`).
///
/// The paper: "Each neuron has a membrane potential ... stimulation by
/// incoming voltage (from either the input state or spikes from other
/// neurons)", with input neurons in its Fig. 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputCoding {
    /// Each input drives an LIF input neuron (`I` = the scaled input) whose
    /// spikes reach the hidden layer through the input->hidden weights
    /// (default, the literal reading of Fig. 1). From rest such a neuron
    /// produces one of four spike patterns in five steps, cut at inputs
    /// of about 0.05, 0.21 and 0.70, the same in every network.
    #[default]
    Neurons,
    /// The scaled inputs enter the hidden neurons directly as currents,
    /// `sum_i w_i x_i` at every network step ("stimulation by incoming
    /// voltage from the input state"); the input neurons are unused. A
    /// condition's boundaries then move with the evolved weights.
    Currents,
}

/// How the connection operator applies the rate `tau`
/// (`engine.net.connection_toggles`).
///
/// The paper: "Each possible connection site in the network is traversed
/// and, on satisfaction of tau, either a new connection is added if the site
/// is vacant, or the pre-existing connection at that site is removed."
/// Taken per site, one offspring mutation at the paper's final tau of 0.28
/// removes 28 % of a network's connections, so without strong selection
/// connectivity drifts to 50 % within a few generations, while the paper
/// reports 81–86 % (all its experiments but the robot). `OneSite` does not
/// close that gap in our screens (52–59 %): the half-connected sites of
/// added neurons dominate as networks grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConnectionToggles {
    /// Every site is toggled with probability `tau` (default, the literal
    /// reading).
    #[default]
    EverySite,
    /// `tau` is checked once per mutation, as `psi` is; when satisfied,
    /// one uniformly random site is toggled.
    OneSite,
}

/// Every constant of the networks and of their mutation, with the paper's
/// values as defaults (section "Spiking Classifiers" and
/// "Neuro-evolutionary Algorithm").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetParams {
    /// LIF excitation constant `a` (paper: 0.3).
    pub lif_a: f64,
    /// LIF leak constant `b` (paper: 0.05).
    pub lif_b: f64,
    /// LIF reset potential `c` (paper: 0.0).
    pub lif_c: f64,
    /// LIF firing threshold `m_theta` (paper: 1.0).
    pub lif_threshold: f64,
    /// Network steps per activation (paper: 5).
    pub network_steps: usize,
    /// Spikes out of `network_steps` for an output to be high (paper: 3).
    pub high_spikes: usize,
    /// MLP: an output is high when its activation exceeds this (paper: 0.5).
    pub mlp_high: f64,
    /// Maximum size of a weight perturbation, uniform in `[-d, d]` (paper: 0.1).
    pub weight_perturbation: f64,
    /// Lower clamp of the self-adaptive rates (DESIGN.md: 1e-4).
    pub rate_min: f64,
    /// Upper clamp of the self-adaptive rates (1.0).
    pub rate_max: f64,
    /// Probability that each site of a newly added hidden neuron is connected (paper: 0.5).
    pub new_neuron_connection_prob: f64,
    /// Most hidden neurons a mutation may grow a network to; an addition
    /// beyond it does nothing. `0` (default, the paper) sets no limit. An
    /// ablation: it holds networks to the paper's reported sizes to show
    /// what network size costs or buys in learning.
    pub max_hidden: usize,
    /// Action output bits of every network, 1 to [`MAX_ACTION_BITS`]
    /// (paper: 2). Networks have this many action outputs plus "don't
    /// match"; more than two is this project's extension for environments
    /// with more than four actions (see `env::decode_binary`).
    pub action_bits: usize,
    /// Spiking: membrane state persists between activations until
    /// [`Network::reset`] (paper: yes, `true`). `false` resets the network
    /// before every activation, so that its outputs depend on the current
    /// input alone: an ablation for experiments, not the paper's model.
    pub persist_state: bool,
    /// Spiking: how the inputs reach the hidden layer (default: input
    /// neurons). See [`InputCoding`].
    pub input_coding: InputCoding,
    /// How the connection operator applies `tau` (default: every site).
    /// See [`ConnectionToggles`].
    pub connection_toggles: ConnectionToggles,
}

impl Default for NetParams {
    fn default() -> Self {
        Self {
            lif_a: 0.3,
            lif_b: 0.05,
            lif_c: 0.0,
            lif_threshold: 1.0,
            network_steps: 5,
            high_spikes: 3,
            mlp_high: 0.5,
            weight_perturbation: 0.1,
            rate_min: 1e-4,
            rate_max: 1.0,
            new_neuron_connection_prob: 0.5,
            max_hidden: 0,
            action_bits: ACTION_BITS,
            persist_state: true,
            input_coding: InputCoding::Neurons,
            connection_toggles: ConnectionToggles::EverySite,
        }
    }
}

/// A classifier network. The engine is generic over it (static dispatch).
///
/// Implementations allocate nothing in [`activate`](Network::activate).
pub trait Network: Clone + Debug + Send + Sync + Serialize + DeserializeOwned + 'static {
    /// A short name of the kind, as used in configs (`"spiking"`, `"mlp"`).
    const KIND: &'static str;

    /// A new random network for `n_in` inputs, built as `init` says, with
    /// rates uniform in `[0, 1]` and its dynamic state reset.
    fn random<R: Rng + ?Sized>(
        n_in: usize,
        init: &InitSpec,
        params: &NetParams,
        rng: &mut R,
    ) -> Self;

    /// Clear the dynamic state (membrane potentials); a no-op for stateless kinds.
    fn reset(&mut self);

    /// Process one input (one agent step) and return the output bits.
    /// `input.len()` must equal the network's input count; values are in `[0, 1]`.
    fn activate(&mut self, input: &[f64], params: &NetParams) -> Activation;

    /// Activate the network of every item of `items` on the same `input`
    /// and hand each item its [`Activation`] through `done`, in an order
    /// the implementation chooses. `net` picks an item's network.
    ///
    /// This is match-set formation's inner loop. Each network's result and
    /// new state are exactly those [`activate`](Self::activate) gives; an
    /// implementation may evaluate several networks together so that their
    /// work overlaps. The default evaluates them one at a time, in order.
    fn activate_all<T>(
        items: &mut [T],
        input: &[f64],
        params: &NetParams,
        net: impl Fn(&mut T) -> &mut Self,
        mut done: impl FnMut(&mut T, Activation),
    ) {
        for item in items {
            let a = net(item).activate(input, params);
            done(item, a);
        }
    }

    /// [`activate_all`](Self::activate_all) for the items of `items` at the
    /// indices `set` (each in bounds; an index given twice is activated
    /// twice). This is the drop-decision cycle's inner loop: every member
    /// of \[A\] processes each new state. The default evaluates them one at
    /// a time, in the order of `set`.
    ///
    /// # Panics
    /// If an index is out of bounds.
    fn activate_set<T>(
        items: &mut [T],
        set: &[usize],
        input: &[f64],
        params: &NetParams,
        net: impl Fn(&mut T) -> &mut Self,
        mut done: impl FnMut(&mut T, Activation),
    ) {
        for &i in set {
            let item = &mut items[i];
            let a = net(item).activate(input, params);
            done(item, a);
        }
    }

    /// Self-adapt the rates, then mutate in the paper's order: weights (`mu`),
    /// one neuron add/remove event (`psi`, `omega`), connection toggles (`tau`).
    fn mutate<R: Rng + ?Sized>(&mut self, params: &NetParams, rng: &mut R);

    /// Structural statistics.
    fn stats(&self) -> NetworkStats;

    /// The self-adaptive rates.
    fn rates(&self) -> Rates;

    /// Whether two networks have the same genome (structure, weights, types,
    /// rates), ignoring dynamic state. Used for macroclassifier identity.
    fn same_genome(&self, other: &Self) -> bool;

    /// Number of inputs.
    fn n_inputs(&self) -> usize;

    /// Number of action output bits (`NetParams::action_bits` when it was
    /// built; the paper: 2).
    fn action_bits(&self) -> usize;
}

/// The self-adaptive rates all set to `0.5`, for the unit tests.
#[cfg(test)]
fn rates() -> Rates {
    Rates {
        mu: 0.5,
        tau: 0.5,
        psi: 0.5,
        omega: 0.5,
    }
}
