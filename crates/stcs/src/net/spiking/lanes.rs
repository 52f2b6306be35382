//! Several spiking networks evaluated together: match-set formation's
//! kernel.
//!
//! One network's `activate` is a chain of dependent floating-point steps,
//! and a scalar kernel issues one operation of that chain at a time. Here
//! [`LANES`] networks with the same hidden layer size run in lock step:
//! every potential, current and spike mask is an array with one lane per
//! network, so each operation is written once for all lanes and the
//! compiler turns it into vector instructions.
//!
//! Every lane adds the same terms as `Spiking::run_fixed`, in the same
//! order (inputs ascending, then hidden neurons ascending, from `+0.0`), and
//! updates each neuron with [`Lif::step_lanes`], which gives the same bits
//! as the scalar `Lif::step`; so each network's outputs and new state are
//! bit for bit those of [`Network::activate`]. The networks left in a queue
//! that never filled, those with more than [`MAX_HIDDEN`] hidden neurons,
//! tasks with more than [`MAX_INPUTS`] inputs, input currents
//! (`InputCoding::Currents`), and a threshold or reset
//! value of `-0.0` take `activate` itself. Without persistent state
//! (`NetParams::persist_state`) every network is reset before it is
//! queued, as `activate` resets it.
//!
//! The kernel is compiled twice: for the portable x86-64 baseline (SSE2,
//! two lanes per register) and, on x86-64, for AVX2, where one register
//! holds all four lanes and the whole state fits in registers. The AVX2
//! copy runs where the CPU has it ([`Isa::detect`]). Both do the same IEEE
//! operations in the same order (Rust never fuses a multiply and an add),
//! so their results are bit for bit the same; a unit test checks it.

use super::{activation, gate, Lif, Spiking, OUTPUTS};
use crate::net::{Activation, InputCoding, NetParams, Network};

/// Networks per kernel call.
pub(super) const LANES: usize = 4;

/// Largest hidden layer the lane kernels handle.
pub(super) const MAX_HIDDEN: usize = super::MAX_FIXED;

/// Most inputs the lane kernels handle.
pub(super) const MAX_INPUTS: usize = 8;

/// One `f64` per lane.
type Lane = [f64; LANES];

/// One spike mask per lane (all ones = spiked).
type Mask = [u64; LANES];

/// The instruction set a batch runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Isa {
    /// The target's baseline (SSE2 on x86-64).
    Portable,
    /// AVX2, on an x86-64 CPU that has it.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Isa {
    /// The best kernel this CPU runs (the check is cached by `std`).
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
        Isa::Portable
    }
}

/// See [`Network::activate_all`] and [`Network::activate_set`]: the items
/// `which` picks out of `items` are queued by the hidden layer size of
/// their network, and each full queue of [`LANES`] runs as one batch. What
/// is left at the end runs one network at a time. An index that `which`
/// repeats is activated once per occurrence, as by `activate`.
pub(super) fn activate_some<T>(
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Spiking,
    done: impl FnMut(&mut T, Activation),
) {
    activate_some_with(Isa::detect(), items, which, input, params, net, done);
}

/// [`activate_some`] with the kernels compiled for `isa`.
fn activate_some_with<T>(
    isa: Isa,
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Spiking,
    mut done: impl FnMut(&mut T, Activation),
) {
    let one = |item: &mut T, done: &mut _| single(item, input, params, &net, done);
    let negative_zero = |x: f64| x.to_bits() == (-0.0f64).to_bits();
    if input.len() > MAX_INPUTS
        || params.input_coding == InputCoding::Currents
        || negative_zero(params.lif_threshold)
        || negative_zero(params.lif_c)
    {
        which.for_each(|i| one(&mut items[i], &mut done));
        return;
    }
    let lif = Lif::new(params);
    let zero_c = lif.c.to_bits() == 0;
    let steps = params.network_steps;
    let mut queues = [[0usize; LANES]; MAX_HIDDEN];
    let mut lens = [0usize; MAX_HIDDEN];
    for i in which {
        let n = net(&mut items[i]);
        if !params.persist_state {
            // As `activate` does: every activation starts from rest.
            n.reset();
        }
        let h = n.h;
        if h == 0 || h > MAX_HIDDEN || n.n_out != OUTPUTS {
            one(&mut items[i], &mut done);
            continue;
        }
        let q = h - 1;
        queues[q][lens[q]] = i;
        lens[q] += 1;
        if lens[q] < LANES {
            continue;
        }
        lens[q] = 0;
        let Ok(mut batch) = items.get_disjoint_mut(queues[q]) else {
            // A repeated index: one at a time, in order.
            queues[q]
                .iter()
                .for_each(|&i| one(&mut items[i], &mut done));
            continue;
        };
        let nets = batch.each_mut().map(|item| net(item));
        let counts = if zero_c {
            run_h::<true>(isa, h, nets, input, lif, steps)
        } else {
            run_h::<false>(isa, h, nets, input, lif, steps)
        };
        for (item, c) in batch.into_iter().zip(counts) {
            done(item, activation(c, params));
        }
    }
    for (queue, len) in queues.iter().zip(lens) {
        queue[..len]
            .iter()
            .for_each(|&i| one(&mut items[i], &mut done));
    }
}

