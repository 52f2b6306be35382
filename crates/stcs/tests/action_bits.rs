//! Networks with `k` action bits (`NetParams::action_bits`): shape,
//! mutation, serialisation, and activations that agree with the paper's
//! three-output networks (whose spiking kernels are specialised) output by
//! output.

use rand::Rng;
use stcs::env::{bits_for_actions, check_action_bits, decode_binary};
use stcs::net::{
    Activation, Genome, GenomeError, GenomeKind, GenomeParts, InitSpec, InputCoding, Mlp,
    NetParams, Network, Spiking, MAX_ACTION_BITS,
};
use stcs::rng::rng_from_seed;

fn params(action_bits: usize) -> NetParams {
    NetParams {
        action_bits,
        ..NetParams::default()
    }
}

fn parts(g: &Genome) -> GenomeParts {
    GenomeParts {
        kind: g.kind(),
        n_in: g.n_in(),
        action_bits: g.action_bits(),
        neurons: g.neurons().to_vec(),
        input_hidden: g.input_hidden().to_vec(),
        hidden_hidden: g.hidden_hidden().to_vec(),
        hidden_output: g.hidden_output().to_vec(),
        hidden_bias: g.hidden_bias().to_vec(),
        output_bias: g.output_bias().to_vec(),
        rates: g.rates(),
    }
}

/// Every shape invariant of a genome with `k` action bits.
fn check_shape(g: &Genome, n_in: usize, k: usize) {
    let h = g.hidden();
    assert_eq!((g.n_in(), g.action_bits(), g.outputs()), (n_in, k, k + 1));
    assert_eq!(g.hidden_output().len(), (k + 1) * h);
    let rec = if g.kind() == GenomeKind::Spiking {
        h * h
    } else {
        0
    };
    assert_eq!(g.stats().sites, n_in * h + rec + (k + 1) * h);
    let bias = if g.kind() == GenomeKind::Mlp {
        k + 1
    } else {
        0
    };
    assert_eq!(g.output_bias().len(), bias);
}

/// Random, mutated and round-tripped networks keep `k` action outputs and
/// stay valid; the serialised genome names `action_bits` unless it is the
/// paper's 2, so the paper's genomes read and write as before.
fn shapes_and_round_trips<N: Network>(genome: impl Fn(&N) -> &Genome) {
    let mut rng = rng_from_seed(3);
    for k in 1..=MAX_ACTION_BITS {
        let p = params(k);
        for n_in in [0, 1, 3] {
            let init = InitSpec {
                hidden: 1 + k % 3,
                connection_prob: 0.7,
            };
            let mut net = N::random(n_in, &init, &p, &mut rng);
            check_shape(genome(&net), n_in, k);
            for _ in 0..30 {
                net.mutate(&p, &mut rng);
                check_shape(genome(&net), n_in, k);
                assert_eq!(net.action_bits(), k);
            }
            let json = serde_json::to_string(&net).unwrap();
            assert_eq!(json.contains("\"action_bits\""), k != 2, "{json}");
            let mut back: N = serde_json::from_str(&json).unwrap();
            assert!(back.same_genome(&net));
            let x: Vec<f64> = (0..n_in).map(|_| rng.gen()).collect();
            net.reset();
            assert_eq!(back.activate(&x, &p), net.activate(&x, &p));
        }
    }
}

#[test]
fn spiking_shapes_and_round_trips() {
    shapes_and_round_trips::<Spiking>(Spiking::genome);
}

#[test]
fn mlp_shapes_and_round_trips() {
    shapes_and_round_trips::<Mlp>(Mlp::genome);
}

#[test]
fn a_wrong_output_count_is_refused() {
    let mut rng = rng_from_seed(4);
    let net = Spiking::random(2, &InitSpec::default(), &params(3), &mut rng);
    let g = net.genome();
    // Three action bits need four rows of hidden->output sites.
    let short = GenomeParts {
        hidden_output: g.hidden_output()[..3 * g.hidden()].to_vec(),
        ..parts(g)
    };
    assert!(matches!(
        Genome::from_parts(short),
        Err(GenomeError::Length {
            part: "hidden_output",
            ..
        })
    ));
    for bad in [0, MAX_ACTION_BITS + 1] {
        let e = Genome::from_parts(GenomeParts {
            action_bits: bad,
            ..parts(g)
        })
        .unwrap_err();
        assert_eq!(e, GenomeError::ActionBits(bad));
        assert_eq!(
            e.to_string(),
            format!("action_bits = {bad} is out of range: allowed [1, 8]")
        );
    }
    // A serialised three-bit genome with its count removed reads as two
    // bits, and then its four output rows are one too many.
    let json = serde_json::to_string(&net).unwrap();
    assert!(json.contains("\"action_bits\":3,"));
    let old = json.replace("\"action_bits\":3,", "");
    let e = serde_json::from_str::<Spiking>(&old)
        .unwrap_err()
        .to_string();
    assert!(e.contains("hidden_output has 4 entries, expected 3"), "{e}");
}

