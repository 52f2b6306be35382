//! The TCS trial loop: match-set formation, the prediction array, action
//! selection, the drop-decision cycle and the temporal reward.
//!
//! One trial is a chain of macro steps. A macro step forms \[M\] from the
//! current state (every classifier processes it, advancing its own membrane
//! state), picks a system action, forms \[A\] and lets \[A\] control the agent in
//! the drop-decision cycle until it is dropped, `t_drop` agent steps pass (of
//! the macro step, or with `t_drop_timer = "action"` of one action), or the
//! goal is reached. The set that was dropped becomes \[A\]-1 and is updated at
//! the next \[M\] formation with the paper's `P = exp(-rho t_i) maxP`; at the
//! goal \[A\] is updated with `P = exp(-phi t_t) r` (times `exp(-rho t_i)`
//! with `goal_discount = "phi_and_rho"`). Under the default
//! `reward_time = "macro_steps_to_go"`, `t_t` is 1 at the goal and the
//! bootstrapped target carries one more `exp(-phi)`
//! (`bootstrap_discount = "phi_and_rho"`), so that every macro step costs a
//! factor `exp(-phi)`.

use crate::env::{scale_into, Environment};
use crate::lcs::classifier::{accuracy, mam, nlms_update, Classifier};
use crate::lcs::ga;
use crate::lcs::{
    BootstrapDiscount, CheckedParams, Decide, EmptyMatchSet, GaClock, GoalDiscount, Niche,
    Population, PredictionUpdate, RewardTime, TDropTimer,
};
use crate::net::Network;
use crate::prefetch::{prefetch, prefetch_ref, with_prefetch, Ahead, Stage};
use crate::rng::{rng_from_seed, StcsRng};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Wall time spent in each phase of the trial loop, in seconds, summed
/// over the trials an engine has run. Measurement only: nothing in the
/// loop reads it, so results do not depend on it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PhaseTimes {
    /// \[M\] formation: every classifier processing the state.
    pub match_set: f64,
    /// Covering: random networks drawn until one advocates a missing action.
    pub covering: f64,
    /// \[A\] evaluation in the drop-decision cycle.
    pub action_set: f64,
    /// Prediction, error, set-size and fitness updates.
    pub update: f64,
    /// The GA: selection, offspring, mutation, GA subsumption, insertion.
    pub ga: f64,
    /// Deletion (after covering and after the GA).
    pub deletion: f64,
    /// The environment's steps and resets.
    pub environment: f64,
}

impl PhaseTimes {
    /// The sum of every phase.
    pub fn total(&self) -> f64 {
        self.match_set
            + self.covering
            + self.action_set
            + self.update
            + self.ga
            + self.deletion
            + self.environment
    }
}

impl std::ops::Add for PhaseTimes {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            match_set: self.match_set + o.match_set,
            covering: self.covering + o.covering,
            action_set: self.action_set + o.action_set,
            update: self.update + o.update,
            ga: self.ga + o.ga,
            deletion: self.deletion + o.deletion,
            environment: self.environment + o.environment,
        }
    }
}

/// Seconds since `t0`.
#[inline]
fn since(t0: Instant) -> f64 {
    t0.elapsed().as_secs_f64()
}

/// The kind of trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrialMode {
    /// Learns: payoff-proportional action selection, updates, GA, covering.
    Explore,
    /// Measures: greedy action selection; updates only with `learn_in_exploit`.
    Exploit,
    /// Exploit from the environment's fixed start; never changes the population.
    Static,
}

/// Why action sets were dropped during a trial.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DropCounts {
    /// No member of \[A\] matched the new state.
    pub no_match: usize,
    /// \[A\] controlled the agent for `t_drop` agent steps.
    pub t_drop: usize,
    /// Some members matched and the roulette picked a non-matching one.
    pub partial_match: usize,
    /// The environment forced a drop (a bump).
    pub forced: usize,
}

/// One point of a recorded path: the true state after an agent step (or at
/// the start, with `action` `None`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// The environment's true state.
    pub state: Vec<f64>,
    /// The action that led here (`None` for the start).
    pub action: Option<usize>,
    /// The action was chosen at a new match-set formation.
    pub new_match_set: bool,
    /// The environment forced a drop at this step.
    pub forced_drop: bool,
}

/// What one trial did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialReport {
    /// Match-set formations (the paper's "steps").
    pub macro_steps: usize,
    /// Agent steps (actions carried out).
    pub agent_steps: usize,
    /// Whether the goal was reached before the macro-step limit.
    pub reached_goal: bool,
    /// Times the action of a persisting \[A\] changed (in-\[A\] action switches).
    pub action_switches: usize,
    /// Drops by cause.
    pub drops: DropCounts,
    /// Actions that covering could not supply (no random network advocated
    /// them within `covering_attempts`); they stay missing from that \[M\].
    pub covering_failures: usize,
    /// Classifiers created by covering.
    pub covered: usize,
    /// GA invocations (each creates two offspring).
    pub ga_events: usize,
    /// Match sets that were empty even after covering (no network could
    /// advocate any action in that state, e.g. the robot facing away from the
    /// light in open space, where every input is near 0 and a spiking network
    /// only produces (low, low)); a random action was taken instead.
    pub empty_match_sets: usize,
    /// The path, when asked for.
    pub path: Option<Vec<PathPoint>>,
}

