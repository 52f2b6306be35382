//! The discrete-time leaky integrate-and-fire (LIF) classifier network.

use super::genome::{GenomeError, GenomeKind, MAX_OUTPUTS, OUTPUTS};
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
    /// Output neurons (the action bits and "don't match"; the paper: 3).
    n_out: usize,
    /// The effective weights and the dynamic state in one block, laid out
    /// by [`Layout`]: \[M\] formation reads every network once per macro
    /// step, and one block is fewer cache lines and pointers to follow
    /// than a vector per part.
    buf: Box<[f64]>,
}

/// Largest hidden layer with a kernel of its own (`Spiking::run_fixed`,
/// and the lane kernels); larger ones take `Spiking::run_general`, which
/// needs scratch space. Evolved networks grow: in our long runs up to a
/// few percent had more than 16 hidden neurons. The kernels are for the
/// paper's [`OUTPUTS`]; a network with another output count always takes
/// `run_general`.
const MAX_FIXED: usize = 16;
// `by_hidden_size!` lists the sizes 1 to 16.
const _: () = assert!(MAX_FIXED == 16);

mod lanes;

/// Where each part of a network's weights and state lives in its buffer,
/// in this order (lengths for `n_in` inputs and `h` hidden neurons):
///
/// - `w_in` (`n_in * h`): input->hidden weights, *input-major*: row `i`
///   holds the `h` weights from input `i`; `0` for an empty site.
/// - `w_rec` (`h * h`): hidden->hidden weights, target-major (index
///   `j * h + k`, from `k` to `j`), the presynaptic sign applied.
/// - `w_out` (`n_out * h`, `n_out` = [`OUTPUTS`] for the paper's
///   networks): hidden->output weights, one row of `h` per output, the
///   presynaptic sign applied.
/// - the state: `m_hidden` (`h`) and `m_out` (`n_out`) membrane
///   potentials, `s_prev` (`h`), the previous network step's hidden spikes
///   as masks stored in the `f64`'s bits (all ones = spiked), and last the
///   input neurons' potentials `m_in` (`n_in`), which input currents
///   (`InputCoding::Currents`) leave alone: there the lane kernels move
///   the state in and out without them, in one run.
/// - scratch of the general path (`2 * h`, only if `h > MAX_FIXED` or
///   `n_out != OUTPUTS`): the hidden neurons' input currents and this
///   step's hidden spikes.
///
/// Every weight is stored as `w + 0.0`: `+0.0` in place of `-0.0`, nothing
/// else changed. Each current is a sum from `+0.0`, which a zero term of
/// either sign leaves as it is, so this changes no result; and the lane
/// kernels can then start a sum from its first term instead of from
/// `+0.0`, which would differ only for a first term of `-0.0`.
#[derive(Clone, Copy)]
struct Layout {
    n_in: usize,
    h: usize,
    n_out: usize,
}

impl Layout {
    fn w_rec(self) -> usize {
        self.n_in * self.h
    }
    fn w_out(self) -> usize {
        self.w_rec() + self.h * self.h
    }
    /// Start of the state (`m_hidden`).
    fn state(self) -> usize {
        self.w_out() + self.n_out * self.h
    }
    fn m_out(self) -> usize {
        self.state() + self.h
    }
    fn s_prev(self) -> usize {
        self.m_out() + self.n_out
    }
    fn m_in(self) -> usize {
        self.s_prev() + self.h
    }
    /// End of the state.
    fn scratch(self) -> usize {
        self.m_in() + self.n_in
    }
    /// Whether activations take `Spiking::run_general`, whose scratch is
    /// in the buffer.
    fn general(self) -> bool {
        self.h > MAX_FIXED || self.n_out != OUTPUTS
    }
    fn len(self) -> usize {
        self.scratch() + if self.general() { 2 * self.h } else { 0 }
    }
}

/// A network's buffer split into its parts (see [`Layout`]).
struct Parts<'a> {
    w_in: &'a [f64],
    w_rec: &'a [f64],
    w_out: &'a [f64],
    m_in: &'a mut [f64],
    m_hidden: &'a mut [f64],
    m_out: &'a mut [f64],
    s_prev: &'a mut [f64],
    /// Empty unless [`Layout::general`].
    scratch: &'a mut [f64],
}

