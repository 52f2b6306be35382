//! The environment interface the engine runs against.
//!
//! An [`Environment`] owns its true state; it hands the engine *observations*
//! (possibly noisy) in its own units, and the bounds to scale them into
//! `[0, 1]` for the networks and the computed prediction. Actions are
//! integers `0..n_actions()`; the environment decides which output bits
//! advocate which action through [`Environment::decode`].
//!
//! A complete new environment, learned through the experiment loop, is the
//! example `examples/custom_env.rs`; docs/CUSTOM_ENV.md explains each choice.

use crate::net::Activation;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// What one agent step produced.
///
/// How the engine uses it (the temporal reward of the paper, generalised to
/// rewards at any step):
/// - `reward` is summed over the agent steps of a macro step, into `r`.
///   When the macro step ends at `done`, its action set is updated with
///   `P = exp(-phi t_t) r`; otherwise the set, as \[A\]-1, is updated at the
///   next match-set formation with `P = exp(-phi t_t) r + exp(-rho t_i) maxP`
///   (`t_t` as `Params::reward_time` says). The paper's tasks pay only at the
///   goal, so for them `r = 0` before it.
/// - `done` ends the trial at a terminal state (the goal, or a failure such as
///   a fallen pole): the last action set gets the terminal update above.
/// - `truncated` (without `done`) ends the trial at a time limit: the last
///   action set gets no update, as at the engine's own macro-step limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Immediate external reward of this agent step.
    pub reward: f64,
    /// A terminal state was reached (the goal): the trial ends.
    pub done: bool,
    /// The trial was cut short (a time limit) without reaching a terminal
    /// state: the trial ends with no update of the last action set.
    #[serde(default)]
    pub truncated: bool,
    /// The environment forces the current action set to be dropped and a new
    /// match set to be formed at the next step (the robot's bumpers).
    pub forced_drop: bool,
}

/// A true state that an environment cannot take, with the reason.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("invalid state: {0}")]
pub struct StateError(pub String);

/// An environment's estimate of optimal behaviour, for `stcs optimal` and the
/// "reached the optimum" metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    /// Average optimal agent steps per trial over the start distribution.
    pub agent_steps: f64,
    /// Average optimal macro steps per trial for the given `t_drop`.
    pub macro_steps: f64,
    /// Optimal macro steps from the static start, if the environment has one.
    pub static_macro_steps: Option<f64>,
    /// Optimal agent steps from the static start, if the environment has one.
    pub static_agent_steps: Option<f64>,
    /// How the figures were obtained and how accurate they are.
    pub method: String,
}

/// A task the classifier system learns. Implementations are cheap to clone;
/// every repeat of an experiment owns one.
///
/// Eight methods are required; the tracing methods ([`true_state`],
/// [`true_state_names`], [`set_true_state`]), the static start, the
/// subsumption probes and the optimum have defaults.
///
/// Limits a new environment meets:
/// - actions: a network has `k` action output bits (and a "don't match"
///   bit), `k = engine.net.action_bits`, the paper's 2 by default, and
///   [`decode`] maps the bits to an action. Two bits name at most four
///   actions; an environment with more actions needs `k` with `2^k >=
///   n_actions()` (at most 8 bits), and [`decode_binary`] is the natural
///   extension of the paper's binary decoding. The engine refuses a
///   config whose bits are too few;
/// - [`decode`] returning `None` means those bits advocate nothing: the
///   classifier is left out of \[M\] (covering keeps drawing random networks
///   until one advocates each action);
/// - rewards: see [`Outcome`]. `eps0` (`Params::eps0`) is absolute: set it to
///   about 1 % of the largest reward (the paper's 10 for a reward of 1000).
///
/// [`true_state`]: Environment::true_state
/// [`true_state_names`]: Environment::true_state_names
/// [`set_true_state`]: Environment::set_true_state
/// [`decode`]: Environment::decode
pub trait Environment: Clone + Debug + Send + Sync + 'static {
    /// Number of observed state variables (network inputs).
    fn state_dim(&self) -> usize;

    /// Number of actions; actions are `0..n_actions()`, at most `2^k` for
    /// `k` action bits (`engine.net.action_bits`; 4 for the paper's two).
    fn n_actions(&self) -> usize;

    /// `(low, high)` of each observed variable, used to scale it into `[0, 1]`
    /// (values outside are clamped). Length `state_dim()`.
    fn bounds(&self) -> &[(f64, f64)];

    /// Names of the observed variables (CSV headers), length `state_dim()`.
    fn state_names(&self) -> &[&'static str];

    /// Start a trial from a random start; write the first observation to `obs`.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]);

    /// Start a trial from the fixed stability start, if the environment has
    /// one, writing the first observation; `false` if it has none.
    fn reset_static<R: Rng + ?Sized>(&mut self, _rng: &mut R, _obs: &mut [f64]) -> bool {
        false
    }

    /// Carry out `action`, write the next observation to `obs`.
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R, obs: &mut [f64]) -> Outcome;

    /// The action advocated by a network's action bits (`out1`, `out2` of
    /// the [`Activation`] for the paper's two bits, [`Activation::bit`] or
    /// [`Activation::code`] for any number; the engine has already checked
    /// the don't-match bit), or `None` if those bits advocate nothing: such
    /// a classifier does not join \[M\] in that state.
    fn decode(&self, activation: Activation) -> Option<usize>;

    /// The true (noise-free) state, for paths and traces. The default is
    /// empty: recorded paths then hold no states.
    fn true_state(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Names of the true state variables, same length as
    /// [`true_state`](Environment::true_state). Default: none.
    fn true_state_names(&self) -> &[&'static str] {
        &[]
    }

    /// Put the environment in a given true state (for traces and tests),
    /// writing the matching observation to `obs` without noise. The default
    /// refuses: the environment cannot be traced from a given state.
    fn set_true_state(&mut self, _state: &[f64], _obs: &mut [f64]) -> Result<(), StateError> {
        Err(StateError(
            "this environment cannot be put in a given state".into(),
        ))
    }

    /// Scaled states used to compare two networks' generality in GA
    /// subsumption; each of length `state_dim()`, in `[0, 1]`. The default is
    /// a regular grid for up to 2 dimensions and a fixed-seed random sample
    /// otherwise.
    fn generality_probes(&self) -> Vec<Vec<f64>> {
        default_probes(self.state_dim())
    }

    /// Estimated optimal agent and macro steps for `t_drop`, if known.
    fn optimum(&self, _t_drop: usize) -> Option<Optimum> {
        None
    }
}

