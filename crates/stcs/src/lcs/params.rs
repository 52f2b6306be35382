//! Every engine parameter, with its literature name, the paper's value and
//! where it comes from; [`Params::check`] validates them all at once.

use crate::net::{InitSpec, NetParams};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Which clock `t_t` in the temporal reward `exp(-phi t_t) r` counts.
///
/// The paper says "the total number of agent steps taken in the trial"; taken
/// literally with `phi = 0.45`, the reward underflows on every task but the
/// coarse grid (docs/DEVIATIONS.md §1.1). Counting the trial's macro steps so far
/// keeps the scale but makes the terminal target depend on the whole trial's
/// history (not Markov): once trials get long the reward vanishes, every
/// prediction decays to 0, all classifiers look accurate and learning
/// collapses (docs/LEARNING.md). The default counts macro steps *to go*.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardTime {
    /// `t_t` = match-set formations so far in the trial.
    MacroSteps,
    /// `t_t` = agent steps so far in the trial (the paper's literal wording).
    AgentSteps,
    /// `t_t` = macro steps from the rewarded action set to the goal: every
    /// macro step discounts by `exp(-phi)`, so the terminal \[A\] gets
    /// `exp(-phi) r` and \[A\]-1 gets `exp(-phi) exp(-rho t_i) maxP`. In
    /// expectation the first \[A\] of a trial of `K` macro steps still learns
    /// `exp(-phi K) r` (times the `rho` factors), as in the paper, but each
    /// set's target depends only on what happens *after* it (Markov), not
    /// on how long the trial took to get there (default).
    #[default]
    MacroStepsToGo,
}

/// Which clock the GA trigger `now - mean(ts) > theta_ga` uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GaClock {
    /// `now` counts action-set formations (macro steps) of explore trials
    /// (default), and of exploit trials with `exploit_advances_clock`.
    #[default]
    MacroSteps,
    /// `now` counts agent steps.
    AgentSteps,
    /// `now` counts learning (explore) trials: a niche runs the GA at most
    /// once every `theta_ga` trials, whatever the length of its trials.
    Trials,
}

/// Which set the GA trigger `now - mean(ts) > theta_ga` averages over, and
/// whose time stamps a GA resets. Parents always come from the surviving
/// (updated) set.
///
/// The drop-decision cycle prunes \[A\] (often to one or two members); with the
/// trigger on the pruned set every classifier carries its own GA clock, so
/// the GA fires at almost every macro step and the population turns over
/// every few dozen trials, long before classifiers gain experience
/// (docs/LEARNING.md). Standard XCS runs the trigger on the niche, i.e. the
/// action set as formed from \[M\]. `Formed` cuts the GA rate ~10x and keeps
/// networks at 1.3-1.5 hidden neurons (the paper's 1.65), but in our short
/// runs it learned no better on the grid and worse on mountain car, so the
/// default stays `Survivors` (docs/LEARNING.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Niche {
    /// The action set as formed from \[M\], before the cycle pruned it.
    Formed,
    /// The set that survived the drop-decision cycle (and was updated) (default).
    #[default]
    Survivors,
}

/// The discount of \[A\]-1's bootstrapped target (`bootstrap_discount`).
///
/// The paper: "P = exp(-phi t_t) r + exp(-rho t_i) maxP". Only the first
/// term carries `phi`; with `reward_time = "macro_steps_to_go"`, `t_t` counts
/// the macro steps to the goal, which for the bootstrapped term means one
/// more `exp(-phi)` per macro step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BootstrapDiscount {
    /// `exp(-phi) exp(-rho t_i) maxP` under `reward_time =
    /// "macro_steps_to_go"` (and `exp(-rho t_i) maxP` under the other
    /// clocks) (default).
    #[default]
    PhiAndRho,
    /// `exp(-rho t_i) maxP` under every clock: the paper's equation with
    /// `r = 0`, read literally.
    Rho,
}

/// The discount of the goal's target (`goal_discount`).
///
/// The paper: "P = exp(-phi t_t) r + exp(-rho t_i) maxP", where `t_i` is
/// "the number of agent steps taken since the last \[M\] formation" and
/// discounts only the bootstrapped term. Under `reward_time =
/// "macro_steps_to_go"` the goal's target is then `exp(-phi) r` however many
/// agent steps its macro step took, while every other macro step pays
/// `exp(-rho t_i)` for its own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalDiscount {
    /// `exp(-phi t_t) r`: the paper's equation with `maxP = 0` (default).
    #[default]
    Phi,
    /// `exp(-phi t_t) exp(-rho t_i) r`: the terminal macro step also pays
    /// for its agent steps, as the others do (a reading: the paper's
    /// literal `t_t` in agent steps charges them, through `phi`).
    PhiAndRho,
}

