//! The drop-decision cycle, branch by branch, on a scripted environment with
//! scripted networks; covering; invariants; determinism.

use super::*;
use crate::env::{Outcome, StateError};
use crate::lcs::testnet::Scripted;
use crate::lcs::Params;
use crate::net::Activation;

/// A corridor: the goal is reached after `goal_after` agent steps; action =
/// first output bit (0 or 1). Records the actions it was given. At agent
/// step `force_at` it forces a drop (as the robot's bumpers do).
#[derive(Clone, Debug)]
struct ScriptEnv {
    goal_after: usize,
    t: usize,
    actions: Vec<usize>,
    decodes: bool,
    force_at: Option<usize>,
    /// Reward paid at every agent step before the goal.
    step_reward: f64,
    /// The agent step at which the trial is truncated.
    truncate_at: Option<usize>,
}

const BOUNDS: [(f64, f64); 2] = [(0.0, 100.0), (0.0, 1.0)];

impl ScriptEnv {
    fn new(goal_after: usize) -> Self {
        Self {
            goal_after,
            t: 0,
            actions: Vec::new(),
            decodes: true,
            force_at: None,
            step_reward: 0.0,
            truncate_at: None,
        }
    }
}

impl Environment for ScriptEnv {
    fn state_dim(&self) -> usize {
        2
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn bounds(&self) -> &[(f64, f64)] {
        &BOUNDS
    }
    fn state_names(&self) -> &[&'static str] {
        &["t", "zero"]
    }
    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R, obs: &mut [f64]) {
        self.t = 0;
        obs.copy_from_slice(&[0.0, 0.0]);
    }
    fn reset_static<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) -> bool {
        self.reset(rng, obs);
        true
    }
    fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R, obs: &mut [f64]) -> Outcome {
        self.t += 1;
        self.actions.push(action);
        obs.copy_from_slice(&[self.t as f64, 0.0]);
        let done = self.t >= self.goal_after;
        Outcome {
            reward: if done { 1000.0 } else { self.step_reward },
            done,
            forced_drop: self.force_at == Some(self.t),
            truncated: self.truncate_at == Some(self.t),
        }
    }
    fn decode(&self, a: Activation) -> Option<usize> {
        self.decodes.then_some(usize::from(!a.out1))
    }
    fn true_state(&self) -> Vec<f64> {
        vec![self.t as f64]
    }
    fn true_state_names(&self) -> &[&'static str] {
        &["t"]
    }
    fn set_true_state(&mut self, _: &[f64], _: &mut [f64]) -> Result<(), StateError> {
        Ok(())
    }
}

/// Scripted outputs: `Some((out1, out2))` matches, `None` does not.
type Bits = Option<(bool, bool)>;

const A0: Option<(bool, bool)> = Some((true, false)); // advocates action 0
const A1: Option<(bool, bool)> = Some((false, false)); // advocates action 1
const NO: Option<(bool, bool)> = None; // does not match

/// The branch tests pin the cycle with the paper's formula read with `t_t`
/// = macro steps so far (`RewardTime::MacroSteps`); the default
/// `MacroStepsToGo` targets have their own test.
fn params(t_drop: usize) -> CheckedParams {
    params_with(t_drop, RewardTime::MacroSteps)
}

fn params_with(t_drop: usize, reward_time: RewardTime) -> CheckedParams {
    Params {
        t_drop,
        learn_in_exploit: true,
        reward_time,
        ..Params::default()
    }
    .check()
    .unwrap()
}

/// An engine whose population is the scripted classifiers, each with
/// prediction `w0` and fitness `f`.
fn engine(
    scripts: &[(&[Bits], f64, f64)],
    goal_after: usize,
    t_drop: usize,
) -> Tcs<Scripted, ScriptEnv> {
    engine_with(scripts, goal_after, params(t_drop))
}