/// An engine failure.
#[derive(Debug, thiserror::Error)]
pub enum TcsError {
    /// A static trial was asked for but the environment has no static start.
    #[error("this environment has no static start for stability trials")]
    NoStaticStart,
    /// Covering found no network for any action (with
    /// `empty_match_set = "error"`).
    #[error(
        "covering gave up: no random network matched the state {state:?} and advocated an \
         action within engine.covering_attempts = {attempts} tries per action (raise it, or \
         set engine.empty_match_set = \"random_action\")"
    )]
    CoveringGaveUp {
        /// The bound, `covering_attempts`.
        attempts: usize,
        /// The state, scaled to `[0, 1]`.
        state: Vec<f64>,
    },
}

/// Everything needed to resume an engine bit-exactly.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "N: Network")]
pub struct TcsState<N> {
    /// The population.
    pub population: Population<N>,
    /// The generator's state.
    pub rng: StcsRng,
    /// The GA clock (action-set formations, agent steps or trials, counted in learning trials).
    pub time: f64,
}

/// How a drop-decision cycle ended.
enum CycleEnd {
    /// A terminal state was reached (the trial ends).
    Goal,
    /// The environment cut the trial short (the trial ends, no update).
    Truncated,
    /// \[A\] was dropped after `agent_steps` agent steps, having received
    /// the external reward `reward` over them, discounted by `discount`
    /// (`exp(-phi t_t)` at the drop).
    Dropped {
        agent_steps: usize,
        reward: f64,
        discount: f64,
    },
}

/// The prediction array's sums over the members `m` of `cls` in state
/// `s`, in the order of `m`, into `pa` (cleared first); with `PREFETCH`,
/// each member's fields and then its prediction weights are asked for
/// some members ahead (see [`crate::prefetch`]).
fn pa_sums<N: Network, const PREFETCH: bool>(
    cls: &[Classifier<N>],
    m: &[usize],
    s: &[f64],
    x0: f64,
    pa: &mut [PaEntry],
) {
    pa.fill(PaEntry::default());
    let mut members = Ahead::<_, PREFETCH>::new(m.iter().copied());
    while let Some(i) = members.next(|j, stage| match stage {
        Stage::Far => {
            // The fields read below, not the whole classifier.
            prefetch_ref(&cls[j].act);
            prefetch_ref(&cls[j].fitness);
            prefetch_ref(&cls[j].weights);
        }
        Stage::Near => prefetch(&cls[j].weights),
    }) {
        let c = &cls[i];
        let e = &mut pa[c.act.expect("members of [M] match")];
        e.fp += c.fitness * c.prediction(s, x0);
        e.f += c.fitness;
        e.advocated = true;
    }
}

/// One prediction-array entry: the fitness-weighted sums over the action's
/// advocates in \[M\].
#[derive(Clone, Copy, Debug, Default)]
struct PaEntry {
    /// Sum of `F p(s)`.
    fp: f64,
    /// Sum of `F`.
    f: f64,
    /// Some member of \[M\] advocates the action.
    advocated: bool,
}

impl PaEntry {
    /// The fitness-weighted mean prediction (0 if every advocate has fitness
    /// 0), or `None` if no classifier advocates the action.
    fn value(&self) -> Option<f64> {
        self.advocated
            .then(|| if self.f > 0.0 { self.fp / self.f } else { 0.0 })
    }
}

/// Reusable buffers: the per-step loop allocates nothing once they are sized.
#[derive(Clone, Debug, Default)]
struct Scratch {
    obs: Vec<f64>,
    s: Vec<f64>,
    s_a: Vec<f64>,
    s_prev: Vec<f64>,
    m: Vec<usize>,
    a: Vec<usize>,
    prev: Vec<usize>,
    /// \[A\] as formed from \[M\] (before the cycle pruned it): the GA's niche.
    a_formed: Vec<usize>,
    /// \[A\]-1 as formed.
    prev_formed: Vec<usize>,
    keep: Vec<usize>,
    /// Members of \[A\] that already processed the current state inside the
    /// drop decision: when the cycle ends there, the next \[M\] reuses their
    /// result instead of stepping their networks a second time on it.
    evaluated: Vec<usize>,
    /// Per classifier: in `evaluated` (sized on use).
    mark: Vec<bool>,
    /// The classifiers not in `evaluated`.
    rest: Vec<usize>,
    pa: Vec<PaEntry>,
    /// The prediction array over \[A\] when its members disagree.
    pa_a: Vec<PaEntry>,
}

/// The Spiking TCS engine over a network kind `N` and an environment `E`.
#[derive(Debug)]
pub struct Tcs<N: Network, E: Environment> {
    params: CheckedParams,
    env: E,
    pop: Population<N>,
    rng: StcsRng,
    time: f64,
    probes: Vec<Vec<f64>>,
    scratch: Scratch,
    times: PhaseTimes,
    /// Every update made: (set, target), for the branch tests.
    #[cfg(test)]
    updates: Vec<(Vec<usize>, f64)>,
}