/// The fewest action bits that name `n_actions` actions as binary
/// numbers: the smallest `k >= 1` with `2^k >= n_actions` (1 for up to two
/// actions, 2 for four, 3 for eight, 8 for 256).
pub fn bits_for_actions(n_actions: usize) -> usize {
    let mut k = 1;
    while k < usize::BITS as usize && (1usize << k) < n_actions {
        k += 1;
    }
    k
}

/// The binary decoding of `k` action bits into one of `n_actions` actions:
/// the bits read as a binary number, output 1 the most significant
/// ([`Activation::code`]), is the action; a number `>= n_actions` names no
/// action (`None`: such a classifier is in no action's niche in that
/// state).
///
/// For `k = 2` and four actions this is the Python adapter's default
/// (`00` -> 0, `01` -> 1, `10` -> 2, `11` -> 3; the grid world reads the
/// same two bits with its actions numbered the other way round, `11` ->
/// north = 0). It is this project's
/// extension for more than four actions (docs/DEVIATIONS.md): with `k =
/// bits_for_actions(n)` every action has exactly one code and fewer than
/// half of the codes are unused, so a random network advocates each action
/// equally often, and a change of one action output flips one bit of the
/// code.
pub fn decode_binary(activation: Activation, k: usize, n_actions: usize) -> Option<usize> {
    let code = activation.code(k);
    (code < n_actions).then_some(code)
}

/// Why an environment's actions cannot be named by a config's action bits.
///
/// `k` bits give `2^k` codes, so at most `2^k` actions can be advocated.
pub fn check_action_bits(action_bits: usize, n_actions: usize) -> Result<(), String> {
    let codes = 1usize.checked_shl(action_bits as u32).unwrap_or(usize::MAX);
    if n_actions > codes {
        Err(format!(
            "engine.net.action_bits = {action_bits} names at most {codes} actions, but the \
             environment has {n_actions}: set engine.net.action_bits to at least {} (allowed 1 \
             to {})",
            bits_for_actions(n_actions),
            crate::net::MAX_ACTION_BITS
        ))
    } else {
        Ok(())
    }
}

/// The default subsumption probe set: an 11-point-per-axis grid for 1 or 2
/// dimensions, 256 fixed-seed uniform points for more.
pub fn default_probes(dim: usize) -> Vec<Vec<f64>> {
    match dim {
        0 => vec![Vec::new()],
        1 => (0..=10).map(|i| vec![i as f64 / 10.0]).collect(),
        2 => (0..=10)
            .flat_map(|i| (0..=10).map(move |j| vec![i as f64 / 10.0, j as f64 / 10.0]))
            .collect(),
        _ => {
            let mut rng = crate::rng::rng_from_seed(crate::rng::derive_seed(dim as u64, 0x5u64));
            (0..256)
                .map(|_| (0..dim).map(|_| rng.gen::<f64>()).collect())
                .collect()
        }
    }
}

/// Scale a raw observation into `[0, 1]` by `bounds`, clamping, into `out`.
#[inline]
pub fn scale_into(obs: &[f64], bounds: &[(f64, f64)], out: &mut [f64]) {
    for ((o, &(lo, hi)), s) in obs.iter().zip(bounds).zip(out.iter_mut()) {
        *s = ((o - lo) / (hi - lo)).clamp(0.0, 1.0);
    }
}
