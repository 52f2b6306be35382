//! The paper's light-seeking robot: a 2-D simulator of its Webots Khepera task.
//!
//! A Khepera I (disc of radius 2.85 cm, differential drive) in the walled
//! arena `[-1, 1]²` with a central square box, seeking a 15 W point light
//! 1 m above the `(1, 1)` corner. It starts at random with `x + y < −1.5` and
//! is rewarded 1000 once its centre has `x + y > 1.6`. The sources of every
//! number are in docs/DEVIATIONS.md §5.3; the choices the paper leaves open
//! are in its §4 and in docs/ROBOT.md.
//!
//! **Step** (64 ms, [`RobotConfig::substeps`] kinematic substeps): the
//! action's wheel speeds (forward `(10, 10)`, left `(5, 10)`, right
//! `(10, 5)` rad/s) are each multiplied by `1 + U(−slip, slip)` once per
//! step. A substep that would make the disc overlap a wall or the box
//! without pressing a bumper pushes the disc back out along the contact
//! normal, so the robot slides along the obstacle, as in Webots' kinematic
//! mode; with [`RobotConfig::wall_contact`] `= stop` its translation is
//! cancelled instead, and so are the remaining substeps of that step, and
//! the round body only pivots ([`WallContact`]).
//!
//! **Bumpers**: if the first blocked substep's contact point lies on a bumper
//! (centred at ±45°, each covering ±[`RobotConfig::bumper_half_width`],
//! by default 45°, so together the front half), the robot bumps: its
//! translation is cancelled, it reverses [`RobotConfig::reverse_distance`]
//! straight back (clipped at obstacles) *within the same agent step* (the
//! reversal costs no agent steps), the bump counter rises, and the step
//! returns `Outcome { forced_drop: true, .. }` so the engine drops `\[A\]` and
//! forms a new `\[M\]`. A contact outside the bumpers only blocks or deflects
//! motion. With the default bumpers every contact made driving forward
//! bumps, so the two contact models then give identical runs.
//!
//! **Observation** (six values, all "near / bright = high"): IR of sensors
//! 0, 2, 5 as `value/1023` and light of sensors 0, 2, 5 as `(500 − LS)/490`
//! (see [`sensors`]), with uniform multiplicative noise on the Webots
//! readings. [`Environment::bounds`] is `(0, 1)` for each, so the engine's
//! `scale_into` only clamps the small excursions that noise causes.
//!
//! **Random draws per step**, in order: left slip, right slip, IR noise of
//! sensors 0, 2, 5, light noise of sensors 0, 2, 5 (always drawn, even for
//! zero noise, so that streams do not depend on the noise levels).

mod controller;
pub mod kinematics;
pub mod sensors;
pub mod world;

pub use controller::{ScriptedController, ScriptedTrial};
pub use kinematics::Pose;
pub use world::Rect;

use kinematics::{
    action_wheels, integrate, wrap_heading, wrap_signed, BODY_RADIUS, MAX_WHEEL_SPEED,
};
use rand::Rng;
pub use sensors::LightInput;
use sensors::SensorNoise;
use serde::{Deserialize, Serialize};
use stcs::env::{Environment, Optimum, Outcome, StateError};
use stcs::net::Activation;
use world::World;