impl<N: Network, E: Environment> Tcs<N, E> {
    /// A new engine with an empty population, seeded with `seed`.
    pub fn new(params: CheckedParams, env: E, seed: u64) -> Self {
        let state = TcsState {
            population: Population::new(),
            rng: rng_from_seed(seed),
            time: 0.0,
        };
        Self::from_state(params, env, state)
    }

    /// An engine resumed from a saved state.
    pub fn from_state(params: CheckedParams, env: E, state: TcsState<N>) -> Self {
        let d = env.state_dim();
        let probes = env.generality_probes();
        let scratch = Scratch {
            obs: vec![0.0; d],
            s: vec![0.0; d],
            s_a: vec![0.0; d],
            s_prev: vec![0.0; d],
            pa: vec![PaEntry::default(); env.n_actions()],
            pa_a: vec![PaEntry::default(); env.n_actions()],
            ..Scratch::default()
        };
        Self {
            params,
            env,
            pop: state.population,
            rng: state.rng,
            time: state.time,
            probes,
            scratch,
            times: PhaseTimes::default(),
            #[cfg(test)]
            updates: Vec::new(),
        }
    }

    /// The state to save for a bit-exact resume.
    pub fn state(&self) -> TcsState<N> {
        TcsState {
            population: self.pop.clone(),
            rng: self.rng.clone(),
            time: self.time,
        }
    }

    /// Whether the networks' output counts fit: the config's action bits
    /// (`engine.net.action_bits`) name every action of the environment
    /// ([`check_action_bits`](crate::env::check_action_bits)), and every
    /// classifier's network (from a checkpoint or a population file) has
    /// exactly that many action outputs. The error is one line, naming the
    /// key.
    pub fn check_outputs(&self) -> Result<(), String> {
        let bits = self.params.net.action_bits;
        crate::env::check_action_bits(bits, self.env.n_actions())?;
        if let Some((i, c)) = self
            .pop
            .classifiers()
            .iter()
            .enumerate()
            .find(|(_, c)| c.net.action_bits() != bits)
        {
            return Err(format!(
                "classifier {i} has a network with {} action output bits, but \
                 engine.net.action_bits = {bits}: the population was evolved with another \
                 engine.net.action_bits",
                c.net.action_bits()
            ));
        }
        Ok(())
    }

    /// The population.
    pub fn population(&self) -> &Population<N> {
        &self.pop
    }

    /// The environment.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// The parameters.
    pub fn params(&self) -> &CheckedParams {
        &self.params
    }

    /// Wall time per phase over the trials this engine has run (not part
    /// of its saved state: a resumed engine starts from zero).
    pub fn phase_times(&self) -> PhaseTimes {
        self.times
    }

    /// Form \[M\] for a state already scaled to `[0, 1]`, without covering or
    /// learning: every classifier processes `state` (advancing its membrane
    /// state) and the number that match and advocate an action is returned.
    /// For benchmarks and inspection.
    pub fn match_count(&mut self, state: &[f64]) -> usize {
        let mut m = std::mem::take(&mut self.scratch.m);
        self.match_set(state, &mut m);
        let n = m.len();
        self.scratch.m = m;
        n
    }

    /// Run one trial.
    pub fn trial(&mut self, mode: TrialMode, record_path: bool) -> Result<TrialReport, TcsError> {
        let learn = match mode {
            TrialMode::Explore => true,
            TrialMode::Exploit => self.params.learn_in_exploit,
            TrialMode::Static => false,
        };
        let explore = mode == TrialMode::Explore;
        let mut sc = std::mem::take(&mut self.scratch);
        let result = self.run_trial(mode, learn, explore, record_path, &mut sc);
        self.scratch = sc;
        result
    }

    /// The agent steps after which a trial times out: with the default
    /// timer a trial's `max_macro_steps` macro steps last at most `t_drop`
    /// agent steps each, and with `t_drop_timer = "action"`, under which a
    /// macro step that keeps switching action never times out, the trial
    /// gets that budget of agent steps in all (else unbounded).
    fn agent_step_limit(&self) -> usize {
        match self.params.t_drop_timer {
            TDropTimer::MacroStep => usize::MAX,
            TDropTimer::Action => self
                .params
                .max_macro_steps
                .saturating_mul(self.params.t_drop),
        }
    }

    /// Whether this trial advances the GA's clock: explore trials do, and
    /// exploit trials that learn only with `exploit_advances_clock`.
    fn ticks(&self, learn: bool, explore: bool) -> bool {
        explore || (learn && self.params.exploit_advances_clock)
    }

