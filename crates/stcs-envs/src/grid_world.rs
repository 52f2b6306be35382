//! The continuous grid world (Boyan & Moore 1995, as used with XCSF and in the
//! paper's Experiment 2).
//!
//! The agent lives in `[0, 1]^2` and moves a fixed `step` North (y+), East
//! (x+), South (y-) or West (x-); a move that would leave the square stops at
//! the wall (the coordinate is clamped; the move still counts). The trial ends
//! with reward 1000 when the *true* position satisfies `x + y > 1.9` (by
//! default; see `goal_on` below). The learner sees `x_obs = clamp(x * (1 + U(-noise, noise)), 0, 1)` (likewise
//! `y`), drawn afresh every step; the noise never touches the true position.
//! With `noise_kind = "additive"` it sees `clamp(x + U(-noise, noise), 0, 1)`
//! instead, so that a wall or corner is not observed without noise.
//! With `noise_on = "position"` (the other reading of "the x and y positions
//! of the agent are subject to noise") the noise moves the agent instead:
//! after every move the true position becomes `clamp(x * (1 + U(-noise,
//! noise)), 0, 1)` (likewise `y`, and additive with `noise_kind =
//! "additive"`), the learner sees it exactly, and the goal test applies to
//! it. The start is not perturbed.
//! With `goal_on = "observation"` (another reading of the same sentence: the
//! goal `x + y > 1.9` is judged on the position the agent senses) the trial
//! ends when the noisy observation's `x + y` exceeds the goal, so near the
//! goal the noise can end a trial a few steps early or late (earlier on
//! average), and the average optimum falls below the noise-free 1.407 macro
//! steps.
//! With `wall_drop = true` (an extension; the paper does not say what a wall
//! does to a macro step) a move that a wall blocks forces a drop, as the
//! robot's bumpers do: the engine forms a new match set at the next step.
//!
//! # Exact arithmetic
//! Each coordinate is stored as an *origin* plus an integer count of steps,
//! `x = origin + k * step`, and recomputed from them after every move, so
//! rounding never accumulates over a trial. A move that lands within
//! [`EXACT_TOL`] of a wall lands exactly on it (the origin becomes the wall,
//! the count 0), and the goal test is `x + y > goal + EXACT_TOL`. Together
//! these make the real-arithmetic boundary cases come out right: from
//! `(0.5, 0)` ten East moves put the agent exactly on `x = 1`, and after 28
//! moves `x + y` is exactly 1.9, which is *not* the goal; the 29th move is.
//! The price is that a true `x + y` in `(1.9, 1.9 + 1e-12]` is not yet the
//! goal, a set a random start hits with probability about `1e-12`.

use crate::ConfigError;
use rand::Rng;
use serde::{Deserialize, Serialize};
use stcs::env::{Environment, Optimum, Outcome, StateError};
use stcs::net::Activation;

/// Action: move North, `y += step`. Decoded from (high, high).
pub const NORTH: usize = 0;
/// Action: move East, `x += step`. Decoded from (high, low).
pub const EAST: usize = 1;
/// Action: move South, `y -= step`. Decoded from (low, high).
pub const SOUTH: usize = 2;
/// Action: move West, `x -= step`. Decoded from (low, low).
pub const WEST: usize = 3;

/// Tolerance of the exact-arithmetic rules (wall snapping and the goal test);
/// see the [module docs](self).
pub const EXACT_TOL: f64 = 1e-12;

const TASK: &str = "grid_world";
const NAMES: [&str; 2] = ["x", "y"];

/// How the observation noise applies (`environment.noise_kind`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseKind {
    /// `x (1 + U(-noise, noise))`: "+/- [0%-5%] of the true position"
    /// (default). A coordinate of 0, on the west or south wall, is observed
    /// exactly.
    #[default]
    Multiplicative,
    /// `x + U(-noise, noise)`, clamped to `[0, 1]`.
    Additive,
}

/// What the noise applies to (`environment.noise_on`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseOn {
    /// The observation: the learner sees a noisy copy of the true position,
    /// which the noise never touches (default).
    #[default]
    Observation,
    /// The position itself: each move is followed by a noisy displacement of
    /// the true position, which the learner then sees exactly.
    Position,
}

/// Which position the goal test judges (`environment.goal_on`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalOn {
    /// The true position (default).
    #[default]
    Position,
    /// The noisy observation the learner sees after the move. With
    /// `noise_on = "position"` the two are the same.
    Observation,
}