/// `net3` (the paper's three outputs) and `netk` (the same genome with the
/// outputs `rows` of `k + 1`: the action bits 1 and 2 and "don't match"
/// at `rows`, random extra outputs elsewhere) agree output by output.
fn widened(g: &Genome, k: usize, rng: &mut impl Rng) -> (Genome, [usize; 3]) {
    assert_eq!(g.action_bits(), 2);
    let h = g.hidden();
    let rows = [0, 1, k];
    let (low, high) = g.kind().weight_range();
    let mut hidden_output = Vec::new();
    let mut output_bias = Vec::new();
    for o in 0..=k {
        match rows.iter().position(|&r| r == o) {
            Some(i) => {
                hidden_output.extend_from_slice(&g.hidden_output()[i * h..(i + 1) * h]);
                output_bias.extend(g.output_bias().get(i));
            }
            None => {
                hidden_output.extend((0..h).map(|_| Some(low + (high - low) * rng.gen::<f64>())));
                if g.kind() == GenomeKind::Mlp {
                    output_bias.push(rng.gen());
                }
            }
        }
    }
    let wide = Genome::from_parts(GenomeParts {
        action_bits: k,
        hidden_output,
        output_bias,
        ..parts(g)
    })
    .unwrap();
    (wide, rows)
}

fn same_outputs(a3: Activation, ak: Activation, k: usize) {
    assert_eq!(
        (a3.out1, a3.out2, a3.dont_match),
        (ak.bit(0), ak.bit(1), ak.dont_match)
    );
    assert_eq!(
        u16::from(ak.bits()) >> k,
        0,
        "no bits beyond the network's {k}"
    );
}

/// Spiking: the fixed-size kernels and the lane kernels (three outputs)
/// against the general path (`k + 1` outputs), hidden layers of 1 to 20
/// (beyond the kernels' 16), both input codings; membrane potentials of
/// the input and hidden neurons agree bit for bit, and so do the shared
/// outputs'.
#[test]
fn spiking_outputs_agree_with_the_three_output_kernels() {
    let mut rng = rng_from_seed(11);
    for coding in [InputCoding::Neurons, InputCoding::Currents] {
        let p = NetParams {
            input_coding: coding,
            ..NetParams::default()
        };
        for hidden in [1, 2, 5, 16, 17, 20] {
            for k in [3, 4, 8] {
                let init = InitSpec {
                    hidden,
                    connection_prob: 0.8,
                };
                let mut n3 = Spiking::random(2, &init, &p, &mut rng);
                let (wide, rows) = widened(n3.genome(), k, &mut rng);
                let mut nk = Spiking::try_from(wide).unwrap();
                // Eight copies of the pair through activate_all (the lane
                // kernels for n3) and one of each through activate.
                let mut batch: Vec<(usize, Spiking)> = (0..8)
                    .map(|i| (i, if i % 2 == 0 { n3.clone() } else { nk.clone() }))
                    .collect();
                for _ in 0..15 {
                    let x = [rng.gen::<f64>(), rng.gen::<f64>()];
                    let a3 = n3.activate(&x, &p);
                    let ak = nk.activate(&x, &p);
                    same_outputs(a3, ak, k);
                    let (i3, h3, o3) = n3.potentials();
                    let (ik, hk, ok) = nk.potentials();
                    assert_eq!((i3, h3), (ik, hk));
                    for (i, &r) in rows.iter().enumerate() {
                        assert_eq!(o3[i].to_bits(), ok[r].to_bits());
                    }
                    let mut got = [None; 8];
                    Spiking::activate_all(
                        &mut batch,
                        &x,
                        &p,
                        |t| &mut t.1,
                        |t, a| got[t.0] = Some(a),
                    );
                    for (i, a) in got.iter().enumerate() {
                        assert_eq!(*a, Some(if i % 2 == 0 { a3 } else { ak }));
                    }
                }
                // The trace runs the same dynamics.
                let x = [0.3, 0.8];
                let t = nk.trace_activation(&x, &p);
                assert_eq!(t.activation, nk.clone().activate(&x, &p));
                assert!(t.output_spikes.iter().all(|s| s.len() == k + 1));
            }
        }
    }
}

