//! The feed-forward sigmoid MLP classifier network (the paper's baseline).

use super::genome::{GenomeError, GenomeKind, MAX_OUTPUTS, OUTPUTS};
use super::*;
use crate::prefetch::{prefetch, prefetch_ref, with_prefetch, Ahead, Stage};

/// A stateless feed-forward MLP classifier (paper, Experiment 2: "MLP TCS").
///
/// Hidden neuron `j`: `h_j = sigmoid(bias_j + sum_i w_ij x_i)` over enabled
/// input sites; output `o`: `y_o = sigmoid(bias_o + sum_j w_jo h_j)`; an
/// output is high when `y_o > params.mlp_high`. Weights are in `[-1, 1]`,
/// biases in `[0, 1]`; there are no hidden->hidden sites. `sigmoid` is the
/// logistic function `1 / (1 + e^-z)`. Serialisation stores the [`Genome`].
#[derive(Clone, Debug, Deserialize)]
#[serde(try_from = "Genome")]
pub struct Mlp {
    genome: Genome,
    n_in: usize,
    /// Hidden neurons.
    h: usize,
    /// The weights and the hidden layer's scratch in one block, in this
    /// order: the effective input weights, one row of
    /// `max(n_in, 1)` per hidden neuron (`0` for an empty site), the
    /// hidden biases (`h`), the effective hidden weights, one row of `h`
    /// per output, and the hidden activations of the current input (`h`).
    /// \[M\] and \[A\] read every network once per agent step, and one
    /// block is fewer cache lines and pointers to follow than a vector per
    /// part.
    buf: Box<[f64]>,
    /// Output biases, the first `n_out` used.
    b_out: [f64; MAX_OUTPUTS],
    /// Output neurons (the action bits and "don't match"; the paper: 3).
    n_out: usize,
    /// Scratch: output activations of the current input, the first `n_out` used.
    y: [f64; MAX_OUTPUTS],
}

#[inline(always)]
fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// `sigmoid(z) > 0.5` (the paper's threshold), computing the exponential
/// only for `|z| < 1e-6`. Exact: for `z >= 1e-6`, `exp(-z)` (within 1 ulp)
/// is below `1 - 9.9e-7`, so `1 + e^-z` rounds below `2 - 9.8e-7` and its
/// reciprocal above `0.5`; symmetrically for `z <= -1e-6`; and a NaN takes
/// the exact test.
#[inline(always)]
fn sigmoid_above_half(z: f64) -> bool {
    const SURE: f64 = 1e-6;
    if z >= SURE {
        true
    } else if z <= -SURE {
        false
    } else {
        sigmoid(z) > 0.5
    }
}

/// The parts of an MLP's `buf` (see the field), in its order, for rows of
/// `row` input weights, `h` hidden neurons and `n_out` outputs: the input
/// weights, the hidden biases, the hidden weights and the activations.
#[inline(always)]
fn parts(
    buf: &mut [f64],
    row: usize,
    h: usize,
    n_out: usize,
) -> (&[f64], &[f64], &[f64], &mut [f64]) {
    let (w_hidden, rest) = buf.split_at_mut(h * row);
    let (b_hidden, rest) = rest.split_at_mut(h);
    let (w_out, act) = rest.split_at_mut(n_out * h);
    (w_hidden, b_hidden, w_out, act)
}

#[inline(always)]
fn dot(w: &[f64], x: &[f64]) -> f64 {
    w.iter().zip(x).fold(0.0, |acc, (w, x)| acc + w * x)
}

genome_backed!(Mlp, GenomeKind::Mlp, "not an MLP genome");

impl Mlp {
    /// An MLP from explicit parts, validated; see [`Genome::mlp`] for the layout.
    pub fn from_parts(
        n_in: usize,
        input_hidden: Vec<Option<f64>>,
        hidden_output: Vec<Option<f64>>,
        hidden_bias: Vec<f64>,
        output_bias: [f64; OUTPUTS],
        rates: Rates,
    ) -> Result<Self, GenomeError> {
        Genome::mlp(
            n_in,
            input_hidden,
            hidden_output,
            hidden_bias,
            output_bias,
            rates,
        )
        .map(Self::build)
    }

    /// The three output activations (in `(0, 1)`) for `input` of a network
    /// with the paper's two action bits.
    ///
    /// # Panics
    /// If `input.len() != self.n_inputs()`, or if the network has another
    /// number of outputs (see [`all_outputs`](Self::all_outputs)).
    pub fn outputs(&mut self, input: &[f64]) -> [f64; OUTPUTS] {
        assert_eq!(self.n_out, OUTPUTS, "outputs() is for three outputs");
        let y = self.all_outputs(input);
        [y[0], y[1], y[2]]
    }