/// [`engine`] with the given parameters.
fn engine_with(
    scripts: &[(&[Bits], f64, f64)],
    goal_after: usize,
    params: CheckedParams,
) -> Tcs<Scripted, ScriptEnv> {
    let mut pop = Population::new();
    for (k, (script, w0, f)) in scripts.iter().enumerate() {
        let mut c = Classifier::new(Scripted::script(k as u32, script), 2, 0.0, *f, 0.0, 1.0);
        c.weights[0] = *w0;
        pop.push(c);
    }
    let state = TcsState {
        population: pop,
        rng: rng_from_seed(1),
        time: 0.0,
    };
    Tcs::from_state(params, ScriptEnv::new(goal_after), state)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn goal_target(macro_steps: usize) -> f64 {
    (-0.45 * macro_steps as f64).exp() * 1000.0
}

fn delayed_target(ti: usize, max_p: f64) -> f64 {
    (-0.005 * ti as f64).exp() * max_p
}

#[test]
fn all_agree_and_persist() {
    let mut t = engine(&[(&[A0], 100.0, 0.5), (&[A0], 50.0, 0.5)], 5, 20);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!((r.macro_steps, r.agent_steps, r.reached_goal), (1, 5, true));
    assert_eq!(r.drops, DropCounts::default());
    assert_eq!(t.updates.len(), 1);
    assert_eq!(t.updates[0].0, vec![0, 1]);
    assert!(close(t.updates[0].1, goal_target(1)));
    assert!(t
        .population()
        .classifiers()
        .iter()
        .all(|c| c.experience == 1));
}

#[test]
fn none_match_drops() {
    // 0 and 1 match at [M] and stop matching at the next state, so [A] is
    // dropped; the new [M] on that state reuses their result (they do not
    // match) and holds 2, which now advocates action 0
    let s: &[Bits] = &[A0, NO, A0];
    let mut t = engine(
        &[(s, 100.0, 0.5), (s, 100.0, 0.5), (&[A1, A0], 50.0, 0.5)],
        3,
        20,
    );
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!(r.drops.no_match, 1);
    assert_eq!((r.macro_steps, r.agent_steps), (2, 3));
    // [A]-1 = {0, 1}, 1 agent step long, target from the PA of {2} = 50
    assert_eq!(t.updates[0].0, vec![0, 1]);
    assert!(close(t.updates[0].1, delayed_target(1, 50.0)));
    assert_eq!(t.updates[1].0, vec![2]);
    assert!(close(t.updates[1].1, goal_target(2)));
}

/// One network evaluation per classifier per agent step: members of a
/// dropped [A] already processed the state on which the next [M] forms, and
/// are not stepped again on it.
#[test]
fn a_dropped_set_is_not_evaluated_twice_on_one_state() {
    let s: &[Bits] = &[A0, NO, A0];
    let mut t = engine(&[(s, 100.0, 0.5), (&[A1, A0], 50.0, 0.5)], 3, 20);
    t.trial(TrialMode::Exploit, false).unwrap();
    // classifier 0: [M] at the start, the drop decision after step 1; the
    // second [M] reuses that result. Classifier 1: the two [M] formations.
    let pos: Vec<usize> = t
        .population()
        .classifiers()
        .iter()
        .map(|c| c.net.pos)
        .collect();
    assert_eq!(pos[0], 2);
}

/// With `fitness_niche = "formed"`, members of [A] as formed that left it
/// and were never updated (error 0, experience 0) do not count in the
/// relative-accuracy sum.
#[test]
fn unexperienced_members_of_the_formed_niche_do_not_swamp_accuracy() {
    let p = Params {
        t_drop: 20,
        learn_in_exploit: true,
        reward_time: RewardTime::MacroSteps,
        fitness_niche: Niche::Formed,
        ..Params::default()
    }
    .check()
    .unwrap();
    // as some_match_and_the_pick_matches: [A] as formed = {0, 1}, only 0
    // survives and is updated
    let mut t = engine_with(&[(&[A0], 100.0, 0.9), (&[A0, NO], 100.0, 0.1)], 3, p);
    t.trial(TrialMode::Exploit, false).unwrap();
    let c = &t.population().classifiers()[0];
    // 0 is the only experienced member: relative accuracy 1
    assert!(close(c.fitness, 0.9 + 0.2 * (1.0 - 0.9)), "{}", c.fitness);
}

/// `fitness_update = "formed"`: a member of [A] as formed that left it in
/// the cycle has its fitness shared over that niche too (its prediction and
/// error untouched); by default only the survivors' fitness moves.
#[test]
fn fitness_update_formed_shares_fitness_with_the_pruned_members() {
    let run = |fitness_update| {
        let p = Params {
            t_drop: 20,
            learn_in_exploit: true,
            reward_time: RewardTime::MacroSteps,
            fitness_niche: Niche::Formed,
            fitness_update,
            ..Params::default()
        }
        .check()
        .unwrap();
        // [A] as formed = {0, 1}; only 0 survives and is updated
        let mut t = engine_with(&[(&[A0], 100.0, 0.9), (&[A0, NO], 100.0, 0.1)], 3, p);
        let pruned = &mut t.pop.classifiers_mut()[1];
        pruned.experience = 5;
        pruned.error = 0.0;
        t.trial(TrialMode::Exploit, false).unwrap();
        let cls = t.population().classifiers();
        assert_eq!(cls[1].experience, 5);
        assert_eq!(cls[1].error, 0.0);
        (cls[0].fitness, cls[1].fitness)
    };
    // 0's error (|637.6 - 100|) leaves it almost no share; 1 (error 0) has
    // nearly all of it
    let (f0, f1) = run(Niche::Survivors);
    assert!((f0 - 0.72).abs() < 1e-6 && f1 == 0.1, "{f0} {f1}");
    let (f0, f1) = run(Niche::Formed);
    assert!(
        (f0 - 0.72).abs() < 1e-6 && (f1 - 0.28).abs() < 1e-6,
        "{f0} {f1}"
    );
}

#[test]
fn fitness_update_formed_needs_the_formed_fitness_niche() {
    let e = Params {
        fitness_update: Niche::Formed,
        ..Params::default()
    }
    .check()
    .unwrap_err();
    assert_eq!(e.field, "fitness_update");
}

/// The GA in [A]-1 deletes the only advocate of the action the prediction
/// array offers. The action is chosen and [A] formed before that GA (as in
/// XCS); when the deletion empties [A], the action is chosen again from what
/// is left of [M], so an empty [A] never controls the agent.
#[test]
fn a_ga_deletion_never_leaves_an_empty_action_set_in_control() {
    let p = Params {
        t_drop: 1,
        theta_ga: 0.0,
        population: 4,
        reward_time: RewardTime::MacroSteps,
        ..Params::default()
    }
    .check()
    .unwrap();
    // 0 (action 0, p 100) and 1 (action 1, p 0) form [M] first: explore
    // picks action 0, [A] = {0}, dropped after one step (t_drop 1). At the
    // second [M] (goal after 3 agent steps), 0 and 1 no longer match; 2 is the only advocate of
    // action 1 (p 1000) and covering adds an advocate of action 0 (p 0), so
    // action 1 is chosen. The GA in [A]-1 = {0} then adds two offspring
    // and deletes two classifiers; 2's huge action-set size makes it the
    // first to go.
    let scripts: &[(&[Bits], f64, f64)] = &[
        (&[A0, NO], 100.0, 0.5),
        (&[A1, NO], 0.0, 0.5),
        (&[NO, A1], 1000.0, 0.5),
    ];
    let mut t = engine_with(scripts, 3, p);
    t.pop.classifiers_mut()[2].set_size = 1e12;
    let r = t.trial(TrialMode::Explore, false).unwrap();
    assert!(r.ga_events >= 1);
    assert_eq!(r.agent_steps, 3);
    assert!(
        t.population()
            .classifiers()
            .iter()
            .all(|c| c.set_size < 1e12),
        "the advocate of action 1 was deleted"
    );
    // the second action comes from a live advocate: no empty [A] was
    // dropped for want of members
    assert_eq!(r.drops.no_match, 0, "{r:?}");
    assert_eq!(t.env().actions[..2], [0, 0]);
}

/// `ga_parents` picks the set the GA's parents come from. [A] as formed is
/// {0, 1}; 1 stops matching after the first agent step and is pruned (its
/// `F p` is 0, so the drop decision keeps the matching 0), but its fitness
/// is by far the largest: drawn from [A] as formed, both parents are 1.
#[test]
fn ga_parents_come_from_the_survivors_or_from_the_set_as_formed() {
    let copies_of_1 = |ga_parents| {
        let p = Params {
            t_drop: 20,
            theta_ga: 0.0,
            reward_time: RewardTime::MacroSteps,
            ga_subsumption: false,
            ga_parents,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(&[(&[A0], 100.0, 0.9), (&[A0, NO], 0.0, 1e6)], 3, p);
        let r = t.trial(TrialMode::Explore, false).unwrap();
        assert_eq!((r.macro_steps, r.ga_events), (1, 1), "{r:?}");
        assert_eq!(t.updates[0].0, vec![0]);
        let script_1 = t.population().classifiers()[1].net.script.clone();
        t.population()
            .classifiers()
            .iter()
            .filter(|c| c.net.script == script_1)
            .count()
    };
    assert_eq!(copies_of_1(Niche::Survivors), 1);
    assert_eq!(copies_of_1(Niche::Formed), 3);
}

/// With `cover_in_exploit`, exploit trials cover as explore trials do;
/// without it they leave the population alone, and static-start trials
/// never cover.
#[test]
fn exploit_trials_cover_only_when_asked() {
    let run = |cover_in_exploit, mode| {
        let p = Params {
            cover_in_exploit,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t: Tcs<Scripted, _> = Tcs::new(p, ScriptEnv::new(3), 9);
        let r = t.trial(mode, false).unwrap();
        (r.covered, t.population().len())
    };
    assert_eq!(run(false, TrialMode::Exploit), (0, 0));
    let (covered, len) = run(true, TrialMode::Exploit);
    assert!(covered >= 2 && len == covered, "{covered} {len}");
    assert_eq!(run(true, TrialMode::Static), (0, 0));
    assert!(run(false, TrialMode::Explore).0 >= 2);
}

/// `bootstrap_discount = "rho"` drops the extra `exp(-phi)` of
/// `macro_steps_to_go` from the bootstrapped target; `set_size_niche =
/// "formed"` estimates the action-set size over [A] as formed.
#[test]
fn bootstrap_discount_and_set_size_niche_switches() {
    let mut t = engine(&[(&[A0], 100.0, 0.5)], 5, 2);
    t.params = Params {
        t_drop: 2,
        learn_in_exploit: true,
        bootstrap_discount: BootstrapDiscount::Rho,
        ..Params::default()
    }
    .check()
    .unwrap();
    t.trial(TrialMode::Exploit, false).unwrap();
    assert!(close(t.updates[0].1, delayed_target(2, 100.0)));
    assert!(close(t.updates[2].1, goal_target(1)));

    let size = |niche| {
        let p = Params {
            t_drop: 20,
            learn_in_exploit: true,
            set_size_niche: niche,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(&[(&[A0], 100.0, 0.9), (&[A0, NO], 100.0, 0.1)], 3, p);
        t.trial(TrialMode::Exploit, false).unwrap();
        t.population().classifiers()[0].set_size
    };
    assert_eq!(size(Niche::Survivors), 1.0);
    assert_eq!(size(Niche::Formed), 2.0);
}

/// `goal_discount = "phi_and_rho"` charges the terminal macro step
/// `exp(-rho t_i)` for its own agent steps; the default does not.
#[test]
fn goal_discount_switch() {
    let goal = |goal_discount| {
        let p = Params {
            t_drop: 20,
            learn_in_exploit: true,
            goal_discount,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(&[(&[A0], 100.0, 0.5)], 5, p);
        let r = t.trial(TrialMode::Exploit, false).unwrap();
        assert_eq!((r.macro_steps, r.agent_steps, r.reached_goal), (1, 5, true));
        assert_eq!(t.updates.len(), 1);
        t.updates[0].1
    };
    assert!(close(goal(GoalDiscount::Phi), goal_target(1)));
    assert!(close(
        goal(GoalDiscount::PhiAndRho),
        goal_target(1) * (-0.005_f64 * 5.0).exp()
    ));
}

/// Rewards before the terminal state enter the delayed target; a truncated
/// trial ends without updating its last action set.
#[test]
fn rewards_before_the_goal_enter_the_target_and_truncation_ends_the_trial() {
    let mut t = engine(&[(&[A0], 100.0, 0.5)], 6, 2);
    t.env.step_reward = 3.0;
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!((r.macro_steps, r.agent_steps), (3, 6));
    // [A]-1 lasted 2 agent steps and earned 2 x 3, discounted by
    // exp(-phi t_t) with t_t = 1 macro step so far
    let r1 = (-0.45f64).exp() * 6.0;
    assert!(close(t.updates[0].1, r1 + delayed_target(2, 100.0)));
    // the terminal set (agent steps 5 and 6) earned 3 before the goal's 1000
    assert!(close(t.updates[2].1, (-0.45f64 * 3.0).exp() * 1003.0));

    let mut t = engine(&[(&[A0], 100.0, 0.5)], 5, 20);
    t.env.truncate_at = Some(3);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!(
        (r.macro_steps, r.agent_steps, r.reached_goal),
        (1, 3, false)
    );
    assert!(t.updates.is_empty());
}

#[test]
fn t_drop_ends_the_macro_step() {
    let mut t = engine(&[(&[A0], 100.0, 0.5)], 5, 2);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!((r.macro_steps, r.agent_steps), (3, 5));
    assert_eq!(r.drops.t_drop, 2);
    assert_eq!(t.updates.len(), 3);
    assert!(close(t.updates[0].1, delayed_target(2, 100.0)));
    let p1 = t.updates[1].1;
    assert!(
        p1 < 100.0 && p1 > 0.0,
        "second delayed target from the updated prediction"
    );
    assert!(close(t.updates[2].1, goal_target(3)));
}

#[test]
fn macro_steps_to_go_discounts_every_macro_step() {
    // as t_drop_ends_the_macro_step, with the default reward clock: every
    // target carries one factor exp(-phi); the terminal one is exp(-phi) r
    let mut t = engine(&[(&[A0], 100.0, 0.5)], 5, 2);
    t.params = params_with(2, RewardTime::MacroStepsToGo);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!((r.macro_steps, r.agent_steps), (3, 5));
    assert_eq!(t.updates.len(), 3);
    let phi = (-0.45f64).exp();
    assert!(close(t.updates[0].1, phi * delayed_target(2, 100.0)));
    assert!(close(t.updates[2].1, goal_target(1)));
}

#[test]
fn some_match_and_the_pick_matches() {
    // classifier 0 always matches and has the larger F*p; 1 stops matching
    let mut t = engine(&[(&[A0], 100.0, 0.9), (&[A0, NO], 100.0, 0.1)], 3, 20);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!((r.macro_steps, r.agent_steps), (1, 3));
    assert_eq!(r.drops, DropCounts::default());
    // only the matching one stays in [A] and is updated
    assert_eq!(t.updates, vec![(vec![0], t.updates[0].1)]);
    assert!(close(t.updates[0].1, goal_target(1)));
    assert_eq!(t.population().classifiers()[1].experience, 0);
}

#[test]
fn some_match_and_the_pick_does_not_match() {
    // classifier 1 has the larger F*p but stops matching: the matching one
    // (0) is removed, 1 stays as [A] and the cycle ends
    let mut t = engine(&[(&[A0], 100.0, 0.1), (&[A0, NO], 200.0, 0.9)], 2, 20);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!(r.drops.partial_match, 1);
    assert_eq!((r.macro_steps, r.agent_steps), (2, 2));
    // [A]-1 = {1}, updated with the PA of the new [M] = {0}: 100
    assert_eq!(t.updates[0].0, vec![1]);
    assert!(close(t.updates[0].1, delayed_target(1, 100.0)));
    assert_eq!(t.updates[1].0, vec![0]);
    assert!(close(t.updates[1].1, goal_target(2)));
}

#[test]
fn members_disagree_and_a_winner_is_picked() {
    // both advocate 0 at [M]; then 1 switches to action 1 and wins (larger F*p)
    let mut t = engine(&[(&[A0], 100.0, 0.1), (&[A0, A1], 100.0, 0.9)], 2, 20);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!((r.macro_steps, r.agent_steps), (1, 2));
    assert_eq!(r.action_switches, 1);
    assert_eq!(t.env().actions, vec![0, 1]);
    // the loser gets no update
    assert_eq!(t.updates, vec![(vec![1], goal_target(1))]);
    assert_eq!(t.population().classifiers()[0].experience, 0);
}

/// `greedy_cycle`: in explore trials a disagreement in [A] goes to the
/// member with the larger `F p` every time, where by default a roulette
/// lets the other win at times.
#[test]
fn greedy_cycle_makes_the_cycles_choices_greedy_in_explore() {
    let losses = |greedy_cycle| {
        let p = Params {
            t_drop: 20,
            greedy_cycle,
            ..Params::default()
        }
        .check()
        .unwrap();
        // [M]: 0 and 1 advocate action 0; 2 advocates action 1 with
        // prediction 0, so explore always picks action 0 and no covering
        // runs. Then 1 switches to action 1 (F p = 90 against 0's 10).
        let scripts: &[(&[Bits], f64, f64)] = &[
            (&[A0], 100.0, 0.1),
            (&[A0, A1], 100.0, 0.9),
            (&[A1, NO], 0.0, 0.5),
        ];
        let mut t = engine_with(scripts, 2, p);
        let mut lost = 0;
        for _ in 0..300 {
            t.env.actions.clear();
            let r = t.trial(TrialMode::Explore, false).unwrap();
            assert!(r.reached_goal);
            lost += usize::from(t.env().actions == [0, 0]);
        }
        lost
    };
    assert!(losses(false) > 0);
    assert_eq!(losses(true), 0);
}

/// `t_drop_timer`: the macro step's agent steps (default) or those since
/// the last in-[A] action switch. A member switching action at every step
/// times out every `t_drop` steps under the first and never under the
/// second; one that keeps its action times out under both.
#[test]
fn the_t_drop_timer_counts_the_macro_step_or_one_action() {
    let steps = |timer, script: &[Bits]| {
        let p = Params {
            t_drop: 3,
            t_drop_timer: timer,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(&[(script, 100.0, 0.5)], 8, p);
        let r = t.trial(TrialMode::Exploit, false).unwrap();
        assert!(r.reached_goal);
        (r.macro_steps, r.agent_steps, r.drops.t_drop)
    };
    let zigzag: &[Bits] = &[A0, A1, A0, A1, A0, A1, A0, A1, A0, A1, A0, A1];
    assert_eq!(steps(TDropTimer::MacroStep, zigzag), (3, 8, 2));
    assert_eq!(steps(TDropTimer::Action, zigzag), (1, 8, 0));
    assert_eq!(steps(TDropTimer::MacroStep, &[A0]), (3, 8, 2));
    assert_eq!(steps(TDropTimer::Action, &[A0]), (3, 8, 2));
    // A set that switches forever and never reaches the goal ends the trial
    // after max_macro_steps * t_drop agent steps.
    let p = Params {
        t_drop: 3,
        t_drop_timer: TDropTimer::Action,
        max_macro_steps: 4,
        ..Params::default()
    }
    .check()
    .unwrap();
    let mut t = engine_with(&[(zigzag, 100.0, 0.5)], 1000, p);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!(
        (r.reached_goal, r.macro_steps, r.agent_steps),
        (false, 1, 12)
    );
    // The metrics count that failure as the macro-step limit, as a failure
    // under the default timer, not as the one macro step it formed.
    let stats = crate::experiment::Engine::run_trial(&mut t, TrialMode::Exploit).unwrap();
    assert_eq!((stats.macro_steps, stats.agent_steps), (4, 12));
}

#[test]
fn a_forced_drop_ends_the_macro_step_before_the_members_see_the_state() {
    // Both advocate 0 at [M]. At agent step 2 the environment forces a drop:
    // [A] is dropped without processing that state (classifier 1 would
    // switch to action 1 there), a new [M] is formed on it, and [A]-1 gets
    // the delayed target over its 2 agent steps.
    let mut t = engine(&[(&[A0], 100.0, 0.5), (&[A0, A0, A1], 50.0, 0.5)], 4, 20);
    t.env.force_at = Some(2);
    let r = t.trial(TrialMode::Exploit, false).unwrap();
    assert_eq!(r.drops.forced, 1);
    assert_eq!(r.drops.no_match + r.drops.t_drop + r.drops.partial_match, 0);
    assert_eq!((r.macro_steps, r.agent_steps, r.reached_goal), (2, 4, true));
    assert_eq!(r.action_switches, 0);
    assert_eq!(t.env().actions, vec![0, 0, 0, 0]);
    // [A]-1 is both; the new [M] holds classifier 0 (action 0, prediction
    // 100) and 1 (now action 1, 50), so maxP = 100 and the new [A] is {0}.
    assert_eq!(t.updates[0].0, vec![0, 1]);
    assert!(close(t.updates[0].1, delayed_target(2, 100.0)));
    assert_eq!(t.updates[1].0, vec![0]);
    assert!(close(t.updates[1].1, goal_target(2)));
}

/// Two members keep action 0 with a low payoff; one switches to action 1
/// with a high payoff but little fitness. Picking a member by `F p` (exploit:
/// the best) keeps action 0; the prediction array of [A] (exploit: the best
/// mean prediction) switches to action 1.
#[test]
fn a_disagreement_settled_by_member_or_by_prediction_array() {
    let scripts: &[(&[Bits], f64, f64)] = &[
        (&[A0], 100.0, 1.0),
        (&[A0], 100.0, 1.0),
        (&[A0, A1], 500.0, 0.1),
    ];
    let by = |decide| {
        let p = Params {
            t_drop: 20,
            learn_in_exploit: true,
            reward_time: RewardTime::MacroSteps,
            decide,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(scripts, 2, p);
        let r = t.trial(TrialMode::Exploit, false).unwrap();
        assert_eq!((r.macro_steps, r.agent_steps), (1, 2));
        (t.env().actions.clone(), t.updates.clone())
    };
    assert_eq!(
        by(Decide::Member),
        (vec![0, 0], vec![(vec![0, 1], goal_target(1))])
    );
    assert_eq!(
        by(Decide::PredictionArray),
        (vec![0, 1], vec![(vec![2], goal_target(1))])
    );
}

#[test]
fn covering_gives_every_action_an_advocate() {
    let p = params(20);
    let mut t: Tcs<Scripted, _> = Tcs::new(p, ScriptEnv::new(3), 9);
    let mut m = Vec::new();
    let s = [0.0, 0.0];
    t.match_set(&s, &mut m);
    assert!(m.is_empty());
    t.cover(&mut m, &s, [&mut Vec::new(), &mut Vec::new()])
        .unwrap();
    for a in 0..2 {
        assert!(m
            .iter()
            .any(|&i| t.population().classifiers()[i].act == Some(a)));
    }
}

/// An engine with 50 covering attempts per action, on a corridor where no
/// network ever advocates an action.
fn uncoverable(empty_match_set: EmptyMatchSet) -> Tcs<Scripted, ScriptEnv> {
    let p = Params {
        covering_attempts: 50,
        empty_match_set,
        ..Params::default()
    }
    .check()
    .unwrap();
    let mut env = ScriptEnv::new(3);
    env.decodes = false;
    Tcs::new(p, env, 9)
}

#[test]
fn covering_is_bounded_and_an_uncoverable_state_does_not_stop_the_trial() {
    let mut t = uncoverable(EmptyMatchSet::RandomAction);
    // no network can ever advocate an action: every [M] stays empty, each
    // covering attempt is bounded, the agent acts at random and the trial ends
    let r = t.trial(TrialMode::Explore, false).unwrap();
    assert!(r.reached_goal);
    assert_eq!(r.empty_match_sets, r.macro_steps);
    assert_eq!(r.covering_failures, 2 * r.macro_steps);
    assert_eq!(t.population().len(), 0);
}

#[test]
fn an_uncoverable_state_is_an_error_when_asked() {
    let mut t = uncoverable(EmptyMatchSet::Error);
    let e = t.trial(TrialMode::Explore, false).unwrap_err();
    assert!(
        matches!(e, TcsError::CoveringGaveUp { attempts: 50, .. }),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("engine.covering_attempts = 50"), "{msg}");
    assert!(msg.contains("engine.empty_match_set"), "{msg}");
}

#[test]
fn static_trial_needs_a_static_start_and_changes_nothing() {
    let mut t = engine(&[(&[A0], 100.0, 0.5)], 3, 20);
    let before = serde_json::to_string(&t.state().population).unwrap();
    let r = t.trial(TrialMode::Static, false).unwrap();
    assert!(r.reached_goal);
    assert!(t.updates.is_empty());
    assert_eq!(
        serde_json::to_string(&t.state().population).unwrap(),
        before
    );
}

#[test]
fn paths_mark_match_set_formations() {
    let mut t = engine(&[(&[A0], 100.0, 0.5)], 5, 2);
    let r = t.trial(TrialMode::Exploit, true).unwrap();
    let path = r.path.unwrap();
    assert_eq!(path.len(), 6);
    let marks: Vec<bool> = path.iter().map(|p| p.new_match_set).collect();
    assert_eq!(marks, vec![false, true, false, true, false, true]);
}

#[test]
fn population_invariants_over_random_runs() {
    for seed in 0..8 {
        let p = Params {
            population: 40,
            theta_ga: 2.0,
            t_drop: 3,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t: Tcs<Scripted, _> = Tcs::new(p, ScriptEnv::new(7), seed);
        for k in 0..60 {
            let mode = if k % 2 == 0 {
                TrialMode::Explore
            } else {
                TrialMode::Exploit
            };
            t.trial(mode, false).unwrap();
            let pop = t.population();
            assert!(pop.numerosity() <= 40);
            let sum: u64 = pop
                .classifiers()
                .iter()
                .map(|c| u64::from(c.numerosity))
                .sum();
            assert_eq!(sum, pop.numerosity());
            for c in pop.classifiers() {
                assert!(c.numerosity > 0);
                for v in [c.fitness, c.error, c.set_size] {
                    assert!(v.is_finite() && v >= 0.0);
                }
            }
        }
    }
}

/// Each GA clock counts what it names: one exploit trial (learning on, and
/// counted) of two macro steps (t_drop 2, goal after 3 agent steps) and 3
/// agent steps.
#[test]
fn each_ga_clock_counts_its_unit() {
    let clock = |ga_clock| {
        let p = Params {
            t_drop: 2,
            learn_in_exploit: true,
            exploit_advances_clock: true,
            ga_clock,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(&[(&[A0], 100.0, 0.5)], 3, p);
        let r = t.trial(TrialMode::Exploit, false).unwrap();
        assert_eq!((r.macro_steps, r.agent_steps), (2, 3));
        t.trial(TrialMode::Exploit, false).unwrap();
        t.state().time
    };
    assert_eq!(clock(GaClock::MacroSteps), 4.0);
    assert_eq!(clock(GaClock::AgentSteps), 6.0);
    assert_eq!(clock(GaClock::Trials), 2.0);
}

/// Exploit trials that learn leave the GA's clock alone unless
/// `exploit_advances_clock`; explore trials always advance it; exploit
/// trials that only measure never do.
#[test]
fn only_counted_trials_advance_the_ga_clock() {
    let time_after = |mode, learn_in_exploit, exploit_advances_clock| {
        let p = Params {
            t_drop: 2,
            learn_in_exploit,
            exploit_advances_clock,
            ..Params::default()
        }
        .check()
        .unwrap();
        let mut t = engine_with(&[(&[A0], 100.0, 0.5)], 3, p);
        let r = t.trial(mode, false).unwrap();
        assert_eq!(r.macro_steps, 2);
        t.state().time
    };
    assert_eq!(time_after(TrialMode::Exploit, true, false), 0.0);
    assert_eq!(time_after(TrialMode::Exploit, true, true), 2.0);
    assert_eq!(time_after(TrialMode::Exploit, false, true), 0.0);
    assert_eq!(time_after(TrialMode::Explore, false, false), 2.0);
    assert_eq!(time_after(TrialMode::Explore, true, false), 2.0);
}

#[test]
fn the_gradient_update_scales_each_step_by_relative_fitness() {
    let w0_steps = |prediction_update| {
        let p = Params {
            t_drop: 20,
            learn_in_exploit: true,
            reward_time: RewardTime::MacroSteps,
            prediction_update,
            ..Params::default()
        }
        .check()
        .unwrap();
        // both agree for the whole macro step and reach the goal: one update
        let mut t = engine_with(&[(&[A0], 100.0, 0.3), (&[A0], 50.0, 0.1)], 5, p);
        t.trial(TrialMode::Exploit, false).unwrap();
        assert_eq!(t.updates.len(), 1);
        let cls = t.population().classifiers();
        [cls[0].weights[0] - 100.0, cls[1].weights[0] - 50.0]
    };
    let nlms = w0_steps(PredictionUpdate::Nlms);
    let grad = w0_steps(PredictionUpdate::Gradient);
    assert!(nlms[0] > 0.0 && nlms[1] > 0.0, "{nlms:?}");
    assert!(close(grad[0], 0.75 * nlms[0]), "{grad:?} {nlms:?}");
    assert!(close(grad[1], 0.25 * nlms[1]), "{grad:?} {nlms:?}");
}

/// The prediction array's sums with prefetching (populations of
/// `prefetch::MIN_ITEMS` and more) equal those without, bit for bit, on a
/// set given out of order with one member twice.
#[test]
fn prediction_array_sums_do_not_depend_on_prefetching() {
    use crate::net::{InitSpec, Mlp, NetParams};
    let mut rng = rng_from_seed(0xa11);
    let p = NetParams::default();
    let cls: Vec<Classifier<Mlp>> = (0..200)
        .map(|k| {
            let net = Mlp::random(2, &InitSpec::default(), &p, &mut rng);
            let mut c = Classifier::new(net, 2, 0.0, rng.gen::<f64>(), 0.0, 1.0);
            c.weights = (0..3).map(|_| rng.gen_range(-500.0..500.0)).collect();
            c.act = Some(k % 4);
            c
        })
        .collect();
    let mut m: Vec<usize> = (0..200).rev().step_by(3).collect();
    m.push(10);
    assert_eq!(m.iter().filter(|&&i| i == 10).count(), 2);
    for s in [[0.1, 0.2], [0.9, 0.4]] {
        let (mut plain, mut ahead) = ([PaEntry::default(); 4], [PaEntry::default(); 4]);
        pa_sums::<Mlp, false>(&cls, &m, &s, 1.0, &mut plain);
        pa_sums::<Mlp, true>(&cls, &m, &s, 1.0, &mut ahead);
        assert!(plain.iter().all(|e| e.advocated));
        let bits = |pa: &[PaEntry; 4]| pa.map(|e| (e.fp.to_bits(), e.f.to_bits()));
        assert_eq!(bits(&plain), bits(&ahead));
    }
}