    /// One trial: macro steps until the goal or the macro-step limit. Each
    /// macro step forms \[M\] ([`Self::form_match_set`]), updates \[A\]-1
    /// ([`Self::update_previous`]), forms \[A\] ([`Self::form_action_set`])
    /// and runs the drop-decision cycle ([`Self::drop_cycle`]); the dropped
    /// \[A\] becomes \[A\]-1.
    fn run_trial(
        &mut self,
        mode: TrialMode,
        learn: bool,
        explore: bool,
        record_path: bool,
        sc: &mut Scratch,
    ) -> Result<TrialReport, TcsError> {
        for c in self.pop.classifiers_mut() {
            c.net.reset();
        }
        if self.ticks(learn, explore) && self.params.ga_clock == GaClock::Trials {
            self.time += 1.0;
        }
        let t0 = Instant::now();
        match mode {
            TrialMode::Static => {
                if !self.env.reset_static(&mut self.rng, &mut sc.obs) {
                    return Err(TcsError::NoStaticStart);
                }
            }
            _ => self.env.reset(&mut self.rng, &mut sc.obs),
        }
        self.times.environment += since(t0);
        scale_into(&sc.obs, self.env.bounds(), &mut sc.s);
        let mut report = TrialReport {
            path: record_path.then(|| {
                vec![PathPoint {
                    state: self.env.true_state(),
                    action: None,
                    new_match_set: false,
                    forced_drop: false,
                }]
            }),
            ..TrialReport::default()
        };
        sc.prev.clear();
        sc.prev_formed.clear();
        sc.evaluated.clear();
        let cover = explore || (mode == TrialMode::Exploit && self.params.cover_in_exploit);
        // [A]-1's agent steps and discounted external reward, once there is one.
        let mut prev = None;
        while report.macro_steps < self.params.max_macro_steps {
            let max_p = self.form_match_set(learn, explore, cover, sc, &mut report)?;
            // As in XCS: the action is chosen and [A] formed from [M] and its
            // prediction array as formed, before [A]-1's update and GA.
            let mut action = self.form_action_set(explore, sc, &mut report);
            if let (Some((ti, r)), true) = (prev, learn) {
                self.update_previous(ti, r, max_p, explore, sc, &mut report);
                if sc.a.is_empty() && !sc.m.is_empty() {
                    // The GA deleted every member of [A]: choose again from
                    // what is left of [M], so that an empty set never
                    // controls the agent.
                    self.prediction_array(&sc.m, &sc.s, &mut sc.pa);
                    action = self.form_action_set(explore, sc, &mut report);
                }
            }
            match self.drop_cycle(action, learn, explore, sc, &mut report) {
                CycleEnd::Goal | CycleEnd::Truncated => return Ok(report),
                CycleEnd::Dropped {
                    agent_steps,
                    reward,
                    discount,
                } => {
                    std::mem::swap(&mut sc.prev, &mut sc.a);
                    std::mem::swap(&mut sc.prev_formed, &mut sc.a_formed);
                    sc.s_prev.copy_from_slice(&sc.s_a);
                    prev = Some((agent_steps, discount * reward));
                }
            }
        }
        Ok(report)
    }

    /// Form \[M\] for the current state (covering if `cover`: explore
    /// trials, and exploit trials with `cover_in_exploit`), count the macro
    /// step and fill the prediction array; returns the best prediction
    /// (`None`: \[M\] is empty).
    fn form_match_set(
        &mut self,
        learn: bool,
        explore: bool,
        cover: bool,
        sc: &mut Scratch,
        report: &mut TrialReport,
    ) -> Result<Option<f64>, TcsError> {
        let t0 = Instant::now();
        self.match_set_reusing(&sc.s, &mut sc.m, &sc.evaluated, &mut sc.mark, &mut sc.rest);
        sc.evaluated.clear();
        self.times.match_set += since(t0);
        if cover {
            let t0 = Instant::now();
            let deletion0 = self.times.deletion;
            let (failed, created) =
                self.cover(&mut sc.m, &sc.s, [&mut sc.prev, &mut sc.prev_formed])?;
            self.times.covering += since(t0) - (self.times.deletion - deletion0);
            report.covering_failures += failed;
            report.covered += created;
            if sc.m.is_empty() && self.params.empty_match_set == EmptyMatchSet::Error {
                return Err(TcsError::CoveringGaveUp {
                    attempts: self.params.covering_attempts,
                    state: sc.s.clone(),
                });
            }
        }
        report.macro_steps += 1;
        if self.ticks(learn, explore) && self.params.ga_clock == GaClock::MacroSteps {
            self.time += 1.0;
        }
        Ok(self.prediction_array(&sc.m, &sc.s, &mut sc.pa))
    }