/// [`run`] for a hidden layer of `h` neurons, 1 to [`MAX_HIDDEN`],
/// compiled for `isa`.
fn run_h<const Z: bool>(
    isa: Isa,
    h: usize,
    nets: [&mut Spiking; LANES],
    input: &[f64],
    lif: Lif,
    steps: usize,
) -> [[u64; OUTPUTS]; LANES] {
    by_hidden_size!(h, H => match isa {
        Isa::Portable => run_portable::<H, Z>(nets, input, lif, steps),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2
        // (`Isa::detect`, or a test that checked the same).
        #[allow(unsafe_code)]
        Isa::Avx2 => unsafe { run_avx2::<H, Z>(nets, input, lif, steps) },
    }, _ => unreachable!("{h} hidden"))
}

/// [`run`] for the target's baseline instruction set.
#[inline(never)]
fn run_portable<const H: usize, const Z: bool>(
    nets: [&mut Spiking; LANES],
    input: &[f64],
    lif: Lif,
    steps: usize,
) -> [[u64; OUTPUTS]; LANES] {
    run::<H, Z>(nets, input, lif, steps)
}

/// [`run`] compiled for AVX2: callable only where the CPU has it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
fn run_avx2<const H: usize, const Z: bool>(
    nets: [&mut Spiking; LANES],
    input: &[f64],
    lif: Lif,
    steps: usize,
) -> [[u64; OUTPUTS]; LANES] {
    run::<H, Z>(nets, input, lif, steps)
}

/// One network on its own.
#[inline(always)]
fn single<T>(
    item: &mut T,
    input: &[f64],
    params: &NetParams,
    net: &impl Fn(&mut T) -> &mut Spiking,
    done: &mut impl FnMut(&mut T, Activation),
) {
    let a = net(item).activate(input, params);
    done(item, a);
}

impl Lif {
    /// [`Lif::step`] in every lane, written with comparisons, which vector
    /// units do in one instruction. For the states this kernel sees it is
    /// the same function bit for bit:
    ///
    /// - `max(x, 0)` is `x` if `x > 0`, else `+0.0` (NaN included). The two
    ///   could differ only at `x = -0.0`, and `x` is `-0.0` only if `m` is,
    ///   which needs the reset value `c` to be `-0.0` (excluded by the caller).
    /// - `v > threshold` is the sign bit of `threshold - v` for finite
    ///   values unless the threshold is `-0.0` (excluded by the caller).
    /// - With `ZERO_C` (`c` is `+0.0`) the reset is `v` with the spiking
    ///   lanes cleared.
    #[inline(always)]
    fn step_lanes<const ZERO_C: bool>(self, m: &mut Lane, i: &Lane) -> Mask {
        let mut mask = [0; LANES];
        for l in 0..LANES {
            let x = m[l] + (i[l] + self.a - self.b * m[l]);
            let v = if x > 0.0 { x } else { 0.0 };
            mask[l] = u64::from(v > self.threshold).wrapping_neg();
            let reset = if ZERO_C {
                0
            } else {
                self.c.to_bits() & mask[l]
            };
            m[l] = f64::from_bits(reset | (v.to_bits() & !mask[l]));
        }
        mask
    }
}

/// `acc += gate(w, s)` in every lane.
#[inline(always)]
fn add_gated(acc: &mut Lane, w: &Lane, s: &Mask) {
    for l in 0..LANES {
        acc[l] += gate(w[l], s[l]);
    }
}