impl<'a> Parts<'a> {
    /// `buf` split as `l` lays it out (a buffer at least `l.len()` long).
    #[inline(always)]
    fn of(buf: &'a mut [f64], l: Layout) -> Self {
        let (weights, state) = buf.split_at_mut(l.state());
        let (w_in, weights) = weights.split_at(l.w_rec());
        let (w_rec, w_out) = weights.split_at(l.h * l.h);
        let (m_hidden, state) = state.split_at_mut(l.h);
        let (m_out, state) = state.split_at_mut(l.n_out);
        let (s_prev, state) = state.split_at_mut(l.h);
        let (m_in, scratch) = state.split_at_mut(l.n_in);
        Parts {
            w_in,
            w_rec,
            w_out,
            m_in,
            m_hidden,
            m_out,
            s_prev,
            scratch,
        }
    }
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
    fn new(params: &NetParams) -> Self {
        Lif {
            a: params.lif_a,
            b: params.lif_b,
            c: params.lif_c,
            threshold: params.lif_threshold,
        }
    }

    /// One neuron update under input current `i`; returns the spike as a
    /// mask: all ones if the neuron spiked, else zero.
    ///
    /// Spike iff `v > threshold` iff `threshold - v < 0` (both finite; equal
    /// values give `+0`): its sign bit, spread by an arithmetic shift, is
    /// the mask. The reset is a bit-mask select. Both are branch-free, as
    /// spikes are unpredictable (a `bool` select gets compiled to a branch).
    #[inline(always)]
    fn step(self, m: &mut f64, i: f64) -> u64 {
        let v = (*m + (i + self.a - self.b * *m)).max(0.0);
        let mask = (((self.threshold - v).to_bits() as i64) >> 63) as u64;
        *m = f64::from_bits((self.c.to_bits() & mask) | (v.to_bits() & !mask));
        mask
    }
}

/// `w` if the spike mask is set, else `+0.0`: the same sum as `w * s` for a
/// spike `s` in `{0, 1}` (adding `+0.0` or `-0.0` to a sum that starts at
/// `+0.0` changes nothing), without the multiplication's latency.
#[inline(always)]
fn gate(w: f64, spike: u64) -> f64 {
    f64::from_bits(w.to_bits() & spike)
}

/// The outputs' spike counts as output bits: an output is high with at
/// least `high` spikes (`NetParams::high_spikes`).
fn activation(counts: [u64; OUTPUTS], high: u64) -> Activation {
    Activation {
        out1: counts[0] >= high,
        out2: counts[1] >= high,
        dont_match: counts[2] >= high,
        extra: 0,
    }
}

/// [`activation`] for any number of outputs (`counts`: the action bits,
/// then "don't match").
fn activation_general(counts: &[u64], params: &NetParams) -> Activation {
    let high = params.high_spikes as u64;
    let (dont_match, bits) = counts.split_last().expect("a don't-match output");
    let bits = bits
        .iter()
        .enumerate()
        .fold(0u8, |b, (i, &c)| b | (u8::from(c >= high) << i));
    Activation::from_bits(bits, *dont_match >= high)
}