    /// \[A\]-1, which lasted `prev_ti` agent steps and earned the discounted
    /// external reward `reward` (0 in the paper's tasks), gets that plus the
    /// discounted best prediction `max_p` of the new state; then its GA
    /// (explore trials).
    fn update_previous(
        &mut self,
        prev_ti: usize,
        reward: f64,
        max_p: Option<f64>,
        explore: bool,
        sc: &mut Scratch,
        report: &mut TrialReport,
    ) {
        let p = &self.params;
        let macro_discount = match (p.reward_time, p.bootstrap_discount) {
            (RewardTime::MacroStepsToGo, BootstrapDiscount::PhiAndRho) => (-p.phi).exp(),
            _ => 1.0,
        };
        let target =
            reward + macro_discount * (-p.rho * prev_ti as f64).exp() * max_p.unwrap_or(0.0);
        self.update_set(&sc.prev, &sc.prev_formed, &sc.s_prev, target);
        if explore {
            let mut live = [
                &mut sc.m,
                &mut sc.prev,
                &mut sc.prev_formed,
                &mut sc.a,
                &mut sc.a_formed,
            ];
            report.ga_events += usize::from(self.run_ga_in(1, 2, &mut live));
        }
    }

    /// Choose the system action (a random one if \[M\] advocates none) and
    /// form \[A\] and its formed copy; returns the action.
    fn form_action_set(
        &mut self,
        explore: bool,
        sc: &mut Scratch,
        report: &mut TrialReport,
    ) -> usize {
        let action = match self.select_action(&sc.pa, explore) {
            Some(a) => a,
            None => {
                report.empty_match_sets += 1;
                self.rng.gen_range(0..self.env.n_actions())
            }
        };
        sc.a.clear();
        sc.a.extend(
            sc.m.iter()
                .copied()
                .filter(|&i| self.pop.classifiers()[i].act == Some(action)),
        );
        sc.a_formed.clear();
        sc.a_formed.extend_from_slice(&sc.a);
        sc.s_a.copy_from_slice(&sc.s);
        action
    }

    /// The drop-decision cycle: act, and after each agent step either stop
    /// (goal: \[A\] is rewarded; bump, `t_drop` or a drop decision: \[A\] is
    /// dropped) or let \[A\] decide the next action ([`Self::decide`]).
    fn drop_cycle(
        &mut self,
        mut action: usize,
        learn: bool,
        explore: bool,
        sc: &mut Scratch,
        report: &mut TrialReport,
    ) -> CycleEnd {
        let mut ti = 0usize;
        // Agent steps the timeout counts: all of the macro step's, or (with
        // `t_drop_timer = "action"`) those since the last action switch.
        let mut timer = 0usize;
        let agent_step_limit = self.agent_step_limit();
        let mut reward = 0.0;
        loop {
            let t0 = Instant::now();
            let out = self.env.step(action, &mut self.rng, &mut sc.obs);
            self.times.environment += since(t0);
            reward += out.reward;
            sc.evaluated.clear();
            report.agent_steps += 1;
            ti += 1;
            timer += 1;
            if self.ticks(learn, explore) && self.params.ga_clock == GaClock::AgentSteps {
                self.time += 1.0;
            }
            scale_into(&sc.obs, self.env.bounds(), &mut sc.s);
            if let Some(path) = report.path.as_mut() {
                path.push(PathPoint {
                    state: self.env.true_state(),
                    action: Some(action),
                    new_match_set: ti == 1,
                    forced_drop: out.forced_drop,
                });
            }
            if out.done {
                report.reached_goal = true;
                if learn {
                    self.reward_goal(reward, ti, explore, sc, report);
                }
                return CycleEnd::Goal;
            }
            if out.truncated || report.agent_steps >= agent_step_limit {
                return CycleEnd::Truncated;
            }
            let dropped = if out.forced_drop {
                report.drops.forced += 1;
                true
            } else if timer >= self.params.t_drop {
                report.drops.t_drop += 1;
                true
            } else {
                match self.decide(explore, sc, report) {
                    Some(next) => {
                        if next != action {
                            report.action_switches += 1;
                            action = next;
                            if self.params.t_drop_timer == TDropTimer::Action {
                                timer = 0;
                            }
                        }
                        false
                    }
                    None => true,
                }
            };
            if dropped {
                return CycleEnd::Dropped {
                    agent_steps: ti,
                    reward,
                    discount: self.reward_discount(report),
                };
            }
        }
    }

    /// `exp(-phi t_t)`, the discount of an external reward received now,
    /// with `t_t` as `reward_time` says.
    fn reward_discount(&self, report: &TrialReport) -> f64 {
        let p = &self.params;
        let tt = match p.reward_time {
            RewardTime::MacroSteps => report.macro_steps,
            RewardTime::AgentSteps => report.agent_steps,
            RewardTime::MacroStepsToGo => 1,
        };
        (-p.phi * tt as f64).exp()
    }

    /// \[A\] reached a terminal state after `ti` agent steps: update it with
    /// the discounted reward of its macro step, then its GA (explore trials).
    fn reward_goal(
        &mut self,
        reward: f64,
        ti: usize,
        explore: bool,
        sc: &mut Scratch,
        report: &mut TrialReport,
    ) {
        let own = match self.params.goal_discount {
            GoalDiscount::Phi => 1.0,
            GoalDiscount::PhiAndRho => (-self.params.rho * ti as f64).exp(),
        };
        let target = self.reward_discount(report) * own * reward;
        self.update_set(&sc.a, &sc.a_formed, &sc.s_a, target);
        if explore {
            let mut live = [&mut sc.a, &mut sc.a_formed];
            report.ga_events += usize::from(self.run_ga_in(0, 1, &mut live));
        }
    }