/// `steps` network steps of [`LANES`] networks with `H` hidden neurons
/// each; returns each network's output spike counts. Always inlined, so
/// that each of [`run_portable`] and [`run_avx2`] holds a copy compiled
/// for its instruction set.
#[inline(always)]
fn run<const H: usize, const ZERO_C: bool>(
    mut nets: [&mut Spiking; LANES],
    input: &[f64],
    lif: Lif,
    steps: usize,
) -> [[u64; OUTPUTS]; LANES] {
    let n_in = input.len();
    // Lane-major copies of the weights and the state.
    let mut w_in = [[[0.0; LANES]; H]; MAX_INPUTS];
    let mut w_rec = [[[0.0; LANES]; H]; H];
    let mut w_out = [[[0.0; LANES]; H]; OUTPUTS];
    let mut m_in = [[0.0; LANES]; MAX_INPUTS];
    let mut m_hidden = [[0.0; LANES]; H];
    let mut prev = [[0u64; LANES]; H];
    let mut m_out = [[0.0; LANES]; OUTPUTS];
    for (l, n) in nets.iter_mut().enumerate() {
        debug_assert_eq!((n.h, n.n_in), (H, n_in));
        let p = n.parts_with(H);
        for (i, row) in p.w_in.chunks_exact(H).enumerate() {
            for j in 0..H {
                w_in[i][j][l] = row[j];
            }
            m_in[i][l] = p.m_in[i];
        }
        let rec = &p.w_rec[..H * H];
        let out = &p.w_out[..OUTPUTS * H];
        for j in 0..H {
            for k in 0..H {
                w_rec[j][k][l] = rec[j * H + k];
            }
            m_hidden[j][l] = p.m_hidden[j];
            prev[j][l] = p.s_prev[j].to_bits();
        }
        for o in 0..OUTPUTS {
            for j in 0..H {
                w_out[o][j][l] = out[o * H + j];
            }
            m_out[o][l] = p.m_out[o];
        }
    }
    let mut counts = [[0u64; LANES]; OUTPUTS];
    for _ in 0..steps {
        let mut current = [[0.0; LANES]; H];
        for ((m, &x), w) in m_in.iter_mut().zip(input).zip(&w_in) {
            let s = lif.step_lanes::<ZERO_C>(m, &[x; LANES]);
            for j in 0..H {
                add_gated(&mut current[j], &w[j], &s);
            }
        }
        let mut spikes = [[0u64; LANES]; H];
        for j in 0..H {
            let mut i = current[j];
            for k in 0..H {
                add_gated(&mut i, &w_rec[j][k], &prev[k]);
            }
            spikes[j] = lif.step_lanes::<ZERO_C>(&mut m_hidden[j], &i);
        }
        for o in 0..OUTPUTS {
            let mut i = [0.0; LANES];
            for j in 0..H {
                add_gated(&mut i, &w_out[o][j], &spikes[j]);
            }
            let s = lif.step_lanes::<ZERO_C>(&mut m_out[o], &i);
            for l in 0..LANES {
                counts[o][l] += s[l] & 1;
            }
        }
        prev = spikes;
    }
    let mut out = [[0; OUTPUTS]; LANES];
    for (l, n) in nets.iter_mut().enumerate() {
        let p = n.parts_with(H);
        for (m, lanes) in p.m_in.iter_mut().zip(&m_in) {
            *m = lanes[l];
        }
        for j in 0..H {
            p.m_hidden[j] = m_hidden[j][l];
            p.s_prev[j] = f64::from_bits(prev[j][l]);
        }
        for o in 0..OUTPUTS {
            p.m_out[o] = m_out[o][l];
            out[l][o] = counts[o][l];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::spiking::tests::test_input;
    use crate::net::InitSpec;
    use crate::rng::rng_from_seed;

    fn state_bits(n: &Spiking) -> Vec<u64> {
        let (m_in, m_hidden, m_out) = n.potentials();
        m_in.iter()
            .chain(m_hidden)
            .chain(m_out)
            .map(|m| m.to_bits())
            .chain(n.prev_masks())
            .collect()
    }

    /// A population of mixed hidden sizes (some beyond the lane kernels),
    /// evaluated together and one by one: every network's outputs and
    /// state agree bit for bit after every call.
    #[test]
    fn batches_match_one_at_a_time() {
        let mut rng = rng_from_seed(0x1a7e5);
        for n_in in [0, 1, 2, 3, 6, 8, 9] {
            for (round, steps) in [5, 5, 1, 7, 5].into_iter().enumerate() {
                let p = NetParams {
                    network_steps: steps,
                    high_spikes: 1 + round % steps.min(4),
                    lif_threshold: [1.0, 0.0, 0.7, -0.2, 1.0][round],
                    lif_c: [0.0, 0.0, 0.3, 0.0, -0.1][round],
                    ..NetParams::default()
                };
                let mut nets: Vec<Spiking> = (0..61)
                    .map(|k| {
                        let init = InitSpec {
                            hidden: [1, 2, 3, 2, 1, 3, 4, 9, 5, 6, 7, 8, 3, 12, 16, 17][k % 16],
                            connection_prob: [1.0, 0.8, 0.5, 0.3][k % 4],
                        };
                        let mut n = Spiking::random(n_in, &init, &p, &mut rng);
                        if k % 3 == 0 {
                            n.mutate(&p, &mut rng);
                        }
                        n
                    })
                    .collect();
                let mut alone = nets.clone();
                for call in 0..8 {
                    let x = test_input(&mut rng, n_in, call % 4 == 3);
                    let mut got = vec![None; nets.len()];
                    let mut tagged: Vec<(usize, &mut Spiking)> =
                        nets.iter_mut().enumerate().collect();
                    Spiking::activate_all(
                        &mut tagged,
                        &x,
                        &p,
                        |t| &mut *t.1,
                        |t, a| {
                            assert!(got[t.0].replace(a).is_none(), "{} twice", t.0);
                        },
                    );
                    for (k, (n, a)) in nets.iter().zip(&mut alone).enumerate() {
                        let want = a.activate(&x, &p);
                        assert_eq!(got[k], Some(want), "net {k}, n_in {n_in}, round {round}");
                        assert_eq!(state_bits(n), state_bits(a), "net {k} state");
                    }
                }
            }
        }
    }

    /// The kernels compiled for each instruction set this CPU has give the
    /// same outputs and states bit for bit (on a CPU without AVX2 there is
    /// only the portable one, and nothing to compare).
    #[test]
    fn instruction_sets_agree() {
        let isas = [Isa::Portable, Isa::detect()];
        let mut rng = rng_from_seed(0x15a);
        for n_in in [1, 2, 6] {
            for (steps, c) in [(5, 0.0), (5, 0.25), (3, 0.0)] {
                let p = NetParams {
                    network_steps: steps,
                    lif_c: c,
                    ..NetParams::default()
                };
                let nets: Vec<Spiking> = (0..80)
                    .map(|k| {
                        let init = InitSpec {
                            hidden: 1 + k % MAX_HIDDEN,
                            connection_prob: [1.0, 0.6, 0.3][k % 3],
                        };
                        Spiking::random(n_in, &init, &p, &mut rng)
                    })
                    .collect();
                let mut copies = [nets.clone(), nets];
                for call in 0..6 {
                    let x = test_input(&mut rng, n_in, call % 3 == 2);
                    let mut outputs = [vec![None; 80], vec![None; 80]];
                    for ((isa, nets), got) in isas.iter().zip(&mut copies).zip(&mut outputs) {
                        let mut tagged: Vec<(usize, &mut Spiking)> =
                            nets.iter_mut().enumerate().collect();
                        let n = tagged.len();
                        activate_some_with(
                            *isa,
                            &mut tagged,
                            0..n,
                            &x,
                            &p,
                            |t| &mut *t.1,
                            |t, a| {
                                got[t.0] = Some(a);
                            },
                        );
                    }
                    assert_eq!(
                        outputs[0], outputs[1],
                        "n_in {n_in}, steps {steps}, call {call}"
                    );
                    for (a, b) in copies[0].iter().zip(&copies[1]) {
                        assert_eq!(state_bits(a), state_bits(b), "n_in {n_in}, call {call}");
                    }
                }
            }
        }
    }

    /// `activate_set` on a subset of a population (given out of order, one
    /// index twice) changes exactly the picked networks, as `activate` does,
    /// once per occurrence.
    #[test]
    fn a_set_matches_one_at_a_time() {
        let mut rng = rng_from_seed(0x5e7);
        let p = NetParams::default();
        let mut nets: Vec<Spiking> = (0..40)
            .map(|k| {
                let init = InitSpec {
                    hidden: [1, 2, 3, 1, 17][k % 5],
                    connection_prob: 0.8,
                };
                Spiking::random(2, &init, &p, &mut rng)
            })
            .collect();
        let mut alone = nets.clone();
        let set = [
            31, 2, 7, 12, 17, 22, 27, 3, 8, 13, 18, 23, 28, 33, 38, 5, 0, 25, 5,
        ];
        for call in 0..6 {
            let x = test_input(&mut rng, 2, call % 3 == 2);
            let mut got: Vec<Vec<Activation>> = vec![Vec::new(); nets.len()];
            let mut tagged: Vec<(usize, &mut Spiking)> = nets.iter_mut().enumerate().collect();
            Spiking::activate_set(
                &mut tagged,
                &set,
                &x,
                &p,
                |t| &mut *t.1,
                |t, a| got[t.0].push(a),
            );
            for (k, (n, a)) in nets.iter().zip(&mut alone).enumerate() {
                let want: Vec<Activation> = set
                    .iter()
                    .filter(|&&i| i == k)
                    .map(|_| a.activate(&x, &p))
                    .collect();
                assert_eq!(got[k], want, "net {k}");
                assert_eq!(state_bits(n), state_bits(a), "net {k} state");
            }
        }
    }
}