/// Parameters of the continuous grid world. The defaults are the paper's
/// coarse task (step 0.05); the fine task sets `step = 0.005`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridWorldConfig {
    /// Length of one move. Default 0.05 (the paper; 0.005 in the fine
    /// variant). Allowed `(0, 0.5]`.
    pub step: f64,
    /// Half-width of the multiplicative observation noise: the observed
    /// coordinate is the true one times `1 + U(-noise, noise)`. Default 0.05
    /// (the paper's "+/- [0%-5%]"). Allowed `[0, 0.5]`.
    pub noise: f64,
    /// How the noise applies: `multiplicative` (default, the paper's "of the
    /// true position") or `additive` (`x + U(-noise, noise)`, noise in units
    /// of the arena's width).
    pub noise_kind: NoiseKind,
    /// What the noise applies to: `observation` (default: the learner sees
    /// the true position with noise) or `position` (the noise displaces the
    /// true position after every move, and the learner sees it exactly).
    pub noise_on: NoiseOn,
    /// A move that a wall blocks (the true position does not change) forces
    /// a drop of the action set, as the robot's bumpers do. Default false:
    /// the paper does not describe it, and a macro step pushing into a wall
    /// then lasts until the networks change their minds or `t_drop`.
    pub wall_drop: bool,
    /// Which position the goal test judges: `position` (default: the true
    /// one) or `observation` (the noisy one the learner sees after each
    /// move).
    pub goal_on: GoalOn,
    /// The goal is `x + y > goal`, on the position `goal_on` names. Default
    /// 1.9 (the paper). Allowed `[1, 2)`.
    pub goal: f64,
    /// Reward on reaching the goal (0 otherwise). Default 1000 (the paper).
    /// Allowed: finite and positive.
    pub reward: f64,
    /// The fixed start of the stability trials. Default (0.25, 0.25) (the
    /// paper). Each coordinate in `[0, 1]`, not in the goal.
    pub static_start: [f64; 2],
}

impl Default for GridWorldConfig {
    fn default() -> Self {
        Self {
            step: 0.05,
            noise: 0.05,
            noise_kind: NoiseKind::Multiplicative,
            noise_on: NoiseOn::Observation,
            wall_drop: false,
            goal_on: GoalOn::Position,
            goal: 1.9,
            reward: 1000.0,
            static_start: [0.25, 0.25],
        }
    }
}

fn err(field: &'static str, value: f64, allowed: impl Into<String>) -> ConfigError {
    ConfigError {
        task: TASK,
        field,
        value,
        allowed: allowed.into(),
    }
}

impl GridWorldConfig {
    /// The paper's fine variant: step 0.005, everything else default.
    pub fn fine() -> Self {
        Self {
            step: 0.005,
            ..Self::default()
        }
    }