    /// Every member of \[A\] processes the new state. Returns the action
    /// \[A\] now advocates, with \[A\] pruned to the members that advocate
    /// it, or `None` (the drop counted) if \[A\] is to be dropped:
    ///
    /// - no member matches;
    /// - some match: a member picked as in action selection decides; if it
    ///   does not match, \[A\] keeps the non-matching members and drops;
    ///   if it matches, the non-matching members leave;
    /// - the matching members disagree: a member picked as in action
    ///   selection decides (or, with `decide = "prediction_array"`, an
    ///   action picked from their prediction array), and the members
    ///   advocating another action leave.
    ///
    /// Picks are roulettes in explore trials and greedy in exploit trials,
    /// or greedy in both with `greedy_cycle`.
    fn decide(
        &mut self,
        explore: bool,
        sc: &mut Scratch,
        report: &mut TrialReport,
    ) -> Option<usize> {
        if sc.a.is_empty() {
            report.drops.no_match += 1;
            return None;
        }
        // Roulette in explore trials, unless the cycle's choices are greedy.
        let explore = explore && !self.params.greedy_cycle;
        let t0 = Instant::now();
        self.evaluate(&sc.a, &sc.s);
        self.times.action_set += since(t0);
        sc.evaluated.clear();
        sc.evaluated.extend_from_slice(&sc.a);
        let cls = self.pop.classifiers();
        let n_match = sc.a.iter().filter(|&&i| cls[i].act.is_some()).count();
        if n_match == 0 {
            report.drops.no_match += 1;
            return None;
        }
        if n_match < sc.a.len() {
            let pick = self.pick_member(&sc.a, &sc.s, explore);
            let cls = self.pop.classifiers();
            let pick_matches = cls[pick].act.is_some();
            sc.keep.clear();
            sc.keep.extend(
                sc.a.iter()
                    .copied()
                    .filter(|&i| cls[i].act.is_some() == pick_matches),
            );
            std::mem::swap(&mut sc.a, &mut sc.keep);
            if !pick_matches {
                report.drops.partial_match += 1;
                return None;
            }
        }
        let cls = self.pop.classifiers();
        let a0 = cls[sc.a[0]].act;
        if sc.a.iter().all(|&i| cls[i].act == a0) {
            return a0;
        }
        let winner = match self.params.decide {
            Decide::Member => {
                let pick = self.pick_member(&sc.a, &sc.s, explore);
                self.pop.classifiers()[pick].act
            }
            Decide::PredictionArray => {
                self.prediction_array(&sc.a, &sc.s, &mut sc.pa_a);
                self.select_action(&sc.pa_a, explore)
            }
        };
        let cls = self.pop.classifiers();
        sc.a.retain(|&i| cls[i].act == winner);
        winner
    }

    /// Every classifier processes `s`; `m` receives those that match and
    /// advocate an action.
    fn match_set(&mut self, s: &[f64], m: &mut Vec<usize>) {
        self.match_set_reusing(s, m, &[], &mut Vec::new(), &mut Vec::new());
    }

    /// [`Self::match_set`], except that the classifiers in `done` have
    /// already processed `s` at this agent step (members of a dropped \[A\]):
    /// their result is reused, so every classifier's network steps once per
    /// agent step. `mark` and `rest` are scratch buffers.
    fn match_set_reusing(
        &mut self,
        s: &[f64],
        m: &mut Vec<usize>,
        done: &[usize],
        mark: &mut Vec<bool>,
        rest: &mut Vec<usize>,
    ) {
        let netp = self.params.net;
        let env = &self.env;
        if !done.is_empty() {
            let n = self.pop.classifiers().len();
            mark.clear();
            mark.resize(n, false);
            for &i in done {
                mark[i] = true;
            }
            rest.clear();
            rest.extend((0..n).filter(|&i| !mark[i]));
            N::activate_set(
                self.pop.classifiers_mut(),
                rest,
                s,
                &netp,
                |c| &mut c.net,
                |c, a| c.act = a.advocated(|a| env.decode(a)),
            );
            self.collect_matching(m);
            return;
        }
        let eval = |cls: &mut [Classifier<N>]| {
            N::activate_all(
                cls,
                s,
                &netp,
                |c| &mut c.net,
                |c, a| c.act = a.advocated(|a| env.decode(a)),
            );
        };
        let cls = self.pop.classifiers_mut();
        if self.params.parallel_matching {
            cls.par_chunks_mut(256).for_each(eval);
        } else {
            eval(cls);
        }
        self.collect_matching(m);
    }

    /// `m` receives the classifiers whose last activation matched and
    /// advocated an action.
    fn collect_matching(&self, m: &mut Vec<usize>) {
        m.clear();
        m.extend(
            self.pop
                .classifiers()
                .iter()
                .enumerate()
                .filter(|(_, c)| c.act.is_some())
                .map(|(i, _)| i),
        );
    }