genome_backed!(Spiking, GenomeKind::Spiking, "not a spiking genome");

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

    /// Membrane potentials of the input, hidden and output neurons (the
    /// action bits' outputs, then "don't match").
    pub fn potentials(&self) -> (&[f64], &[f64], &[f64]) {
        let l = self.layout();
        (
            &self.buf[l.m_in()..l.scratch()],
            &self.buf[l.state()..l.m_out()],
            &self.buf[l.m_out()..l.s_prev()],
        )
    }

    fn layout(&self) -> Layout {
        Layout {
            n_in: self.n_in,
            h: self.h,
            n_out: self.n_out,
        }
    }

    /// The buffer split into its parts.
    fn parts(&mut self) -> Parts<'_> {
        self.split(self.n_in, self.h, self.n_out)
    }

    /// [`parts`](Self::parts) for a network with `h` hidden neurons and the
    /// paper's [`OUTPUTS`] (the fixed-size kernels): a constant `h` makes
    /// the offsets constants.
    #[inline(always)]
    fn parts_with(&mut self, h: usize) -> Parts<'_> {
        self.parts_for(self.n_in, h)
    }

    /// [`parts_with`](Self::parts_with) for a network with `n_in` inputs:
    /// a constant `n_in` too makes every offset a constant.
    #[inline(always)]
    fn parts_for(&mut self, n_in: usize, h: usize) -> Parts<'_> {
        debug_assert_eq!(self.n_out, OUTPUTS);
        self.split(n_in, h, OUTPUTS)
    }

    /// The buffer split for `n_in` inputs, `h` hidden neurons and `n_out`
    /// outputs, which must be the network's own.
    #[inline(always)]
    fn split(&mut self, n_in: usize, h: usize, n_out: usize) -> Parts<'_> {
        debug_assert_eq!((n_in, h, n_out), (self.n_in, self.h, self.n_out));
        Parts::of(&mut self.buf, Layout { n_in, h, n_out })
    }

    /// `steps` network steps for a hidden layer of exactly `H` neurons:
    /// the hidden state lives in fixed-size arrays, the weights are read in
    /// place through slices of length known at compile time (copying them
    /// into local arrays on every call cost more than it saved), and the
    /// loops over the hidden layer unroll. Returns the output spike counts.
    /// For the paper's [`OUTPUTS`] only.
    ///
    /// Every current is summed in the same order as in
    /// [`run_general`](Self::run_general) (inputs ascending, then hidden
    /// neurons ascending, from `0.0`), so both give bit-identical results.
    #[inline(never)]
    fn run_fixed<const H: usize>(
        &mut self,
        input: &[f64],
        lif: Lif,
        steps: usize,
        coding: InputCoding,
    ) -> [u64; OUTPUTS] {
        debug_assert_eq!(self.n_out, OUTPUTS);
        let p = self.parts_with(H);
        // Fixed-length views of the weights: the indices below are provably
        // in bounds, and nothing is copied per call.
        let w_rec = &p.w_rec[..H * H];
        let w_out = &p.w_out[..OUTPUTS * H];
        let mut m_hidden = [0.0; H];
        m_hidden.copy_from_slice(p.m_hidden);
        let mut prev = [0u64; H];
        for (s, m) in prev.iter_mut().zip(&*p.s_prev) {
            *s = m.to_bits();
        }
        let mut m_out = [0.0; OUTPUTS];
        m_out.copy_from_slice(p.m_out);
        let mut counts = [0u64; OUTPUTS];
        let m_in = p.m_in;
        let w_in = p.w_in;
        // With input currents the drive is the same at every step.
        let mut drive = [0.0; H];
        if coding == InputCoding::Currents {
            for (&x, w) in input.iter().zip(w_in.chunks_exact(H)) {
                for j in 0..H {
                    drive[j] += w[j] * x;
                }
            }
        }
        for _ in 0..steps {
            let mut current = drive;
            if coding == InputCoding::Neurons {
                for ((m, &x), w) in m_in.iter_mut().zip(input).zip(w_in.chunks_exact(H)) {
                    let s = lif.step(m, x);
                    for j in 0..H {
                        current[j] += gate(w[j], s);
                    }
                }
            }
            let mut spikes = [0u64; H];
            for j in 0..H {
                let mut i = current[j];
                for k in 0..H {
                    i += gate(w_rec[j * H + k], prev[k]);
                }
                spikes[j] = lif.step(&mut m_hidden[j], i);
            }
            for o in 0..OUTPUTS {
                let mut i = 0.0;
                for j in 0..H {
                    i += gate(w_out[o * H + j], spikes[j]);
                }
                counts[o] += lif.step(&mut m_out[o], i) & 1;
            }
            prev = spikes;
        }
        p.m_hidden.copy_from_slice(&m_hidden);
        for (m, s) in p.s_prev.iter_mut().zip(prev) {
            *m = f64::from_bits(s);
        }
        p.m_out.copy_from_slice(&m_out);
        counts
    }

    /// `steps` network steps for any hidden layer size over `MAX_FIXED`
    /// and any output count other than [`OUTPUTS`] (any network at all in
    /// the tests and traces); see [`run_fixed`](Self::run_fixed). Returns
    /// the spike counts of the `n_out` outputs, in the first `n_out`
    /// entries.
    fn run_general(
        &mut self,
        input: &[f64],
        lif: Lif,
        steps: usize,
        coding: InputCoding,
    ) -> [u64; MAX_OUTPUTS] {
        let h = self.h;
        let general = self.layout().general();
        // Other networks have no scratch in their buffer; only the tests
        // and traces run them here, and they may allocate.
        let mut scratch = vec![0.0; if general { 0 } else { 2 * h }];
        let p = self.parts();
        let (current, s_cur) = if general {
            p.scratch.split_at_mut(h)
        } else {
            scratch.split_at_mut(h)
        };
        current.fill(0.0);
        let mut counts = [0u64; MAX_OUTPUTS];
        for _ in 0..steps {
            for ((m, &x), w) in p.m_in.iter_mut().zip(input).zip(p.w_in.chunks_exact(h)) {
                if coding == InputCoding::Currents {
                    for (i, &w) in current.iter_mut().zip(w) {
                        *i += w * x;
                    }
                } else {
                    let s = lif.step(m, x);
                    for (i, &w) in current.iter_mut().zip(w) {
                        *i += gate(w, s);
                    }
                }
            }
            for (j, (i, s)) in current.iter_mut().zip(&mut *s_cur).enumerate() {
                for (&w, prev) in p.w_rec[j * h..(j + 1) * h].iter().zip(&*p.s_prev) {
                    *i += gate(w, prev.to_bits());
                }
                *s = f64::from_bits(lif.step(&mut p.m_hidden[j], *i));
                *i = 0.0;
            }
            for (o, row) in p.w_out.chunks_exact(h).enumerate() {
                let i = row
                    .iter()
                    .zip(&*s_cur)
                    .fold(0.0, |i, (&w, s)| i + gate(w, s.to_bits()));
                counts[o] += lif.step(&mut p.m_out[o], i) & 1;
            }
            p.s_prev.copy_from_slice(s_cur);
        }
        counts
    }

    fn build(genome: Genome) -> Self {
        let n_in = genome.n_in();
        let h = genome.hidden();
        let n_out = genome.outputs();
        let layout = Layout { n_in, h, n_out };
        // `+ 0.0`: see `Layout` on the sign of zero weights.
        let w = |s: &Option<f64>| s.unwrap_or(0.0) + 0.0;
        let mut buf = Vec::with_capacity(layout.len());
        for i in 0..n_in {
            buf.extend((0..h).map(|j| w(&genome.input_hidden()[j * n_in + i])));
        }
        // Target-major rows of `h` sites from the hidden neurons, each
        // weight signed by its presynaptic neuron's type.
        for sites in [genome.hidden_hidden(), genome.hidden_output()] {
            for row in sites.chunks_exact(h) {
                buf.extend(
                    row.iter()
                        .zip(genome.neurons())
                        .map(|(s, k)| k.sign() * w(s) + 0.0),
                );
            }
        }
        debug_assert_eq!(buf.len(), layout.state());
        buf.resize(layout.len(), 0.0);
        Spiking {
            genome,
            n_in,
            h,
            n_out,
            buf: buf.into_boxed_slice(),
        }
    }

    /// The previous step's hidden spikes as masks (tests).
    #[cfg(test)]
    fn prev_masks(&self) -> Vec<u64> {
        let l = self.layout();
        self.buf[l.s_prev()..l.m_in()]
            .iter()
            .map(|m| m.to_bits())
            .collect()
    }
}