/// Parameters of the robot task. Defaults are the paper's task with the
/// Webots figures of docs/DEVIATIONS.md §5.3 and the calibrated box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Half the side of the central square box, m. Not in the paper;
    /// calibrated so that the scripted controller needs ≈640 agent steps per
    /// trial (docs/ROBOT.md). Allowed `[0, 0.7]`.
    pub box_half_size: f64,
    /// IR noise: each reading is multiplied by `1 + U(−ir_noise, ir_noise)`.
    /// Paper: ±2%. Allowed `[0, 0.5]`.
    pub ir_noise: f64,
    /// Light noise: each reading is multiplied by `1 + U(−light_noise,
    /// light_noise)`. Paper: ±10%. Allowed `[0, 0.5]`.
    pub light_noise: f64,
    /// Wheel slip: each wheel speed is multiplied by `1 + U(−slip_noise,
    /// slip_noise)` once per step. Webots' `slipNoise` default 0.1. Allowed `[0, 0.5]`.
    pub slip_noise: f64,
    /// Length of an agent step, s. Paper: 64 ms. Allowed `(0, 1]`.
    pub dt: f64,
    /// Kinematic substeps per agent step. Default 4 (16 ms each). Allowed `[1, 1000]`.
    pub substeps: usize,
    /// Distance reversed after a bump, m. Paper: 10 cm. Allowed `[0, 0.5]`.
    pub reverse_distance: f64,
    /// Half the angular width of each bumper, degrees. The two bumpers
    /// are centred at ±45°; a contact whose bearing is within this of a
    /// centre bumps. Default 45: together they cover the front half.
    /// Allowed `[0, 45]`.
    pub bumper_half_width: f64,
    /// Light intensity, W (with attenuation `1/(4π d²)`). Paper: a 15 W bulb.
    /// Allowed `(0, 1000]`.
    pub light_intensity: f64,
    /// Starts have `x + y` below this. Paper: −1.5. Allowed `[-1.9, -1]`.
    pub start_max_sum: f64,
    /// The goal is `x + y` above this (robot centre). Paper: 1.6. Allowed `[1, 1.9]`.
    pub goal_min_sum: f64,
    /// Reward on reaching the goal. Paper: 1000. Allowed `(0, 1e6]`.
    pub goal_reward: f64,
    /// How light readings become inputs: `bright_high` (default) or
    /// `dark_high` (the Webots reading scaled without a flip); see
    /// [`LightInput`].
    pub light_input: LightInput,
    /// What a contact that does not bump does to the motion: `slide`
    /// (default, Webots' kinematic mode) or `stop`; see [`WallContact`].
    pub wall_contact: WallContact,
    /// What the fourth output code, (low, low), does: `nothing` (default;
    /// the network advocates no action and counts as not matching) or
    /// `forward`. The paper names three actions for the four codes and is
    /// silent on the fourth; see [`LowLow`].
    pub low_low: LowLow,
    /// After a bump's reversal, the heading turns by `U(-bump_turn,
    /// bump_turn)` degrees. Default 0: the reversal goes straight back
    /// and keeps the heading, and no random number is drawn. Not in the
    /// paper, whose Fig. 7b has the robot "repeatedly colliding with the
    /// wall until the robot aligns with the goal state"; a stand-in for the
    /// turn that a collision gives a body simulated with physics. Allowed
    /// `[0, 180]`.
    pub bump_turn: f64,
    /// Where the IR sensors' lookup table reaches 0, m: they read
    /// `1023 (1 − d / ir_range)`, clamped. Default 0.05, the Khepera I of
    /// Webots' `Khepera1.proto`. The paper names a "Khepera" without saying
    /// which; a Khepera II's IR sees about 10 cm. Allowed `(0, 0.5]`.
    pub ir_range: f64,
    /// Which way the robot faces at the start of a trial: `uniform`
    /// (default, any heading) or `light` (towards the light). The paper
    /// gives the start position's bounds only; see [`StartHeading`].
    pub start_heading: StartHeading,
}

/// The robot's heading at the start of a trial.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartHeading {
    /// Uniform in `[0, 2π)` (default).
    #[default]
    Uniform,
    /// Towards the light's `(x, y)`, as a Webots supervisor that moves the
    /// robot but keeps a world file's orientation towards the light would
    /// start it. The uniform heading is still drawn (and discarded), so the
    /// random stream is the same as with `uniform`.
    Light,
}