#[test]
fn mlp_outputs_agree_with_three_outputs() {
    let mut rng = rng_from_seed(12);
    let p = NetParams::default();
    for hidden in [1, 3, 7] {
        for k in [1, 3, 8] {
            let init = InitSpec {
                hidden,
                connection_prob: 0.8,
            };
            let mut n3 = Mlp::random(2, &init, &p, &mut rng);
            if k == 1 {
                // One action bit: outputs 1 and "don't match" of n3.
                let g = n3.genome();
                let h = g.hidden();
                let mut ho = g.hidden_output()[..h].to_vec();
                ho.extend_from_slice(&g.hidden_output()[2 * h..]);
                let b = g.output_bias();
                let one = Genome::from_parts(GenomeParts {
                    action_bits: 1,
                    hidden_output: ho,
                    output_bias: vec![b[0], b[2]],
                    ..parts(g)
                })
                .unwrap();
                let mut n1 = Mlp::try_from(one).unwrap();
                for _ in 0..10 {
                    let x = [rng.gen::<f64>(), rng.gen::<f64>()];
                    let y3 = n3.outputs(&x);
                    assert_eq!(n1.all_outputs(&x), &[y3[0], y3[2]]);
                    let (a3, a1) = (n3.activate(&x, &p), n1.activate(&x, &p));
                    assert_eq!(
                        (a1.out1, a1.out2, a1.dont_match),
                        (a3.out1, false, a3.dont_match)
                    );
                }
                continue;
            }
            let (wide, rows) = widened(n3.genome(), k, &mut rng);
            let mut nk = Mlp::try_from(wide).unwrap();
            for _ in 0..10 {
                let x = [rng.gen::<f64>(), rng.gen::<f64>()];
                let y3 = n3.outputs(&x);
                let yk = nk.all_outputs(&x).to_vec();
                assert_eq!(yk.len(), k + 1);
                for (i, &r) in rows.iter().enumerate() {
                    assert_eq!(y3[i].to_bits(), yk[r].to_bits());
                }
                same_outputs(n3.activate(&x, &p), nk.activate(&x, &p), k);
            }
        }
    }
}

#[test]
fn codes_and_binary_decoding() {
    // Output 1 is the most significant bit.
    let a = Activation::from_bits(0b011, false); // outputs 1 and 2 high
    assert!(a.out1 && a.out2 && a.extra == 0);
    assert_eq!((a.code(1), a.code(2), a.code(3)), (1, 3, 6));
    let b = Activation::from_bits(0b1_0100, true); // outputs 3 and 5 high
    assert_eq!(
        (b.out1, b.out2, b.extra, b.dont_match),
        (false, false, 0b101, true)
    );
    assert_eq!(b.bits(), 0b1_0100);
    assert_eq!((b.code(3), b.code(5)), (0b001, 0b00101));
    assert!(b.bit(2) && b.bit(4) && !b.bit(3) && !b.bit(8));
    // The paper's two bits: 2 * out1 + out2.
    for bits in 0..4u8 {
        let a = Activation::from_bits(bits, false);
        assert_eq!(a.code(2), 2 * usize::from(a.out1) + usize::from(a.out2));
        assert_eq!(decode_binary(a, 2, 4), Some(a.code(2)));
    }
    // Six actions in three bits: codes 6 and 7 advocate nothing, every
    // action has exactly one code.
    let decoded: Vec<Option<usize>> = (0..8u8)
        .map(|bits| decode_binary(Activation::from_bits(bits, false), 3, 6))
        .collect();
    let mut actions: Vec<usize> = decoded.iter().flatten().copied().collect();
    actions.sort_unstable();
    assert_eq!(actions, [0, 1, 2, 3, 4, 5]);
    assert_eq!(decoded.iter().filter(|d| d.is_none()).count(), 2);
    // The serialised form of the paper's activations is unchanged.
    let json = serde_json::to_string(&Activation::from_bits(3, true)).unwrap();
    assert_eq!(json, r#"{"out1":true,"out2":true,"dont_match":true}"#);
    let back: Activation = serde_json::from_str(&json).unwrap();
    assert_eq!(back.extra, 0);
}

#[test]
fn bits_for_actions_and_their_check() {
    let want = [
        (1, 1),
        (2, 1),
        (3, 2),
        (4, 2),
        (5, 3),
        (8, 3),
        (9, 4),
        (256, 8),
        (257, 9),
    ];
    for (n, k) in want {
        assert_eq!(bits_for_actions(n), k, "{n} actions");
        assert!(check_action_bits(k, n).is_ok());
        if k > 1 {
            assert!(check_action_bits(k - 1, n).is_err());
        }
    }
    assert_eq!(
        check_action_bits(2, 6).unwrap_err(),
        "engine.net.action_bits = 2 names at most 4 actions, but the environment has 6: set \
         engine.net.action_bits to at least 3 (allowed 1 to 8)"
    );
}