    /// Check every field against its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.step > 0.0 && self.step <= 0.5) {
            return Err(err("step", self.step, "(0, 0.5]"));
        }
        if !(self.noise >= 0.0 && self.noise <= 0.5) {
            return Err(err("noise", self.noise, "[0, 0.5]"));
        }
        if !(self.goal >= 1.0 && self.goal < 2.0) {
            return Err(err("goal", self.goal, "[1, 2)"));
        }
        if !(self.reward.is_finite() && self.reward > 0.0) {
            return Err(err("reward", self.reward, "(0, inf)"));
        }
        for (field, v) in [
            ("static_start[0]", self.static_start[0]),
            ("static_start[1]", self.static_start[1]),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(err(field, v, "[0, 1]"));
            }
        }
        let sum = self.static_start[0] + self.static_start[1];
        if self.in_goal(sum) {
            return Err(err(
                "static_start (x + y)",
                sum,
                format!("[0, {}] (not in the goal)", self.goal),
            ));
        }
        Ok(())
    }

    /// The goal test on a coordinate sum (the true one, or the observed one
    /// with `goal_on = "observation"`), with [`EXACT_TOL`].
    #[inline]
    fn in_goal(&self, sum: f64) -> bool {
        sum > self.goal + EXACT_TOL
    }

    /// The exact minimum number of agent steps from the true position
    /// `(x, y)` to the goal, under this world's arithmetic (0 if already in
    /// the goal). Only North and East moves can help; with `a` East and `b`
    /// North moves the agent ends at `(min(1, x + a s), min(1, y + b s))`, so
    /// this minimises `a + b` over `a` (O(1/step) work). When
    /// `step <= 2 - goal` (the paper's tasks) it equals
    /// `floor((goal - x - y) / step) + 1`: the walls never cost a step.
    pub fn min_steps(&self, x: f64, y: f64) -> u64 {
        if self.in_goal(x + y) {
            return 0;
        }
        let s = self.step;
        let mut best = u64::MAX;
        let mut a: u64 = 0;
        loop {
            let xa = Axis::moved_to(x, a as i64, s);
            if let Some(b) = self.min_moves_to_exceed(y, self.goal + EXACT_TOL - xa) {
                best = best.min(a + b);
            }
            if xa >= 1.0 || a >= best {
                break;
            }
            a += 1;
        }
        debug_assert!(best < u64::MAX, "the goal is reachable from everywhere");
        best
    }

    /// Smallest `b` with `y` after `b` moves (clamped at 1) `> r`, or `None`.
    fn min_moves_to_exceed(&self, y: f64, r: f64) -> Option<u64> {
        if y > r {
            return Some(0);
        }
        if r >= 1.0 {
            return None;
        }
        let s = self.step;
        let mut b = (((r - y) / s).floor().max(0.0)) as i64 + 1;
        // Fix up the float estimate so it agrees with the world's arithmetic.
        while b > 1 && Axis::moved_to(y, b - 1, s) > r {
            b -= 1;
        }
        while Axis::moved_to(y, b, s) <= r {
            b += 1;
        }
        Some(b as u64)
    }

    /// The average optimal agent steps and macro steps (for `t_drop`) over
    /// the start distribution, with a description of the method.
    ///
    /// When `step <= 2 - goal` (the paper's tasks) the optimum depends on
    /// `u = x + y` only, `T = floor((goal - u)/s) + 1`, and
    /// `E[T] = sum_{n>=0} P(T > n) = sum_{n>=0} G(goal - n s) / G(goal)`, with
    /// `G` the CDF of `u` (triangular on `[0, 2]`); likewise
    /// `E[ceil(T/t_drop)] = sum_{m>=0} P(T > m t_drop)`. This is exact up to
    /// float rounding of the sum (and the `EXACT_TOL` boundary, measure
    /// ~1e-12). Otherwise a fixed-seed Monte Carlo of [`min_steps`](Self::min_steps)
    /// over 200 000 starts is used and its standard error reported.
    ///
    /// With `noise_on = "position"` the noise moves the agent, and with
    /// `goal_on = "observation"` (and noise) it decides when the goal is
    /// reached; no exact optimum is known then, and this returns a
    /// fixed-seed Monte Carlo of a policy that always moves along its
    /// smaller coordinate (North or East; see
    /// [`greedy_under_noise`](Self::greedy_under_noise)), which bounds the
    /// optimum from above.
    ///
    /// # Panics
    /// If `t_drop == 0`.
    pub fn expected_optimum(&self, t_drop: usize) -> (f64, f64, String) {
        assert!(t_drop > 0, "t_drop must be at least 1");
        if self.noise_on == NoiseOn::Position || self.noisy_goal() {
            return self.greedy_under_noise(t_drop);
        }
        let g = self.goal;
        let s = self.step;
        if s <= 2.0 - g {
            let cdf = |u: f64| {
                if u <= 0.0 {
                    0.0
                } else if u <= 1.0 {
                    u * u / 2.0
                } else {
                    1.0 - (2.0 - u) * (2.0 - u) / 2.0
                }
            };
            let z = cdf(g);
            // P(T > n) = P(u + n s <= g) = G(g - n s) / G(g).
            let tail = |n: usize| cdf(g - n as f64 * s) / z;
            let mut agent = 0.0;
            let mut n = 0;
            while g - n as f64 * s > 0.0 {
                agent += tail(n);
                n += 1;
            }
            let mut macro_ = 0.0;
            let mut m = 0;
            while g - (m * t_drop) as f64 * s > 0.0 {
                macro_ += tail(m * t_drop);
                m += 1;
            }
            let method = format!(
                "exact: T = floor(({g} - x - y)/{s}) + 1 (walls never cost a step since \
                 step <= 2 - goal); E[T] = sum_n P(T > n) and E[ceil(T/{t_drop})] = \
                 sum_m P(T > m*{t_drop}) over the triangular density of x + y, starts \
                 uniform on [0,1]^2 minus the goal; float rounding only"
            );
            (agent, macro_, method)
        } else {
            const SAMPLES: usize = 200_000;
            let mut rng = stcs::rng::rng_from_seed(stcs::rng::derive_seed(0x6772_6964, 1));
            let (mean, macro_, se) = monte_carlo(SAMPLES, t_drop, || {
                let [x, y] = self.sample_start(&mut rng);
                self.min_steps(x, y) as usize
            });
            let method = format!(
                "Monte Carlo: exact per-start minimum (min over East/North splits) at \
                 {SAMPLES} fixed-seed uniform non-goal starts; standard error of the \
                 agent-step mean {se:.4}"
            );
            (mean, macro_, method)
        }
    }

    /// Whether the noise decides when the goal is reached: the goal is
    /// judged on a noisy observation.
    fn noisy_goal(&self) -> bool {
        self.goal_on == GoalOn::Observation
            && self.noise_on == NoiseOn::Observation
            && self.noise > 0.0
    }

    /// Mean agent and macro steps (`ceil(T / t_drop)`) of a policy that
    /// moves East when `x <= y` and North otherwise (or along the other
    /// coordinate at its wall), in this world with its noise, over 20 000
    /// fixed-seed starts of the start distribution, with a description. An
    /// upper bound on the optimum when the noise moves the agent or decides
    /// when the goal is reached; its standard error is reported.
    ///
    /// # Panics
    /// If `t_drop == 0` or the config is invalid.
    pub fn greedy_under_noise(&self, t_drop: usize) -> (f64, f64, String) {
        const SAMPLES: usize = 20_000;
        // No trial of this policy gets near it; a guard against a bad config.
        const LIMIT: usize = 1_000_000;
        let mut world = GridWorld::new(self.clone()).expect("a valid grid-world config");
        let mut rng = stcs::rng::rng_from_seed(stcs::rng::derive_seed(0x6772_6964, 2));
        let mut obs = [0.0; 2];
        let (mean, macro_, se) = monte_carlo(SAMPLES, t_drop, || {
            world.reset(&mut rng, &mut obs);
            let mut t = 0;
            while t < LIMIT {
                let [x, y] = world.position();
                let east = (x <= y && x < 1.0) || y >= 1.0;
                t += 1;
                if world
                    .step(if east { EAST } else { NORTH }, &mut rng, &mut obs)
                    .done
                {
                    break;
                }
            }
            t
        });
        let why = if self.noise_on == NoiseOn::Position {
            "noise on the position: the noise moves the agent"
        } else {
            "goal on the observation: the noise decides when the goal is reached"
        };
        let method = format!(
            "Monte Carlo, {why}, so no exact optimum is known: a policy moving East \
             when x <= y and North otherwise, at {SAMPLES} fixed-seed starts, an upper \
             bound on the optimum; standard error of the agent-step mean {se:.4}"
        );
        (mean, macro_, method)
    }

    /// A uniform start on `[0, 1]^2`, redrawn while in the goal.
    fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        loop {
            let x = rng.gen::<f64>();
            let y = rng.gen::<f64>();
            if !self.in_goal(x + y) {
                return [x, y];
            }
        }
    }
}

