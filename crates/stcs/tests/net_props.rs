//! Invariants of both network kinds under any sequence of mutations.

use proptest::prelude::*;
use rand::Rng;
use stcs::net::{Genome, GenomeKind, InitSpec, Mlp, NetParams, Network, Spiking};
use stcs::rng::{rng_from_seed, StcsRng};

/// Access to the genome of either kind, for the checks below.
trait HasGenome: Network {
    fn genome_of(&self) -> &Genome;
}

impl HasGenome for Spiking {
    fn genome_of(&self) -> &Genome {
        self.genome()
    }
}

impl HasGenome for Mlp {
    fn genome_of(&self) -> &Genome {
        self.genome()
    }
}

fn init_spec() -> impl Strategy<Value = InitSpec> {
    (1usize..=6, prop_oneof![Just(1.0), Just(0.5), 0.0..=1.0f64]).prop_map(
        |(hidden, connection_prob)| InitSpec {
            hidden,
            connection_prob,
        },
    )
}

fn net_params() -> impl Strategy<Value = NetParams> {
    (0.0..=0.5f64, 0.0..=1.0f64).prop_map(|(d, p)| NetParams {
        weight_perturbation: d,
        new_neuron_connection_prob: p,
        ..NetParams::default()
    })
}

fn inputs(rng: &mut StcsRng, n_in: usize, count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|_| {
            (0..n_in)
                .map(|_| match rng.gen_range(0..4) {
                    0 => 0.0,
                    1 => 1.0,
                    _ => rng.gen::<f64>(),
                })
                .collect()
        })
        .collect()
}

/// Every structural invariant of a genome after at least one mutation.
fn check_genome(g: &Genome, n_in: usize, params: &NetParams) -> Result<(), TestCaseError> {
    let h = g.hidden();
    prop_assert!(h >= 1);
    prop_assert_eq!(g.n_in(), n_in);
    prop_assert_eq!(g.neurons().len(), h);
    let (low, high) = g.kind().weight_range();
    prop_assert_eq!(g.input_hidden().len(), n_in * h);
    prop_assert_eq!(g.hidden_output().len(), 3 * h);
    for w in g
        .input_hidden()
        .iter()
        .chain(g.hidden_hidden())
        .chain(g.hidden_output())
        .flatten()
    {
        prop_assert!((low..=high).contains(w), "weight {} outside range", w);
    }
    let stats = g.stats();
    match g.kind() {
        GenomeKind::Spiking => {
            prop_assert_eq!(low, 0.0);
            prop_assert_eq!(g.hidden_hidden().len(), h * h);
            prop_assert!(g.hidden_bias().is_empty() && g.output_bias().is_empty());
            prop_assert_eq!(stats.sites, n_in * h + h * h + 3 * h);
        }
        GenomeKind::Mlp => {
            prop_assert_eq!(low, -1.0);
            // No hidden->hidden sites at all, so no such connection.
            prop_assert!(g.hidden_hidden().is_empty());
            prop_assert_eq!(g.hidden_bias().len(), h);
            prop_assert_eq!(g.output_bias().len(), 3);
            for b in g.hidden_bias().iter().chain(g.output_bias()) {
                prop_assert!((0.0..=1.0).contains(b), "bias {}", b);
            }
            prop_assert_eq!(stats.sites, n_in * h + 3 * h);
        }
    }
    // Sites are exactly input->hidden, hidden->hidden, hidden->output: the
    // counts above leave no room for input->output sites.
    prop_assert_eq!(
        stats.sites,
        g.input_hidden().len() + g.hidden_hidden().len() + g.hidden_output().len()
    );
    prop_assert_eq!(stats.hidden, h);
    prop_assert!(stats.connected_hidden <= stats.hidden);
    prop_assert!(stats.connections <= stats.sites);
    let r = g.rates();
    for rate in [r.mu, r.tau, r.psi, r.omega] {
        prop_assert!(
            (params.rate_min..=params.rate_max).contains(&rate),
            "rate {}",
            rate
        );
    }
    Ok(())
}

fn mutated<N: HasGenome>(
    n_in: usize,
    init: &InitSpec,
    params: &NetParams,
    seed: u64,
    mutations: usize,
) -> N {
    let mut rng = rng_from_seed(seed);
    let mut net = N::random(n_in, init, params, &mut rng);
    for _ in 0..mutations {
        net.mutate(params, &mut rng);
    }
    net
}

fn invariants<N: HasGenome>(
    n_in: usize,
    init: InitSpec,
    params: NetParams,
    seed: u64,
    mutations: usize,
) -> Result<(), TestCaseError> {
    let mut rng = rng_from_seed(seed);
    let mut net = N::random(n_in, &init, &params, &mut rng);
    prop_assert_eq!(net.stats().hidden, init.hidden);
    let xs = inputs(&mut rng, n_in, 4);
    for _ in 0..mutations {
        net.mutate(&params, &mut rng);
        check_genome(net.genome_of(), n_in, &params)?;
        prop_assert_eq!(net.n_inputs(), n_in);
        prop_assert_eq!(net.rates(), net.genome_of().rates());
        prop_assert_eq!(net.stats(), net.genome_of().stats());
        for x in &xs {
            net.activate(x, &params);
        }
    }
    Ok(())
}