    /// Members of `set` process `s`.
    fn evaluate(&mut self, set: &[usize], s: &[f64]) {
        let netp = self.params.net;
        let env = &self.env;
        N::activate_set(
            self.pop.classifiers_mut(),
            set,
            s,
            &netp,
            |c| &mut c.net,
            |c, a| c.act = a.advocated(|a| env.decode(a)),
        );
    }

    /// Create classifiers for every action missing from \[M\]. An action no
    /// random network advocates within the bound stays missing (counted in the
    /// return value): in some states no network can (a spiking network is
    /// silent for the first steps when every input is near 0); an \[M\] left
    /// empty is handled by the caller (`Params::empty_match_set`). Returns
    /// (failures, classifiers created).
    ///
    /// `other` are the other live index sets (\[A\]-1 and its formed copy),
    /// kept valid when covering deletes.
    fn cover(
        &mut self,
        m: &mut Vec<usize>,
        s: &[f64],
        other: [&mut Vec<usize>; 2],
    ) -> Result<(usize, usize), TcsError> {
        let [o1, o2] = other;
        let mut failures = 0;
        let mut created = 0;
        let n_actions = self.env.n_actions();
        for action in 0..n_actions {
            if m.iter()
                .any(|&i| self.pop.classifiers()[i].act == Some(action))
            {
                continue;
            }
            let set_size: f64 = m
                .iter()
                .map(|&i| f64::from(self.pop.classifiers()[i].numerosity))
                .sum::<f64>()
                + 1.0;
            let mut found = None;
            for _ in 0..self.params.covering_attempts {
                let mut net =
                    N::random(s.len(), &self.params.init, &self.params.net, &mut self.rng);
                let a = net.activate(s, &self.params.net);
                if a.matches() && self.env.decode(a) == Some(action) {
                    found = Some(net);
                    break;
                }
            }
            let Some(net) = found else {
                failures += 1;
                continue;
            };
            let mut cl = Classifier::new(
                net,
                s.len(),
                self.params.initial_error,
                self.params.initial_fitness,
                self.time,
                set_size,
            );
            cl.act = Some(action);
            let i = self.pop.push(cl);
            m.push(i);
            created += 1;
            let t0 = Instant::now();
            while self.pop.numerosity() > self.params.population as u64 {
                let p = &self.params;
                self.pop.delete_one(
                    p.theta_del,
                    p.delta,
                    &mut self.rng,
                    &mut [&mut *m, &mut *o1, &mut *o2],
                );
            }
            self.times.deletion += since(t0);
        }
        Ok((failures, created))
    }

    /// The prediction array over `m` (\[M\], or \[A\] when its members
    /// disagree; every member matches) into `pa` (one entry per action);
    /// returns the best value, if any action is advocated.
    fn prediction_array(&self, m: &[usize], s: &[f64], pa: &mut [PaEntry]) -> Option<f64> {
        let cls = self.pop.classifiers();
        with_prefetch!(cls.len(), P => pa_sums::<N, P>(cls, m, s, self.params.x0, pa));
        pa.iter()
            .filter_map(PaEntry::value)
            .fold(None, |best: Option<f64>, v| {
                Some(best.map_or(v, |b| b.max(v)))
            })
    }