/// What a network whose two action outputs are both low advocates on the
/// robot. The paper maps (high, high), (high, low) and (low, high) to
/// forward, left and right, and says nothing of (low, low).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LowLow {
    /// No action (default): such a network is left out of \[M\] and leaves
    /// \[A\] as a non-matching one does, and covering never creates it.
    #[default]
    Nothing,
    /// Forward, as (high, high): two codes of four drive straight on, as two
    /// codes of four mean "no movement" on mountain car. A spiking network
    /// whose action neurons are not driven hard (both low) then drives
    /// forward.
    Forward,
}

/// What a substep that would overlap a wall or the box, without pressing a
/// bumper, does to the robot's motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallContact {
    /// The translation of that substep and of the rest of the agent step is
    /// cancelled; the round body only pivots.
    Stop,
    /// The disc is pushed back out along the contact normal by the overlap
    /// depth (default), so the part of the motion along the obstacle remains: the
    /// robot slides along a wall it meets at an angle and is held by one it
    /// meets head-on. This is Webots' kinematic mode
    /// (`WbSimulationCluster::collideKinematicRobots` adds `normal * depth`
    /// per contact). Where the pushed-out disc still overlaps (a corner)
    /// after a few pushes, the substep's translation is cancelled.
    ///
    /// With the default bumpers (the whole front half) every contact made
    /// driving forward bumps, so `Stop` and `Slide` then give identical runs.
    #[default]
    Slide,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            box_half_size: DEFAULT_BOX_HALF_SIZE,
            ir_noise: 0.02,
            light_noise: 0.1,
            slip_noise: 0.1,
            dt: 0.064,
            substeps: 4,
            reverse_distance: 0.10,
            bumper_half_width: 45.0,
            light_intensity: 15.0,
            start_max_sum: -1.5,
            goal_min_sum: 1.6,
            goal_reward: 1000.0,
            light_input: LightInput::BrightHigh,
            wall_contact: WallContact::Slide,
            low_low: LowLow::Nothing,
            bump_turn: 0.0,
            ir_range: sensors::IR_RANGE,
            start_heading: StartHeading::Uniform,
        }
    }
}

/// The calibrated half side of the central box, m (docs/ROBOT.md).
pub const DEFAULT_BOX_HALF_SIZE: f64 = 0.64;

/// An invalid [`RobotConfig`] value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotConfigError {
    /// A field is outside its allowed range (or not a number).
    #[error("robot config: `{field}` = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// The field's name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, e.g. `[0, 0.5]`.
        allowed: &'static str,
    },
    /// The box reaches into the start or goal region.
    #[error(
        "robot config: `box_half_size` = {value} reaches into the start or goal region; \
         allowed up to {max} for these thresholds"
    )]
    BoxTooLarge {
        /// The box half side.
        value: f64,
        /// The largest half side that keeps the start and goal regions clear.
        max: f64,
    },
}

impl RobotConfig {
    /// The sensors this config describes.
    pub fn sensor_model(&self) -> sensors::SensorModel {
        sensors::SensorModel {
            intensity: self.light_intensity,
            light: self.light_input,
            ir_range: self.ir_range,
        }
    }