    /// The output activations (in `(0, 1)`) for `input`: the action bits',
    /// then "don't match".
    ///
    /// # Panics
    /// If `input.len() != self.n_inputs()`.
    pub fn all_outputs(&mut self, input: &[f64]) -> &[f64] {
        let y = self.output_sums(input);
        for y in y.iter_mut() {
            *y = sigmoid(*y);
        }
        y
    }

    /// The output neurons' summed inputs `z_o` (before the sigmoid) for
    /// `input`, the hidden activations left in the scratch.
    fn output_sums(&mut self, input: &[f64]) -> &mut [f64] {
        assert_eq!(input.len(), self.n_in, "input length");
        // Both tasks of the paper have two inputs and three outputs: a
        // copy for each hidden layer size up to 16, whose sums are
        // unrolled; the same sums in the same order.
        if input.len() == 2 && self.n_out == OUTPUTS {
            by_hidden_size!(self.h, H => self.output_sums_fixed::<2, H>(input),
                _ => self.output_sums_any(input))
        } else {
            self.output_sums_any(input)
        }
    }

    /// [`output_sums`](Self::output_sums) for a network of `NI > 0`
    /// inputs, `H` hidden neurons and [`OUTPUTS`] outputs. (Inlined: the
    /// sixteen copies make `output_sums` a few kilobytes of code.)
    #[inline(always)]
    fn output_sums_fixed<const NI: usize, const H: usize>(&mut self, input: &[f64]) -> &mut [f64] {
        const { assert!(NI > 0, "the layout of no inputs differs") };
        debug_assert_eq!((self.n_in, self.h, self.n_out), (NI, H, OUTPUTS));
        let input: &[f64; NI] = input.try_into().expect("NI inputs");
        let (w_hidden, b_hidden, w_out, act) = parts(&mut self.buf, NI, H, OUTPUTS);
        let act: &mut [f64; H] = (&mut act[..H]).try_into().expect("H activations");
        for j in 0..H {
            act[j] = sigmoid(b_hidden[j] + dot(&w_hidden[j * NI..][..NI], input));
        }
        let y = &mut self.y[..OUTPUTS];
        for o in 0..OUTPUTS {
            y[o] = self.b_out[o] + dot(&w_out[o * H..][..H], act);
        }
        y
    }

    /// [`output_sums`](Self::output_sums) for any sizes.
    fn output_sums_any(&mut self, input: &[f64]) -> &mut [f64] {
        let (n_in, h, n_out) = (self.n_in, self.h, self.n_out);
        let (w_hidden, b_hidden, w_out, act) = parts(&mut self.buf, n_in.max(1), h, n_out);
        for ((row, b), a) in w_hidden
            .chunks_exact(n_in.max(1))
            .zip(b_hidden)
            .zip(&mut *act)
        {
            *a = sigmoid(b + dot(row, input));
        }
        let y = &mut self.y[..n_out];
        for ((row, b), y) in w_out.chunks_exact(h).zip(&self.b_out).zip(&mut *y) {
            *y = b + dot(row, act);
        }
        y
    }

    fn build(genome: Genome) -> Self {
        let n_in = genome.n_in();
        let h = genome.hidden();
        let n_out = genome.outputs();
        let w = |s: &Option<f64>| s.unwrap_or(0.0);
        let mut buf = Vec::with_capacity(h * (n_in.max(1) + 2 + n_out));
        if n_in == 0 {
            // One zero "row" per neuron, so the row iterator still yields h rows.
            buf.resize(h, 0.0);
        } else {
            buf.extend(genome.input_hidden().iter().map(w));
        }
        buf.extend_from_slice(genome.hidden_bias());
        buf.extend(genome.hidden_output().iter().map(w));
        buf.resize(buf.len() + h, 0.0);
        let mut b_out = [0.0; MAX_OUTPUTS];
        b_out[..n_out].copy_from_slice(genome.output_bias());
        Mlp {
            genome,
            n_in,
            h,
            buf: buf.into_boxed_slice(),
            b_out,
            n_out,
            y: [0.0; MAX_OUTPUTS],
        }
    }
}

impl Network for Mlp {
    const KIND: &'static str = "mlp";

    /// A no-op: an MLP has no state.
    fn reset(&mut self) {}