/// What the drop-decision cycle's timeout `t_drop` times (`t_drop_timer`).
///
/// The paper: "If no classifiers match the state, or a timeout t_drop is
/// reached, the drop-decision cycle is terminated", and t_drop is scaled
/// with the grid's step "preserving the average optimal macro steps".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TDropTimer {
    /// The macro step: \[A\] controls the agent for at most `t_drop` agent
    /// steps, whatever actions it takes in them (default).
    #[default]
    MacroStep,
    /// One action: the timer restarts whenever \[A\] switches action, so a
    /// macro step ends on a timeout only after `t_drop` agent steps of the
    /// same action and may outlast `t_drop` (an alternative reading). A
    /// trial then also times out after `max_macro_steps * t_drop` agent
    /// steps in all (the most the default timer allows), since a macro step
    /// that keeps switching would otherwise never end.
    Action,
}

/// How the computed prediction's weights move towards the target
/// (`prediction_update`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictionUpdate {
    /// XCSF's normalised delta rule with rate `eta` (default; the paper's
    /// "XCSF learning rate eta").
    #[default]
    Nlms,
    /// The same rule with rate `eta F / sum F`, the member's fitness
    /// relative to the updated set's: the gradient-descent update of Butz,
    /// Goldberg and Lanzi (2005), XCS's remedy for predictions that diverge
    /// in long multi-step problems. An extension: the paper does not use it.
    Gradient,
}

/// How the drop-decision cycle settles a disagreement among the matching
/// members of \[A\] (the paper: "a member picked as in action selection
/// decides").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Decide {
    /// One member is picked by its own fitness-weighted payoff `F p(s)`
    /// (roulette on explore, the best on exploit); its action wins (default).
    /// An action's chance grows with the number of members advocating it.
    #[default]
    Member,
    /// An action is picked from the prediction array of the disagreeing
    /// members, exactly as the system action is picked from \[M\]: each
    /// action's fitness-weighted mean prediction, roulette on explore and
    /// the best on exploit. A few members with a high prediction can then
    /// outvote many with a low one.
    PredictionArray,
}

/// What happens when covering gives up on every action: no random network
/// matched the state and advocated an action within `covering_attempts`, so
/// \[M\] stays empty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EmptyMatchSet {
    /// The agent takes a random action, as for an empty \[M\] in an exploit
    /// trial, and the trial goes on (default). Such states exist: facing
    /// away from the light in open space, every robot input is near 0 and a
    /// spiking network from rest can only answer (low, low). The metrics count
    /// them (`empty_match_sets`, `covering_failures`).
    #[default]
    RandomAction,
    /// The trial fails with [`TcsError::CoveringGaveUp`](crate::tcs::TcsError),
    /// which names the bound.
    Error,
}