    /// Check every field against its allowed range.
    pub fn validate(&self) -> Result<(), RobotConfigError> {
        fn range(
            field: &'static str,
            value: f64,
            lo: f64,
            hi: f64,
            lo_open: bool,
            allowed: &'static str,
        ) -> Result<(), RobotConfigError> {
            let ok = value <= hi && if lo_open { value > lo } else { value >= lo };
            if ok {
                Ok(())
            } else {
                Err(RobotConfigError::OutOfRange {
                    field,
                    value,
                    allowed,
                })
            }
        }
        range(
            "box_half_size",
            self.box_half_size,
            0.0,
            0.7,
            false,
            "[0, 0.7]",
        )?;
        range("ir_noise", self.ir_noise, 0.0, 0.5, false, "[0, 0.5]")?;
        range("light_noise", self.light_noise, 0.0, 0.5, false, "[0, 0.5]")?;
        range("slip_noise", self.slip_noise, 0.0, 0.5, false, "[0, 0.5]")?;
        range("dt", self.dt, 0.0, 1.0, true, "(0, 1]")?;
        range(
            "substeps",
            self.substeps as f64,
            1.0,
            1000.0,
            false,
            "[1, 1000]",
        )?;
        range(
            "reverse_distance",
            self.reverse_distance,
            0.0,
            0.5,
            false,
            "[0, 0.5]",
        )?;
        range(
            "bumper_half_width",
            self.bumper_half_width,
            0.0,
            45.0,
            false,
            "[0, 45]",
        )?;
        range("bump_turn", self.bump_turn, 0.0, 180.0, false, "[0, 180]")?;
        range("ir_range", self.ir_range, 0.0, 0.5, true, "(0, 0.5]")?;
        range(
            "light_intensity",
            self.light_intensity,
            0.0,
            1000.0,
            true,
            "(0, 1000]",
        )?;
        range(
            "start_max_sum",
            self.start_max_sum,
            -1.9,
            -1.0,
            false,
            "[-1.9, -1]",
        )?;
        range(
            "goal_min_sum",
            self.goal_min_sum,
            1.0,
            1.9,
            false,
            "[1, 1.9]",
        )?;
        range("goal_reward", self.goal_reward, 0.0, 1e6, true, "(0, 1e6]")?;
        // The start triangle and the goal triangle must be clear of the box
        // with room for the body: the box corner (±h, ±h) lies at distance
        // (|sum| − 2h)/√2 from the line x + y = sum.
        let clearance = BODY_RADIUS * std::f64::consts::SQRT_2;
        let max = 0.5 * ((-self.start_max_sum).min(self.goal_min_sum) - clearance);
        if self.box_half_size >= max {
            return Err(RobotConfigError::BoxTooLarge {
                value: self.box_half_size,
                max,
            });
        }
        Ok(())
    }
}

/// The observation bounds: every input is already "near / bright = high" in `[0, 1]`.
const BOUNDS: [(f64, f64); 6] = [(0.0, 1.0); 6];
const STATE_NAMES: [&str; 6] = [
    "ir_left",
    "ir_front",
    "ir_right",
    "light_left",
    "light_front",
    "light_right",
];
const TRUE_STATE_NAMES: [&str; 3] = ["x", "y", "heading"];

/// Starts sampled for [`Robot::optimum`].
const OPTIMUM_STARTS: usize = 1000;
/// Seed of the start sample for [`Robot::optimum`].
const OPTIMUM_SEED: u64 = 0x0b07_0640;
/// Step cap of one scripted trial (far above the ≈640 needed).
const SCRIPTED_MAX_STEPS: usize = 20_000;
/// Gap left between the disc and an obstacle after a clipped reversal, m.
const REVERSE_GAP: f64 = 1e-9;

/// The light-seeking robot task. Build with [`Robot::new`] (validates the
/// config) or [`Robot::default`].
#[derive(Clone, Debug)]
pub struct Robot {
    config: RobotConfig,
    world: World,
    pose: Pose,
    bumps: u64,
}

impl Default for Robot {
    fn default() -> Self {
        Self::new(RobotConfig::default()).expect("the default robot config is valid")
    }
}