impl Network for Spiking {
    const KIND: &'static str = "spiking";

    fn reset(&mut self) {
        let l = self.layout();
        self.buf[l.state()..l.scratch()].fill(0.0);
    }

    /// # Panics
    /// If `input.len() != self.n_inputs()`.
    fn activate(&mut self, input: &[f64], params: &NetParams) -> Activation {
        assert_eq!(input.len(), self.n_in, "input length");
        if !params.persist_state {
            self.reset();
        }
        let lif = Lif::new(params);
        let steps = params.network_steps;
        let coding = params.input_coding;
        if self.n_out != OUTPUTS {
            let counts = self.run_general(input, lif, steps, coding);
            return activation_general(&counts[..self.n_out], params);
        }
        let counts = by_hidden_size!(self.h, H => self.run_fixed::<H>(input, lif, steps, coding),
        _ => {
            let c = self.run_general(input, lif, steps, coding);
            [c[0], c[1], c[2]]
        });
        activation(counts, params.high_spikes as u64)
    }

    /// Networks with the same hidden layer size (up to 16 neurons) and the
    /// paper's three outputs are evaluated four at a time by one kernel
    /// whose lanes are the networks (`net/spiking/lanes.rs`); the results
    /// are those of `activate`.
    fn activate_all<T>(
        items: &mut [T],
        input: &[f64],
        params: &NetParams,
        net: impl Fn(&mut T) -> &mut Self,
        done: impl FnMut(&mut T, Activation),
    ) {
        lanes::activate_some(items, 0..items.len(), input, params, net, done);
    }

    /// As [`activate_all`](Self::activate_all), four at a time.
    fn activate_set<T>(
        items: &mut [T],
        set: &[usize],
        input: &[f64],
        params: &NetParams,
        net: impl Fn(&mut T) -> &mut Self,
        done: impl FnMut(&mut T, Activation),
    ) {
        lanes::activate_some(items, set.iter().copied(), input, params, net, done);
    }

    genome_network_methods!(GenomeKind::Spiking);
}