/// The engine's parameters. Inert data: build it (or deserialize it), then
/// call [`check`](Params::check) once; the engine only accepts checked values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// `N`: maximum summed numerosity of the population (mountain car 1000,
    /// grid 20000, robot 3000; paper).
    pub population: usize,
    /// `beta`: learning rate of error, fitness and set size (paper: 0.2).
    pub beta: f64,
    /// `alpha`: accuracy fall-off (Wilson 2001: 0.1).
    pub alpha: f64,
    /// `nu`: accuracy exponent (Wilson 2001: 5).
    pub nu: f64,
    /// `eps0`: error below which a classifier is accurate. Absolute, in
    /// reward units: set it to about 1 % of the largest reward an environment
    /// pays (XCS's rule; 10 for the paper's reward of 1000, the default). With
    /// a reward of 1 and `eps0 = 10` every classifier counts as accurate
    /// (docs/CUSTOM_ENV.md).
    pub eps0: f64,
    /// `eta`: learning rate of the computed prediction (paper: 0.2).
    pub eta: f64,
    /// `x0`: constant input of the computed prediction (paper: 1).
    pub x0: f64,
    /// `theta_GA`: GA threshold on `now - mean ts` (paper: 50).
    pub theta_ga: f64,
    /// `theta_del`: experience after which low fitness raises the deletion
    /// vote (paper: 50).
    pub theta_del: u64,
    /// `delta`: fraction of mean fitness below which the deletion vote is
    /// raised (Wilson 2001: 0.1).
    pub delta: f64,
    /// `theta_sub`: experience a parent needs to subsume a child (Wilson 2001: 20).
    pub theta_sub: u64,
    /// GA subsumption on or off (paper: on).
    pub ga_subsumption: bool,
    /// Offspring fitness as a fraction of the parent's fitness per
    /// numerosity unit (XCS: 0.1).
    pub fitness_reduction: f64,
    /// `phi`: discount of the external reward by trial time (paper: 0.45).
    pub phi: f64,
    /// `rho`: discount of the delayed reward by macro-step length (paper: 0.005).
    pub rho: f64,
    /// `t_drop`: maximum agent steps one action set controls the agent
    /// (mountain car 20, grid 0.05: 20, grid 0.005: 200, robot 300; paper).
    pub t_drop: usize,
    /// What `t_drop` times: the macro step (default) or one action.
    pub t_drop_timer: TDropTimer,
    /// Initial error of a covered classifier (Wilson 2001: 0).
    pub initial_error: f64,
    /// Initial fitness of a covered classifier (Wilson 2001: 0.01).
    pub initial_fitness: f64,
    /// Macro steps after which a trial times out (paper: 200).
    pub max_macro_steps: usize,
    /// Random networks tried per missing action before covering gives up.
    pub covering_attempts: usize,
    /// The clock of `t_t` in the temporal reward.
    pub reward_time: RewardTime,
    /// The clock of the GA trigger.
    pub ga_clock: GaClock,
    /// The set the GA trigger and time stamps use.
    pub ga_niche: Niche,
    /// The set the GA's parents are drawn from: the members that survived
    /// the drop-decision cycle (`Survivors`, default), or \[A\] as formed
    /// from \[M\] (`Formed`; with `ga_niche = "formed"` the GA then uses one
    /// set throughout, as XCS does).
    pub ga_parents: Niche,
    /// Which set the relative accuracy (fitness) is computed over. Only the
    /// survivors of the drop-decision cycle are updated; with `Survivors` a
    /// lone survivor gets relative accuracy 1 whatever its error, so fitness
    /// stops measuring accuracy once the cycle prunes \[A\] to one member.
    /// `Formed` shares accuracy over the action set as formed from \[M\] (the
    /// niche the survivors competed in), using the pruned members' current
    /// errors without updating them.
    pub fitness_niche: Niche,
    /// Whose fitness moves toward its relative accuracy: the survivors of
    /// the drop-decision cycle, the members updated (`Survivors`, default,
    /// the paper: "Classifiers removed in this way are not candidates for
    /// parameter updates"), or every experienced member of \[A\] as formed
    /// (`Formed`, with `fitness_niche = "formed"` only): the pruned members'
    /// fitness is shared over the niche they competed in, with their
    /// prediction and error left alone, as XCS shares fitness over the
    /// whole action set (an extension). Neither a lone survivor nor a
    /// member that left early then keeps a fitness its accuracy does not
    /// earn.
    pub fitness_update: Niche,
    /// Which set the action-set size estimate is taken over: the members
    /// updated (`Survivors`, default), or \[A\] as formed from \[M\]
    /// (`Formed`), whose size the GA niche and deletion see.
    pub set_size_niche: Niche,
    /// The discount of \[A\]-1's bootstrapped target.
    pub bootstrap_discount: BootstrapDiscount,
    /// The discount of the goal's target.
    pub goal_discount: GoalDiscount,
    /// How a disagreement within \[A\] is settled.
    pub decide: Decide,
    /// The drop-decision cycle's choices (the member picked when some
    /// members match, and a disagreement's winner) are greedy in explore
    /// trials too, as in exploit trials; exploration then happens only in
    /// \[M\]'s action selection (an extension). Default off: roulette in
    /// explore trials, "in the same way" as action selection.
    pub greedy_cycle: bool,
    /// What an explore trial does when covering leaves \[M\] empty.
    pub empty_match_set: EmptyMatchSet,
    /// How the computed prediction is updated.
    pub prediction_update: PredictionUpdate,
    /// Whether exploit trials update predictions. They run no GA and, unless
    /// `exploit_advances_clock`, leave its clock alone, as in XCS practice
    /// (xcsf counts time only while training). Default off: exploit trials
    /// only measure.
    pub learn_in_exploit: bool,
    /// Whether exploit trials that learn (`learn_in_exploit`) also advance
    /// the GA's clock (`time`), as they did before this switch existed: the
    /// explore trials' GA then runs about twice as often. Default off; on
    /// reproduces the `learn_in_exploit` results of commits up to d78103e.
    /// No effect without `learn_in_exploit`.
    pub exploit_advances_clock: bool,
    /// Whether exploit trials cover: create classifiers for the actions
    /// missing from \[M\], as XCS does whenever it forms \[M\] (xcsf covers
    /// on every match set). Default off: only explore trials cover, and
    /// exploit trials leave the population unchanged. Static-start trials
    /// never cover.
    pub cover_in_exploit: bool,
    /// Evaluate the match set in parallel (rayon). Results are identical
    /// either way; off by default because repeats already run in parallel.
    pub parallel_matching: bool,
    /// How new networks are built (covering).
    pub init: InitSpec,
    /// Network constants.
    pub net: NetParams,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            population: 1000,
            beta: 0.2,
            alpha: 0.1,
            nu: 5.0,
            eps0: 10.0,
            eta: 0.2,
            x0: 1.0,
            theta_ga: 50.0,
            theta_del: 50,
            delta: 0.1,
            theta_sub: 20,
            ga_subsumption: true,
            fitness_reduction: 0.1,
            phi: 0.45,
            rho: 0.005,
            t_drop: 20,
            t_drop_timer: TDropTimer::MacroStep,
            initial_error: 0.0,
            initial_fitness: 0.01,
            max_macro_steps: 200,
            covering_attempts: 10_000,
            reward_time: RewardTime::MacroStepsToGo,
            ga_clock: GaClock::MacroSteps,
            ga_niche: Niche::Survivors,
            ga_parents: Niche::Survivors,
            fitness_niche: Niche::Survivors,
            fitness_update: Niche::Survivors,
            set_size_niche: Niche::Survivors,
            bootstrap_discount: BootstrapDiscount::PhiAndRho,
            goal_discount: GoalDiscount::Phi,
            greedy_cycle: false,
            decide: Decide::Member,
            empty_match_set: EmptyMatchSet::RandomAction,
            prediction_update: PredictionUpdate::Nlms,
            learn_in_exploit: false,
            exploit_advances_clock: false,
            cover_in_exploit: false,
            parallel_matching: false,
            init: InitSpec::default(),
            net: NetParams::default(),
        }
    }
}