/// Mean agent steps, mean macro steps (`ceil(T / t_drop)`) and the standard
/// error of the agent-step mean over `samples` draws of `trial`, which
/// returns one start's agent steps `T`.
fn monte_carlo(samples: usize, t_drop: usize, mut trial: impl FnMut() -> usize) -> (f64, f64, f64) {
    let (mut sum_t, mut sum_t2, mut sum_m) = (0.0, 0.0, 0.0);
    for _ in 0..samples {
        let t = trial();
        sum_t += t as f64;
        sum_t2 += (t * t) as f64;
        sum_m += crate::macro_steps_for(t, t_drop) as f64;
    }
    let n = samples as f64;
    let mean = sum_t / n;
    let se = ((sum_t2 / n - mean * mean) / (n - 1.0)).sqrt();
    (mean, sum_m / n, se)
}

/// One coordinate: `origin + k * step`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Axis {
    origin: f64,
    k: i64,
}

impl Axis {
    fn at(origin: f64) -> Self {
        Self { origin, k: 0 }
    }

    fn pos(self, step: f64) -> f64 {
        self.origin + self.k as f64 * step
    }

    /// The coordinate `k` moves from `origin`, with the wall rule, as a value.
    fn moved_to(origin: f64, k: i64, step: f64) -> f64 {
        let mut a = Self::at(origin);
        a.k = k;
        a.snap(step);
        a.pos(step)
    }

    /// Move by `dir` (+1 or -1) steps, clamping at the walls.
    fn advance(&mut self, dir: i64, step: f64) {
        self.k += dir;
        self.snap(step);
    }

    fn snap(&mut self, step: f64) {
        let p = self.pos(step);
        if p >= 1.0 - EXACT_TOL {
            *self = Self::at(1.0);
        } else if p <= EXACT_TOL {
            *self = Self::at(0.0);
        }
    }
}

/// The continuous grid world. Observations are the noisy `(x, y)`; the true
/// state is the noise-free `(x, y)`.
#[derive(Clone, Debug)]
pub struct GridWorld {
    config: GridWorldConfig,
    axes: [Axis; 2],
    bounds: [(f64, f64); 2],
}

impl GridWorld {
    /// A world with a validated config, placed at the static start.
    pub fn new(config: GridWorldConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let axes = [
            Axis::at(config.static_start[0]),
            Axis::at(config.static_start[1]),
        ];
        Ok(Self {
            config,
            axes,
            bounds: [(0.0, 1.0), (0.0, 1.0)],
        })
    }

    /// The config.
    pub fn config(&self) -> &GridWorldConfig {
        &self.config
    }

    /// The true `(x, y)`.
    pub fn position(&self) -> [f64; 2] {
        [
            self.axes[0].pos(self.config.step),
            self.axes[1].pos(self.config.step),
        ]
    }

    /// `p` with one draw of the noise, clamped to `[0, 1]`.
    fn noisy<R: Rng + ?Sized>(&self, p: f64, rng: &mut R) -> f64 {
        let u: f64 = rng.gen();
        let e = self.config.noise * (2.0 * u - 1.0);
        match self.config.noise_kind {
            NoiseKind::Multiplicative => p * (1.0 + e),
            NoiseKind::Additive => p + e,
        }
        .clamp(0.0, 1.0)
    }

    /// Write the observation of the current true position: noisy with
    /// `noise_on = "observation"`, exact with `"position"`.
    fn observe<R: Rng + ?Sized>(&self, rng: &mut R, obs: &mut [f64]) {
        for (o, p) in obs.iter_mut().zip(self.position()) {
            *o = match self.config.noise_on {
                NoiseOn::Observation => self.noisy(p, rng),
                NoiseOn::Position => p,
            };
        }
    }

    /// With `noise_on = "position"`, displace the true position by the
    /// noise (after a move); a no-op otherwise.
    fn displace<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        if self.config.noise_on == NoiseOn::Position {
            let [x, y] = self.position();
            let (x, y) = (self.noisy(x, rng), self.noisy(y, rng));
            self.axes = [Axis::at(x), Axis::at(y)];
        }
    }
}