/// The spikes and membrane potentials of one activation, network step by
/// network step (see [`Spiking::trace_activation`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpikeTrace {
    /// Membrane potentials of the input neurons after each network step
    /// (after a spike's reset), `[step][neuron]`.
    pub input_potential: Vec<Vec<f64>>,
    /// The same for the hidden neurons.
    pub hidden_potential: Vec<Vec<f64>>,
    /// The same for the output neurons (the action bits, then "don't match").
    pub output_potential: Vec<Vec<f64>>,
    /// Whether each input neuron spiked in each network step.
    pub input_spikes: Vec<Vec<bool>>,
    /// Whether each hidden neuron spiked in each network step.
    pub hidden_spikes: Vec<Vec<bool>>,
    /// Whether each output neuron spiked in each network step.
    pub output_spikes: Vec<Vec<bool>>,
    /// The activation's output bits, as [`Network::activate`] gives them.
    pub activation: Activation,
}

impl Spiking {
    /// One activation on `input` of a copy of this network, recorded
    /// network step by network step: the spikes and membrane potentials of
    /// every neuron. The network itself is unchanged. The copy starts from
    /// this network's state (or from rest without `params.persist_state`),
    /// and runs the same dynamics as [`Network::activate`], one step at a
    /// time, so its output bits are those `activate` would give. Not for the
    /// hot path: it allocates.
    ///
    /// # Panics
    /// If `input.len() != self.n_inputs()`.
    pub fn trace_activation(&self, input: &[f64], params: &NetParams) -> SpikeTrace {
        assert_eq!(input.len(), self.n_in, "input length");
        let mut net = self.clone();
        if !params.persist_state {
            net.reset();
        }
        let lif = Lif::new(params);
        let mut t = SpikeTrace {
            input_potential: Vec::new(),
            hidden_potential: Vec::new(),
            output_potential: Vec::new(),
            input_spikes: Vec::new(),
            hidden_spikes: Vec::new(),
            output_spikes: Vec::new(),
            activation: Activation::default(),
        };
        let mut counts = [0u64; MAX_OUTPUTS];
        for _ in 0..params.network_steps {
            // The input neurons' spikes this step, from the same update rule.
            let (m_in, _, _) = net.potentials();
            let spikes_in: Vec<bool> = m_in
                .iter()
                .zip(input)
                .map(|(&m, &x)| {
                    // Input currents leave the input neurons at rest.
                    let mut m = m;
                    params.input_coding == InputCoding::Neurons && lif.step(&mut m, x) != 0
                })
                .collect();
            let out = net.run_general(input, lif, 1, params.input_coding);
            for (c, o) in counts.iter_mut().zip(out) {
                *c += o;
            }
            let (m_in, m_hidden, m_out) = net.potentials();
            t.input_potential.push(m_in.to_vec());
            t.hidden_potential.push(m_hidden.to_vec());
            t.output_potential.push(m_out.to_vec());
            t.input_spikes.push(spikes_in);
            let l = net.layout();
            t.hidden_spikes.push(
                net.buf[l.s_prev()..l.m_in()]
                    .iter()
                    .map(|m| m.to_bits() != 0)
                    .collect(),
            );
            t.output_spikes
                .push(out[..net.n_out].iter().map(|&o| o != 0).collect());
        }
        t.activation = activation_general(&counts[..net.n_out], params);
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    const E: NeuronKind = NeuronKind::Excitatory;
    const I: NeuronKind = NeuronKind::Inhibitory;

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
            // Reset to c = 0: it spiked (1.3 > 1).
            assert_eq!(net.potentials().0[0], 0.0);
        }
        // Seen downstream: input, hidden and output spike 5 times in 5.
        let mut net = chain(Some(1.0), [Some(1.0), None, None]);
        let five = NetParams {
            high_spikes: 5,
            ..NetParams::default()
        };
        assert!(net.activate(&[1.0], &five).out1);
    }

    #[test]
    fn input_neuron_under_zero_spikes_at_step_four() {
        let mut net = chain(None, [None; 3]);
        let p = one_step();
        let mut trace = Vec::new();
        for _ in 0..5 {
            net.activate(&[0.0], &p);
            trace.push(net.potentials().0[0]);
        }
        let expected = [0.3, 0.585, 0.85575, 0.0, 0.3];
        for (m, e) in trace.iter().zip(expected) {
            assert!((m - e).abs() < 1e-12, "{trace:?}");
        }
        // With c = 0 the reset to 0.0 at step 4 is the spike.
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
                dont_match: true,
                extra: 0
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
                dont_match: false,
                extra: 0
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
        assert_eq!(exc.potentials().2[0], 0.0);
        assert!((inh.potentials().2[0] - 0.5).abs() < 1e-12);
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
        assert_eq!(neg.potentials().2[0], 0.0);
        assert!((neg.potentials().2[1] - 0.3).abs() < 1e-12);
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
        assert!((net.potentials().1[1] - 0.3).abs() < 1e-12);
        net.activate(&[1.0], &p);
        // Step 2: 0.3 + 1.0 + 0.3 - 0.015 > 1 -> spike.
        assert_eq!(net.potentials().1[1], 0.0);
        assert_eq!(net.prev_masks()[1], u64::MAX);
    }

    #[test]
    fn state_carries_over_and_reset_clears_it() {
        let mut net = chain(Some(0.2), [Some(0.5); 3]);
        let p = NetParams::default();
        net.activate(&[0.3], &p);
        let after_one = net.clone();
        assert!(net.potentials().0[0] > 0.0 || net.potentials().1[0] > 0.0);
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
        assert_eq!(net.prev_masks(), zero.prev_masks());
    }

    /// `persist_state = false`: every activation starts from the reset
    /// state, alone or four at a time.
    #[test]
    fn without_persistent_state_each_activation_starts_fresh() {
        let p = NetParams {
            persist_state: false,
            ..NetParams::default()
        };
        let mut rng = rng_from_seed(5);
        let init = InitSpec {
            hidden: 3,
            connection_prob: 1.0,
        };
        let mut nets: Vec<Spiking> = (0..8)
            .map(|_| Spiking::random(2, &init, &p, &mut rng))
            .collect();
        for x in [[0.3, 0.9], [0.7, 0.1], [0.3, 0.9]] {
            let mut got = vec![None; nets.len()];
            let mut tagged: Vec<(usize, &mut Spiking)> = nets.iter_mut().enumerate().collect();
            Spiking::activate_all(
                &mut tagged,
                &x,
                &p,
                |t| &mut *t.1,
                |t, a| got[t.0] = Some(a),
            );
            for (n, a) in nets.iter().zip(got) {
                let mut fresh = n.clone();
                fresh.reset();
                let want = fresh.activate(&x, &NetParams::default());
                assert_eq!(a, Some(want));
                assert_eq!(n.potentials(), fresh.potentials());
            }
        }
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
    fn zero_inputs_still_work() {
        let p = NetParams::default();
        let mut net =
            Spiking::from_parts(0, vec![E], vec![], vec![None], vec![Some(1.0); 3], rates())
                .unwrap();
        net.activate(&[], &p);
        // The hidden neuron integrated `a` each step (and fired at step 4).
        assert!((net.potentials().1[0] - 0.3).abs() < 1e-12);
    }

    /// The fixed-size kernels and the general path agree bit for bit.
    #[test]
    fn fixed_and_general_paths_agree() {
        let p = NetParams::default();
        let lif = Lif {
            a: p.lif_a,
            b: p.lif_b,
            c: p.lif_c,
            threshold: p.lif_threshold,
        };
        let mut rng = rng_from_seed(21);
        for coding in [InputCoding::Neurons, InputCoding::Currents] {
            for hidden in 1..=MAX_FIXED {
                for n_in in [0, 1, 2, 6] {
                    let init = InitSpec {
                        hidden,
                        connection_prob: 0.8,
                    };
                    let mut fixed = Spiking::random(n_in, &init, &p, &mut rng);
                    let mut general = fixed.clone();
                    for _ in 0..20 {
                        let x: Vec<f64> = (0..n_in).map(|_| rng.gen()).collect();
                        let a = by_hidden_size!(hidden,
                            H => fixed.run_fixed::<H>(&x, lif, 5, coding),
                            _ => unreachable!());
                        let b = general.run_general(&x, lif, 5, coding);
                        assert_eq!(a[..], b[..OUTPUTS]);
                        assert_eq!(fixed.potentials(), general.potentials());
                        assert_eq!(fixed.prev_masks(), general.prev_masks());
                    }
                }
            }
        }
    }

    /// With input currents, one hidden neuron driven by `w x` fires at a
    /// rate set by the weight: a condition boundary moves with `w`, where
    /// input neurons cut the input at the same places in every network.
    #[test]
    fn input_currents_move_the_boundary_with_the_weight() {
        let p = NetParams {
            input_coding: InputCoding::Currents,
            ..NetParams::default()
        };
        // the hidden neuron drives "don't match" strongly: the network
        // matches while the hidden neuron spikes fewer than 3 times
        let matches = |w: f64, x: f64| {
            let mut net = chain(Some(w), [None, None, Some(1.0)]);
            !net.activate(&[x], &p).dont_match
        };
        // hidden: m += w x + 0.3 - 0.05 m; it needs a drive of about 0.7
        // to fire at every step from step 2 on
        let boundary = |w: f64| {
            (0..=100)
                .map(|k| k as f64 / 100.0)
                .find(|&x| !matches(w, x))
        };
        let (b1, b2) = (boundary(1.0), boundary(0.8));
        assert!(b1.is_some() && b2.is_some(), "{b1:?} {b2:?}");
        assert!(b2.unwrap() > b1.unwrap(), "{b1:?} {b2:?}");
        // with input neurons the cut is the same for both weights that pass
        // a spike (1.0 and 0.75 both exceed the threshold in one step)
        let q = NetParams::default();
        let cut = |w: f64| {
            (0..=100).map(|k| k as f64 / 100.0).find(|&x| {
                let mut net = chain(Some(w), [None, None, Some(1.0)]);
                net.activate(&[x], &q).dont_match
            })
        };
        assert_eq!(cut(1.0), cut(0.75));
    }

    /// A straightforward step-by-step LIF network read from the genome, with
    /// `bool` spikes and `Option` weights: the semantics the kernels must
    /// reproduce bit for bit.
    struct Reference {
        genome: Genome,
        m_in: Vec<f64>,
        m_hidden: Vec<f64>,
        m_out: [f64; OUTPUTS],
        prev: Vec<bool>,
    }

    impl Reference {
        fn new(genome: &Genome) -> Self {
            Reference {
                genome: genome.clone(),
                m_in: vec![0.0; genome.n_in()],
                m_hidden: vec![0.0; genome.hidden()],
                m_out: [0.0; OUTPUTS],
                prev: vec![false; genome.hidden()],
            }
        }

        fn lif(m: &mut f64, i: f64, p: &NetParams) -> bool {
            let v = (*m + (i + p.lif_a - p.lif_b * *m)).max(0.0);
            let spiked = v > p.lif_threshold;
            *m = if spiked { p.lif_c } else { v };
            spiked
        }

        fn activate(&mut self, input: &[f64], p: &NetParams) -> Activation {
            let g = &self.genome;
            let (n_in, h) = (g.n_in(), g.hidden());
            let mut counts = [0usize; OUTPUTS];
            for _ in 0..p.network_steps {
                let s_in: Vec<bool> = (0..n_in)
                    .map(|i| Self::lif(&mut self.m_in[i], input[i], p))
                    .collect();
                let mut s_hidden = vec![false; h];
                for (j, spiked) in s_hidden.iter_mut().enumerate() {
                    let mut sum = 0.0;
                    for (i, &s) in s_in.iter().enumerate() {
                        if let (true, Some(w)) = (s, g.input_hidden()[j * n_in + i]) {
                            sum += w;
                        }
                    }
                    for k in 0..h {
                        if let (true, Some(w)) = (self.prev[k], g.hidden_hidden()[j * h + k]) {
                            sum += g.neurons()[k].sign() * w;
                        }
                    }
                    *spiked = Self::lif(&mut self.m_hidden[j], sum, p);
                }
                for (o, count) in counts.iter_mut().enumerate() {
                    let mut sum = 0.0;
                    for (j, &s) in s_hidden.iter().enumerate() {
                        if let (true, Some(w)) = (s, g.hidden_output()[o * h + j]) {
                            sum += g.neurons()[j].sign() * w;
                        }
                    }
                    if Self::lif(&mut self.m_out[o], sum, p) {
                        *count += 1;
                    }
                }
                self.prev = s_hidden;
            }
            Activation {
                out1: counts[0] >= p.high_spikes,
                out2: counts[1] >= p.high_spikes,
                dont_match: counts[2] >= p.high_spikes,
                extra: 0,
            }
        }
    }

    /// `n` random inputs: in `[0, 1)`, or if `wide` in `[-0.5, 2.5)`.
    pub(super) fn test_input(rng: &mut impl Rng, n: usize, wide: bool) -> Vec<f64> {
        (0..n)
            .map(|_| {
                if wide {
                    rng.gen_range(-0.5..2.5)
                } else {
                    rng.gen()
                }
            })
            .collect()
    }

    fn bits(m: &[f64]) -> Vec<u64> {
        m.iter().map(|x| x.to_bits()).collect()
    }

    /// `activate` (the fixed-size kernels for 1 to 16 hidden neurons, the
    /// general path above) agrees bit for bit with [`Reference`] on random
    /// (and mutated) networks over consecutive activations, state carried.
    #[test]
    fn kernels_match_step_by_step_reference() {
        let mut rng = rng_from_seed(0xbeef);
        let mut checked = 0;
        for hidden in (1..=12).chain([15, 16, 17, 20]) {
            for n_in in [0, 1, 2, 3, 6] {
                for (round, steps) in [5, 5, 1, 7, 5, 13].into_iter().enumerate() {
                    // Some rounds move the threshold (to 0, 0.7 and -0.2).
                    let p = NetParams {
                        network_steps: steps,
                        high_spikes: 1 + round % steps.min(4),
                        lif_threshold: [1.0, 1.0, 0.0, 0.7, -0.2, 1.0][round],
                        lif_c: [0.0, 0.0, 0.0, 0.3, 0.0, -0.1][round],
                        ..NetParams::default()
                    };
                    let init = InitSpec {
                        hidden,
                        connection_prob: [1.0, 0.8, 0.5, 0.3][round % 4],
                    };
                    let mut net = Spiking::random(n_in, &init, &p, &mut rng);
                    if round % 2 == 1 {
                        net.mutate(&p, &mut rng);
                    }
                    let mut reference = Reference::new(net.genome());
                    for call in 0..12 {
                        let x = test_input(&mut rng, n_in, call % 5 == 4);
                        let got = net.activate(&x, &p);
                        let want = reference.activate(&x, &p);
                        assert_eq!(got, want, "h={hidden} n_in={n_in} round={round}");
                        let (m_in, m_hidden, m_out) = net.potentials();
                        assert_eq!(bits(m_in), bits(&reference.m_in));
                        assert_eq!(bits(m_hidden), bits(&reference.m_hidden));
                        assert_eq!(bits(m_out), bits(&reference.m_out));
                        let masks = net.prev_masks();
                        let prev: Vec<bool> = masks.iter().map(|&s| s == u64::MAX).collect();
                        assert_eq!(prev, reference.prev);
                        assert!(masks.iter().all(|&s| s == 0 || s == u64::MAX));
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 16 * 5 * 6 * 12);
    }

    #[test]
    fn mutation_resets_state() {
        let mut rng = rng_from_seed(11);
        let p = NetParams::default();
        let mut net = Spiking::random(2, &InitSpec::default(), &p, &mut rng);
        net.activate(&[0.5, 0.5], &p);
        net.mutate(&p, &mut rng);
        let (m_in, m_hidden, m_out) = net.potentials();
        assert!(m_in.iter().chain(m_hidden).chain(m_out).all(|&m| m == 0.0));
        assert!(net.prev_masks().iter().all(|&s| s == 0));
    }

    /// The trace's outputs, spike counts and final potentials are those of
    /// `activate`, for small and large hidden layers, with and without
    /// persistent state; the traced network is untouched.
    #[test]
    fn trace_agrees_with_activate() {
        let mut rng = rng_from_seed(11);
        let mut spiked = [false; 2];
        for (h, persist) in [(1, true), (3, false), (5, true), (20, true)] {
            let mut net = Spiking::from_parts(
                2,
                (0..h).map(|j| if j % 3 == 2 { I } else { E }).collect(),
                (0..2 * h).map(|_| Some(rng.gen_range(0.0..1.0))).collect(),
                (0..h * h).map(|_| Some(rng.gen_range(0.0..1.0))).collect(),
                (0..3 * h).map(|_| Some(rng.gen_range(0.0..1.0))).collect(),
                rates(),
            )
            .unwrap();
            let params = NetParams {
                persist_state: persist,
                ..NetParams::default()
            };
            for input in [[0.9, 0.1], [0.3, 0.7], [1.0, 1.0]] {
                let before = net.clone();
                let t = net.trace_activation(&input, &params);
                assert_eq!(bits(net.potentials().1), bits(before.potentials().1));
                assert_eq!(t.hidden_spikes.len(), params.network_steps);
                let got = net.activate(&input, &params);
                assert_eq!(t.activation, got, "h = {h}");
                let (m_in, m_h, m_out) = net.potentials();
                let last = params.network_steps - 1;
                assert_eq!(bits(m_in), bits(&t.input_potential[last]));
                assert_eq!(bits(m_h), bits(&t.hidden_potential[last]));
                assert_eq!(bits(m_out), bits(&t.output_potential[last]));
                assert_eq!(t.hidden_spikes[last].len(), h);
                for spikes in &t.input_spikes {
                    assert_eq!(spikes.len(), 2);
                }
                spiked[0] |= t.hidden_spikes.iter().flatten().any(|&s| s);
                spiked[1] |= t.output_spikes.iter().flatten().any(|&s| s);
            }
        }
        assert_eq!(spiked, [true, true], "the cases exercise no spikes");
    }
}