    /// # Panics
    /// If `input.len() != self.n_inputs()`.
    fn activate(&mut self, input: &[f64], params: &NetParams) -> Activation {
        let high = params.mlp_high;
        let above = |z: f64| {
            if high == 0.5 {
                sigmoid_above_half(z)
            } else {
                sigmoid(z) > high
            }
        };
        let (dont_match, bits) = self
            .output_sums(input)
            .split_last()
            .expect("a don't-match output");
        let bits = bits
            .iter()
            .enumerate()
            .fold(0u8, |b, (i, &z)| b | (u8::from(above(z)) << i));
        Activation::from_bits(bits, above(*dont_match))
    }

    /// One at a time, as the default does, asking the CPU for each
    /// network's weights some networks ahead of their use in a population
    /// of `prefetch::MIN_ITEMS` or more (a hint, which changes no result).
    fn activate_all<T>(
        items: &mut [T],
        input: &[f64],
        params: &NetParams,
        net: impl Fn(&mut T) -> &mut Self,
        done: impl FnMut(&mut T, Activation),
    ) {
        let n = items.len();
        activate_each(items, 0..n, input, params, net, done);
    }

    /// As [`activate_all`](Self::activate_all), over `set`.
    fn activate_set<T>(
        items: &mut [T],
        set: &[usize],
        input: &[f64],
        params: &NetParams,
        net: impl Fn(&mut T) -> &mut Self,
        done: impl FnMut(&mut T, Activation),
    ) {
        activate_each(items, set.iter().copied(), input, params, net, done);
    }

    genome_network_methods!(GenomeKind::Mlp);
}

/// The items of `items` at the indices `which`, activated in that order,
/// prefetching in large populations.
fn activate_each<T>(
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Mlp,
    done: impl FnMut(&mut T, Activation),
) {
    with_prefetch!(items.len(), P => activate_ahead::<T, P>(items, which, input, params, net, done));
}