    /// Explore: roulette on the prediction-array values (uniform among the
    /// advocated actions if none is positive); exploit: the best (lowest index on ties).
    fn select_action(&mut self, pa: &[PaEntry], explore: bool) -> Option<usize> {
        let present = || {
            pa.iter()
                .enumerate()
                .filter_map(|(a, e)| e.value().map(|v| (a, v)))
        };
        present().next()?;
        if explore {
            let total: f64 = present().map(|(_, v)| v.max(0.0)).sum();
            if total > 0.0 && total.is_finite() {
                let mut pick = self.rng.gen::<f64>() * total;
                let mut last = 0;
                for (a, v) in present() {
                    last = a;
                    pick -= v.max(0.0);
                    if pick <= 0.0 && v > 0.0 {
                        return Some(a);
                    }
                }
                return Some(last);
            }
            let n = present().count();
            let k = self.rng.gen_range(0..n);
            return present().nth(k).map(|(a, _)| a);
        }
        let mut best: Option<(usize, f64)> = None;
        for (a, v) in present() {
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((a, v));
            }
        }
        best.map(|(a, _)| a)
    }

    /// Pick a member of \[A\] by fitness-weighted payoff `F p(s)` (fitness
    /// alone if no weight is positive): roulette on explore, the best on exploit.
    fn pick_member(&mut self, set: &[usize], s: &[f64], explore: bool) -> usize {
        let cls = self.pop.classifiers();
        let x0 = self.params.x0;
        let by_payoff = set
            .iter()
            .any(|&i| cls[i].fitness * cls[i].prediction(s, x0) > 0.0);
        let w = |i: usize| {
            if by_payoff {
                cls[i].fitness * cls[i].prediction(s, x0)
            } else {
                cls[i].fitness
            }
        };
        if explore {
            ga::roulette_by(set, w, &mut self.rng)
        } else {
            let mut best = set[0];
            for &i in &set[1..] {
                if w(i) > w(best) {
                    best = i;
                }
            }
            best
        }
    }

    /// Update the members of `set` towards `target` (prediction state `s`).
    fn update_set(&mut self, set: &[usize], formed: &[usize], s: &[f64], target: f64) {
        if set.is_empty() {
            return;
        }
        #[cfg(test)]
        self.updates.push((set.to_vec(), target));
        let t0 = Instant::now();
        let p = &self.params;
        let cls = self.pop.classifiers_mut();
        let size_niche = match p.set_size_niche {
            Niche::Formed => formed,
            Niche::Survivors => set,
        };
        let set_num: f64 = size_niche
            .iter()
            .map(|&i| f64::from(cls[i].numerosity))
            .sum();
        // Gradient descent: each member's step scaled by its share of the
        // set's fitness, before this update changes it.
        let fit_sum: f64 = match p.prediction_update {
            PredictionUpdate::Nlms => 0.0,
            PredictionUpdate::Gradient => set.iter().map(|&i| cls[i].fitness).sum(),
        };
        for &i in set {
            let c = &mut cls[i];
            c.experience += 1;
            let pred = c.prediction(s, p.x0);
            c.error = mam(c.error, (target - pred).abs(), c.experience, p.beta);
            let eta = if fit_sum > 0.0 {
                p.eta * c.fitness / fit_sum
            } else {
                p.eta
            };
            nlms_update(&mut c.weights, s, p.x0, eta, target, pred);
            c.set_size = mam(c.set_size, set_num, c.experience, p.beta);
        }
        let niche = match p.fitness_niche {
            Niche::Formed => formed,
            Niche::Survivors => set,
        };
        // Members of the formed niche that were never updated have no error
        // estimate yet (error 0 would make them perfectly accurate and swamp
        // the sum): only experienced classifiers count, as in XCS, where
        // every member of the updated set has just been updated.
        let acc_sum: f64 = niche
            .iter()
            .filter(|&&i| cls[i].experience > 0)
            .map(|&i| accuracy(cls[i].error, p.eps0, p.alpha, p.nu) * f64::from(cls[i].numerosity))
            .sum();
        let shared = match p.fitness_update {
            Niche::Formed => formed,
            Niche::Survivors => set,
        };
        for &i in shared {
            let c = &mut cls[i];
            if c.experience == 0 {
                continue;
            }
            let k = accuracy(c.error, p.eps0, p.alpha, p.nu) * f64::from(c.numerosity);
            c.fitness += p.beta * (k / acc_sum - c.fitness);
        }
        self.times.update += since(t0);
    }

    /// Run the GA in `live[which]` (the surviving, updated set) if its
    /// trigger fires (returns whether it did). `live[formed]` is the same set
    /// as formed from \[M\]; with `ga_niche = "formed"` the trigger and the
    /// time stamps use it, else `live[which]`, and with `ga_parents =
    /// "formed"` the parents are drawn from it, else from `live[which]`.
    /// The GA runs only after an update: never when `live[which]` is empty.
    /// Every set in `live` is kept valid across deletions.
    fn run_ga_in(&mut self, which: usize, formed: usize, live: &mut [&mut Vec<usize>]) -> bool {
        let p = self.params.clone();
        let now = self.time;
        let niche = match p.ga_niche {
            Niche::Formed => formed,
            Niche::Survivors => which,
        };
        if live[which].is_empty()
            || !ga::should_run(self.pop.classifiers(), live[niche], now, p.theta_ga)
        {
            return false;
        }
        let t0 = Instant::now();
        for &i in live[niche].iter() {
            self.pop.classifiers_mut()[i].ts = now;
        }
        let set: &[usize] = match p.ga_parents {
            Niche::Formed => live[formed],
            Niche::Survivors => live[which],
        };
        let parents = [
            ga::roulette(self.pop.classifiers(), set, &mut self.rng),
            ga::roulette(self.pop.classifiers(), set, &mut self.rng),
        ];
        let mut children = Vec::with_capacity(2);
        for &pi in &parents {
            children.push(ga::offspring(
                &self.pop.classifiers()[pi],
                &p,
                now,
                &mut self.rng,
            ));
        }
        for child in children {
            let subsumer = if p.ga_subsumption {
                parents.iter().copied().find(|&pi| {
                    let par = &self.pop.classifiers()[pi];
                    par.experience > p.theta_sub
                        && par.error < p.eps0
                        && ga::more_general(&par.net, &child.net, &self.probes, &p.net, |a| {
                            self.env.decode(a)
                        })
                })
            } else {
                None
            };
            match subsumer {
                Some(pi) => self.pop.add_copy(pi),
                None => {
                    self.pop.insert(child);
                }
            }
        }
        self.times.ga += since(t0);
        let t0 = Instant::now();
        while self.pop.numerosity() > p.population as u64 {
            self.pop
                .delete_one(p.theta_del, p.delta, &mut self.rng, live);
        }
        self.times.deletion += since(t0);
        true
    }
}

#[cfg(test)]
mod tests;