fn round_trip<N: HasGenome>(
    n_in: usize,
    init: InitSpec,
    params: NetParams,
    seed: u64,
    mutations: usize,
) -> Result<(), TestCaseError> {
    let mut net: N = mutated(n_in, &init, &params, seed, mutations);
    let json = serde_json::to_string(&net).unwrap();
    let mut back: N = serde_json::from_str(&json).unwrap();
    prop_assert!(back.same_genome(&net));
    prop_assert!(net.same_genome(&back));
    prop_assert_eq!(serde_json::to_string(&back).unwrap(), json);
    // Same activations, including the state carried between them.
    let xs = inputs(&mut rng_from_seed(seed ^ 1), n_in, 8);
    for x in &xs {
        prop_assert_eq!(net.activate(x, &params), back.activate(x, &params));
    }
    Ok(())
}

fn determinism<N: HasGenome>(
    n_in: usize,
    init: InitSpec,
    params: NetParams,
    seed: u64,
    mutations: usize,
) -> Result<(), TestCaseError> {
    let a: N = mutated(n_in, &init, &params, seed, mutations);
    let b: N = mutated(n_in, &init, &params, seed, mutations);
    prop_assert!(a.same_genome(&b));
    prop_assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    Ok(())
}

/// A proptest per network kind for each check, both with the same strategies.
macro_rules! for_both_kinds {
    ($($check:ident: $spiking:ident, $mlp:ident, mutations in $mutations:expr;)*) => {
        proptest! {
            $(
                #[test]
                fn $spiking(n_in in 1usize..=6, init in init_spec(), params in net_params(),
                            seed: u64, mutations in $mutations) {
                    $check::<Spiking>(n_in, init, params, seed, mutations)?;
                }

                #[test]
                fn $mlp(n_in in 1usize..=6, init in init_spec(), params in net_params(),
                        seed: u64, mutations in $mutations) {
                    $check::<Mlp>(n_in, init, params, seed, mutations)?;
                }
            )*
        }
    };
}

for_both_kinds! {
    invariants: spiking_invariants, mlp_invariants, mutations in 1usize..=25;
    round_trip: spiking_round_trip, mlp_round_trip, mutations in 0usize..=10;
    determinism: spiking_determinism, mlp_determinism, mutations in 0usize..=10;
}

/// Networks are shared across threads by the engine.
#[test]
fn networks_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Spiking>();
    check::<Mlp>();
    check::<Genome>();
}

/// Different seeds give different networks (the generator is really used).
#[test]
fn seeds_matter() {
    let p = NetParams::default();
    let init = InitSpec::default();
    let a: Spiking = mutated(2, &init, &p, 1, 3);
    let b: Spiking = mutated(2, &init, &p, 2, 3);
    assert!(!a.same_genome(&b));
}

/// The inputs of the golden tests below.
const GOLDEN_INPUTS: [[f64; 2]; 6] = [
    [0.0, 0.0],
    [1.0, 1.0],
    [0.25, 0.75],
    [0.5, 0.5],
    [0.9, 0.1],
    [0.6, 0.3],
];

fn bits(a: stcs::net::Activation) -> u8 {
    u8::from(a.out1) | (u8::from(a.out2) << 1) | (u8::from(a.dont_match) << 2)
}

/// The network of the golden tests: seeded with `seed`, 2 inputs, 3 fully
/// connected hidden neurons, mutated once, default parameters.
fn golden_net<N: HasGenome>(seed: u64) -> N {
    let init = InitSpec {
        hidden: 3,
        connection_prob: 1.0,
    };
    mutated(2, &init, &NetParams::default(), seed, 1)
}

/// The output bits of `net` on [`GOLDEN_INPUTS`], in order, default parameters.
fn golden_bits<N: Network>(net: &mut N) -> Vec<u8> {
    let p = NetParams::default();
    GOLDEN_INPUTS
        .iter()
        .map(|x| bits(net.activate(x, &p)))
        .collect()
}

/// Value stability: seed 16, a once-mutated spiking network and its activations
/// on a fixed input sequence. A change here changes every run's results;
/// make it on purpose and say why in the commit.
#[test]
fn golden_spiking() {
    let mut net: Spiking = golden_net(16);
    let got = golden_bits(&mut net);
    let s = net.stats();
    assert_eq!((s.hidden, s.connected_hidden, s.connections), (3, 3, 20));
    assert_eq!(got, [0, 3, 5, 3, 1, 3]);
}

/// Value stability of the MLP (seed 10, see [`golden_spiking`]).
#[test]
fn golden_mlp() {
    let mut net: Mlp = golden_net(10);
    let got: Vec<[f64; 3]> = GOLDEN_INPUTS.iter().map(|x| net.outputs(x)).collect();
    let s = net.stats();
    assert_eq!((s.hidden, s.connected_hidden, s.connections), (4, 3, 15));
    let expected = [
        [0.504889368653968, 0.474753277849301, 0.6792953254062662],
        [0.485730561383095, 0.5034756071587696, 0.7285016389379526],
        [0.4853819101316578, 0.5006691822811946, 0.710833287555149],
        [0.4948705269427162, 0.4873157960252605, 0.7058298251963196],
        [0.5096171150186651, 0.46658347869922967, 0.6979624828790391],
        [0.5014647587944634, 0.47800539183549096, 0.7003301913451337],
    ];
    // A tolerance, not bit equality: `exp` may differ in the last bit
    // between platforms' maths libraries.
    for (g, e) in got.iter().flatten().zip(expected.iter().flatten()) {
        assert!((g - e).abs() < 1e-12, "{got:?}");
    }
    let flags = golden_bits(&mut net);
    assert_eq!(flags, [5, 6, 6, 4, 5, 5]);
}