/// [`activate_each`], prefetching if `PREFETCH`: each network's buffer
/// address, then its buffer.
fn activate_ahead<T, const PREFETCH: bool>(
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Mlp,
    mut done: impl FnMut(&mut T, Activation),
) {
    let mut which = Ahead::<_, PREFETCH>::new(which);
    while let Some(i) = which.next(|j, stage| match stage {
        Stage::Far => prefetch_ref(&net(&mut items[j]).buf),
        Stage::Near => prefetch(&net(&mut items[j]).buf),
    }) {
        let item = &mut items[i];
        let a = net(item).activate(input, params);
        done(item, a);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    /// The loop that prefetches (taken for populations of
    /// `prefetch::MIN_ITEMS` and more) gives the activations of the one that does not, in the
    /// same order, on a set out of order with one index twice.
    #[test]
    fn prefetching_changes_nothing() {
        let mut rng = rng_from_seed(0x3f1);
        let p = NetParams::default();
        let mut nets: Vec<Mlp> = (0..90)
            .map(|k| {
                let init = InitSpec {
                    hidden: 1 + k % 9,
                    connection_prob: 0.7,
                };
                Mlp::random(2, &init, &p, &mut rng)
            })
            .collect();
        let mut set: Vec<usize> = (0..90).rev().step_by(2).collect();
        set.push(7);
        /// The activations of `nets` at `set`, in order, through the loop
        /// with or without prefetching.
        fn run<const PREFETCH: bool>(
            nets: &mut [Mlp],
            set: &[usize],
            x: &[f64],
            p: &NetParams,
        ) -> Vec<(usize, Activation)> {
            let mut got = Vec::new();
            let mut tagged: Vec<(usize, &mut Mlp)> = nets.iter_mut().enumerate().collect();
            activate_ahead::<_, PREFETCH>(
                &mut tagged,
                set.iter().copied(),
                x,
                p,
                |t| &mut *t.1,
                |t, a| got.push((t.0, a)),
            );
            got
        }
        for x in [[0.1, 0.9], [0.5, 0.5], [0.97, 0.02]] {
            let got = [
                run::<false>(&mut nets, &set, &x, &p),
                run::<true>(&mut nets, &set, &x, &p),
            ];
            assert_eq!(got[0].len(), set.len());
            assert_eq!(got[0], got[1]);
        }
    }

    /// The shortcut gives the sigmoid's own answer everywhere: near the cut
    /// at 1e-6 on both sides, at zeros, infinities and NaN, and on a
    /// spread of random sums.
    #[test]
    fn sigmoid_above_half_is_the_sigmoid_test() {
        let mut rng = rng_from_seed(0x51);
        let mut zs = vec![
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
        ];
        for k in -200..=200 {
            let d = f64::from(k) * 1e-9;
            zs.extend([1e-6 + d, -1e-6 + d, d, 1e-300 * f64::from(k)]);
        }
        for e in -30..0 {
            zs.extend([10f64.powi(e), -(10f64.powi(e))]);
        }
        zs.extend((0..20000).map(|_| rng.gen_range(-40.0..40.0)));
        zs.extend((0..20000).map(|_| rng.gen_range(-1e-5..1e-5)));
        for z in zs {
            assert_eq!(sigmoid_above_half(z), sigmoid(z) > 0.5, "z = {z:e}");
        }
    }

    /// The copies for two inputs and each hidden layer size give the
    /// general loop's sums bit for bit: sizes 1 to 18 (past the last
    /// copy), full and sparse, mutated, at inputs inside and outside
    /// `[0, 1]`.
    #[test]
    fn fixed_sizes_match_the_general_sums() {
        let mut rng = rng_from_seed(0xf1);
        let p = NetParams::default();
        let bits = |y: &[f64]| y.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for hidden in 1..=18 {
            for connection_prob in [1.0, 0.5] {
                let init = InitSpec {
                    hidden,
                    connection_prob,
                };
                let mut net = Mlp::random(2, &init, &p, &mut rng);
                for k in 0..30 {
                    if k % 10 == 9 {
                        net.mutate(&p, &mut rng);
                    }
                    let x = [rng.gen_range(-1.0..2.0), rng.gen_range(-1.0..2.0)];
                    let fast = by_hidden_size!(net.h, H => bits(net.output_sums_fixed::<2, H>(&x)),
                        _ => continue);
                    let general = bits(net.output_sums_any(&x));
                    assert_eq!(fast, general, "{} hidden, input {x:?}", net.h);
                }
            }
        }
    }

    #[test]
    fn hand_computed_outputs() {
        // 2 inputs, 2 hidden. h0 = s(0.1 + 0.5 x0 - 1.0 x1), h1 = s(0.2 + 0.3 x1)
        // (the site from input 0 to hidden 1 is empty).
        let mut net = Mlp::from_parts(
            2,
            vec![Some(0.5), Some(-1.0), None, Some(0.3)],
            vec![Some(1.0), Some(-1.0), None, Some(0.5), Some(-0.2), None],
            vec![0.1, 0.2],
            [0.0, 0.4, 1.0],
            rates(),
        )
        .unwrap();
        let s = |z: f64| 1.0 / (1.0 + (-z).exp());
        let x = [0.6, 0.8];
        let h0 = s(0.1 + 0.5 * 0.6 - 0.8);
        let h1 = s(0.2 + 0.3 * 0.8);
        let y = [s(h0 - h1), s(0.4 + 0.5 * h1), s(1.0 - 0.2 * h0)];
        let got = net.outputs(&x);
        for (g, e) in got.iter().zip(y) {
            assert!((g - e).abs() < 1e-12, "{got:?} vs {y:?}");
        }
        // y0 = s(h0 - h1) < 0.5 since h0 < h1; y1, y2 > 0.5.
        let act = net.activate(&x, &NetParams::default());
        assert_eq!(
            act,
            Activation {
                out1: false,
                out2: true,
                dont_match: true,
                extra: 0
            }
        );
    }

    #[test]
    fn threshold_is_strict() {
        // No connections, zero output biases: every output is exactly 0.5.
        let mut net =
            Mlp::from_parts(1, vec![None], vec![None; 3], vec![0.0], [0.0; 3], rates()).unwrap();
        assert_eq!(net.outputs(&[1.0]), [0.5; 3]);
        assert_eq!(
            net.activate(&[1.0], &NetParams::default()),
            Activation::default()
        );
    }

    #[test]
    fn stateless_and_round_trips() {
        let mut rng = rng_from_seed(5);
        let p = NetParams::default();
        let init = InitSpec {
            hidden: 3,
            connection_prob: 0.5,
        };
        let mut net = Mlp::random(3, &init, &p, &mut rng);
        let x = [0.1, 0.5, 0.9];
        let first = net.outputs(&x);
        net.outputs(&[0.9, 0.9, 0.9]);
        assert_eq!(net.outputs(&x), first);
        let json = serde_json::to_string(&net).unwrap();
        let mut back: Mlp = serde_json::from_str(&json).unwrap();
        assert!(back.same_genome(&net));
        assert_eq!(back.outputs(&x), first);
        let spiking = Spiking::random(3, &init, &p, &mut rng);
        let json = serde_json::to_string(&spiking).unwrap();
        assert!(serde_json::from_str::<Mlp>(&json).is_err());
    }

    #[test]
    fn zero_inputs_still_work() {
        let mut rng = rng_from_seed(6);
        let p = NetParams::default();
        let mut net = Mlp::random(0, &InitSpec::default(), &p, &mut rng);
        net.activate(&[], &p);
        assert_eq!(net.stats().sites, 3);
    }
}