/// A parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range: allowed {allowed}")]
pub struct ParamError {
    /// Dotted name of the parameter, as in a config file.
    pub field: String,
    /// The offending value, printed.
    pub value: String,
    /// The allowed range, in words.
    pub allowed: String,
}

fn check_f(field: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), ParamError> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let l = if lo_open { "(" } else { "[" };
        Err(ParamError {
            field: field.to_string(),
            value: fmt_value(v),
            allowed: format!("{l}{}, {}]", fmt_value(lo), fmt_value(hi)),
        })
    }
}

fn check_u(field: &str, v: u64, lo: u64, hi: u64) -> Result<(), ParamError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ParamError {
            field: field.to_string(),
            value: v.to_string(),
            allowed: format!("[{lo}, {hi}]"),
        })
    }
}

fn fmt_value(v: f64) -> String {
    if v == f64::MAX {
        "inf".into()
    } else {
        format!("{v}")
    }
}

/// A [`Params`] that passed [`Params::check`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckedParams(Params);

impl std::ops::Deref for CheckedParams {
    type Target = Params;
    fn deref(&self) -> &Params {
        &self.0
    }
}

impl fmt::Display for CheckedParams {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

impl Params {
    /// Validate every value; the first one out of range is reported with its
    /// dotted config name and allowed range.
    pub fn check(self) -> Result<CheckedParams, ParamError> {
        const BIG: f64 = f64::MAX;
        check_u("population", self.population as u64, 1, 10_000_000)?;
        check_f("beta", self.beta, 0.0, 1.0, true)?;
        check_f("alpha", self.alpha, 0.0, 1.0, true)?;
        check_f("nu", self.nu, 0.0, 100.0, true)?;
        check_f("eps0", self.eps0, 0.0, BIG, true)?;
        check_f("eta", self.eta, 0.0, 1.0, true)?;
        check_f("x0", self.x0, 0.0, BIG, false)?;
        check_f("theta_ga", self.theta_ga, 0.0, BIG, false)?;
        check_u("theta_del", self.theta_del, 0, u64::MAX)?;
        check_f("delta", self.delta, 0.0, 1.0, false)?;
        check_u("theta_sub", self.theta_sub, 0, u64::MAX)?;
        check_f("fitness_reduction", self.fitness_reduction, 0.0, 1.0, false)?;
        check_f("phi", self.phi, 0.0, BIG, false)?;
        check_f("rho", self.rho, 0.0, BIG, false)?;
        check_u("t_drop", self.t_drop as u64, 1, 1_000_000)?;
        check_f("initial_error", self.initial_error, 0.0, BIG, false)?;
        check_f("initial_fitness", self.initial_fitness, 0.0, BIG, true)?;
        check_u("max_macro_steps", self.max_macro_steps as u64, 1, 1_000_000)?;
        check_u(
            "covering_attempts",
            self.covering_attempts as u64,
            1,
            1_000_000_000,
        )?;
        check_u("init.hidden", self.init.hidden as u64, 1, 1000)?;
        check_f(
            "init.connection_prob",
            self.init.connection_prob,
            0.0,
            1.0,
            false,
        )?;
        let n = &self.net;
        check_f("net.lif_a", n.lif_a, -BIG, BIG, false)?;
        check_f("net.lif_b", n.lif_b, 0.0, 1.0, false)?;
        check_f("net.lif_c", n.lif_c, 0.0, BIG, false)?;
        check_f("net.lif_threshold", n.lif_threshold, 0.0, BIG, true)?;
        check_u("net.network_steps", n.network_steps as u64, 1, 1000)?;
        check_u(
            "net.high_spikes",
            n.high_spikes as u64,
            1,
            n.network_steps as u64,
        )?;
        check_f("net.mlp_high", n.mlp_high, 0.0, 1.0, false)?;
        check_f(
            "net.weight_perturbation",
            n.weight_perturbation,
            0.0,
            2.0,
            false,
        )?;
        check_f("net.rate_min", n.rate_min, 0.0, 1.0, false)?;
        check_f("net.rate_max", n.rate_max, n.rate_min, 1.0, false)?;
        check_f(
            "net.new_neuron_connection_prob",
            n.new_neuron_connection_prob,
            0.0,
            1.0,
            false,
        )?;
        if self.fitness_update == Niche::Formed && self.fitness_niche != Niche::Formed {
            return Err(ParamError {
                field: "fitness_update".into(),
                value: "\"formed\"".into(),
                allowed: "\"survivors\", or \"formed\" with fitness_niche = \"formed\"".into(),
            });
        }
        if n.max_hidden != 0 && n.max_hidden < self.init.hidden {
            return Err(ParamError {
                field: "net.max_hidden".into(),
                value: n.max_hidden.to_string(),
                allowed: format!(
                    "0 (no limit) or at least init.hidden = {}",
                    self.init.hidden
                ),
            });
        }
        check_u(
            "net.action_bits",
            n.action_bits as u64,
            1,
            crate::net::MAX_ACTION_BITS as u64,
        )?;
        Ok(CheckedParams(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass() {
        assert!(Params::default().check().is_ok());
    }

    #[test]
    fn errors_name_field_and_range() {
        let p = Params {
            beta: 1.5,
            ..Params::default()
        };
        let e = p.check().unwrap_err();
        assert_eq!(e.field, "beta");
        assert_eq!(e.to_string(), "beta = 1.5 is out of range: allowed (0, 1]");
        let p = Params {
            init: InitSpec {
                hidden: 1,
                connection_prob: 1.2,
            },
            ..Params::default()
        };
        assert_eq!(p.check().unwrap_err().field, "init.connection_prob");
        let mut p = Params::default();
        p.net.action_bits = 9;
        assert_eq!(
            p.clone().check().unwrap_err().to_string(),
            "net.action_bits = 9 is out of range: allowed [1, 8]"
        );
        p.net.action_bits = 0;
        assert_eq!(p.clone().check().unwrap_err().field, "net.action_bits");
        p.net.action_bits = 8;
        assert!(p.clone().check().is_ok());
        p.init.hidden = 6;
        p.net.max_hidden = 3;
        assert_eq!(
            p.clone().check().unwrap_err().to_string(),
            "net.max_hidden = 3 is out of range: allowed 0 (no limit) or at least init.hidden = 6"
        );
        p.net.max_hidden = 6;
        assert!(p.check().is_ok());
    }
}