impl Environment for GridWorld {
    fn state_dim(&self) -> usize {
        2
    }

    fn n_actions(&self) -> usize {
        4
    }

    fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    fn state_names(&self) -> &[&'static str] {
        &NAMES
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        let [x, y] = self.config.sample_start(rng);
        self.axes = [Axis::at(x), Axis::at(y)];
        self.observe(rng, obs);
    }

    fn reset_static<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) -> bool {
        let [x, y] = self.config.static_start;
        self.axes = [Axis::at(x), Axis::at(y)];
        self.observe(rng, obs);
        true
    }

    /// # Panics
    /// If `action >= 4` (the engine only takes decoded actions).
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R, obs: &mut [f64]) -> Outcome {
        let s = self.config.step;
        let before = self.axes;
        match action {
            NORTH => self.axes[1].advance(1, s),
            EAST => self.axes[0].advance(1, s),
            SOUTH => self.axes[1].advance(-1, s),
            WEST => self.axes[0].advance(-1, s),
            _ => panic!("grid world action {action} is not in 0..4"),
        }
        self.displace(rng);
        self.observe(rng, obs);
        let done = match self.config.goal_on {
            GoalOn::Position => {
                let [x, y] = self.position();
                self.config.in_goal(x + y)
            }
            GoalOn::Observation => self.config.in_goal(obs[0] + obs[1]),
        };
        Outcome {
            reward: if done { self.config.reward } else { 0.0 },
            done,
            forced_drop: self.config.wall_drop && !done && self.axes == before,
            truncated: false,
        }
    }

    fn decode(&self, activation: Activation) -> Option<usize> {
        Some(match (activation.out1, activation.out2) {
            (true, true) => NORTH,
            (true, false) => EAST,
            (false, true) => SOUTH,
            (false, false) => WEST,
        })
    }

    fn true_state(&self) -> Vec<f64> {
        self.position().to_vec()
    }

    fn true_state_names(&self) -> &[&'static str] {
        &NAMES
    }

    fn set_true_state(&mut self, state: &[f64], obs: &mut [f64]) -> Result<(), StateError> {
        crate::check_state("grid world", &NAMES, &self.bounds, state)?;
        self.axes = [Axis::at(state[0]), Axis::at(state[1])];
        obs[..2].copy_from_slice(state);
        Ok(())
    }

    fn optimum(&self, t_drop: usize) -> Option<Optimum> {
        if t_drop == 0 {
            return None;
        }
        let (agent_steps, macro_steps, method) = self.config.expected_optimum(t_drop);
        let [sx, sy] = self.config.static_start;
        let static_agent = self.config.min_steps(sx, sy) as usize;
        let bound = if self.config.noisy_goal() {
            " for the true goal (with the goal on the observation a trial's count varies around it)"
        } else {
            ""
        };
        Some(Optimum {
            agent_steps,
            macro_steps,
            static_macro_steps: Some(crate::macro_steps_for(static_agent, t_drop) as f64),
            static_agent_steps: Some(static_agent as f64),
            method: format!(
                "{method}; static start ({sx}, {sy}): exact minimum{bound}; a macro step lasts at \
                 most t_drop agent steps and may switch action inside [A], so \
                 optimal macro steps = ceil(T / t_drop)"
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stcs::rng::rng_from_seed;

    fn world(config: GridWorldConfig) -> GridWorld {
        GridWorld::new(config).unwrap()
    }

    fn put(w: &mut GridWorld, x: f64, y: f64) {
        let mut obs = [0.0; 2];
        w.set_true_state(&[x, y], &mut obs).unwrap();
        assert_eq!(obs, [x, y]);
    }

    fn go(w: &mut GridWorld, action: usize) -> Outcome {
        let mut obs = [0.0; 2];
        w.step(action, &mut rng_from_seed(0), &mut obs)
    }

    #[test]
    fn each_wall_clamps_and_consumes_the_step() {
        let mut w = world(GridWorldConfig::default());
        put(&mut w, 0.98, 0.5);
        assert!(!go(&mut w, EAST).done);
        assert_eq!(w.position(), [1.0, 0.5]);
        go(&mut w, EAST);
        assert_eq!(w.position(), [1.0, 0.5]);
        put(&mut w, 0.02, 0.5);
        go(&mut w, WEST);
        assert_eq!(w.position(), [0.0, 0.5]);
        go(&mut w, WEST);
        assert_eq!(w.position(), [0.0, 0.5]);
        put(&mut w, 0.3, 0.97);
        go(&mut w, NORTH);
        assert_eq!(w.position(), [0.3, 1.0]);
        put(&mut w, 0.3, 0.04);
        go(&mut w, SOUTH);
        assert_eq!(w.position(), [0.3, 0.0]);
        // Moving off a wall and back lands on it exactly.
        go(&mut w, NORTH);
        go(&mut w, SOUTH);
        assert_eq!(w.position(), [0.3, 0.0]);
    }

    #[test]
    fn goal_is_exact_at_the_boundary() {
        let mut w = world(GridWorldConfig::default());
        put(&mut w, 0.5, 0.0);
        for _ in 0..10 {
            assert!(!go(&mut w, EAST).done);
        }
        assert_eq!(
            w.position(),
            [1.0, 0.0],
            "ten moves of 0.05 reach the wall exactly"
        );
        for _ in 0..18 {
            assert!(!go(&mut w, NORTH).done);
        }
        // x + y is now 1.9 in real arithmetic: not > 1.9.
        assert!((w.position()[1] - 0.9).abs() < 1e-14);
        let last = go(&mut w, NORTH);
        assert!(last.done);
        assert_eq!(last.reward, 1000.0);
        assert_eq!(w.config.min_steps(0.5, 0.0), 29);
        // The same from (0.5, 0) going North first: 20 moves to the top wall.
        put(&mut w, 0.5, 0.0);
        let mut n = 0;
        for a in [NORTH; 20].into_iter().chain([EAST; 20]) {
            n += 1;
            if go(&mut w, a).done {
                break;
            }
        }
        assert_eq!(n, 29);
    }

    #[test]
    fn goal_exactness_at_fine_step() {
        let w = world(GridWorldConfig::fine());
        // (0.25, 0.25): 1.4 / 0.005 = 280 moves reach exactly 1.9, so 281.
        assert_eq!(w.config.min_steps(0.25, 0.25), 281);
        let mut w = w;
        put(&mut w, 0.25, 0.25);
        let mut n = 0;
        for a in [EAST; 150].into_iter().chain([NORTH; 150]) {
            n += 1;
            if go(&mut w, a).done {
                break;
            }
        }
        assert_eq!(n, 281);
    }

    #[test]
    fn reward_is_zero_outside_the_goal() {
        let mut w = world(GridWorldConfig::default());
        put(&mut w, 0.1, 0.1);
        let o = go(&mut w, NORTH);
        assert_eq!(o, Outcome::default());
    }

    #[test]
    fn noise_only_on_the_observation_and_within_bounds() {
        let mut w = world(GridWorldConfig::default());
        let mut rng = rng_from_seed(7);
        let mut obs = [0.0; 2];
        let mut max_rel: f64 = 0.0;
        let mut differs = false;
        for trial in 0..200 {
            w.reset(&mut rng, &mut obs);
            for i in 0..30 {
                let [x, y] = w.position();
                for (o, p) in obs.iter().zip([x, y]) {
                    assert!((0.0..=1.0).contains(o));
                    assert!((o - p).abs() <= 0.05 * p + 1e-15, "{o} vs {p}");
                    if p > 0.0 {
                        max_rel = max_rel.max((o - p).abs() / p);
                    }
                    differs |= o != &p;
                }
                let before = w.position();
                let a = (trial + i) % 4;
                if w.step(a, &mut rng, &mut obs).done {
                    break;
                }
                // The true position moved by exactly one step (or hit a wall),
                // never by noise.
                let after = w.position();
                let moved: f64 = (0..2).map(|d| (after[d] - before[d]).abs()).sum();
                assert!(moved <= 0.05 + 1e-12);
                assert!(moved > 0.05 - 1e-12 || after.iter().any(|&c| c == 0.0 || c == 1.0));
            }
        }
        assert!(differs);
        assert!(max_rel > 0.04, "noise spans most of +-5%: {max_rel}");
    }

    #[test]
    fn zero_noise_observes_the_truth() {
        let mut w = world(GridWorldConfig {
            noise: 0.0,
            ..Default::default()
        });
        let mut rng = rng_from_seed(3);
        let mut obs = [0.0; 2];
        w.reset(&mut rng, &mut obs);
        assert_eq!(obs.to_vec(), w.true_state());
        w.step(EAST, &mut rng, &mut obs);
        assert_eq!(obs.to_vec(), w.true_state());
    }

    #[test]
    fn additive_noise_is_seen_at_the_wall() {
        let noisy = |noise_kind| {
            let mut w = world(GridWorldConfig {
                noise_kind,
                static_start: [0.0, 0.0],
                ..Default::default()
            });
            let mut rng = rng_from_seed(5);
            let mut obs = [0.0; 2];
            let mut seen = Vec::new();
            assert!(w.reset_static(&mut rng, &mut obs));
            for _ in 0..20 {
                // West into the corner's wall: the true position stays (0, 0).
                w.step(WEST, &mut rng, &mut obs);
                assert_eq!(w.position(), [0.0, 0.0]);
                seen.extend_from_slice(&obs);
            }
            seen
        };
        assert!(noisy(NoiseKind::Multiplicative).iter().all(|&o| o == 0.0));
        let add = noisy(NoiseKind::Additive);
        assert!(add.iter().all(|&o| (0.0..=0.05).contains(&o)));
        assert!(add.iter().filter(|&&o| o > 0.0).count() > 10);
    }

    /// With the noise on the position, the learner sees the true position,
    /// which the noise has displaced from where the move put it (by at most
    /// 5 % of it), and the goal test applies to that position.
    #[test]
    fn noise_on_the_position_moves_the_agent_and_is_seen_exactly() {
        let mut w = world(GridWorldConfig {
            noise_on: NoiseOn::Position,
            step: 0.005,
            ..Default::default()
        });
        let mut rng = rng_from_seed(9);
        let mut obs = [0.0; 2];
        w.reset(&mut rng, &mut obs);
        assert_eq!(obs, w.position(), "the start is seen exactly");
        let mut displaced = 0;
        for _ in 0..200 {
            let [x, y] = w.position();
            let out = w.step(NORTH, &mut rng, &mut obs);
            let [x2, y2] = w.position();
            assert_eq!(obs, [x2, y2]);
            let moved = (y + 0.005).min(1.0);
            assert!((x2 - x).abs() <= 0.05 * x + 1e-12);
            assert!((y2 - moved).abs() <= 0.05 * moved + 1e-12);
            assert!((0.0..=1.0).contains(&x2) && (0.0..=1.0).contains(&y2));
            displaced += (y2 != moved) as usize;
            assert_eq!(out.done, x2 + y2 > 1.9 + EXACT_TOL);
            if out.done {
                break;
            }
        }
        assert!(displaced > 0);
        // Without noise both readings are the same world.
        let path = |noise_on| {
            let mut w = world(GridWorldConfig {
                noise_on,
                noise: 0.0,
                ..Default::default()
            });
            let mut rng = rng_from_seed(3);
            let mut obs = [0.0; 2];
            w.reset(&mut rng, &mut obs);
            let mut seen = obs.to_vec();
            for a in [NORTH, EAST, EAST, SOUTH, WEST, NORTH] {
                w.step(a, &mut rng, &mut obs);
                seen.extend_from_slice(&obs);
            }
            seen
        };
        assert_eq!(path(NoiseOn::Observation), path(NoiseOn::Position));
    }

    /// The bound reported with the noise on the position: without noise the
    /// policy it runs is optimal, so it meets the exact optimum; with the
    /// paper's noise it stays within a few per cent of it (the noise does
    /// not carry this policy to the goal sooner: 19.0 agent steps, 1.43
    /// macro steps, against 18.6 and 1.41).
    #[test]
    fn the_position_noise_bound_meets_the_exact_optimum_without_noise() {
        let exact = GridWorldConfig::default().expected_optimum(20);
        let quiet = GridWorldConfig {
            noise_on: NoiseOn::Position,
            noise: 0.0,
            ..Default::default()
        }
        .expected_optimum(20);
        assert!(quiet.2.starts_with("Monte Carlo"));
        // 20 000 starts, agent-step sd about 9: standard error about 0.07.
        assert!(
            (quiet.0 - exact.0).abs() < 0.3,
            "{} vs {}",
            quiet.0,
            exact.0
        );
        assert!(
            (quiet.1 - exact.1).abs() < 0.03,
            "{} vs {}",
            quiet.1,
            exact.1
        );
        let noisy = GridWorldConfig {
            noise_on: NoiseOn::Position,
            ..Default::default()
        }
        .expected_optimum(20);
        assert!((noisy.1 - exact.1).abs() < 0.1, "{noisy:?}");
        assert!(noisy.0 > exact.0, "{noisy:?}");
    }

    /// With the goal judged on the observation, a true position just short
    /// of the goal ends the trial exactly when the noisy observation's sum
    /// exceeds the goal; judged on the true position it never does.
    #[test]
    fn the_goal_on_the_observation_follows_the_noisy_sum() {
        let trials = |goal_on| {
            let mut w = world(GridWorldConfig {
                goal_on,
                ..Default::default()
            });
            let mut rng = rng_from_seed(13);
            let mut obs = [0.0; 2];
            let mut done = 0;
            for _ in 0..400 {
                // (0.95, 0.9) North to (0.95, 0.95): x + y = 1.9, not the goal.
                put(&mut w, 0.95, 0.9);
                let out = w.step(NORTH, &mut rng, &mut obs);
                let [x, y] = w.position();
                assert!((x + y - 1.9).abs() < EXACT_TOL, "{x} + {y}");
                let observed = obs[0] + obs[1] > 1.9 + EXACT_TOL;
                assert_eq!(out.done, goal_on == GoalOn::Observation && observed);
                assert_eq!(out.reward, if out.done { 1000.0 } else { 0.0 });
                done += usize::from(out.done);
            }
            done
        };
        assert_eq!(trials(GoalOn::Position), 0);
        // P(0.95 (e1 + e2) > 0) = 1/2 for e1, e2 ~ U(-0.05, 0.05).
        let seen = trials(GoalOn::Observation);
        assert!((150..250).contains(&seen), "{seen} of 400");
    }

    /// Judged on the observation, the goal comes sooner on average. At step
    /// 0.005 a trial's last few tens of moves each give the noise a chance,
    /// and the bound falls well below the exact optimum of the true goal (by
    /// more than 10 standard errors); at step 0.05 there are only one or
    /// two such moves and the two stay close. Without noise the reading
    /// changes nothing and the optimum is the exact one.
    #[test]
    fn the_goal_on_the_observation_lowers_the_optimum() {
        let observed = |step, noise| {
            GridWorldConfig {
                step,
                noise,
                goal_on: GoalOn::Observation,
                ..Default::default()
            }
            .expected_optimum(if step == 0.05 { 20 } else { 200 })
        };
        let fine = GridWorldConfig::fine().expected_optimum(200);
        let o = observed(0.005, 0.05);
        assert!(o.2.contains("goal on the observation"), "{o:?}");
        // Standard errors about 0.6 agent and 0.0035 macro steps.
        assert!(
            o.0 < fine.0 - 6.0 && o.1 < fine.1 - 0.02,
            "{o:?} vs {fine:?}"
        );
        let coarse = GridWorldConfig::default().expected_optimum(20);
        let o = observed(0.05, 0.05);
        assert!(
            o.0 <= coarse.0 + 0.2 && (o.1 - coarse.1).abs() < 0.02,
            "{o:?} vs {coarse:?}"
        );
        for (step, exact) in [(0.05, &coarse), (0.005, &fine)] {
            let quiet = observed(step, 0.0);
            assert!(quiet.2.starts_with("exact"), "{quiet:?}");
            assert_eq!(quiet.1, exact.1);
        }
    }

    #[test]
    fn a_blocked_move_forces_a_drop_only_with_wall_drop() {
        let drops = |wall_drop| {
            let mut w = world(GridWorldConfig {
                wall_drop,
                static_start: [0.0, 0.5],
                ..Default::default()
            });
            let mut rng = rng_from_seed(7);
            let mut obs = [0.0; 2];
            assert!(w.reset_static(&mut rng, &mut obs));
            // West into the wall (blocked), then East and North (moves).
            [WEST, WEST, EAST, NORTH, WEST, WEST].map(|a| w.step(a, &mut rng, &mut obs).forced_drop)
        };
        assert_eq!(drops(false), [false; 6]);
        assert_eq!(drops(true), [true, true, false, false, false, true]);
    }

    #[test]
    fn static_start() {
        let mut w = world(GridWorldConfig::default());
        let mut obs = [0.0; 2];
        assert!(w.reset_static(&mut rng_from_seed(1), &mut obs));
        assert_eq!(w.position(), [0.25, 0.25]);
        assert_eq!(w.config.min_steps(0.25, 0.25), 29);
    }

    #[test]
    fn starts_are_never_in_the_goal() {
        let mut w = world(GridWorldConfig::default());
        let mut rng = rng_from_seed(11);
        let mut obs = [0.0; 2];
        for _ in 0..5000 {
            w.reset(&mut rng, &mut obs);
            let [x, y] = w.position();
            assert!(x + y <= 1.9 && (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
        }
    }

    #[test]
    fn decoding() {
        let w = world(GridWorldConfig::default());
        let act = |out1, out2, dont_match| Activation {
            out1,
            out2,
            dont_match,
            extra: 0,
        };
        assert_eq!(w.decode(act(true, true, false)), Some(NORTH));
        assert_eq!(w.decode(act(true, false, false)), Some(EAST));
        assert_eq!(w.decode(act(false, true, false)), Some(SOUTH));
        assert_eq!(w.decode(act(false, false, false)), Some(WEST));
        // Decoding ignores the don't-match bit.
        assert_eq!(w.decode(act(true, false, true)), Some(EAST));
    }

    #[test]
    fn config_validation_names_the_field() {
        let bad = GridWorldConfig {
            step: 0.6,
            ..Default::default()
        };
        let e = GridWorld::new(bad).unwrap_err();
        assert_eq!((e.field, e.value), ("step", 0.6));
        assert!(e.to_string().contains("step"));
        let bad = GridWorldConfig {
            noise: -0.1,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "noise");
        let bad = GridWorldConfig {
            step: f64::NAN,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "step");
        let bad = GridWorldConfig {
            static_start: [1.0, 0.95],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "static_start (x + y)");
        assert!(GridWorldConfig::fine().validate().is_ok());
        assert!(GridWorldConfig {
            step: 0.5,
            noise: 0.0,
            ..Default::default()
        }
        .validate()
        .is_ok());
    }

    #[test]
    fn set_true_state_rejects_bad_states() {
        let mut w = world(GridWorldConfig::default());
        let mut obs = [0.0; 2];
        assert!(w.set_true_state(&[0.5], &mut obs).is_err());
        assert!(w.set_true_state(&[1.5, 0.0], &mut obs).is_err());
        assert!(w.set_true_state(&[0.5, f64::NAN], &mut obs).is_err());
    }

    #[test]
    fn closed_form_matches_min_steps_for_the_paper_tasks() {
        for config in [GridWorldConfig::default(), GridWorldConfig::fine()] {
            let s = config.step;
            let mut rng = rng_from_seed(5);
            for _ in 0..2000 {
                let [x, y] = config.sample_start(&mut rng);
                let closed = ((1.9 - x - y) / s).floor() as u64 + 1;
                assert_eq!(config.min_steps(x, y), closed, "({x}, {y}) s={s}");
            }
        }
    }
}
