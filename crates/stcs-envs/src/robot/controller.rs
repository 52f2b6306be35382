//! A scripted near-optimal controller for the robot task, used to calibrate
//! the box size and to estimate the optimum.

use super::kinematics::{wrap_signed, Pose, BODY_RADIUS};
use super::Robot;
use rand::Rng;
use serde::{Deserialize, Serialize};
use stcs::env::Environment;

/// Clearance over the body radius that a straight leg must keep from the box, m.
const SLACK: f64 = 0.01;
/// Distance of the corner waypoint from the box corner, beyond `r·√2`, m.
const WAYPOINT_EXTRA: f64 = 0.02;
/// How far past the goal line the aim point lies, m.
const GOAL_OVERSHOOT: f64 = 0.002;
/// How far the aim point stays from the walls along the goal line, m.
const GOAL_INSET: f64 = 0.01;

/// Which side of the box the route passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    /// Below the box, round its lower-right corner.
    LowerRight,
    /// Left of the box, round its upper-left corner.
    UpperLeft,
}

/// A pure-pursuit controller that reads the true pose and uses only the
/// task's three actions.
///
/// The aim point is the point of the goal line `x + y = goal` nearest the
/// robot (kept 1 cm from the walls, 2 mm past the line). At the first step
/// of a trial the controller picks the nearer side of the box (round the
/// lower-right corner if `x ≥ y`, else the upper-left). Each waypoint lies
/// just outside a box corner (`r·√2 + 2 cm` from it along the diagonal). It
/// steers for the aim point if the straight leg there keeps the body radius
/// plus 1 cm from the box, else for the chosen side's corner waypoint if that
/// leg is clear, else for the lower-left corner waypoint (which a robot
/// that drifted up beside the box while turning must round first).
/// Steering is bang-bang: turn towards the target bearing while it is off by
/// more than half a turning step (1.3°), else drive forward. The true
/// shortest path hugs the corner and blends the turning arcs optimally; this
/// one keeps a few centimetres of extra clearance, so it is a few steps above
/// the optimum.
#[derive(Clone, Debug)]
pub struct ScriptedController {
    world: super::world::World,
    goal: f64,
    waypoint_offset: f64,
    clearance: f64,
    tolerance: f64,
    side: Option<Side>,
}

/// What one scripted trial did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScriptedTrial {
    /// Agent steps taken (bump reversals are not steps).
    pub agent_steps: usize,
    /// Bumps during the trial.
    pub bumps: u64,
    /// Whether the goal was reached within the step cap.
    pub reached_goal: bool,
    /// Agent steps between forced drops (each bump ends a segment).
    pub segments: Vec<usize>,
}

impl ScriptedTrial {
    /// Macro steps the trial would take with drop timeout `t_drop`: each
    /// segment between forced drops costs `ceil(segment / t_drop)`.
    pub fn macro_steps(&self, t_drop: usize) -> usize {
        let t = t_drop.max(1);
        self.segments.iter().map(|s| s.div_ceil(t)).sum()
    }
}

impl ScriptedController {
    /// A controller for `robot`'s geometry.
    pub fn new(robot: &Robot) -> Self {
        use super::kinematics::{AXLE_LENGTH, MAX_WHEEL_SPEED, WHEEL_RADIUS};
        // Heading change of one turning step (one wheel at half speed).
        let turn = 0.5 * MAX_WHEEL_SPEED * robot.config().dt * WHEEL_RADIUS / AXLE_LENGTH;
        let corner = BODY_RADIUS * std::f64::consts::SQRT_2 + WAYPOINT_EXTRA;
        Self {
            world: robot.world,
            goal: robot.config().goal_min_sum,
            waypoint_offset: robot.config().box_half_size
                + corner * std::f64::consts::FRAC_1_SQRT_2,
            clearance: BODY_RADIUS + SLACK,
            tolerance: 0.5 * turn,
            side: None,
        }
    }

    /// Forget the route chosen for the previous trial.
    pub fn reset(&mut self) {
        self.side = None;
    }

    /// The point of the (inset) goal line nearest `(x, y)`.
    fn aim_point(&self, x: f64, y: f64) -> (f64, f64) {
        let g = self.goal + GOAL_OVERSHOOT;
        let hi = super::world::ARENA_HALF - BODY_RADIUS - GOAL_INSET;
        let lo = (g - hi).min(hi);
        let ax = (x + 0.5 * (g - x - y)).clamp(lo, hi);
        (ax, g - ax)
    }

    /// Whether the straight leg from `pose` to `(tx, ty)` keeps the
    /// clearance from the box.
    fn visible(&self, pose: Pose, tx: f64, ty: f64) -> bool {
        let (dx, dy) = (tx - pose.x, ty - pose.y);
        let len = dx.hypot(dy);
        len == 0.0
            || self
                .world
                .box_distance(pose.x, pose.y, dx / len, dy / len, self.clearance)
                >= len
    }

    /// The action (`0` forward, `1` left, `2` right) for the true `pose`.
    pub fn action(&mut self, pose: Pose) -> usize {
        let side = *self.side.get_or_insert(if pose.x >= pose.y {
            Side::LowerRight
        } else {
            Side::UpperLeft
        });
        let off = self.waypoint_offset;
        let corner = match side {
            Side::LowerRight => (off, -off),
            Side::UpperLeft => (-off, off),
        };
        // Aim for the furthest visible of: the goal line, the side's corner,
        // the lower-left corner (always the fallback).
        let (tx, ty) = [self.aim_point(pose.x, pose.y), corner]
            .into_iter()
            .find(|&(tx, ty)| self.visible(pose, tx, ty))
            .unwrap_or((-off, -off));
        let target = (ty - pose.y).atan2(tx - pose.x);
        let err = wrap_signed(target - pose.heading);
        if err > self.tolerance {
            1
        } else if err < -self.tolerance {
            2
        } else {
            0
        }
    }

    /// Reset `robot` to a random start (drawing from `rng`) and drive it to
    /// the goal, for at most `max_steps` agent steps.
    pub fn run_trial<R: Rng + ?Sized>(
        &mut self,
        robot: &mut Robot,
        rng: &mut R,
        max_steps: usize,
    ) -> ScriptedTrial {
        let mut obs = [0.0; 6];
        robot.reset(rng, &mut obs);
        self.reset();
        let mut trial = ScriptedTrial::default();
        let mut segment = 0;
        while trial.agent_steps < max_steps {
            let action = self.action(robot.pose());
            let out = robot.step(action, rng, &mut obs);
            trial.agent_steps += 1;
            segment += 1;
            if out.forced_drop {
                trial.segments.push(segment);
                segment = 0;
            }
            if out.done {
                trial.reached_goal = true;
                break;
            }
        }
        if segment > 0 {
            trial.segments.push(segment);
        }
        trial.bumps = robot.bumps();
        trial
    }
}