impl Robot {
    /// A robot task with a validated `config`; the robot is placed at a fixed
    /// start `(-0.9, -0.9)` facing the light until [`Environment::reset`].
    pub fn new(config: RobotConfig) -> Result<Self, RobotConfigError> {
        config.validate()?;
        Ok(Self {
            world: World::new(config.box_half_size),
            config,
            pose: Pose::new(-0.9, -0.9, std::f64::consts::FRAC_PI_4),
            bumps: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &RobotConfig {
        &self.config
    }

    /// The current true pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Bumps (front-half collisions) since the last [`Environment::reset`].
    pub fn bumps(&self) -> u64 {
        self.bumps
    }

    /// The arena's inner wall faces, `[-1, 1]²`.
    pub fn arena(&self) -> Rect {
        self.world.arena()
    }

    /// The central box.
    pub fn obstacle(&self) -> Rect {
        self.world.obstacle()
    }

    /// The light's position `(x, y, z)`, m.
    pub fn light_position(&self) -> [f64; 3] {
        world::LIGHT_POSITION
    }

    /// The goal line: the goal is `x + y >` this value.
    pub fn goal_line(&self) -> f64 {
        self.config.goal_min_sum
    }

    /// The start line: starts have `x + y <` this value.
    pub fn start_line(&self) -> f64 {
        self.config.start_max_sum
    }

    /// The robot's body radius, m.
    pub fn robot_radius(&self) -> f64 {
        BODY_RADIUS
    }

    /// Whether the robot's disc at `(x, y)` fits in the arena clear of the box.
    pub fn is_free(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && self.world.overlap(x, y, BODY_RADIUS).is_none()
    }

    /// Whether a centre at `(x, y)` is in the goal.
    pub fn in_goal(&self, x: f64, y: f64) -> bool {
        x + y > self.config.goal_min_sum
    }

    /// Noise-free observation of the current pose into `obs` (length 6).
    pub fn observe_clean(&self, obs: &mut [f64]) {
        sensors::observe(
            &self.world,
            self.pose,
            &self.config.sensor_model(),
            &SensorNoise::NONE,
            obs,
        );
    }

    /// Sample a random start pose (centre uniform in the start triangle of
    /// the arena shrunk by the body radius, clear of the box; heading uniform
    /// in `[0, 2π)`, or towards the light with [`StartHeading::Light`])
    /// without changing the robot.
    pub fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> Pose {
        let lo = -world::ARENA_HALF + BODY_RADIUS;
        // Right triangle {x >= lo, y >= lo, x + y < s}: legs of length `leg`.
        let leg = self.config.start_max_sum - 2.0 * lo;
        loop {
            let (mut u, mut v) = (rng.gen::<f64>() * leg, rng.gen::<f64>() * leg);
            if u + v >= leg {
                (u, v) = (leg - u, leg - v);
            }
            let (x, y) = (lo + u, lo + v);
            let uniform = rng.gen::<f64>() * std::f64::consts::TAU;
            let heading = match self.config.start_heading {
                StartHeading::Uniform => uniform,
                StartHeading::Light => {
                    let [lx, ly, _] = world::LIGHT_POSITION;
                    wrap_heading((ly - y).atan2(lx - x))
                }
            };
            // Validation keeps the box out of the start region, so this only
            // rejects the measure-zero boundary.
            if x + y < self.config.start_max_sum && self.is_free(x, y) {
                return Pose::new(x, y, heading);
            }
        }
    }

    /// One agent step with arbitrary wheel speeds `(left, right)` in rad/s,
    /// clamped to `±10` (e.g. to drive backwards in tests or for a custom
    /// controller). [`Environment::step`] is this with the action's speeds.
    pub fn drive<R: Rng + ?Sized>(
        &mut self,
        left: f64,
        right: f64,
        rng: &mut R,
        obs: &mut [f64],
    ) -> Outcome {
        let c = &self.config;
        let slip_l = 1.0 + c.slip_noise * (2.0 * rng.gen::<f64>() - 1.0);
        let slip_r = 1.0 + c.slip_noise * (2.0 * rng.gen::<f64>() - 1.0);
        let left = left.clamp(-MAX_WHEEL_SPEED, MAX_WHEEL_SPEED) * slip_l;
        let right = right.clamp(-MAX_WHEEL_SPEED, MAX_WHEEL_SPEED) * slip_r;
        let dt = c.dt / c.substeps as f64;
        let mut bumped = false;
        let mut blocked = false;
        for _ in 0..c.substeps {
            let next = integrate(self.pose, left, right, dt);
            if blocked {
                // Pressed against the obstacle: the round body only pivots.
                self.pose.heading = next.heading;
                continue;
            }
            match self.world.overlap(next.x, next.y, BODY_RADIUS) {
                None => self.pose = next,
                Some(contact) => {
                    let bearing = wrap_signed(
                        (contact.y - self.pose.y).atan2(contact.x - self.pose.x)
                            - self.pose.heading,
                    );
                    bumped = self.bumper_hit(bearing);
                    if bumped || c.wall_contact == WallContact::Stop {
                        blocked = true;
                        self.pose.heading = next.heading;
                    } else {
                        self.pose = self.slide(next, contact);
                    }
                }
            }
        }
        if bumped {
            self.bumps += 1;
            self.reverse();
            if self.config.bump_turn > 0.0 {
                let turn = self.config.bump_turn.to_radians() * (2.0 * rng.gen::<f64>() - 1.0);
                self.pose.heading = wrap_heading(self.pose.heading + turn);
            }
        }
        let done = self.in_goal(self.pose.x, self.pose.y);
        self.observe_noisy(rng, obs);
        Outcome {
            reward: if done { self.config.goal_reward } else { 0.0 },
            done,
            forced_drop: bumped,
            truncated: false,
        }
    }

    /// Whether a contact at `bearing` (radians from the heading) presses a
    /// bumper.
    fn bumper_hit(&self, bearing: f64) -> bool {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
        let w = self.config.bumper_half_width;
        if w >= 45.0 {
            bearing.abs() <= FRAC_PI_2
        } else {
            (bearing.abs() - FRAC_PI_4).abs() <= w.to_radians()
        }
    }

    /// `next`, pushed out of the obstacles along each contact's normal
    /// ([`WallContact::Slide`]); the current position with `next`'s heading
    /// if a few pushes do not clear it.
    fn slide(&self, mut next: Pose, mut contact: world::Contact) -> Pose {
        const PUSHES: usize = 3;
        for _ in 0..PUSHES {
            let (nx, ny) = (next.x - contact.x, next.y - contact.y);
            let len = nx.hypot(ny);
            if len == 0.0 {
                break;
            }
            // Out to touching distance, plus the gap a reversal keeps.
            let push = contact.depth + REVERSE_GAP;
            next.x += push * nx / len;
            next.y += push * ny / len;
            match self.world.overlap(next.x, next.y, BODY_RADIUS) {
                None => return next,
                Some(c) => contact = c,
            }
        }
        Pose::new(self.pose.x, self.pose.y, next.heading)
    }

    /// Move straight back by the reverse distance, stopping short of obstacles.
    fn reverse(&mut self) {
        let (dy, dx) = self.pose.heading.sin_cos();
        let (dx, dy) = (-dx, -dy);
        let free = self.world.free_distance(
            self.pose.x,
            self.pose.y,
            dx,
            dy,
            BODY_RADIUS,
            self.config.reverse_distance,
        );
        let t = if free >= self.config.reverse_distance {
            self.config.reverse_distance
        } else {
            (free - REVERSE_GAP).max(0.0)
        };
        let (x, y) = (self.pose.x + t * dx, self.pose.y + t * dy);
        if self.world.overlap(x, y, BODY_RADIUS).is_none() {
            self.pose.x = x;
            self.pose.y = y;
        }
    }

    fn observe_noisy<R: Rng + ?Sized>(&self, rng: &mut R, obs: &mut [f64]) {
        let c = &self.config;
        let mut noise = SensorNoise::NONE;
        for m in noise.ir.iter_mut() {
            *m = 1.0 + c.ir_noise * (2.0 * rng.gen::<f64>() - 1.0);
        }
        for m in noise.light.iter_mut() {
            *m = 1.0 + c.light_noise * (2.0 * rng.gen::<f64>() - 1.0);
        }
        sensors::observe(&self.world, self.pose, &c.sensor_model(), &noise, obs);
    }

    /// Run the [`ScriptedController`] from `n` fixed-seed random starts and
    /// summarise: mean agent steps, mean macro steps for `t_drop`, and their
    /// standard errors. Deterministic for a given `seed`.
    pub fn scripted_estimate(&self, n: usize, seed: u64, t_drop: usize) -> ScriptedEstimate {
        let mut rng = stcs::rng::rng_from_seed(seed);
        let mut env = self.clone();
        let mut ctrl = ScriptedController::new(&env);
        let (mut s, mut s2, mut m, mut m2, mut bumps, mut failed) = (0.0, 0.0, 0.0, 0.0, 0, 0);
        for _ in 0..n {
            let trial = ctrl.run_trial(&mut env, &mut rng, SCRIPTED_MAX_STEPS);
            let steps = trial.agent_steps as f64;
            let macro_steps = trial.macro_steps(t_drop) as f64;
            s += steps;
            s2 += steps * steps;
            m += macro_steps;
            m2 += macro_steps * macro_steps;
            bumps += trial.bumps;
            failed += usize::from(!trial.reached_goal);
        }
        let nf = n.max(1) as f64;
        let se = |sum: f64, sum2: f64| {
            let mean = sum / nf;
            ((sum2 / nf - mean * mean).max(0.0) / (nf - 1.0).max(1.0)).sqrt()
        };
        ScriptedEstimate {
            trials: n,
            agent_steps: s / nf,
            agent_steps_se: se(s, s2),
            macro_steps: m / nf,
            macro_steps_se: se(m, m2),
            bumps,
            failed,
        }
    }
}

/// Summary of [`Robot::scripted_estimate`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScriptedEstimate {
    /// Trials run.
    pub trials: usize,
    /// Mean agent steps per trial.
    pub agent_steps: f64,
    /// Standard error of `agent_steps`.
    pub agent_steps_se: f64,
    /// Mean macro steps per trial (`Σ ceil(segment / t_drop)` over the
    /// segments between forced drops).
    pub macro_steps: f64,
    /// Standard error of `macro_steps`.
    pub macro_steps_se: f64,
    /// Total bumps over all trials.
    pub bumps: u64,
    /// Trials that hit the step cap without reaching the goal.
    pub failed: usize,
}

impl Environment for Robot {
    fn state_dim(&self) -> usize {
        6
    }

    fn n_actions(&self) -> usize {
        3
    }

    fn bounds(&self) -> &[(f64, f64)] {
        &BOUNDS
    }

    fn state_names(&self) -> &[&'static str] {
        &STATE_NAMES
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, obs: &mut [f64]) {
        self.pose = self.sample_start(rng);
        self.bumps = 0;
        self.observe_noisy(rng, obs);
    }

    /// # Panics
    /// If `action >= 3`.
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R, obs: &mut [f64]) -> Outcome {
        let (l, r) = action_wheels(action);
        self.drive(l, r, rng, obs)
    }

    fn decode(&self, activation: Activation) -> Option<usize> {
        match (activation.out1, activation.out2) {
            (true, true) => Some(0),
            (true, false) => Some(1),
            (false, true) => Some(2),
            (false, false) => match self.config.low_low {
                LowLow::Nothing => None,
                LowLow::Forward => Some(0),
            },
        }
    }

    fn true_state(&self) -> Vec<f64> {
        vec![self.pose.x, self.pose.y, self.pose.heading]
    }

    fn true_state_names(&self) -> &[&'static str] {
        &TRUE_STATE_NAMES
    }

    fn set_true_state(&mut self, state: &[f64], obs: &mut [f64]) -> Result<(), StateError> {
        let &[x, y, heading] = state else {
            return Err(StateError(format!(
                "robot state needs 3 values (x, y, heading), got {}",
                state.len()
            )));
        };
        if !heading.is_finite() {
            return Err(StateError(format!("heading {heading} is not finite")));
        }
        if !self.is_free(x, y) {
            return Err(StateError(format!(
                "robot at ({x}, {y}) is outside the arena or overlaps the box"
            )));
        }
        self.pose = Pose::new(x, y, wrap_heading(heading));
        self.observe_clean(obs);
        Ok(())
    }

    /// 256 noise-free scaled observations from fixed-seed random poses
    /// (anywhere free in the arena, any heading): the inputs the robot can
    /// actually see, rather than the whole of `[0, 1]⁶`.
    fn generality_probes(&self) -> Vec<Vec<f64>> {
        let mut rng = stcs::rng::rng_from_seed(stcs::rng::derive_seed(OPTIMUM_SEED, 0x9b0e));
        let mut probe = self.clone();
        let mut out = Vec::with_capacity(256);
        let lo = -world::ARENA_HALF + BODY_RADIUS;
        while out.len() < 256 {
            let x = rng.gen_range(lo..-lo);
            let y = rng.gen_range(lo..-lo);
            let h = rng.gen::<f64>() * std::f64::consts::TAU;
            if !probe.is_free(x, y) {
                continue;
            }
            probe.pose = Pose::new(x, y, h);
            let mut obs = [0.0; 6];
            probe.observe_clean(&mut obs);
            let mut scaled = vec![0.0; 6];
            stcs::env::scale_into(&obs, &BOUNDS, &mut scaled);
            out.push(scaled);
        }
        out
    }

    /// The [`ScriptedController`] over 1000 fixed-seed random starts (with
    /// the configured noise): mean agent steps and mean
    /// `Σ ceil(segment / t_drop)` macro steps. The standard error of the agent
    /// steps is about 2 steps; the controller is near-optimal, not optimal
    /// (docs/ROBOT.md), so the figures are upper estimates.
    fn optimum(&self, t_drop: usize) -> Option<Optimum> {
        let e = self.scripted_estimate(OPTIMUM_STARTS, OPTIMUM_SEED, t_drop.max(1));
        Some(Optimum {
            agent_steps: e.agent_steps,
            macro_steps: e.macro_steps,
            static_macro_steps: None,
            static_agent_steps: None,
            method: format!(
                "scripted pure-pursuit controller (true state, 3 actions) around the nearer side \
                 of the box, {} fixed-seed random starts with noise: {:.1} ± {:.1} agent steps, \
                 {:.3} ± {:.3} macro steps (± = standard error), {} bumps, {} failures; \
                 near-optimal, so an upper estimate",
                e.trials,
                e.agent_steps,
                e.agent_steps_se,
                e.macro_steps,
                e.macro_steps_se,
                e.bumps,
                e.failed
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_config_is_valid() {
        RobotConfig::default().validate().unwrap();
    }

    #[test]
    fn validation_names_the_field() {
        let c = RobotConfig {
            slip_noise: 0.7,
            ..RobotConfig::default()
        };
        let e = c.validate().unwrap_err();
        assert_eq!(
            e,
            RobotConfigError::OutOfRange {
                field: "slip_noise",
                value: 0.7,
                allowed: "[0, 0.5]"
            }
        );
        assert!(e.to_string().contains("slip_noise"));
        let c = RobotConfig {
            dt: f64::NAN,
            ..RobotConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(RobotConfigError::OutOfRange { field: "dt", .. })
        ));
        let c = RobotConfig {
            substeps: 0,
            ..RobotConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(RobotConfigError::OutOfRange {
                field: "substeps",
                ..
            })
        ));
        let c = RobotConfig {
            box_half_size: 0.7,
            start_max_sum: -1.2,
            ..RobotConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(RobotConfigError::BoxTooLarge { .. })
        ));
    }

    #[test]
    fn config_rejects_unknown_fields() {
        use serde::de::value::{Error, MapDeserializer};
        let ok = vec![("box_half_size", 0.25f64)];
        let c = RobotConfig::deserialize(MapDeserializer::<_, Error>::new(ok.into_iter())).unwrap();
        assert_eq!(c.box_half_size, 0.25);
        assert_eq!(c.substeps, 4);
        let bad = vec![("box_half_size", 0.3f64), ("bogus", 1.0)];
        let r = RobotConfig::deserialize(MapDeserializer::<_, Error>::new(bad.into_iter()));
        assert!(r.unwrap_err().to_string().contains("bogus"));
    }
}
